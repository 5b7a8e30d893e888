//! `(fullstate T ...)`: the exact state a player gets each cycle with `fullstate_l/r`.
//!
//! rcssserver `FullStateSenderPlayerV13`/`V18` (`serializerplayerstdv13/v14/v18.cpp`):
//! `(fullstate T (pmode MODE) (vmode QUALITY WIDTH) (count KICK DASH TURN CATCH MOVE
//! TURN_NECK CHANGE_VIEW SAY [CHANGE_FOCUS]) (arm (movable N) (expires N) (target D DIR)
//! (count N)) (score OURS THEIRS) ((b) X Y VX VY) ((p l|r UNUM [g] TYPE) X Y VX VY BODY
//! NECK [...] (stamina S E R C) [t|k]) ...)`. After the neck a player entry carries, for
//! v18+, its focus distance and direction, then its arm's distance and direction if it
//! points (earlier versions: the arm only); they are kept in order as `extra`.

use serde::{Deserialize, Serialize};

use crate::body::Arm;
use crate::error::{ErrorKind, Warning};
use crate::lex::{Lexer, Result};
use crate::num::{write_g6, write_int};
use crate::types::{PlayMode, Side, ViewQuality, ViewWidth};

/// The play mode as fullstate shows it (a goalie's catch shows as
/// `goalie_catch_ball_l|r` instead of the free kick).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FsMode {
    PlayMode(PlayMode),
    GoalieCatchBall(Side),
}

/// One player of the full state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FsPlayer {
    pub side: Side,
    pub unum: u8,
    pub goalie: bool,
    pub type_id: i32,
    pub pos: (f64, f64),
    pub vel: (f64, f64),
    /// Degrees, global.
    pub body: f64,
    /// Degrees, relative to the body.
    pub neck: f64,
    /// The values between the neck and the stamina (see the module doc).
    pub extra: Vec<f64>,
    /// Stamina, effort, recovery, capacity.
    pub stamina: (f64, f64, f64, f64),
    pub tackling: bool,
    pub kicking: bool,
}

/// `(fullstate T ...)`
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fullstate {
    pub time: u32,
    pub mode: FsMode,
    pub view_quality: ViewQuality,
    pub view_width: ViewWidth,
    /// kick, dash, turn, catch, move, turn_neck, change_view, say[, change_focus].
    pub counts: Vec<u32>,
    pub arm: Arm,
    /// Ours, theirs.
    pub score: (u32, u32),
    pub ball: ((f64, f64), (f64, f64)),
    pub players: Vec<FsPlayer>,
}

fn counted(lx: &mut Lexer<'_>, key: &'static str) -> Result<u32> {
    lx.open()?;
    lx.keyword(key)?;
    let v = lx.int_as::<u32>(key)?;
    lx.close()?;
    Ok(v)
}

