//! The internal behaviours: they read the situation, the internal state and the
//! locker-room agreement, and update the internal state.
//!
//! Run once per cycle, just before the external behaviour, in this order: adopt a
//! pending agreement at a kick-off; the formation (the agreement's time-and-score rule,
//! the coach's switches); the teammate-to-position map (role switching); the set play;
//! the position target (flexible positions); marking (captains assign, members adopt).

use config::{Agreement, Area, BallReaction, Formation, Marking, Point, SetPlayKind, UnitKind};

use super::internal::{
    ActiveSetPlay, FormationBelief, FormationSource, InternalState, LockerRoom, PositionMap,
    PositionTarget, SetPlayAction,
};
use super::situation::{Phase, Situation};

/// Messages for teammates that the internal behaviours want sent.
#[derive(Debug, Clone, PartialEq)]
pub enum Outgoing {
    /// I take `position`; `swap_with` takes mine. Without `swap_with`, a claim: the
    /// position I hold now, re-announced (see `PositionMap`).
    RoleSwitch { position: u8, swap_with: Option<u8> },
    /// (As captain) `marker` marks opponent `opponent`.
    Mark { marker: u8, opponent: u8 },
}

/// What arrived for the internal behaviours since the last cycle.
#[derive(Debug, Default)]
pub struct Inbox {
    /// Teammates' role switches: (sender, position, swap_with, cycle).
    pub role_switches: Vec<(u8, u8, Option<u8>, u32)>,
    /// Captains' marking assignments: (captain, marker, opponent, cycle).
    pub marks: Vec<(u8, u8, u8, u32)>,
    /// A coach's formation switch: (formation, effective cycle).
    pub formation_switch: Option<(String, u32)>,
    /// A new locker-room agreement from the coach (validated by construction).
    pub agreement: Option<Agreement>,
}

/// How far the ball pulls a `shift` position toward it, and a `chase` position.
/// (CMUnited's flexible positions: within the home range, a player moves toward the
/// ball; `hold` positions stay home.)
const SHIFT_PULL: f64 = 0.45;
const CHASE_PULL: f64 = 0.8;
/// A player announces a role switch only this often.
const ROLE_SWITCH_PERIOD: u32 = 30;
/// Every player re-announces the position it holds this often (staggered by uniform
/// number), so the team's position maps agree again after a lost announcement.
const POSITION_CLAIM_PERIOD: u32 = 20;
/// A captain re-sends marking assignments this often.
const MARK_PERIOD: u32 = 10;
/// Marks older than this are forgotten.
const MARK_TTL: u32 = 50;
/// How long the taker of a set piece leaves the ball alone after its kick.
const AVOID_AFTER_SET_PIECE: u32 = 20;

impl InternalState {
    /// The internal state at connection: the agreement's initial formation, player N in
    /// position N.
    pub fn new(unum: u8, goalie: bool, locker: &LockerRoom, rigid: bool) -> Self {
        let a = locker.current();
        let f = a.initial_formation();
        let position = unum.clamp(1, 11);
        InternalState {
            unum,
            goalie,
            formation: FormationBelief {
                name: f.name.clone(),
                adopted_cycle: 0,
                source: FormationSource::Initial,
            },
            position_map: PositionMap::default(),
            target: target_for(f, position, None, rigid, None),
            set_play: None,
            memory: Default::default(),
            agreement_version: a.version().to_string(),
            agreement_hash: a.hash().to_string(),
            agreement_adopted_cycle: 0,
            rigid,
        }
    }
}

