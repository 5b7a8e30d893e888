//! The learned pass evaluation: L2's h2 (Stone and Veloso, *Layered Learning*, section
//! on L2) beside the analytic `best_pass` of the external behaviour.
//!
//! F2 is read from my own world state ([`pass_view`]): where I am and face, and every
//! teammate and opponent I believe in, with the cycles since I saw each, in our team's
//! frame (attacking +x, as the training passer did). h2 gives each candidate receiver
//! O2 in [-1, 1] ([`learn::l2::H2::evaluate`]); the best is chosen ([`learned_choice`]).
//! The analytic chooser ([`analytic_choice`]) is the external behaviour's `best_pass`,
//! falling back to the widest path margin when it finds no safe pass (the Table 4
//! choosers must pass).

use std::sync::Arc;

use learn::l2::{H2, Known, PassView};

use crate::world::WorldState;

/// h2, shared by its users.
pub type SharedH2 = Arc<H2>;

/// The kick the training passer made (rcssserver `kick` power; `learn::l2::PassParams`'s
/// default), which F2's path features assume.
pub const PASS_POWER: f64 = 70.0;

/// My view for F2, and the uniform number of each teammate in it (`None`: not known,
/// so never a receiver but still counted).
pub fn pass_view(w: &WorldState) -> (PassView, Vec<Option<u8>>) {
    let ours = |p: crate::world::Vec2| {
        let q = w.to_ours(p);
        (q.x, q.y)
    };
    let me = w.me();
    let mut unums = Vec::new();
    let mut teammates = Vec::new();
    for t in w.teammates() {
        teammates.push(Known {
            pos: ours(t.pos.value),
            age: t.pos.age as f64,
        });
        unums.push(t.unum);
    }
    let opponents = w
        .opponents()
        .map(|o| Known {
            pos: ours(o.pos.value),
            age: o.pos.age as f64,
        })
        .collect();
    (
        PassView {
            passer: ours(me.pos),
            body: w.to_ours_angle(me.body),
            teammates,
            opponents,
        },
        unums,
    )
}

/// The candidates a pass may go to, as `best_pass` takes them: teammates known by
/// number, seen recently (confidence above 0.4), not the goalie, 4 to 40 m away. Their
/// indices in the view's teammates.
pub fn candidates(w: &WorldState, view: &PassView, unums: &[Option<u8>]) -> Vec<usize> {
    w.teammates()
        .enumerate()
        .filter(|(k, t)| {
            let d = ((view.teammates[*k].pos.0 - view.passer.0).powi(2)
                + (view.teammates[*k].pos.1 - view.passer.1).powi(2))
            .sqrt();
            unums[*k].is_some() && t.confidence() > 0.4 && !t.goalie && (4.0..40.0).contains(&d)
        })
        .map(|(k, _)| k)
        .collect()
}

/// h2's choice among the teammates `only` allows (all candidates when `None`): the
/// receiver's number and its O2.
pub fn learned_choice(w: &WorldState, h2: &H2, only: Option<&[u8]>) -> Option<(u8, f64)> {
    let (view, unums) = pass_view(w);
    let cands: Vec<usize> = candidates(w, &view, &unums)
        .into_iter()
        .filter(|&k| only.is_none_or(|o| unums[k].is_some_and(|u| o.contains(&u))))
        .collect();
    let (k, o2) = learn::l2::choose(h2.tree(), &view, &cands, PASS_POWER)?;
    Some((unums[k]?, o2))
}

/// The analytic choice among `only` (all when `None`): `best_pass`'s pick when it is
/// one of them, else the candidate whose path an opponent cuts latest.
pub fn analytic_choice(w: &WorldState, only: Option<&[u8]>) -> Option<u8> {
    let opponents = crate::team::external::path_opponents(w);
    if let Some((u, _, _)) = crate::team::external::best_pass(w, &opponents)
        && only.is_none_or(|o| o.contains(&u))
    {
        return Some(u);
    }
    let me = w.me().pos;
    let sp = &w.params().server;
    let mut best: Option<(f64, u8)> = None;
    for t in w.teammates().filter(|t| !t.goalie) {
        let Some(u) = t.unum else { continue };
        if only.is_some_and(|o| !o.contains(&u)) {
            continue;
        }
        let line = t.pos.value - me;
        let len = line.norm();
        if len < 1e-6 {
            continue;
        }
        let v0 = crate::world::motion::ball_first_speed_for(sp, len, 1.2).min(sp.ball_speed_max);
        let (margin, travelled) = crate::world::motion::ball_path_margin(
            sp,
            me,
            line / len,
            v0,
            len,
            60,
            1.0,
            &opponents,
            0.0,
        );
        let score = margin + travelled / len;
        if best.is_none_or(|b| score > b.0) {
            best = Some((score, u));
        }
    }
    best.map(|b| b.1)
}
