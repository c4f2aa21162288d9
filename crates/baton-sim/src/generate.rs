//! Scenario generators.
//!
//! [`paper_grid`] is the large simulated problem of the paper (Section VI-B): a 30×30 grid of
//! blocks, 80 robots with stations, r_C = 3, r_B = 5, one block per minute, soft windows,
//! K_late = 50, 1 per block, 4 per transfer (zero duration), windows of 10 minutes starting
//! uniformly in [0, 5/4·|M|], each request known 30 minutes before its window (or at 0), and
//! start/end and pickup/dropoff pairs at least 5 blocks apart.

use baton::map::{GridMap, Map, NodeId};
use baton::model::{Item, Params, Robot, Scenario, TransferChooser, WindowKind};
use baton::units::{Dist, Time};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::Arc;

/// Parameters of the paper's grid scenario; [`GridSpec::paper`] has the paper's values.
#[derive(Clone, Debug, PartialEq)]
pub struct GridSpec {
    /// Blocks across and up.
    pub size: u32,
    /// Number of robots.
    pub robots: usize,
    /// Number of items.
    pub items: usize,
    /// Robot capacity r_C.
    pub capacity: u32,
    /// Transfer budget r_B in blocks.
    pub budget: f64,
    /// Blocks per minute.
    pub speed: f64,
    /// Window length m_E − m_S in minutes.
    pub window: f64,
    /// How long before m_S a request is known, in minutes.
    pub notice: f64,
    /// Least distance between paired points (robot start/end, item pickup/dropoff), in blocks.
    pub min_separation: u32,
    /// Window kind.
    pub windows: WindowKind,
    /// Transfer-point chooser.
    pub chooser: TransferChooser,
}

impl GridSpec {
    /// The paper's experiment with `items` items and `robots` robots.
    pub fn paper(items: usize, robots: usize) -> Self {
        GridSpec {
            size: 30,
            robots,
            items,
            capacity: 3,
            budget: 5.0,
            speed: 1.0,
            window: 10.0,
            notice: 30.0,
            min_separation: 5,
            windows: WindowKind::Soft,
            chooser: TransferChooser::Paper,
        }
    }
}

fn pair(rng: &mut ChaCha8Rng, g: &GridMap, min_sep: u32) -> (NodeId, NodeId) {
    let n = g.len() as u32;
    loop {
        let a = rng.gen_range(0..n);
        let b = rng.gen_range(0..n);
        if g.dist(a, b).0 >= min_sep as f64 * g.block() {
            return (a, b);
        }
    }
}

/// A random scenario of the paper's kind, the same for the same spec and seed.
pub fn paper_grid(spec: &GridSpec, seed: u64) -> Scenario {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let g = GridMap::new(spec.size, spec.size, 1.0);
    let robots = (0..spec.robots)
        .map(|i| {
            let (start, end) = pair(&mut rng, &g, spec.min_separation);
            Robot {
                id: format!("r{i}"),
                start,
                end: Some(end),
                capacity: spec.capacity,
                speed: spec.speed,
                budget: Dist(spec.budget),
                available_from: Time::ZERO,
                end_latest: None,
                carrying: Vec::new(),
            }
        })
        .collect();
    let horizon = 1.25 * spec.items as f64;
    let items = (0..spec.items)
        .map(|i| {
            let (pickup, dropoff) = pair(&mut rng, &g, spec.min_separation);
            let start = rng.gen_range(0.0..=horizon);
            Item {
                release: Time((start - spec.notice).max(0.0)),
                ..Item::new(
                    format!("m{i}"),
                    pickup,
                    dropoff,
                    Time(start),
                    Time(start + spec.window),
                )
            }
        })
        .collect();
    Scenario {
        map: Arc::new(g),
        transfer_points: None,
        stations: Vec::new(),
        // The paper's costs (the defaults) with the spec's window kind and chooser.
        params: Params {
            windows: spec.windows,
            chooser: spec.chooser,
            ..Params::default()
        },
        robots,
        items,
    }
}

/// A cost no schedule can beat: every robot drives from its start to its station, and every
/// item is at least as late as its direct trip at the fastest speed makes it:
/// Σ_r d(start, end)·distance_cost + K_late · Σ_m max(0, d(pickup, dropoff)/speed − (m_E − m_S)).
pub fn lower_bound(sc: &Scenario) -> f64 {
    let map = &*sc.map;
    let p = &sc.params;
    let vmax = sc.robots.iter().map(|r| r.speed).fold(0.0, f64::max);
    let drive: f64 = sc
        .robots
        .iter()
        .map(|r| r.end.map_or(0.0, |e| map.dist(r.start, e).0))
        .sum();
    let late: f64 = sc
        .items
        .iter()
        .enumerate()
        .filter(|(m, _)| sc.window_kind(*m) == WindowKind::Soft)
        .map(|(_, it)| {
            (map.dist(it.pickup, it.dropoff).0 / vmax - (it.latest - it.earliest).0).max(0.0)
        })
        .sum();
    drive * p.distance_cost + p.k_late * late
}