impl Fullstate {
    pub(crate) fn parse_body(lx: &mut Lexer<'_>, _warnings: &mut [Warning]) -> Result<Fullstate> {
        let time = lx.int_as::<u32>("time")?;
        lx.open()?;
        lx.keyword("pmode")?;
        lx.skip_ws();
        let s = lx.pos;
        let m = lx.atom()?;
        let mode = if let Some(pm) = PlayMode::parse(m) {
            FsMode::PlayMode(pm)
        } else if let Some(side) = m.strip_prefix(b"goalie_catch_ball_").and_then(Side::parse) {
            FsMode::GoalieCatchBall(side)
        } else {
            return Err(lx.err_at(s, ErrorKind::BadValue("play mode")));
        };
        lx.close()?;
        lx.open()?;
        lx.keyword("vmode")?;
        let s = lx.pos;
        let view_quality = ViewQuality::parse(lx.atom()?)
            .ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("view quality")))?;
        let s = lx.pos;
        let view_width = ViewWidth::parse(lx.atom()?)
            .ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("view width")))?;
        lx.close()?;
        lx.open()?;
        lx.keyword("count")?;
        let mut counts = Vec::with_capacity(9);
        while lx.peek_number() {
            counts.push(lx.int_as::<u32>("count")?);
        }
        lx.close()?;
        lx.open()?;
        lx.keyword("arm")?;
        let mut arm = Arm {
            movable: counted(lx, "movable")?,
            expires: counted(lx, "expires")?,
            ..Arm::default()
        };
        lx.open()?;
        lx.keyword("target")?;
        arm.target = (lx.f64("arm distance")?, lx.f64("arm direction")?);
        lx.close()?;
        arm.count = counted(lx, "count")?;
        lx.close()?;
        lx.open()?;
        lx.keyword("score")?;
        let score = (
            lx.int_as::<u32>("our score")?,
            lx.int_as::<u32>("their score")?,
        );
        lx.close()?;
        lx.open()?;
        lx.open()?;
        lx.keyword("b")?;
        lx.close()?;
        let ball = ((lx.f64("x")?, lx.f64("y")?), (lx.f64("vx")?, lx.f64("vy")?));
        lx.close()?;
        let mut players = Vec::with_capacity(22);
        while lx.try_open() {
            lx.open()?;
            lx.keyword("p")?;
            let s = lx.pos;
            let side =
                Side::parse(lx.atom()?).ok_or_else(|| lx.err_at(s, ErrorKind::BadValue("side")))?;
            let unum = lx.int_as::<u8>("unum")?;
            let goalie = if lx.peek() == Some(b'g') {
                lx.keyword("g")?;
                true
            } else {
                false
            };
            let type_id = lx.int_as::<i32>("player type")?;
            lx.close()?;
            let pos = (lx.f64("x")?, lx.f64("y")?);
            let vel = (lx.f64("vx")?, lx.f64("vy")?);
            let body = lx.f64("body")?;
            let neck = lx.f64("neck")?;
            let mut extra = Vec::new();
            while lx.peek_number() {
                if extra.len() >= 8 {
                    return Err(lx.err(ErrorKind::Expected("(stamina ...)")));
                }
                extra.push(lx.f64("player value")?);
            }
            lx.open()?;
            lx.keyword("stamina")?;
            let stamina = (
                lx.f64("stamina")?,
                lx.f64("effort")?,
                lx.f64("recovery")?,
                lx.f64("capacity")?,
            );
            lx.close()?;
            let (mut tackling, mut kicking) = (false, false);
            while let Some(a) = lx.try_atom() {
                match a {
                    b"t" => tackling = true,
                    b"k" => kicking = true,
                    _ => return Err(lx.err(ErrorKind::BadValue("player flag"))),
                }
            }
            lx.close()?;
            players.push(FsPlayer {
                side,
                unum,
                goalie,
                type_id,
                pos,
                vel,
                body,
                neck,
                extra,
                stamina,
                tackling,
                kicking,
            });
        }
        Ok(Fullstate {
            time,
            mode,
            view_quality,
            view_width,
            counts,
            arm,
            score,
            ball,
            players,
        })
    }

    pub fn write(&self, out: &mut Vec<u8>) {
        let sp = |out: &mut Vec<u8>, v: f64| {
            out.push(b' ');
            write_g6(out, v);
        };
        out.extend_from_slice(b"(fullstate ");
        write_int(out, i64::from(self.time));
        out.extend_from_slice(b" (pmode ");
        match self.mode {
            FsMode::PlayMode(pm) => out.extend_from_slice(pm.as_str().as_bytes()),
            FsMode::GoalieCatchBall(side) => {
                out.extend_from_slice(b"goalie_catch_ball_");
                out.extend_from_slice(side.as_str().as_bytes());
            }
        }
        out.extend_from_slice(b") (vmode ");
        out.extend_from_slice(self.view_quality.as_str().as_bytes());
        out.push(b' ');
        out.extend_from_slice(self.view_width.as_str().as_bytes());
        out.extend_from_slice(b") (count");
        for c in &self.counts {
            out.push(b' ');
            write_int(out, i64::from(*c));
        }
        out.extend_from_slice(b") (arm (movable ");
        write_int(out, i64::from(self.arm.movable));
        out.extend_from_slice(b") (expires ");
        write_int(out, i64::from(self.arm.expires));
        out.extend_from_slice(b") (target ");
        write_g6(out, self.arm.target.0);
        sp(out, self.arm.target.1);
        out.extend_from_slice(b") (count ");
        write_int(out, i64::from(self.arm.count));
        out.extend_from_slice(b")) (score ");
        write_int(out, i64::from(self.score.0));
        out.push(b' ');
        write_int(out, i64::from(self.score.1));
        out.extend_from_slice(b") ((b)");
        for v in [self.ball.0.0, self.ball.0.1, self.ball.1.0, self.ball.1.1] {
            sp(out, v);
        }
        out.push(b')');
        for p in &self.players {
            out.extend_from_slice(b" ((p ");
            out.extend_from_slice(p.side.as_str().as_bytes());
            out.push(b' ');
            write_int(out, i64::from(p.unum));
            if p.goalie {
                out.extend_from_slice(b" g");
            }
            out.push(b' ');
            write_int(out, i64::from(p.type_id));
            out.push(b')');
            for v in [p.pos.0, p.pos.1, p.vel.0, p.vel.1, p.body, p.neck] {
                sp(out, v);
            }
            for v in &p.extra {
                sp(out, *v);
            }
            out.extend_from_slice(b" (stamina ");
            write_g6(out, p.stamina.0);
            for v in [p.stamina.1, p.stamina.2, p.stamina.3] {
                sp(out, v);
            }
            out.push(b')');
            if p.tackling {
                out.extend_from_slice(b" t");
            }
            if p.kicking {
                out.extend_from_slice(b" k");
            }
            out.push(b')');
        }
        out.push(b')');
    }
}

