//! Heterogeneous player types, assigned by role before the kick-off (sans-io).
//!
//! rcssserver draws `player_types` (18) types at start-up (`heteroplayer.cpp`): type 0 is
//! the default player, and each other type trades its traits against one another (a
//! higher `player_decay` keeps the speed but turns slower, a higher `dash_power_rate`
//! accelerates but tires sooner, a larger `kickable_margin` comes with a larger
//! `kick_rand`, more `extra_stamina` with less effort). The online coach may put a type
//! on each field player with `(change_player_type UNUM TYPE)`; before the first kick-off
//! that costs no substitution (rcssserver `Team::substitute` counts only when the time
//! is past 0), but a team may field at most `pt_max` players of one type (1 by default;
//! the default type too, unless `allow_mult_default_type`), and the goalie stays type 0
//! (`cannot_change_goalie`).
//!
//! Base teams (helios-base's sample coach, after the CMUnited coach's idea of fitting
//! players to positions) rank the types by how fast they run and give the fastest to the
//! players whose position needs speed most. So does this module, with the measures the
//! players' own motion model gives ([`TypeMeasure`]):
//! - how far a player gets in [`RUN_CYCLES`] cycles from a standstill at full power
//!   (acceleration and top speed in one figure: most races to the ball are that short);
//! - the net stamina a cycle costs at top speed (the power that holds it, less
//!   `stamina_inc_max`), to break near ties.
//!
//! With rcssserver's defaults only one player may keep the default type: the others get
//! hetero types at the kick-off whatever the coach does (see [`plan`]), so the coach
//! picks the best ten for the ten field positions. The order of the roles is the agreement's, from its
//! initial formation: the back line first (the team concedes from runs behind it), then
//! the forwards, then the midfield ([`role_order`]).

use std::collections::BTreeMap;

use bridge::params::{PlayerParams, PlayerTypeTraits, ServerParams};
use bridge::{PlayMode, ServerMessage};
use config::formation::{Formation, UnitKind};

/// The cycles of the sprint that ranks the types.
pub const RUN_CYCLES: u32 = 20;

/// Two sprints this close (metres) are a tie, decided by the stamina.
pub const TIE_METRES: f64 = 0.05;

/// What a player type means on the pitch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TypeMeasure {
    /// The type id.
    pub id: i32,
    /// Metres covered in [`RUN_CYCLES`] cycles from rest at `max_dash_power`.
    pub sprint: f64,
    /// The top speed (m/cycle): `dash_power_rate * max_dash_power * effort_max / (1 -
    /// player_decay)`, capped by `player_speed_max`.
    pub top_speed: f64,
    /// Stamina a cycle at top speed costs beyond the recovery (`stamina_inc_max`).
    pub net_drain: f64,
}

/// Measures one type with the server's rules (rcssserver `Player::dash` and `_inc`:
/// the acceleration `power * dash_power_rate * effort`, capped at `player_accel_max`;
/// the speed capped at `player_speed_max`; the move, then the decay).
pub fn measure(id: i32, t: &PlayerTypeTraits, sp: &ServerParams) -> TypeMeasure {
    let power = sp.max_dash_power.max(0.0);
    let accel = (power * t.dash_power_rate * t.effort_max).min(sp.player_accel_max.max(0.0));
    let (mut v, mut x) = (0.0f64, 0.0f64);
    for _ in 0..RUN_CYCLES {
        v = (v + accel).min(t.player_speed_max);
        x += v;
        v *= t.player_decay;
    }
    let top_speed = if t.player_decay < 1.0 {
        (accel / (1.0 - t.player_decay)).min(t.player_speed_max)
    } else {
        t.player_speed_max
    };
    // The power that holds the top speed: each cycle the decay takes (1 - decay) of it.
    let rate = t.dash_power_rate * t.effort_max;
    let hold = if rate > 0.0 {
        (top_speed * (1.0 - t.player_decay) / rate).min(power)
    } else {
        power
    };
    TypeMeasure {
        id,
        sprint: if x.is_finite() { x } else { 0.0 },
        top_speed,
        net_drain: hold - t.stamina_inc_max,
    }
}

