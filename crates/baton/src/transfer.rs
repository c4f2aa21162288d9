//! `insert_transfer(m, r, s)` (Section IV-B): split robot r's transport of item m with robot s.
//!
//! For every pair of consecutive actions `(a, b)` of r while it holds m and `(c, d)` of s, a
//! transfer point is chosen ([`crate::points`]) and two variants are tried:
//! - **s delivers**: r hands m to s at the point (TransferSend after `a`), r's release of m (its
//!   Deliver, or its TransferSend to a third robot) moves to s, at s's best position after the
//!   TransferReceive;
//! - **s retrieves**: r's acquisition of m (its Retrieve, or TransferReceive from a third robot)
//!   moves to s, at s's best position before s's TransferSend, and r receives m at the point.
//!
//! Each candidate is priced by the change in total cost over every robot linked to r or s, with
//! times from the temporal network, which also rejects deadlocks (robots waiting on each other in
//! a cycle) and missed hard bounds. Capacity is checked on both plans.
//!
//! **Budget r_B**: s is skipped when both ends of m's portion of r's route are further than s's
//! budget from s's planned path (the union of the shortest paths of its legs; the budget is the
//! joining robot's, since it bounds how far s leaves its route). A lower bound on each
//! candidate's cost (distance change + transfer cost − all lateness it could possibly remove)
//! skips candidates that cannot beat the best so far before the network is solved.
//!
//! Joint bids ([`best_joint`]) use the "s delivers" variant on a plan with the new item virtually
//! inserted, so an item no single robot can serve in time can still be accepted.

use crate::delta::{wait_at, Floors};
use crate::insert::{fixed_prefix, item_actions};
use crate::map::{Metric, NodeId};
use crate::model::{ItemIdx, RobotIdx, Scenario, WindowKind};
use crate::moves::{capacity_ok, custody, seq_dist, Evaluator, Move, MoveKind, NEW_LINK};
use crate::points::candidates;
use crate::schedule::{lateness, Action, ActionKind, Schedule};
use crate::units::{Cost, Dist};

/// Which of a transfer bid's candidates to search. A candidate is a *head* candidate when it
/// reads a robot's Start: the hand-over or the moved action sits on s's first leg, or r drops
/// the action right after its Start. Every other (*tail*) candidate is priced from the actions
/// and times after Start alone (and the time the robot reaches its second action), so its best
/// can be cached under the plans' tail versions while robots move on schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// Every candidate.
    All,
    /// Only candidates that read a Start.
    Head,
    /// Only candidates that do not.
    Tail,
}

impl Part {
    /// Whether the candidates are split into head and tail classes, and which are wanted.
    fn classes(self) -> (bool, [bool; 2]) {
        match self {
            Part::All => (false, [true, false]),
            Part::Head => (true, [true, false]),
            Part::Tail => (true, [false, true]),
        }
    }
}

/// Reusable buffers for transfer evaluation.
#[derive(Clone, Debug, Default)]
pub struct TransferScratch {
    r_seq: Vec<Action>,
    s_seq: Vec<Action>,
    best_r: [Vec<Action>; 2],
    best_s: [Vec<Action>; 2],
    pts: Vec<NodeId>,
    base: Vec<Action>,
    exhaustive: bool,
    /// The joining robot's runs through ties (see [`TiedRuns`]).
    runs: TiedRuns,
}

/// For each action `i` of the joining robot s, found when first asked for: how many late soft
/// deliveries a delay of that action's time pushes back one for one. Itself if late, then, as
/// far as each next action starts right when the one before it lets it (no wait), along the
/// robot's plan and across each hand-over to the partner's next action, the longest such run;
/// the plan of `avoid` (the robot giving the item up, whose dropped action changes its ties)
/// is never entered. A hand-over at a station (an edge, not a tie) is not followed.
///
/// In a candidate, every edge these runs follow is still there (the actions a candidate adds
/// to s keep the old edges' bounds by the triangle inequality, and nothing else of the robots
/// reached changes), and each action on a run starts right at its predecessor's time plus
/// the step between them: so when the candidate's time of action `i` is later than the
/// stored one by δ, so is every action on the run, whatever their stored times become.
#[derive(Clone, Debug, Default)]
struct TiedRuns {
    s: RobotIdx,
    avoid: RobotIdx,
    /// Per robot, the offset of its plan's actions in `memo` (empty until first needed).
    off: Vec<usize>,
    /// Runs found, by action; entries of other epochs are stale.
    memo: Vec<(u32, u32)>,
    epoch: u32,
    /// The robots whose plans the runs found so far read: the bid depends on them.
    read: Vec<RobotIdx>,
}

impl TiedRuns {
    /// Records the plans the runs found so far read as the current bid's dependencies: their
    /// stored times decided which candidates were priced.
    fn note_reads(&self, ev: &mut Evaluator) {
        for &x in &self.read {
            ev.note_read(x);
        }
    }

    /// Starts on the runs of robot `s`'s actions, never entering `avoid`'s plan.
    fn begin(&mut self, s: RobotIdx, avoid: RobotIdx) {
        self.s = s;
        self.avoid = avoid;
        self.off.clear();
        self.read.clear();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.memo.clear();
            self.epoch = 1;
        }
    }

    /// What a delay of s's action `i` by `delay` (when positive) costs at least, at `per_unit`
    /// per unit of time for each late delivery on its run.
    fn penalty(
        &mut self,
        sc: &Scenario,
        sched: &Schedule,
        i: usize,
        per_unit: f64,
        delay: f64,
    ) -> f64 {
        if delay > 0.0 {
            per_unit * delay * self.at(sc, sched, i)
        } else {
            0.0
        }
    }

    /// The run from action `i` of s.
    fn at(&mut self, sc: &Scenario, sched: &Schedule, i: usize) -> f64 {
        let ps = &sched.plans[self.s];
        if !ps.linked {
            // No hand-over: the action, then its plan's own run from the next one
            // (`Plan::late_run` counts from an action that does not wait).
            let own = u32::from(lateness(sc, &ps.actions[i], ps.times[i]).0 > 0.0);
            let next = ps.late_run.get(i + 1).copied().unwrap_or(0);
            return f64::from(own + next);
        }
        if self.off.is_empty() {
            let mut n = 0;
            for p in &sched.plans {
                self.off.push(n);
                n += p.actions.len();
            }
            if self.memo.len() < n {
                self.memo.resize(n, (0, 0));
            }
        }
        f64::from(self.run(sc, sched, self.s, i))
    }

    fn run(&mut self, sc: &Scenario, sched: &Schedule, x: RobotIdx, i: usize) -> u32 {
        if x == self.avoid {
            return 0;
        }
        let g = self.off[x] + i;
        if self.memo[g].0 == self.epoch {
            return self.memo[g].1;
        }
        if !self.read.contains(&x) {
            self.read.push(x);
        }
        let map = Metric::of(&*sc.map);
        let plan = &sched.plans[x];
        let a = &plan.actions[i];
        // Whether the action after `j` on robot `y` starts right when `j` lets it.
        let tight = |y: RobotIdx, j: usize| {
            let p = &sched.plans[y];
            p.actions.get(j + 1).is_some_and(|b| {
                let at = p.times[j].0
                    + p.actions[j].dur.0
                    + map.leg(p.actions[j].loc, b.loc).0 / sc.robots[y].speed;
                p.times[j + 1].0 <= at + 1e-9 * at.abs().max(1.0)
            })
        };
        self.memo[g] = (self.epoch, 0); // (the plans have no cycles; a guard all the same)
        let mut best = 0;
        if tight(x, i) {
            best = self.run(sc, sched, x, i + 1);
        }
        if a.kind.is_transfer() && !sc.is_station(a.loc) {
            if let Some((p, j)) = mate_of(sched, a) {
                if p != self.avoid && tight(p, j) {
                    best = best.max(self.run(sc, sched, p, j + 1));
                }
            }
        }
        let v = u32::from(lateness(sc, a, plan.times[i]).0 > 0.0) + best;
        self.memo[g] = (self.epoch, v);
        v
    }
}

