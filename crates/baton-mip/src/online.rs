//! The MIP inside Baton's online planner: [`MipReplanner`] answers each request by re-solving
//! every item not yet picked up, as the paper's earlier system did (Section I). Items aboard stay
//! with their robot; items accepted earlier must stay served (only the new one may be rejected,
//! under hard windows), so an answer once given holds.
//!
//! It plugs into [`baton::online::Planner::set_replanner`], and so into the simulator
//! (`baton_sim::sim::simulate_with`): robots drive the MIP's plans exactly as they drive the
//! auction's, and the executed history is checked the same way. A schedule the MIP cannot model
//! (a transfer or a return left by the auction's fault handling) is declined, and the auction
//! plans that request instead.
//!
//! **The time limit holds per request.** Each solve runs on a worker thread and is waited for
//! until [`crate::held::answer_by`] the limit; past it the request is declined (the auction
//! plans it, so the answer comes within the budget) and the worker is left to finish, its
//! result dropped. While it runs, later requests are declined at once rather than start a
//! second solve beside it ([`crate::held`]: no pile-up). Both show in the run's records.

use crate::held::{within_limit, Busy};
use crate::instance::{Instance, ItemTask, RobotView};
use crate::plan::{apply_routes, routes_of};
use crate::solve::{solve_instance, MipOptions, Status};
use crate::REJECTED;
use baton::auction::{Auction, AuctionOptions};
use baton::model::{ItemIdx, Scenario, WindowKind};
use baton::online::Replanner;
use baton::schedule::{ActionKind, Rejection, Schedule};
use baton::units::Time;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// One re-solve, for the run's report.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveRecord {
    /// The request that triggered it.
    pub item: ItemIdx,
    /// Simulated time of the request (the earliest Start of the robots).
    pub at: Time,
    /// Items placed in the solve (the new one and those not yet picked up).
    pub items: usize,
    /// How the solve ended; `None` when the request was declined (see the module docs, and
    /// `declined`).
    pub status: Option<Status>,
    /// Why the request was declined (the auction planned it), when it was.
    pub declined: Option<String>,
    /// Relative gap of the plan used.
    pub gap: Option<f64>,
    /// Wall-clock seconds of the solve (of waiting for it, when it had not returned).
    pub seconds: f64,
    /// Wall-clock seconds from the request to the replanner's answer (the model built, the
    /// warm start planned, the solve, its routes applied; the auction's own planning of a
    /// declined request comes after).
    pub answered_in: f64,
}

/// Re-solves the MIP at every request (see the module docs).
#[derive(Debug, Default)]
pub struct MipReplanner {
    opts: MipOptions,
    log: Mutex<Vec<SolveRecord>>,
    /// Held by a solve still running past its limit (see the module docs).
    busy: Busy,
}

impl SolveRecord {
    /// Whether the request was left to the auction because of the time limit: its solve had
    /// not returned by then, or an earlier one still ran past it (see the module docs).
    pub fn past_limit(&self) -> bool {
        self.declined
            .as_deref()
            .is_some_and(|w| w == PAST_LIMIT || w == PAST_LIMIT_RUNNING)
    }
}

impl MipReplanner {
    /// A replanner whose every solve has these options (the time limit is per request).
    pub fn new(opts: MipOptions) -> MipReplanner {
        MipReplanner {
            opts,
            log: Mutex::new(Vec::new()),
            busy: Busy::new(),
        }
    }

    /// The solves so far, in request order.
    pub fn records(&self) -> Vec<SolveRecord> {
        self.log.lock().map(|l| l.clone()).unwrap_or_default()
    }

    fn record(&self, r: SolveRecord) {
        if let Ok(mut l) = self.log.lock() {
            l.push(r);
        }
    }
}

