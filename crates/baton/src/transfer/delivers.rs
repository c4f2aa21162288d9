//! Variant "s delivers": r (holding m from `p` to `q`) sends m to s at a point x after its
//! action k; s receives it after its action l and takes over r's release of m, after its
//! action l2 ≥ l.
//!
//! [`Search::s_delivers`] walks the hand-overs (k, l, x); [`Search::deliver_handover`] bounds
//! all candidates of one hand-over at once and [`Search::deliver_releases`] walks its release
//! positions l2, each bounded again before it is built and priced. Distances and s's capacity
//! are updated in O(1) per candidate.

use super::bounds::{self, Bound};
use super::candidates::{insert_two, meeting_points, r_sending, transfer_pair, Class, Variant};
use super::holder::mate_of;
use super::search::{late_run, Search};
use super::tied_runs::TiedRuns;
use super::TransferScratch;
use crate::delta::wait_at;
use crate::insert::fixed_prefix;
use crate::map::NodeId;
use crate::moves::{seq_dist_on, Evaluator};
use crate::schedule::{Action, ActionKind};
use crate::tol;

/// What every "s delivers" candidate of one custody of m on r shares.
struct Custody<'r> {
    /// r's plan (a joint bid's, with m inserted, is not the stored one).
    rs: &'r [Action],
    q: usize,
    /// r's release of m, which s takes over.
    rel: Action,
    /// r's distance now.
    dist_r: f64,
    /// With r's own stored plan and the holder's bounds (not a joint bid): r reaches the
    /// hand-over no earlier than from its stored time at k, and s waits for it there.
    stored: bool,
    /// What r waits at its release now.
    wait_q: f64,
    /// r's release a hand-over to a third robot t: (t's half's stored time, t's late run
    /// after it). s takes it over, and t's half can start no earlier than s gets there.
    relay: Option<(f64, f64)>,
    /// r delivers m itself (with `stored`): s's release of m is its delivery.
    m_direct: bool,
    /// m's priced lateness now (0 unless r delivers it).
    m_now: f64,
}

/// The bounds one hand-over (k, l, x) gives every release position after it.
struct HandOver {
    k: usize,
    l: usize,
    x: NodeId,
    class: Class,
    /// r's distance in the candidate, and s's up to the receive.
    dr: f64,
    ds_recv: f64,
    /// What s waits for r at x, and its detour through x.
    wait: f64,
    detour_x: f64,
    /// m delivered straight from the hand-over, and m's priced lateness then.
    t_del_x: f64,
    m_lb_x: f64,
    /// s's next action after the receive is no earlier than this.
    t_next_s: f64,
    /// The most lateness any of its candidates can remove.
    removable: f64,
    /// Lateness added on s's side, r's (or a relay's) side, and m's own growth.
    pen_s: f64,
    pen_r: f64,
    m_pen: f64,
}

/// The hand-over's times with r's stored plan: (s waits, r waits, relay push, relay gain,
/// meeting time).
struct Meeting {
    wait: f64,
    wait_r: f64,
    pen_t: f64,
    ahead: f64,
    t_meet: f64,
}

impl Meeting {
    /// Without r's stored plan (a joint bid): nothing known, no bound from the meeting.
    const UNKNOWN: Meeting = Meeting {
        wait: 0.0,
        wait_r: 0.0,
        pen_t: 0.0,
        ahead: 0.0,
        t_meet: f64::NEG_INFINITY,
    };
}