impl TransferScratch {
    /// With `on`, searches with this scratch price every candidate: no lower bound skips one
    /// (capacity, windows, the budget r_B and the candidate classes still apply). The best
    /// bids must be the same either way; tests compare the two.
    pub fn set_exhaustive(&mut self, on: bool) {
        self.exhaustive = on;
    }
}

/// Position of the first hand-over in `actions` (their length if none).
fn first_tie(actions: &[Action]) -> usize {
    actions
        .iter()
        .position(|a| a.kind.is_transfer())
        .unwrap_or(actions.len())
}

/// Least distance from `x` to robot `s`'s planned path.
pub fn dist_to_plan(sc: &Scenario, seq: &[Action], x: NodeId) -> Dist {
    let map = &*sc.map;
    let mut best = Dist::INFINITY;
    let mut any = false;
    for w in seq.windows(2) {
        if let (Some(a), Some(b)) = (w[0].loc, w[1].loc) {
            best = best.min(map.dist_to_leg(x, a, b));
            any = true;
        }
    }
    if !any {
        if let Some(a) = seq.iter().find_map(|a| a.loc) {
            best = map.dist(a, x).min(map.dist(x, a));
        }
    }
    best
}

fn transfer_pair(
    sc: &Scenario,
    m: ItemIdx,
    from: RobotIdx,
    to: RobotIdx,
    x: NodeId,
) -> (Action, Action) {
    let dur = sc.params.transfer_duration;
    let send = Action {
        id: 0,
        kind: ActionKind::TransferSend,
        item: Some(m),
        partner: Some(to),
        link: NEW_LINK,
        loc: Some(x),
        dur,
        carried: false,
    };
    let recv = Action {
        kind: ActionKind::TransferReceive,
        partner: Some(from),
        ..send
    };
    (send, recv)
}

struct Search<'a> {
    sc: &'a Scenario,
    /// The map's distances (looked up once: the grid case is read through the trait object).
    map: Metric<'a>,
    /// Price every candidate (see [`TransferScratch::set_exhaustive`]).
    exhaustive: bool,
    /// s's first hand-over (its length if none). Up to it, s's stored times are its own:
    /// nothing ties them to the plans a candidate changes, so they hold in the candidate.
    /// From it on, a tie can make them earlier (the changed robots' later actions gain) or,
    /// at a station, later; bounds then do without them.
    s_tie: usize,
    sched: &'a Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    /// Current distance of r's and s's plans.
    base_dist: f64,
    /// Cost terms every candidate adds regardless of its shape.
    fixed: f64,
    /// Lateness (priced) the candidates could remove at most, whatever their shape.
    removable: f64,
    /// Tighter bounds when r delivers m itself.
    chain: Option<Chain>,
    /// A joint bid: r's plan gains the Retrieve too, so r's capacity must be checked.
    joint: bool,
    /// Head and tail candidates are searched as two classes (0 = head, 1 = tail), each with its
    /// own best; otherwise every candidate is in class 0.
    split: bool,
    /// The classes searched.
    want: [bool; 2],
    /// Per variant (0: s delivers, 1: s retrieves) and class: whether the whole-bid bound lets
    /// any such candidate lower the cost.
    ok: [[bool; 2]; 2],
    /// Best cost per class so far.
    best: [f64; 2],
    /// Per variant, the holder's floors (see [`Holder`]).
    floors: [Option<&'a Floors>; 2],
}

