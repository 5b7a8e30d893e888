//! The parameter sets a player receives at connection (`server_param`, `player_param`,
//! the `player_type`s), kept in the world and passed explicitly to every model.

use bridge::params::{PlayerParams, PlayerType, PlayerTypeTraits, ServerParams};

/// Server parameters, player parameters and the heterogeneous types by id.
///
/// Until the server's messages arrive the fields hold rcssserver 19's defaults (bridge's
/// `Default`s), so every model works from the first cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub server: ServerParams,
    pub player: PlayerParams,
    /// Types by id (index = id). Type 0 is always present (the default type, whose
    /// traits are derived from `server` until its `player_type` message arrives).
    types: Vec<PlayerTypeTraits>,
    /// Whether `types[0]` came from a `player_type` message (otherwise it follows
    /// `server`).
    type0_received: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params::new(ServerParams::default(), PlayerParams::default())
    }
}

/// Type 0's traits as rcssserver derives them from the server parameters
/// (heteroplayer.cpp: the default type copies `player_speed_max`, `stamina_inc_max`,
/// `player_decay`, ...).
fn default_type(sp: &ServerParams) -> PlayerTypeTraits {
    PlayerTypeTraits {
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
        ..PlayerTypeTraits::default()
    }
}

impl Params {
    pub fn new(server: ServerParams, player: PlayerParams) -> Params {
        let t0 = default_type(&server);
        Params {
            server,
            player,
            types: vec![t0],
            type0_received: false,
        }
    }

    /// `(server_param ...)`.
    pub fn set_server(&mut self, sp: ServerParams) {
        if !self.type0_received {
            self.types[0] = default_type(&sp);
        }
        self.server = sp;
    }

    /// `(player_param ...)`.
    pub fn set_player(&mut self, pp: PlayerParams) {
        self.player = pp;
    }

    /// `(player_type (id N) ...)`. Ids outside 0..1000 are ignored.
    pub fn set_type(&mut self, t: &PlayerType) {
        let Ok(id) = usize::try_from(t.id) else {
            return;
        };
        if id >= 1000 {
            return;
        }
        if self.types.len() <= id {
            let fill = self.types[0].clone();
            self.types.resize(id + 1, fill);
        }
        self.types[id] = t.traits.clone();
        if id == 0 {
            self.type0_received = true;
        }
    }

    /// Every known type, by id.
    pub fn types(&self) -> &[PlayerTypeTraits] {
        &self.types
    }

    /// A type's traits; unknown ids give type 0 (what rcssserver plays by default).
    pub fn player_type(&self, id: i32) -> &PlayerTypeTraits {
        usize::try_from(id)
            .ok()
            .and_then(|i| self.types.get(i))
            .unwrap_or(&self.types[0])
    }

    /// `player_size + ball_size + kickable_margin` (rcssserver `Player::kickableArea`):
    /// the centre-to-centre distance within which the ball can be kicked.
    pub fn kickable_area(&self, t: &PlayerTypeTraits) -> f64 {
        t.player_size + self.server.ball_size + t.kickable_margin
    }

    /// The goalie's catchable length: `catchable_area_l` stretched by the type's
    /// `catchable_area_l_stretch` (rcssserver `Player::goalieCatch`: the ball is caught
    /// for sure within the unstretched length and with a falling probability up to the
    /// stretched one).
    pub fn catchable_length(&self, t: &PlayerTypeTraits) -> f64 {
        self.server.catchable_area_l * t.catchable_area_l_stretch.max(1.0)
    }

    /// The stamina below which recovery falls (`recover_dec_thr * stamina_max`).
    pub fn recover_threshold(&self) -> f64 {
        self.server.recover_dec_thr * self.server.stamina_max
    }

    /// The stamina below which effort falls (`effort_dec_thr * stamina_max`).
    pub fn effort_threshold(&self) -> f64 {
        self.server.effort_dec_thr * self.server.stamina_max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn types_default_and_fill() {
        let mut p = Params::default();
        assert_eq!(p.types().len(), 1);
        assert!((p.kickable_area(p.player_type(0)) - 1.085).abs() < 1e-12);
        let mut t = PlayerType {
            id: 3,
            ..PlayerType::default()
        };
        t.traits.kickable_margin = 0.8;
        p.set_type(&t);
        assert_eq!(p.types().len(), 4);
        assert_eq!(p.player_type(3).kickable_margin, 0.8);
        assert_eq!(p.player_type(-1).kickable_margin, 0.7);
        assert_eq!(p.player_type(99).kickable_margin, 0.7);
        t.id = -5;
        p.set_type(&t);
        assert_eq!(p.types().len(), 4);
    }
}
