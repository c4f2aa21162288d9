//! One transfer bid's search state ([`Search`]): the item, the two robots, the holder's bounds,
//! the best cost per class so far, and the per-bid quantities every candidate reads.
//!
//! `mod.rs` makes one and runs both variants (`delivers.rs`, `retrieves.rs`); this file also
//! holds the **WholeBid** bound's set-up ([`Search::close_hopeless_classes`]) and the
//! **MGain** / removable-lateness terms the candidate bounds share.

use super::bounds::{self, Bound, BoundSet};
use super::candidates::{Class, PerClass, PerVariant, Variant};
use super::holder::{Holder, HolderBounds};
use super::tied_runs::TiedRuns;
use crate::delta::Floors;
use crate::insert::fixed_prefix;
use crate::map::{Metric, NodeId};
use crate::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use crate::schedule::{Action, ActionKind, Plan, Schedule};
use crate::tol;

/// Constants of one bid: prices, speeds and m's window.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rates {
    /// Price of a unit of distance.
    pub dc: f64,
    /// s's capacity and m's size.
    pub cap: u32,
    pub size: u32,
    /// s's and r's speeds.
    pub vs: f64,
    pub vr: f64,
    /// Priced lateness per unit of extra distance s drives, for each late delivery it delays
    /// (shaded a little so rounding never prunes a candidate that could win), and per unit of
    /// time.
    pub kv: f64,
    pub kt: f64,
    /// m's window, whether it is hard, and the price of lateness.
    pub earliest: f64,
    pub latest: f64,
    pub m_hard: bool,
    pub k_late: f64,
    /// How long a hand-over takes.
    pub handover: f64,
}

/// The search for one transfer (or joint) bid of item m between r and s.
pub(super) struct Search<'a> {
    pub sc: &'a Scenario,
    /// The map's distances (looked up once: the grid case is read through the trait object).
    pub map: Metric<'a>,
    /// The bounds switched on (see [`super::TransferScratch::set_bounds`]).
    pub on: BoundSet,
    /// s's first hand-over (its length if none). Up to it, s's stored times are its own:
    /// nothing ties them to the plans a candidate changes, so they hold in the candidate.
    /// From it on, a tie can make them earlier (the changed robots' later actions gain) or,
    /// at a station, later; bounds then do without them.
    pub s_tie: usize,
    pub sched: &'a Schedule,
    pub m: ItemIdx,
    pub r: RobotIdx,
    pub s: RobotIdx,
    pub rates: Rates,
    /// Current distance of r's and s's plans.
    pub base_dist: f64,
    /// Cost terms every candidate adds regardless of its shape.
    pub fixed: f64,
    /// Lateness (priced) the candidates could remove at most, whatever their shape.
    pub max_removable: f64,
    /// Tighter bounds when the holder side has them (not for a joint bid).
    pub holder: Option<HolderBounds>,
    /// A joint bid: r's plan gains the Retrieve too, so r's capacity must be checked.
    pub joint: bool,
    /// The first of r's actions after which no hand-over is tried ("s delivers"): a joint bid
    /// whose r begins it past m's hard deadline (**JointDeadline**); otherwise `usize::MAX`.
    pub handover_end: usize,
    /// Head and tail candidates are searched as two classes, each with its own best;
    /// otherwise every candidate is in [`Class::Head`].
    pub split: bool,
    /// The classes searched.
    pub want: PerClass<bool>,
    /// Per variant and class: whether the whole-bid bound lets any such candidate lower the
    /// cost.
    pub open: PerVariant<PerClass<bool>>,
    /// Best cost per class so far.
    pub best: PerClass<f64>,
    /// Per variant, the holder's floors (see [`Holder`]).
    pub floors: PerVariant<Option<&'a Floors>>,
}

/// How many late deliveries a delay of `plan`'s action `i` pushes back (`Plan::late_run`).
#[inline]
pub(super) fn late_run(plan: &Plan, i: usize) -> f64 {
    plan.late_run.get(i).map_or(0.0, |&n| f64::from(n))
}

