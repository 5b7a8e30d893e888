//! Parameters: bridge's [`ServerParams`]/[`PlayerParams`] plus the values rcssserver
//! derives from them, and the field constants rcssserver compiles in.

use bridge::{PlayerParams, ServerParams};

/// `ServerParam::PITCH_LENGTH` (serverparam.cpp), metres.
pub const PITCH_LENGTH: f64 = 105.0;
/// `ServerParam::PITCH_WIDTH`.
pub const PITCH_WIDTH: f64 = 68.0;
/// `ServerParam::PITCH_MARGIN`: how far outside the lines players may go.
pub const PITCH_MARGIN: f64 = 5.0;
/// `ServerParam::CENTER_CIRCLE_R`.
pub const CENTER_CIRCLE_R: f64 = 9.15;
/// `ServerParam::PENALTY_AREA_LENGTH`.
pub const PENALTY_AREA_LENGTH: f64 = 16.5;
/// `ServerParam::PENALTY_AREA_WIDTH`.
pub const PENALTY_AREA_WIDTH: f64 = 40.32;
/// `ServerParam::GOAL_AREA_LENGTH`.
pub const GOAL_AREA_LENGTH: f64 = 5.5;
/// `ServerParam::GOAL_AREA_WIDTH`.
pub const GOAL_AREA_WIDTH: f64 = 18.32;
/// `ServerParam::GOAL_DEPTH`.
pub const GOAL_DEPTH: f64 = 2.44;
/// `ServerParam::KICK_OFF_CLEAR_DISTANCE` (= `CENTER_CIRCLE_R`): how far the
/// defending team is kept from the ball at set pieces.
pub const KICK_OFF_CLEAR_DISTANCE: f64 = CENTER_CIRCLE_R;
/// `ServerParam::goalPostRadius()` (not a conf parameter; 0.06 m).
pub const GOAL_POST_RADIUS: f64 = 0.06;
/// `ServerParam::windWeight()` (not a conf parameter; 10000).
pub const WIND_WEIGHT: f64 = 10000.0;
/// `MAX_PLAYER` (types.h): players per team.
pub const MAX_PLAYER: usize = 11;

/// A parameter set the core refuses.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamsError {
    #[error("parameter `{0}` is not a finite number")]
    NotFinite(String),
    #[error("parameter `{key}` = {value} is out of range ({why})")]
    OutOfRange {
        key: &'static str,
        value: String,
        why: &'static str,
    },
}

/// The parameters of one simulation: rcssserver's two parameter sets and what rcssserver
/// derives from them (`ServerParam::halfTime()` in cycles, `kickableArea()`, ...).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Params {
    pub server: ServerParams,
    pub player: PlayerParams,
}

impl Params {
    /// Check and wrap the parameter sets. Every real parameter must be finite; the
    /// simulator step must be positive and there must be at least one player type.
    pub fn new(server: ServerParams, player: PlayerParams) -> Result<Params, ParamsError> {
        for &(key, _) in ServerParams::KEYS {
            if let Some(text) = server.get_text(key) {
                check_finite(key, &text)?;
            }
        }
        for &(key, _) in PlayerParams::KEYS {
            if let Some(text) = player.get_text(key) {
                check_finite(key, &text)?;
            }
        }
        if server.simulator_step <= 0 {
            return Err(ParamsError::OutOfRange {
                key: "simulator_step",
                value: server.simulator_step.to_string(),
                why: "must be positive",
            });
        }
        if player.player_types < 1 || player.player_types > 1000 {
            return Err(ParamsError::OutOfRange {
                key: "player_types",
                value: player.player_types.to_string(),
                why: "must be in 1..=1000",
            });
        }
        Ok(Params { server, player })
    }

    /// `ServerParam::halfTime()`: `half_time` is in seconds; in cycles it is
    /// `half_time * 1000 / simulator_step` (300 s -> 3000 cycles).
    pub fn half_time_cycles(&self) -> i32 {
        secs_to_cycles(self.server.half_time, self.server.simulator_step)
    }

    /// `ServerParam::extraHalfTime()` in cycles.
    pub fn extra_half_time_cycles(&self) -> i32 {
        secs_to_cycles(self.server.extra_half_time, self.server.simulator_step)
    }

    /// `half_time * nr_normal_halfs` in cycles: the end of normal time.
    pub fn normal_time_cycles(&self) -> i64 {
        i64::from(self.half_time_cycles()) * i64::from(self.server.nr_normal_halfs)
    }

    /// Normal time plus all extra halves, in cycles.
    pub fn maximum_time_cycles(&self) -> i64 {
        self.normal_time_cycles()
            + i64::from(self.extra_half_time_cycles()) * i64::from(self.server.nr_extra_halfs)
    }

    /// `ServerParam::kickableArea()` for the default type: player_size + ball_size +
    /// kickable_margin.
    pub fn kickable_area(&self) -> f64 {
        self.server.player_size + self.server.ball_size + self.server.kickable_margin
    }

    /// `ServerParam::kickOffOffside()` (`forbid_kick_off_offside`).
    pub fn kick_off_offside(&self) -> bool {
        self.server.forbid_kick_off_offside
    }

    /// Whether the referees run: rcssserver deletes them in coach mode unless
    /// `coach_w_referee` (Stadium::init).
    pub fn referee_enabled(&self) -> bool {
        !self.server.coach || self.server.coach_w_referee
    }

    /// `ServerParam::useIllegalDefense()`: the illegal-defense referee runs only when
    /// `illegal_defense_number` is positive.
    pub fn use_illegal_defense(&self) -> bool {
        self.server.illegal_defense_number > 0
    }
}

use bridge::params::secs_to_cycles;

fn check_finite(key: &str, text: &str) -> Result<(), ParamsError> {
    let t = text.trim_matches('"');
    if t.eq_ignore_ascii_case("nan")
        || t.eq_ignore_ascii_case("-nan")
        || t.eq_ignore_ascii_case("inf")
        || t.eq_ignore_ascii_case("-inf")
    {
        return Err(ParamsError::NotFinite(key.to_string()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_values_of_the_defaults() {
        let p = Params::default();
        assert_eq!(p.half_time_cycles(), 3000);
        assert_eq!(p.extra_half_time_cycles(), 1000);
        assert_eq!(p.normal_time_cycles(), 6000);
        assert_eq!(p.maximum_time_cycles(), 8000);
        assert!((p.kickable_area() - 1.085).abs() < 1e-12);
    }

    #[test]
    fn short_halves_from_the_command_line() {
        let mut server = ServerParams::default();
        let mut player = PlayerParams::default();
        server
            .apply_assignment(&mut player, "server::half_time=10")
            .unwrap();
        let p = Params::new(server, player).unwrap();
        assert_eq!(p.half_time_cycles(), 100);
    }

    #[test]
    fn refuses_non_finite_values() {
        let server = ServerParams {
            ball_decay: f64::NAN,
            ..ServerParams::default()
        };
        assert!(matches!(
            Params::new(server, PlayerParams::default()),
            Err(ParamsError::NotFinite(_))
        ));
        let server = ServerParams {
            simulator_step: 0,
            ..ServerParams::default()
        };
        assert!(Params::new(server, PlayerParams::default()).is_err());
    }
}
