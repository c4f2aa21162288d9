//! Where the plans go ([`LegIndex`]): robots bucketed by the cells of a uniform grid that their
//! plans' legs pass through, so that a transfer round asks, for an item in custody, only the
//! robots whose plans come near it, instead of every robot of the fleet.
//!
//! **Why it finds every robot the budget admits.** The budget test ([`within_budget`]) admits a
//! joining robot s when, for one end x of the item's portion, some leg a → b of s's plan has
//! `dist_to_leg(x, a, b) ≤ budget(s)` (or, for a plan with no leg, its one place is that close
//! to x). On the maps the index serves, grids (L1) and point sets (L2), every shortest path
//! from a to b stays in the axis-aligned box of a and b, and the distance from x to anything in
//! that box is at least the Chebyshev (L∞) distance from x to the box: the same facts
//! [`super::filters::PlanBoxes`] rests on. A robot is registered in every cell that its legs'
//! boxes meet; a query for x with radius ρ, the largest budget of the fleet, returns every
//! robot registered in a cell that meets the square of half-side ρ around x. A leg within ρ of
//! x has its box within L∞ distance ρ of x, so the box meets the square, and some cell lies in
//! both. The index thus returns a superset of the robots the budget admits, and the exact
//! filters then decide as before: the bids, their order and the outcome are those of the full
//! scan (`tests/transfers.rs` compares the two on random scenarios).
//!
//! **Kept up to date by plan version.** Each robot's registration remembers the plan's route
//! version (it changes whenever the actions after the Start do) and the cell its Start was in;
//! a round re-registers only the robots where either changed. The items a robot carries ride
//! along with its Start, so the legs that moved are those from the Start through them to the
//! first place after, whose box meets the cells that the cells of its corners decide: while the
//! Start stays in its cell the registration is exactly the one a fresh one would make (a robot
//! driving on schedule, or standing still as the clock moves its times). A plan whose carried
//! items are not at its Start ([`super::filters::start_place`]) is keyed by its version too.
//!
//! [`within_budget`]: crate::transfer::within_budget

use super::cache::RobotMarks;
use super::filters::{map_identity, start_place};
use crate::map::MapKind;
use crate::model::{RobotIdx, Scenario};
use crate::schedule::{Action, Schedule};
use crate::tol;

/// Most cells the index uses (the cell side grows on maps large for the budget).
const MAX_CELLS: usize = 1 << 16;

/// Robots by the cells their plans' legs pass through (see the module docs).
///
/// A robot registered again leaves its old entries in place: each entry carries the
/// generation of the registration that made it, a query skips entries of an older
/// generation, and the stale entries are swept out of every cell once they outnumber the live
/// ones ([`LegIndex::sweep`]). Re-registering a robot then costs its new cells only, not a
/// search of every cell it was in (at 1000 robots a cell holds a few hundred of them). Before
/// a robot's generation wraps (after 2³² registrations), a sweep drops all its entries, so
/// no stale entry ever carries a generation its robot has again.
#[derive(Clone, Debug, Default)]
pub(super) struct LegIndex {
    /// The geometry it was built for; `None` until built, or on maps it cannot serve.
    grid: Option<Cells>,
    /// Each cell's entries: a robot and the generation of the registration that put it there.
    cells: Vec<Vec<(u32, u32)>>,
    /// Each robot's registration: what it came from ([`Key`]).
    reg: Vec<Option<Key>>,
    /// Each robot's current generation.
    gen: Vec<u32>,
    /// How many cells each robot's current registration holds.
    held: Vec<u32>,
    /// Entries of current registrations, and entries left by older ones.
    live: usize,
    stale: usize,
    /// Each robot's plan version when last looked at (the key is not looked at again until
    /// it changes).
    looked: Vec<u64>,
    /// The robots the current query has returned (to return each robot once).
    seen: RobotMarks,
    /// A buffer of cells, kept between calls.
    buf: Vec<u32>,
    /// The map's bounding box, with the map it was read from ([`MapExtent`]).
    extent: Option<MapExtent>,
}

