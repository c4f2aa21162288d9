//! `insert_transfer(m, r, s)` (Section IV-B): split robot r's transport of item m with robot s.
//!
//! For every pair of consecutive actions `(a, b)` of r while it holds m and `(c, d)` of s, a
//! transfer point is chosen ([`crate::points`]) and two variants are tried:
//! - **s delivers** (`delivers.rs`): r hands m to s at the point (TransferSend after `a`), r's
//!   release of m (its Deliver, or its TransferSend to a third robot) moves to s, at s's best
//!   position after the TransferReceive;
//! - **s retrieves** (`retrieves.rs`): r's acquisition of m (its Retrieve, or TransferReceive
//!   from a third robot) moves to s, at s's best position before s's TransferSend, and r
//!   receives m at the point.
//!
//! Each candidate is priced (`price.rs`) by the change in total cost over every robot linked to
//! r or s, with times from the temporal network, which also rejects deadlocks (robots waiting
//! on each other in a cycle) and missed hard bounds. Capacity is checked on both plans.
//!
//! **Budget r_B**: s is skipped when both ends of m's portion of r's route are further than s's
//! budget from s's planned path (the union of the shortest paths of its legs; the budget is the
//! joining robot's, since it bounds how far s leaves its route). Lower bounds on each
//! candidate's cost skip candidates that cannot beat the best so far before the network is
//! solved: each is a function in `bounds.rs` and a row of `docs/transfer-bounds.md`.
//!
//! Joint bids ([`best_joint`]) use the "s delivers" variant on a plan with the new item virtually
//! inserted, so an item no single robot can serve in time can still be accepted.
//!
//! Reading order: `search_transfer` below (the search in outline), then `holder.rs` (what the
//! holder side allows), `search.rs` (one bid's state), `delivers.rs` / `retrieves.rs` (the
//! candidate loops), `candidates.rs` (what a candidate is), `bounds.rs` and `price.rs`.

mod bounds;
mod candidates;
pub mod chain;
mod delivers;
mod holder;
mod price;
mod retrieves;
mod search;
mod tied_runs;

pub use bounds::{Bound, BoundSet};
pub use chain::best_chain;
pub use holder::{holder_side, Holder};

use candidates::{Class, PerClass};
use search::Search;
use tied_runs::TiedRuns;

use crate::insert::{fixed_prefix, item_actions};
use crate::map::{Metric, NodeId};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{Evaluator, Move, MoveKind};
use crate::schedule::{Action, Schedule};
use crate::tol;
use crate::units::{Cost, Dist};

/// Which of a transfer bid's candidates to search. A candidate is a *head* candidate when it
/// reads a robot's Start: the hand-over or the moved action sits on s's first leg, or r drops
/// the action right after its Start. Every other (*tail*) candidate is priced from the actions
/// and times after Start alone (and the time the robot reaches its second action), so its best
/// can be cached under the plans' tail versions while robots move on schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// Every candidate.
    All,
    /// Only candidates that read a Start.
    Head,
    /// Only candidates that do not.
    Tail,
}

impl Part {
    /// Whether the candidates are split into head and tail classes, and which are wanted.
    fn classes(self) -> (bool, [bool; 2]) {
        match self {
            Part::All => (false, [true, false]),
            Part::Head => (true, [true, false]),
            Part::Tail => (true, [false, true]),
        }
    }
}

/// Reusable buffers for transfer evaluation, and the bounds the search uses.
#[derive(Clone, Debug, Default)]
pub struct TransferScratch {
    r_seq: Vec<Action>,
    s_seq: Vec<Action>,
    best_r: PerClass<Vec<Action>>,
    best_s: PerClass<Vec<Action>>,
    pts: Vec<NodeId>,
    base: Vec<Action>,
    bounds: BoundSet,
    /// The joining robot's runs through ties (see [`TiedRuns`]).
    runs: TiedRuns,
}

impl TransferScratch {
    /// With `on`, searches with this scratch price every candidate: no lower bound skips one
    /// (capacity, windows, the budget r_B and the candidate classes still apply). The best
    /// bids must be the same either way; tests compare the two.
    pub fn set_exhaustive(&mut self, on: bool) {
        self.bounds = if on { BoundSet::NONE } else { BoundSet::ALL };
    }

