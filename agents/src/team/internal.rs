//! The internal state (the paper's: role, formation belief, teammate-to-position map,
//! current set play, memory) and the locker-room agreement as the agent holds it.
//!
//! The agreement lives in [`LockerRoom`], which only internal behaviours receive. What
//! the external behaviours need from it (where to stand, how far to go, what the set
//! play says to do) is copied into the internal state as plain data each cycle, so
//! external behaviours can act on it without ever seeing the agreement.

use std::sync::Arc;

use config::{Agreement, AgreementErrors, AgreementSlot, Area, BallReaction, Marking, Point};

/// The formation the agent believes the team is in, and since when.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FormationBelief {
    pub name: String,
    /// The cycle it was adopted.
    pub adopted_cycle: u32,
    pub source: FormationSource,
}

/// Why the team is in a formation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormationSource {
    /// The agreement's initial formation.
    Initial,
    /// The agreement's time-and-score rule, evaluated by this agent.
    Rule,
    /// A switch published by the coach.
    Coach,
}

/// Which formation position each teammate holds: a bijection between uniform numbers
/// 1..=11 and positions 1..=11. Starts as the identity (the locker-room convention:
/// player N plays position N).
///
/// Under rcssserver's hear capacity (one teammate message per listener per cycle) a
/// role-switch announcement is often not heard, and two players then believe they hold
/// the same position. So every player also re-announces the position it holds now and
/// then (a *claim*), and the map remembers when each position last changed hands: a
/// claim older than that change (plus the say latency) is stale and ignored, so a
/// player's heartbeat sent before it heard a switch cannot undo the switch.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PositionMap {
    /// `by_unum[u]` is the position of uniform number `u` (index 0 unused).
    by_unum: [u8; 12],
    /// `changed_at[p]`: the cycle position `p` last changed hands (0: never).
    changed_at: [u32; 12],
}

/// A claim must be this many cycles newer than the last change of the positions it
/// touches (a say is heard a cycle later; the bus may add a cycle or two of jitter).
pub const CLAIM_MARGIN: u32 = 5;

impl Default for PositionMap {
    fn default() -> Self {
        let mut by_unum = [0u8; 12];
        for (u, p) in by_unum.iter_mut().enumerate() {
            *p = u as u8;
        }
        PositionMap {
            by_unum,
            changed_at: [0; 12],
        }
    }
}

impl PositionMap {
    /// The position uniform number `unum` holds.
    pub fn position_of(&self, unum: u8) -> u8 {
        self.by_unum.get(usize::from(unum)).copied().unwrap_or(unum)
    }

    /// Who holds `position`.
    pub fn holder_of(&self, position: u8) -> Option<u8> {
        (1..=11u8).find(|&u| self.by_unum[usize::from(u)] == position)
    }

    /// Give `unum` the position `position`; whoever held it takes `unum`'s old one, so
    /// the map stays a bijection. Positions 1 (the goalie's) never change hands.
    pub fn swap_into(&mut self, unum: u8, position: u8) -> bool {
        if !(2..=11).contains(&unum) || !(2..=11).contains(&position) {
            return false;
        }
        let old = self.position_of(unum);
        if old == position {
            return false;
        }
        if let Some(holder) = self.holder_of(position) {
            self.by_unum[usize::from(holder)] = old;
        }
        self.by_unum[usize::from(unum)] = position;
        true
    }

    /// [`Self::swap_into`], remembering that both positions changed hands at `cycle`.
    pub fn swap_into_at(&mut self, unum: u8, position: u8, cycle: u32) -> bool {
        let old = self.position_of(unum);
        if !self.swap_into(unum, position) {
            return false;
        }
        for p in [old, position] {
            if let Some(c) = self.changed_at.get_mut(usize::from(p)) {
                *c = (*c).max(cycle);
            }
        }
        true
    }

    /// A teammate's claim, made at `cycle`, that it holds `position`: applied as a swap
    /// unless either position involved changed hands since (within [`CLAIM_MARGIN`]).
    pub fn claim(&mut self, unum: u8, position: u8, cycle: u32) -> bool {
        if !(2..=11).contains(&unum) || !(2..=11).contains(&position) {
            return false;
        }
        let old = self.position_of(unum);
        let stale = [old, position].iter().any(|&p| {
            self.changed_at
                .get(usize::from(p))
                .is_some_and(|&c| c > 0 && cycle <= c + CLAIM_MARGIN)
        });
        !stale && self.swap_into_at(unum, position, cycle)
    }

    /// Every uniform number with its position.
    pub fn iter(&self) -> impl Iterator<Item = (u8, u8)> + '_ {
        (1..=11u8).map(move |u| (u, self.by_unum[usize::from(u)]))
    }

    /// Is it a bijection of 1..=11? (Always, by construction; tests check it.)
    pub fn is_bijection(&self) -> bool {
        let mut seen = [false; 12];
        for u in 1..=11 {
            let p = usize::from(self.by_unum[u]);
            if !(1..=11).contains(&p) || seen[p] {
                return false;
            }
            seen[p] = true;
        }
        true
    }

    /// Back to the identity (at a kick-off the team lines up by the agreement).
    pub fn reset(&mut self) {
        *self = PositionMap::default();
    }
}

/// What the set play says this agent does, resolved to points in our frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveSetPlay {
    pub kind: config::SetPlayKind,
    pub ours: bool,
    /// The set-play role this agent fills, if any.
    pub role: Option<String>,
    /// Where to stand.
    pub location: Point,
    pub action: SetPlayAction,
    /// The cycle the set play began.
    pub since: u32,
}