#[cfg(test)]
mod tests {
    use crate::ServerMessage;

    #[test]
    fn round_trips_byte_for_byte() {
        for text in [
            // v19: focus point after the neck, then the pointing arm of player 2.
            "(fullstate 12 (pmode play_on) (vmode high normal) (count 1 2 3 0 1 4 2 0 1) (arm (movable 0) (expires 0) (target 0 0) (count 0)) (score 1 0) ((b) 1.5 -2.25 0.3 -0.0125) ((p l 1 g 0) -50 0 0 0 0 0 0 0 (stamina 8000 1 1 130600)) ((p r 2 3) 10.5 -3 0.2 0.1 -179.5 12.25 3.2 -15 20.1 0.5 (stamina 7650.5 0.98 1 129000) k))",
            // v15: no change_focus count, no focus point; a tackling goalie of the other side.
            "(fullstate 300 (pmode goalie_catch_ball_r) (vmode high wide) (count 0 0 0 0 0 0 0 0) (arm (movable 5) (expires 2) (target 12.5 -30) (count 1)) (score 0 2) ((b) 49 0 0 0) ((p r 1 g 0) 49.5 0 0 0 180 0 (stamina 8000 1 1 130600) t))",
        ] {
            let m = ServerMessage::decode(text.as_bytes()).unwrap().message;
            let ServerMessage::Fullstate(f) = &m else {
                panic!("not a fullstate: {m:?}")
            };
            assert!(!f.players.is_empty());
            assert_eq!(String::from_utf8(m.to_bytes()).unwrap(), text);
        }
        let v19 = ServerMessage::decode(b"(fullstate 12 (pmode play_on) (vmode high normal) (count 1 2 3 0 1 4 2 0 1) (arm (movable 0) (expires 0) (target 0 0) (count 0)) (score 1 0) ((b) 1.5 -2.25 0.3 -0.0125) ((p r 2 3) 10.5 -3 0.2 0.1 -179.5 12.25 3.2 -15 20.1 0.5 (stamina 7650.5 0.98 1 129000) k))").unwrap().message;
        let ServerMessage::Fullstate(f) = v19 else {
            unreachable!()
        };
        assert_eq!(f.counts.len(), 9);
        assert_eq!(f.players[0].extra, vec![3.2, -15.0, 20.1, 0.5]);
        assert!(f.players[0].kicking && !f.players[0].tackling);
        assert!(
            ServerMessage::decode(b"(fullstate 1 (pmode nonsense_mode) (vmode high normal))")
                .is_err()
        );
    }
}
