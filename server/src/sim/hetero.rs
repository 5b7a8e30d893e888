//! Heterogeneous player types (rcssserver heteroplayer.cpp).
//!
//! Type 0 is the default player (`HeteroPlayer::setDefault`): the server parameters
//! themselves. Types 1.. are drawn one after the other from one `std::mt19937` seeded with
//! `player::random_seed` (`HeteroPlayer::delta`), each by the trade-off rules of
//! `HeteroPlayer::HeteroPlayer()`, retried (up to 1000 times) until its maximal
//! reachable speed `maxpower * dash_power_rate * effort_max / (1 - player_decay)` lies
//! within `[player_speed_max_min, player_speed_max]` (EPS-widened). A `delta(min, max)`
//! with `min == max` returns `min` without a draw, as rcssserver's does, so the draw
//! sequence (and the types) match rcssserver's for the same seed.

use bridge::params::PlayerTypeTraits;
use bridge::{PlayerParams, PlayerType, ServerParams};

use super::geom::EPS;
use super::params::{PITCH_LENGTH, PITCH_WIDTH};
use super::rng::Mt19937;

/// `HeteroPlayer::HeteroPlayer()`'s `MAX_TRIAL`.
const MAX_TRIAL: u32 = 1000;

/// `HeteroPlayer::delta(min, max)`.
fn delta(engine: &mut Mt19937, min: f64, max: f64) -> f64 {
    if min == max {
        return min;
    }
    let (lo, hi) = if min > max { (max, min) } else { (min, max) };
    engine.uniform_real(lo, hi)
}

/// The observation parameters every type shares (`setDefaultObservationParams`; v19's
/// noise rates are the server's).
fn observation_defaults(t: &mut PlayerTypeTraits, sp: &ServerParams) {
    let max_dist = (PITCH_LENGTH.powi(2) + PITCH_WIDTH.powi(2)).sqrt();
    t.unum_far_length = 20.0;
    t.unum_too_far_length = 40.0;
    t.team_far_length = max_dist;
    t.team_too_far_length = max_dist;
    t.player_max_observation_length = max_dist;
    t.ball_vel_far_length = 20.0;
    t.ball_vel_too_far_length = 40.0;
    t.ball_max_observation_length = max_dist;
    t.flag_chg_far_length = 20.0;
    t.flag_chg_too_far_length = 40.0;
    t.flag_max_observation_length = max_dist;
    t.dist_noise_rate = sp.dist_noise_rate;
    t.focus_dist_noise_rate = sp.focus_dist_noise_rate;
    t.land_dist_noise_rate = sp.land_dist_noise_rate;
    t.land_focus_dist_noise_rate = sp.land_focus_dist_noise_rate;
}

/// `HeteroPlayer::setDefault`: type 0.
pub fn default_type(sp: &ServerParams) -> PlayerTypeTraits {
    let mut t = PlayerTypeTraits {
        player_speed_max: sp.player_speed_max,
        stamina_inc_max: sp.stamina_inc_max,
        player_decay: sp.player_decay,
        inertia_moment: sp.inertia_moment,
        dash_power_rate: sp.dash_power_rate,
        player_size: sp.player_size,
        kickable_margin: sp.kickable_margin,
        kick_rand: sp.kick_rand,
        extra_stamina: sp.extra_stamina,
        effort_max: sp.effort_init,
        effort_min: sp.effort_min,
        kick_power_rate: sp.kick_power_rate,
        foul_detect_probability: sp.foul_detect_probability,
        catchable_area_l_stretch: 1.0,
        ..PlayerTypeTraits::default()
    };
    observation_defaults(&mut t, sp);
    t
}

