//! The cheap tests a pair of robots passes before its transfer bid is looked up or computed
//! ([`PairFilter`]): the transfer scope, the bound on tied groups ([`tie_groups`]), the plans'
//! bounding boxes against the joining robot's budget ([`PlanBoxes`]), and the budget itself.

use super::Auction;
use crate::map::{MapKind, NodeId};
use crate::model::{RobotIdx, Scenario};
use crate::moves::Move;
use crate::schedule::{Plan, Schedule};
use crate::tol;
use crate::transfer::within_budget;
use std::sync::Arc;

/// The groups of robots whose plans are tied together by planned hand-overs (a transfer's two
/// halves tie their robots; ties chain): for each robot the index of its group, and each
/// group's size. A robot with no hand-over planned is a group of its own.
pub fn tie_groups(sched: &Schedule) -> (Vec<usize>, Vec<usize>) {
    let n = sched.plans.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (r, p) in sched.plans.iter().enumerate() {
        for a in &p.actions {
            if let Some(s) = a.partner.filter(|&s| s < n) {
                let (x, y) = (root(&mut parent, r), root(&mut parent, s));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
        }
    }
    let mut size = vec![0; n];
    let group: Vec<usize> = (0..n).map(|r| root(&mut parent, r)).collect();
    for &g in &group {
        size[g] += 1;
    }
    (group, size)
}

/// The schedule's [`tie_groups`], as the bound on ties reads them.
pub(super) struct TieGroups {
    group: Vec<usize>,
    size: Vec<usize>,
}

impl TieGroups {
    /// The groups of `sched` as it is now.
    pub fn of(sched: &Schedule) -> Self {
        let (group, size) = tie_groups(sched);
        TieGroups { group, size }
    }

    /// Robot `x`'s group (its smallest robot) and that group's size: all that the bound on ties
    /// reads of x ([`PairFilter::tied_ok`]), so a pair of robots whose two ties are unchanged
    /// gets the same answer.
    pub fn tie(&self, x: RobotIdx) -> (usize, usize) {
        let g = self.group[x];
        (g, self.size[g])
    }
}

impl Auction {
    /// Whether applying transfer `mv` would tie groups of plans into one larger than
    /// [`Auction::max_tied`].
    pub(super) fn joins_too_many(&self, sched: &Schedule, mv: &Move) -> bool {
        let Some(cap) = self.max_tied else {
            return false;
        };
        let (group, size) = tie_groups(sched);
        let mut seen: Vec<usize> = mv.changes.iter().map(|(x, _)| group[*x]).collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len() > 1 && seen.iter().map(|&g| size[g]).sum::<usize>() > cap
    }
}

/// The smallest axis-aligned box around a set of points.
#[derive(Clone, Copy, Debug)]
struct Bbox {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bbox {
    /// `b` grown to hold `(x, y)` (the point's box when `b` is `None`).
    fn grow(b: Option<Bbox>, (x, y): (f64, f64)) -> Option<Bbox> {
        Some(match b {
            None => Bbox {
                x0: x,
                x1: x,
                y0: y,
                y1: y,
            },
            Some(b) => Bbox {
                x0: b.x0.min(x),
                x1: b.x1.max(x),
                y0: b.y0.min(y),
                y1: b.y1.max(y),
            },
        })
    }
}

/// Bounding boxes of every robot's planned path, on maps where a path stays in the box of its
/// legs' ends and the distance to a box bounds the distance to anything in it: grids (L1) and
/// point sets (L2). A robot whose box is further than its budget from both ends of an item's
/// portion cannot be within budget of its path. Kept between rounds: a box is made again only
/// when its plan's version moved.
#[derive(Clone, Debug, Default)]
pub(super) struct PlanBoxes {
    l1: bool,
    boxes: Vec<Option<Bbox>>,
    /// Each robot's plan version when its box was made.
    versions: Vec<u64>,
    /// The map (its address and node count) the boxes were made on.
    map: Option<(usize, usize)>,
}

impl PlanBoxes {
    /// The boxes of `sched`'s plans, or `None` on a map where they bound nothing (graphs).
    #[cfg(test)]
    pub fn of(sc: &Scenario, sched: &Schedule) -> Option<PlanBoxes> {
        let mut b = PlanBoxes::default();
        b.update(sc, sched).then_some(b)
    }

    /// Brings the boxes up to date with `sched` (every one, on another map or fleet); false on
    /// a map where they bound nothing (graphs).
    pub fn update(&mut self, sc: &Scenario, sched: &Schedule) -> bool {
        self.l1 = match sc.map.kind() {
            MapKind::Grid => true,
            MapKind::Euclidean => false,
            MapKind::Graph => return false,
        };
        let map = Some(map_identity(sc));
        let robots = sched.plans.len();
        if self.map != map || self.boxes.len() != robots {
            self.map = map;
            self.boxes = vec![None; robots];
            self.versions = vec![u64::MAX; robots];
        }
        for (r, p) in sched.plans.iter().enumerate() {
            if std::mem::replace(&mut self.versions[r], p.version) != p.version {
                self.boxes[r] = p
                    .actions
                    .iter()
                    .filter_map(|a| a.loc)
                    .map(|n| sc.map.coords(n))
                    .fold(None, Bbox::grow);
            }
        }
        true
    }

    /// Whether robot `s`'s box is further than `budget` from every point of `pts`.
    pub fn far(&self, s: RobotIdx, pts: [Option<(f64, f64)>; 2], budget: f64) -> bool {
        let Some(b) = self.boxes[s] else {
            return false;
        };
        pts.iter().flatten().all(|&(x, y)| {
            let dx = (b.x0 - x).max(x - b.x1).max(0.0);
            let dy = (b.y0 - y).max(y - b.y1).max(0.0);
            let d = if self.l1 { dx + dy } else { dx.hypot(dy) };
            d > budget * (1.0 + tol::TIGHT) + tol::TIGHT
        })
    }
}

/// Which map `sc` has, as what the auction keeps between rounds records it: its address and
/// node count. A map replaced by another at the same address with as many nodes goes unseen:
/// whoever swaps the map clears the auction's caches ([`Auction::clear_cache`], as
/// `Planner::map_changed` does).
pub(super) fn map_identity(sc: &Scenario) -> (usize, usize) {
    (Arc::as_ptr(&sc.map) as *const () as usize, sc.map.len())
}

/// Where `plan`'s Start is, when every item it carries is placed there too (the planner keeps
/// carried items at the Start: they ride along); `None` otherwise.
pub(super) fn start_place(plan: &Plan) -> Option<NodeId> {
    let start = plan.actions.first()?.loc?;
    let carried = plan.actions.iter().skip(1).take_while(|a| a.carried);
    carried
        .clone()
        .all(|a| a.loc == Some(start))
        .then_some(start)
}

/// Whether `plan` fails, as a joining robot, every pair filter it failed when its route was
/// the same (the same [`Plan::route_version`]) and its Start and carried items were at `old`
/// ([`start_place`]). The filters measure from an item's ends to the plan's box
/// ([`PlanBoxes::far`]) and to its legs ([`within_budget`]). With the route the same, only the
/// legs from the Start through the carried items to the first place after them changed. If
/// the Start did not move, nothing did. Otherwise, on a grid, a leg is measured to the box of
/// its two ends (`grid::to_box`): when the new Start lies in the box of the old one and that
/// first place, every new leg's box lies within an old one, and so does the plan's box, so
/// every distance the filters measure is no smaller than before. A robot moving along its
/// plan on schedule is such a case. On other maps a leg is measured to the nodes of its path,
/// and the new Start is a node it did not have: false.
pub(super) fn reach_shrank(sc: &Scenario, plan: &Plan, old: Option<NodeId>) -> bool {
    let (Some(old), Some(new)) = (old, start_place(plan)) else {
        return false;
    };
    if old == new {
        return true;
    }
    if sc.map.kind() != MapKind::Grid {
        return false;
    }
    let after = plan.actions.iter().skip(1).find(|a| !a.carried);
    let Some(next) = after.and_then(|a| a.loc) else {
        return false;
    };
    let [(ox, oy), (nx, ny), (tx, ty)] = [old, new, next].map(|n| sc.map.coords(n));
    (ox.min(tx)..=ox.max(tx)).contains(&nx) && (oy.min(ty)..=oy.max(ty)).contains(&ny)
}

/// An item in custody as the filters see it: its holder and the two ends of its portion there.
#[derive(Clone, Copy, Debug)]
pub(super) struct HeldPortion {
    /// Its holder.
    pub r: RobotIdx,
    /// Where the holder acquires and releases it.
    pub ends: [Option<NodeId>; 2],
    /// The ends' coordinates.
    pub pts: [Option<(f64, f64)>; 2],
}

/// The bound on tied groups with the schedule's groups ([`tie_groups`]).
struct TieCap<'a> {
    /// [`Auction::max_tied`].
    cap: usize,
    /// The schedule's groups.
    groups: &'a TieGroups,
}

/// The cheap filters of one transfer round, in the order they are cheapest.
pub(super) struct PairFilter<'a> {
    sc: &'a Scenario,
    sched: &'a Schedule,
    /// [`super::TransferScope::Touched`]: only pairs with a robot of `touched`.
    scoped: bool,
    touched: &'a [bool],
    /// [`Auction::max_tied`] with the schedule's [`tie_groups`].
    ties: Option<TieCap<'a>>,
    /// The plans' boxes, on maps where they bound distances.
    boxes: Option<&'a PlanBoxes>,
}

