//! Li & Lim-style PDPTW instances of any size ([`generate`]), written in the Li & Lim text
//! format so `baton import lilim` and `baton bench lilim` read them like the published set.
//!
//! Li & Lim (2001) made their instances from VRPTW ones (Solomon's for 100 tasks, Gehring &
//! Homberger's for 200 to 1000): solve the VRPTW, then pair the customers of each route at
//! random, the one visited first becoming the pickup (its demand) and the other the delivery
//! (the demand negated), keeping locations, windows and service times. The larger VRPTW files
//! are not in this repository, so [`generate`] makes the VRPTW side too, route first:
//!
//! 1. **Customers** (`tasks` of them) on a square whose side grows with the square root of
//!    the count (100 for 100 tasks: the density of Solomon's), depot at the centre. Class R:
//!    uniform; C: around `tasks / 10` centres (normal, σ = 3 % of the side); RC: half each.
//!    Demands 1–30; service time 10 (90 for C, as Solomon's).
//! 2. **Routes**, the "VRPTW solution": customers swept by angle around the depot and cut into
//!    routes of an even number of customers, each visited in nearest-neighbour order, a route
//!    closed when one more customer would break the capacity or the horizon.
//! 3. **Windows** around each customer's arrival time in its route (so the routes stay
//!    feasible), of a random width: short for series 1, wide for series 2 (scaled with the
//!    side), clipped to the horizon.
//! 4. **Pairing** (Li & Lim's rule): each route's customers shuffled and paired two by two; in a
//!    pair the one the route visits first is the pickup. A route's load never exceeds its
//!    customers' total demand, so the routes remain a feasible PDPTW solution: their count and
//!    length are returned as the [`Reference`] a planner can be measured against.
//!
//! Vehicles K = tasks / 4 (25 for 100 tasks, as in Li & Lim's files; more if the generating
//! routes need more); capacity 200 for series 1,
//! 700 (C) or 1000 (R, RC) for series 2; horizon 230 (R1, RC1), 1236 (C1), 1000 (R2, RC2) and
//! 3390 (C2) times the side over 100. The same class, size and seed give the same file.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::fmt::Write;

/// Li & Lim's classes: customer layout (R random, C clustered, RC mixed) and series (1: short
/// horizon and windows, small capacity; 2: long, wide, large).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Class {
    /// Random, short horizon.
    R1,
    /// Random, long horizon.
    R2,
    /// Clustered, short horizon.
    C1,
    /// Clustered, long horizon.
    C2,
    /// Mixed, short horizon.
    RC1,
    /// Mixed, long horizon.
    RC2,
}

impl Class {
    /// Every class, in Li & Lim's file order.
    pub const ALL: [Class; 6] = [
        Class::C1,
        Class::C2,
        Class::R1,
        Class::R2,
        Class::RC1,
        Class::RC2,
    ];

    /// The file-name prefix (`lc1`, `lr2`, …).
    pub fn prefix(self) -> &'static str {
        match self {
            Class::R1 => "lr1",
            Class::R2 => "lr2",
            Class::C1 => "lc1",
            Class::C2 => "lc2",
            Class::RC1 => "lrc1",
            Class::RC2 => "lrc2",
        }
    }

    fn long(self) -> bool {
        matches!(self, Class::R2 | Class::C2 | Class::RC2)
    }

    fn clustered(self) -> bool {
        matches!(self, Class::C1 | Class::C2)
    }

    /// Solomon's horizon at side 100.
    fn horizon(self) -> f64 {
        match self {
            Class::R1 | Class::RC1 => 230.0,
            Class::C1 => 1236.0,
            Class::R2 | Class::RC2 => 1000.0,
            Class::C2 => 3390.0,
        }
    }

    fn capacity(self) -> u32 {
        match self {
            Class::C2 => 700,
            c if c.long() => 1000,
            _ => 200,
        }
    }
}

/// The generating routes: a feasible solution of the instance.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    /// Routes (vehicles used).
    pub vehicles: usize,
    /// Their total length.
    pub distance: f64,
}

/// A generated instance: the Li & Lim text and its generating solution.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The instance in Li & Lim's format (`K Q S`, then one line per task).
    pub text: String,
    /// The routes it was made from.
    pub reference: Reference,
}

/// One customer of the VRPTW side.
#[derive(Clone, Copy, Debug)]
struct Customer {
    x: f64,
    y: f64,
    demand: u32,
}

