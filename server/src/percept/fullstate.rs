//! `(fullstate T ...)` for players of a side with `fullstate_l` / `fullstate_r`
//! (rcssserver `FullStateSenderPlayerV13`/`V18`, `SerializerPlayerStdv13/v14/v18`).
//!
//! `(fullstate T (pmode MODE) (vmode QUALITY WIDTH) (count KICK DASH TURN CATCH MOVE
//! TURN_NECK CHANGE_VIEW SAY [CHANGE_FOCUS]) (arm (movable N) (expires N) (target D DIR)
//! (count N)) (score OURS THEIRS) ((b) X Y VX VY) ((p l|r UNUM [g] TYPE) X Y VX VY BODY
//! NECK [FOCUS_DIST FOCUS_DIR] [ARM_DIST ARM_DIR] (stamina S E R C) [t|k]) ...)`:
//! exact values printed with `%g`; body and neck in degrees (`Rad2Deg`, unrounded); the
//! other players' arm direction is printed in radians, as rcssserver does
//! (`serializeFSPlayerArm` gets `getHead()` unconverted); a free kick after a goalie
//! catch is shown as `goalie_catch_ball_l|r`.

use bridge::num::{write_g6, write_int};
use bridge::types::{PlayMode, Side};

use super::body::BodyState;
use super::geom::{normalize_angle, rad2deg, rad2ideg_round};
use super::see::{Body, SeenPlayer};

/// One player of the full state.
#[derive(Debug, Clone, Copy)]
pub struct FsPlayer<'a> {
    pub seen: &'a SeenPlayer,
    pub body: &'a BodyState,
    pub type_id: i32,
}

/// What the message needs besides the players.
#[derive(Debug, Clone, Copy)]
pub struct FsContext<'a> {
    pub time: u32,
    pub play_mode: PlayMode,
    /// A goalie holds the ball (the `free_kick_*` shows as `goalie_catch_ball_*`).
    pub ball_caught: bool,
    /// Goals of the left and right team.
    pub score: (u32, u32),
    pub ball: Body,
    pub players: &'a [FsPlayer<'a>],
}