impl Search<'_> {
    /// The class of a candidate of variant `v` that reads a Start (`head`) or not, if that
    /// class is searched and its bound allows.
    #[inline]
    fn class(&self, head: bool, v: usize) -> Option<usize> {
        let c = usize::from(self.split && !head);
        (self.want[c] && self.ok[v][c]).then_some(c)
    }

    /// Priced lateness per unit of extra distance s drives, for each late delivery it delays
    /// (shaded a little so rounding never prunes a candidate that could win).
    #[inline]
    fn late_per_dist(&self) -> f64 {
        self.sc.params.k_late / self.sc.robots[self.s].speed * (1.0 - 1e-9)
    }

    /// The most any action's time can get earlier in a candidate of variant `v` (0: s
    /// delivers, 1: s retrieves) than it is now (see `Chain::tau_a`); ∞ without the chain
    /// bounds (a joint bid's r plan is not the stored one).
    #[inline]
    fn tau(&self, v: usize) -> f64 {
        match (&self.chain, self.joint) {
            (Some(ch), false) => [ch.tau_a, ch.tau_b][v],
            _ => f64::INFINITY,
        }
    }

    /// The bound a candidate of variant `v` in any searched class must beat.
    #[inline]
    fn loosest(&self, v: usize) -> f64 {
        (0..2)
            .filter(|&c| self.want[c] && self.ok[v][c])
            .map(|c| self.best[c])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The most priced lateness m itself can lose if its delivery can be no earlier than `t_del`;
    /// `None` when that misses m's hard deadline.
    fn m_gain(&self, chain: &Chain, t_del: f64) -> Option<f64> {
        if !chain.direct {
            return Some(0.0);
        }
        let sc = self.sc;
        let it = &sc.items[self.m];
        if sc.window_kind(self.m) == WindowKind::Hard
            && t_del > it.latest.0 + 1e-9 * it.latest.0.abs().max(1.0)
        {
            return None;
        }
        let new = (t_del - it.latest.0).max(0.0) * sc.params.k_late;
        Some((chain.old_m - new).max(0.0))
    }

    /// For "s delivers", when m's delivery can be no earlier than `t_del` (see where it is
    /// computed): the most lateness any such candidate can remove (`None`: none can meet m's
    /// hard deadline).
    fn removable_delivering(&self, t_del: f64) -> Option<f64> {
        let Some(chain) = &self.chain else {
            return Some(self.removable);
        };
        Some(chain.others_a + self.m_gain(chain, t_del)?)
    }

    /// For "s retrieves" with the hand-over at `x`: as [`Search::removable_delivering`]. r can
    /// receive m there no earlier than `t0` (s cannot pick m up before its window opens, nor can
    /// r reach `x` before its stored time at the action before the Retrieve allows), and
    /// deliver it no earlier than `t_del`.
    /// With the hand-over in place of the acquisition (`k == p`), r's next action is no earlier
    /// than r receiving m there allows, which bounds what everything after it can gain.
    fn removable_retrieving(
        &self,
        p: usize,
        k: usize,
        x: NodeId,
        t0: f64,
        t_del: f64,
    ) -> Option<f64> {
        let Some(chain) = &self.chain else {
            return Some(self.removable);
        };
        if !chain.others_b.is_finite() {
            return Some(self.removable);
        }
        let sc = self.sc;
        let pr = &self.sched.plans[self.r];
        let rs = &pr.actions;
        let mut others = chain.others_b;
        if k == p && chain.n_b != u32::MAX {
            // r's next action is no earlier than r receiving m there allows.
            let next = t0
                + sc.params.transfer_duration.0
                + self.map.leg(Some(x), rs[p + 1].loc).0 / sc.robots[self.r].speed;
            let tau = (pr.times[p + 1].0 - next).max(0.0);
            others = others.min(sc.params.k_late * f64::from(chain.n_b) * tau);
        }
        let m_most = (chain.old_m - chain.m_floor_b).max(0.0);
        Some(others + self.m_gain(chain, t_del)?.min(m_most))
    }

    /// Prices the candidate in `ws.r_seq` / `ws.s_seq` (capacity already checked) of variant
    /// `v` and keeps it if best of its class `c`; `fixed` is its distance, transfer and
    /// fixed-cost terms (priced).
    fn consider(
        &mut self,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        v: usize,
        c: usize,
        fixed: f64,
    ) {
        if self.joint && !capacity_ok(self.sc, self.r, &ws.r_seq) {
            return;
        }
        let changed = [(self.r, ws.r_seq.as_slice()), (self.s, ws.s_seq.as_slice())];
        let cutoff = if self.exhaustive {
            f64::INFINITY
        } else {
            self.best[c]
        };
        if let Some(f) = self.floors[v] {
            if ev.exceeds_from_floors(self.sc, self.sched, &changed, f, fixed, cutoff) {
                return;
            }
        }
        if let Some(delta) = ev.delta_below(self.sc, self.sched, &changed, cutoff) {
            if delta.0 < self.best[c] {
                self.best[c] = delta.0;
                ws.best_r[c].clone_from(&ws.r_seq);
                ws.best_s[c].clone_from(&ws.s_seq);
            }
        }
    }

    /// "s delivers": r (plan `rs`, holding m from `p` to `q`) sends m to s, who takes over r's
    /// release of m. Distances and s's capacity are updated in O(1) per candidate; only
    /// candidates whose lower bound can beat the best are built and priced.
    fn s_delivers(
        &mut self,
        rs: &[Action],
        p: usize,
        q: usize,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let sc = self.sc;
        let map = self.map;
        let ps = &self.sched.plans[self.s];
        let ss = &ps.actions;
        let rel = rs[q];
        let dc = sc.params.distance_cost;
        let (cap, size) = (sc.robots[self.s].capacity, sc.items[self.m].size);
        let d = |a: Option<NodeId>, b: Option<NodeId>| map.leg(a, b).0;
        // A joint bid's r plan is not the stored one.
        let dist_r = if self.joint {
            seq_dist(sc, rs).0
        } else {
            self.sched.plans[self.r].dist.0
        };
        let dist_s = ps.dist.0;
        let base = self.base_dist;
        let (fr, fs) = (fixed_prefix(rs), fixed_prefix(ss));
        // Lateness s's delays add to its late deliveries (see `Plan::late_run`), per unit of
        // time (`kt`) and of detour (`kv`).
        let kv = self.late_per_dist();
        let kt = kv * sc.robots[self.s].speed;
        let vs = sc.robots[self.s].speed;
        let vr = sc.robots[self.r].speed;
        let run = |i: usize| ps.late_run.get(i).map_or(0.0, |&n| f64::from(n));
        // With r's own plan (not a joint bid's), r reaches the hand-over no earlier than from
        // its stored time at k, and s waits for it there.
        let stored = self.chain.is_some() && !self.joint;
        let pr = &self.sched.plans[self.r];
        let earliest = sc.items[self.m].earliest.0;
        let run_r = |i: usize| pr.late_run.get(i).map_or(0.0, |&n| f64::from(n));
        let wait_q = if stored {
            wait_at(sc, self.sched, self.r, q)
        } else {
            0.0
        };
        // r's release a hand-over to a third robot t: s takes it over, and t's half can start
        // no earlier than s gets there.
        let relay = if stored && rel.kind == ActionKind::TransferSend {
            mate_of(self.sched, &rel).map(|(t, j)| {
                let pt = &self.sched.plans[t];
                let run_t = pt.late_run.get(j + 1).map_or(0.0, |&n| f64::from(n));
                (pt.times[j].0, run_t)
            })
        } else {
            None
        };
        // r delivers m itself: s's release of m is its delivery.
        let m_direct = stored && self.chain.is_some_and(|ch| ch.direct);
        let m_hard = sc.window_kind(self.m) == WindowKind::Hard;
        let latest_m = sc.items[self.m].latest.0;
        let k_late = sc.params.k_late;
        let old_m = self.chain.map_or(0.0, |ch| ch.old_m);
        for k in p..q {
            let next = if k + 1 == q { &rs[q + 1] } else { &rs[k + 1] };
            // No wait among r's actions between the hand-over and its release: a delay at the
            // hand-over reaches the release's place in full.
            let smooth = stored && (k + 1..q).all(|j| wait_at(sc, self.sched, self.r, j) <= 0.0);
            for l in fs..ss.len() - 1 {
                // Reads a Start: a hand-over on r's or s's first leg out of its Start.
                let Some(c) = self.class(k <= fr || l <= fs || q - 1 <= fr, 0) else {
                    continue;
                };
                if ps.load[l] + size > cap {
                    continue;
                }
                candidates(
                    sc,
                    rs[k].loc,
                    next.loc,
                    ss[l].loc,
                    ss[l + 1].loc,
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let x = Some(ws.pts[pi]);
                    // r: the send joins leg (k, next) and the release leaves.
                    let dr = if k + 1 == q {
                        dist_r - d(rs[k].loc, rel.loc) - d(rel.loc, rs[q + 1].loc)
                            + d(rs[k].loc, x)
                            + d(x, rs[q + 1].loc)
                    } else {
                        dist_r - d(rs[k].loc, rs[k + 1].loc) + d(rs[k].loc, x) + d(x, rs[k + 1].loc)
                            - d(rs[q - 1].loc, rel.loc)
                            - d(rel.loc, rs[q + 1].loc)
                            + d(rs[q - 1].loc, rs[q + 1].loc)
                    };
                    let ds_recv = dist_s - d(ss[l].loc, ss[l + 1].loc) + d(ss[l].loc, x);
                    // Whatever the release position, s drives at least ds_recv + d(x, next),
                    // and its actions from l + 1 on are that much later.
                    let detour_x = (ds_recv + d(x, ss[l + 1].loc) - dist_s).max(0.0);
                    // s's stored times hold in the candidate up to l (see `Search::s_tie`):
                    // only then do its arrival bound the hand-over and its detours and waits
                    // price its late deliveries.
                    let s_known = l < self.s_tie;
                    // With a relay, `ahead` is how much earlier than now t's half can be: s
                    // hands m on no earlier than `t_rel`.
                    let (wait, wait_r, pen_t, ahead, t_meet) = if stored {
                        let t_r = pr.times[k].0 + rs[k].dur.0 + d(rs[k].loc, x) / vr;
                        let t_s = ps.times[l].0 + ss[l].dur.0 + d(ss[l].loc, x) / vs;
                        // Past s's first tie, s reaches x no earlier than from its last
                        // action before the tie.
                        // Nor, whatever its ties, than from its stored time at l less the most
                        // any action can get earlier (`Chain::tau_a`).
                        let t_s_lo = if s_known {
                            t_s
                        } else {
                            let j = self.s_tie - 1;
                            (ps.times[j].0 + ss[j].dur.0 + d(ss[j].loc, x) / vs)
                                .max(t_s - self.tau(0))
                        };
                        let (pen_t, ahead) = relay.map_or((0.0, 0.0), |(t_tie, run_t)| {
                            let t_rel = t_r.max(t_s_lo).max(earliest)
                                + sc.params.transfer_duration.0
                                + d(x, rel.loc) / vs;
                            (
                                kt * (t_rel - t_tie).max(0.0) * run_t,
                                (t_tie - t_rel).max(0.0),
                            )
                        });
                        // At a station r may leave the item and go on: it never waits for s.
                        let wait_r = if sc.is_station(x) {
                            0.0
                        } else {
                            (t_s_lo.max(earliest) - t_r).max(0.0)
                        };
                        (
                            (t_r.max(earliest) - t_s).max(0.0),
                            wait_r,
                            pen_t,
                            ahead,
                            t_r.max(t_s_lo).max(earliest),
                        )
                    } else {
                        (0.0, 0.0, 0.0, 0.0, f64::NEG_INFINITY)
                    };
                    // m's delivery by s straight from the hand-over, and its priced lateness
                    // there: the least m's lateness can be whatever s's release position.
                    let t_del_x = t_meet + sc.params.transfer_duration.0 + d(x, rel.loc) / vs;
                    let m_lb_x = (t_del_x - latest_m).max(0.0) * k_late;
                    let removable = match self.removable_delivering(t_del_x) {
                        Some(r) => r,
                        None if self.exhaustive => f64::INFINITY,
                        None => continue,
                    };
                    // `removable` counts m's most gain; its lateness can grow instead.
                    let m_pen_x = if m_direct && !m_hard {
                        ((m_lb_x - old_m) * (1.0 - 1e-9)).max(0.0)
                    } else {
                        0.0
                    };
                    // s leaves the hand-over no earlier than `t_meet` allows, whatever its
                    // stored times: its next action is no earlier than `t_next_s`, which pushes
                    // back its late deliveries from there one for one.
                    let t_next_s =
                        t_meet + sc.params.transfer_duration.0 + d(x, ss[l + 1].loc) / vs;
                    let pen_next =
                        runs.penalty(sc, self.sched, l + 1, kt, t_next_s - ps.times[l + 1].0);
                    let pen_x = if s_known {
                        (kt * wait + kv * detour_x) * run(l + 1)
                    } else {
                        0.0
                    }
                    .max(pen_next);
                    // r's side, when r delivers m itself and nothing waits in between: r
                    // reaches the action after its Deliver later by `net` (earlier when
                    // negative), which bounds what its downstream can gain, and a delay adds
                    // lateness to its late deliveries there.
                    // With a relay (r's release a hand-over to t, which s takes over), gains
                    // have two sources: r after its release (at most −net) and t's half (at
                    // most `ahead`), and whatever lies downstream of either gains at most the
                    // larger.
                    // Two bounds on r's and t's side, the tighter one counts: t's half can get
                    // no earlier and pushes back t's late deliveries (`pen_t`), or (with no
                    // wait between) r's gain after the release is bounded by `net`.
                    let by_t = (removable, pen_t);
                    let (removable, pen_r) = match self.chain {
                        Some(ch)
                            if smooth
                                && ch.others_a.is_finite()
                                && (ch.direct || relay.is_some()) =>
                        {
                            let net = wait_r + (dr - dist_r) / vr + sc.params.transfer_duration.0
                                - rel.dur.0
                                - wait_q;
                            let (late, gain) = if ch.direct {
                                (ch.n_a, (-net).max(0.0))
                            } else {
                                (ch.n_a.saturating_add(ch.n_t), (-net).max(ahead))
                            };
                            let others = ch.others_a.min(sc.params.k_late * f64::from(late) * gain);
                            let by_r = (
                                removable - ch.others_a + others,
                                kt * net.max(0.0) * run_r(q + 1),
                            );
                            if by_r.1 - by_r.0 >= by_t.1 - by_t.0 {
                                by_r
                            } else {
                                by_t
                            }
                        }
                        _ => by_t,
                    };
                    if dc * (dr + ds_recv + d(x, ss[l + 1].loc) - base) + self.fixed - removable
                        + pen_x
                        + pen_r
                        + m_pen_x
                        >= self.best[c]
                        && !self.exhaustive
                    {
                        continue;
                    }
                    let (send, recv) = transfer_pair(sc, self.m, self.r, self.s, ws.pts[pi]);
                    let mut r_built = false;
                    // s's own drive and work from action l + 1 to l2 (none for l2 = l + 1).
                    let mut own_s = 0.0;
                    for l2 in l..ss.len() - 1 {
                        if l2 > l && ps.load[l2] + size > cap {
                            break; // carrying m through action l2 overloads s, and so on after
                        }
                        if l2 > l + 1 {
                            own_s += ss[l2 - 1].dur.0 + d(ss[l2 - 1].loc, ss[l2].loc) / vs;
                        }
                        // s reaches the release no earlier than from the hand-over through its
                        // actions in between, nor (before its first tie) than from its stored
                        // time at l2; what follows the release is pushed back from there.
                        let t_del = if l2 == l {
                            t_del_x
                        } else {
                            let own = t_next_s + own_s + ss[l2].dur.0 + d(ss[l2].loc, rel.loc) / vs;
                            let from_l2 =
                                ps.times[l2].0 + ss[l2].dur.0 + d(ss[l2].loc, rel.loc) / vs;
                            if l2 < self.s_tie {
                                own.max(from_l2)
                            } else {
                                own.max(from_l2 - self.tau(0))
                            }
                        };
                        let t_after = t_del + rel.dur.0 + d(rel.loc, ss[l2 + 1].loc) / vs;
                        let pen_after =
                            runs.penalty(sc, self.sched, l2 + 1, kt, t_after - ps.times[l2 + 1].0);
                        let ds = if l2 == l {
                            ds_recv + d(x, rel.loc) + d(rel.loc, ss[l + 1].loc)
                        } else {
                            ds_recv + d(x, ss[l + 1].loc) - d(ss[l2].loc, ss[l2 + 1].loc)
                                + d(ss[l2].loc, rel.loc)
                                + d(rel.loc, ss[l2 + 1].loc)
                        };
                        // The release's detour delays s's actions after it.
                        let pen = if l2 == l {
                            (kt * wait + kv * (ds - dist_s).max(0.0)) * run(l + 1)
                        } else {
                            let detour_rel = (ds - dist_s - detour_x).max(0.0);
                            (kv * detour_rel * run(l2 + 1)).max(
                                (kt * wait + kv * detour_x) * (run(l + 1) - run(l2 + 1)).max(0.0)
                                    + kv * detour_rel * run(l2 + 1),
                            )
                        }
                        .max(pen_x);
                        // A tie of s up to the release could let what follows it gain.
                        let pen = if l2 < self.s_tie { pen } else { pen_x }.max(pen_after);
                        // When r delivered m itself, m's lateness can grow as well as shrink:
                        // s delivers it no earlier than `t_del`. `removable` counted m's most
                        // gain at the hand-over; this adds what that leaves out.
                        let m_pen = if m_direct && l2 > l {
                            if m_hard && t_del > latest_m + 1e-9 * latest_m.abs().max(1.0) {
                                if !self.exhaustive {
                                    continue;
                                }
                                0.0
                            } else if m_hard {
                                0.0
                            } else {
                                let lb = (t_del.max(t_del_x) - latest_m).max(0.0) * k_late;
                                ((lb - old_m.min(m_lb_x)) * (1.0 - 1e-9)).max(0.0)
                            }
                        } else {
                            m_pen_x
                        };
                        let pen = pen + m_pen;
                        if dc * (dr + ds - base) + self.fixed - removable + pen + pen_r
                            >= self.best[c]
                            && !self.exhaustive
                        {
                            continue;
                        }
                        if !r_built {
                            ws.r_seq.clear();
                            ws.r_seq.extend_from_slice(&rs[..=k]);
                            ws.r_seq.push(send);
                            ws.r_seq.extend(
                                rs[k + 1..]
                                    .iter()
                                    .enumerate()
                                    .filter(|(i, _)| k + 1 + i != q)
                                    .map(|(_, a)| *a),
                            );
                            r_built = true;
                        }
                        ws.s_seq.clear();
                        ws.s_seq.extend_from_slice(&ss[..=l]);
                        ws.s_seq.push(recv);
                        ws.s_seq.extend_from_slice(&ss[l + 1..=l2]);
                        ws.s_seq.push(rel);
                        ws.s_seq.extend_from_slice(&ss[l2 + 1..]);
                        self.consider(ev, ws, 0, c, dc * (dr + ds - base) + self.fixed);
                    }
                }
            }
        }
    }

    /// "s retrieves": s takes over r's acquisition of m at `p` and sends m to r, who receives it
    /// after its action `k` (in place of the acquisition when `k == p`).
    fn s_retrieves(
        &mut self,
        p: usize,
        q: usize,
        ev: &mut Evaluator,
        ws: &mut TransferScratch,
        runs: &mut TiedRuns,
    ) {
        let sc = self.sc;
        let map = self.map;
        let pr = &self.sched.plans[self.r];
        let rs = &pr.actions;
        let ps = &self.sched.plans[self.s];
        let ss = &ps.actions;
        let acq = rs[p];
        let fr = fixed_prefix(rs);
        // r's acquisition right after its Start: every candidate reads it.
        let r_head = p - 1 <= fr;
        let (any_head, any_tail) = (
            self.class(true, 1).is_some(),
            self.class(false, 1).is_some(),
        );
        if acq.carried || (r_head && !any_head) || !(any_head || any_tail) {
            return;
        }
        // Only head candidates wanted and r's acquisition later: s must pick m up straight from
        // its Start, so only positions s can carry m through from its Start are worth a look.
        let first_only = !r_head && !any_tail;
        let dc = sc.params.distance_cost;
        let (cap, size) = (sc.robots[self.s].capacity, sc.items[self.m].size);
        let d = |a: Option<NodeId>, b: Option<NodeId>| map.leg(a, b).0;
        let (dist_r, dist_s, base) = (pr.dist.0, ps.dist.0, self.base_dist);
        let sfix = fixed_prefix(ss);
        let kv = self.late_per_dist();
        let (vs, vr) = (sc.robots[self.s].speed, sc.robots[self.r].speed);
        let kt = kv * vs;
        let earliest = sc.items[self.m].earliest.0;
        let run = |i: usize| ps.late_run.get(i).map_or(0.0, |&n| f64::from(n));
        let run_r = |i: usize| pr.late_run.get(i).map_or(0.0, |&n| f64::from(n));
        let m_hard = sc.window_kind(self.m) == WindowKind::Hard;
        let (latest_m, k_late) = (sc.items[self.m].latest.0, sc.params.k_late);
        // r without its acquisition.
        let dr_drop = dist_r - d(rs[p - 1].loc, acq.loc) - d(acq.loc, rs[p + 1].loc)
            + d(rs[p - 1].loc, rs[p + 1].loc);
        for k in p..q {
            let prev = if k == p { &rs[p - 1] } else { &rs[k] };
            // r's own drive and work from action k + 1 to its release.
            let own_r: f64 = (k + 1..q)
                .map(|j| rs[j].dur.0 + d(rs[j].loc, rs[j + 1].loc) / vr)
                .sum();
            for l in sfix..ss.len() - 1 {
                if ps.load[l] + size > cap {
                    if first_only {
                        break;
                    }
                    continue;
                }
                candidates(
                    sc,
                    prev.loc,
                    rs[k + 1].loc,
                    ss[l].loc,
                    ss[l + 1].loc,
                    &mut ws.pts,
                );
                for pi in 0..ws.pts.len() {
                    let x = Some(ws.pts[pi]);
                    // s brings m to x no earlier than from m's pickup at its window's opening,
                    // and r gets there no earlier than straight from its action before the
                    // acquisition: r receives m no earlier than `t0`, and (when it delivers
                    // m itself) delivers it no earlier than `t_del0`.
                    let t_m = earliest + acq.dur.0 + d(acq.loc, x) / vs;
                    let t_r0 = pr.times[p - 1].0 + rs[p - 1].dur.0 + d(rs[p - 1].loc, x) / vr;
                    let t0 = t_m.max(t_r0);
                    let t_del0 = t0 + sc.params.transfer_duration.0 + d(x, rs[q].loc) / vr;
                    let removable = match self.removable_retrieving(p, k, ws.pts[pi], t0, t_del0) {
                        Some(r) => r,
                        None if self.exhaustive => f64::INFINITY,
                        None => continue,
                    };
                    let dr =
                        dr_drop - d(prev.loc, rs[k + 1].loc) + d(prev.loc, x) + d(x, rs[k + 1].loc);
                    let ds_send = dist_s - d(ss[l].loc, ss[l + 1].loc)
                        + d(ss[l].loc, x)
                        + d(x, ss[l + 1].loc);
                    // s's actions after the send are at least its detour later, and s waits
                    // there for r, who gets there no earlier than from its stored time.
                    let detour_send = (ds_send - dist_s).max(0.0);
                    // r reaches x no sooner than straight from its action before the
                    // acquisition, nor (after it) than from its action k, which can be earlier
                    // than now by at most what dropping the acquisition saves anything.
                    let mut t_r = t_r0;
                    if k > p {
                        // (Not only what r saves: dropping a relay's half lets its partner go
                        // sooner, and r's later hand-overs with it too; `Chain::tau_b`.)
                        let save = self.tau(1);
                        t_r = t_r.max(pr.times[k].0 - save + rs[k].dur.0 + d(rs[k].loc, x) / vr);
                    }
                    let t_s = ps.times[l].0 + ss[l].dur.0 + d(ss[l].loc, x) / vs;
                    // At a station s leaves the item for r and goes on.
                    let wait_send = if sc.is_station(x) {
                        0.0
                    } else {
                        (t_r - t_s).max(0.0)
                    };
                    // As in "s delivers": s's waits and detours price its late deliveries only
                    // while its stored times hold up to the send (and so up to the
                    // acquisition, which comes before it).
                    let s_pens = l < self.s_tie;
                    let pen_send = if s_pens {
                        (kt * wait_send + kv * detour_send) * run(l + 1)
                    } else {
                        0.0
                    };
                    // r receives m no earlier than s can bring it (`at_x`), so r's next action
                    // may be later than now: that pushes back r's late deliveries from it one
                    // for one. When r delivers m itself, m's lateness can grow too, where
                    // `removable` counted its most gain (from the time s can bring m alone); a
                    // late m is among the deliveries pushed back, so then only the larger counts.
                    let r_stored = self.chain.is_some() && !self.joint;
                    let chain = self.chain;
                    // m's priced lateness at `t_del0`: what `removable` let it fall to.
                    // (No lower than m's floor either, which `removable` also applies.)
                    let lb_gain = ((t_del0 - latest_m).max(0.0) * k_late)
                        .max(self.chain.map_or(0.0, |ch| ch.m_floor_b));
                    let r_pen = |at_x: f64| -> f64 {
                        if !r_stored {
                            return 0.0;
                        }
                        let next = t_r.max(at_x)
                            + sc.params.transfer_duration.0
                            + d(x, rs[k + 1].loc) / vr;
                        let pen_r = kt * (next - pr.times[k + 1].0).max(0.0) * run_r(k + 1);
                        match chain {
                            Some(ch) if ch.direct && !m_hard => {
                                // r delivers m no earlier than its own drive and work from
                                // k + 1 allow.
                                let lb = (next + own_r - latest_m).max(0.0) * k_late;
                                let m_pen = ((lb - ch.old_m.min(lb_gain)) * (1.0 - 1e-9)).max(0.0);
                                if ch.old_m > 0.0 {
                                    pen_r.max(m_pen)
                                } else {
                                    pen_r + m_pen
                                }
                            }
                            _ => pen_r,
                        }
                    };
                    // s reaches x with m no earlier than from m's pickup, nor (while its stored
                    // times hold) than from its action l.
                    let at_x = if s_pens {
                        t_m.max(t_s)
                    } else {
                        t_m.max(t_s - self.tau(1))
                    };
                    let pen_r = r_pen(at_x);
                    // Whatever its stored times, s's next action after the send is no earlier
                    // than from `at_x`, which pushes back its late deliveries from there.
                    let s_next = |at_x: f64, runs: &mut TiedRuns| {
                        let t = at_x + sc.params.transfer_duration.0 + d(x, ss[l + 1].loc) / vs;
                        runs.penalty(sc, self.sched, l + 1, kt, t - ps.times[l + 1].0)
                    };
                    let pen_send = pen_send.max(s_next(at_x, runs));
                    if dc * (dr + ds_send - base) + self.fixed - removable + pen_send + pen_r
                        >= self.loosest(1)
                        && !self.exhaustive
                    {
                        continue;
                    }
                    let (send, recv) = transfer_pair(sc, self.m, self.s, self.r, ws.pts[pi]);
                    let mut r_built = false;
                    // With `first_only`, s can carry m from its Start through l (checked above).
                    let skip = if first_only { l - sfix } else { 0 };
                    for l2 in (sfix..=l).rev().skip(skip) {
                        if ps.load[l2] + size > cap {
                            break; // holding m from action l2 on overloads s, and so before
                        }
                        // Checked after the capacity walk, which must see every position.
                        let Some(c) = self.class(r_head || l2 <= sfix, 1) else {
                            continue;
                        };
                        let ds = if l2 == l {
                            dist_s - d(ss[l].loc, ss[l + 1].loc)
                                + d(ss[l].loc, acq.loc)
                                + d(acq.loc, x)
                                + d(x, ss[l + 1].loc)
                        } else {
                            ds_send - d(ss[l2].loc, ss[l2 + 1].loc)
                                + d(ss[l2].loc, acq.loc)
                                + d(acq.loc, ss[l2 + 1].loc)
                        };
                        // s waits at the pickup for m's window.
                        let t_acq = ps.times[l2].0 + ss[l2].dur.0 + d(ss[l2].loc, acq.loc) / vs;
                        let wait_acq = (earliest - t_acq).max(0.0);
                        let pen = if l2 == l {
                            (kt * wait_acq + kv * (ds - dist_s).max(0.0)) * run(l + 1)
                        } else {
                            let detour_acq = (ds - ds_send).max(0.0);
                            let late_acq = kt * wait_acq + kv * detour_acq;
                            (late_acq * run(l2 + 1)).max(
                                late_acq * (run(l2 + 1) - run(l + 1)).max(0.0)
                                    + kv * detour_send * run(l + 1),
                            )
                        }
                        .max(pen_send);
                        let pen = if s_pens { pen } else { 0.0 };
                        // s picks m up no earlier than from its stored time at l2, or at its
                        // last action before its first tie when l2 is past it.
                        let j = l2.min(self.s_tie - 1);
                        let t_pick = ps.times[j].0 + ss[j].dur.0 + d(ss[j].loc, acq.loc) / vs;
                        let t_pick = if l2 < self.s_tie {
                            t_pick
                        } else {
                            t_pick.max(
                                ps.times[l2].0 + ss[l2].dur.0 + d(ss[l2].loc, acq.loc) / vs
                                    - self.tau(1),
                            )
                        };
                        let t_picked = t_pick.max(earliest) + acq.dur.0;
                        let at_x2 = at_x.max(t_picked + d(acq.loc, x) / vs);
                        let pen_r = r_pen(at_x2).max(pen_r);
                        // s's actions after the pickup and after the send are no earlier than
                        // those times allow.
                        let pen = pen.max(s_next(at_x2, runs)).max(if l2 < l {
                            let t = t_picked + d(acq.loc, ss[l2 + 1].loc) / vs;
                            runs.penalty(sc, self.sched, l2 + 1, kt, t - ps.times[l2 + 1].0)
                        } else {
                            0.0
                        });
                        if dc * (dr + ds - base) + self.fixed - removable + pen + pen_r
                            >= self.best[c]
                            && !self.exhaustive
                        {
                            continue;
                        }
                        if !r_built {
                            ws.r_seq.clear();
                            ws.r_seq.extend_from_slice(&rs[..p]);
                            ws.r_seq.extend_from_slice(&rs[p + 1..=k]);
                            ws.r_seq.push(recv);
                            ws.r_seq.extend_from_slice(&rs[k + 1..]);
                            r_built = true;
                        }
                        ws.s_seq.clear();
                        ws.s_seq.extend_from_slice(&ss[..=l2]);
                        ws.s_seq.push(acq);
                        ws.s_seq.extend_from_slice(&ss[l2 + 1..=l]);
                        ws.s_seq.push(send);
                        ws.s_seq.extend_from_slice(&ss[l + 1..]);
                        self.consider(ev, ws, 1, c, dc * (dr + ds - base) + self.fixed);
                    }
                }
            }
        }
    }
}