/// Run the internal behaviours for one cycle.
pub fn run(
    sit: &Situation,
    st: &mut InternalState,
    locker: &mut LockerRoom,
    inbox: Inbox,
) -> Vec<Outgoing> {
    let mut out = Vec::new();
    let phase_changed = sit.cycle != st.memory.last_phase_change && is_new_phase(sit, st);

    // 1. A new agreement waits for the next kick-off, so the whole team changes at once.
    if let Some(a) = inbox.agreement {
        locker.offer_for_next_kick_off(a);
    }
    let at_kick_off = matches!(
        sit.phase,
        Phase::BeforeKickOff
            | Phase::OurSetPiece(SetPlayKind::KickOff)
            | Phase::TheirSetPiece(SetPlayKind::KickOff)
    );
    if at_kick_off && locker.adopt_pending() {
        let a = locker.current();
        st.agreement_version = a.version().to_string();
        st.agreement_hash = a.hash().to_string();
        st.agreement_adopted_cycle = sit.cycle;
        st.formation = FormationBelief {
            name: a.initial_formation().name.clone(),
            adopted_cycle: sit.cycle,
            source: FormationSource::Initial,
        };
        st.memory.last_rule_check = None;
        st.position_map.reset();
        tracing::info!(version = %st.agreement_version, "adopted the new locker-room agreement at the kick-off");
    }
    let agreement = locker.current();

    // 2. The formation.
    if let Some(sw) = inbox.formation_switch {
        if agreement.formation(&sw.0).is_some() {
            st.memory.pending_switch = Some(sw);
        } else {
            tracing::warn!(formation = %sw.0, "coach switch to a formation the agreement lacks; ignored");
        }
    }
    update_formation(sit, st, agreement, phase_changed || at_kick_off);

    let formation = agreement
        .formation(&st.formation.name)
        .unwrap_or_else(|| agreement.initial_formation());

    // 3. Positions: the map resets at kick-offs (the locker-room convention), follows
    // teammates' announced switches, and my own.
    if at_kick_off {
        st.position_map.reset();
    }
    if !st.rigid {
        let mut switches = inbox.role_switches;
        // Conflicts resolve by rule: older switches first, then the lower uniform number.
        switches.sort_by_key(|&(from, _, _, cycle)| (cycle, from));
        for (from, position, swap_with, cycle) in switches {
            if swap_with.is_some() {
                st.position_map.swap_into_at(from, position, cycle);
            } else {
                st.position_map.claim(from, position, cycle);
            }
        }
        if let Some(sw) = consider_role_switch(sit, st, formation) {
            out.push(sw);
        } else if sit.phase == Phase::PlayOn
            && !st.goalie
            && (sit.cycle + 3 * u32::from(st.unum)).is_multiple_of(POSITION_CLAIM_PERIOD)
        {
            // The heartbeat: my position as I hold it, so a teammate who missed a switch
            // catches up (see `PositionMap`).
            out.push(Outgoing::RoleSwitch {
                position: st.position_map.position_of(st.unum),
                swap_with: None,
            });
        }
    }

    // 4. The set play.
    // The rigid team keeps its set plays: it differs only in positioning.
    st.set_play = resolve_set_play(sit, st, agreement, formation);

    // 5. Where my position wants me.
    let position = st.position_map.position_of(st.unum);
    let ctx = SpotContext {
        ball: sit.ball,
        offside_line: sit.offside_line,
        our_ball: sit.our_ball,
        deepest_opponent: deepest_opponent(sit),
    };
    st.target = target_in(formation, position, &ctx, st.rigid);
    // The back line's offside line and the spacing are skills both teams keep.
    apply_hold_line(sit, st, formation, &ctx);
    apply_spacing(st, formation, &ctx);

    // 6. Marking.
    for (captain, marker, opponent, cycle) in inbox.marks {
        if marker == st.unum
            && is_captain_of_my_unit(formation, &st.position_map, captain, position)
        {
            st.memory.mark = Some((opponent, cycle));
        }
    }
    if st
        .memory
        .mark
        .is_some_and(|(_, c)| sit.cycle.saturating_sub(c) > MARK_TTL)
    {
        st.memory.mark = None;
    }
    if sit.phase == Phase::PlayOn {
        out.extend(assign_marks(sit, st, formation));
    }

    // 7. My own set-piece kick: leave the ball to the others for a while.
    let our_restart = matches!(sit.phase, Phase::OurSetPiece(_) | Phase::OurGoalieHasBall);
    if st.memory.prev_set_piece && sit.my_kicks > st.memory.prev_kicks {
        st.memory.avoid_ball_until = Some(sit.cycle + AVOID_AFTER_SET_PIECE);
    }
    if st.memory.avoid_ball_until.is_some_and(|c| sit.cycle >= c) {
        st.memory.avoid_ball_until = None;
    }
    st.memory.prev_set_piece = our_restart;
    st.memory.prev_kicks = sit.my_kicks;

    if phase_changed {
        st.memory.last_phase_change = sit.cycle;
    }
    out
}

