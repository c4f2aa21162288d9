//! The cheap tests a pair of robots passes before its transfer bid is looked up or computed
//! ([`PairFilter`]): the transfer scope, the bound on tied groups ([`tie_groups`]), the plans'
//! bounding boxes against the joining robot's budget ([`PlanBoxes`]), and the budget itself.

use super::Auction;
use crate::map::{MapKind, NodeId};
use crate::model::{RobotIdx, Scenario};
use crate::moves::Move;
use crate::schedule::Schedule;
use crate::tol;
use crate::transfer::within_budget;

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
/// portion cannot be within budget of its path.
pub(super) struct PlanBoxes {
    l1: bool,
    boxes: Vec<Option<Bbox>>,
}

impl PlanBoxes {
    /// The boxes of `sched`'s plans, or `None` on a map where they bound nothing (graphs).
    pub fn of(sc: &Scenario, sched: &Schedule) -> Option<PlanBoxes> {
        let l1 = match sc.map.kind() {
            MapKind::Grid => true,
            MapKind::Euclidean => false,
            MapKind::Graph => return None,
        };
        let boxes = sched
            .plans
            .iter()
            .map(|p| {
                p.actions
                    .iter()
                    .filter_map(|a| a.loc)
                    .map(|n| sc.map.coords(n))
                    .fold(None, Bbox::grow)
            })
            .collect();
        Some(PlanBoxes { l1, boxes })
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
struct TieCap {
    /// [`Auction::max_tied`].
    cap: usize,
    /// Each robot's group.
    group: Vec<usize>,
    /// Each group's size.
    size: Vec<usize>,
}

/// The cheap filters of one transfer round, in the order they are cheapest.
pub(super) struct PairFilter<'a> {
    sc: &'a Scenario,
    sched: &'a Schedule,
    /// [`super::TransferScope::Touched`]: only pairs with a robot of `touched`.
    scoped: bool,
    touched: &'a [bool],
    /// [`Auction::max_tied`] with the schedule's [`tie_groups`].
    ties: Option<TieCap>,
    boxes: Option<PlanBoxes>,
}

impl<'a> PairFilter<'a> {
    /// The filters for `sched` as it is now.
    pub fn new(
        sc: &'a Scenario,
        sched: &'a Schedule,
        scoped: bool,
        touched: &'a [bool],
        max_tied: Option<usize>,
    ) -> Self {
        PairFilter {
            sc,
            sched,
            scoped,
            touched,
            ties: max_tied.map(|cap| {
                let (group, size) = tie_groups(sched);
                TieCap { cap, group, size }
            }),
            boxes: PlanBoxes::of(sc, sched),
        }
    }

    /// Whether a hand-over between r and s would keep the tie groups within bounds.
    pub fn tied_ok(&self, r: RobotIdx, s: RobotIdx) -> bool {
        self.ties.as_ref().is_none_or(|t| {
            let (a, b) = (t.group[r], t.group[s]);
            a == b || t.size[a] + t.size[b] <= t.cap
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
        let far = self
            .boxes
            .as_ref()
            .is_some_and(|b| b.far(s, held.pts, budget));
        !far && within_budget(self.sc, self.sched, s, held.ends)
    }
}
