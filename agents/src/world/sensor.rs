//! Sensors: a `see` parsed into typed observations, separate from belief (librcsc's
//! `VisualSensor`). Nothing here knows where the player is; the world model turns the
//! observations into beliefs.

use bridge::field::{Landmark, Line};
use bridge::see::{ActionFlags, ObjectName, See};

use super::geom::Vec2;

/// The largest distance believed (m): rcssserver's farthest flag is 125 m away.
const MAX_DIST: f64 = 300.0;
/// The largest change value believed (`dist_chg` m/cycle, `dir_chg` degrees/cycle).
const MAX_CHANGE: f64 = 500.0;

/// A flag or goal: its known position, and where it was seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlagObs {
    pub landmark: Landmark,
    /// The landmark's position (rcssserver `field.cpp`).
    pub pos: Vec2,
    /// Reported distance (quantized with `quantize_step_l`).
    pub dist: f64,
    /// Direction relative to the head, degrees (rounded).
    pub dir: f64,
}

/// A field line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineObs {
    pub line: Line,
    pub dist: f64,
    /// rcssserver's line direction: the angle between the line of sight and the line,
    /// `sight - 90` or `sight + 90` with `sight` the angle between the head and the
    /// line's normal.
    pub dir: f64,
}

/// The ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BallObs {
    pub dist: f64,
    pub dir: f64,
    /// `(dist_chg, dir_chg)`.
    pub change: Option<(f64, f64)>,
    /// `(B)`: behind, within `visible_distance`.
    pub close: bool,
}

/// Which team a seen player belongs to, by its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Team {
    Ours,
    Theirs,
}

/// A player.
#[derive(Debug, Clone, PartialEq)]
pub struct PlayerObs {
    pub team: Option<Team>,
    pub unum: Option<u8>,
    pub goalie: bool,
    pub dist: f64,
    pub dir: f64,
    pub change: Option<(f64, f64)>,
    /// Body and head directions relative to the viewer's head.
    pub body_head: Option<(f64, f64)>,
    pub point_dir: Option<f64>,
    pub flags: ActionFlags,
    /// `(P)`: behind, within `visible_distance`.
    pub close: bool,
}

/// Everything one `see` showed, typed.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct VisualSensor {
    pub time: u32,
    pub flags: Vec<FlagObs>,
    pub lines: Vec<LineObs>,
    pub ball: Option<BallObs>,
    pub players: Vec<PlayerObs>,
    /// The other team's name, if a player of it was seen with its name.
    pub their_team_name: Option<String>,
    /// v19's focus point (`change_focus`) relative to the head, in the head's frame
    /// (x along the head); `None` when it is on the viewer (the default). Set by the
    /// world from `sense_body`'s `focus_point`; it widens the distance errors.
    pub focus_rel: Option<Vec2>,
}

impl VisualSensor {
    /// The true-distance estimate and its 1-sigma error for an object reported at
    /// `(dist, dir)`, with log step `qstep` (`quantize_step` for movable objects,
    /// `quantize_step_l` for landmarks), including the focus blending.
    pub fn dist_estimate(&self, dist: f64, dir: f64, qstep: f64) -> (f64, f64) {
        let f = self
            .focus_rel
            .map(|fr| (super::geom::polar(dist, dir) - fr).norm());
        super::quantize::dist_estimate_focus(dist, qstep, f)
    }

    /// Parse `see` for a player of team `our_team`. Entries with non-finite numbers or
    /// without a distance are skipped (never panics).
    pub fn parse(see: &See, our_team: &str) -> VisualSensor {
        let mut out = VisualSensor {
            time: see.time,
            ..VisualSensor::default()
        };
        out.fill(see, our_team);
        out
    }

    /// The same, reusing this sensor's allocations.
    pub fn fill(&mut self, see: &See, our_team: &str) {
        self.time = see.time;
        self.flags.clear();
        self.lines.clear();
        self.ball = None;
        self.players.clear();
        self.their_team_name = None;
        for o in &see.objects {
            let Some(dist) = o.dist else { continue };
            // Values no server sends (the field is 125 m across its diagonal with the
            // flags; directions are within +-180) are dropped rather than believed.
            if !(0.0..=MAX_DIST).contains(&dist) || !(-360.0..=360.0).contains(&o.dir) {
                continue;
            }
            let sane = |(a, b): &(f64, f64)| a.abs() <= MAX_CHANGE && b.abs() <= MAX_CHANGE;
            let change = o.change.filter(sane);
            match &o.name {
                ObjectName::Landmark(lm) => {
                    let (x, y) = lm.position();
                    self.flags.push(FlagObs {
                        landmark: *lm,
                        pos: Vec2::new(x, y),
                        dist,
                        dir: o.dir,
                    });
                }
                ObjectName::Line(l) => self.lines.push(LineObs {
                    line: *l,
                    dist,
                    dir: o.dir,
                }),
                ObjectName::Ball | ObjectName::CloseBall => {
                    let close = matches!(o.name, ObjectName::CloseBall);
                    // A `(b)` wins over a `(B)` (there is only one ball).
                    if self.ball.is_none_or(|b| b.close) {
                        self.ball = Some(BallObs {
                            dist,
                            dir: o.dir,
                            change: if close { None } else { change },
                            close,
                        });
                    }
                }
                ObjectName::Player { team, unum, goalie } => {
                    let t = team.as_ref().map(|n| {
                        if n.as_str() == our_team {
                            Team::Ours
                        } else {
                            if self.their_team_name.is_none() {
                                self.their_team_name = Some(n.to_string());
                            }
                            Team::Theirs
                        }
                    });
                    self.players.push(PlayerObs {
                        team: t,
                        unum: unum.filter(|u| (1..=11).contains(u)),
                        goalie: *goalie,
                        dist,
                        dir: o.dir,
                        change,
                        body_head: o
                            .body_head
                            .filter(|(a, b)| a.abs() <= 360.0 && b.abs() <= 360.0),
                        point_dir: o.point_dir.filter(|p| p.abs() <= 360.0),
                        flags: o.flags,
                        close: false,
                    });
                }
                ObjectName::ClosePlayer => self.players.push(PlayerObs {
                    team: None,
                    unum: None,
                    goalie: false,
                    dist,
                    dir: o.dir,
                    change: None,
                    body_head: None,
                    point_dir: None,
                    flags: ActionFlags::default(),
                    close: true,
                }),
                // Unnamed close flags carry no identity: not used.
                ObjectName::CloseFlag | ObjectName::CloseGoal => {}
            }
        }
    }
}
