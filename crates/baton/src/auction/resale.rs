//! Re-auctions on the robots in use, offline with a fixed cost per robot: route elimination
//! ([`Auction::empty_routes`]) and resale of each item ([`Auction::resell`]), both by
//! [`Auction::resale`]: take items out, auction them again, keep the result if it is cheaper.

use super::Auction;
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::schedule::{ActionKind, Plan, Schedule};
use crate::tol;

/// Most passes of [`Auction::resell`] (each moves at least one item or is the last; on Li & Lim's
/// 100-task set a handful suffice).
const RESELL_PASSES: usize = 100;

impl Auction {
    /// Route elimination by re-auction (offline, a fixed cost per robot): the robot with the
    /// fewest items puts them all back on sale and only the other robots in use may bid (no
    /// robot joins); when they take every one at a lower total cost (a robot's fixed cost
    /// saved) the robot leaves the fleet, otherwise it keeps its route and the next smallest
    /// tries. Until no route can be emptied. Routes linked by transfers stay as they are.
    pub fn empty_routes(&mut self, sc: &Scenario, sched: &mut Schedule) {
        loop {
            let mut order: Vec<(usize, RobotIdx)> = sched
                .plans
                .iter()
                .enumerate()
                .filter(|(_, p)| p.active && p.is_used() && !p.linked)
                .map(|(r, p)| (own_items(p).len(), r))
                .collect();
            order.sort_unstable();
            let emptied = order.iter().any(|&(_, r)| {
                let items = own_items(&sched.plans[r]);
                !items.is_empty() && self.resale(sc, sched, &items)
            });
            if !emptied {
                break;
            }
        }
    }

    /// Resale (offline, a fixed cost per robot): each planned item in turn is put back on sale
    /// to the robots in use, its own included; it moves when the schedule gets cheaper. Passes
    /// repeat until one moves nothing (at most `RESELL_PASSES`). An item left alone on its
    /// robot that another takes empties that route.
    pub fn resell(&mut self, sc: &Scenario, sched: &mut Schedule) {
        for _ in 0..RESELL_PASSES {
            let mut moved = false;
            for m in 0..sc.items.len() {
                let movable = sched
                    .plans
                    .iter()
                    .any(|p| p.active && !p.linked && own_items(p).contains(&m));
                if movable && self.resale(sc, sched, &[m]) {
                    moved = true;
                }
            }
            if !moved {
                break;
            }
        }
    }

    /// Takes `items` out of `sched` and auctions them again (insertion bids only) among the
    /// robots still in use; keeps the result when every item found a robot and the schedule is
    /// cheaper. Returns whether it did.
    fn resale(&mut self, sc: &Scenario, sched: &mut Schedule, items: &[ItemIdx]) -> bool {
        let mut cand = sched.clone();
        let mut ok = crate::moves::remove_items(sc, &mut cand, items, &mut self.stn);
        if ok {
            let active: Vec<bool> = cand.plans.iter().map(|p| p.active).collect();
            for p in &mut cand.plans {
                p.active &= p.is_used();
            }
            let opts = self.opts;
            self.opts.transfers = false;
            self.opts.joint = false;
            let mut pending = items.to_vec();
            ok = self.run(sc, &mut cand, &mut pending).is_empty();
            self.opts = opts;
            for (p, a) in cand.plans.iter_mut().zip(active) {
                p.active = a;
            }
        }
        let before = sched.cost().0;
        if ok && cand.cost().0 < before - tol::slack(before) {
            *sched = cand;
            true
        } else {
            // The bid cache has seen the candidate's versions: never reuse them.
            sched.next_id = sched.next_id.max(cand.next_id);
            sched.next_version = sched.next_version.max(cand.next_version);
            false
        }
    }
}

/// The items a plan serves alone (Retrieve and Deliver its own, none aboard at its start).
fn own_items(p: &Plan) -> Vec<ItemIdx> {
    p.actions
        .iter()
        .filter(|a| a.kind == ActionKind::Retrieve && !a.carried)
        .filter_map(|a| a.item)
        .collect()
}