impl Replanner for MipReplanner {
    fn replan(
        &self,
        sc: &Scenario,
        sched: &mut Schedule,
        m: ItemIdx,
    ) -> Result<Vec<Rejection>, String> {
        let at = sched
            .plans
            .iter()
            .filter(|p| p.active)
            .map(|p| p.start_time)
            .fold(Time::INFINITY, Time::min);
        let started = Instant::now();
        let declined = |why: String| {
            let waited = started.elapsed().as_secs_f64();
            self.record(SolveRecord {
                item: m,
                at,
                items: 0,
                status: None,
                declined: Some(why.clone()),
                gap: None,
                seconds: waited,
                answered_in: waited,
            });
            Err(why)
        };
        if self.busy.held() {
            return declined(PAST_LIMIT_RUNNING.to_string());
        }
        let (robots, tasks) = match what_the_mip_sees(sc, sched, m) {
            Ok(seen) => seen,
            Err(why) => return declined(why),
        };
        let n = tasks.len();
        let start = self.opts.warm_start.then(|| warm_start(sc, sched, m));
        let upper = start
            .as_ref()
            .filter(|(_, all)| *all)
            .map(|(s, _)| active_cost(s));
        let inst = Instance::new(sc, robots, tasks, upper).map_err(|e| e.to_string())?;
        let start = start.as_ref().and_then(|(s, _)| routes_of(&inst, s));
        let inst = Arc::new(inst);
        let (sc2, inst2, opts) = (sc.clone(), inst.clone(), self.opts);
        let solve = move || solve_instance(&sc2, &inst2, &opts, start.as_deref());
        let Some(solved) = within_limit(self.opts.time_limit, &self.busy, solve) else {
            return declined(PAST_LIMIT.to_string());
        };
        let solved = solved.map_err(|e| e.to_string())?;
        let out = match solved.routes {
            None => Err(format!("no plan: {}", solved.status)),
            Some(_) => apply_routes(sc, sched, &inst, &solved, REJECTED).map_err(|e| e.to_string()),
        };
        self.record(SolveRecord {
            item: m,
            at,
            items: n,
            status: Some(solved.status),
            declined: None,
            gap: solved.gap,
            seconds: solved.seconds,
            answered_in: started.elapsed().as_secs_f64(),
        });
        out
    }
}

/// The robots (active ones, as they stand) and the items (every one planned and not yet
/// picked up, then `m`) of one re-solve; why the schedule is declined when the MIP cannot
/// model it (a transfer or a return, an inactive robot still planning an item, a plan
/// without a Start).
fn what_the_mip_sees(
    sc: &Scenario,
    sched: &Schedule,
    m: ItemIdx,
) -> Result<(Vec<RobotView>, Vec<ItemTask>), String> {
    let mut robots = Vec::new();
    let mut tasks = Vec::new();
    for p in &sched.plans {
        for a in &p.actions {
            if a.kind.is_transfer() || a.kind == ActionKind::Return {
                return Err(format!("robot {} has a {:?}", p.robot, a.kind));
            }
            if a.kind == ActionKind::Retrieve && !a.carried {
                if !p.active {
                    return Err(format!("an inactive robot plans item {:?}", a.item));
                }
                if let Some(i) = a.item {
                    tasks.push(ItemTask {
                        item: i,
                        optional: false,
                    });
                }
            }
        }
        if !p.active {
            continue;
        }
        let Some(start) = p.actions.first().and_then(|a| a.loc) else {
            return Err(format!("robot {}'s plan has no Start", p.robot));
        };
        robots.push(RobotView {
            robot: p.robot,
            start,
            start_time: p.start_time,
            carried: p
                .actions
                .iter()
                .filter(|a| a.carried)
                .filter_map(|a| a.item)
                .collect(),
        });
    }
    let max_cap = robots
        .iter()
        .map(|r| sc.robots[r.robot].capacity)
        .max()
        .unwrap_or(0);
    tasks.push(ItemTask {
        item: m,
        optional: sc.window_kind(m) == WindowKind::Hard || sc.items[m].size > max_cap,
    });
    Ok((robots, tasks))
}

/// The solve's start: the schedule as it stands with `m` inserted by the transfer-free
/// auction, and whether every item is served in it (only then does its cost bound the
/// optimum).
fn warm_start(sc: &Scenario, sched: &Schedule, m: ItemIdx) -> (Schedule, bool) {
    let mut s = sched.clone();
    let mut auction = Auction::new(AuctionOptions {
        transfers: false,
        joint: false,
        ..AuctionOptions::default()
    });
    let rejected = auction.run(sc, &mut s, &mut vec![m]);
    (s, rejected.is_empty())
}

/// Why a request was declined when its solve had not returned by the limit.
pub const PAST_LIMIT: &str =
    "time limit: HiGHS had not returned (it checks its limit only between steps); the auction \
     planned this request";

/// Why a request was declined while an earlier solve still ran past its limit.
pub const PAST_LIMIT_RUNNING: &str =
    "an earlier solve is still running past its time limit; the auction planned this request";

/// Cost of the active robots' plans (the ones the MIP re-plans).
fn active_cost(s: &Schedule) -> f64 {
    s.plans.iter().filter(|p| p.active).map(|p| p.cost.0).sum()
}
