//! The game log's lines from the simulation state: pure, no I/O, no clock.
//!
//! [`GameLog::header`] gives what `Logger::openGameLog` writes (`ULG6`, then
//! `InitSenderLogger`'s `server_param`, `player_param` and `player_type` lines);
//! [`GameLog::cycle`] what `Logger::writeGameLog` writes after a step: nothing in
//! `before_kick_off`, and in `time_over` only once; else a `playmode` line when the mode
//! changed, a `team` line when names, scores or penalties changed
//! (`Logger::writeGameLogImpl`), then the `show` line; [`GameLog::result`] the
//! `(result ...)` message of `Logger::renameLogs` and the `team` line that closes the
//! fixtures' logs.

use bridge::params::PlayerType;
use bridge::rcg::{
    self, DPREC, MSG_BOARD, PREC, Params, Record, Show, ShowBall, ShowPlayer, Stamina, TeamInfo,
    quantize,
};
use bridge::types::{PlayMode, Side, ViewQuality};

use crate::sim::{Player, PlayerId, World};

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// The `team` line's content: names, scores and penalties (`SerializerMonitorStdv3::
/// serializeTeam`: penalties only once one was taken).
pub fn team_info(w: &World) -> TeamInfo {
    let (l, r) = (w.team(Side::Left), w.team(Side::Right));
    let pens = (l.pen_taken > 0 || r.pen_taken > 0).then(|| {
        [
            (l.pen_point, l.pen_taken.saturating_sub(l.pen_point)),
            (r.pen_point, r.pen_taken.saturating_sub(r.pen_point)),
        ]
    });
    TeamInfo {
        left: l.name.clone(),
        right: r.name.clone(),
        score_l: l.point,
        score_r: r.point,
        penalties: pens,
    }
}

/// One slot as `SerializerMonitorStdv5` writes it: positions to [`PREC`], angles to
/// [`DPREC`] degrees, the arm's target while pointing, `(v ...)`, `(fp ...)`,
/// `(s ...)` with the capacity, `(f ...)` while attending, and the 12 counters.
pub fn show_player(w: &World, id: usize, p: &Player) -> ShowPlayer {
    let q = |v: f64| quantize(v, PREC);
    let c = &p.counters;
    ShowPlayer {
        side: p.side,
        unum: p.unum,
        type_id: p.type_id,
        state: p.state,
        x: q(p.pos().x),
        y: q(p.pos().y),
        vx: q(p.vel().x),
        vy: q(p.vel().y),
        body: quantize(deg(p.body), DPREC),
        neck: quantize(deg(p.neck), DPREC),
        arm: p
            .arm
            .is_pointing()
            .then(|| (q(p.arm.dest.x), q(p.arm.dest.y))),
        high_quality: p.view_quality == ViewQuality::High,
        view_width: quantize(
            deg(w.visible_angle(PlayerId(u8::try_from(id).unwrap_or(0)))),
            DPREC,
        ),
        focus_point: Some((q(p.focus_dist), quantize(deg(p.focus_dir), PREC))),
        stamina: Some(Stamina {
            stamina: p.stamina,
            effort: p.effort,
            recovery: p.recovery,
            capacity: Some(p.capacity),
        }),
        focus: if p.enabled { p.focus } else { None },
        counts: vec![
            c.kick,
            c.dash,
            c.turn,
            c.catch,
            c.r#move,
            c.turn_neck,
            c.change_view,
            c.say,
            c.tackle,
            p.arm.count,
            c.attentionto,
            c.change_focus,
        ],
    }
}

/// The log's show line of the current state (no `(pm)`/`(tm)`: the log has them as
/// their own lines).
pub fn show(w: &World) -> Show {
    let b = w.ball();
    let q = |v: f64| quantize(v, PREC);
    Show {
        time: w.time(),
        play_mode: None,
        team: None,
        ball: ShowBall {
            x: q(b.pos().x),
            y: q(b.pos().y),
            vx: q(b.vel().x),
            vy: q(b.vel().y),
        },
        players: w
            .players()
            .iter()
            .enumerate()
            .map(|(i, p)| show_player(w, i, p))
            .collect(),
    }
}

