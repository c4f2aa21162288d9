//! The fleet rule, for a fixed cost per robot (fewest vehicles first): which of a round's bids
//! may win ([`Auction::fleet_rule`]), ranked by regret ([`REGRET_K`], [`ItemBids::regret`]), and
//! which robot joins the fleet when none in use can take anything ([`seed_bid`]).

use super::bids::{offer, Bid};
use super::Auction;
use crate::model::Scenario;
use crate::schedule::Schedule;
use smallvec::SmallVec;

/// Regret-k of the fleet rule: an item's regret sums how much dearer its 2nd to k-th best
/// options are than its best (chosen on half of Li & Lim's 100-task set; 2–5 differ little).
pub const REGRET_K: usize = 3;

/// Whether a bid brings a robot not yet in use into the fleet.
fn idle_bid(sched: &Schedule, b: &Bid) -> bool {
    match b {
        Bid::Insert { robot, .. } => !sched.plans[*robot].is_used(),
        Bid::Transfer(mv, _) => mv.changes.iter().any(|(x, _)| !sched.plans[*x].is_used()),
    }
}

/// One pending item's insertion bids in a round, for the fleet rule: the costs of the robots
/// in use, its cheapest bid among them, and its cheapest bid from a robot not yet in use (a new
/// route, fixed cost included).
#[derive(Default)]
pub(super) struct ItemBids {
    used: SmallVec<[f64; 8]>,
    best: Option<Bid>,
    idle: Option<Bid>,
}

/// An item's regret-k over its 2nd to k-th cheapest robots in use, ranked by
/// [`Regret::ranks_above`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Regret {
    /// Options missing: neither a robot in use nor a new route.
    missing: usize,
    /// `Σ (c_j − c_1)` over the options there are.
    sum: f64,
    /// `c_1`: the item's cheapest bid from a robot in use.
    best: f64,
}

impl Regret {
    /// Whether this item goes before `other`: more options missing, then the greater sum, then
    /// the cheaper best bid.
    fn ranks_above(&self, other: &Regret) -> bool {
        self.missing > other.missing
            || (self.missing == other.missing
                && (self.sum > other.sum || (self.sum == other.sum && self.best < other.best)))
    }
}

impl ItemBids {
    /// Notes one of the item's bids.
    pub fn note(&mut self, sched: &Schedule, b: Bid) {
        if idle_bid(sched, &b) {
            offer(&mut self.idle, b);
        } else {
            self.used.push(b.cost().0);
            offer(&mut self.best, b);
        }
    }

    /// The item's regret-k over its 2nd to k-th cheapest robots in use; a missing one counts as
    /// the new route's bid, or, when no robot not yet in use can take it either, as one more
    /// missing option (ranked above any sum). `None` when no robot in use bids.
    fn regret(&mut self) -> Option<Regret> {
        self.best.as_ref()?;
        self.used.sort_by(f64::total_cmp);
        let c1 = self.used[0];
        let mut missing = 0;
        let mut sum = 0.0;
        for j in 1..REGRET_K {
            match self
                .used
                .get(j)
                .copied()
                .or(self.idle.as_ref().map(|b| b.cost().0))
            {
                Some(c) => sum += c - c1,
                None => missing += 1,
            }
        }
        Some(Regret {
            missing,
            sum,
            best: c1,
        })
    }
}

impl Auction {
    /// The fleet rule (a fixed cost per robot): of `bids`, the round keeps the transfer bids of
    /// robots in use, after the insertion bid of the item of greatest regret (ties: the cheaper,
    /// then the earlier pending). When fewer robots are in use than [`Auction::open_routes`], or
    /// no robot in use bids at all, the round's only bid is instead the one that brings one more
    /// robot in ([`seed_bid`]).
    pub(super) fn fleet_rule(
        &self,
        sc: &Scenario,
        sched: &Schedule,
        items: &mut [ItemBids],
        bids: &mut Vec<Bid>,
    ) {
        let used = sched.plans.iter().filter(|p| p.is_used()).count();
        bids.retain(|b| matches!(b, Bid::Transfer(..)) && !idle_bid(sched, b));
        if used < self.open_routes {
            if let Some(b) = seed_bid(sc, items) {
                *bids = vec![b];
                return;
            }
        }
        let mut pick: Option<(Regret, usize)> = None;
        for (i, ib) in items.iter_mut().enumerate() {
            let Some(regret) = ib.regret() else { continue };
            if pick.is_none_or(|(p, _)| regret.ranks_above(&p)) {
                pick = Some((regret, i));
            }
        }
        if let Some((_, i)) = pick {
            let win = items[i]
                .best
                .take()
                .expect("an item with a regret has a bid");
            bids.insert(0, win);
        } else if bids.is_empty() {
            bids.extend(seed_bid(sc, items));
        }
    }
}

/// The bid that brings one more robot into use: the pending item whose cheapest bid — from the
/// robots in use, or from a new route less its fixed cost — is dearest (the farthest from every
/// route in use; with none in use, from the robots' starts), by the robot not yet in use that
/// starts it cheapest. Near items are easy to fit into routes later, far ones are not.
fn seed_bid(sc: &Scenario, items: &mut [ItemBids]) -> Option<Bid> {
    let fixed = sc.params.robot_fixed_cost;
    let mut seed: Option<(f64, usize)> = None;
    for (i, ib) in items.iter().enumerate() {
        let Some(idle) = &ib.idle else { continue };
        let c = ib
            .used
            .iter()
            .copied()
            .fold(idle.cost().0 - fixed, f64::min);
        if seed.is_none_or(|(best, _)| c > best) {
            seed = Some((c, i));
        }
    }
    seed.and_then(|(_, i)| items[i].idle.take())
}

#[cfg(test)]
mod tests {
    use super::Regret;

    #[test]
    fn regret_ranks_missing_options_then_sum_then_cheaper_best() {
        let r = |missing, sum, best| Regret { missing, sum, best };
        assert!(r(1, 0.0, 9.0).ranks_above(&r(0, 100.0, 1.0)));
        assert!(r(0, 5.0, 9.0).ranks_above(&r(0, 4.0, 1.0)));
        assert!(r(0, 5.0, 1.0).ranks_above(&r(0, 5.0, 2.0)));
        assert!(!r(0, 5.0, 2.0).ranks_above(&r(0, 5.0, 2.0)));
    }
}