/// A set-play behaviour with its targets resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum SetPlayAction {
    /// Pass to teammate `unum`, standing at `target`.
    PassTo {
        unum: u8,
        target: Point,
    },
    Shoot,
    KickTo(Point),
    /// Stand at the location.
    Hold,
}

/// Where this agent's position wants it, resolved for the current ball: the flexible
/// position's home, its ranges, and the point it should occupy now.
#[derive(Debug, Clone, PartialEq)]
pub struct PositionTarget {
    /// The position number (1..=11) in the current formation.
    pub position: u8,
    pub role: String,
    pub home: Point,
    pub home_range: Area,
    pub max_range: Area,
    pub ball_reaction: BallReaction,
    pub marking: Marking,
    /// The point to occupy this cycle (home shifted within the home range by the ball
    /// reaction; the home point for the rigid team).
    pub spot: Point,
    /// At most this many of my unit go for the ball at once.
    pub max_chasers: u8,
}

/// The agent's memory across cycles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Memory {
    /// The last play mode change seen (cycle).
    pub last_phase_change: u32,
    /// A coach's formation switch waiting for its cycle: (formation, effective cycle).
    pub pending_switch: Option<(String, u32)>,
    /// The opponent (uniform number) the captain assigned me to mark, and when.
    pub mark: Option<(u8, u32)>,
    /// When I last announced a role switch.
    pub last_role_switch: Option<u32>,
    /// Cycles since the team last changed formation by the rule (to avoid flapping).
    pub last_rule_check: Option<u32>,
    /// After I took a set piece, I must not touch the ball again before another player
    /// has (rcssserver's `free_kick_faults`): I leave it alone until this cycle.
    pub avoid_ball_until: Option<u32>,
    /// The phase and my kick count last cycle (to notice my set-piece kick).
    pub prev_set_piece: bool,
    pub prev_kicks: u32,
}

/// The internal state.
#[derive(Debug, Clone, PartialEq)]
pub struct InternalState {
    pub unum: u8,
    pub goalie: bool,
    pub formation: FormationBelief,
    pub position_map: PositionMap,
    pub target: PositionTarget,
    pub set_play: Option<ActiveSetPlay>,
    pub memory: Memory,
    /// The version id and content hash of the agreement in force.
    pub agreement_version: String,
    pub agreement_hash: String,
    /// The cycle that agreement was adopted (0 for the one the player started with).
    pub agreement_adopted_cycle: u32,
    /// The rigid baseline (the paper's Table 5): the same agent with flexible positioning
    /// off and nothing else: each player keeps its position (no role switching) and
    /// stands at its home point (no shift towards the ball within the home range), and
    /// goes for the ball only inside its max range. Set plays, marking, getting open,
    /// spacing, the back line and every skill stay.
    pub rigid: bool,
}

/// The locker-room agreement as the agent holds it: the one in force, and one received
/// during play that waits for the next kick-off (so the whole team changes together).
///
/// Only internal behaviours get a `&LockerRoom`; there is no path from the world state
/// or the internal state to it.
#[derive(Debug)]
pub struct LockerRoom {
    slot: AgreementSlot,
    pending: Option<Arc<Agreement>>,
}

impl LockerRoom {
    pub fn new(agreement: Agreement) -> Self {
        LockerRoom {
            slot: AgreementSlot::new(agreement),
            pending: None,
        }
    }

    /// The agreement in force.
    pub fn current(&self) -> &Agreement {
        self.slot.current()
    }

    /// A new agreement to adopt at the next kick-off. Invalid ones never get here:
    /// `Agreement` values are validated by construction (also when deserialized).
    /// Returns whether it differs from the one in force or already pending.
    pub fn offer_for_next_kick_off(&mut self, agreement: Agreement) -> bool {
        let same_as_current = agreement.hash() == self.slot.current().hash();
        let same_as_pending = self
            .pending
            .as_ref()
            .is_some_and(|p| p.hash() == agreement.hash());
        if same_as_current || same_as_pending {
            return false;
        }
        self.pending = Some(Arc::new(agreement));
        true
    }

    /// Offer an agreement straight from a loader result (e.g. a file); errors change
    /// nothing and are returned.
    pub fn offer_result(
        &mut self,
        result: Result<Agreement, AgreementErrors>,
    ) -> Result<bool, AgreementErrors> {
        result.map(|a| self.offer_for_next_kick_off(a))
    }

    /// The pending agreement's version, if any.
    pub fn pending_version(&self) -> Option<&str> {
        self.pending.as_deref().map(Agreement::version)
    }

    /// Make `agreement` the one in force at once: for a player that starts (or restarts)
    /// and fetches the team's current agreement from the coach's queryable, so it joins
    /// the team on the agreement the others already hold.
    pub fn replace_now(&mut self, agreement: Agreement) -> bool {
        self.pending = None;
        matches!(
            self.slot.offer(Ok(agreement)),
            Ok(config::Offered::Adopted { .. })
        )
    }

    /// Adopt the pending agreement (called at a kick-off). Returns whether one was adopted.
    pub(crate) fn adopt_pending(&mut self) -> bool {
        match self.pending.take() {
            Some(a) => {
                let a = Arc::try_unwrap(a).unwrap_or_else(|shared| (*shared).clone());
                self.slot.offer(Ok(a)).is_ok()
            }
            None => false,
        }
    }
}
