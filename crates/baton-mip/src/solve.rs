//! Running HiGHS on the formulation: the two lexicographic stages, the time limit shared by
//! both, and what came of it ([`Solved`]).
//!
//! Optimality is claimed only with HiGHS's relative gap set to 0 and its status `Optimal` in
//! every stage that ran. The routes are all this returns from the solver; times and costs are
//! recomputed from them by [`crate::plan`], so the solver's tolerances never reach a plan.

use crate::instance::Instance;
use crate::model::{build, routes, start_values, Stage};
use crate::MipError;
use baton::model::Scenario;
use highs::{HighsModelStatus, HighsSolutionStatus, Sense};
use std::fmt;
use std::time::Instant;

/// Settings of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MipOptions {
    /// Wall-clock seconds for the whole solve (both stages); `None`: no limit.
    pub time_limit: Option<f64>,
    /// Threads HiGHS may use (the machine is shared: 1 by default).
    pub threads: u32,
    /// Start HiGHS from the auction's transfer-free plan, so a solve stopped by the time limit
    /// still has a plan at least that good.
    pub warm_start: bool,
}

impl Default for MipOptions {
    fn default() -> Self {
        MipOptions {
            time_limit: None,
            threads: 1,
            warm_start: true,
        }
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Proved optimal with relative gap 0 (both stages under hard windows).
    Optimal,
    /// Stopped by the time limit: the best plan found so far, if any, and its gap.
    TimeLimit,
    /// No plan exists (an item that must be served cannot be).
    Infeasible,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Status::Optimal => "optimal",
            Status::TimeLimit => "time limit",
            Status::Infeasible => "infeasible",
        })
    }
}

/// What a solve found.
#[derive(Clone, Debug, PartialEq)]
pub struct Solved {
    /// How it ended.
    pub status: Status,
    /// The stage it ended in.
    pub stage: Stage,
    /// Each robot's route as node indices of the instance (Start … End), when a plan was found.
    pub routes: Option<Vec<Vec<usize>>>,
    /// Items rejected by that plan (task indices).
    pub rejected: Vec<usize>,
    /// Objective of the incumbent in the stage it ended in, as the solver computed it.
    pub objective: Option<f64>,
    /// Proved lower bound on that stage's objective.
    pub bound: f64,
    /// Relative gap `(objective − bound) / |objective|` (0 when both are 0); `None` without an
    /// incumbent.
    pub gap: Option<f64>,
    /// Wall-clock seconds of both stages.
    pub seconds: f64,
    /// Binary and continuous columns of the model.
    pub columns: usize,
    /// Rows of the model.
    pub rows: usize,
}

impl Solved {
    /// True when the plan is proved optimal.
    pub fn is_optimal(&self) -> bool {
        self.status == Status::Optimal
    }
}

struct StageResult {
    status: HighsModelStatus,
    has_solution: bool,
    cols: Vec<f64>,
    objective: f64,
    bound: f64,
    columns: usize,
    rows: usize,
}

fn run_stage(
    sc: &Scenario,
    inst: &Instance,
    stage: Stage,
    opts: &MipOptions,
    seconds: Option<f64>,
    warm: Option<&[Vec<usize>]>,
) -> Result<(StageResult, crate::model::Built), MipError> {
    let built = build(sc, inst, stage);
    let warm = warm.and_then(|routes| start_values(sc, inst, &built, routes));
    let columns = built.problem.num_cols();
    let rows = built.problem.num_rows();
    let mut model = built.problem.clone().optimise(Sense::Minimise);
    model.make_quiet();
    let set = |model: &mut highs::Model, name: &str, v: f64| {
        model
            .try_set_option(name, v)
            .map_err(|_| MipError::Solver(format!("HiGHS refused option {name} = {v}")))
    };
    set(&mut model, "mip_rel_gap", 0.0)?;
    set(&mut model, "mip_abs_gap", 0.0)?;
    if let Some(s) = seconds {
        set(&mut model, "time_limit", s.max(0.0))?;
    }
    model
        .try_set_option("threads", opts.threads.max(1) as i32)
        .map_err(|_| MipError::Solver("HiGHS refused option threads".into()))?;
    if let Some(w) = &warm {
        // A start the solver rejects only costs time, never correctness.
        let _ = model.try_set_solution(Some(w), None, None, None);
    }
    let solved = model
        .try_solve()
        .map_err(|e| MipError::Solver(format!("HiGHS failed to run: {e:?}")))?;
    let status = solved.status();
    let has_solution = solved.primal_solution_status() == HighsSolutionStatus::Feasible;
    let cols = if has_solution {
        solved.get_solution().columns().to_vec()
    } else {
        Vec::new()
    };
    let objective = solved.objective_value() + built.offset;
    let bound = solved
        .double_info_value(c"mip_dual_bound")
        .unwrap_or(f64::NEG_INFINITY)
        + built.offset;
    Ok((
        StageResult {
            status,
            has_solution,
            cols,
            objective,
            bound,
            columns,
            rows,
        },
        built,
    ))
}

