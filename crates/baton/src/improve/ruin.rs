//! The ruin half of an iteration: which items of the current schedule may move
//! ([`layout`]) and which of them one iteration takes out ([`Improver::ruin`]: related, random,
//! a route, or route elimination).

use super::{Improver, MIN_DIVISOR};
use crate::model::{ItemIdx, RobotIdx, Scenario};
use crate::schedule::{ActionKind, Schedule};
use rand::seq::SliceRandom;
use rand::Rng;

/// What the items of a schedule look like to the improver.
pub(super) struct Layout {
    /// Planned items that may be moved.
    pub(super) movable: Vec<ItemIdx>,
    /// Per robot, its movable items (by Retrieve), and whether it holds any it cannot give up.
    pub(super) routes: Vec<(Vec<ItemIdx>, bool)>,
}

pub(super) fn layout(sched: &Schedule, movable: &dyn Fn(ItemIdx) -> bool) -> Layout {
    let mut items = Vec::new();
    let mut routes = Vec::with_capacity(sched.plans.len());
    for p in &sched.plans {
        let mut mine = Vec::new();
        let mut fixed = false;
        for a in &p.actions {
            let Some(m) = a.item else { continue };
            let can = !a.carried && a.kind != ActionKind::Return && movable(m);
            if !can {
                fixed = true;
            } else if matches!(a.kind, ActionKind::Retrieve) {
                mine.push(m);
            }
        }
        items.extend_from_slice(&mine);
        routes.push((mine, fixed));
    }
    // An item whose Retrieve is movable but whose later part is not (carried elsewhere) is
    // excluded: removal takes every action of an item.
    let blocked: Vec<ItemIdx> = sched
        .plans
        .iter()
        .flat_map(|p| p.actions.iter())
        .filter(|a| a.carried || a.kind == ActionKind::Return)
        .filter_map(|a| a.item)
        .collect();
    items.retain(|m| !blocked.contains(m));
    items.sort_unstable();
    for (r, _) in &mut routes {
        r.retain(|m| !blocked.contains(m));
    }
    Layout {
        movable: items,
        routes,
    }
}

/// What a ruin removes.
pub(super) struct Ruin {
    /// The items taken out.
    pub(super) gone: Vec<ItemIdx>,
    /// Route elimination: the robot emptied, which may not take items back.
    pub(super) closed: Option<RobotIdx>,
}

impl Improver {
    /// Chooses the items to remove (see the module documentation for the four ways).
    pub(super) fn ruin(&mut self, sc: &Scenario, cand: &Schedule, lay: &Layout) -> Ruin {
        let n = lay.movable.len();
        let fixed_cost = sc.params.robot_fixed_cost > 0.0;
        let used: Vec<RobotIdx> = (0..cand.plans.len())
            .filter(|&r| !lay.routes[r].0.is_empty())
            .collect();
        let mut ruin = Ruin {
            gone: Vec::new(),
            closed: None,
        };
        let op = self.rng.gen::<f64>();
        if n == 0 {
            return ruin;
        }
        let lo = n.min(4);
        let hi = ((0.4 * n as f64) as usize).clamp(lo, 40.max(lo));
        let k = self.rng.gen_range(lo..=hi);
        if fixed_cost && used.len() >= 2 && op < 0.25 {
            self.eliminate_route(sc, lay, &used, k, &mut ruin);
        }
        let gone = &mut ruin.gone;
        if gone.is_empty() {
            if op < 0.55 || used.is_empty() {
                let seed = lay.movable[self.rng.gen_range(0..n)];
                gone.push(seed);
                self.related(sc, &lay.movable, seed, k, gone);
            } else if op < 0.8 {
                let mut pool = lay.movable.clone();
                pool.shuffle(&mut self.rng);
                gone.extend_from_slice(&pool[..k]);
            } else {
                let r = used[self.rng.gen_range(0..used.len())];
                gone.extend_from_slice(&lay.routes[r].0);
            }
        }
        ruin
    }

    /// Route elimination: empties the smallest route (or one of the three smallest) of the
    /// `used` robots that hold nothing fixed, and removes a few related items elsewhere to make
    /// room. Leaves `ruin` empty when every used robot holds something fixed.
    fn eliminate_route(
        &mut self,
        sc: &Scenario,
        lay: &Layout,
        used: &[RobotIdx],
        k: usize,
        ruin: &mut Ruin,
    ) {
        let mut by_size: Vec<RobotIdx> =
            used.iter().copied().filter(|&r| !lay.routes[r].1).collect();
        by_size.sort_by_key(|&r| (lay.routes[r].0.len(), r));
        if by_size.is_empty() {
            return;
        }
        let pick = if self.rng.gen_bool(0.6) {
            0
        } else {
            self.rng.gen_range(0..by_size.len().min(3))
        };
        let r = by_size[pick];
        let gone = &mut ruin.gone;
        gone.extend_from_slice(&lay.routes[r].0);
        ruin.closed = Some(r);
        let more = self.rng.gen_range(0..=k / 2);
        if more > 0 {
            let seed = gone[self.rng.gen_range(0..gone.len())];
            self.related(sc, &lay.movable, seed, more + gone.len(), gone);
        }
    }

    /// Appends to `out` items related to `seed` (Shaw: near in pickup, dropoff and window),
    /// randomised toward the most related, until it holds `k`.
    pub(super) fn related(
        &mut self,
        sc: &Scenario,
        pool: &[ItemIdx],
        seed: ItemIdx,
        k: usize,
        out: &mut Vec<ItemIdx>,
    ) {
        let map = &*sc.map;
        let mut rest: Vec<ItemIdx> = pool.iter().copied().filter(|m| !out.contains(m)).collect();
        if !out.contains(&seed) {
            out.push(seed);
        }
        let mut scored: Vec<(f64, f64, ItemIdx)> = Vec::new();
        while out.len() < k && !rest.is_empty() {
            let from = out[self.rng.gen_range(0..out.len())];
            let a = &sc.items[from];
            scored.clear();
            for &m in &rest {
                let b = &sc.items[m];
                let d = map.dist(a.pickup, b.pickup).0 + map.dist(a.dropoff, b.dropoff).0;
                let t = (a.earliest.0 - b.earliest.0).abs() + (a.latest.0 - b.latest.0).abs();
                scored.push((d, t, m));
            }
            let dmax = scored
                .iter()
                .map(|s| s.0)
                .fold(0.0, f64::max)
                .max(MIN_DIVISOR);
            let tmax = scored
                .iter()
                .map(|s| s.1)
                .filter(|t| t.is_finite())
                .fold(0.0, f64::max)
                .max(MIN_DIVISOR);
            let mut rel: Vec<(f64, ItemIdx)> = scored
                .iter()
                .map(|&(d, t, m)| {
                    let t = if t.is_finite() { t / tmax } else { 1.0 };
                    (d / dmax + t, m)
                })
                .collect();
            rel.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let y: f64 = self.rng.gen();
            let idx = ((y.powi(6) * rel.len() as f64) as usize).min(rel.len() - 1);
            let m = rel[idx].1;
            out.push(m);
            rest.retain(|&x| x != m);
        }
    }
}