/// Bounds for a transfer of an item r delivers itself (see [`chain_bounds`]).
#[derive(Clone, Copy, Debug)]
struct Chain {
    /// Priced lateness of m now, when r delivers it itself (`direct`).
    old_m: f64,
    /// r delivers m itself: m's new delivery has the lower bounds of
    /// [`Search::removable_delivering`]. Otherwise m's delivery lies downstream of r's hand-over
    /// and is covered by `others_*`.
    direct: bool,
    /// Most priced lateness everything but a direct m can lose when r no longer releases m.
    others_a: f64,
    /// How many of r's own actions behind `others_a` (and what they reach through ties) are
    /// late.
    n_a: u32,
    /// When r's release is a hand-over to a third robot: how many actions downstream of that
    /// robot's half (and what they reach through ties) are late (0 otherwise).
    n_t: u32,
    /// The most any action of any robot can get earlier than now in an "s delivers"
    /// candidate: a candidate only adds actions and ties (which only delay) besides dropping
    /// r's release, which lets r's next action get earlier by at most `save_q`, and — when the
    /// release was a hand-over to t — t's half by at most what t waits there now; everything
    /// else follows those by the edges it had (times are max-plus in their predecessors), and
    /// a path holds both at most once each.
    tau_a: f64,
    /// The same for "s retrieves" (r's acquisition dropped; ∞ when m is aboard at the start).
    tau_b: f64,
    /// The same when r no longer acquires m (infinite when r holds it from the start).
    others_b: f64,
    /// How many of the actions behind `others_b` are late, when they are r's own and what
    /// they reach through ties (`u32::MAX` otherwise).
    n_b: u32,
    /// When r delivers m itself and acquires it by a Retrieve: the least priced lateness m's
    /// delivery can have in an "s retrieves" candidate (that of the schedule with only the
    /// Retrieve dropped; 0 when unknown).
    m_floor_b: f64,
}

