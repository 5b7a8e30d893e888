//! `sense_body` (rcssserver `bodysender.cpp`, `BodySenderPlayerV18`/`V19`).
//!
//! Speed is `Quantize(|v|, 0.01)` with its direction relative to the head, head angle
//! and directions are `Rad2IDegRound`; v18+ adds `change_focus` and `focus_point`.

use bridge::body::{Arm, Collision, Focus, Foul, SenseBody, Tackle};
use bridge::types::{ViewQuality, ViewWidth};

use super::geom::{Vec2, normalize_angle, quantize, rad2deg, rad2ideg};

/// A player's own state, as `sense_body` reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyState {
    pub view_quality: ViewQuality,
    pub view_width: ViewWidth,
    pub stamina: f64,
    pub effort: f64,
    /// Recovery (not in `sense_body`; `fullstate` has it).
    pub recovery: f64,
    pub capacity: f64,
    pub pos: Vec2,
    pub vel: Vec2,
    /// Global body direction (radians).
    pub body: f64,
    /// Neck angle relative to the body (radians).
    pub neck: f64,
    pub counts: Counts,
    /// Cycles until the arm may point again, cycles until it stops pointing, and its
    /// target (global point).
    pub arm_movable: u32,
    pub arm_expires: u32,
    pub arm_target: Option<Vec2>,
    pub focus: Focus,
    pub tackle_expires: u32,
    pub collision: Collision,
    pub foul: Foul,
    /// Focus distance (m) and direction relative to the head (radians), v18+.
    pub focus_point: (f64, f64),
}

/// The command counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counts {
    pub kick: u32,
    pub dash: u32,
    pub turn: u32,
    pub say: u32,
    pub turn_neck: u32,
    pub catch: u32,
    pub r#move: u32,
    pub change_view: u32,
    pub change_focus: u32,
    pub pointto: u32,
    pub tackle: u32,
}

/// Fill `out` for a client of protocol `version`.
pub fn sense_body(s: &BodyState, time: u32, version: u32, out: &mut SenseBody) {
    let head = s.body + s.neck;
    let speed = quantize(s.vel.r(), 0.01);
    // bodysender.cpp cuts these toward zero (`Rad2IDeg`, `(int)state.head()`).
    let speed_dir = rad2ideg(normalize_angle(s.vel.th() - head));
    let (tdist, tdir) = match s.arm_target {
        Some(t) if s.arm_expires > 0 => {
            let d = t.minus(s.pos);
            (
                quantize(d.r(), 0.01),
                f64::from(rad2ideg(normalize_angle(d.th() - head))),
            )
        }
        _ => (0.0, 0.0),
    };
    *out = SenseBody {
        time,
        view_quality: s.view_quality,
        view_width: s.view_width,
        stamina: s.stamina,
        effort: s.effort,
        capacity: s.capacity,
        speed: (speed, f64::from(speed_dir)),
        head_angle: f64::from(rad2ideg(s.neck)),
        kick: s.counts.kick,
        dash: s.counts.dash,
        turn: s.counts.turn,
        say: s.counts.say,
        turn_neck: s.counts.turn_neck,
        catch: s.counts.catch,
        r#move: s.counts.r#move,
        change_view: s.counts.change_view,
        change_focus: (version >= 18).then_some(s.counts.change_focus),
        arm: Arm {
            movable: s.arm_movable,
            expires: s.arm_expires,
            target: (tdist, tdir),
            count: s.counts.pointto,
        },
        focus: s.focus,
        tackle: Tackle {
            expires: s.tackle_expires,
            count: s.counts.tackle,
        },
        collision: s.collision,
        foul: s.foul,
        // `SerializerPlayerStdv18::serializeFocusPoint`: the magnitude and
        // `Rad2Deg` of the head-relative focus vector, unrounded.
        focus_point: (version >= 18).then(|| (s.focus_point.0, rad2deg(s.focus_point.1))),
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use bridge::ServerMessage;

    fn state() -> BodyState {
        BodyState {
            view_quality: ViewQuality::High,
            view_width: ViewWidth::Normal,
            stamina: 8000.0,
            effort: 1.0,
            recovery: 1.0,
            capacity: 130600.0,
            pos: Vec2::new(-10.0, 0.0),
            vel: Vec2::ZERO,
            body: super::super::geom::deg2rad(32.4),
            neck: 0.0,
            counts: Counts {
                turn: 1,
                r#move: 1,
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
        }
    }

    #[test]
    fn matches_the_p19_line_after_a_turn() {
        let mut sb = SenseBody::default();
        sense_body(&state(), 0, 19, &mut sb);
        let mut out = Vec::new();
        ServerMessage::SenseBody(Box::new(sb.clone())).encode(&mut out);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "(sense_body 0 (view_mode high normal) (stamina 8000 1 130600) (speed 0 -32) \
             (head_angle 0) (kick 0) (dash 0) (turn 1) (say 0) (turn_neck 0) (catch 0) (move 1) \
             (change_view 0) (change_focus 0) (arm (movable 0) (expires 0) (target 0 0) (count 0)) \
             (focus (target none) (count 0)) (tackle (expires 0) (count 0)) (collision none) \
             (foul (charged 0) (card none)) (focus_point 0 0))"
        );
        sense_body(&state(), 0, 15, &mut sb);
        assert_eq!(sb.change_focus, None);
        assert_eq!(sb.focus_point, None);
    }
}
