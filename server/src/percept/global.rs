//! The coach's and trainer's exact view: `see_global` and `(ok look ...)` (rcssserver
//! `visualsendercoach.cpp`), and the players' `fullstate` (`fullstatesender.cpp`).
//!
//! Positions and velocities are printed as they are (`%g`); body and neck angles as
//! `Rad2IDegRound`, the neck relative to the body; a pointing arm adds its global
//! direction, then `t`/`k`/`f`.

use bridge::see::{ActionFlags, GlobalObject, GlobalPlayer, SeeGlobal};
use bridge::types::Side;
use compact_str::CompactString;

use super::geom::{normalize_angle, rad2ideg_round};
use super::see::{Body, SeenPlayer};

/// Fill `out` with the global view at `time`. `team_names` by side.
pub fn see_global(
    time: u32,
    ball: &Body,
    players: &[SeenPlayer],
    team_names: [&str; 2],
    out: &mut SeeGlobal,
) {
    out.time = time;
    out.objects.clear();
    out.objects.push(GlobalObject::Goal {
        side: Side::Right,
        pos: (52.5, 0.0),
    });
    out.objects.push(GlobalObject::Goal {
        side: Side::Left,
        pos: (-52.5, 0.0),
    });
    out.objects.push(GlobalObject::Ball {
        pos: (ball.pos.x, ball.pos.y),
        vel: (ball.vel.x, ball.vel.y),
    });
    for p in players {
        let team = team_names[match p.side {
            Side::Left => 0,
            Side::Right => 1,
        }];
        out.objects.push(GlobalObject::Player(GlobalPlayer {
            team: CompactString::from(team),
            unum: p.unum,
            goalie: p.goalie,
            pos: (p.pos.x, p.pos.y),
            vel: (p.vel.x, p.vel.y),
            body: f64::from(rad2ideg_round(p.body)),
            neck: f64::from(rad2ideg_round(p.neck)),
            point_dir: p
                .point_target
                .map(|t| f64::from(rad2ideg_round(normalize_angle(t.minus(p.pos).th())))),
            flags: ActionFlags {
                tackle: p.tackling,
                kick: p.kicking && !p.tackling,
                foul: p.foul_charged,
            },
        }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percept::geom::Vec2;
    use bridge::ServerMessage;

    #[test]
    fn matches_the_trainer_fixture_format() {
        let players = [SeenPlayer {
            side: Side::Left,
            unum: 2,
            goalie: false,
            pos: Vec2::new(-10.0, -5.0),
            vel: Vec2::ZERO,
            body: 0.0,
            neck: 0.0,
            point_target: Some(Vec2::new(
                -10.0 + 20.0 * 30f64.to_radians().cos(),
                -5.0 + 20.0 * 30f64.to_radians().sin(),
            )),
            kicking: false,
            tackling: false,
            foul_charged: false,
        }];
        let mut g = SeeGlobal {
            time: 0,
            objects: Vec::new(),
        };
        see_global(0, &Body::default(), &players, ["Alpha", "Beta"], &mut g);
        let mut out = Vec::new();
        ServerMessage::SeeGlobal(g).encode(&mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "(see_global 0 ((g r) 52.5 0) ((g l) -52.5 0) ((b) 0 0 0 0) ((p \"Alpha\" 2) -10 -5 0 0 0 0 30))"
        );
    }
}