/// Append the full state for `me` (a client of protocol `version`) to `out`.
pub fn write_fullstate(
    ctx: &FsContext<'_>,
    me: &FsPlayer<'_>,
    side: Side,
    version: u32,
    out: &mut Vec<u8>,
) {
    out.extend_from_slice(b"(fullstate ");
    write_int(out, i64::from(ctx.time));
    out.extend_from_slice(b" (pmode ");
    let mode = match (ctx.play_mode, ctx.ball_caught) {
        (PlayMode::FreeKickL, true) => "goalie_catch_ball_l",
        (PlayMode::FreeKickR, true) => "goalie_catch_ball_r",
        (pm, _) => pm.as_str(),
    };
    out.extend_from_slice(mode.as_bytes());
    out.extend_from_slice(b") (vmode ");
    out.extend_from_slice(me.body.view_quality.as_str().as_bytes());
    out.push(b' ');
    out.extend_from_slice(me.body.view_width.as_str().as_bytes());
    out.push(b')');
    let c = &me.body.counts;
    out.extend_from_slice(b" (count");
    let all = [
        c.kick,
        c.dash,
        c.turn,
        c.catch,
        c.r#move,
        c.turn_neck,
        c.change_view,
        c.say,
        c.change_focus,
    ];
    // v18+ adds the change_focus count (`SerializerPlayerStdv18::serializeFSCounts`).
    let counts = if version >= 18 { &all[..] } else { &all[..8] };
    for &n in counts {
        out.push(b' ');
        write_int(out, i64::from(n));
    }
    out.push(b')');
    let head = me.body.body + me.body.neck;
    let (tdist, tdir) = match me.body.arm_target {
        Some(t) if me.body.arm_expires > 0 => {
            let d = t.minus(me.body.pos);
            (d.r(), rad2ideg_round(normalize_angle(d.th() - head)))
        }
        _ => (0.0, 0),
    };
    out.extend_from_slice(b" (arm (movable ");
    write_int(out, i64::from(me.body.arm_movable));
    out.extend_from_slice(b") (expires ");
    write_int(out, i64::from(me.body.arm_expires));
    out.extend_from_slice(b") (target ");
    write_g6(out, tdist);
    out.push(b' ');
    write_int(out, i64::from(tdir));
    out.extend_from_slice(b") (count ");
    write_int(out, i64::from(c.pointto));
    out.extend_from_slice(b"))");
    let (ours, theirs) = match side {
        Side::Left => ctx.score,
        Side::Right => (ctx.score.1, ctx.score.0),
    };
    out.extend_from_slice(b" (score ");
    write_int(out, i64::from(ours));
    out.push(b' ');
    write_int(out, i64::from(theirs));
    out.extend_from_slice(b") ((b)");
    for v in [
        ctx.ball.pos.x,
        ctx.ball.pos.y,
        ctx.ball.vel.x,
        ctx.ball.vel.y,
    ] {
        out.push(b' ');
        write_g6(out, v);
    }
    out.push(b')');
    for p in ctx.players {
        let s = p.seen;
        out.extend_from_slice(b" ((p ");
        out.extend_from_slice(s.side.as_str().as_bytes());
        out.push(b' ');
        write_int(out, i64::from(s.unum));
        if s.goalie {
            out.extend_from_slice(b" g");
        }
        out.push(b' ');
        write_int(out, i64::from(p.type_id));
        out.push(b')');
        for v in [
            s.pos.x,
            s.pos.y,
            s.vel.x,
            s.vel.y,
            rad2deg(s.body),
            rad2deg(s.neck),
        ] {
            out.push(b' ');
            write_g6(out, v);
        }
        if version >= 18 {
            out.push(b' ');
            write_g6(out, p.body.focus_point.0);
            out.push(b' ');
            write_g6(out, rad2deg(p.body.focus_point.1));
        }
        if let Some(t) = s.point_target {
            let d = t.minus(s.pos);
            out.push(b' ');
            write_g6(out, d.r());
            out.push(b' ');
            write_g6(out, normalize_angle(d.th() - (s.body + s.neck)));
        }
        out.extend_from_slice(b" (stamina ");
        for (k, v) in [
            p.body.stamina,
            p.body.effort,
            p.body.recovery,
            p.body.capacity,
        ]
        .into_iter()
        .enumerate()
        {
            if k > 0 {
                out.push(b' ');
            }
            write_g6(out, v);
        }
        out.push(b')');
        if s.tackling {
            out.extend_from_slice(b" t");
        } else if s.kicking {
            out.extend_from_slice(b" k");
        }
        out.push(b')');
    }
    out.push(b')');
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percept::body::Counts;
    use crate::percept::geom::Vec2;
    use bridge::body::{Collision, Focus, Foul};
    use bridge::types::{ViewQuality, ViewWidth};

    #[test]
    fn layout() {
        let seen = SeenPlayer {
            side: Side::Right,
            unum: 1,
            goalie: true,
            pos: Vec2::new(50.0, 0.0),
            vel: Vec2::ZERO,
            body: std::f64::consts::PI,
            neck: 0.0,
            point_target: None,
            kicking: true,
            tackling: false,
            foul_charged: false,
        };
        let body = BodyState {
            view_quality: ViewQuality::High,
            view_width: ViewWidth::Normal,
            stamina: 8000.0,
            effort: 1.0,
            recovery: 1.0,
            capacity: 130600.0,
            pos: seen.pos,
            vel: Vec2::ZERO,
            body: seen.body,
            neck: 0.0,
            counts: Counts {
                kick: 2,
                ..Counts::default()
            },
            arm_movable: 0,
            arm_expires: 0,
            arm_target: None,
            focus: Focus::default(),
            tackle_expires: 0,
            collision: Collision::default(),
            foul: Foul::default(),
            focus_point: (0.0, 0.0),
        };
        let me = FsPlayer {
            seen: &seen,
            body: &body,
            type_id: 0,
        };
        let ctx = FsContext {
            time: 7,
            play_mode: PlayMode::FreeKickR,
            ball_caught: true,
            score: (1, 0),
            ball: Body::default(),
            players: &[me],
        };
        let mut out = Vec::new();
        write_fullstate(&ctx, &me, Side::Right, 15, &mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "(fullstate 7 (pmode goalie_catch_ball_r) (vmode high normal) (count 2 0 0 0 0 0 0 0) \
             (arm (movable 0) (expires 0) (target 0 0) (count 0)) (score 0 1) ((b) 0 0 0 0) \
             ((p r 1 g 0) 50 0 0 0 180 0 (stamina 8000 1 1 130600) k))"
        );
    }
}