fn detour(sc: &Scenario, rs: &[Action], i: usize) -> f64 {
    let map = Metric::of(&*sc.map);
    (map.leg(rs[i - 1].loc, rs[i].loc) + map.leg(rs[i].loc, rs[i + 1].loc)
        - map.leg(rs[i - 1].loc, rs[i + 1].loc))
    .0
}

/// Where the other half of r's transfer action `a` is: robot and position.
fn mate_of(sched: &Schedule, a: &Action) -> Option<(RobotIdx, usize)> {
    let t = a.partner?;
    Some((t, sched.plans[t].link_position(a.link)?))
}

/// Bounds on what a transfer of m (held by r from `p` to `q`) can gain. When r drops its release
/// (or acquisition) of m, its later actions get earlier by at most the time that action's detour
/// took, and so does everything downstream of them through transfer ties (times are max-plus in
/// their predecessors). When that action was a hand-over with a third robot t, t's half can move
/// earlier by at most what t waits there now, plus that saving. s only gains actions, so nothing
/// of s gets earlier on its own account; r's actions before the change keep their stored times
/// (a tie making them earlier would close a cycle through the change). s's actions keep theirs
/// only before s's first tie: through a tie they can gain what r's later actions gain, so the
/// bounds read s's stored times only up to it (`Search::s_tie`).
fn chain_bounds(
    sc: &Scenario,
    sched: &Schedule,
    r: RobotIdx,
    p: usize,
    q: usize,
    ev: &mut Evaluator,
    floors: &mut [Option<Floors>; 2],
) -> Option<Chain> {
    let pr = &sched.plans[r];
    let rs = &pr.actions;
    let v = sc.robots[r].speed;
    // Dropping an action saves its detour, its duration and any wait there (for its window).
    let save_q = detour(sc, rs, q) / v + rs[q].dur.0 + wait_at(sc, sched, r, q);
    let save_p = detour(sc, rs, p) / v + rs[p].dur.0 + wait_at(sc, sched, r, p);
    let direct = rs[q].kind == ActionKind::Deliver;
    let skip_q = direct.then_some(q);
    let (mut others_a, n_a) = ev.downstream_late(sc, sched, r, q + 1, save_q, None);
    let mut n_t = 0;
    let mut tau_a = save_q;
    if rs[q].kind == ActionKind::TransferSend {
        let (t, j) = mate_of(sched, &rs[q])?;
        let wait_t = wait_at(sc, sched, t, j);
        let (tied, late) = ev.downstream_late(sc, sched, t, j, wait_t + save_q, None);
        others_a += tied;
        n_t = late;
        tau_a += wait_t;
    }
    let tau_b = match rs[p].kind {
        _ if rs[p].carried => f64::INFINITY,
        ActionKind::Retrieve => save_p,
        ActionKind::TransferReceive => {
            let (t, j) = mate_of(sched, &rs[p])?;
            save_p + wait_at(sc, sched, t, j)
        }
        _ => f64::INFINITY,
    };
    let (others_b, n_b) = match rs[p].kind {
        _ if rs[p].carried => (f64::INFINITY, u32::MAX),
        ActionKind::Retrieve => ev.downstream_late(sc, sched, r, p + 1, save_p, skip_q),
        ActionKind::TransferReceive => {
            let (t, j) = mate_of(sched, &rs[p])?;
            let own = ev.downstream_lateness(sc, sched, r, p + 1, save_p, skip_q);
            let tied =
                ev.downstream_lateness(sc, sched, t, j, wait_at(sc, sched, t, j) + save_p, None);
            (own + tied, u32::MAX)
        }
        _ => (f64::INFINITY, u32::MAX),
    };
    // The exact gains of the schedule with only that action dropped bound them better still
    // (see `Evaluator::drop_gain`), shaded up a little for rounding. With a relay, that
    // hand-over's other half is tied to nothing there: a candidate ties it again, which only
    // delays. Those times are the candidates' floors too.
    let shade = |g: f64| g * (1.0 + 1e-9) + 1e-9;
    let mut f = Floors::default();
    if let Some((gain, _)) = ev.drop_gain(sc, sched, r, q, None, Some(&mut f)) {
        others_a = others_a.min(shade(gain));
        floors[0] = Some(f);
    }
    let mut others_b = others_b;
    let mut m_floor_b = 0.0;
    if !rs[p].carried
        && matches!(
            rs[p].kind,
            ActionKind::Retrieve | ActionKind::TransferReceive
        )
    {
        // `others_b` leaves out m's delivery only when r makes it (m's own bounds cover it);
        // when r hands m on, its delivery is downstream and counts.
        let mut f = Floors::default();
        if let Some((gain, m_after)) = ev.drop_gain(sc, sched, r, p, skip_q, Some(&mut f)) {
            others_b = others_b.min(shade(gain));
            // r still delivers m in "s retrieves": no earlier than there.
            m_floor_b = m_after * (1.0 - 1e-9);
            floors[1] = Some(f);
        }
    }
    Some(Chain {
        old_m: if direct {
            lateness(sc, &rs[q], pr.times[q]).0 * sc.params.k_late
        } else {
            0.0
        },
        direct,
        others_a,
        n_a,
        n_t,
        tau_a,
        tau_b,
        others_b,
        n_b,
        m_floor_b,
    })
}