/// Relative gap of an incumbent to the bound. A difference within 1e-7 of the objective is the
/// LP's round-off (HiGHS's feasibility tolerance is 1e-6), not a gap, and counts as 0.
fn gap(objective: f64, bound: f64) -> f64 {
    let diff = (objective - bound).max(0.0);
    if diff <= 1e-7 * objective.abs().max(1.0) {
        0.0
    } else if objective.abs() < 1e-12 {
        f64::INFINITY
    } else {
        diff / objective.abs()
    }
}

/// Solves an instance: fewest rejections first (only when some item is optional), then least
/// cost with that many rejections. `start`, when given, is a plan's routes (node indices, see
/// [`crate::plan::routes_of`]) HiGHS starts from (ignored when they do not fit the model).
///
/// # Errors
/// [`MipError::Solver`] when HiGHS fails to run or returns an unexpected status, or returns
/// arcs that do not form routes.
pub fn solve_instance(
    sc: &Scenario,
    inst: &Instance,
    opts: &MipOptions,
    start: Option<&[Vec<usize>]>,
) -> Result<Solved, MipError> {
    let started = Instant::now();
    let left = |started: &Instant| opts.time_limit.map(|l| l - started.elapsed().as_secs_f64());
    let any_optional = inst.tasks.iter().any(|t| t.optional);
    let mut max_rejected = 0;
    let mut warm: Option<Vec<Vec<usize>>> = start.map(<[Vec<usize>]>::to_vec);
    // A start that serves every item already attains the first stage's optimum (no rejection),
    // provided the model accepts it as a solution.
    let start_serves_all = warm.as_deref().is_some_and(|routes| {
        let visited: Vec<usize> = routes.iter().flatten().copied().collect();
        (0..inst.tasks.len()).all(|j| visited.contains(&(2 * inst.k() + 2 * j)))
    }) && {
        let probe = build(sc, inst, Stage::Cost(0));
        warm.as_deref()
            .and_then(|r| start_values(sc, inst, &probe, r))
            .is_some()
    };
    if any_optional && !start_serves_all {
        let (r, built) = run_stage(
            sc,
            inst,
            Stage::Served,
            opts,
            left(&started),
            warm.as_deref(),
        )?;
        if let Some(s) = finish(inst, Stage::Served, &r, &built, &started)? {
            return Ok(s);
        }
        max_rejected = r.objective.round().max(0.0) as usize;
        // The first stage's plan serves the most items: the second starts from it.
        warm = Some(routes(inst, &built.x, &r.cols).map_err(MipError::Solver)?);
    }
    let stage = Stage::Cost(max_rejected);
    let (r, built) = run_stage(sc, inst, stage, opts, left(&started), warm.as_deref())?;
    match finish(inst, stage, &r, &built, &started)? {
        Some(s) => Ok(s),
        None => {
            let routes = routes(inst, &built.x, &r.cols).map_err(MipError::Solver)?;
            Ok(Solved {
                status: Status::Optimal,
                stage,
                routes: Some(routes),
                rejected: rejected(&built, &r.cols),
                objective: Some(r.objective),
                bound: r.bound,
                gap: Some(gap(r.objective, r.bound)),
                seconds: started.elapsed().as_secs_f64(),
                columns: r.columns,
                rows: r.rows,
            })
        }
    }
}

fn rejected(built: &crate::model::Built, cols: &[f64]) -> Vec<usize> {
    built
        .u
        .iter()
        .enumerate()
        .filter(|(_, c)| c.is_some_and(|c| cols[c.index()] > 0.5))
        .map(|(j, _)| j)
        .collect()
}

/// `Some` when the solve ends at this stage (infeasible or out of time), `None` when the stage
/// was solved to optimality and the next may run.
fn finish(
    inst: &Instance,
    stage: Stage,
    r: &StageResult,
    built: &crate::model::Built,
    started: &Instant,
) -> Result<Option<Solved>, MipError> {
    let base = |status| Solved {
        status,
        stage,
        routes: None,
        rejected: Vec::new(),
        objective: None,
        bound: r.bound,
        gap: None,
        seconds: started.elapsed().as_secs_f64(),
        columns: r.columns,
        rows: r.rows,
    };
    match r.status {
        HighsModelStatus::Optimal if r.has_solution => Ok(None),
        HighsModelStatus::Infeasible => Ok(Some(base(Status::Infeasible))),
        HighsModelStatus::ReachedTimeLimit
        | HighsModelStatus::ReachedInterrupt
        | HighsModelStatus::ReachedIterationLimit => {
            let mut s = base(Status::TimeLimit);
            if r.has_solution {
                s.routes = Some(routes(inst, &built.x, &r.cols).map_err(MipError::Solver)?);
                s.rejected = rejected(built, &r.cols);
                s.objective = Some(r.objective);
                s.gap = Some(gap(r.objective, r.bound));
            }
            Ok(Some(s))
        }
        other => Err(MipError::Solver(format!(
            "HiGHS ended with status {other:?}"
        ))),
    }
}