    /// Searches with this scratch use only the bounds in `bounds` (all by default); the
    /// best bids must be the same whichever are on.
    pub fn set_bounds(&mut self, bounds: BoundSet) {
        self.bounds = bounds;
    }
}

/// Position of the first hand-over in `actions` (their length if none).
fn first_tie(actions: &[Action]) -> usize {
    actions
        .iter()
        .position(|a| a.kind.is_transfer())
        .unwrap_or(actions.len())
}

/// Least distance from `x` to robot `s`'s planned path.
pub fn dist_to_plan(sc: &Scenario, seq: &[Action], x: NodeId) -> Dist {
    let map = &*sc.map;
    let mut best = Dist::INFINITY;
    let mut any = false;
    for w in seq.windows(2) {
        if let (Some(a), Some(b)) = (w[0].loc, w[1].loc) {
            best = best.min(map.dist_to_leg(x, a, b));
            any = true;
        }
    }
    if !any {
        if let Some(a) = seq.iter().find_map(|a| a.loc) {
            best = map.dist(a, x).min(map.dist(x, a));
        }
    }
    best
}

/// The budget test alone: can robot `s` be within its budget of either end of an item's portion
/// of another robot's route? Cheap; callers use it to skip pairs before any other work.
pub fn within_budget(
    sc: &Scenario,
    sched: &Schedule,
    s: RobotIdx,
    ends: [Option<NodeId>; 2],
) -> bool {
    let budget = sc.robots[s].budget;
    let ss = &sched.plans[s].actions;
    let map = Metric::of(&*sc.map);
    let mut any_leg = false;
    for w in ss.windows(2) {
        if let (Some(a), Some(b)) = (w[0].loc, w[1].loc) {
            any_leg = true;
            if ends
                .iter()
                .flatten()
                .any(|&x| map.dist_to_leg(x, a, b) <= budget)
            {
                return true;
            }
        }
    }
    !any_leg
        && ends
            .iter()
            .flatten()
            .any(|&x| dist_to_plan(sc, ss, x) <= budget)
}

/// The best transfer of item `m`, transported by `r`, to or from robot `s`: a move that lowers
/// total cost, or `None`. `part` limits the search to the candidates that read a Start or to
/// those that do not (see [`Part`]).
#[allow(clippy::too_many_arguments)]
pub fn best_transfer(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    part: Part,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    let holder = holder_side(sc, sched, m, r, ev)?;
    let (split, want) = part.classes();
    let [head, tail] = search_transfer(sc, sched, &holder, s, ev, ws, split, want, false);
    head.or(tail)
}

/// The best head and the best tail transfer of the item `holder` describes to or from robot
/// `s` (see [`Part`]), searched in one pass; `want` says which to search. With
/// `budget_checked` the caller has already found s [`within_budget`].
#[allow(clippy::too_many_arguments)]
pub fn best_transfer_parts(
    sc: &Scenario,
    sched: &Schedule,
    holder: &Holder,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    want: [bool; 2],
    budget_checked: bool,
) -> [Option<Move>; 2] {
    ev.note_read(holder.r);
    ev.note_read(s);
    search_transfer(sc, sched, holder, s, ev, ws, true, want, budget_checked)
}

/// The search in outline: the cheap filters (same robot, size, s already has m, budget), the
/// whole-bid bound per variant and class, then both variants' candidate loops, and the best
/// candidate per class as a move.
#[allow(clippy::too_many_arguments)]
fn search_transfer(
    sc: &Scenario,
    sched: &Schedule,
    holder: &Holder,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    split: bool,
    want: [bool; 2],
    budget_checked: bool,
) -> [Option<Move>; 2] {
    let (m, r, p, q) = (holder.m, holder.r, holder.p, holder.q);
    if r == s || sc.items[m].size > sc.robots[s].capacity {
        return [None, None];
    }
    let rs = &sched.plans[r].actions;
    if sched.plans[s].actions.iter().any(|a| a.item == Some(m)) {
        return [None, None];
    }
    if !budget_checked && !within_budget(sc, sched, s, [rs[p].loc, rs[q].loc]) {
        return [None, None];
    }
    for &x in holder.reads() {
        ev.note_read(x);
    }
    let fixed = sc.params.transfer_cost + unused_cost(sc, sched, s);
    // Transfer bids are valid only when they lower total cost.
    let mut search =
        Search::new(sc, sched, m, (r, s), ws.bounds, fixed, -tol::MIN_GAIN).with_holder(holder);
    search.split = split;
    search.want = PerClass(want);
    if !search.close_hopeless_classes(holder) {
        return [None, None];
    }
    let mut runs = std::mem::take(&mut ws.runs);
    runs.begin(s, r);
    search.s_delivers(rs, p, q, ev, ws, &mut runs);
    search.s_retrieves(p, q, ev, ws, &mut runs);
    runs.note_reads(ev);
    ws.runs = runs;
    let found = |c: Class| {
        (search.want[c] && search.best[c] < -tol::MIN_GAIN).then(|| Move {
            kind: MoveKind::Transfer,
            item: m,
            delta: Cost(search.best[c]),
            changes: vec![(r, ws.best_r[c].clone()), (s, ws.best_s[c].clone())],
        })
    };
    [found(Class::Head), found(Class::Tail)]
}