/// The budget test alone: can robot `s` be within its budget of either end of an item's portion
/// of another robot's route? Cheap; callers use it to skip pairs before any other work.
pub fn within_budget(
    sc: &Scenario,
    sched: &Schedule,
    s: RobotIdx,
    ends: [Option<NodeId>; 2],
) -> bool {
    let budget = sc.robots[s].budget;
    let ss = &sched.plans[s].actions;
    let map = Metric::of(&*sc.map);
    let mut any_leg = false;
    for w in ss.windows(2) {
        if let (Some(a), Some(b)) = (w[0].loc, w[1].loc) {
            any_leg = true;
            if ends
                .iter()
                .flatten()
                .any(|&x| map.dist_to_leg(x, a, b) <= budget)
            {
                return true;
            }
        }
    }
    !any_leg
        && ends
            .iter()
            .flatten()
            .any(|&x| dist_to_plan(sc, ss, x) <= budget)
}

/// What every transfer bid for item `m` held by robot `r` shares, whoever the joining robot:
/// m's custody on r (acquisition `p`, release `q`), the bounds on what a transfer can gain, and
/// the robots those were read from. Computed once per item and holder by [`holder_side`].
#[derive(Clone, Debug)]
pub struct Holder {
    m: ItemIdx,
    r: RobotIdx,
    p: usize,
    q: usize,
    chain: Option<Chain>,
    removable: f64,
    /// r's detour to its release and to its acquisition of m (what r saves in distance when
    /// it no longer makes that action).
    det_q: f64,
    det_p: f64,
    reads: Vec<RobotIdx>,
    /// Per variant (0: s delivers, 1: s retrieves), the times with only r's release (resp.
    /// acquisition) of m dropped, and with a relay the other half of that hand-over tied to
    /// nothing: a candidate of that variant only inserts actions into that schedule and ties
    /// that half again, so it prices from below on these (see
    /// [`Evaluator::exceeds_from_floors`]).
    floors: [Option<Floors>; 2],
}