impl Search<'_> {
    /// "s delivers" for r's plan `rs`, holding m from `p` to `q` (see the module doc).
    pub(super) fn s_delivers(
        &mut self,
        rs: &[Action],
        p: usize,
        q: usize,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let cu = self.custody_of(rs, q);
        let ps = &self.sched.plans[self.s];
        let ss = &ps.actions;
        let (fr, fs) = (fixed_prefix(rs), fixed_prefix(ss));
        for k in p..q.min(self.handover_end) {
            let next = if k + 1 == q { &rs[q + 1] } else { &rs[k + 1] };
            // No wait among r's actions between the hand-over and its release: a delay at the
            // hand-over reaches the release's place in full.
            let smooth =
                cu.stored && (k + 1..q).all(|j| wait_at(self.sc, self.sched, self.r, j) <= 0.0);
            for l in fs..ss.len() - 1 {
                // Reads a Start: a hand-over on r's or s's first leg out of its Start.
                let head = k <= fr || l <= fs || q - 1 <= fr;
                let Some(class) = self.class(head, Variant::SDelivers) else {
                    continue;
                };
                if ps.load[l] + self.rates.size > self.rates.cap {
                    continue;
                }
                meeting_points(
                    self.sc,
                    (self.r, self.s),
                    [rs[k].loc, next.loc],
                    [ss[l].loc, ss[l + 1].loc],
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let slot = (k, l, ws.pts[pi], class);
                    if let Some(h) = self.deliver_handover(&cu, slot, smooth, runs) {
                        self.deliver_releases(&cu, &h, ev, ws, runs);
                    }
                }
            }
        }
    }

    fn custody_of<'r>(&self, rs: &'r [Action], q: usize) -> Custody<'r> {
        let sched = self.sched;
        let rel = rs[q];
        let stored = self.holder.is_some() && !self.joint;
        let relay = if stored && rel.kind == ActionKind::TransferSend {
            mate_of(sched, &rel)
                .map(|(t, j)| (sched.plans[t].times[j].0, late_run(&sched.plans[t], j + 1)))
        } else {
            None
        };
        Custody {
            rs,
            q,
            rel,
            dist_r: if self.joint {
                // Bounds only (a zoned pair has them off): the map's distances.
                seq_dist_on(self.map, rs).0
            } else {
                sched.plans[self.r].dist.0
            },
            stored,
            wait_q: if stored {
                wait_at(self.sc, sched, self.r, q)
            } else {
                0.0
            },
            relay,
            m_direct: stored && self.holder.is_some_and(|hb| hb.r_delivers),
            m_now: self.holder.map_or(0.0, |hb| hb.m_lateness),
        }
    }

    /// r's distance with the send after k joining leg (k, next) and the release gone.
    fn r_dist_sending(&self, cu: &Custody, k: usize, x: Option<NodeId>) -> f64 {
        let (rs, q, rel) = (cu.rs, cu.q, &cu.rel);
        let d = |a, b| self.d(a, b);
        if k + 1 == q {
            cu.dist_r - d(rs[k].loc, rel.loc) - d(rel.loc, rs[q + 1].loc)
                + d(rs[k].loc, x)
                + d(x, rs[q + 1].loc)
        } else {
            cu.dist_r - d(rs[k].loc, rs[k + 1].loc) + d(rs[k].loc, x) + d(x, rs[k + 1].loc)
                - d(rs[q - 1].loc, rel.loc)
                - d(rel.loc, rs[q + 1].loc)
                + d(rs[q - 1].loc, rs[q + 1].loc)
        }
    }

    /// When r and s meet at x (r after k, s after l), with r's stored plan.
    fn meeting(&self, cu: &Custody, k: usize, l: usize, x: Option<NodeId>) -> Meeting {
        let (pr, ps) = (&self.sched.plans[self.r], &self.sched.plans[self.s]);
        let (rs, ss, rt) = (cu.rs, &ps.actions, &self.rates);
        let t_r = pr.times[k].0 + rs[k].dur.0 + self.d(rs[k].loc, x) / rt.vr;
        let t_s = ps.times[l].0 + ss[l].dur.0 + self.d(ss[l].loc, x) / rt.vs;
        // Past s's first tie, s reaches x no earlier than from its last action before the
        // tie. Nor, whatever its ties, than from its stored time at l less the most any
        // action can get earlier (**MaxAdvance**).
        let t_s_lo = if l < self.s_tie {
            t_s
        } else {
            let j = self.s_tie - 1;
            (ps.times[j].0 + ss[j].dur.0 + self.d(ss[j].loc, x) / rt.vs)
                .max(t_s - self.max_advance(Variant::SDelivers))
        };
        let t_meet = t_r.max(t_s_lo).max(rt.earliest);
        // With a relay, `ahead` is how much earlier than now t's half can be: s hands m on
        // no earlier than `t_rel`.
        let (pen_t, ahead) = cu.relay.map_or((0.0, 0.0), |(t_tie, run_t)| {
            let t_rel = t_meet + rt.handover + self.d(x, cu.rel.loc) / rt.vs;
            let (pen, ahead) = bounds::relay_push(rt.kt, t_rel, t_tie, run_t);
            (if self.on(Bound::RelayPush) { pen } else { 0.0 }, ahead)
        });
        // At a station r may leave the item and go on: it never waits for s.
        let wait_r = if self.sc.is_station(x) {
            0.0
        } else {
            (t_s_lo.max(rt.earliest) - t_r).max(0.0)
        };
        Meeting {
            wait: (t_r.max(rt.earliest) - t_s).max(0.0),
            wait_r,
            pen_t,
            ahead,
            t_meet,
        }
    }

    /// The bound on every candidate with the hand-over (k, l, x): `None` when none of them
    /// can beat the best (or meet m's hard deadline).
    fn deliver_handover(
        &self,
        cu: &Custody,
        (k, l, xn, class): (usize, usize, NodeId, Class),
        smooth: bool,
        runs: &mut TiedRuns,
    ) -> Option<HandOver> {
        let (ps, rt, x) = (&self.sched.plans[self.s], self.rates, Some(xn));
        let ss = &ps.actions;
        let dist_s = ps.dist.0;
        let dr = self.r_dist_sending(cu, k, x);
        let ds_recv = dist_s - self.d(ss[l].loc, ss[l + 1].loc) + self.d(ss[l].loc, x);
        // Whatever the release position, s drives at least ds_recv + d(x, next), and its
        // actions from l + 1 on are that much later.
        let detour_x = (ds_recv + self.d(x, ss[l + 1].loc) - dist_s).max(0.0);
        // s's stored times hold in the candidate up to l (see `Search::s_tie`): only then do
        // its arrival bound the hand-over and its detours and waits price its late deliveries.
        let s_known = l < self.s_tie;
        let mt = if cu.stored {
            self.meeting(cu, k, l, x)
        } else {
            Meeting::UNKNOWN
        };
        // m's delivery by s straight from the hand-over, and its priced lateness there: the
        // least m's lateness can be whatever s's release position.
        let t_del_x = mt.t_meet + rt.handover + self.d(x, cu.rel.loc) / rt.vs;
        let m_lb_x = (t_del_x - rt.latest).max(0.0) * rt.k_late;
        let removable = match self.removable_delivering(t_del_x) {
            Some(r) => r,
            None if !self.on(Bound::MDeadline) => f64::INFINITY,
            None => return None,
        };
        // `removable` counts m's most gain; its lateness can grow instead.
        let m_pen = if cu.m_direct && !rt.m_hard && self.on(Bound::MLater) {
            bounds::m_growth(m_lb_x, cu.m_now)
        } else {
            0.0
        };
        // s leaves the hand-over no earlier than `t_meet` allows, whatever its stored times:
        // its next action is no earlier than `t_next_s`, which pushes back its late
        // deliveries from there one for one.
        let t_next_s = mt.t_meet + rt.handover + self.d(x, ss[l + 1].loc) / rt.vs;
        let pen_next = self.pushed(runs, l + 1, t_next_s);
        let pen_s = if s_known && self.on(Bound::SDelay) {
            bounds::s_delay(rt.kt, mt.wait, rt.kv, detour_x, late_run(ps, l + 1))
        } else {
            0.0
        }
        .max(pen_next);
        let (removable, pen_r) = self.r_side(cu, &mt, smooth, dr, removable);
        let dist_cost = rt.dc * (dr + ds_recv + self.d(x, ss[l + 1].loc) - self.base_dist);
        if self.on(Bound::Candidate)
            && bounds::candidate(dist_cost, self.fixed, removable, [pen_s, pen_r, m_pen])
                >= self.best[class]
        {
            return None;
        }
        Some(HandOver {
            k,
            l,
            x: xn,
            class,
            dr,
            ds_recv,
            wait: mt.wait,
            detour_x,
            t_del_x,
            m_lb_x,
            t_next_s,
            removable,
            pen_s,
            pen_r,
            m_pen,
        })
    }

    /// r's and a relay partner's side of the bound: (the lateness that can go, the lateness
    /// added). Two bounds exist, the tighter one counts: t's half can get no earlier and
    /// pushes back t's late deliveries (**RelayPush**), or — when r delivers m itself or
    /// relays it, and nothing waits in between — r reaches the action after its release
    /// later by `net` (earlier when negative), which bounds what its downstream can gain
    /// (**RSavedTime**: with a relay, r after its release gains at most −net and t's half at
    /// most `ahead`, and whatever lies downstream of either at most the larger) and pushes
    /// back its late deliveries there (**RPush**).
    fn r_side(
        &self,
        cu: &Custody,
        mt: &Meeting,
        smooth: bool,
        dr: f64,
        removable: f64,
    ) -> (f64, f64) {
        let by_t = (removable, mt.pen_t);
        let Some(hb) = self.holder else {
            return by_t;
        };
        let gain_all = hb.max_downstream_gain(Variant::SDelivers, self.on);
        if !(smooth && gain_all.is_finite() && (hb.r_delivers || cu.relay.is_some())) {
            return by_t;
        }
        let rt = &self.rates;
        let net = mt.wait_r + (dr - cu.dist_r) / rt.vr + rt.handover - cu.rel.dur.0 - cu.wait_q;
        let (late, gain) = if hb.r_delivers {
            (hb.late_after_release, (-net).max(0.0))
        } else {
            (
                hb.late_after_release.saturating_add(hb.late_after_relay),
                (-net).max(mt.ahead),
            )
        };
        let removable_r = if self.on(Bound::RSavedTime) {
            removable - gain_all + bounds::saved_time_gain(gain_all, rt.k_late, late, gain)
        } else {
            removable
        };
        let pr = &self.sched.plans[self.r];
        let pen_r = if self.on(Bound::RPush) {
            rt.kt * net.max(0.0) * late_run(pr, cu.q + 1)
        } else {
            0.0
        };
        let by_r = (removable_r, pen_r);
        if by_r.1 - by_r.0 >= by_t.1 - by_t.0 {
            by_r
        } else {
            by_t
        }
    }

    /// The release positions l2 ≥ l of one hand-over, each bounded, built and priced.
    fn deliver_releases(
        &mut self,
        cu: &Custody,
        h: &HandOver,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let (ps, rt) = (&self.sched.plans[self.s], self.rates);
        let ss = &ps.actions;
        let (send, recv) = transfer_pair(self.sc, self.m, self.r, self.s, h.x);
        let mut r_built = false;
        // s's own drive and work from action l + 1 to l2 (none for l2 = l + 1).
        let mut own_s = 0.0;
        for l2 in h.l..ss.len() - 1 {
            if l2 > h.l && ps.load[l2] + rt.size > rt.cap {
                break; // carrying m through action l2 overloads s, and so on after
            }
            if l2 > h.l + 1 {
                own_s += ss[l2 - 1].dur.0 + self.d(ss[l2 - 1].loc, ss[l2].loc) / rt.vs;
            }
            let ds = self.s_dist_releasing(cu, h, l2);
            let Some(pen) = self.release_penalty(cu, h, (l2, ds, own_s), runs) else {
                continue;
            };
            let dist_cost = rt.dc * (h.dr + ds - self.base_dist);
            if self.on(Bound::Candidate)
                && bounds::candidate(dist_cost, self.fixed, h.removable, [pen, h.pen_r])
                    >= self.best[h.class]
            {
                continue;
            }
            if !r_built {
                r_sending(&mut ws.r_seq, cu.rs, h.k, cu.q, send);
                r_built = true;
            }
            insert_two(&mut ws.s_seq, ss, h.l, recv, l2, cu.rel);
            self.consider(ev, ws, Variant::SDelivers, h.class, dist_cost + self.fixed);
        }
    }

    /// s's distance with the receive at x after l and the release after l2.
    fn s_dist_releasing(&self, cu: &Custody, h: &HandOver, l2: usize) -> f64 {
        let ss = &self.sched.plans[self.s].actions;
        let (x, rel, l) = (Some(h.x), cu.rel.loc, h.l);
        let d = |a, b| self.d(a, b);
        if l2 == l {
            h.ds_recv + d(x, rel) + d(rel, ss[l + 1].loc)
        } else {
            h.ds_recv + d(x, ss[l + 1].loc) - d(ss[l2].loc, ss[l2 + 1].loc)
                + d(ss[l2].loc, rel)
                + d(rel, ss[l2 + 1].loc)
        }
    }

    /// The lateness a release after l2 adds (s's side, pushed back through ties, and m's own
    /// growth), given s's distance `ds` and own drive `own_s` from l + 1 to l2; `None` when
    /// s would miss m's hard deadline (**MDeadline**).
    fn release_penalty(
        &self,
        cu: &Custody,
        h: &HandOver,
        (l2, ds, own_s): (usize, f64, f64),
        runs: &mut TiedRuns,
    ) -> Option<f64> {
        let (ps, rt, l) = (&self.sched.plans[self.s], self.rates, h.l);
        let (ss, rel) = (&ps.actions, &cu.rel);
        // s reaches the release no earlier than from the hand-over through its actions in
        // between, nor (before its first tie) than from its stored time at l2; what follows
        // the release is pushed back from there.
        let t_del = if l2 == l {
            h.t_del_x
        } else {
            let own = h.t_next_s + own_s + ss[l2].dur.0 + self.d(ss[l2].loc, rel.loc) / rt.vs;
            let from_l2 = ps.times[l2].0 + ss[l2].dur.0 + self.d(ss[l2].loc, rel.loc) / rt.vs;
            if l2 < self.s_tie {
                own.max(from_l2)
            } else {
                own.max(from_l2 - self.max_advance(Variant::SDelivers))
            }
        };
        let t_after = t_del + rel.dur.0 + self.d(rel.loc, ss[l2 + 1].loc) / rt.vs;
        let pen_after = self.pushed(runs, l2 + 1, t_after);
        // The release's detour delays s's actions after it.
        let dist_s = ps.dist.0;
        let pen = if !self.on(Bound::SDelay) {
            0.0
        } else if l2 == l {
            bounds::s_delay(
                rt.kt,
                h.wait,
                rt.kv,
                (ds - dist_s).max(0.0),
                late_run(ps, l + 1),
            )
        } else {
            let detour_rel = (ds - dist_s - h.detour_x).max(0.0);
            bounds::s_delays_handover_then_release(
                rt.kt * h.wait + rt.kv * h.detour_x,
                late_run(ps, l + 1),
                rt.kv * detour_rel,
                late_run(ps, l2 + 1),
            )
        }
        .max(h.pen_s);
        // A tie of s up to the release could let what follows it gain.
        let pen = if l2 < self.s_tie { pen } else { h.pen_s }.max(pen_after);
        // When r delivered m itself, m's lateness can grow as well as shrink: s delivers it
        // no earlier than `t_del`. `removable` counted m's most gain at the hand-over; this
        // adds what that leaves out.
        let m_pen = if cu.m_direct && l2 > l {
            if rt.m_hard && tol::past(t_del, rt.latest) {
                if self.on(Bound::MDeadline) {
                    return None;
                }
                0.0
            } else if rt.m_hard || !self.on(Bound::MLater) {
                0.0
            } else {
                let lb = (t_del.max(h.t_del_x) - rt.latest).max(0.0) * rt.k_late;
                bounds::m_growth(lb, cu.m_now.min(h.m_lb_x))
            }
        } else {
            h.m_pen
        };
        Some(pen + m_pen)
    }
}