fn is_new_phase(sit: &Situation, st: &InternalState) -> bool {
    // The phase is a stoppage and we have not yet handled a change at this cycle.
    sit.phase.is_stoppage() && st.memory.last_phase_change != sit.cycle
}

/// The formation-switch rule is evaluated at stoppages (every agent sees the same play
/// mode change at the same cycle, so the team switches together); its result is
/// adopted when it changes. A coach's switch applies from its cycle and stands until
/// the rule's result changes again.
fn update_formation(
    sit: &Situation,
    st: &mut InternalState,
    agreement: &Agreement,
    stoppage: bool,
) {
    if let Some((name, at)) = st.memory.pending_switch.clone()
        && sit.cycle >= at
    {
        if st.formation.name != name {
            st.formation = FormationBelief {
                name: name.clone(),
                adopted_cycle: sit.cycle,
                source: FormationSource::Coach,
            };
        }
        st.memory.pending_switch = None;
    }
    if !stoppage {
        return;
    }
    let wanted = agreement
        .evaluate_switch_rule(sit.cycles_remaining, sit.goal_difference)
        .to_string();
    let check_key = rule_key(&wanted);
    if st.memory.last_rule_check != Some(check_key) {
        st.memory.last_rule_check = Some(check_key);
        if st.formation.name != wanted {
            st.formation = FormationBelief {
                name: wanted,
                adopted_cycle: sit.cycle,
                source: FormationSource::Rule,
            };
        }
    }
}

/// A compact identity for the rule's output, to notice when it changes.
fn rule_key(name: &str) -> u32 {
    name.bytes().fold(2166136261u32, |h, b| {
        (h ^ u32::from(b)).wrapping_mul(16777619)
    })
}

/// The flexible position's target for a ball at `ball`.
/// What the flexible spot depends on: the same for every teammate, so every agent can
/// compute every position's spot (used for spacing and the back line).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotContext {
    pub ball: Option<Point>,
    pub offside_line: Option<f64>,
    /// We have (or are about to win) the ball: attackers push forward.
    pub our_ball: bool,
    /// The x of their outfield player nearest our goal line (well enough seen).
    pub deepest_opponent: Option<f64>,
}

/// The x of their outfield player nearest our goal line, among those seen well enough
/// (their goalie excluded: the one furthest from our goal).
pub fn deepest_opponent(sit: &Situation) -> Option<f64> {
    let mut xs: Vec<f64> = sit
        .opponents
        .iter()
        .filter(|o| o.confidence > 0.3)
        .map(|o| o.pos.x)
        .collect();
    xs.sort_by(f64::total_cmp);
    // Their goalie stands deepest in their own half: leave out the furthest one when
    // it is there.
    if xs.last().is_some_and(|x| *x > 40.0) {
        xs.pop();
    }
    xs.first().copied()
}

/// How far goal-side of their deepest attacker the back line stands when they have
/// the ball.
const GOAL_SIDE_M: f64 = 2.0;

/// The flexible position's target for a ball at `ball`, out of possession.
pub fn target_for(
    f: &Formation,
    position: u8,
    ball: Option<Point>,
    rigid: bool,
    offside_line: Option<f64>,
) -> PositionTarget {
    target_in(
        f,
        position,
        &SpotContext {
            ball,
            offside_line,
            our_ball: false,
            deepest_opponent: None,
        },
        rigid,
    )
}