/// The bounding box `(x0, x1, y0, y1)` of a map's nodes, remembered with the map's address and
/// node count so that it is not read again node by node for every round. The box only places
/// the index's cells: any placement answers correctly (a leg's box and a query's square that
/// meet have a point in common, and that point's cell, clamped to the grid, is in both
/// covers), so a map replaced by another at the same address costs at most efficiency.
#[derive(Clone, Copy, Debug, PartialEq)]
struct MapExtent {
    map: usize,
    nodes: usize,
    bbox: (f64, f64, f64, f64),
}

impl MapExtent {
    /// `known` when it was read from `sc`'s map, else the map's box read afresh.
    fn of(sc: &Scenario, known: Option<MapExtent>) -> MapExtent {
        let (map, nodes) = map_identity(sc);
        if let Some(k) = known.filter(|k| k.map == map && k.nodes == nodes) {
            return k;
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for v in 0..nodes {
            let (x, y) = sc.map.coords(v as u32);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        MapExtent {
            map,
            nodes,
            bbox: (x0, x1, y0, y1),
        }
    }
}

/// What a registration depends on: the plan's route version (everything after its Start and
/// the items it carries) and the cell of its Start's place; with carried items elsewhere than
/// the Start, the plan's version too (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Key {
    route_version: u64,
    start_cell: Option<u32>,
    carried_apart: Option<u64>,
}

/// A uniform grid over the map's coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cells {
    x0: f64,
    y0: f64,
    side: f64,
    nx: usize,
    ny: usize,
    /// Query radius: the largest budget of the fleet.
    radius: f64,
    /// The scenario's map and fleet size it was built for.
    nodes: usize,
    robots: usize,
}

impl Cells {
    /// The grid for `sc`, or `None` on a map whose shortest paths leave their legs' boxes
    /// (graphs) or with an unbounded budget (every robot may join anywhere).
    fn of(sc: &Scenario, extent: &mut Option<MapExtent>) -> Option<Cells> {
        if sc.map.kind() == MapKind::Graph {
            return None;
        }
        let radius = sc.robots.iter().map(|r| r.budget.0).fold(0.0_f64, f64::max);
        let radius = radius * (1.0 + tol::TIGHT) + tol::TIGHT;
        let n = sc.map.len();
        if !radius.is_finite() || n == 0 {
            return None;
        }
        let known = MapExtent::of(sc, *extent);
        *extent = Some(known);
        let (x0, x1, y0, y1) = known.bbox;
        let (w, h) = ((x1 - x0).max(0.0), (y1 - y0).max(0.0));
        let fit = (w * h / MAX_CELLS as f64).sqrt();
        let side = (2.0 * radius).max(fit).max(tol::TIGHT);
        let count = |len: f64| ((len / side).floor() as usize + 1).min(MAX_CELLS);
        let (nx, ny) = (count(w), count(h));
        Some(Cells {
            x0,
            y0,
            side,
            nx,
            ny: ny.min(MAX_CELLS / nx).max(1),
            radius,
            nodes: n,
            robots: sc.robots.len(),
        })
    }

    /// The cell of node `n`.
    fn cell_of(&self, sc: &Scenario, n: crate::map::NodeId) -> u32 {
        let (x, y) = sc.map.coords(n);
        (self.at(y, self.y0, self.ny) * self.nx + self.at(x, self.x0, self.nx)) as u32
    }

    /// The cell column or row of coordinate `v` (clamped to the grid).
    fn at(&self, v: f64, origin: f64, count: usize) -> usize {
        (((v - origin) / self.side).floor().max(0.0) as usize).min(count - 1)
    }

