//! View modes and visual timing.
//!
//! - The visible angle and the visual send interval of a view mode
//!   (rcssserver `Player::change_view`, `Player::synch_see`).
//! - [`Timer`]: rcssserver's `SyncTimer::run` (`synctimer.cpp`) as a state machine that
//!   advances in quanta of `TIMEDELTA` = 10 ms and says which sender runs when. In synch
//!   mode the quanta are virtual (the loop blocks at each `Think` until every client
//!   said `(done)`); in real-time mode they follow the clock and there is no `Think`.

use bridge::params::ServerParams;
use bridge::types::{ViewQuality, ViewWidth};

use super::geom::deg2rad;

/// rcssserver's timer quantum (`TIMEDELTA`, ms).
pub const TIMEDELTA_MS: i32 = 10;

/// The visible angle (radians) of a view width.
///
/// Without synch_see: `visible_angle` (90) for normal, half for narrow, double for
/// wide. With synch_see (every v18+ player has it from the start) rcssserver widens
/// the cones to 60 / 120 / 180 degrees, as the p19 fixture's first see shows (flags
/// up to 55.7 degrees off the head are seen; the v15 player at the same spot sees
/// none past 45).
pub fn visible_angle(params: &ServerParams, width: ViewWidth, synch_see: bool) -> f64 {
    visible_angle_of(params.visible_angle, width, synch_see)
}

/// [`visible_angle`] from the `visible_angle` parameter (degrees) alone.
pub fn visible_angle_of(visible_angle_deg: f64, width: ViewWidth, synch_see: bool) -> f64 {
    let base = deg2rad(visible_angle_deg);
    let factor = match (width, synch_see) {
        (ViewWidth::Narrow, false) => 0.5,
        (ViewWidth::Normal, false) => 1.0,
        (ViewWidth::Wide, false) => 2.0,
        (ViewWidth::Narrow, true) => 2.0 / 3.0,
        (ViewWidth::Normal, true) => 4.0 / 3.0,
        (ViewWidth::Wide, true) => 2.0,
    };
    base * factor
}

/// How many visual ticks pass between two sees.
///
/// Without synch_see a tick is a quarter of `send_step` (37.5 ms by default): narrow 2,
/// normal 4, wide 8, halved for low quality. With synch_see a tick is one simulation
/// cycle: narrow 1, normal 2, wide 3.
pub fn send_interval(width: ViewWidth, quality: ViewQuality, synch_see: bool) -> u32 {
    if synch_see {
        return match width {
            ViewWidth::Narrow => 1,
            ViewWidth::Normal => 2,
            ViewWidth::Wide => 3,
        };
    }
    let high = match width {
        ViewWidth::Narrow => 2,
        ViewWidth::Normal => 4,
        ViewWidth::Wide => 8,
    };
    match quality {
        ViewQuality::High => high,
        ViewQuality::Low => high / 2,
    }
}

/// A player's visual send counter (`VisualSenderPlayer::M_sendcnt`): incremented on
/// every tick that concerns the player; a see goes out when it reaches the interval.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VisualCounter(pub u32);

impl VisualCounter {
    /// One tick; true when a see is due now.
    pub fn tick(&mut self, interval: u32) -> bool {
        self.0 += 1;
        if self.0 >= interval {
            self.0 = 0;
            true
        } else {
            false
        }
    }
}

/// What the timer asks for, in the order rcssserver's loop body runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimerEvent {
    /// `newSimulatorStep`: one simulation step.
    Step,
    /// `sendSenseBody`
    SenseBody,
    /// `sendVisuals`: a quarter-`send_step` tick for players without synch_see.
    Visuals,
    /// `sendSynchVisuals`: the per-cycle tick for players with synch_see.
    SynchVisuals,
    /// `sendCoachMessages`: `see_global` every `send_vi_step`.
    CoachVisuals,
    /// `sendThink`: synch mode only; wait for every client's `(done)`.
    Think,
}

fn gcd(a: i64, b: i64) -> i64 {
    if b == 0 { a.abs() } else { gcd(b, a % b) }
}

fn lcm(a: i64, b: i64) -> i64 {
    if a == 0 || b == 0 {
        a.max(b)
    } else {
        (a / gcd(a, b)) * b
    }
}

/// rcssserver's `SyncTimer` state. All steps in ms.
#[derive(Debug, Clone)]
pub struct Timer {
    synch: bool,
    sim_step: f64,
    send_step: f64,
    sense_body_step: f64,
    coach_step: f64,
    synch_offset: f64,
    synch_see_offset: f64,
    lcm_step: f64,
    lcmt: f64,
    c_simt: i64,
    c_sent: i64,
    c_sbt: i64,
    c_svt: i64,
    c_synch: i64,
    c_synch_see: i64,
    q_simt: i64,
    q_sent: i64,
    q_sbt: i64,
    q_svt: i64,
    sent_synch_see: bool,
}

impl Timer {
    /// A timer for the given parameters; `synch` adds the `Think` events. Steps below
    /// 1 ms are raised to 1 ms, so a bad conf cannot make the loop spin.
    pub fn new(p: &ServerParams, synch: bool) -> Timer {
        let pos = |v: i32| i64::from(v.max(1));
        let sim = pos(p.simulator_step);
        let send = pos(p.send_step);
        let sb = pos(p.sense_body_step);
        let vi = pos(p.send_vi_step);
        let recv = pos(p.recv_step);
        // ServerParam::lcmStep: lcm of the steps (at most a few seconds in practice;
        // clamp so a pathological conf cannot make the counters overflow).
        let lcm_step = [send, recv, sb, vi]
            .into_iter()
            .fold(sim, lcm)
            .min(3_600_000);
        Timer {
            synch,
            sim_step: sim as f64,
            send_step: send as f64,
            sense_body_step: sb as f64,
            coach_step: vi as f64,
            synch_offset: f64::from(p.synch_offset.max(0)),
            synch_see_offset: f64::from(p.synch_see_offset.max(0)),
            lcm_step: lcm_step as f64,
            lcmt: 0.0,
            c_simt: 1,
            c_sent: 1,
            c_sbt: 1,
            c_svt: 1,
            c_synch: 1,
            c_synch_see: 1,
            q_simt: lcm_step / sim,
            q_sent: lcm_step / send * 4,
            q_sbt: lcm_step / sb,
            q_svt: lcm_step / vi,
            sent_synch_see: false,
        }
    }

