//! The recreate half of an iteration: putting the removed items back by regret or cheapest
//! insertion ([`Improver::recreate`]), one by one with joint bids, or by the auction
//! ([`Improver::put_back`] chooses).

use super::Improver;
use crate::insert::{best_insertion, insertion_move, Insertion};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::apply;
use crate::schedule::Schedule;
use crate::transfer::{best_chain, best_joint};
use crate::units::Cost;
use rand::seq::SliceRandom;
use rand::Rng;

impl Improver {
    /// Recreate: puts `pending` back. Without hand-overs: regret or cheapest insertion. With
    /// them: that half the time; a quarter, items one by one, each by the cheaper of its best
    /// insertion and its best joint bid (an item only a hand-over can serve gets it before the
    /// others fill the robots); a quarter, the auction alone, so transfer bids compete with
    /// insertions. The auction's transfer rounds look at every planned item, the dearest step
    /// by far: after the other ways they run on a quarter of the iterations (and whenever an
    /// item is left over, for its joint bid or its rejection). `None` when the deadline cut
    /// it short (`cand` half made).
    pub(super) fn put_back(
        &mut self,
        sc: &Scenario,
        cand: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
    ) -> Option<()> {
        let way = self.rng.gen::<f64>();
        let by_auction = self.opts.transfers && way >= 0.75;
        if !self.opts.transfers || way < 0.5 {
            self.recreate(sc, cand, pending)?;
        } else if !by_auction {
            self.recreate_joint(sc, cand, pending)?;
        }
        if by_auction || !pending.is_empty() || (self.opts.transfers && self.rng.gen_bool(0.25)) {
            self.auction.run_until(sc, cand, pending, &self.deadline)?;
        }
        Some(())
    }

    /// Puts `pending` back in a random order, each item by the cheapest of its insertions and
    /// joint bids over every pair of robots. Items neither can place stay in `pending`.
    /// `None` when the deadline passed (checked before each robot's insertion and each pair's
    /// joint bid).
    fn recreate_joint(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
    ) -> Option<()> {
        pending.shuffle(&mut self.rng);
        let nr = sched.plans.len();
        let mut left = Vec::new();
        for &m in pending.iter() {
            let mut best: Option<crate::moves::Move> = None;
            // The cheapest insertion first: it prunes the joint bids (see `joint_floor`). The
            // result is the one the loop over robots would find trying both in robot order,
            // since a joint bid never ties with an insertion below its floor.
            let mut inserts: Vec<Option<Insertion>> = Vec::with_capacity(nr);
            for r in 0..nr {
                if self.deadline.passed() {
                    return None;
                }
                let active = sched.plans[r].active;
                inserts.push(
                    active
                        .then(|| best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch))
                        .flatten(),
                );
            }
            let cheapest = inserts
                .iter()
                .flatten()
                .map(|i| i.delta.0)
                .fold(f64::INFINITY, f64::min);
            for r in (0..nr).filter(|&r| sched.plans[r].active) {
                if let Some(ins) = inserts[r] {
                    if best.as_ref().is_none_or(|b| ins.delta < b.delta) {
                        best = Some(insertion_move(sc, sched, r, m, &ins));
                    }
                }
                for s in (0..nr).filter(|&s| s != r && sched.plans[s].active) {
                    if cheapest <= joint_floor(sc, sched, r, s) {
                        continue;
                    }
                    // One robot's bids over a large fleet take seconds: checked per pair.
                    if self.deadline.passed() {
                        return None;
                    }
                    if let Some(mv) = best_joint(sc, sched, m, r, s, &mut self.ev, &mut self.ws) {
                        if best.as_ref().is_none_or(|b| mv.delta < b.delta) {
                            best = Some(mv);
                        }
                    }
                }
            }
            if best.is_none() && sc.has_zones() {
                // Zones no pair bridges: a chain of hand-overs, as the auction places it.
                best = best_chain(sc, sched, m, &mut self.stn);
            }
            let placed = best.is_some_and(|mv| apply(sc, sched, &mv, &mut self.stn).is_ok());
            if !placed {
                left.push(m);
            }
        }
        *pending = left;
        Some(())
    }

    /// Puts `pending` back one item at a time: cheapest insertion in a random order, or regret
    /// (the item whose best and second-best robots differ most first), with a little noise on
    /// some iterations. Items no robot can take alone stay in `pending`. `None` when the
    /// deadline passed (checked before each item's insertions are priced).
    fn recreate(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
    ) -> Option<()> {
        let nr = sched.plans.len();
        pending.shuffle(&mut self.rng);
        if self.rng.gen_bool(0.3) {
            // Hardest first: earliest deadline.
            pending.sort_by(|&a, &b| sc.items[a].latest.0.total_cmp(&sc.items[b].latest.0));
        }
        let regret = self.rng.gen_bool(0.5);
        let noise = if self.rng.gen_bool(0.3) { 0.1 } else { 0.0 };
        let mut table = InsertionTable {
            cells: vec![vec![None; nr]; pending.len()],
            known: vec![vec![false; nr]; pending.len()],
            stale: vec![true; nr],
        };
        let mut left: Vec<usize> = (0..pending.len()).collect();
        while !left.is_empty() {
            self.refresh_table(sc, sched, pending, &left, &mut table, noise)?;
            let choice = if regret {
                most_regret(&table.cells, &left)
            } else {
                first_placeable(&table.cells, &left)
            };
            let Some((li, r)) = choice else { break };
            let j = left[li];
            let m = pending[j];
            let ins = table.cells[j][r].expect("chosen insertion").1;
            let mv = insertion_move(sc, sched, r, m, &ins);
            match apply(sc, sched, &mv, &mut self.stn) {
                Ok(refreshed) => {
                    // An insertion into a linked plan read its partners' plans too: every
                    // robot tied to a changed one is re-evaluated.
                    let mut tied = Vec::new();
                    for x in refreshed {
                        crate::stn::component(sched, x, &mut tied);
                    }
                    for x in tied {
                        table.stale[x] = true;
                    }
                    left.remove(li);
                }
                Err(_) => {
                    table.cells[j][r] = None;
                }
            }
        }
        let rest: Vec<ItemIdx> = left.iter().map(|&j| pending[j]).collect();
        *pending = rest;
        Some(())
    }

    /// Fills the table's cells of the `left` items that are unknown or on a stale robot, then
    /// marks every robot fresh. With `noise`, each delta is scaled by a random factor in
    /// `1 ± noise` (one draw per cell filled, in item then robot order). `None` when the
    /// deadline passed (checked before each item).
    fn refresh_table(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        pending: &[ItemIdx],
        left: &[usize],
        table: &mut InsertionTable,
        noise: f64,
    ) -> Option<()> {
        let nr = sched.plans.len();
        for &j in left {
            if self.deadline.passed() {
                return None;
            }
            let m = pending[j];
            for r in 0..nr {
                if table.known[j][r] && !table.stale[r] {
                    continue;
                }
                table.known[j][r] = true;
                table.cells[j][r] = if sched.plans[r].active {
                    best_insertion(sc, sched, r, m, &mut self.ev, &mut self.scratch).map(|ins| {
                        let f = if noise > 0.0 {
                            1.0 + noise * (2.0 * self.rng.gen::<f64>() - 1.0)
                        } else {
                            1.0
                        };
                        (Cost(ins.delta.0 * f), ins)
                    })
                } else {
                    None
                };
            }
        }
        table.stale.iter_mut().for_each(|s| *s = false);
        Some(())
    }
}

