//! The Simple Temporal Network over a set of plans (Section IV-C).
//!
//! Nodes are actions; consecutive actions `a, b` of one robot give `t_b ≥ t_a + a.dur + tt(a, b)`;
//! a transfer pair is tied, `t_send = t_receive`; each node has bounds `[lo, hi]` from
//! [`crate::schedule::bounds`]. Tied pairs are merged into one node, so the network is a graph
//! whose cycles are exactly the deadlocks of robots waiting on each other through transfers.
//! At a station ([`crate::model::Scenario::stations`]) the pair is not merged: the item waits
//! there, so an edge gives `t_receive ≥ t_send + send duration` instead.
//!
//! [`Stn::solve`] computes earliest times (the times robots execute at) with one forward pass in
//! topological order (Kahn), detects cycles, checks hard bounds, and optionally computes latest
//! times with one backward pass. It works on any set of action sequences — the real plans or
//! candidate plans built in scratch space — so evaluating a candidate never touches the schedule.
//! The set must be closed under transfer ties (every partner's sequence present).

use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::schedule::{bounds, lateness, Action, ActionKind, Schedule};
use crate::units::{Cost, Dist, Time};

const NONE: u32 = u32::MAX;

/// One robot's action sequence as the network sees it.
#[derive(Clone, Copy, Debug)]
pub struct Seq<'a> {
    /// The robot.
    pub robot: RobotIdx,
    /// When its Start is pinned.
    pub start: Time,
    /// Its actions, Start first, End last.
    pub actions: &'a [Action],
}

/// Why a set of sequences has no valid timing.
#[derive(Clone, Debug, PartialEq)]
pub enum StnError {
    /// Robots wait on each other in a cycle through transfers (deadlock).
    Cycle,
    /// A transfer half whose partner is not in the set (a bug in the caller).
    Unmatched(u64),
    /// An action cannot meet its hard upper bound (`seq` index into the input, action position).
    Late {
        /// Index of the sequence in the input slice.
        seq: usize,
        /// Position of the action.
        pos: usize,
    },
}

/// What one solve found for each sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeqCost {
    /// Distance driven.
    pub dist: Dist,
    /// Lateness of its soft deliveries.
    pub lateness: Time,
    /// Number of TransferSend actions.
    pub sends: u32,
    /// Whether it moves any item.
    pub used: bool,
    /// Total priced cost.
    pub cost: Cost,
}

/// Reusable scratch space for solving networks; allocation happens only when a larger network
/// than any before is seen.
#[derive(Clone, Debug, Default)]
pub struct Stn {
    off: Vec<usize>,
    seq_of: Vec<u32>,
    mate: Vec<u32>,
    arr: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Earliest time of each node, flattened (`off[k] + pos`).
    t: Vec<f64>,
    /// Latest time of each node (when asked for).
    lat: Vec<f64>,
    /// Travel time from each node to its successor on the same robot.
    tt: Vec<f64>,
    indeg: Vec<u32>,
    order: Vec<u32>,
    stack: Vec<u32>,
    links: Vec<(u64, u32)>,
    /// For a TransferSend at a station: its receive (`NONE` otherwise).
    after: Vec<u32>,
    /// Per-sequence results of the last solve.
    pub costs: Vec<SeqCost>,
}

/// Options for [`Stn::solve`].
#[derive(Clone, Copy, Debug)]
pub struct SolveMode {
    /// Return [`StnError::Late`] at the first hard bound missed (candidate evaluation); when
    /// false, times are computed anyway (reality may be late) and only cycles are errors.
    pub strict: bool,
    /// Also compute latest times.
    pub latest: bool,
}

impl Stn {
    /// Earliest time of action `pos` of sequence `k` in the last solve.
    #[inline]
    pub fn time(&self, k: usize, pos: usize) -> Time {
        Time(self.t[self.off[k] + pos])
    }
    /// Latest time of action `pos` of sequence `k` in the last solve (with `latest: true`).
    #[inline]
    pub fn latest(&self, k: usize, pos: usize) -> Time {
        Time(self.lat[self.off[k] + pos])
    }

