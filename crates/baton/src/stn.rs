//! The Simple Temporal Network over a set of plans (Section IV-C).
//!
//! Nodes are actions; consecutive actions `a, b` of one robot give `t_b ≥ t_a + a.dur + tt(a, b)`;
//! a transfer pair is tied, `t_send = t_receive`; each node has bounds `[lo, hi]` from
//! [`crate::schedule::bounds`]. Tied pairs are merged into one node, so the network is a graph
//! whose cycles are exactly the deadlocks of robots waiting on each other through transfers.
//! At a station ([`crate::model::Scenario::stations`]) the pair is not merged: the item waits
//! there, so an edge gives `t_receive ≥ t_send + send duration` instead.
//!
//! [`Stn::solve`] computes earliest times (the times robots execute at) with the timing kernel's
//! forward pass in topological order (Kahn; `crate::timing::graph`, shared with the candidate
//! pricing of [`crate::delta`]), detects cycles, checks hard bounds, and optionally computes
//! latest times with one backward pass. It works on any set of action sequences — the real plans
//! or candidate plans built in scratch space — so evaluating a candidate never touches the
//! schedule. The set must be closed under transfer ties (every partner's sequence present).
//! [`refresh`] writes the results into the plans and bumps their versions.
//!
//! Start reading at [`Stn::solve`], then [`refresh`].

