//! Insertion bids nearest first, for the one request of an online run without transfers.
//!
//! Without transfer bids and with one item pending, a round's only bids are the robots'
//! insertions of that item, and the cheapest one wins (the award takes bids cheapest first,
//! ties in robot order, and every later bid for the item conflicts with it). So only the
//! cheapest matters, and a robot that provably cannot beat the cheapest found so far need not
//! be asked. The proof is [`insertion_floor`]: on a grid, a robot every place of whose plan
//! lies further than ρ from the item's pickup cannot insert it for less than
//! `distance_cost · ρ`. The plan index ([`super::locality`]) lists the robots within ρ of the
//! pickup; [`Auction::nearest_insertions`] asks those, and widens ρ (doubling) until the
//! cheapest bid is below the floor of everyone not asked, or everyone was asked. The winner,
//! the round and the schedule are those of asking every robot; the bids not asked are simply
//! not cached (later runs compute them when they need them). `tests/properties.rs` compares
//! the two.

use super::bids::RobotInsertion;
use super::{Auction, Round};
use crate::map::MapKind;
use crate::model::{ItemIdx, Scenario};
use crate::schedule::Schedule;
use crate::tol;

/// The least a robot can add to the cost by inserting an item whose pickup lies further than
/// `rho` (L∞, so also L1) from every place of the robot's plan, on a grid map (distances are L1
/// in the nodes' coordinates).
///
/// **Why it is sound.** Inserting the pickup p between consecutive actions x and y adds
/// `d(x, p) + d(p, y) − d(x, y)` to the distance. With both places known this is twice the L1
/// distance from p to the box of x and y on a grid, at least that distance, and so more than
/// ρ; with y unknown (an End without a station) it is `d(x, p)`, and with x unknown (a Start
/// whose place is not known) `d(p, y)`, each more than ρ since x or y is a place of the plan.
/// The dropoff only adds distance; lateness never falls when actions are added (every later
/// action starts no sooner), and the robot's fixed cost is never negative. So the insertion's
/// cost change is at least `distance_cost · ρ`, and strictly more.
pub fn insertion_floor(distance_cost: f64, rho: f64) -> f64 {
    distance_cost * rho
}

impl Auction {
    /// Whether this round's insertion bids are asked nearest first (see the module docs):
    /// one item pending, no transfer bids, no fleet rule, a grid map, distance priced.
    pub(super) fn insertions_nearest_first(
        &self,
        sc: &Scenario,
        pending: &[ItemIdx],
        round: &Round,
    ) -> bool {
        !self.opts.transfers
            && pending.len() == 1
            && !round.fleet
            && !self.scan_all_pairs
            && sc.map.kind() == MapKind::Grid
            && sc.params.distance_cost > 0.0
    }

    /// The insertion bids for `m` of the robots nearest its pickup, widening until no other
    /// robot can beat the cheapest (see the module docs), into `out` in robot order. False
    /// (and `out` untouched) when the plan index cannot answer: the caller asks every robot.
    pub(super) fn nearest_insertions(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        m: ItemIdx,
        out: &mut Vec<RobotInsertion>,
    ) -> bool {
        if !self.legs.update(sc, sched) {
            return false;
        }
        out.clear();
        let n = sched.plans.len();
        let active = sched.plans.iter().filter(|p| p.active).count();
        let mut asked = vec![false; n];
        let mut count = 0;
        let p = Some(sc.map.coords(sc.items[m].pickup));
        let mut rho = self.legs.cell_side().max(tol::TIGHT);
        let mut best = f64::INFINITY;
        let mut near = std::mem::take(&mut self.near);
        loop {
            self.legs.near_within(&[p, None], rho, &mut near);
            near.extend((0..n).filter(|&r| !self.legs.placed(r)));
            for &r in &near {
                if asked[r] || !sched.plans[r].active {
                    continue;
                }
                asked[r] = true;
                count += 1;
                let (bid, deps) = self.insertion_bid(sc, sched, r, m);
                if let Some(b) = &bid {
                    best = best.min(b.delta.0);
                }
                out.push(RobotInsertion::new(r, bid, deps));
            }
            let floor = insertion_floor(sc.params.distance_cost, rho);
            if count >= active || best < floor * (1.0 - tol::TIGHT) - tol::TIGHT {
                break;
            }
            rho *= 2.0;
        }
        self.near = near;
        out.sort_by_key(|b| b.robot());
        true
    }
}
