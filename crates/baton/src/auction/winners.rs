//! Algorithm 1, lines 11–18: the round's winners, cheapest first, conflicting bids dropped
//! ([`Auction::award`]).

use super::bids::Bid;
use super::cache::Deps;
use super::{Auction, Round};
use crate::insert::{fixed_prefix, insertion_move};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::moves::{apply, Move, MoveKind};
use crate::schedule::Schedule;

impl Bid {
    /// The item the bid places or moves.
    fn item(&self) -> ItemIdx {
        match self {
            Bid::Insert { item, .. } => *item,
            Bid::Transfer(mv, _) => mv.item,
        }
    }

    /// The plans the bid read.
    fn deps(&self) -> &Deps {
        match self {
            Bid::Insert { deps, .. } | Bid::Transfer(_, deps) => deps,
        }
    }

    /// The move the bid makes on `sched` as it is now.
    fn into_move(self, sc: &Scenario, sched: &Schedule) -> Move {
        match self {
            Bid::Insert {
                robot, item, ins, ..
            } => insertion_move(sc, sched, robot, item, &ins),
            Bid::Transfer(mv, _) => {
                // A cached tail move never read the Start (nor the Retrieves of what is
                // aboard, which sit at Start), which may have moved since: use today's.
                let mut mv = Move::clone(&mv);
                for (x, seq) in &mut mv.changes {
                    let cur = &sched.plans[*x].actions;
                    let n = fixed_prefix(cur) + 1;
                    seq[..n].copy_from_slice(&cur[..n]);
                }
                mv
            }
        }
    }
}

impl Auction {
    /// Applies the round's bids (`round.best`) cheapest first (under the fleet rule, those it
    /// keeps, in its order); a bid is dropped when its item was already served this round or
    /// it read a plan changed this round (it is re-bid next round), or when, a transfer, it
    /// would now tie too many plans. Marks the robots changed in `round`, and those an
    /// insertion or joint bid changed in `touched` (the transfer scope). Returns how many bids
    /// it applied.
    pub(super) fn award(
        &mut self,
        sc: &Scenario,
        sched: &mut Schedule,
        pending: &mut Vec<ItemIdx>,
        round: &mut Round,
        touched: &mut Vec<RobotIdx>,
    ) -> usize {
        let mut bids: Vec<Bid> = round.best.take_all();
        if bids.is_empty() {
            return 0;
        }
        bids.sort_by(|a, b| a.cost().0.total_cmp(&b.cost().0));
        if round.fleet {
            self.fleet_rule(sc, sched, &mut round.item_bids, &mut bids);
        }
        round.changed.iter_mut().for_each(|c| *c = false);
        let mut items_done: Vec<ItemIdx> = Vec::new();
        let mut applied = 0;
        for bid in bids {
            // Checked before the move is made: most of a round's bids lose (one item online,
            // every robot's bid for it), and making a move copies the robot's plan.
            if items_done.contains(&bid.item()) || bid.deps().iter().any(|d| round.changed[d.robot])
            {
                continue;
            }
            let mv = bid.into_move(sc, sched);
            // Two hand-overs won in one round may each join two groups within the bound
            // and together exceed it: the bound holds against the schedule as it is now.
            if mv.kind == MoveKind::Transfer && self.joins_too_many(sched, &mv) {
                continue;
            }
            let Ok(refreshed) = apply(sc, sched, &mv, &mut self.stn) else {
                continue;
            };
            // The scope grows with the robots the run's items land on, not with the hand-overs
            // it makes: each would bring in another robot's every pair, and the rounds could
            // run on through the fleet.
            let widens = mv.kind != MoveKind::Transfer;
            for r in refreshed {
                round.changed[r] = true;
                if widens && !round.touched[r] {
                    round.touched[r] = true;
                    touched.push(r);
                }
            }
            items_done.push(mv.item);
            applied += 1;
            if mv.kind != MoveKind::Transfer {
                pending.retain(|&m| m != mv.item);
                // Its insertion bids are never read again.
                self.book.forget_insertions(mv.item, sched.plans.len());
            }
            match mv.kind {
                MoveKind::Insert => self.stats.inserts += 1,
                MoveKind::Transfer => self.stats.transfers += 1,
                MoveKind::Joint => self.stats.joints += 1,
            }
        }
        applied
    }
}
