//! The player's `see` (rcssserver `VisualSenderPlayerV1`..`V18`,
//! `visualsenderplayer.cpp`, and `SerializerPlayerStdv13` for the wire layout).
//!
//! Order: the 55 landmarks in rcssserver's field order, then the ball, then the other
//! players in the stadium's order, then at most one line (two when the viewer is off
//! the pitch). Objects in the view cone (`|dir| < visible_angle / 2`) and within the
//! player type's `*_max_observation_length` get their name and quantized distance;
//! objects behind but within `visible_distance` get the close names `(F)`, `(G)`,
//! `(B)`, `(P)` with distance and direction only. Change values are dropped with
//! probability `(d - *_far_length) / (*_too_far_length - *_far_length)`; far players
//! lose their unum and then their team name the same way.

use bridge::field::Line;
use bridge::field::{Landmark, PITCH_HALF_LENGTH, PITCH_HALF_WIDTH};
use bridge::params::PlayerTypeTraits;
use bridge::see::{ActionFlags, ObjectName, See, SeenObject};
use bridge::types::Side;
use compact_str::CompactString;

use super::geom::{Vec2, normalize_angle, rad2ideg_round};
use super::observe::{Model, line_dist};
use super::rng::Rng;

/// A ball (or any movable object) as the percepts need it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    pub pos: Vec2,
    pub vel: Vec2,
}

/// Another player on the field, as a viewer may see it.
#[derive(Debug, Clone, PartialEq)]
pub struct SeenPlayer {
    pub side: Side,
    pub unum: u8,
    pub goalie: bool,
    pub pos: Vec2,
    pub vel: Vec2,
    /// Global body direction (radians).
    pub body: f64,
    /// Neck angle relative to the body (radians).
    pub neck: f64,
    /// The arm's target (global point) while the arm points (`pointto`, not expired).
    pub point_target: Option<Vec2>,
    /// Kicked in this cycle (`k`).
    pub kicking: bool,
    /// Tackling (`t`, takes precedence over `k`).
    pub tackling: bool,
    /// Foul-charged (`f`).
    pub foul_charged: bool,
}

/// The far-length and noise parameters of the viewer's player type (v18+ fields of
/// `player_type`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservationLengths {
    pub unum_far: f64,
    pub unum_too_far: f64,
    pub team_far: f64,
    pub team_too_far: f64,
    pub player_max: f64,
    pub ball_vel_far: f64,
    pub ball_vel_too_far: f64,
    pub ball_max: f64,
    pub flag_chg_far: f64,
    pub flag_chg_too_far: f64,
    pub flag_max: f64,
}

impl ObservationLengths {
    pub fn of(t: &PlayerTypeTraits) -> ObservationLengths {
        ObservationLengths {
            unum_far: t.unum_far_length,
            unum_too_far: t.unum_too_far_length,
            team_far: t.team_far_length,
            team_too_far: t.team_too_far_length,
            player_max: t.player_max_observation_length,
            ball_vel_far: t.ball_vel_far_length,
            ball_vel_too_far: t.ball_vel_too_far_length,
            ball_max: t.ball_max_observation_length,
            flag_chg_far: t.flag_chg_far_length,
            flag_chg_too_far: t.flag_chg_too_far_length,
            flag_max: t.flag_max_observation_length,
        }
    }
}

/// `(d - far) / (too_far - far)`: the probability to drop a detail.
#[inline]
fn drop_prob(d: f64, far: f64, too_far: f64) -> f64 {
    (d - far) / (too_far - far)
}

/// The player who sees.
#[derive(Debug, Clone, PartialEq)]
pub struct Viewer {
    pub side: Side,
    pub unum: u8,
    pub pos: Vec2,
    pub vel: Vec2,
    /// Global body direction (radians, `angleBodyCommitted`).
    pub body: f64,
    /// Neck angle relative to the body (radians, `angleNeckCommitted`).
    pub neck: f64,
    /// The current visible angle (radians), see [`super::view::visible_angle`].
    pub visible_angle: f64,
    pub model: Model,
    /// The point distances are blended with: the player's focus point for v18+, the
    /// viewer's own position otherwise (which makes the blend rcssserver's classic
    /// `calcQuantDist`, as the p15 fixture confirms).
    pub focus_point: Vec2,
    pub lengths: ObservationLengths,
    /// `quantize_step_l`: lines are always log-quantized with it, even with
    /// gaussian_see (`serializeHighLine`).
    pub line_qstep: f64,
}

