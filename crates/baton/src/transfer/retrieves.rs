//! Variant "s retrieves": s takes over r's acquisition of m at `p` (after its action l2), sends
//! m to r at a point x after its action l ≥ l2, and r receives it after its action k (in
//! place of the acquisition when `k == p`).
//!
//! [`Search::s_retrieves`] walks the hand-overs (k, l, x); [`Search::retrieve_handover`]
//! bounds all candidates of one hand-over at once and [`Search::retrieve_pickups`] walks its
//! pickup positions l2 from l back, each bounded again before it is built and priced.

use super::bounds::{self, Bound};
use super::candidates::{insert_two, meeting_points, r_receiving, transfer_pair, Variant};
use super::search::{late_run, Search};
use super::tied_runs::TiedRuns;
use super::TransferScratch;
use crate::insert::fixed_prefix;
use crate::map::NodeId;
use crate::moves::Evaluator;
use crate::schedule::Action;

/// The bounds one hand-over (k, l, x) gives every pickup position before it.
struct HandOver {
    k: usize,
    l: usize,
    x: NodeId,
    /// r reaches x no earlier than this.
    t_r: f64,
    /// r's own drive and work from action k + 1 to its release.
    own_r: f64,
    /// m's priced lateness at its earliest delivery: what `removable` let it fall to.
    lb_gain: f64,
    /// s reaches x with m no earlier than this.
    at_x: f64,
    /// s's stored times hold up to the send (before its first tie).
    s_pens: bool,
    /// r's distance in the candidate, and s's with the send alone.
    dr: f64,
    ds_send: f64,
    detour_send: f64,
    /// The most lateness any of its candidates can remove.
    removable: f64,
    /// Lateness added on s's side (the send) and on r's.
    pen_send: f64,
    pen_r: f64,
}

