//! Scenario generators.
//!
//! [`paper_grid`] is the large simulated problem of the paper (Section VI-B): a 30×30 grid of
//! blocks, 80 robots with stations, r_C = 3, r_B = 5, one block per minute, soft windows,
//! K_late = 50, 1 per block, 4 per transfer (zero duration), windows of 10 minutes starting
//! uniformly in [0, 5/4·|M|], each request known 30 minutes before its window (or at 0), and
//! start/end and pickup/dropoff pairs at least 5 blocks apart.
//!
//! The paper's window can be read two ways ([`WindowReading`]); the same seed draws the same
//! robots, places and window starts under both, so the readings compare paired. [`lower_bound`]
//! fits both: it starts each item's trip no earlier than the item can be picked up.

/// The bound moved to its own module; kept here for its users.
pub use crate::bound::lower_bound;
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
    /// What the window bounds: the whole trip (the default) or the delivery alone.
    pub reading: WindowReading,
}

/// How the paper's window is read. Section VI-B: "Each item is given a small time window of ten
/// minutes for delivery. This is a very tight window: for some items it is not even physically
/// possible to deliver the item in time. [...] The scheduler is informed of each request half an
/// hour before the time window begins (or immediately if the start of the window falls within
/// the first half hour)."
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WindowReading {
    /// The window [m_S, m_S + 10] holds the whole trip: pickup no earlier than m_S, delivery
    /// by m_S + 10 (Baton's reading since the first experiment).
    #[default]
    PickupAndDelivery,
    /// The window holds the delivery alone: the item may be picked up once it is requested
    /// (`earliest` = `release` = max(0, m_S − notice)) and is delivered within [m_S, m_S + 10]
    /// (`dropoff_earliest` = m_S, `latest` = m_S + 10).
    Delivery,
}

impl WindowReading {
    /// The name on the command line and in `results.csv`.
    pub fn name(self) -> &'static str {
        match self {
            WindowReading::PickupAndDelivery => "pickup-and-delivery",
            WindowReading::Delivery => "delivery",
        }
    }

    /// The item with window start `start` under this reading, known `notice` before it.
    fn item(self, id: String, trip: (NodeId, NodeId), start: f64, spec: &GridSpec) -> Item {
        let release = Time((start - spec.notice).max(0.0));
        let latest = Time(start + spec.window);
        match self {
            WindowReading::PickupAndDelivery => Item {
                release,
                ..Item::new(id, trip.0, trip.1, Time(start), latest)
            },
            WindowReading::Delivery => Item {
                release,
                dropoff_earliest: Some(Time(start)),
                ..Item::new(id, trip.0, trip.1, release, latest)
            },
        }
    }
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
            reading: WindowReading::PickupAndDelivery,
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
                zone: None,
            }
        })
        .collect();
    let horizon = 1.25 * spec.items as f64;
    let items = (0..spec.items)
        .map(|i| {
            let trip = pair(&mut rng, &g, spec.min_separation);
            let start = rng.gen_range(0.0..=horizon);
            spec.reading.item(format!("m{i}"), trip, start, spec)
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
