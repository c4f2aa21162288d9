//! # baton-mip: the paper's earlier scheduler as an exact baseline
//!
//! Before the auction, the CoBots were scheduled by solving a mixed integer program at every
//! request (Coltin & Veloso, Section I): optimal, transfer-free, and practical only for a few
//! robots and items. This crate builds that MIP for Baton's model — robots' starts and ends,
//! capacity in item sizes, hard windows or soft windows with linear lateness, items already
//! aboard (they stay with their robot) — and solves it with HiGHS. It is what tells how far the
//! auction is from the best possible on small cases, and where the exact approach stops.
//!
//! Under hard windows the objective is lexicographic: the most items served first (the rest are
//! rejected), then the least cost — two solves, the second with the first's count fixed, so no
//! big-M weight has to dominate the cost. Optimality is claimed only when HiGHS proves it with a
//! relative gap of 0. The solver returns routes only: the schedule's times, loads and cost are
//! recomputed by Baton's temporal network ([`baton::stn`]), so solver tolerances never reach a
//! plan, and Baton's independent checker ([`baton::check`]) can judge it like any other.
//!
//! ## Why HiGHS, through the `highs` crate
//! HiGHS is an open-source (MIT) MIP solver competitive with the best free ones, and the `highs`
//! crate builds it from source (cmake; its bindings need libclang), so nothing is downloaded at
//! build or run time. Pure-Rust alternatives (`good_lp`'s microlp backend, `minilp`) have no
//! branch-and-bound strong enough for routing models; CBC and SCIP bindings need system libraries
//! we would have to install everywhere. The cost is a cold build of about eight minutes, which is
//! why this crate sits behind the CLI's `mip` feature and nothing else in the workspace needs it.
//!
//! ## Layout
//! - [`instance`]: the robots as they stand ([`RobotView`]), the items to place ([`ItemTask`]),
//!   and the nodes and pruned arcs of the formulation ([`Instance`]).
//! - [`model`]: the formulation as a HiGHS row problem, and reading routes off a solution.
//! - [`solve`]: the two stages, the time limit, [`Status`] and [`Solved`] (gap, bound, time).
//! - [`plan`]: routes into a Baton [`Schedule`], timed by Baton's network.
//! - [`online`]: [`MipReplanner`], re-solving at every request inside Baton's online planner
//!   (and so inside the simulator), as the paper's earlier system did.
//! - [`held`]: time limits held by the caller, since HiGHS overruns short ones
//!   ([`solve_within_limit`], and the replanner's solves).
//!
//! ## Example
//! ```
//! use baton::check::check;
//! use baton::format::{plan_file, read_scenario};
//! use baton_mip::{solve, MipOptions, Status};
//!
//! let sc = read_scenario(r#"{
//!   "format": "baton-scenario/1",
//!   "map": { "kind": "grid", "width": 4, "height": 4, "block": 1 },
//!   "params": { "windows": "hard", "distance_cost": 1 },
//!   "robots": [
//!     { "id": "r1", "start": "0,0", "capacity": 1, "speed": 1, "budget": 0 },
//!     { "id": "r2", "start": "4,4", "capacity": 1, "speed": 1, "budget": 0 }
//!   ],
//!   "items": [
//!     { "id": "a", "pickup": "1,0", "dropoff": "3,0", "earliest": 0, "latest": 20, "release": 0 },
//!     { "id": "b", "pickup": "4,3", "dropoff": "4,1", "earliest": 0, "latest": 20, "release": 0 }
//!   ]
//! }"#).unwrap();
//! let out = solve(&sc, &MipOptions::default()).unwrap();
//! assert_eq!(out.solved.status, Status::Optimal);
//! let sched = out.schedule.unwrap();
//! assert_eq!(sched.cost().0, 3.0 + 3.0); // each robot takes the item beside it
//! assert!(check(&sc, &plan_file(&sc, &sched)).is_valid());
//! ```
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod held;
pub mod instance;
pub mod model;
pub mod online;
pub mod plan;
pub mod solve;

pub use instance::{Instance, ItemTask, RobotView};
pub use online::{MipReplanner, SolveRecord};
pub use plan::{apply_routes, routes_of};
pub use solve::{solve_instance, MipOptions, Solved, Status};