impl<'a> Search<'a> {
    /// A search of m between r and s with nothing found yet (best: `best` in every class).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        sc: &'a Scenario,
        sched: &'a Schedule,
        m: ItemIdx,
        (r, s): (RobotIdx, RobotIdx),
        on: BoundSet,
        fixed: f64,
        best: f64,
    ) -> Search<'a> {
        let kv = tol::shade_down(sc.params.k_late / sc.robots[s].speed);
        let it = &sc.items[m];
        let zoned = sc.robots[r].zone.is_some() || sc.robots[s].zone.is_some();
        let on = if zoned { on.exact_only() } else { on };
        Search {
            sc,
            map: Metric::of(&*sc.map),
            on,
            s_tie: super::first_tie(&sched.plans[s].actions),
            sched,
            m,
            r,
            s,
            rates: Rates {
                dc: sc.params.distance_cost,
                cap: sc.robots[s].capacity,
                size: it.size,
                vs: sc.robots[s].speed,
                vr: sc.robots[r].speed,
                kv,
                kt: kv * sc.robots[s].speed,
                earliest: it.earliest.0,
                latest: it.latest.0,
                m_hard: sc.window_kind(m) == WindowKind::Hard,
                k_late: sc.params.k_late,
                handover: sc.params.transfer_duration.0,
            },
            base_dist: (sched.plans[r].dist + sched.plans[s].dist).0,
            fixed,
            max_removable: 0.0,
            holder: None,
            joint: false,
            handover_end: usize::MAX,
            split: false,
            want: PerClass([true, false]),
            open: PerVariant([PerClass([true; 2]); 2]),
            best: PerClass([best; 2]),
            floors: PerVariant([None, None]),
        }
    }

    /// Takes the holder's bounds and floors (a transfer bid, not a joint one).
    pub(super) fn with_holder(mut self, holder: &'a Holder) -> Search<'a> {
        self.max_removable = holder.max_removable;
        self.holder = holder.bounds;
        if holder.bounds.is_some() {
            self.floors = PerVariant([
                holder.floors[Variant::SDelivers].as_ref(),
                holder.floors[Variant::SRetrieves].as_ref(),
            ]);
        }
        self
    }

    /// Leg length on the map.
    #[inline]
    pub(super) fn d(&self, a: Option<NodeId>, b: Option<NodeId>) -> f64 {
        self.map.leg(a, b).0
    }

    /// The class of a candidate of variant `v` that reads a Start (`head`) or not, if that
    /// class is searched and its whole-bid bound allows.
    #[inline]
    pub(super) fn class(&self, head: bool, v: Variant) -> Option<Class> {
        let c = if self.split && !head {
            Class::Tail
        } else {
            Class::Head
        };
        (self.want[c] && self.open[v][c]).then_some(c)
    }

    /// The bound a candidate of variant `v` in any searched class must beat.
    #[inline]
    pub(super) fn loosest(&self, v: Variant) -> f64 {
        Class::BOTH
            .into_iter()
            .filter(|&c| self.want[c] && self.open[v][c])
            .map(|c| self.best[c])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The most any action's time can get earlier in a candidate of variant `v` than it is
    /// now (**MaxAdvance**, `HolderBounds::max_advance`); ∞ without the holder's bounds (a
    /// joint bid's r plan is not the stored one).
    #[inline]
    pub(super) fn max_advance(&self, v: Variant) -> f64 {
        match (&self.holder, self.joint) {
            (Some(hb), false) if self.on.has(Bound::MaxAdvance) => hb.max_advance[v],
            _ => f64::INFINITY,
        }
    }

    /// Whether a bound is on.
    #[inline]
    pub(super) fn on(&self, b: Bound) -> bool {
        self.on.has(b)
    }

    /// **TiedPush**: what s's action `i`, no earlier than `t` in the candidate, pushes back
    /// through ties (`bounds::tied_push`; 0 when off).
    #[inline]
    pub(super) fn pushed(&self, runs: &mut TiedRuns, i: usize, t: f64) -> f64 {
        if !self.on(Bound::TiedPush) {
            return 0.0;
        }
        let ps = &self.sched.plans[self.s];
        runs.penalty(self.sc, self.sched, i, self.rates.kt, t - ps.times[i].0)
    }

    /// The most priced lateness m itself can lose if its delivery can be no earlier than
    /// `t_del`; `None` when that misses m's hard deadline (`bounds::m_gain`).
    #[inline]
    pub(super) fn m_gain(&self, hb: &HolderBounds, t_del: f64) -> Option<f64> {
        let r = &self.rates;
        bounds::m_gain(
            self.on,
            hb.r_delivers,
            r.m_hard,
            r.latest,
            r.k_late,
            hb.m_lateness,
            t_del,
        )
    }

    /// For "s delivers", when m's delivery can be no earlier than `t_del`: the most lateness
    /// any such candidate can remove (`None`: none can meet m's hard deadline).
    #[inline]
    pub(super) fn removable_delivering(&self, t_del: f64) -> Option<f64> {
        let Some(hb) = &self.holder else {
            return Some(self.max_removable);
        };
        Some(hb.max_downstream_gain(Variant::SDelivers, self.on) + self.m_gain(hb, t_del)?)
    }

    /// For "s retrieves" with the hand-over at `x` after r's action `k`: as
    /// [`Search::removable_delivering`]. r can receive m there no earlier than `t0` and
    /// deliver it no earlier than `t_del`. With the hand-over in place of the acquisition
    /// (`k == p`), r's next action is no earlier than r receiving m there allows, which
    /// bounds what everything after it can gain (**RSavedTime**).
    pub(super) fn removable_retrieving(
        &self,
        p: usize,
        k: usize,
        x: NodeId,
        t0: f64,
        t_del: f64,
    ) -> Option<f64> {
        let Some(hb) = &self.holder else {
            return Some(self.max_removable);
        };
        let mut gain = hb.max_downstream_gain(Variant::SRetrieves, self.on);
        if !gain.is_finite() {
            return Some(self.max_removable);
        }
        let pr = &self.sched.plans[self.r];
        match hb.late_after_acquisition {
            Some(n) if k == p && self.on(Bound::RSavedTime) => {
                // r's next action is no earlier than r receiving m there allows.
                let next = t0
                    + self.rates.handover
                    + self.d(Some(x), pr.actions[p + 1].loc) / self.rates.vr;
                let saved = (pr.times[p + 1].0 - next).max(0.0);
                gain = bounds::saved_time_gain(gain, self.rates.k_late, n, saved);
            }
            _ => {}
        }
        let m_most = (hb.m_lateness - hb.m_floor(self.on)).max(0.0);
        Some(gain + self.m_gain(hb, t_del)?.min(m_most))
    }

    /// **WholeBid**: closes each variant and class whose cheapest conceivable candidate cannot
    /// lower the cost (see `bounds::whole_bid`), and drops the classes neither variant can
    /// serve from `want`. Returns whether any class is left.
    pub(super) fn close_hopeless_classes(&mut self, holder: &Holder) -> bool {
        let Some(hb) = self.holder else {
            return true;
        };
        if !self.on(Bound::WholeBid) {
            return true;
        }
        let sched = self.sched;
        let rs = &sched.plans[self.r].actions;
        let (p, q) = (holder.p, holder.q);
        let fr = fixed_prefix(rs);
        let visits = self.cheapest_visits([rs[q].loc, rs[p].loc], rs[p].carried);
        // Without a hand-over on r's first leg or an acquisition right after r's Start, a head
        // candidate of "s retrieves" has s drive from its Start to the acquisition.
        let r_head_b = p - 1 <= fr;
        for c in Class::BOTH {
            if !self.want[c] {
                continue;
            }
            let tail = self.split && c == Class::Tail;
            let gain_m = self
                .m_gain(
                    &hb,
                    self.earliest_delivery(tail, holder, rs, p) + self.rates.handover,
                )
                .unwrap_or(0.0);
            let visit = |v: Variant| {
                let (first, rest) = visits[v];
                if tail {
                    rest
                } else if self.split && v == Variant::SRetrieves && !r_head_b {
                    first
                } else {
                    first.min(rest)
                }
            };
            let lb = |v: Variant| {
                let gain = hb.max_downstream_gain(v, self.on);
                let dc = self.rates.dc;
                bounds::whole_bid(self.fixed, dc, holder.saved_dist[v], visit(v), gain, gain_m)
            };
            let best_a = if tail && q - 1 <= fr {
                f64::INFINITY
            } else {
                lb(Variant::SDelivers)
            };
            let best_b = if rs[p].carried || (tail && p - 1 <= fr) {
                f64::INFINITY
            } else {
                lb(Variant::SRetrieves)
            };
            self.open[Variant::SDelivers][c] = best_a < self.best[c];
            self.open[Variant::SRetrieves][c] = best_b < self.best[c];
            if !self.open[Variant::SDelivers][c] && !self.open[Variant::SRetrieves][c] {
                self.want[c] = false;
            }
        }
        self.want[Class::Head] || self.want[Class::Tail]
    }

    /// Per variant, s's cheapest visit of r's release (acquisition) place, as (on s's first
    /// leg out of its Start, on a later leg): distance priced, plus the lateness that detour
    /// adds to the late deliveries it delays (a hand-over only adds to it). An acquisition r
    /// cannot give up (`carried`: m aboard) needs none (∞).
    fn cheapest_visits(&self, locs: [Option<NodeId>; 2], carried: bool) -> PerVariant<(f64, f64)> {
        let ps = &self.sched.plans[self.s];
        let ss = &ps.actions;
        let fs = fixed_prefix(ss);
        let mut out = PerVariant([(f64::INFINITY, f64::INFINITY); 2]);
        for l in fs..ss.len() - 1 {
            let here = self.d(ss[l].loc, ss[l + 1].loc);
            // s's late deliveries a detour at l pushes back, while nothing before can get
            // earlier (see `Search::s_tie`).
            let run = if l < self.s_tie {
                late_run(ps, l + 1)
            } else {
                0.0
            };
            let nv = if carried { 1 } else { 2 };
            for (v, &loc) in locs[..nv].iter().enumerate() {
                let det = ((self.map.leg(ss[l].loc, loc) + self.map.leg(loc, ss[l + 1].loc)).0
                    - here)
                    .max(0.0);
                let cost = det * (self.rates.dc + self.rates.kv * run);
                let slot = if l == fs {
                    &mut out.0[v].0
                } else {
                    &mut out.0[v].1
                };
                *slot = slot.min(cost);
            }
        }
        out
    }

    /// The earliest m can reach its dropoff in any candidate of the class (`tail`: one that
    /// reads no Start), before the hand-over's own duration.
    fn earliest_delivery(&self, tail: bool, holder: &Holder, rs: &[Action], p: usize) -> f64 {
        let sc = self.sc;
        let it = &sc.items[self.m];
        let map = Metric::of(&*sc.map);
        let vmax = sc.robots[self.r].speed.max(sc.robots[self.s].speed);
        if rs[p].carried && tail {
            f64::NEG_INFINITY
        } else if rs[p].carried {
            self.sched.plans[self.r].times[0].0
                + map.dist(rs[0].loc.unwrap_or(it.dropoff), it.dropoff).0 / vmax
        } else if rs[p].kind == ActionKind::Retrieve {
            it.earliest.0 + rs[p].dur.0 + map.dist(it.pickup, it.dropoff).0 / vmax
        } else {
            // m came to r from another robot, which may be faster than both (and s may have
            // joined the fleet after the holder side was made).
            let direct = it.earliest.0 + map.dist(it.pickup, it.dropoff).0 / vmax;
            holder.relayed_earliest_delivery.min(direct)
        }
    }
}
