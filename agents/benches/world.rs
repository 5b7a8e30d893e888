//! The per-cycle cost of the world model and the skills (the player's budget: median CPU
//! per player per cycle <= 0.25 ms, p99 <= 1 ms, for everything).
//!
//! The see is a full-field one made by the embedded server's percept code: wide view
//! from midfield, every flag in the cone, the ball and 21 other players (named, team
//! only and anonymous by distance, with change values), and a line.

use agents::skills::kick::{KickSpeed, KickTo};
use agents::skills::{Intercept, NeckControl};
use agents::world::geom::{polar, v2};
use agents::world::{BallState, Commands, WorldConfig, WorldState};
use bridge::body::SenseBody;
use bridge::see::See;
use bridge::types::{PlayMode, Side, ViewWidth};
use server::percept::observe::Model;
use server::percept::see::{ObservationLengths, SeenPlayer, Viewer, VisualWorld, build_see};
use server::percept::{Body, Vec2 as PVec2};

fn main() {
    divan::main();
}

const ME: (f64, f64) = (-5.0, 3.0);
const BODY: f64 = 10.0;

/// The see and the world that receives it (a few cycles of history behind it).
fn setup() -> (WorldState, SenseBody, See) {
    let mut players = Vec::new();
    for (i, side) in [Side::Left, Side::Right].into_iter().enumerate() {
        for unum in 1..=11u8 {
            let s = if i == 0 { -1.0 } else { 1.0 };
            let x = s * (5.0 + 4.0 * f64::from(unum));
            let y = -30.0 + 5.5 * f64::from(unum);
            players.push(SeenPlayer {
                side,
                unum,
                goalie: unum == 1,
                pos: PVec2::new(x, y),
                vel: PVec2::new(0.1 * s, 0.05),
                body: 0.3 * f64::from(unum),
                neck: 0.0,
                point_target: None,
                kicking: false,
                tackling: false,
                foul_charged: false,
            });
        }
    }
    let t = bridge::params::PlayerTypeTraits::default();
    let viewer = Viewer {
        side: Side::Left,
        unum: 7,
        pos: PVec2::new(ME.0, ME.1),
        vel: PVec2::new(0.2, 0.0),
        body: BODY.to_radians(),
        neck: 0.0,
        visible_angle: std::f64::consts::PI,
        model: Model::Quantize {
            dist_qstep: 0.1,
            land_qstep: 0.01,
        },
        focus_point: PVec2::new(ME.0, ME.1),
        lengths: ObservationLengths::of(&t),
        line_qstep: 0.01,
    };
    let world = VisualWorld {
        time: 100,
        ball: Body {
            pos: PVec2::new(6.0, 5.0),
            vel: PVec2::new(-1.2, 0.4),
        },
        players: &players,
        team_names: ["Alpha", "Beta"],
        fixed_names: ["", ""],
        visible_distance: 3.0,
    };
    let mut see = See {
        time: 100,
        objects: Vec::new(),
    };
    let mut rng = server::percept::rng::Rng::new(3);
    build_see(&viewer, &world, &mut rng, &mut see);
    let mut w = WorldState::new(WorldConfig {
        team_name: "Alpha".into(),
        goalie: false,
    });
    w.handle_init(Side::Left, 7, PlayMode::PlayOn);
    let mut sb = SenseBody {
        view_width: ViewWidth::Wide,
        speed: (0.2, -BODY),
        ..SenseBody::default()
    };
    // A few cycles so that tracks and counters exist.
    for time in 97..100 {
        sb.time = time;
        w.handle_sense_body(&sb);
        w.handle_see(&See {
            time,
            ..see.clone()
        });
        w.handle_think();
        w.update_before_decision();
        w.commands_sent(&Commands::new());
    }
    sb.time = 100;
    (w, sb, see)
}

/// One cycle's world update: sense_body, the full see, and the decision tables
/// (interception estimates of all 22 players, offside line).
#[divan::bench]
fn world_update_full_see(bencher: divan::Bencher) {
    let (w, sb, see) = setup();
    assert!(w.players().count() >= 10, "{} players", w.players().count());
    bencher
        .with_inputs(|| w.clone())
        .bench_local_values(|mut w| {
            w.handle_sense_body(&sb);
            w.handle_see(&see);
            w.update_before_decision();
            w
        });
}

/// Parsing and localizing only.
#[divan::bench]
fn localize_full_see(bencher: divan::Bencher) {
    let (_, _, see) = setup();
    let sensor = agents::world::sensor::VisualSensor::parse(&see, "Alpha");
    bencher
        .bench_local(|| agents::world::localize::localize(divan::black_box(&sensor), 0.01, None));
}

/// My analytic interception.
#[divan::bench]
fn intercept_plan(bencher: divan::Bencher) {
    let (mut w, sb, see) = setup();
    w.handle_sense_body(&sb);
    w.handle_see(&see);
    w.update_before_decision();
    bencher.bench_local(|| Intercept::new().plan(divan::black_box(&w)));
}

/// The whole per-cycle work of a player about to kick: world update, interception, a
/// kick plan (the worst case: a 3-kick search with the ball behind) and the neck.
#[divan::bench]
fn cycle_with_multi_kick(bencher: divan::Bencher) {
    let (w, sb, see) = setup();
    bencher
        .with_inputs(|| w.clone())
        .bench_local_values(|mut w| {
            w.handle_sense_body(&sb);
            w.handle_see(&see);
            w.update_before_decision();
            let me = w.me().pos;
            let body = w.me().body;
            w.set_ball(Some(BallState::new(
                me + polar(0.9, body + 170.0),
                v2(0.3, 0.2),
            )));
            let i = Intercept::new().plan(&w);
            let k = KickTo::new(v2(50.0, 0.0), KickSpeed::Max).plan(&w);
            let mut c = Commands::new();
            if let Some(p) = k {
                let _ = c.set_body(p.first);
            }
            let n = NeckControl::new().decide(&w, &c);
            (i, n)
        });
}