use baton::model::{Scenario, WindowKind};
use baton::schedule::Schedule;
use baton::stn::{refresh_all, Stn};

/// Why a solve could not produce an answer.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MipError {
    /// The robots or items handed to the MIP are inconsistent (field and reason).
    #[error("MIP input: {0}")]
    Input(String),
    /// HiGHS failed, or returned something that is not a set of routes.
    #[error("MIP solver: {0}")]
    Solver(String),
    /// The routes break a hard bound in Baton's own timing.
    #[error("MIP plan: {0}")]
    Infeasible(String),
}

/// Why the MIP rejects an item.
pub const REJECTED: &str = "not in the optimal plan: no plan within the hard windows serves more \
                            items with this one than without it";

/// An offline solve and its schedule.
#[derive(Clone, Debug)]
pub struct MipPlan {
    /// What the solver found.
    pub solved: Solved,
    /// The plan, timed by Baton's network (`None` when no plan was found: infeasible, or out of
    /// time before a first incumbent).
    pub schedule: Option<Schedule>,
}

/// Plans every item of a scenario at once, as of time 0 (each robot at its start, with what it
/// carries). Hard-window items, and items too big for every robot, may be rejected; soft-window
/// items must all be served.
///
/// # Errors
/// See [`MipError`].
pub fn solve(sc: &Scenario, opts: &MipOptions) -> Result<MipPlan, MipError> {
    let robots: Vec<RobotView> = (0..sc.robots.len())
        .map(|r| RobotView::of_scenario(sc, r))
        .collect();
    let aboard: Vec<usize> = robots.iter().flat_map(|r| r.carried.clone()).collect();
    let max_cap = sc.robots.iter().map(|r| r.capacity).max().unwrap_or(0);
    let tasks: Vec<ItemTask> = (0..sc.items.len())
        .filter(|m| !aboard.contains(m))
        .map(|m| ItemTask {
            item: m,
            optional: sc.window_kind(m) == WindowKind::Hard || sc.items[m].size > max_cap,
        })
        .collect();
    let start = opts.warm_start.then(|| {
        let no_transfers = baton::auction::AuctionOptions {
            transfers: false,
            joint: false,
            ..baton::auction::AuctionOptions::default()
        };
        baton::auction::solve(sc, no_transfers).0
    });
    // The start's cost bounds the optimum only when it serves every item.
    let upper = start
        .as_ref()
        .filter(|s| s.rejected.is_empty())
        .map(|s| s.cost().0);
    let inst = Instance::new(sc, robots, tasks, upper)?;
    let start = start.as_ref().and_then(|s| plan::routes_of(&inst, s));
    let solved = solve_instance(sc, &inst, opts, start.as_deref())?;
    let schedule = match solved.routes {
        Some(_) => {
            let mut sched = Schedule::empty(sc);
            refresh_all(sc, &mut sched, &mut Stn::default())
                .map_err(|e| MipError::Infeasible(format!("empty plans: {e:?}")))?;
            apply_routes(sc, &mut sched, &inst, &solved, REJECTED)?;
            Some(sched)
        }
        None => None,
    };
    Ok(MipPlan { solved, schedule })
}

/// [`solve`] with its time limit held: the solve runs on a worker thread (see [`held`]) and
/// this returns by [`held::answer_by`] the limit, `Ok(None)` when HiGHS had not returned by
/// then (the worker runs on until it does, its result dropped). Without a limit it is
/// [`solve`]. A caller answering without the solve has the warm start to fall back on: the
/// auction's transfer-free plan, which the solve would never have returned worse.
///
/// # Errors
/// Those of [`solve`], when it returned in time.
pub fn solve_within_limit(sc: &Scenario, opts: &MipOptions) -> Result<Option<MipPlan>, MipError> {
    let (sc2, opts2) = (sc.clone(), *opts);
    match held::within_limit(opts.time_limit, &held::Busy::new(), move || {
        solve(&sc2, &opts2)
    }) {
        Some(out) => out.map(Some),
        None => Ok(None),
    }
}