use crate::map::Metric;
use crate::model::{RobotIdx, Scenario};
use crate::schedule::{bounds, lateness, Action, ActionKind, Plan, Schedule};
use crate::timing::graph::{Departure, SlotGraph};
use crate::timing::{arrival, NONE};
use crate::tol;
use crate::units::{Cost, Dist, Time};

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
    /// The network: a slot per sequence, earliest times after a solve.
    graph: SlotGraph,
    /// Latest time of each node (when asked for).
    lat: Vec<f64>,
    /// The representatives in the order the forward pass timed them.
    order: Vec<u32>,
    /// Every transfer half: its link and its node, sorted to pair them.
    links: Vec<(u64, u32)>,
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
        Time(self.graph.t[self.graph.off[k] + pos])
    }
    /// Latest time of action `pos` of sequence `k` in the last solve (with `latest: true`).
    #[inline]
    pub fn latest(&self, k: usize, pos: usize) -> Time {
        Time(self.lat[self.graph.off[k] + pos])
    }

    /// Solves the network of `seqs` (see the module docs).
    pub fn solve(
        &mut self,
        sc: &Scenario,
        seqs: &[Seq<'_>],
        mode: SolveMode,
    ) -> Result<Cost, StnError> {
        self.build(sc, seqs);
        self.pair_links(sc, seqs)?;
        self.order.clear();
        let order = &mut self.order;
        let acyclic = self.graph.forward(|g, r, _, t, hi| {
            if mode.strict && tol::past(t, hi) {
                let k = g.slot[r] as usize;
                return Err(StnError::Late {
                    seq: k,
                    pos: r - g.off[k],
                });
            }
            order.push(r as u32);
            Ok(())
        })?;
        if !acyclic {
            return Err(StnError::Cycle);
        }
        if mode.latest {
            self.backward();
        }
        Ok(self.price(sc, seqs))
    }

    /// Fills the nodes of `seqs` (bounds, durations, travel) and their distances, sends and use.
    fn build(&mut self, sc: &Scenario, seqs: &[Seq<'_>]) {
        let map = Metric::of(&*sc.map);
        let graph = &mut self.graph;
        graph.reset(
            seqs.iter().map(|s| s.actions.len()),
            Departure::AfterDuration,
        );
        self.lat.clear();
        self.lat.resize(graph.len(), 0.0);
        self.links.clear();
        self.costs.clear();
        for (k, s) in seqs.iter().enumerate() {
            let speed = sc.robots[s.robot].speed;
            let map = sc.metric_with(s.robot, map);
            let base = graph.off[k];
            let mut c = SeqCost::default();
            for (i, a) in s.actions.iter().enumerate() {
                let g = base + i;
                let (lo, hi) = bounds(sc, s.robot, a, s.start);
                graph.lo[g] = lo.0;
                graph.hi[g] = hi.0;
                graph.dur[g] = a.dur.0;
                if let Some(b) = s.actions.get(i + 1) {
                    let d = map.leg(a.loc, b.loc);
                    c.dist += d;
                    graph.travel[g] = d.over(speed).0;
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
    }

    /// Pairs the transfer halves by link id: mates away from a station, a send → receive edge
    /// at one.
    fn pair_links(&mut self, sc: &Scenario, seqs: &[Seq<'_>]) -> Result<(), StnError> {
        self.links.sort_unstable();
        let graph = &mut self.graph;
        let mut i = 0;
        while i < self.links.len() {
            let (link, g) = self.links[i];
            match self.links.get(i + 1) {
                Some(&(l2, h)) if l2 == link => {
                    let act = |x: u32| {
                        let k = graph.slot[x as usize] as usize;
                        &seqs[k].actions[x as usize - graph.off[k]]
                    };
                    if sc.is_station(act(g).loc) {
                        // The item waits at the station: send first, then receive.
                        let (s, r) = if act(g).kind == ActionKind::TransferSend {
                            (g, h)
                        } else {
                            (h, g)
                        };
                        graph.after[s as usize] = r;
                    } else {
                        graph.mate[g as usize] = h;
                        graph.mate[h as usize] = g;
                    }
                    i += 2;
                }
                _ => return Err(StnError::Unmatched(link)),
            }
        }
        Ok(())
    }

    /// Latest times: one backward pass in the reverse of the forward pass's order.
    fn backward(&mut self) {
        let graph = &self.graph;
        for idx in (0..self.order.len()).rev() {
            let r = self.order[idx] as usize;
            let m = graph.mate[r];
            let mut l = f64::INFINITY;
            for g in [r, m as usize] {
                if g == NONE as usize {
                    continue;
                }
                l = l.min(graph.hi[g]);
                let k = graph.slot[g] as usize;
                let dur = graph.dur[g];
                if g + 1 < graph.off[k + 1] {
                    l = l.min(self.lat[g + 1] - dur - graph.travel[g]);
                }
                let w = graph.after[g];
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

    /// Each sequence's lateness and priced cost at the times found; their total.
    fn price(&mut self, sc: &Scenario, seqs: &[Seq<'_>]) -> Cost {
        let p = &sc.params;
        let mut total = Cost::ZERO;
        for (k, s) in seqs.iter().enumerate() {
            let base = self.graph.off[k];
            let mut late = Time::ZERO;
            for (i, a) in s.actions.iter().enumerate() {
                late += lateness(sc, a, Time(self.graph.t[base + i]));
            }
            let c = &mut self.costs[k];
            c.lateness = late;
            c.cost = c.dist.priced(p.distance_cost)
                + late.priced(p.k_late)
                + Cost(p.transfer_cost * c.sends as f64)
                + Cost(if c.used { p.robot_fixed_cost } else { 0.0 });
            total += c.cost;
        }
        total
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

/// The robots linked to any of `seeds` through transfer ties (the seeds included), sorted.
/// [`component`] for many seeds at once: membership is a flag per robot, so refreshing the
/// whole fleet costs its plans' length, not the square of its size.
pub fn components(sched: &Schedule, seeds: &[RobotIdx]) -> Vec<RobotIdx> {
    let mut seen = vec![false; sched.plans.len()];
    let mut out = Vec::with_capacity(seeds.len() * 2);
    for &seed in seeds {
        if std::mem::replace(&mut seen[seed], true) {
            continue;
        }
        let first = out.len();
        out.push(seed);
        let mut i = first;
        while i < out.len() {
            for a in &sched.plans[out[i]].actions {
                if let Some(p) = a.partner {
                    if a.kind.is_transfer() && !std::mem::replace(&mut seen[p], true) {
                        out.push(p);
                    }
                }
            }
            i += 1;
        }
    }
    out.sort_unstable();
    out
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
    let set = components(sched, robots);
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
    let mut new = Computed::default();
    for (k, &r) in set.iter().enumerate() {
        let plan = &mut sched.plans[r];
        new.fill(sc, stn, k, plan);
        let Computed {
            times,
            latest,
            loads,
        } = &mut new;
        let c = stn.costs[k];
        let (fp, first_arrival) = first_arrival(sc, r, plan, times);
        // The tail decides most bids; a robot moving along its plan on schedule changes only its
        // Start (and the place of what it carries).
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
            && plan.load == *loads
            && close(&[plan.lateness], &[c.lateness]);
        let same = tail_same && !plan.start_dirty && plan.times == *times && plan.cost == c.cost;
        if same {
            continue;
        }
        if !tail_same {
            plan.tail_version = sched.next_version;
        }
        if plan.dirty {
            plan.route_version = sched.next_version;
        }
        plan.first_arrival = first_arrival;
        plan.late_run = late_run(sc, r, &plan.actions, times);
        std::mem::swap(&mut plan.times, times);
        std::mem::swap(&mut plan.latest, latest);
        std::mem::swap(&mut plan.load, loads);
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

/// A plan's values as the last solve computed them, to compare with the stored ones.
#[derive(Default)]
struct Computed {
    times: Vec<Time>,
    latest: Vec<Time>,
    /// Load aboard after each action.
    loads: Vec<u32>,
}

impl Computed {
    /// The values of `plan`, sequence `k` of the last solve of `stn`.
    fn fill(&mut self, sc: &Scenario, stn: &Stn, k: usize, plan: &Plan) {
        self.times.clear();
        self.latest.clear();
        self.loads.clear();
        let mut load: i64 = 0;
        for (i, a) in plan.actions.iter().enumerate() {
            self.times.push(stn.time(k, i));
            self.latest.push(stn.latest(k, i));
            if let Some(m) = a.item {
                load += a.kind.load_sign() as i64 * sc.items[m].size as i64;
            }
            self.loads.push(load.max(0) as u32);
        }
    }
}

/// Where robot `r`'s tail starts — the first action after its Start and the items already
/// aboard, whose Retrieves sit at Start — and what that action can learn of the Start: its
/// arrival there at `times`, unless it waits for its own window anyway. Everything from that
/// position on is the tail.
fn first_arrival(sc: &Scenario, r: RobotIdx, plan: &Plan, times: &[Time]) -> (usize, Time) {
    let fp = plan
        .actions
        .iter()
        .take_while(|a| a.kind == ActionKind::Start || a.carried)
        .count();
    let first_arrival = match (plan.actions.get(fp - 1), plan.actions.get(fp)) {
        (Some(a), Some(b)) => {
            let arrives = arrival(sc.metric(r), sc.robots[r].speed, times[fp - 1].0, a, b);
            let (lo, _) = bounds(sc, r, b, plan.start_time);
            Time(arrives.max(lo.0))
        }
        _ => Time::ZERO,
    };
    (fp, first_arrival)
}

/// Whether two runs of times are the same up to rounding noise: robots report positions a hop
/// at a time, so the same schedule can come back a few ulps off, and such noise is not a change
/// of plan. (An infinite bound is close only to itself: a latest time that became finite is a
/// change, though its difference is below any relative tolerance.)
fn close(a: &[Time], b: &[Time]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x == y
                || (x.0.is_finite()
                    && y.0.is_finite()
                    && (x.0 - y.0).abs() <= tol::TIGHT * x.0.abs().max(1.0))
        })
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
        let own = arrival(sc.metric(r), sc.robots[r].speed, times[i - 1].0, a, b);
        run[i] = if times[i].0 <= own {
            u32::from(lateness(sc, b, times[i]).0 > 0.0) + next
        } else {
            0
        };
        next = run[i];
    }
    run
}