/// The flexible position's target in a context.
pub fn target_in(f: &Formation, position: u8, ctx: &SpotContext, rigid: bool) -> PositionTarget {
    let (ball, offside_line) = (ctx.ball, ctx.offside_line);
    let (p, max_chasers) = match f.position(position) {
        Some(p) => {
            let chasers = f
                .units_containing(position)
                .map(|u| u.max_chasers)
                .min()
                .unwrap_or(1);
            (p.clone(), chasers)
        }
        None => {
            // A validated formation has 11 positions; this is unreachable in practice, but a
            // safe fallback beats a panic.
            let home = Point::new(-20.0, 0.0);
            (
                config::Position {
                    role: "reserve".into(),
                    home,
                    home_range: Area::Circle(config::Circle {
                        centre: home,
                        radius: 10.0,
                    }),
                    max_range: Area::Circle(config::Circle {
                        centre: home,
                        radius: 30.0,
                    }),
                    ball_reaction: BallReaction::Shift,
                    marking: Marking::None,
                },
                1,
            )
        }
    };
    let mut spot = match (ball, rigid) {
        (Some(b), false) => flexible_spot(&p, b, offside_line, position == 1, ctx.our_ball),
        _ => p.home,
    };
    // Out of possession the back line stays goal-side of their deepest attacker, even
    // below its home range: a striker behind our defenders has a free run at the goal
    // (helios-base's forwards wait at our back line for the cross). A skill both the
    // flexible and the rigid team keep, like the rest of the back line's.
    if position != 1
        && !ctx.our_ball
        && Line::of(p.home) == Line::Back
        && let Some(d) = ctx.deepest_opponent
    {
        spot.x = spot.x.min(d - GOAL_SIDE_M).max(-48.0);
    }
    PositionTarget {
        position,
        role: p.role.clone(),
        home: p.home,
        home_range: p.home_range,
        max_range: p.max_range,
        ball_reaction: p.ball_reaction,
        marking: p.marking,
        spot,
        max_chasers,
    }
}

/// Which line a position plays in, by its home depth (the team attacks +x): the
/// positioning rules move each line by its own distances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Line {
    /// Home beyond x = -12.
    Forward,
    /// Home beyond x = -30.
    Midfield,
    /// The back line and the goalie.
    Back,
}

impl Line {
    pub fn of(home: Point) -> Line {
        if home.x > -12.0 {
            Line::Forward
        } else if home.x > -30.0 {
            Line::Midfield
        } else {
            Line::Back
        }
    }
}

/// Within the home range, move toward the ball by the position's reaction; stay onside.
/// In possession, attackers get in front of the ball to receive passes.
fn flexible_spot(
    p: &config::Position,
    ball: Point,
    offside_line: Option<f64>,
    goalie: bool,
    our_ball: bool,
) -> Point {
    let pull = match p.ball_reaction {
        BallReaction::Hold => 0.0,
        BallReaction::Shift => SHIFT_PULL,
        BallReaction::Chase => CHASE_PULL,
    };
    // Forwards stay up when the ball is behind them, ready for the counter-attack; the
    // rest of the team drops with the ball.
    let line = Line::of(p.home);
    let pull_x = if line == Line::Forward && ball.x < p.home.x {
        pull * 0.4
    } else {
        pull
    };
    let mut wanted = Point::new(
        p.home.x + pull_x * (ball.x - p.home.x),
        p.home.y + pull * (ball.y - p.home.y),
    );
    if !our_ball && !goalie && ball.x > 0.0 {
        // A loose or contested ball in their half: the forwards stay level with it and
        // the midfield close behind, for the second ball and the rebound (their pull
        // alone leaves a forward 15 m short of a ball in their penalty area).
        let behind = match line {
            Line::Forward => 2.0,
            Line::Midfield => 10.0,
            Line::Back => f64::INFINITY,
        };
        wanted.x = wanted.x.max(ball.x - behind);
    }
    if our_ball && !goalie {
        // In possession the team moves up: how far ahead of the ball each line plays,
        // by its home depth (forwards ahead to receive, midfield level, the back line
        // behind), in its own lane rather than the ball's.
        let ahead = match line {
            Line::Forward => 18.0,
            Line::Midfield => 6.0,
            Line::Back => -12.0,
        };
        wanted.x = wanted.x.max(ball.x + ahead);
        wanted.y = p.home.y + 0.35 * (ball.y - p.home.y);
    }
    let mut spot = config::nearest_point_in(&p.home_range, wanted);
    if !goalie && let Some(line) = offside_line {
        // Never stand offside: keep half a metre behind their second-last defender (or
        // the ball, whichever is further forward).
        let limit = line.max(ball.x) - 0.5;
        if spot.x > limit {
            spot.x = limit;
        }
    }
    spot
}