impl Holder {
    /// The robots the holder side read (besides those noted before it was computed).
    pub fn reads(&self) -> &[RobotIdx] {
        &self.reads
    }

    /// Whether no transfer of this item can lower the cost, whoever joins: r saves at most the
    /// detour to its release or acquisition, the lateness that can go is bounded as in the
    /// whole-bid bounds, and every transfer pays the transfer cost.
    pub fn hopeless(&self, sc: &Scenario, sched: &Schedule) -> bool {
        let Some(ch) = &self.chain else {
            return false;
        };
        let rs = &sched.plans[self.r].actions;
        let dc = sc.params.distance_cost;
        let tc = sc.params.transfer_cost;
        let a = tc - dc * self.det_q - ch.others_a - ch.old_m;
        let b = if rs[self.p].carried {
            f64::INFINITY
        } else {
            tc - dc * self.det_p - ch.others_b - ch.old_m
        };
        a.min(b) >= -1e-7
    }
}

/// The shared part of every transfer bid for `m` held by `r` (`None` when r does not hold m).
/// The robots it reads are noted in `ev`; [`Holder`] keeps those not noted before the call, so
/// call it on fresh reads ([`Evaluator::begin_reads`]) to share it between bids.
pub fn holder_side(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    ev: &mut Evaluator,
) -> Option<Holder> {
    let rs = &sched.plans[r].actions;
    let (p, q) = custody(rs, m)?;
    let before = ev.reads.len();
    let mut floors = [None, None];
    let chain = chain_bounds(sc, sched, r, p, q, ev, &mut floors);
    // Only r's actions from its acquisition on (and what they hold up through ties) can get
    // earlier; everything on s only gets later.
    let removable = match &chain {
        Some(c) if c.others_b.is_finite() || rs[p].carried => f64::INFINITY,
        _ => ev.downstream_lateness(sc, sched, r, p, f64::INFINITY, None),
    };
    let reads = ev.reads[before..].to_vec();
    Some(Holder {
        m,
        r,
        p,
        q,
        chain,
        removable,
        det_q: detour(sc, rs, q),
        det_p: detour(sc, rs, p),
        reads,
        floors,
    })
}

/// The best transfer of item `m`, transported by `r`, to or from robot `s`: a move that lowers
/// total cost, or `None`. `part` limits the search to the candidates that read a Start or to
/// those that do not (see [`Part`]).
#[allow(clippy::too_many_arguments)]
pub fn best_transfer(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    part: Part,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    let holder = holder_side(sc, sched, m, r, ev)?;
    let (split, want) = part.classes();
    let [head, tail] = search_transfer(sc, sched, &holder, s, ev, ws, split, want, false);
    head.or(tail)
}

/// The best head and the best tail transfer of the item `holder` describes to or from robot
/// `s` (see [`Part`]), searched in one pass; `want` says which to search. With
/// `budget_checked` the caller has already found s [`within_budget`].
#[allow(clippy::too_many_arguments)]
pub fn best_transfer_parts(
    sc: &Scenario,
    sched: &Schedule,
    holder: &Holder,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    want: [bool; 2],
    budget_checked: bool,
) -> [Option<Move>; 2] {
    ev.note_read(holder.r);
    ev.note_read(s);
    search_transfer(sc, sched, holder, s, ev, ws, true, want, budget_checked)
}