/// The monitor protocol's show line (`DispSenderMonitorV3::sendShow`): the log's plus
/// `(pm N)` and `(tm ...)`.
pub fn monitor_show(w: &World) -> Show {
    let mut s = show(w);
    s.play_mode = Some(rcg::play_mode_number(w.play_mode()));
    s.team = Some(team_info(w));
    s
}

/// The header lines: `ULG6`, every parameter, every player type.
pub fn header(w: &World) -> Vec<Record> {
    let mut v = vec![
        Record::Header(6),
        Record::ServerParam(Box::new(Params {
            params: w.params().server.clone(),
            unknown: Vec::new(),
        })),
        Record::PlayerParam(Box::new(Params {
            params: w.params().player.clone(),
            unknown: Vec::new(),
        })),
    ];
    v.extend(
        w.player_types()
            .iter()
            .map(|t: &PlayerType| Record::PlayerType(Box::new(t.clone()))),
    );
    v
}

/// `LEFT_N-vs-RIGHT_M` as `Logger::renameLogs` builds it (`null` for a side without a
/// team; with penalties after a draw, `_P` and a `w` for the winner). rcssserver also
/// puts the online coach's name in; this server's coaches have none.
pub fn team_name_score(w: &World) -> String {
    let (l, r) = (w.team(Side::Left), w.team(Side::Right));
    let pens = l.point == r.point && l.pen_taken > 0 && r.pen_taken > 0;
    let one = |t: &crate::sim::Team| match &t.name {
        Some(n) => {
            let mut s = format!("{n}_{}", t.point);
            if pens {
                s.push_str(&format!(
                    "_{}{}",
                    t.pen_point,
                    if t.pen_won { "w" } else { "" }
                ));
            }
            s
        }
        None => "null".to_string(),
    };
    format!("{}-vs-{}", one(l), one(r))
}

/// What the game log has written so far, to know which lines are due.
#[derive(Debug, Clone, Default)]
pub struct GameLog {
    last_mode: Option<PlayMode>,
    last_team: Option<TeamInfo>,
    wrote_final_cycle: bool,
}

impl GameLog {
    pub fn new() -> GameLog {
        GameLog::default()
    }

    /// The header lines (see [`header`]).
    pub fn header(&self, w: &World) -> Vec<Record> {
        header(w)
    }

    /// The lines due after a step, appended to `out`.
    pub fn cycle(&mut self, w: &World, out: &mut Vec<Record>) {
        match w.play_mode() {
            PlayMode::BeforeKickOff => return,
            PlayMode::TimeOver if self.wrote_final_cycle => return,
            PlayMode::TimeOver => self.wrote_final_cycle = true,
            _ => {}
        }
        let time = w.time();
        if self.last_mode != Some(w.play_mode()) {
            self.last_mode = Some(w.play_mode());
            out.push(Record::PlayMode {
                time,
                mode: w.play_mode(),
            });
        }
        let team = team_info(w);
        let changed = match &self.last_team {
            // The writer starts from empty names and zero scores, so its first line
            // comes once a team has a name.
            None => team != TeamInfo::default(),
            Some(t) => *t != team,
        };
        if changed {
            out.push(Record::Team {
                time,
                team: team.clone(),
            });
            self.last_team = Some(team);
        }
        out.push(Record::Show(Box::new(show(w))));
    }

    /// The closing lines: `(msg T 1 "(result STAMP NAMES)")` with `stamp` the start
    /// time as `%Y%m%d%H%M`, then the `team` line.
    pub fn result(&self, w: &World, stamp: &str) -> Vec<Record> {
        vec![
            Record::Msg {
                time: w.time(),
                board: MSG_BOARD,
                text: format!("(result {stamp} {})", team_name_score(w)),
            },
            Record::Team {
                time: w.time(),
                team: team_info(w),
            },
        ]
    }
}