/// The robot fixed cost robot `x` adds when a move starts using it (0 when already used).
fn unused_cost(sc: &Scenario, sched: &Schedule, x: RobotIdx) -> f64 {
    if sched.plans[x].is_used() {
        0.0
    } else {
        sc.params.robot_fixed_cost
    }
}

/// The best joint bid for unassigned item `m`: `r` retrieves it and hands it to `s`, who
/// delivers. Any cost (it competes with plain insertions); `None` when infeasible.
pub fn best_joint(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    let it = &sc.items[m];
    if r == s || it.size > sc.robots[s].capacity || it.size > sc.robots[r].capacity {
        return None;
    }
    // Zones: r must reach the pickup, s the dropoff, and the two must share a node to meet.
    if !sc.may_visit(r, Some(it.pickup))
        || !sc.may_visit(s, Some(it.dropoff))
        || !crate::model::share_a_node(sc, r, s)
    {
        return None;
    }
    let fixed = sc.params.transfer_cost + unused_cost(sc, sched, r) + unused_cost(sc, sched, s);
    let mut search = Search::new(sc, sched, m, (r, s), ws.bounds, fixed, f64::INFINITY);
    search.joint = true;
    let (pa, da) = item_actions(sc, m);
    let rs = &sched.plans[r].actions;
    let n = rs.len();
    let vr = sc.robots[r].speed;
    let carry = pa.dur.0 + search.map.dist(it.pickup, it.dropoff).0 / vr.max(sc.robots[s].speed);
    let (times, latest) = (&sched.plans[r].times, search.rates.latest);
    let deadline = search.on(Bound::JointDeadline) && search.rates.m_hard;
    if deadline {
        // A hand-over after one of r's actions comes no sooner than r begins it, no earlier
        // than its stored time, and m is delivered after the hand-over: from the first action
        // begun past the deadline (in `base`, one further on: the pickup goes before it), none.
        // Every position tried below has its own action before that one (else its pickup is
        // past the deadline too, times only growing along a plan), so one cut serves them all.
        search.handover_end = (fixed_prefix(rs)..n - 1)
            .find(|&j| bounds::joint_misses_deadline(times[j].0, 0.0, latest))
            .map_or(usize::MAX, |j| j + 1);
    }
    let mut base = std::mem::take(&mut ws.base);
    let mut runs = std::mem::take(&mut ws.runs);
    runs.begin(s, r);
    for i in fixed_prefix(rs)..n - 1 {
        if deadline {
            let at_pickup = crate::timing::arrival(search.map, vr, times[i].0, &rs[i], &pa);
            if bounds::joint_misses_deadline(at_pickup, carry, latest) {
                continue;
            }
        }
        base.clear();
        base.extend_from_slice(&rs[..=i]);
        base.push(pa);
        base.extend_from_slice(&rs[i + 1..n - 1]);
        base.push(da);
        base.push(rs[n - 1]);
        search.s_delivers(&base, i + 1, base.len() - 2, ev, ws, &mut runs);
    }
    ws.base = base;
    runs.note_reads(ev);
    ws.runs = runs;
    search.best[Class::Head].is_finite().then(|| Move {
        kind: MoveKind::Joint,
        item: m,
        delta: Cost(search.best[Class::Head]),
        changes: vec![
            (r, ws.best_r[Class::Head].clone()),
            (s, ws.best_s[Class::Head].clone()),
        ],
    })
}