#[allow(clippy::too_many_arguments)]
fn search_transfer(
    sc: &Scenario,
    sched: &Schedule,
    holder: &Holder,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
    split: bool,
    mut want: [bool; 2],
    budget_checked: bool,
) -> [Option<Move>; 2] {
    let (m, r, p, q) = (holder.m, holder.r, holder.p, holder.q);
    if r == s || sc.items[m].size > sc.robots[s].capacity {
        return [None, None];
    }
    let rs = &sched.plans[r].actions;
    let ss = &sched.plans[s].actions;
    if ss.iter().any(|a| a.item == Some(m)) {
        return [None, None];
    }
    if !budget_checked && !within_budget(sc, sched, s, [rs[p].loc, rs[q].loc]) {
        return [None, None];
    }
    for &x in &holder.reads {
        ev.note_read(x);
    }
    let p_ = &sc.params;
    let mut search = Search {
        sc,
        map: Metric::of(&*sc.map),
        exhaustive: ws.exhaustive,
        s_tie: first_tie(&sched.plans[s].actions),
        sched,
        m,
        r,
        s,
        base_dist: (sched.plans[r].dist + sched.plans[s].dist).0,
        fixed: p_.transfer_cost
            + if sched.plans[s].is_used() {
                0.0
            } else {
                p_.robot_fixed_cost
            },
        removable: holder.removable,
        chain: holder.chain,
        joint: false,
        split,
        want,
        ok: [[true; 2]; 2],
        // Transfer bids are valid only when they lower total cost.
        best: [-1e-7; 2],
        floors: match holder.chain {
            Some(_) => [holder.floors[0].as_ref(), holder.floors[1].as_ref()],
            None => [None, None],
        },
    };
    // Whole-bid bounds, per variant and class: r saves at most the detour to its release (s
    // delivers) or its acquisition (s retrieves) — a hand-over point lies on its route or costs
    // more — and s only adds actions, so unless that detour or the lateness that can go beats
    // the transfer cost, no candidate of that variant and class can lower the cost. A tail
    // class bound (class 1 when split) may not read the Start.
    if let Some(chain) = &search.chain {
        let it = &sc.items[m];
        let vmax = sc.robots[r].speed.max(sc.robots[s].speed);
        let map = Metric::of(&*sc.map);
        let dc = p_.distance_cost;
        let fr = fixed_prefix(rs);
        let fs = fixed_prefix(ss);
        // s must at least visit r's release (acquisition) location: no less than its cheapest
        // insertion there, on its first leg out of Start or on a later one, priced as distance
        // and as the lateness that detour adds to the late deliveries it delays (a hand-over
        // only adds to it).
        let (mut first, mut rest) = ([f64::INFINITY; 2], [f64::INFINITY; 2]);
        let locs = [rs[q].loc, rs[p].loc];
        let kv = search.late_per_dist();
        let ps = &sched.plans[s];
        for l in fs..ss.len() - 1 {
            let here = map.leg(ss[l].loc, ss[l + 1].loc).0;
            // s's late deliveries a detour at l pushes back, while nothing before can get
            // earlier (see `Search::s_tie`).
            let run = if l < search.s_tie {
                ps.late_run.get(l + 1).map_or(0.0, |&n| f64::from(n))
            } else {
                0.0
            };
            // An acquisition r cannot give up (m aboard) needs no bound.
            let nv = if rs[p].carried { 1 } else { 2 };
            for (v, &loc) in locs[..nv].iter().enumerate() {
                let det =
                    ((map.leg(ss[l].loc, loc) + map.leg(loc, ss[l + 1].loc)).0 - here).max(0.0);
                let cost = det * (dc + kv * run);
                let slot = if l == fs { &mut first[v] } else { &mut rest[v] };
                *slot = slot.min(cost);
            }
        }
        // Without a hand-over on r's first leg or an acquisition right after r's Start, a
        // head candidate of "s retrieves" has s drive from its Start to the acquisition.
        let r_head_b = p - 1 <= fr;
        for (c, wanted) in want.iter_mut().enumerate() {
            if !*wanted {
                continue;
            }
            let tail = split && c == 1;
            let t0 = if rs[p].carried && tail {
                f64::NEG_INFINITY
            } else if rs[p].carried {
                sched.plans[r].times[0].0
                    + map.dist(rs[0].loc.unwrap_or(it.dropoff), it.dropoff).0 / vmax
            } else if rs[p].kind == ActionKind::Retrieve {
                it.earliest.0 + rs[p].dur.0 + map.dist(it.pickup, it.dropoff).0 / vmax
            } else {
                // m came to r from another robot, which may be faster than both.
                let fastest = sc.robots.iter().map(|x| x.speed).fold(vmax, f64::max);
                it.earliest.0 + map.dist(it.pickup, it.dropoff).0 / fastest
            };
            let gain_m = search
                .m_gain(chain, t0 + p_.transfer_duration.0)
                .unwrap_or(0.0);
            let visit = |v: usize| {
                if tail {
                    rest[v]
                } else if split && v == 1 && !r_head_b {
                    first[v]
                } else {
                    first[v].min(rest[v])
                }
            };
            let best_a = if tail && q - 1 <= fr {
                f64::INFINITY
            } else {
                search.fixed - dc * holder.det_q + visit(0) - chain.others_a - gain_m
            };
            let best_b = if rs[p].carried || (tail && p - 1 <= fr) {
                f64::INFINITY
            } else {
                search.fixed - dc * holder.det_p + visit(1) - chain.others_b - gain_m
            };
            search.ok[0][c] = best_a < search.best[c] || search.exhaustive;
            search.ok[1][c] = best_b < search.best[c] || search.exhaustive;
            if !search.ok[0][c] && !search.ok[1][c] {
                *wanted = false;
            }
        }
        if want == [false, false] {
            return [None, None];
        }
        search.want = want;
    }
    let mut runs = std::mem::take(&mut ws.runs);
    runs.begin(s, r);
    search.s_delivers(rs, p, q, ev, ws, &mut runs);
    search.s_retrieves(p, q, ev, ws, &mut runs);
    runs.note_reads(ev);
    ws.runs = runs;
    let found = |c: usize| {
        (want[c] && search.best[c] < -1e-7).then(|| Move {
            kind: MoveKind::Transfer,
            item: m,
            delta: Cost(search.best[c]),
            changes: vec![(r, ws.best_r[c].clone()), (s, ws.best_s[c].clone())],
        })
    };
    [found(0), found(1)]
}

/// The best joint bid for unassigned item `m`: `r` retrieves it and hands it to `s`, who
/// delivers. Any cost (it competes with plain insertions); `None` when infeasible.
pub fn best_joint(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
    r: RobotIdx,
    s: RobotIdx,
    ev: &mut Evaluator,
    ws: &mut TransferScratch,
) -> Option<Move> {
    ev.note_read(r);
    ev.note_read(s);
    let it = &sc.items[m];
    if r == s || it.size > sc.robots[s].capacity || it.size > sc.robots[r].capacity {
        return None;
    }
    let p_ = &sc.params;
    let used = |x: RobotIdx| {
        if sched.plans[x].is_used() {
            0.0
        } else {
            p_.robot_fixed_cost
        }
    };
    let mut search = Search {
        sc,
        map: Metric::of(&*sc.map),
        exhaustive: ws.exhaustive,
        s_tie: first_tie(&sched.plans[s].actions),
        sched,
        m,
        r,
        s,
        base_dist: (sched.plans[r].dist + sched.plans[s].dist).0,
        fixed: p_.transfer_cost + used(r) + used(s),
        removable: 0.0,
        chain: None,
        joint: true,
        split: false,
        want: [true, false],
        ok: [[true; 2]; 2],
        best: [f64::INFINITY; 2],
        floors: [None, None],
    };
    let (pa, da) = item_actions(sc, m);
    let rs = &sched.plans[r].actions;
    let n = rs.len();
    let mut base = std::mem::take(&mut ws.base);
    let mut runs = std::mem::take(&mut ws.runs);
    runs.begin(s, r);
    for i in fixed_prefix(rs)..n - 1 {
        base.clear();
        base.extend_from_slice(&rs[..=i]);
        base.push(pa);
        base.extend_from_slice(&rs[i + 1..n - 1]);
        base.push(da);
        base.push(rs[n - 1]);
        search.s_delivers(&base, i + 1, base.len() - 2, ev, ws, &mut runs);
    }
    ws.base = base;
    runs.note_reads(ev);
    ws.runs = runs;
    search.best[0].is_finite().then(|| Move {
        kind: MoveKind::Joint,
        item: m,
        delta: Cost(search.best[0]),
        changes: vec![(r, ws.best_r[0].clone()), (s, ws.best_s[0].clone())],
    })
}