    /// Solves the network of `seqs` (see the module docs).
    pub fn solve(
        &mut self,
        sc: &Scenario,
        seqs: &[Seq<'_>],
        mode: SolveMode,
    ) -> Result<Cost, StnError> {
        let map = Metric::of(&*sc.map);
        self.off.clear();
        let mut n = 0usize;
        for s in seqs {
            self.off.push(n);
            n += s.actions.len();
        }
        self.off.push(n);
        for v in [
            &mut self.arr,
            &mut self.t,
            &mut self.lat,
            &mut self.tt,
            &mut self.lo,
            &mut self.hi,
        ] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.arr.iter_mut().for_each(|x| *x = f64::NEG_INFINITY);
        self.seq_of.clear();
        self.mate.clear();
        self.mate.resize(n, NONE);
        self.indeg.clear();
        self.indeg.resize(n, 0);
        self.after.clear();
        self.after.resize(n, NONE);
        self.links.clear();
        self.costs.clear();

        for (k, s) in seqs.iter().enumerate() {
            let speed = sc.robots[s.robot].speed;
            let base = self.off[k];
            let mut c = SeqCost::default();
            for (i, a) in s.actions.iter().enumerate() {
                let g = base + i;
                self.seq_of.push(k as u32);
                let (lo, hi) = bounds(sc, s.robot, a, s.start);
                self.lo[g] = lo.0;
                self.hi[g] = hi.0;
                if let Some(b) = s.actions.get(i + 1) {
                    let d = map.leg(a.loc, b.loc);
                    c.dist += d;
                    self.tt[g] = d.over(speed).0;
                }
                if a.kind.is_transfer() {
                    self.links.push((a.link, g as u32));
                }
                if a.kind == ActionKind::TransferSend {
                    c.sends += 1;
                }
                c.used |= a.item.is_some();
            }
            self.costs.push(c);
        }
        // Pair the transfer halves by link id.
        self.links.sort_unstable();
        let mut i = 0;
        while i < self.links.len() {
            let (link, g) = self.links[i];
            match self.links.get(i + 1) {
                Some(&(l2, h)) if l2 == link => {
                    let act = |x: u32| {
                        let k = self.seq_of[x as usize] as usize;
                        &seqs[k].actions[x as usize - self.off[k]]
                    };
                    if sc.is_station(act(g).loc) {
                        // The item waits at the station: send first, then receive.
                        let (s, r) = if act(g).kind == ActionKind::TransferSend {
                            (g, h)
                        } else {
                            (h, g)
                        };
                        self.after[s as usize] = r;
                        self.indeg[r as usize] += 1;
                    } else {
                        self.mate[g as usize] = h;
                        self.mate[h as usize] = g;
                    }
                    i += 2;
                }
                _ => return Err(StnError::Unmatched(link)),
            }
        }
        // In-degrees of representatives (the smaller index of a tied pair).
        for g in 0..n {
            let k = self.seq_of[g] as usize;
            if g > self.off[k] {
                let r = self.rep(g);
                self.indeg[r] += 1;
            }
        }
        self.order.clear();
        self.stack.clear();
        for g in 0..n {
            if self.rep(g) == g && self.indeg[g] == 0 {
                self.stack.push(g as u32);
            }
        }
        while let Some(r) = self.stack.pop() {
            let r = r as usize;
            let m = self.mate[r];
            let mut t = self.lo[r].max(self.arr[r]);
            let mut hi = self.hi[r];
            if m != NONE {
                let m = m as usize;
                t = t.max(self.lo[m]).max(self.arr[m]);
                hi = hi.min(self.hi[m]);
            }
            if mode.strict && t > hi + 1e-9 * hi.abs().max(1.0) {
                let k = self.seq_of[r] as usize;
                return Err(StnError::Late {
                    seq: k,
                    pos: r - self.off[k],
                });
            }
            self.order.push(r as u32);
            for g in [r, m as usize] {
                if g == NONE as usize {
                    continue;
                }
                self.t[g] = t;
                let k = self.seq_of[g] as usize;
                let w = self.after[g];
                if w != NONE {
                    let w = w as usize;
                    let ready = t + seqs[k].actions[g - self.off[k]].dur.0;
                    if ready > self.arr[w] {
                        self.arr[w] = ready;
                    }
                    self.indeg[w] -= 1;
                    if self.indeg[w] == 0 {
                        self.stack.push(w as u32);
                    }
                }
                if g + 1 < self.off[k + 1] {
                    let s = g + 1;
                    let dep = t + seqs[k].actions[g - self.off[k]].dur.0 + self.tt[g];
                    if dep > self.arr[s] {
                        self.arr[s] = dep;
                    }
                    let rs = self.rep(s);
                    self.indeg[rs] -= 1;
                    if self.indeg[rs] == 0 {
                        self.stack.push(rs as u32);
                    }
                }
            }
        }
        let reps = (0..n).filter(|&g| self.rep(g) == g).count();
        if self.order.len() != reps {
            return Err(StnError::Cycle);
        }
        if mode.latest {
            for idx in (0..self.order.len()).rev() {
                let r = self.order[idx] as usize;
                let m = self.mate[r];
                let mut l = f64::INFINITY;
                for g in [r, m as usize] {
                    if g == NONE as usize {
                        continue;
                    }
                    l = l.min(self.hi[g]);
                    let k = self.seq_of[g] as usize;
                    let dur = seqs[k].actions[g - self.off[k]].dur.0;
                    if g + 1 < self.off[k + 1] {
                        l = l.min(self.lat[g + 1] - dur - self.tt[g]);
                    }
                    let w = self.after[g];
                    if w != NONE {
                        l = l.min(self.lat[w as usize] - dur);
                    }
                }
                self.lat[r] = l;
                if m != NONE {
                    self.lat[m as usize] = l;
                }
            }
        }
        let p = &sc.params;
        let mut total = Cost::ZERO;
        for (k, s) in seqs.iter().enumerate() {
            let base = self.off[k];
            let mut late = Time::ZERO;
            for (i, a) in s.actions.iter().enumerate() {
                late += lateness(sc, a, Time(self.t[base + i]));
            }
            let c = &mut self.costs[k];
            c.lateness = late;
            c.cost = c.dist.priced(p.distance_cost)
                + late.priced(p.k_late)
                + Cost(p.transfer_cost * c.sends as f64)
                + Cost(if c.used { p.robot_fixed_cost } else { 0.0 });
            total += c.cost;
        }
        Ok(total)
    }

    #[inline]
    fn rep(&self, g: usize) -> usize {
        let m = self.mate[g];
        if m != NONE && (m as usize) < g {
            m as usize
        } else {
            g
        }
    }
}

/// The robots linked to `seed` through transfer ties in `sched` (including `seed`), appended to
/// `out` without duplicates.
pub fn component(sched: &Schedule, seed: RobotIdx, out: &mut Vec<RobotIdx>) {
    if out.contains(&seed) {
        return;
    }
    let first = out.len();
    out.push(seed);
    let mut i = first;
    while i < out.len() {
        let r = out[i];
        for a in &sched.plans[r].actions {
            if let Some(p) = a.partner {
                if a.kind.is_transfer() && !out.contains(&p) {
                    out.push(p);
                }
            }
        }
        i += 1;
    }
}

/// Recomputes times, latest times, loads and costs of the plans of `robots` and everything
/// linked to them. A plan's version is bumped when its actions were replaced (`dirty`) or any
/// computed value changed; the robots so bumped are returned. Times are computed even when a hard
/// bound is missed (the world may have made the schedule late); a deadlock is an error and
/// changes nothing.
pub fn refresh(
    sc: &Scenario,
    sched: &mut Schedule,
    robots: &[RobotIdx],
    stn: &mut Stn,
) -> Result<Vec<RobotIdx>, StnError> {
    let mut set = Vec::with_capacity(robots.len() * 2);
    for &r in robots {
        component(sched, r, &mut set);
    }
    set.sort_unstable();
    let seqs: Vec<Seq<'_>> = set
        .iter()
        .map(|&r| Seq {
            robot: r,
            start: sched.plans[r].start_time,
            actions: &sched.plans[r].actions,
        })
        .collect();
    stn.solve(
        sc,
        &seqs,
        SolveMode {
            strict: false,
            latest: true,
        },
    )?;
    drop(seqs);
    let mut bumped = Vec::new();
    let (mut times, mut latest, mut loads) = (Vec::new(), Vec::new(), Vec::new());
    for (k, &r) in set.iter().enumerate() {
        let plan = &mut sched.plans[r];
        let n = plan.actions.len();
        times.clear();
        latest.clear();
        loads.clear();
        let mut load: i64 = 0;
        for i in 0..n {
            times.push(stn.time(k, i));
            latest.push(stn.latest(k, i));
            let a = &plan.actions[i];
            if let Some(m) = a.item {
                load += a.kind.load_sign() as i64 * sc.items[m].size as i64;
            }
            loads.push(load.max(0) as u32);
        }
        let c = stn.costs[k];
        // What the first action after Start (and the items already aboard, whose Retrieves sit
        // at Start) can learn of the Start: the arrival there, unless it waits for its own
        // window anyway. Everything after it is the tail.
        let fp = plan
            .actions
            .iter()
            .take_while(|a| a.kind == ActionKind::Start || a.carried)
            .count();
        let first_arrival = match (plan.actions.get(fp - 1), plan.actions.get(fp)) {
            (Some(a), Some(b)) => {
                let arrival = times[fp - 1].0
                    + a.dur.0
                    + Metric::of(&*sc.map).leg(a.loc, b.loc).0 / sc.robots[r].speed;
                let (lo, _) = bounds(sc, r, b, plan.start_time);
                Time(arrival.max(lo.0))
            }
            _ => Time::ZERO,
        };
        // The tail decides most bids; a robot moving along its plan on schedule changes only its
        // Start (and the place of what it carries).
        // Robots report positions a hop at a time, so the same schedule can come back a few
        // ulps off; such noise is not a change of plan.
        // (An infinite bound is close only to itself: a latest time that became finite is a
        // change, though its difference is below any relative tolerance.)
        let close = |a: &[Time], b: &[Time]| {
            a.len() == b.len()
                && a.iter().zip(b).all(|(x, y)| {
                    x == y
                        || (x.0.is_finite()
                            && y.0.is_finite()
                            && (x.0 - y.0).abs() <= 1e-12 * x.0.abs().max(1.0))
                })
        };
        let tail_same = !plan.dirty
            && close(&[plan.first_arrival], &[first_arrival])
            && close(
                plan.times.get(fp..).unwrap_or(&[]),
                times.get(fp..).unwrap_or(&[]),
            )
            && close(
                plan.latest.get(fp..).unwrap_or(&[]),
                latest.get(fp..).unwrap_or(&[]),
            )
            && plan.load == loads
            && close(&[plan.lateness], &[c.lateness]);
        let same = tail_same && !plan.start_dirty && plan.times == times && plan.cost == c.cost;
        if same {
            continue;
        }
        if !tail_same {
            plan.tail_version = sched.next_version;
        }
        plan.first_arrival = first_arrival;
        plan.late_run = late_run(sc, r, &plan.actions, &times);
        std::mem::swap(&mut plan.times, &mut times);
        std::mem::swap(&mut plan.latest, &mut latest);
        std::mem::swap(&mut plan.load, &mut loads);
        plan.dist = c.dist;
        plan.lateness = c.lateness;
        plan.cost = c.cost;
        plan.linked = plan.actions.iter().any(|a| a.kind.is_transfer());
        plan.dirty = false;
        plan.start_dirty = false;
        plan.version = sched.next_version;
        sched.next_version += 1;
        bumped.push(r);
    }
    Ok(bumped)
}

/// Refreshes every plan of the schedule.
pub fn refresh_all(sc: &Scenario, sched: &mut Schedule, stn: &mut Stn) -> Result<(), StnError> {
    let all: Vec<RobotIdx> = (0..sched.plans.len()).collect();
    refresh(sc, sched, &all, stn).map(|_| ())
}

/// [`Plan::late_run`](crate::schedule::Plan::late_run) of a plan with these times. An action
/// waits when it starts later than its arrival from the action before; one that might wait by
/// rounding noise counts as waiting, which only weakens the bound.
fn late_run(sc: &Scenario, r: RobotIdx, actions: &[Action], times: &[Time]) -> Vec<u32> {
    let n = actions.len();
    let mut run = vec![0u32; n];
    let mut next = 0u32;
    for i in (1..n).rev() {
        let (a, b) = (&actions[i - 1], &actions[i]);
        let own = times[i - 1].0
            + a.dur.0
            + Metric::of(&*sc.map).leg(a.loc, b.loc).0 / sc.robots[r].speed;
        run[i] = if times[i].0 <= own {
            u32::from(lateness(sc, b, times[i]).0 > 0.0) + next
        } else {
            0
        };
        next = run[i];
    }
    run
}