impl<'a> PairFilter<'a> {
    /// The filters for `sched` as it is now; `ties`, the bound on ties with the schedule's
    /// groups now.
    pub fn new(
        sc: &'a Scenario,
        sched: &'a Schedule,
        scoped: bool,
        touched: &'a [bool],
        ties: Option<(usize, &'a TieGroups)>,
        boxes: Option<&'a PlanBoxes>,
    ) -> Self {
        PairFilter {
            sc,
            sched,
            scoped,
            touched,
            ties: ties.map(|(cap, groups)| TieCap { cap, groups }),
            boxes,
        }
    }

    /// Whether a pair's answer may depend on more of the two plans than where they go: the
    /// transfer scope (a robot comes into it when its plan changes, whether or not its route
    /// did) and the bound on ties (a robot's group changes with the hand-overs of others).
    pub fn reads_more_than_places(&self) -> bool {
        self.scoped || self.ties.is_some()
    }

    /// Whether a hand-over between r and s would keep the tie groups within bounds.
    pub fn tied_ok(&self, r: RobotIdx, s: RobotIdx) -> bool {
        self.ties.as_ref().is_none_or(|t| {
            let ((a, na), (b, nb)) = (t.groups.tie(r), t.groups.tie(s));
            a == b || na + nb <= t.cap
        })
    }

    /// Whether the pair may place a bid at all this round.
    fn allowed(&self, r: RobotIdx, s: RobotIdx) -> bool {
        s != r && (!self.scoped || self.touched[r] || self.touched[s]) && self.tied_ok(r, s)
    }

    /// Whether joining robot `s` passes every filter for `held`. The box test is cheaper than
    /// the budget test, which is cheaper than a cache lookup.
    pub fn passes(&self, held: &HeldPortion, s: RobotIdx) -> bool {
        if !self.allowed(held.r, s) || !self.sched.plans[s].active {
            return false;
        }
        let budget = self.sc.robots[s].budget.0;
        let far = self.boxes.is_some_and(|b| b.far(s, held.pts, budget));
        !far && within_budget(self.sc, self.sched, s, held.ends)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::{EuclideanMap, GridMap};
    use crate::model::{Params, Robot};
    use crate::schedule::{Action, ActionKind};
    use crate::units::{Dist, Time};
    use std::sync::Arc;

    /// A scenario on `map` with one robot per budget of 0 to 3 (at node 0, nothing to do).
    fn fleet(map: Arc<dyn crate::map::Map>) -> Scenario {
        let robot = |b: usize| Robot {
            id: format!("r{b}"),
            start: 0,
            end: None,
            capacity: 2,
            speed: 1.0,
            budget: Dist(b as f64),
            available_from: Time::ZERO,
            end_latest: None,
            carrying: Vec::new(),
            zone: None,
        };
        Scenario {
            map,
            transfer_points: None,
            stations: Vec::new(),
            params: Params::default(),
            robots: (0..4).map(robot).collect(),
            items: Vec::new(),
        }
    }

    /// An action of `kind` at `loc`.
    fn at(kind: ActionKind, loc: NodeId, carried: bool) -> Action {
        Action {
            id: 0,
            kind,
            item: None,
            partner: None,
            link: 0,
            loc: Some(loc),
            dur: Time::ZERO,
            carried,
        }
    }

    #[test]
    fn a_start_that_shrank_its_reach_passes_no_filter_it_failed() {
        // Random plans on a 12 × 12 grid (a Start, up to two carried items there, one to four
        // places after), each with its Start moved somewhere at random and the rest kept:
        // whenever `reach_shrank` says so, no robot of any budget is now within budget of, or
        // inside the box distance of, a node it was not, and both answers occur.
        let w = 12;
        let sc = fleet(Arc::new(GridMap::new(w, w, 1.0)));
        let nodes = sc.map.len();
        let mut rnd = crate::auction::cache::test_rng(7);
        let (mut shrank, mut not) = (0, 0);
        for _ in 0..3000 {
            let start = rnd(nodes) as NodeId;
            let mut actions = vec![at(ActionKind::Start, start, false)];
            for _ in 0..rnd(3) {
                actions.push(at(ActionKind::Retrieve, start, true));
            }
            for _ in 0..1 + rnd(4) {
                actions.push(at(ActionKind::Deliver, rnd(nodes) as NodeId, false));
            }
            let mut old = Schedule::empty(&sc);
            for p in &mut old.plans {
                p.actions = actions.clone();
            }
            // A new Start half the time on the first leg's box, else anywhere.
            let next = actions
                .iter()
                .find(|a| !a.carried && a.kind != ActionKind::Start);
            let new = if rnd(2) == 0 {
                let ((ox, oy), (tx, ty)) = (
                    sc.map.coords(start),
                    sc.map.coords(next.unwrap().loc.unwrap()),
                );
                let pick =
                    |a: f64, b: f64, r: usize| a.min(b) as usize + r % (1 + (a - b).abs() as usize);
                let (x, y) = (pick(ox, tx, rnd(nodes)), pick(oy, ty, rnd(nodes)));
                (y * (w as usize + 1) + x) as NodeId
            } else {
                rnd(nodes) as NodeId
            };
            let mut moved = old.clone();
            for p in &mut moved.plans {
                for a in p
                    .actions
                    .iter_mut()
                    .take_while(|a| a.kind == ActionKind::Start || a.carried)
                {
                    a.loc = Some(new);
                }
            }
            if !reach_shrank(&sc, &moved.plans[0], start_place(&old.plans[0])) {
                not += 1;
                continue;
            }
            shrank += 1;
            let (old_boxes, new_boxes) = (
                PlanBoxes::of(&sc, &old).unwrap(),
                PlanBoxes::of(&sc, &moved).unwrap(),
            );
            for x in 0..nodes as NodeId {
                for s in 0..4 {
                    let ends = [Some(x), None];
                    if !within_budget(&sc, &old, s, ends) {
                        assert!(!within_budget(&sc, &moved, s, ends), "budget {s}, node {x}");
                    }
                    let pts = [Some(sc.map.coords(x)), None];
                    if old_boxes.far(s, pts, s as f64) {
                        assert!(new_boxes.far(s, pts, s as f64), "box, budget {s}, node {x}");
                    }
                }
            }
        }
        assert!(shrank > 1000 && not > 500, "{shrank} shrank, {not} did not");
    }

    #[test]
    fn off_a_grid_only_a_start_that_stayed_keeps_its_reach() {
        let pts = (0..4)
            .map(|i| (format!("p{i}"), i as f64, (i * i) as f64))
            .collect();
        let sc = fleet(Arc::new(EuclideanMap::new(pts)));
        let mut sched = Schedule::empty(&sc);
        let plan = &mut sched.plans[0];
        plan.actions = vec![
            at(ActionKind::Start, 1, false),
            at(ActionKind::Deliver, 3, false),
        ];
        assert!(reach_shrank(&sc, plan, Some(1)), "the Start stayed");
        assert!(
            !reach_shrank(&sc, plan, Some(0)),
            "it moved along its leg's box"
        );
        assert!(!reach_shrank(&sc, plan, None), "no place recorded");
        // An item carried but not at the Start: no place to compare.
        plan.actions.insert(1, at(ActionKind::Retrieve, 2, true));
        assert_eq!(start_place(plan), None);
        assert!(!reach_shrank(&sc, plan, Some(1)));
    }
}