/// `a` before `b`: the longer sprint, and within [`TIE_METRES`] the smaller drain.
fn better(a: &TypeMeasure, b: &TypeMeasure) -> std::cmp::Ordering {
    if (a.sprint - b.sprint).abs() > TIE_METRES {
        b.sprint.total_cmp(&a.sprint)
    } else {
        a.net_drain
            .total_cmp(&b.net_drain)
            .then(b.sprint.total_cmp(&a.sprint))
            .then(a.id.cmp(&b.id))
    }
}

/// The field players in the order they get the best types: the formation's defenders,
/// forwards and midfielders in their units' order, then any other field position. The
/// goalie (1) is never in it.
pub fn role_order(formation: &Formation) -> Vec<u8> {
    let mut order: Vec<u8> = Vec::new();
    for kind in [
        UnitKind::Defenders,
        UnitKind::Forwards,
        UnitKind::Midfielders,
    ] {
        for n in formation.members_of(kind) {
            if n != 1 && !order.contains(&n) {
                order.push(n);
            }
        }
    }
    for n in 2..=11u8 {
        if !order.contains(&n) {
            order.push(n);
        }
    }
    order
}

/// The assignment: `(unum, type)` for the players in `order`, each type used at most
/// `pt_max` times, the best types first.
///
/// Whether a type must beat the default depends on the server: with
/// `allow_mult_default_type` off (rcssserver's default) only one player may keep type 0,
/// and at the first kick-off rcssserver's `Team::assignPlayerTypes` gives every other
/// player still unassigned the lowest free type, in uniform-number order (1, 2, 3, ...,
/// whatever they are). Then every field player gets one of the hetero types anyway, and
/// the only question is which: the best ones, by role. With `allow_mult_default_type`
/// on, a player keeps type 0 unless a type runs at least as far.
pub fn plan(
    types: &BTreeMap<i32, PlayerTypeTraits>,
    sp: &ServerParams,
    pp: &PlayerParams,
    order: &[u8],
) -> Vec<(u8, i32)> {
    let Some(default) = types.get(&0).map(|t| measure(0, t, sp)) else {
        return Vec::new();
    };
    let must_change = !pp.allow_mult_default_type;
    let mut ranked: Vec<TypeMeasure> = types
        .iter()
        .filter(|(id, _)| **id != 0)
        .map(|(id, t)| measure(*id, t, sp))
        .filter(|m| must_change || m.sprint >= default.sprint)
        .collect();
    ranked.sort_by(better);
    let per_type = usize::try_from(pp.pt_max.max(0)).unwrap_or(0);
    let mut slots = ranked
        .iter()
        .flat_map(|m| std::iter::repeat_n(m.id, per_type));
    order
        .iter()
        .filter(|u| (2..=11).contains(*u))
        .map_while(|u| slots.next().map(|t| (*u, t)))
        .collect()
}

/// What [`HeteroAssigner::poll`] says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Poll {
    /// Not yet: the types, or some planned player, are not known.
    Wait,
    /// Ask for these `(unum, type)` changes now (possibly none: no type beats the default).
    Ask(Vec<(u8, i32)>),
    /// The kick-off came first: from now on a change would cost a substitution.
    Missed,
    /// Asked (or missed) before: nothing more to do.
    Done,
}

/// The coach's side of the assignment: it gathers `server_param`, `player_param` and
/// the `player_type`s as they come, and asks once, at time 0 before the kick-off, when
/// all the types are known and every player of the plan is on the field.
#[derive(Debug, Clone, Default)]
pub struct HeteroAssigner {
    server: Option<ServerParams>,
    player: Option<PlayerParams>,
    types: BTreeMap<i32, PlayerTypeTraits>,
    sent: bool,
}

impl HeteroAssigner {
    /// A new assigner (nothing known, nothing sent).
    pub fn new() -> Self {
        HeteroAssigner::default()
    }