    /// Which `(think)` of the `lcm_step` period was the last one (1, 2, 3 with the
    /// defaults: at 60, 160 and 260 ms).
    pub fn think_phase(&self) -> i64 {
        if self.c_synch == 1 {
            // Reset at the end of a period: the last think was the period's last.
            (self.lcm_step / self.sim_step).round() as i64
        } else {
            self.c_synch - 1
        }
    }

    /// Advance one quantum and append what runs in it, in rcssserver's order.
    pub fn quantum(&mut self, out: &mut Vec<TimerEvent>) {
        self.lcmt += f64::from(TIMEDELTA_MS);
        let lcmt = self.lcmt;
        if lcmt >= self.sim_step * self.c_simt as f64 {
            out.push(TimerEvent::Step);
            self.c_simt = if self.q_simt <= self.c_simt {
                1
            } else {
                self.c_simt + 1
            };
            self.sent_synch_see = false;
        }
        if lcmt >= self.sense_body_step * self.c_sbt as f64 {
            out.push(TimerEvent::SenseBody);
            let c = (lcmt / self.sense_body_step).floor() as i64;
            self.c_sbt = if self.q_sbt <= c { 1 } else { c + 1 };
        }
        let quarter = self.send_step * 0.25;
        if lcmt >= quarter * self.c_sent as f64 {
            out.push(TimerEvent::Visuals);
            let c = (lcmt / quarter).floor() as i64;
            self.c_sent = if self.q_sent <= c { 1 } else { c + 1 };
        }
        if !self.sent_synch_see
            && lcmt >= self.sim_step * (self.c_synch_see - 1) as f64 + self.synch_see_offset
        {
            out.push(TimerEvent::SynchVisuals);
            self.c_synch_see += 1;
            self.sent_synch_see = true;
        }
        if lcmt >= self.coach_step * self.c_svt as f64 {
            out.push(TimerEvent::CoachVisuals);
            let c = (lcmt / self.coach_step).floor() as i64;
            self.c_svt = if self.q_svt <= c { 1 } else { c + 1 };
        }
        if self.synch && lcmt >= self.sim_step * (self.c_synch - 1) as f64 + self.synch_offset {
            out.push(TimerEvent::Think);
            self.c_synch += 1;
        }
        if lcmt >= self.lcm_step {
            self.lcmt = 0.0;
            self.c_synch = 1;
            self.c_synch_see = 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(t: &mut Timer, quanta: usize) -> Vec<TimerEvent> {
        let mut v = Vec::new();
        for _ in 0..quanta {
            t.quantum(&mut v);
        }
        v
    }

    #[test]
    fn default_period_has_three_steps_eight_ticks_three_thinks() {
        let p = ServerParams::default();
        let mut t = Timer::new(&p, true);
        let _ = run(&mut t, 30); // first period (has the extra synch see at 10 ms)
        let ev = run(&mut t, 30);
        let count = |e| ev.iter().filter(|&&x| x == e).count();
        assert_eq!(count(TimerEvent::Step), 3);
        assert_eq!(count(TimerEvent::SenseBody), 3);
        assert_eq!(count(TimerEvent::Visuals), 8);
        assert_eq!(count(TimerEvent::SynchVisuals), 3);
        assert_eq!(count(TimerEvent::CoachVisuals), 3);
        assert_eq!(count(TimerEvent::Think), 3);
        // Inside a quantum: step, sense_body, visuals, synch visuals, coach, think.
        let i = ev.iter().position(|&e| e == TimerEvent::Step).unwrap();
        assert_eq!(ev[i + 1], TimerEvent::SenseBody);
    }

    #[test]
    fn p15_visual_pattern_between_thinks() {
        // Windows between thinks: [tick, sb, tick, tick], [tick, sb, tick],
        // [tick, sb, tick, tick] as the p15 fixture shows.
        let p = ServerParams::default();
        let mut t = Timer::new(&p, true);
        let ev = run(&mut t, 300);
        let mut windows: Vec<Vec<TimerEvent>> = vec![Vec::new()];
        for e in ev {
            match e {
                TimerEvent::Think => windows.push(Vec::new()),
                TimerEvent::Visuals | TimerEvent::SenseBody => windows.last_mut().unwrap().push(e),
                _ => {}
            }
        }
        use TimerEvent::{SenseBody as S, Visuals as V};
        assert_eq!(windows[1], vec![V, S, V, V]);
        assert_eq!(windows[2], vec![V, S, V]);
        assert_eq!(windows[3], vec![V, S, V, V]);
        assert_eq!(windows[4], vec![V, S, V, V]);
    }

    #[test]
    fn intervals() {
        assert_eq!(
            send_interval(ViewWidth::Normal, ViewQuality::High, false),
            4
        );
        assert_eq!(send_interval(ViewWidth::Wide, ViewQuality::Low, false), 4);
        assert_eq!(send_interval(ViewWidth::Wide, ViewQuality::High, true), 3);
        let mut c = VisualCounter::default();
        assert!(!c.tick(2));
        assert!(c.tick(2));
        assert!(!c.tick(2));
    }
}