/// The least a joint bid of robots `r` (retrieves) and `s` (delivers) can add to the cost of
/// `sched`: its hand-over's price, plus the fixed cost of each of the two robots not yet in
/// use, shaded down ([`crate::tol::shade_down`]).
///
/// Sound because a joint bid only adds actions (a Retrieve and a send to r, a receive and a
/// Deliver to s) and removes none: by the triangle inequality neither robot drives less; times
/// are earliest starts, which more actions and one more synchronisation can only delay, so no
/// delivery gets less late; no robot leaves the fleet; and it makes one hand-over. Every term
/// of the cost has a non-negative price. Guarded by the test
/// `joint_bids_never_cost_less_than_their_floor` (tests/deadline.rs).
pub fn joint_floor(sc: &Scenario, sched: &Schedule, r: RobotIdx, s: RobotIdx) -> f64 {
    let unused = |x: RobotIdx| {
        if sched.plans[x].is_used() {
            0.0
        } else {
            sc.params.robot_fixed_cost
        }
    };
    crate::tol::shade_down(sc.params.transfer_cost + unused(r) + unused(s))
}

/// The regret insertion's table: per pending item (by index in `pending`) and robot, the
/// item's best insertion into the robot's plan with its (noisy) delta.
struct InsertionTable {
    /// `None`: the robot cannot take the item (or is inactive, or the insertion failed).
    cells: Vec<Vec<Option<(Cost, Insertion)>>>,
    /// The cell has been computed at least once.
    known: Vec<Vec<bool>>,
    /// Per robot: its plan changed since its cells were computed.
    stale: Vec<bool>,
}

/// Regret choice among the `left` items: an item with a single robot first, then the one whose
/// best and second-best robots differ most (the first such on ties). Returns its index in
/// `left` and its best robot.
fn most_regret(
    cells: &[Vec<Option<(Cost, Insertion)>>],
    left: &[usize],
) -> Option<(usize, RobotIdx)> {
    let mut pick: Option<(f64, usize, RobotIdx)> = None;
    for (li, &j) in left.iter().enumerate() {
        let mut b1: Option<(f64, RobotIdx)> = None;
        let mut b2 = f64::INFINITY;
        for (r, cell) in cells[j].iter().enumerate() {
            if let Some((c, _)) = *cell {
                match b1 {
                    Some((c1, _)) if c.0 >= c1 => b2 = b2.min(c.0),
                    _ => {
                        if let Some((c1, _)) = b1 {
                            b2 = b2.min(c1);
                        }
                        b1 = Some((c.0, r));
                    }
                }
            }
        }
        if let Some((c1, r)) = b1 {
            // Items with a single option come first; then the largest regret.
            let reg = if b2.is_finite() { b2 - c1 } else { f64::MAX };
            if pick.is_none_or(|(p, _, _)| reg > p) {
                pick = Some((reg, li, r));
            }
        }
    }
    pick.map(|(_, li, r)| (li, r))
}

/// Cheapest-insertion choice: the first of the `left` items some robot can take, with its
/// cheapest robot (the first on ties). Returns its index in `left` and the robot.
fn first_placeable(
    cells: &[Vec<Option<(Cost, Insertion)>>],
    left: &[usize],
) -> Option<(usize, RobotIdx)> {
    left.iter().enumerate().find_map(|(li, &j)| {
        let mut b: Option<(f64, RobotIdx)> = None;
        for (r, cell) in cells[j].iter().enumerate() {
            if let Some((c, _)) = *cell {
                if b.is_none_or(|(bc, _)| c.0 < bc) {
                    b = Some((c.0, r));
                }
            }
        }
        b.map(|(_, r)| (li, r))
    })
}