    /// Folds in a server message (parameters and types; the rest is ignored).
    pub fn handle(&mut self, msg: &ServerMessage) {
        match msg {
            ServerMessage::ServerParam(p) => self.server = Some((**p).clone()),
            ServerMessage::PlayerParam(p) => self.player = Some((**p).clone()),
            ServerMessage::PlayerType(t) => {
                self.types.insert(t.id, t.traits.clone());
            }
            _ => {}
        }
    }

    /// Whether every type the server announced has arrived.
    pub fn types_known(&self) -> bool {
        let Some(pp) = &self.player else {
            return false;
        };
        let n = usize::try_from(pp.player_types.max(1)).unwrap_or(1);
        (0..n as i32).all(|id| self.types.contains_key(&id))
    }

    /// Whether the request was made.
    pub fn sent(&self) -> bool {
        self.sent
    }

    /// The measures of the known types, best first (for the log).
    pub fn ranking(&self) -> Vec<TypeMeasure> {
        let Some(sp) = &self.server else {
            return Vec::new();
        };
        let mut v: Vec<TypeMeasure> = self
            .types
            .iter()
            .map(|(id, t)| measure(*id, t, sp))
            .collect();
        v.sort_by(better);
        v
    }

    /// The changes to ask for, once: at cycle 0 of `before_kick_off` with all types known
    /// and each planned player seen on the field (`on_field(unum)`).
    pub fn poll(
        &mut self,
        cycle: Option<u32>,
        play_mode: Option<PlayMode>,
        order: &[u8],
        on_field: impl Fn(u8) -> bool,
    ) -> Poll {
        if self.sent {
            return Poll::Done;
        }
        if cycle.is_some_and(|c| c > 0) {
            // Past the first kick-off every change is a substitution (three a game):
            // the chance has gone.
            self.sent = true;
            return Poll::Missed;
        }
        if cycle.is_none() || play_mode.is_some_and(|m| m != PlayMode::BeforeKickOff) {
            return Poll::Wait;
        }
        if !self.types_known() {
            return Poll::Wait;
        }
        let (Some(sp), Some(pp)) = (&self.server, &self.player) else {
            return Poll::Wait;
        };
        let changes = plan(&self.types, sp, pp, order);
        if !changes.iter().all(|(u, _)| on_field(*u)) {
            return Poll::Wait;
        }
        self.sent = true;
        Poll::Ask(changes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traits(decay: f64, dpr: f64, inc: f64) -> PlayerTypeTraits {
        PlayerTypeTraits {
            player_decay: decay,
            dash_power_rate: dpr,
            stamina_inc_max: inc,
            ..PlayerTypeTraits::default()
        }
    }

    #[test]
    fn the_default_type_measures_as_the_manual_says() {
        let sp = ServerParams::default();
        let m = measure(0, &PlayerTypeTraits::default(), &sp);
        // 0.006 * 100 / (1 - 0.4) = 1.0 m/cycle, under the 1.05 cap.
        assert!((m.top_speed - 1.0).abs() < 1e-12, "{m:?}");
        // Holding it takes full power (each cycle the decay takes 0.6 m/cycle, which 100
        // of power gives back); 45 comes back.
        assert!((m.net_drain - 55.0).abs() < 1e-9, "{m:?}");
        assert!(m.sprint > 18.0 && m.sprint < 20.0, "{m:?}");
    }

    fn mult_default() -> PlayerParams {
        PlayerParams {
            allow_mult_default_type: true,
            ..PlayerParams::default()
        }
    }

    #[test]
    fn faster_types_go_to_the_back_line_first_and_slower_ones_to_nobody() {
        let sp = ServerParams::default();
        let pp = mult_default();
        let mut types = BTreeMap::new();
        types.insert(0, PlayerTypeTraits::default());
        types.insert(1, traits(0.3, 0.005, 45.0)); // slower than the default: unused
        types.insert(2, traits(0.5, 0.006, 45.0)); // keeps its speed: the fastest
        types.insert(3, traits(0.45, 0.0058, 47.0)); // a little faster than the default
        let order = [2, 3, 4, 10, 11, 6, 7];
        let p = plan(&types, &sp, &pp, &order);
        assert_eq!(p, vec![(2, 2), (3, 3)]);
        // pt_max 2: each useful type twice.
        let pp2 = PlayerParams {
            pt_max: 2,
            ..mult_default()
        };
        assert_eq!(
            plan(&types, &sp, &pp2, &order),
            vec![(2, 2), (3, 2), (4, 3), (10, 3)]
        );
    }

    #[test]
    fn when_only_one_may_keep_the_default_every_field_player_gets_the_best_left() {
        // rcssserver's default (allow_mult_default_type off): a slower type is still
        // better than the slowest one the kick-off would hand out.
        let sp = ServerParams::default();
        let pp = PlayerParams::default();
        let mut types = BTreeMap::new();
        types.insert(0, PlayerTypeTraits::default());
        types.insert(1, traits(0.3, 0.005, 45.0));
        types.insert(2, traits(0.5, 0.006, 45.0));
        types.insert(3, traits(0.45, 0.0058, 47.0));
        types.insert(4, traits(0.35, 0.005, 45.0));
        assert_eq!(
            plan(&types, &sp, &pp, &[2, 3, 4, 10, 11]),
            vec![(2, 2), (3, 3), (4, 4), (10, 1)]
        );
    }

    #[test]
    fn near_ties_go_to_the_type_that_tires_less() {
        let sp = ServerParams::default();
        let pp = PlayerParams::default();
        let mut types = BTreeMap::new();
        types.insert(0, PlayerTypeTraits::default());
        types.insert(5, traits(0.5, 0.006, 40.0));
        types.insert(6, traits(0.5, 0.006, 50.0));
        assert_eq!(plan(&types, &sp, &pp, &[7, 8]), vec![(7, 6), (8, 5)]);
    }

    #[test]
    fn the_goalie_keeps_the_default_type() {
        let sp = ServerParams::default();
        let pp = mult_default();
        let mut types = BTreeMap::new();
        types.insert(0, PlayerTypeTraits::default());
        types.insert(2, traits(0.5, 0.006, 45.0));
        assert_eq!(plan(&types, &sp, &pp, &[1, 9]), vec![(9, 2)]);
    }

    #[test]
    fn the_assigner_asks_once_at_time_zero_when_all_types_and_players_are_there() {
        let mut a = HeteroAssigner::new();
        a.handle(&ServerMessage::ServerParam(Box::default()));
        a.handle(&ServerMessage::PlayerParam(Box::new(PlayerParams {
            player_types: 3,
            ..PlayerParams::default()
        })));
        let before = Some(PlayMode::BeforeKickOff);
        assert_eq!(a.poll(Some(0), before, &[2, 3], |_| true), Poll::Wait);
        for (id, t) in [
            (0, PlayerTypeTraits::default()),
            (1, traits(0.5, 0.006, 45.0)),
            (2, traits(0.45, 0.0058, 47.0)),
        ] {
            a.handle(&ServerMessage::PlayerType(Box::new(
                bridge::params::PlayerType { id, traits: t },
            )));
        }
        assert!(a.types_known());
        // Player 3 is not on the field yet.
        assert_eq!(a.poll(Some(0), before, &[2, 3], |u| u == 2), Poll::Wait);
        assert_eq!(
            a.poll(Some(0), before, &[2, 3], |_| true),
            Poll::Ask(vec![(2, 1), (3, 2)])
        );
        assert!(a.sent());
        assert_eq!(a.poll(Some(0), before, &[2, 3], |_| true), Poll::Done);
    }

    #[test]
    fn after_the_kick_off_it_never_asks() {
        let mut a = HeteroAssigner::new();
        a.handle(&ServerMessage::ServerParam(Box::default()));
        a.handle(&ServerMessage::PlayerParam(Box::new(PlayerParams {
            player_types: 1,
            ..PlayerParams::default()
        })));
        a.handle(&ServerMessage::PlayerType(Box::default()));
        assert_eq!(
            a.poll(Some(5), Some(PlayMode::PlayOn), &[2], |_| true),
            Poll::Missed
        );
        assert!(a.sent());
        assert_eq!(
            a.poll(Some(0), Some(PlayMode::BeforeKickOff), &[2], |_| true),
            Poll::Done
        );
    }
}