/// A back line that holds its line steps up and drops back together: its members stand
/// level with the rearmost of their shifted spots.
fn apply_hold_line(sit: &Situation, st: &mut InternalState, f: &Formation, ctx: &SpotContext) {
    let _ = sit;
    let position = st.target.position;
    for unit in f.units_containing(position) {
        if !unit.hold_line {
            continue;
        }
        let rearmost = unit
            .members
            .iter()
            .filter_map(|role| f.unum_of(role))
            .map(|pos| target_in(f, pos, ctx, st.rigid).spot.x)
            .fold(f64::INFINITY, f64::min);
        if rearmost.is_finite() && st.target.spot.x > rearmost {
            st.target.spot.x = rearmost;
        }
    }
}

/// Keep apart from teammates' spots (the unit's `min_spacing_m`): every agent computes
/// every position's spot the same way, so each pushes itself half the overlap away and
/// the pair separates without talking.
fn apply_spacing(st: &mut InternalState, f: &Formation, ctx: &SpotContext) {
    let me = st.target.position;
    let spacing = f
        .units_containing(me)
        .map(|u| u.min_spacing_m)
        .fold(8.0f64, f64::min);
    let mut spot = st.target.spot;
    for pos in 2..=11u8 {
        if pos == me {
            continue;
        }
        let other = target_in(f, pos, ctx, st.rigid).spot;
        let (dx, dy) = (spot.x - other.x, spot.y - other.y);
        let d = (dx * dx + dy * dy).sqrt();
        if d < spacing {
            // Equal spots: break the tie by position number.
            let (ux, uy) = if d > 1e-6 {
                (dx / d, dy / d)
            } else if me < pos {
                (0.0, -1.0)
            } else {
                (0.0, 1.0)
            };
            let push = (spacing - d) / 2.0;
            spot = Point::new(spot.x + ux * push, spot.y + uy * push);
        }
    }
    st.target.spot = config::nearest_point_in(&st.target.home_range, spot.clamped_to_pitch());
}

/// Role switching while acting: when I've followed play far from my position and I'm
/// now nearest to another position of my unit whose holder is further from it than I
/// am, I take that position and the holder takes mine. Announced to teammates; every
/// position stays filled and none twice (the map is a bijection by construction).
fn consider_role_switch(
    sit: &Situation,
    st: &mut InternalState,
    f: &Formation,
) -> Option<Outgoing> {
    if sit.phase != Phase::PlayOn || st.goalie {
        return None;
    }
    if st
        .memory
        .last_role_switch
        .is_some_and(|c| sit.cycle.saturating_sub(c) < ROLE_SWITCH_PERIOD)
    {
        return None;
    }
    let mine = st.position_map.position_of(st.unum);
    let my_home = f.position(mine)?.home;
    let my_dist = sit.me.distance(my_home);
    if my_dist < 15.0 {
        return None;
    }
    let mut best: Option<(u8, u8, f64)> = None;
    for unit in f.units_containing(mine).filter(|u| u.position_switching) {
        for role in &unit.members {
            let Some(pos) = f.unum_of(role) else { continue };
            if pos == mine || pos == 1 {
                continue;
            }
            let Some(home) = f.position(pos).map(|p| p.home) else {
                continue;
            };
            let d = sit.me.distance(home);
            let holder = st.position_map.holder_of(pos)?;
            let holder_d = sit
                .teammate(holder)
                .map(|h| h.distance(home))
                .unwrap_or(f64::INFINITY);
            if d + 5.0 < my_dist && d < holder_d && best.is_none_or(|b| d < b.2) {
                best = Some((pos, holder, d));
            }
        }
    }
    let (pos, holder, _) = best?;
    st.position_map.swap_into_at(st.unum, pos, sit.cycle);
    st.memory.last_role_switch = Some(sit.cycle);
    Some(Outgoing::RoleSwitch {
        position: pos,
        swap_with: Some(holder),
    })
}