impl Search<'_> {
    /// "s retrieves" for r's stored plan, holding m from `p` to `q` (see the module doc).
    pub(super) fn s_retrieves(
        &mut self,
        p: usize,
        q: usize,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let (pr, ps) = (&self.sched.plans[self.r], &self.sched.plans[self.s]);
        let (rs, ss) = (&pr.actions, &ps.actions);
        let acq = rs[p];
        // r's acquisition right after its Start: every candidate reads it.
        let r_head = p - 1 <= fixed_prefix(rs);
        let any_head = self.class(true, Variant::SRetrieves).is_some();
        let any_tail = self.class(false, Variant::SRetrieves).is_some();
        if acq.carried || (r_head && !any_head) || !(any_head || any_tail) {
            return;
        }
        // Only head candidates wanted and r's acquisition later: s must pick m up straight from
        // its Start, so only positions s can carry m through from its Start are worth a look.
        let first_only = !r_head && !any_tail;
        let map = self.map;
        let d = |a, b| map.leg(a, b).0;
        // r without its acquisition.
        let dr_drop = pr.dist.0 - d(rs[p - 1].loc, acq.loc) - d(acq.loc, rs[p + 1].loc)
            + d(rs[p - 1].loc, rs[p + 1].loc);
        for k in p..q {
            let prev = if k == p { &rs[p - 1] } else { &rs[k] };
            let own_r: f64 = (k + 1..q)
                .map(|j| rs[j].dur.0 + d(rs[j].loc, rs[j + 1].loc) / self.rates.vr)
                .sum();
            for l in fixed_prefix(ss)..ss.len() - 1 {
                if ps.load[l] + self.rates.size > self.rates.cap {
                    if first_only {
                        break;
                    }
                    continue;
                }
                meeting_points(
                    self.sc,
                    (self.r, self.s),
                    [prev.loc, rs[k + 1].loc],
                    [ss[l].loc, ss[l + 1].loc],
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let slot = (p, q, k, l, ws.pts[pi]);
                    if let Some(h) = self.retrieve_handover(
                        slot,
                        own_r,
                        dr_drop - d(prev.loc, rs[k + 1].loc),
                        runs,
                    ) {
                        self.retrieve_pickups(&h, (p, r_head, first_only), ev, ws, runs);
                    }
                }
            }
        }
    }

    /// The bound on every candidate with the hand-over (k, l, x): `None` when none of them
    /// can beat the best (or meet m's hard deadline). `dr_part`: r's distance without its
    /// acquisition and its leg after `k`.
    fn retrieve_handover(
        &self,
        (p, q, k, l, xn): (usize, usize, usize, usize, NodeId),
        own_r: f64,
        dr_part: f64,
        runs: &mut TiedRuns,
    ) -> Option<HandOver> {
        let (pr, ps, rt, x) = (
            &self.sched.plans[self.r],
            &self.sched.plans[self.s],
            self.rates,
            Some(xn),
        );
        let (rs, ss) = (&pr.actions, &ps.actions);
        let d = |a, b| self.d(a, b);
        let (t_m, t_r0, removable, lb_gain) = self.earliest_receive((p, q, k), xn)?;
        let prev = if k == p { &rs[p - 1] } else { &rs[k] };
        let dr = dr_part + d(prev.loc, x) + d(x, rs[k + 1].loc);
        let dist_s = ps.dist.0;
        let ds_send = dist_s - d(ss[l].loc, ss[l + 1].loc) + d(ss[l].loc, x) + d(x, ss[l + 1].loc);
        // s's actions after the send are at least its detour later, and s waits there for r,
        // who gets there no earlier than from its stored time.
        let detour_send = (ds_send - dist_s).max(0.0);
        let t_r = self.r_arrival(p, k, x, t_r0);
        let t_s = ps.times[l].0 + ss[l].dur.0 + d(ss[l].loc, x) / rt.vs;
        // At a station s leaves the item for r and goes on.
        let wait_send = if self.sc.is_station(x) {
            0.0
        } else {
            (t_r - t_s).max(0.0)
        };
        // As in "s delivers": s's waits and detours price its late deliveries only while its
        // stored times hold up to the send (and so up to the acquisition, before it).
        let s_pens = l < self.s_tie;
        let pen_send = if s_pens && self.on(Bound::SDelay) {
            bounds::s_delay(rt.kt, wait_send, rt.kv, detour_send, late_run(ps, l + 1))
        } else {
            0.0
        };
        // s reaches x with m no earlier than from m's pickup, nor (while its stored times
        // hold) than from its action l.
        let at_x = if s_pens {
            t_m.max(t_s)
        } else {
            t_m.max(t_s - self.max_advance(Variant::SRetrieves))
        };
        let mut h = HandOver {
            k,
            l,
            x: xn,
            t_r,
            own_r,
            lb_gain,
            at_x,
            s_pens,
            dr,
            ds_send,
            detour_send,
            removable,
            pen_send,
            pen_r: 0.0,
        };
        h.pen_r = self.r_pushed(&h, at_x);
        h.pen_send = h.pen_send.max(self.s_next_pushed(&h, at_x, runs));
        let dist_cost = rt.dc * (dr + ds_send - self.base_dist);
        if self.on(Bound::Candidate)
            && bounds::candidate(dist_cost, self.fixed, removable, [h.pen_send, h.pen_r])
                >= self.loosest(Variant::SRetrieves)
        {
            return None;
        }
        Some(h)
    }

    /// s brings m to x no earlier than `t_m` (from m's pickup at its window's opening), and r
    /// gets there no earlier than `t_r0` (straight from its action before the acquisition):
    /// r receives m no earlier than the later of the two, and (when it delivers m itself)
    /// delivers it no earlier than `t_del0`. Returns (t_m, t_r0, the most lateness any
    /// candidate can remove, m's priced lateness at `t_del0`: what that let m fall to, no
    /// lower than m's floor either); `None` when m's hard deadline is missed.
    fn earliest_receive(
        &self,
        (p, q, k): (usize, usize, usize),
        xn: NodeId,
    ) -> Option<(f64, f64, f64, f64)> {
        let (pr, rt, x) = (&self.sched.plans[self.r], self.rates, Some(xn));
        let (rs, acq) = (&pr.actions, &pr.actions[p]);
        let t_m = rt.earliest + acq.dur.0 + self.d(acq.loc, x) / rt.vs;
        let t_r0 = pr.times[p - 1].0 + rs[p - 1].dur.0 + self.d(rs[p - 1].loc, x) / rt.vr;
        let t0 = t_m.max(t_r0);
        let t_del0 = t0 + rt.handover + self.d(x, rs[q].loc) / rt.vr;
        let removable = match self.removable_retrieving(p, k, xn, t0, t_del0) {
            Some(r) => r,
            None if !self.on(Bound::MDeadline) => f64::INFINITY,
            None => return None,
        };
        let floor = self.holder.map_or(0.0, |hb| hb.m_floor(self.on));
        let lb_gain = ((t_del0 - rt.latest).max(0.0) * rt.k_late).max(floor);
        Some((t_m, t_r0, removable, lb_gain))
    }

    /// r reaches x no sooner than straight from its action before the acquisition (`t_r0`),
    /// nor (after it) than from its action k, which can be earlier than now by at most
    /// `max_advance` (dropping a relay's half lets its partner go sooner, and r's later
    /// hand-overs with it too).
    fn r_arrival(&self, p: usize, k: usize, x: Option<NodeId>, t_r0: f64) -> f64 {
        let pr = &self.sched.plans[self.r];
        let rs = &pr.actions;
        let mut t_r = t_r0;
        if k > p {
            let save = self.max_advance(Variant::SRetrieves);
            t_r =
                t_r.max(pr.times[k].0 - save + rs[k].dur.0 + self.d(rs[k].loc, x) / self.rates.vr);
        }
        t_r
    }

    /// r receives m no earlier than s can bring it (`at_x`), so r's next action may be later
    /// than now: that pushes back r's late deliveries from it one for one (**RPush**). When r
    /// delivers m itself, m's lateness can grow too, where `removable` counted its most gain
    /// (**MLater**); a late m is among the deliveries pushed back, so then only the larger
    /// counts.
    fn r_pushed(&self, h: &HandOver, at_x: f64) -> f64 {
        if self.holder.is_none() || self.joint {
            return 0.0;
        }
        let (pr, rt) = (&self.sched.plans[self.r], &self.rates);
        let rs = &pr.actions;
        let next = h.t_r.max(at_x) + rt.handover + self.d(Some(h.x), rs[h.k + 1].loc) / rt.vr;
        let pen_r = if self.on(Bound::RPush) {
            bounds::r_push(rt.kt, next, pr.times[h.k + 1].0, late_run(pr, h.k + 1))
        } else {
            0.0
        };
        match self.holder {
            Some(hb) if hb.r_delivers && !rt.m_hard && self.on(Bound::MLater) => {
                // r delivers m no earlier than its own drive and work from k + 1 allow.
                let lb = (next + h.own_r - rt.latest).max(0.0) * rt.k_late;
                let m_pen = bounds::m_growth(lb, hb.m_lateness.min(h.lb_gain));
                if hb.m_lateness > 0.0 {
                    pen_r.max(m_pen)
                } else {
                    pen_r + m_pen
                }
            }
            _ => pen_r,
        }
    }

    /// Whatever its stored times, s's next action after the send is no earlier than from
    /// `at_x`, which pushes back its late deliveries from there (**TiedPush**).
    fn s_next_pushed(&self, h: &HandOver, at_x: f64, runs: &mut TiedRuns) -> f64 {
        let (ss, rt) = (&self.sched.plans[self.s].actions, &self.rates);
        let t = at_x + rt.handover + self.d(Some(h.x), ss[h.l + 1].loc) / rt.vs;
        self.pushed(runs, h.l + 1, t)
    }

    /// The pickup positions l2 ≤ l of one hand-over (from l back), each bounded, built and
    /// priced. `first_only`: only s's positions it can carry m through from its Start.
    fn retrieve_pickups(
        &mut self,
        h: &HandOver,
        (p, r_head, first_only): (usize, bool, bool),
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let (pr, ps, rt) = (
            &self.sched.plans[self.r],
            &self.sched.plans[self.s],
            self.rates,
        );
        let (rs, ss) = (&pr.actions, &ps.actions);
        let acq = rs[p];
        let sfix = fixed_prefix(ss);
        let (send, recv) = transfer_pair(self.sc, self.m, self.s, self.r, h.x);
        let mut r_built = false;
        // With `first_only`, s can carry m from its Start through l (checked by the caller).
        let skip = if first_only { h.l - sfix } else { 0 };
        for l2 in (sfix..=h.l).rev().skip(skip) {
            if ps.load[l2] + rt.size > rt.cap {
                break; // holding m from action l2 on overloads s, and so before
            }
            // Checked after the capacity walk, which must see every position.
            let Some(c) = self.class(r_head || l2 <= sfix, Variant::SRetrieves) else {
                continue;
            };
            let ds = self.s_dist_fetching(h, &acq, l2);
            let (pen, pen_r) = self.pickup_penalty(h, &acq, (l2, ds), runs);
            let dist_cost = rt.dc * (h.dr + ds - self.base_dist);
            if self.on(Bound::Candidate)
                && bounds::candidate(dist_cost, self.fixed, h.removable, [pen, pen_r])
                    >= self.best[c]
            {
                continue;
            }
            if !r_built {
                r_receiving(&mut ws.r_seq, rs, p, h.k, recv);
                r_built = true;
            }
            insert_two(&mut ws.s_seq, ss, l2, acq, h.l, send);
            self.consider(ev, ws, Variant::SRetrieves, c, dist_cost + self.fixed);
        }
    }

    /// s's distance with the acquisition after l2 and the send at x after l.
    fn s_dist_fetching(&self, h: &HandOver, acq: &Action, l2: usize) -> f64 {
        let ps = &self.sched.plans[self.s];
        let (ss, l, x) = (&ps.actions, h.l, Some(h.x));
        let d = |a, b| self.d(a, b);
        if l2 == l {
            ps.dist.0 - d(ss[l].loc, ss[l + 1].loc)
                + d(ss[l].loc, acq.loc)
                + d(acq.loc, x)
                + d(x, ss[l + 1].loc)
        } else {
            h.ds_send - d(ss[l2].loc, ss[l2 + 1].loc)
                + d(ss[l2].loc, acq.loc)
                + d(acq.loc, ss[l2 + 1].loc)
        }
    }

    /// The lateness a pickup after l2 adds, given s's distance `ds`: (s's side, r's side).
    fn pickup_penalty(
        &self,
        h: &HandOver,
        acq: &Action,
        (l2, ds): (usize, f64),
        runs: &mut TiedRuns,
    ) -> (f64, f64) {
        let (ps, rt, l) = (&self.sched.plans[self.s], self.rates, h.l);
        let ss = &ps.actions;
        let d = |a, b| self.d(a, b);
        // s waits at the pickup for m's window.
        let t_acq = ps.times[l2].0 + ss[l2].dur.0 + d(ss[l2].loc, acq.loc) / rt.vs;
        let wait_acq = (rt.earliest - t_acq).max(0.0);
        let pen = if !self.on(Bound::SDelay) {
            0.0
        } else if l2 == l {
            bounds::s_delay(
                rt.kt,
                wait_acq,
                rt.kv,
                (ds - ps.dist.0).max(0.0),
                late_run(ps, l + 1),
            )
        } else {
            let detour_acq = (ds - h.ds_send).max(0.0);
            bounds::s_delays_pickup_then_send(
                rt.kt * wait_acq + rt.kv * detour_acq,
                late_run(ps, l2 + 1),
                rt.kv * h.detour_send,
                late_run(ps, l + 1),
            )
        }
        .max(h.pen_send);
        let pen = if h.s_pens { pen } else { 0.0 };
        // s picks m up no earlier than from its stored time at l2, or at its last action
        // before its first tie when l2 is past it (less the most it can get earlier).
        let j = l2.min(self.s_tie - 1);
        let t_pick = ps.times[j].0 + ss[j].dur.0 + d(ss[j].loc, acq.loc) / rt.vs;
        let t_pick = if l2 < self.s_tie {
            t_pick
        } else {
            t_pick.max(
                ps.times[l2].0 + ss[l2].dur.0 + d(ss[l2].loc, acq.loc) / rt.vs
                    - self.max_advance(Variant::SRetrieves),
            )
        };
        let t_picked = t_pick.max(rt.earliest) + acq.dur.0;
        let at_x2 = h.at_x.max(t_picked + d(acq.loc, Some(h.x)) / rt.vs);
        let pen_r = self.r_pushed(h, at_x2).max(h.pen_r);
        // s's actions after the pickup and after the send are no earlier than those times
        // allow.
        let pen = pen.max(self.s_next_pushed(h, at_x2, runs));
        let after_pickup = if l2 < l {
            self.pushed(runs, l2 + 1, t_picked + d(acq.loc, ss[l2 + 1].loc) / rt.vs)
        } else {
            0.0
        };
        let pen = pen.max(after_pickup);
        (pen, pen_r)
    }
}