    /// The cells meeting the box `[x0, x1] × [y0, y1]`, pushed onto `out`.
    fn cover(&self, (x0, x1, y0, y1): (f64, f64, f64, f64), out: &mut Vec<u32>) {
        let (i0, i1) = (self.at(x0, self.x0, self.nx), self.at(x1, self.x0, self.nx));
        let (j0, j1) = (self.at(y0, self.y0, self.ny), self.at(y1, self.y0, self.ny));
        for j in j0..=j1 {
            for i in i0..=i1 {
                out.push((j * self.nx + i) as u32);
            }
        }
    }
}

/// The boxes of a plan's legs, as the budget test sees them: every pair of consecutive actions
/// with places, or, when there is none, the first place alone.
fn leg_boxes<'a>(
    sc: &'a Scenario,
    actions: &'a [Action],
) -> impl Iterator<Item = (f64, f64, f64, f64)> + 'a {
    let legs = || {
        actions
            .windows(2)
            .filter_map(|w| Some((w[0].loc?, w[1].loc?)))
    };
    let lone = if legs().next().is_none() {
        actions.iter().find_map(|a| a.loc).map(|a| (a, a))
    } else {
        None
    };
    legs().chain(lone).map(|(a, b)| {
        let ((ax, ay), (bx, by)) = (sc.map.coords(a), sc.map.coords(b));
        (ax.min(bx), ax.max(bx), ay.min(by), ay.max(by))
    })
}

impl LegIndex {
    /// Brings the index up to date with `sched` (re-registering the robots whose plans
    /// changed); returns whether it can answer queries on this scenario.
    pub fn update(&mut self, sc: &Scenario, sched: &Schedule) -> bool {
        let want = Cells::of(sc, &mut self.extent);
        let robots = sched.plans.len();
        if want != self.grid || self.reg.len() != robots {
            self.grid = want;
            self.cells = vec![Vec::new(); want.map_or(0, |g| g.nx * g.ny)];
            self.reg = vec![None; robots];
            self.gen = vec![0; robots];
            self.held = vec![0; robots];
            (self.live, self.stale) = (0, 0);
            self.looked = vec![u64::MAX; robots];
        }
        let Some(g) = self.grid else {
            return false;
        };
        let mut cells = std::mem::take(&mut self.buf);
        for (r, plan) in sched.plans.iter().enumerate() {
            if std::mem::replace(&mut self.looked[r], plan.version) == plan.version {
                continue;
            }
            let key = Key {
                route_version: plan.route_version,
                start_cell: plan
                    .actions
                    .first()
                    .and_then(|a| a.loc)
                    .map(|n| g.cell_of(sc, n)),
                carried_apart: start_place(plan).is_none().then_some(plan.version),
            };
            if self.reg[r] == Some(key) {
                continue;
            }
            // The old entries stay where they are, of an older generation now.
            let old = std::mem::replace(&mut self.held[r], 0) as usize;
            (self.live, self.stale) = (self.live - old, self.stale + old);
            if self.gen[r] == u32::MAX {
                // About to wrap: every entry of r goes, so that none carries a generation r
                // will be given again.
                self.sweep(Some(r));
            }
            self.gen[r] = self.gen[r].wrapping_add(1);
            cells.clear();
            for b in leg_boxes(sc, &plan.actions) {
                g.cover(b, &mut cells);
            }
            cells.sort_unstable();
            cells.dedup();
            for &c in &cells {
                self.cells[c as usize].push((r as u32, self.gen[r]));
            }
            self.held[r] = cells.len() as u32;
            self.live += cells.len();
            self.reg[r] = Some(key);
        }
        self.buf = cells;
        if self.stale > self.live.max(1024) {
            self.sweep(None);
        }
        true
    }

    /// Drops every entry of an older registration from the cells, and every entry of robot
    /// `all_of` (whose current registration has just been counted stale).
    fn sweep(&mut self, all_of: Option<RobotIdx>) {
        let gen = &self.gen;
        for cell in &mut self.cells {
            cell.retain(|&(r, g)| gen[r as usize] == g && Some(r as usize) != all_of);
        }
        self.stale = 0;
    }