/// A Li & Lim-style instance of `class` with `tasks` tasks (rounded up to even, at least 2),
/// the same for the same arguments (see the module documentation for the rules).
pub fn generate(class: Class, tasks: usize, seed: u64) -> Generated {
    let n = tasks.max(2).div_ceil(2) * 2;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let side = 100.0 * (n as f64 / 100.0).sqrt();
    let centre = (side * 5.0).round() / 10.0;
    let depot = (centre, centre);
    let customers = place(class, n, side, &mut rng);
    let service = if class.clustered() { 90.0 } else { 10.0 };
    let horizon = class.horizon() * side / 100.0;
    let routes = sweep_routes(&customers, depot, service, horizon, class.capacity());
    let mut windows = vec![(0.0, 0.0); n];
    let mut distance = 0.0;
    for route in &routes {
        let (arrivals, length) = timed(route, &customers, depot, service);
        distance += length;
        for (&c, &a) in route.iter().zip(&arrivals) {
            let back = dist((customers[c].x, customers[c].y), depot);
            windows[c] = window(class, a, horizon - back - service, side, &mut rng);
        }
    }
    let pairs = pair_routes(&routes, &mut rng);
    let vehicles = (n / 4).max(routes.len());
    let text = write(
        (class, vehicles),
        &customers,
        depot,
        horizon,
        service,
        &windows,
        &pairs,
    );
    Generated {
        text,
        reference: Reference {
            vehicles: routes.len(),
            distance,
        },
    }
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

/// Step 1: the customers' places and demands.
fn place(class: Class, n: usize, side: f64, rng: &mut ChaCha8Rng) -> Vec<Customer> {
    let centres: Vec<(f64, f64)> = (0..(n / 10).max(1))
        .map(|_| {
            let m = 0.1 * side;
            (rng.gen_range(m..side - m), rng.gen_range(m..side - m))
        })
        .collect();
    (0..n)
        .map(|i| {
            let clustered = match class {
                Class::C1 | Class::C2 => true,
                Class::RC1 | Class::RC2 => i % 2 == 0,
                Class::R1 | Class::R2 => false,
            };
            let (x, y) = if clustered {
                let c = centres[rng.gen_range(0..centres.len())];
                (normal_near(c.0, side, rng), normal_near(c.1, side, rng))
            } else {
                (rng.gen_range(0.0..side), rng.gen_range(0.0..side))
            };
            Customer {
                x: (x * 10.0).round() / 10.0,
                y: (y * 10.0).round() / 10.0,
                demand: rng.gen_range(1..=30),
            }
        })
        .collect()
}

/// A coordinate near `c` (normal, σ = 3 % of the side, by Box–Muller), kept on the square.
fn normal_near(c: f64, side: f64, rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.gen_range(f64::EPSILON..1.0);
    let v: f64 = rng.gen();
    let z = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
    (c + 0.03 * side * z).clamp(0.0, side)
}

/// Step 2: routes by sweep, each in nearest-neighbour order, an even number of customers each
/// (the last may end odd only when the count is: it is even here).
fn sweep_routes(
    cs: &[Customer],
    depot: (f64, f64),
    service: f64,
    horizon: f64,
    capacity: u32,
) -> Vec<Vec<usize>> {
    let angle = |c: &Customer| (c.y - depot.1).atan2(c.x - depot.0);
    let mut order: Vec<usize> = (0..cs.len()).collect();
    order.sort_by(|&a, &b| angle(&cs[a]).total_cmp(&angle(&cs[b])).then(a.cmp(&b)));
    let mut routes = Vec::new();
    let mut i = 0;
    while i < order.len() {
        // Grow two customers at a time while the nearest-neighbour route still fits.
        let mut take = 2.min(order.len() - i);
        while i + take + 2 <= order.len() {
            let trial = nearest_neighbour(&order[i..i + take + 2], cs, depot);
            let load: u32 = trial.iter().map(|&c| cs[c].demand).sum();
            let (_, length) = timed(&trial, cs, depot, service);
            let busy = length + service * trial.len() as f64;
            if load > capacity || busy > horizon {
                break;
            }
            take += 2;
        }
        routes.push(nearest_neighbour(&order[i..i + take], cs, depot));
        i += take;
    }
    routes
}

/// `group` in nearest-neighbour order from the depot.
fn nearest_neighbour(group: &[usize], cs: &[Customer], depot: (f64, f64)) -> Vec<usize> {
    let mut left = group.to_vec();
    let mut at = depot;
    let mut out = Vec::with_capacity(left.len());
    while !left.is_empty() {
        let (k, _) = left
            .iter()
            .enumerate()
            .map(|(k, &c)| (k, dist(at, (cs[c].x, cs[c].y))))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .expect("not empty");
        let c = left.remove(k);
        at = (cs[c].x, cs[c].y);
        out.push(c);
    }
    out
}

/// Arrival time at each customer of `route` (leaving the depot at 0, no waiting) and the
/// route's length, depot to depot.
fn timed(route: &[usize], cs: &[Customer], depot: (f64, f64), service: f64) -> (Vec<f64>, f64) {
    let mut t = 0.0;
    let mut length = 0.0;
    let mut at = depot;
    let mut arrivals = Vec::with_capacity(route.len());
    for &c in route {
        let p = (cs[c].x, cs[c].y);
        let d = dist(at, p);
        length += d;
        t += d;
        arrivals.push(t);
        t += service;
        at = p;
    }
    (arrivals, length + dist(at, depot))
}

/// Step 3: a window around arrival `a`, short (series 1) or wide (series 2), within
/// `[0, latest]`. Ends are whole numbers and still contain `a`.
fn window(class: Class, a: f64, latest: f64, side: f64, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let scale = side / 100.0;
    let width = if class.long() {
        rng.gen_range(60.0..300.0) * scale
    } else {
        rng.gen_range(10.0..60.0) * scale
    };
    let before = width * rng.gen::<f64>();
    let lo = (a - before).max(0.0).floor();
    let hi = (a + width - before).min(latest.max(a)).ceil();
    (lo, hi.max(a.ceil()))
}

/// Step 4: each route's customers paired at random, (pickup, delivery) by visiting order.
fn pair_routes(routes: &[Vec<usize>], rng: &mut ChaCha8Rng) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for route in routes {
        let mut shuffled = route.clone();
        shuffled.shuffle(rng);
        let pos = |c: usize| route.iter().position(|&x| x == c).expect("on the route");
        for two in shuffled.chunks_exact(2) {
            let (a, b) = (two[0], two[1]);
            pairs.push(if pos(a) < pos(b) { (a, b) } else { (b, a) });
        }
    }
    pairs
}