fn resolve_set_play(
    sit: &Situation,
    st: &InternalState,
    a: &Agreement,
    f: &Formation,
) -> Option<ActiveSetPlay> {
    let (kind, side) = sit.phase.set_piece()?;
    let ball = sit.ball.unwrap_or(Point::new(0.0, 0.0));
    let resolved = a.set_play(kind, side, ball);
    let position = st.position_map.position_of(st.unum);
    let location = resolved.location_for(position, f)?;
    let (role, action) = match resolved.role_of(position) {
        Some(r) => {
            let action = match &r.behaviour {
                config::ResolvedBehaviour::PassTo { unum, target, .. } => {
                    // The set play names positions; pass to whoever holds it.
                    let receiver = st.position_map.holder_of(*unum).unwrap_or(*unum);
                    SetPlayAction::PassTo {
                        unum: receiver,
                        target: *target,
                    }
                }
                config::ResolvedBehaviour::Shoot => SetPlayAction::Shoot,
                config::ResolvedBehaviour::KickTo(p) => SetPlayAction::KickTo(*p),
                config::ResolvedBehaviour::Hold => SetPlayAction::Hold,
            };
            (Some(r.name.to_string()), action)
        }
        None => (None, SetPlayAction::Hold),
    };
    Some(ActiveSetPlay {
        kind,
        ours: side == config::Side::Ours,
        role,
        location,
        action,
        since: sit.cycle,
    })
}

fn is_captain_of_my_unit(f: &Formation, map: &PositionMap, captain: u8, my_position: u8) -> bool {
    let captain_pos = map.position_of(captain);
    f.units_containing(my_position)
        .any(|u| f.unum_of(&u.captain) == Some(captain_pos))
}

/// Captains assign man-marking: each member whose position marks man-to-man gets the
/// nearest unassigned opponent to its spot, among opponents in its max range (greedy
/// by distance, which for a handful of players is close to the optimal matching).
fn assign_marks(sit: &Situation, st: &mut InternalState, f: &Formation) -> Vec<Outgoing> {
    let my_pos = st.position_map.position_of(st.unum);
    let mut out = Vec::new();
    let due = sit.cycle % MARK_PERIOD == u32::from(st.unum) % MARK_PERIOD;
    for unit in f.units_containing(my_pos) {
        if f.unum_of(&unit.captain) != Some(my_pos) || unit.kind != UnitKind::Defenders {
            continue;
        }
        let markers: Vec<(u8, Point, Area)> = unit
            .members
            .iter()
            .filter_map(|role| {
                let pos = f.unum_of(role)?;
                let p = f.position(pos)?;
                (p.marking == Marking::Man).then(|| {
                    let unum = st.position_map.holder_of(pos).unwrap_or(pos);
                    let spot = target_for(f, pos, sit.ball, false, sit.offside_line).spot;
                    (unum, spot, p.max_range)
                })
            })
            .collect();
        let mut pairs: Vec<(f64, u8, u8)> = Vec::new();
        for (marker, spot, range) in &markers {
            for o in sit.opponents.iter().filter(|o| o.confidence > 0.3) {
                if let Some(ou) = o.unum
                    && range.contains(o.pos)
                {
                    pairs.push((spot.distance(o.pos), *marker, ou));
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut used_m = Vec::new();
        let mut used_o = Vec::new();
        for (_, m, o) in pairs {
            if used_m.contains(&m) || used_o.contains(&o) {
                continue;
            }
            used_m.push(m);
            used_o.push(o);
            if m == st.unum {
                st.memory.mark = Some((o, sit.cycle));
            } else if due {
                out.push(Outgoing::Mark {
                    marker: m,
                    opponent: o,
                });
            }
        }
    }
    out
}