/// Everything else a see needs.
#[derive(Debug, Clone, Copy)]
pub struct VisualWorld<'a> {
    pub time: u32,
    pub ball: Body,
    /// Every enabled player, in the stadium's order (the viewer among them is skipped).
    pub players: &'a [SeenPlayer],
    /// Team names by side (`[left, right]`).
    pub team_names: [&'a str; 2],
    /// `fixed_teamname_l/r`: the name opponents are shown with, when set.
    pub fixed_names: [&'a str; 2],
    /// `visible_distance` (m).
    pub visible_distance: f64,
}

fn side_index(s: Side) -> usize {
    match s {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl Viewer {
    #[inline]
    fn head(&self) -> f64 {
        self.body + self.neck
    }

    /// `calcRadDir`: direction of `p` relative to the head, in [-pi, pi].
    #[inline]
    fn rad_dir(&self, p: Vec2) -> f64 {
        normalize_angle(normalize_angle(p.minus(self.pos).th() - self.body) - self.neck)
    }

    #[inline]
    fn in_cone(&self, ang: f64) -> bool {
        ang.abs() < self.visible_angle * 0.5
    }
}

/// Fill `out` with what `viewer` sees in `world`. `out` is cleared first; its
/// allocation is reused.
pub fn build_see(viewer: &Viewer, world: &VisualWorld<'_>, rng: &mut Rng, out: &mut See) {
    out.time = world.time;
    out.objects.clear();
    let vd = world.visible_distance;
    let fp = viewer.focus_point;

    // Flags and goals (`sendHighFlag`).
    for &lm in Landmark::ALL {
        let (x, y) = lm.position();
        let p = Vec2::new(x, y);
        let ang = viewer.rad_dir(p);
        let actual = viewer.pos.dist(p);
        let noisy = viewer.model.dist_landmark(actual, p.dist(fp), rng);
        if viewer.in_cone(ang) && actual < viewer.lengths.flag_max {
            let l = &viewer.lengths;
            let change = if rng.decide(drop_prob(noisy, l.flag_chg_far, l.flag_chg_too_far)) {
                None
            } else {
                Some(
                    viewer
                        .model
                        .vel(Vec2::ZERO, p, viewer.pos, viewer.vel, actual, noisy),
                )
            };
            out.objects
                .push(obj(ObjectName::Landmark(lm), noisy, ang, change));
        } else if actual <= vd {
            let name = if lm.is_goal() {
                ObjectName::CloseGoal
            } else {
                ObjectName::CloseFlag
            };
            out.objects.push(obj(name, noisy, ang, None));
        }
    }

    // The ball (`sendHighBall`).
    {
        let b = world.ball;
        let ang = viewer.rad_dir(b.pos);
        let actual = viewer.pos.dist(b.pos);
        let noisy = viewer.model.dist(actual, b.pos.dist(fp), rng);
        if viewer.in_cone(ang) && actual < viewer.lengths.ball_max {
            let l = &viewer.lengths;
            let change = if rng.decide(drop_prob(noisy, l.ball_vel_far, l.ball_vel_too_far)) {
                None
            } else {
                Some(
                    viewer
                        .model
                        .vel(b.vel, b.pos, viewer.pos, viewer.vel, actual, noisy),
                )
            };
            out.objects.push(obj(ObjectName::Ball, noisy, ang, change));
        } else if actual <= vd {
            out.objects
                .push(obj(ObjectName::CloseBall, noisy, ang, None));
        }
    }

    // Players (`sendHighPlayer`).
    for p in world.players {
        if p.side == viewer.side && p.unum == viewer.unum {
            continue;
        }
        let ang = viewer.rad_dir(p.pos);
        let actual = viewer.pos.dist(p.pos);
        let noisy = viewer.model.dist(actual, p.pos.dist(fp), rng);
        if viewer.in_cone(ang) && actual < viewer.lengths.player_max {
            let l = &viewer.lengths;
            let flags = ActionFlags {
                tackle: p.tackling,
                kick: p.kicking && !p.tackling,
                foul: p.foul_charged,
            };
            let team_name = if p.side == viewer.side {
                world.team_names[side_index(p.side)]
            } else {
                let fixed = world.fixed_names[side_index(p.side)];
                if fixed.is_empty() {
                    world.team_names[side_index(p.side)]
                } else {
                    fixed
                }
            };
            if rng.decide(drop_prob(noisy, l.team_far, l.team_too_far)) {
                // No team: `(p) DIST DIR`, nothing else.
                out.objects.push(SeenObject {
                    name: ObjectName::Player {
                        team: None,
                        unum: None,
                        goalie: false,
                    },
                    dist: Some(noisy),
                    dir: f64::from(rad2ideg_round(ang)),
                    change: None,
                    body_head: None,
                    point_dir: None,
                    flags: ActionFlags::default(),
                });
                continue;
            }
            let point_dir = p.point_target.map(|t| point_dir(viewer, p, t, rng));
            if rng.decide(drop_prob(noisy, l.unum_far, l.unum_too_far)) {
                out.objects.push(SeenObject {
                    name: ObjectName::Player {
                        team: Some(CompactString::from(team_name)),
                        unum: None,
                        goalie: false,
                    },
                    dist: Some(noisy),
                    dir: f64::from(rad2ideg_round(ang)),
                    change: None,
                    body_head: None,
                    point_dir,
                    flags,
                });
            } else {
                let change = viewer
                    .model
                    .vel(p.vel, p.pos, viewer.pos, viewer.vel, actual, noisy);
                let head = viewer.head();
                let body_dir = rad2ideg_round(normalize_angle(p.body - head));
                let head_dir = rad2ideg_round(normalize_angle(p.body + p.neck - head));
                out.objects.push(SeenObject {
                    name: ObjectName::Player {
                        team: Some(CompactString::from(team_name)),
                        unum: Some(p.unum),
                        goalie: p.goalie,
                    },
                    dist: Some(noisy),
                    dir: f64::from(rad2ideg_round(ang)),
                    change: Some(change),
                    body_head: Some((f64::from(body_dir), f64::from(head_dir))),
                    point_dir,
                    flags,
                });
            }
        } else if actual <= vd {
            out.objects
                .push(obj(ObjectName::ClosePlayer, noisy, ang, None));
        }
    }

    push_lines(viewer, out);
}

fn obj(name: ObjectName, dist: f64, ang: f64, change: Option<(f64, f64)>) -> SeenObject {
    SeenObject {
        name,
        dist: Some(dist),
        dir: f64::from(rad2ideg_round(ang)),
        change,
        body_head: None,
        point_dir: None,
        flags: ActionFlags::default(),
    }
}

/// `VisualSenderPlayerV8::calcPointDir`: the arm's direction relative to the viewer's
/// head, with normal noise whose sigma grows with `(dist / team_too_far_length)^4`
/// from 1.25 to 180 degrees.
fn point_dir(viewer: &Viewer, p: &SeenPlayer, target: Vec2, rng: &mut Rng) -> f64 {
    let head = p.body + p.neck;
    let rel = normalize_angle(target.minus(p.pos).th() - head);
    let dir = rel + head - viewer.head();
    let mut sigma = (viewer.pos.dist(p.pos) / viewer.lengths.team_too_far).powi(4);
    let min_noise = super::geom::deg2rad(2.5) * 0.5;
    sigma *= std::f64::consts::PI - min_noise;
    sigma += min_noise;
    f64::from(rad2ideg_round(normalize_angle(rng.normal(dir, sigma))))
}

/// `sendLines`/`sendLine`: the lines the line of sight crosses.
fn push_lines(viewer: &Viewer, out: &mut See) {
    let on_pitch = viewer.pos.x.abs() < PITCH_HALF_LENGTH && viewer.pos.y.abs() < PITCH_HALF_WIDTH;
    let max = if on_pitch { 1 } else { 2 };
    let mut count = 0;
    for line in Line::ALL {
        if count >= max {
            break;
        }
        if let Some(o) = see_line(viewer, line) {
            out.objects.push(o);
            count += 1;
        }
    }
}

fn see_line(v: &Viewer, line: Line) -> Option<SeenObject> {
    use std::f64::consts::PI;
    let (normal, p2l, start, stop, vert) = match line {
        Line::Left => {
            let at = -PITCH_HALF_LENGTH;
            let n = if v.pos.x < at { 0.0 } else { PI };
            (n, at - v.pos.x, -PITCH_HALF_WIDTH, PITCH_HALF_WIDTH, true)
        }
        Line::Right => {
            let at = PITCH_HALF_LENGTH;
            let n = if v.pos.x > at { PI } else { 0.0 };
            (n, at - v.pos.x, -PITCH_HALF_WIDTH, PITCH_HALF_WIDTH, true)
        }
        Line::Top => {
            let at = -PITCH_HALF_WIDTH;
            let n = if v.pos.y < at { PI * 0.5 } else { -PI * 0.5 };
            (
                n,
                at - v.pos.y,
                -PITCH_HALF_LENGTH,
                PITCH_HALF_LENGTH,
                false,
            )
        }
        Line::Bottom => {
            let at = PITCH_HALF_WIDTH;
            let n = if v.pos.y > at { -PI * 0.5 } else { PI * 0.5 };
            (
                n,
                at - v.pos.y,
                -PITCH_HALF_LENGTH,
                PITCH_HALF_LENGTH,
                false,
            )
        }
    };
    let sight = normalize_angle(normal - v.body - v.neck);
    if sight.abs() >= PI * 0.5 {
        return None;
    }
    let off = p2l * sight.tan();
    let at = if vert { v.pos.y - off } else { off + v.pos.x };
    if at < start || at > stop {
        return None;
    }
    let dir = if sight > 0.0 {
        sight - PI * 0.5
    } else {
        sight + PI * 0.5
    };
    let qstep = v.line_qstep;
    Some(SeenObject {
        name: ObjectName::Line(line),
        dist: Some(line_dist(sight, p2l, qstep)),
        dir: f64::from(rad2ideg_round(dir)),
        change: None,
        body_head: None,
        point_dir: None,
        flags: ActionFlags::default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percept::observe::Model;
    use crate::percept::view::visible_angle;
    use bridge::ServerMessage;
    use bridge::params::ServerParams;
    use bridge::types::ViewWidth;

    fn fixture_sees(file: &str) -> Vec<See> {
        let path = format!(
            "{}/../../shared/fixtures/rcssserver/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read(path).expect("fixture");
        bridge::transcript::parse(&text)
            .unwrap()
            .into_iter()
            .filter(|l| l.payload.starts_with(b"(see "))
            .filter_map(|l| match ServerMessage::decode(&l.payload).ok()?.message {
                ServerMessage::See(s) => Some(s),
                _ => None,
            })
            .collect()
    }

    fn viewer(pos: Vec2, synch_see: bool, focus: Vec2) -> Viewer {
        let p = ServerParams::default();
        Viewer {
            side: Side::Left,
            unum: 1,
            pos,
            vel: Vec2::ZERO,
            body: 0.0,
            neck: 0.0,
            visible_angle: visible_angle(&p, ViewWidth::Normal, synch_see),
            model: Model::Quantize {
                dist_qstep: 0.1,
                land_qstep: 0.01,
            },
            focus_point: focus,
            lengths: ObservationLengths::of(&PlayerTypeTraits::default()),
            line_qstep: 0.01,
        }
    }

    fn world() -> VisualWorld<'static> {
        VisualWorld {
            time: 0,
            ball: Body::default(),
            players: &[],
            team_names: ["Alpha", ""],
            fixed_names: ["", ""],
            visible_distance: 3.0,
        }
    }

    /// Same objects, same distances and directions; change values compared where both
    /// have them (their presence is random between 20 and 40 m).
    fn assert_same(ours: &See, theirs: &See) {
        let names = |s: &See| s.objects.iter().map(|o| o.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(ours), names(theirs));
        let g = |v: f64| {
            let mut o = Vec::new();
            bridge::num::write_g6(&mut o, v);
            String::from_utf8(o).unwrap()
        };
        for (a, b) in ours.objects.iter().zip(&theirs.objects) {
            assert_eq!(
                (g(a.dist.unwrap()), g(a.dir)),
                (g(b.dist.unwrap()), g(b.dir)),
                "{:?}",
                a.name
            );
            if let (Some(x), Some(y)) = (a.change, b.change) {
                assert_eq!((g(x.0), g(x.1)), (g(y.0), g(y.1)), "{:?}", a.name);
            }
            let d = b.dist.unwrap();
            if !(20.0..40.0).contains(&d) {
                assert_eq!(a.change.is_some(), b.change.is_some(), "{:?}", a.name);
            }
        }
    }

    #[test]
    fn reproduces_the_first_p19_see() {
        let sees = fixture_sees("p19_single.player.txt");
        let p = Vec2::new(-3.0, -37.0);
        let mut out = See {
            time: 0,
            objects: Vec::new(),
        };
        build_see(&viewer(p, true, p), &world(), &mut Rng::new(1), &mut out);
        assert_same(&out, &sees[0]);
        // After (move -10 0): the player stands at (-10, 0), looking at the centre.
        let p = Vec2::new(-10.0, 0.0);
        build_see(&viewer(p, true, p), &world(), &mut Rng::new(1), &mut out);
        assert_same(&out, &sees[1]);
    }

    #[test]
    fn v15_sees_use_the_narrower_cone() {
        let sees = fixture_sees("p15_single.player.txt");
        let p = Vec2::new(-3.0, -37.0);
        let mut out = See {
            time: 0,
            objects: Vec::new(),
        };
        build_see(&viewer(p, false, p), &world(), &mut Rng::new(1), &mut out);
        assert_same(&out, &sees[0]);
    }
}