/// The instance text: task ids 1… in customer order, the depot 0.
fn write(
    (class, k): (Class, usize),
    cs: &[Customer],
    depot: (f64, f64),
    horizon: f64,
    service: f64,
    windows: &[(f64, f64)],
    pairs: &[(usize, usize)],
) -> String {
    let mut partner = vec![(0usize, 0usize, 0i64); cs.len()];
    for &(p, d) in pairs {
        let q = cs[p].demand as i64;
        partner[p] = (0, d + 1, q);
        partner[d] = (p + 1, 0, -q);
    }
    let mut out = format!("{k}\t{}\t1\n", class.capacity());
    let h = horizon.ceil();
    let _ = writeln!(out, "0\t{}\t{}\t0\t0\t{h}\t0\t0\t0", depot.0, depot.1);
    for (i, c) in cs.iter().enumerate() {
        let (pick, del, q) = partner[i];
        let (lo, hi) = windows[i];
        let _ = writeln!(
            out,
            "{}\t{}\t{}\t{q}\t{lo}\t{hi}\t{service}\t{pick}\t{del}",
            i + 1,
            c.x,
            c.y
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_instance_and_sizes_as_asked() {
        for class in Class::ALL {
            let a = generate(class, 40, 7);
            let b = generate(class, 40, 7);
            assert_eq!(a.text, b.text);
            // Header, depot, 40 tasks.
            assert_eq!(a.text.lines().count(), 42, "{class:?}");
            assert!(a.reference.vehicles >= 1 && a.reference.vehicles <= 10);
        }
        assert_ne!(
            generate(Class::R1, 40, 1).text,
            generate(Class::R1, 40, 2).text
        );
    }

    /// The generating routes are a feasible solution, so the planner serves every item of a
    /// generated instance within its hard windows, with no more vehicles than K, and the
    /// checker accepts the plan.
    #[test]
    fn generated_instances_import_and_are_solved() {
        for class in Class::ALL {
            let g = generate(class, 60, 3);
            let sc = crate::lilim::import(&g.text).expect("a valid Li & Lim file");
            assert_eq!(sc.items.len(), 30, "{class:?}");
            let out = crate::bench::run(&sc, false);
            assert!(out.solved(), "{class:?}: {out:?}");
            assert!(out.vehicles <= sc.robots.len());
        }
    }
}