/// One random type (`HeteroPlayer::HeteroPlayer()`).
fn random_type(sp: &ServerParams, pp: &PlayerParams, engine: &mut Mt19937) -> PlayerTypeTraits {
    let mut t = default_type(sp);
    let mut trial = 0;
    while {
        trial += 1;
        trial <= MAX_TRIAL
    } {
        // player_speed_max against stamina_inc_max
        let d = delta(
            engine,
            pp.player_speed_max_delta_min,
            pp.player_speed_max_delta_max,
        );
        t.player_speed_max = sp.player_speed_max + d;
        if t.player_speed_max <= 0.0 {
            continue;
        }
        t.stamina_inc_max = sp.stamina_inc_max + d * pp.stamina_inc_max_delta_factor;
        if t.stamina_inc_max <= 0.0 {
            continue;
        }
        // player_decay against inertia_moment
        let d = delta(engine, pp.player_decay_delta_min, pp.player_decay_delta_max);
        t.player_decay = sp.player_decay + d;
        if t.player_decay <= 0.0 {
            continue;
        }
        t.inertia_moment = sp.inertia_moment + d * pp.inertia_moment_delta_factor;
        if t.inertia_moment < 0.0 {
            continue;
        }
        // dash_power_rate against player_size
        let d = delta(
            engine,
            pp.dash_power_rate_delta_min,
            pp.dash_power_rate_delta_max,
        );
        t.dash_power_rate = sp.dash_power_rate + d;
        if t.dash_power_rate <= 0.0 {
            continue;
        }
        t.player_size = sp.player_size + d * pp.player_size_delta_factor;
        if t.player_size <= 0.0 {
            continue;
        }
        // stamina_inc_max against dash_power_rate
        let d = delta(
            engine,
            pp.new_dash_power_rate_delta_min,
            pp.new_dash_power_rate_delta_max,
        );
        t.dash_power_rate = sp.dash_power_rate + d;
        if t.dash_power_rate <= 0.0 {
            continue;
        }
        t.stamina_inc_max = sp.stamina_inc_max + d * pp.new_stamina_inc_max_delta_factor;
        if t.stamina_inc_max <= 0.0 {
            continue;
        }
        // kickable_margin against kick_rand
        let d = delta(
            engine,
            pp.kickable_margin_delta_min,
            pp.kickable_margin_delta_max,
        );
        t.kickable_margin = sp.kickable_margin + d;
        if t.kickable_margin <= 0.0 {
            continue;
        }
        t.kick_rand = sp.kick_rand + d * pp.kick_rand_delta_factor;
        if t.kick_rand < 0.0 {
            continue;
        }
        // extra_stamina against effort_max / effort_min
        let d = delta(
            engine,
            pp.extra_stamina_delta_min,
            pp.extra_stamina_delta_max,
        );
        t.extra_stamina = sp.extra_stamina + d;
        if t.extra_stamina < 0.0 {
            continue;
        }
        t.effort_max = sp.effort_init + d * pp.effort_max_delta_factor;
        t.effort_min = sp.effort_min + d * pp.effort_min_delta_factor;
        if t.effort_max <= 0.0 || t.effort_min <= 0.0 {
            continue;
        }
        // kick_power_rate against foul_detect_probability
        let d = delta(
            engine,
            pp.kick_power_rate_delta_min,
            pp.kick_power_rate_delta_max,
        );
        t.kick_power_rate = sp.kick_power_rate + d;
        t.foul_detect_probability =
            sp.foul_detect_probability + d * pp.foul_detect_probability_delta_factor;
        // catchable_area_l_stretch
        t.catchable_area_l_stretch = delta(
            engine,
            pp.catchable_area_l_stretch_min,
            pp.catchable_area_l_stretch_max,
        );
        observation_defaults(&mut t, sp);

        let real_speed_max =
            (sp.maxpower * t.dash_power_rate * t.effort_max) / (1.0 - t.player_decay);
        if sp.player_speed_max_min - EPS < real_speed_max
            && real_speed_max < t.player_speed_max + EPS
        {
            return t;
        }
    }
    // rcssserver: "HeteroPlayer set default parameters."
    tracing::warn!("no heterogeneous type found in {MAX_TRIAL} trials; using the default");
    default_type(sp)
}

/// All `player::player_types` types, type 0 first, drawn with `seed`
/// (`player::random_seed`, converted to the engine's 32 bits as C++ does).
pub fn generate(sp: &ServerParams, pp: &PlayerParams, seed: i32) -> Vec<PlayerType> {
    let mut engine = Mt19937::new(seed as u32);
    let n = pp.player_types.max(1);
    let mut types = Vec::with_capacity(n as usize);
    types.push(PlayerType {
        id: 0,
        traits: default_type(sp),
    });
    for id in 1..n {
        types.push(PlayerType {
            id,
            traits: random_type(sp, pp, &mut engine),
        });
    }
    types
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_type_is_the_server_parameters() {
        let sp = ServerParams::default();
        let t = default_type(&sp);
        assert_eq!(t.player_decay, 0.4);
        assert_eq!(t.effort_max, 1.0);
        assert_eq!(t.catchable_area_l_stretch, 1.0);
        assert!((t.team_far_length - 125.096).abs() < 1e-3);
    }

    #[test]
    fn types_respect_the_speed_constraint() {
        let sp = ServerParams::default();
        let pp = PlayerParams::default();
        let types = generate(&sp, &pp, 42);
        assert_eq!(types.len(), 18);
        for t in &types[1..] {
            let t = &t.traits;
            let real = sp.maxpower * t.dash_power_rate * t.effort_max / (1.0 - t.player_decay);
            assert!(real > sp.player_speed_max_min - EPS && real < t.player_speed_max + EPS);
            assert!((1.0..=1.3).contains(&t.catchable_area_l_stretch));
        }
        assert_ne!(types[1], types[2]);
        assert_eq!(generate(&sp, &pp, 42), types);
    }
}