    /// The robots whose plans may come within the largest budget of one of `pts`, in robot
    /// order, into `out` (see the module docs: a superset of those the budget admits). Only
    /// after [`LegIndex::update`] said it can answer.
    pub fn near(&mut self, pts: &[Option<(f64, f64)>; 2], out: &mut Vec<RobotIdx>) {
        let rho = self.grid.map_or(0.0, |g| g.radius);
        self.near_within(pts, rho, out);
    }

    /// Every robot with a leg box within L∞ distance `rho` of one of `pts` (and perhaps a few
    /// more: those in the same cells), in robot order, into `out`. A robot not returned has
    /// every leg box, and so every place of its plan, further than `rho` from each point.
    fn near_within(&mut self, pts: &[Option<(f64, f64)>; 2], rho: f64, out: &mut Vec<RobotIdx>) {
        out.clear();
        let Some(g) = self.grid else { return };
        self.seen.begin(self.gen.len());
        let mut cells = std::mem::take(&mut self.buf);
        cells.clear();
        for &(x, y) in pts.iter().flatten() {
            g.cover((x - rho, x + rho, y - rho, y + rho), &mut cells);
        }
        for &c in &cells {
            for &(r, gen) in &self.cells[c as usize] {
                let r = r as usize;
                if self.gen[r] == gen && !self.seen.marked(r) {
                    self.seen.mark(r);
                    out.push(r);
                }
            }
        }
        self.buf = cells;
        out.sort_unstable();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robots_registered_again_are_found_as_a_fresh_index_finds_them() {
        // Robots jump about a 40 × 40 grid and change routes, one at a time, thousands of
        // times: the kept index (old entries left in place, swept now and then) answers every
        // query as an index built afresh on the same plans does, its stale entries stay
        // bounded, and a robot whose generation wraps keeps no entry of an older one.
        use crate::map::GridMap;
        use crate::model::{Params, Robot};
        use crate::units::{Dist, Time};
        let w = 40;
        let robot = |i: usize| Robot {
            id: format!("r{i}"),
            start: (i * 97 % ((w + 1) * (w + 1))) as u32,
            end: None,
            capacity: 2,
            speed: 1.0,
            budget: Dist(2.0),
            available_from: Time::ZERO,
            end_latest: None,
            carrying: Vec::new(),
            zone: None,
        };
        let sc = Scenario {
            map: std::sync::Arc::new(GridMap::new(w as u32, w as u32, 1.0)),
            transfer_points: None,
            stations: Vec::new(),
            params: Params::default(),
            robots: (0..6).map(robot).collect(),
            items: Vec::new(),
        };
        let mut sched = Schedule::empty(&sc);
        let mut kept = LegIndex::default();
        let mut rnd = crate::auction::cache::test_rng(11);
        let nodes = sc.map.len();
        // Robot 0 starts near the end of its generations, so that they wrap during the test.
        assert!(kept.update(&sc, &sched));
        kept.gen[0] = u32::MAX - 2;
        for cell in &mut kept.cells {
            for e in cell.iter_mut().filter(|e| e.0 == 0) {
                e.1 = u32::MAX - 2;
            }
        }
        let (mut swept, mut wrapped) = (false, false);
        for step in 0..4000 {
            let r = rnd(sc.robots.len());
            let plan = &mut sched.plans[r];
            if step % 3 == 0 {
                // A new route: the plan's last place moves (a refreshed new plan's route
                // version grows).
                let last = plan.actions.len() - 1;
                plan.actions[last].loc = Some(rnd(nodes) as u32);
                plan.route_version += 1;
            } else {
                plan.actions[0].loc = Some(rnd(nodes) as u32);
            }
            plan.version += 1;
            plan.tail_version += 1;
            assert!(kept.update(&sc, &sched));
            swept |= kept.stale == 0 && step > 0;
            if r == 0 && kept.gen[0] == 0 {
                // Wrapped: only the new registration's entries of robot 0 are left.
                let left = kept.cells.iter().flatten().filter(|e| e.0 == 0);
                assert!(left.clone().all(|e| e.1 == 0));
                assert_eq!(left.count(), kept.held[0] as usize);
                wrapped = true;
            }
            assert!(kept.stale <= kept.live.max(1024), "stale entries unbounded");
            if step % 50 == 0 {
                answers_as_a_fresh_index(&sc, &sched, &mut kept, &mut rnd);
            }
        }
        assert!(swept, "no sweep ran");
        assert!(wrapped, "robot 0's generation did not wrap");
    }

    /// Asserts that `kept` answers 20 queries at random pairs of nodes as an index built afresh
    /// on `sched` does.
    fn answers_as_a_fresh_index(
        sc: &Scenario,
        sched: &Schedule,
        kept: &mut LegIndex,
        rnd: &mut impl FnMut(usize) -> usize,
    ) {
        let mut fresh = LegIndex::default();
        assert!(fresh.update(sc, sched));
        let nodes = sc.map.len();
        for _ in 0..20 {
            let p = sc.map.coords(rnd(nodes) as u32);
            let q = sc.map.coords(rnd(nodes) as u32);
            let pts = [Some(p), Some(q)];
            let (mut a, mut b) = (Vec::new(), Vec::new());
            kept.near(&pts, &mut a);
            fresh.near(&pts, &mut b);
            assert_eq!(a, b, "points {pts:?}");
        }
    }

    #[test]
    fn cells_cover_a_box_and_clamp_to_the_grid() {
        let g = Cells {
            x0: 0.0,
            y0: 0.0,
            side: 10.0,
            nx: 3,
            ny: 3,
            radius: 5.0,
            nodes: 0,
            robots: 0,
        };
        let mut out = Vec::new();
        g.cover((5.0, 15.0, -4.0, 3.0), &mut out);
        assert_eq!(out, [0, 1]);
        out.clear();
        g.cover((-100.0, 100.0, 25.0, 99.0), &mut out);
        assert_eq!(out, [6, 7, 8]);
    }
    #[test]
    fn any_placement_of_the_cells_finds_every_box_that_meets_the_square() {
        // The soundness of a stale `MapExtent`: with the grid placed anywhere (here off the
        // points entirely, clamping everything to its edge cells, and in the middle of them),
        // a leg box that meets a query square shares a cell with it.
        let mut seed = 7u64;
        let mut rnd = |hi: f64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * hi
        };
        for (x0, y0) in [(500.0, -300.0), (20.0, 30.0)] {
            let g = Cells {
                x0,
                y0,
                side: 7.0,
                nx: 9,
                ny: 6,
                radius: 5.0,
                nodes: 0,
                robots: 0,
            };
            for _ in 0..2000 {
                let (ax, ay, bx, by) = (rnd(100.0), rnd(100.0), rnd(100.0), rnd(100.0));
                let leg = (ax.min(bx), ax.max(bx), ay.min(by), ay.max(by));
                let (qx, qy, rho) = (rnd(100.0), rnd(100.0), rnd(20.0));
                let square = (qx - rho, qx + rho, qy - rho, qy + rho);
                let meets = leg.0 <= square.1
                    && square.0 <= leg.1
                    && leg.2 <= square.3
                    && square.2 <= leg.3;
                let (mut a, mut b) = (Vec::new(), Vec::new());
                g.cover(leg, &mut a);
                g.cover(square, &mut b);
                let shared = a.iter().any(|c| b.contains(c));
                assert!(
                    !meets || shared,
                    "{leg:?} meets {square:?} in no common cell"
                );
            }
        }
    }
}
