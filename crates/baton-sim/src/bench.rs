//! Benchmarks on public instances: what the instance readers ([`crate::lilim`], [`crate::pdpt`])
//! share, and runs of the planner on imported instances measured against published results.
//!
//! - [`ImportError`]: every problem of an instance file at once, each with its line, a stable
//!   [`code`], the cause and what to do (the text formats have lines, not field paths).
//! - [`BestKnown`] and [`Published`]: the reference tables (`best-known.csv` of Li & Lim,
//!   `best-published.csv` of the PDPT sets), read by [`read_best_known`] and [`read_published`].
//! - [`run`]: one offline auction on a scenario, re-verified by the independent checker
//!   ([`baton::check::check`]), as an [`Outcome`]; [`run_lilim`] and [`run_pdpt`] wrap it per
//!   benchmark; [`par_map`] runs many instances on a thread pool.
//! - [`lilim_table`], [`lilim_csv`], [`pdpt_table`], [`pdpt_csv`]: what `baton bench` prints
//!   and writes.

use baton::auction::{solve, AuctionOptions};
use baton::check::check;
use baton::format::{plan_file, write_scenario};
use baton::improve::{self, Budget, ImproveOptions};
use baton::model::Scenario;
use std::collections::HashMap;
use std::fmt::{self, Write};
use std::time::Instant;

/// The codes a [`Problem`] can carry; tools may match on them, so they never change meaning.
pub mod code {
    /// A line has fewer columns than its kind needs.
    pub const MISSING_FIELD: &str = "missing_field";
    /// A line has more columns than its kind allows.
    pub const EXTRA_FIELD: &str = "extra_field";
    /// A column is not a (finite, or where required whole) number.
    pub const NOT_A_NUMBER: &str = "not_a_number";
    /// A number of the right type outside what the column allows.
    pub const INVALID_VALUE: &str = "invalid_value";
    /// A time window that closes before it opens (or a delivery due before its pickup opens).
    pub const INVERTED_WINDOW: &str = "inverted_window";
    /// A task or node id used twice.
    pub const DUPLICATE_ID: &str = "duplicate_id";
    /// A reference to a task or node the file does not have, or one the file lacks.
    pub const UNKNOWN_TASK: &str = "unknown_task";
    /// A pickup and delivery that do not name each other or whose loads do not cancel.
    pub const BAD_PAIR: &str = "bad_pair";
    /// A load larger than every vehicle's capacity.
    pub const CANNOT_CARRY: &str = "cannot_carry";
    /// The file has no header or no tasks, or counts that do not match the header.
    pub const BAD_HEADER: &str = "bad_header";
    /// Something the file says that a `baton-scenario/1` cannot represent.
    pub const UNSUPPORTED: &str = "unsupported";
    /// The text is not YAML (the line and column say where it breaks).
    pub const NOT_YAML: &str = "not_yaml";
    /// A YAML node of the wrong kind (a sequence where a mapping belongs, text for a flag, …).
    pub const WRONG_TYPE: &str = "wrong_type";
}

/// One problem of an instance file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Problem {
    /// 1-based line number (0: the whole file).
    pub line: usize,
    /// One of [`code`].
    pub code: &'static str,
    /// What is wrong, quoting the offending value.
    pub reason: String,
    /// What to do about it.
    pub hint: String,
}

/// Every problem found in an instance file; the scenario is built only when there is none.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct ImportError {
    /// Which format the file was read as (`"Li & Lim PDPTW"`, …).
    pub format: &'static str,
    /// The problems, in line order.
    pub problems: Vec<Problem>,
}

impl ImportError {
    /// True when a problem with this code was found on this line.
    pub fn has(&self, code: &str, line: usize) -> bool {
        self.problems
            .iter()
            .any(|p| p.code == code && p.line == line)
    }
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(
            f,
            "not a valid {} file ({n} problem{}):",
            self.format,
            if n == 1 { "" } else { "s" }
        )?;
        for p in &self.problems {
            if p.line == 0 {
                write!(f, "\n  (file): [{}] {}", p.code, p.reason)?;
            } else {
                write!(f, "\n  line {}: [{}] {}", p.line, p.code, p.reason)?;
            }
            write!(f, "\n      hint: {}", p.hint)?;
        }
        Ok(())
    }
}

/// Collects the problems of one file.
#[derive(Debug)]
pub(crate) struct Problems {
    format: &'static str,
    list: Vec<Problem>,
}

impl Problems {
    pub(crate) fn new(format: &'static str) -> Self {
        Problems {
            format,
            list: Vec::new(),
        }
    }
    pub(crate) fn push(
        &mut self,
        line: usize,
        code: &'static str,
        reason: impl Into<String>,
        hint: impl Into<String>,
    ) {
        self.list.push(Problem {
            line,
            code,
            reason: reason.into(),
            hint: hint.into(),
        });
    }
    /// Problems so far (it only grows, so a caller can tell whether a line added one).
    pub(crate) fn len(&self) -> usize {
        self.list.len()
    }
    /// The problems so far as an error (for a file too broken to go on reading).
    pub(crate) fn into_error(mut self) -> ImportError {
        self.list.sort_by_key(|p| p.line);
        ImportError {
            format: self.format,
            problems: self.list,
        }
    }
    /// `Ok(value)` when nothing was wrong, else every problem in line order.
    pub(crate) fn finish<T>(self, value: impl FnOnce() -> T) -> Result<T, ImportError> {
        if self.list.is_empty() {
            Ok(value())
        } else {
            Err(self.into_error())
        }
    }
}

/// One non-blank line of a whitespace-separated file, split into columns.
#[derive(Clone, Debug)]
pub(crate) struct Row<'a> {
    /// 1-based line number.
    pub line: usize,
    pub cols: Vec<&'a str>,
}

/// The non-blank lines of `text` (any line ending), with their line numbers.
pub(crate) fn rows(text: &str) -> Vec<Row<'_>> {
    text.lines()
        .enumerate()
        .map(|(i, l)| Row {
            line: i + 1,
            cols: l.split_whitespace().collect(),
        })
        .filter(|r| !r.cols.is_empty())
        .collect()
}

impl Row<'_> {
    /// Checks the number of columns against `names`; false (and a problem) when it differs.
    pub(crate) fn arity(&self, names: &[&str], what: &str, ps: &mut Problems) -> bool {
        let n = self.cols.len();
        let expected = names.join(" ");
        if n < names.len() {
            ps.push(
                self.line,
                code::MISSING_FIELD,
                format!(
                    "{what} has {n} column{} but needs {}: `{expected}` (no `{}`)",
                    if n == 1 { "" } else { "s" },
                    names.len(),
                    names[n]
                ),
                format!("write the {} columns `{expected}`", names.len()),
            );
            false
        } else if n > names.len() {
            ps.push(
                self.line,
                code::EXTRA_FIELD,
                format!(
                    "{what} has {n} columns but takes {}: `{expected}` (extra `{}`)",
                    names.len(),
                    self.cols[names.len()]
                ),
                "remove the extra columns (or was a line break lost?)",
            );
            false
        } else {
            true
        }
    }

    /// Column `i` (named `name` in messages) as a finite number.
    pub(crate) fn num(&self, i: usize, name: &str, ps: &mut Problems) -> Option<f64> {
        let s = self.cols.get(i)?;
        match s.parse::<f64>() {
            Ok(x) if x.is_finite() => Some(x),
            _ => {
                ps.push(
                    self.line,
                    code::NOT_A_NUMBER,
                    format!("`{name}` is `{s}`, not a number"),
                    format!("write `{name}` as a finite decimal number"),
                );
                None
            }
        }
    }

    /// Column `i` as a whole number (`12` or `12.0`).
    pub(crate) fn whole(&self, i: usize, name: &str, ps: &mut Problems) -> Option<i64> {
        let s = self.cols.get(i)?;
        let x = s.parse::<f64>().ok().filter(|x| x.is_finite());
        match x {
            Some(x) if x.fract() == 0.0 && x.abs() < 9e15 => Some(x as i64),
            _ => {
                ps.push(
                    self.line,
                    code::NOT_A_NUMBER,
                    format!("`{name}` is `{s}`, not a whole number"),
                    format!("write `{name}` as a whole number"),
                );
                None
            }
        }
    }
}

/// A scenario as `baton-scenario/1` JSON with a top-level `"name"` (which readers ignore),
/// placed first so a reader of the file sees where it came from.
pub fn scenario_json(sc: &Scenario, name: &str) -> String {
    let body = write_scenario(sc);
    let quoted = serde_json::to_string(name).unwrap_or_else(|_| "\"\"".to_string());
    match body.strip_prefix("{\n") {
        Some(rest) => format!("{{\n  \"name\": {quoted},\n{rest}"),
        None => body,
    }
}

// ---------------------------------------------------------------------------------------------
// Reference tables

/// A best-known Li & Lim result: fewest vehicles, then the least distance with that many.
#[derive(Clone, Debug, PartialEq)]
pub struct BestKnown {
    /// Number of routes.
    pub vehicles: usize,
    /// Total distance.
    pub distance: f64,
}

/// A published PDPT result.
#[derive(Clone, Debug, PartialEq)]
pub struct Published {
    /// The best objective (total distance) reported, `None` when no model found a solution.
    pub objective: Option<f64>,
    /// True when some model proved it optimal.
    pub proven_optimal: bool,
    /// The model(s) that reported it.
    pub model: String,
}

/// Splits one CSV line into fields (double quotes around a field, `""` inside it).
fn csv_fields(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Reads a CSV table with a header naming at least `need`, calling `row` with each data line's
/// number and its fields looked up by column name.
fn read_table(
    text: &str,
    format: &'static str,
    need: &[&str],
    mut row: impl FnMut(usize, &dyn Fn(&str) -> String, &mut Problems),
) -> Result<(), ImportError> {
    let mut ps = Problems::new(format);
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        ps.push(
            0,
            code::BAD_HEADER,
            "the file is empty",
            "start with a header line",
        );
        return ps.finish(|| ());
    };
    let header = csv_fields(header);
    let col = |name: &str| header.iter().position(|h| h.trim() == name);
    let missing: Vec<&str> = need.iter().copied().filter(|n| col(n).is_none()).collect();
    if !missing.is_empty() {
        ps.push(
            1,
            code::BAD_HEADER,
            format!("the header lacks `{}`", missing.join("`, `")),
            format!("the header must name `{}`", need.join(",")),
        );
        return ps.finish(|| ());
    }
    for (i, line) in lines {
        let fields = csv_fields(line);
        let get = |name: &str| {
            col(name)
                .and_then(|c| fields.get(c))
                .map_or(String::new(), |s| s.trim().to_string())
        };
        row(i + 1, &get, &mut ps);
    }
    ps.finish(|| ())
}

/// Reads Li & Lim's `best-known.csv` (`instance,vehicles,distance,…`).
///
/// # Errors
/// Every malformed row, by line.
pub fn read_best_known(text: &str) -> Result<HashMap<String, BestKnown>, ImportError> {
    let mut out = HashMap::new();
    read_table(
        text,
        "best-known table",
        &["instance", "vehicles", "distance"],
        |line, get, ps| {
            let vehicles = get("vehicles").parse::<usize>();
            let distance = get("distance").parse::<f64>();
            match (vehicles, distance) {
                (Ok(vehicles), Ok(distance)) if distance.is_finite() => {
                    out.insert(get("instance"), BestKnown { vehicles, distance });
                }
                _ => ps.push(
                    line,
                    code::NOT_A_NUMBER,
                    format!(
                        "vehicles `{}` and distance `{}` must be a whole and a decimal number",
                        get("vehicles"),
                        get("distance")
                    ),
                    "fix the row",
                ),
            }
        },
    )?;
    Ok(out)
}

/// Reads the PDPT `best-published.csv` (`instance,set,objective,proven_optimal,…,model,…`);
/// an objective of `inf` or empty means no solution was reported.
///
/// # Errors
/// Every malformed row, by line.
pub fn read_published(text: &str) -> Result<HashMap<String, Published>, ImportError> {
    let mut out = HashMap::new();
    read_table(
        text,
        "published-results table",
        &["instance", "objective", "proven_optimal"],
        |line, get, ps| {
            let obj = get("objective");
            let objective = match obj.as_str() {
                "" | "inf" | "Inf" | "infeasible" => Ok(None),
                s => s.parse::<f64>().map(|x| x.is_finite().then_some(x)),
            };
            match objective {
                Ok(objective) => {
                    out.insert(
                        get("instance"),
                        Published {
                            objective,
                            proven_optimal: get("proven_optimal") == "yes",
                            model: get("model"),
                        },
                    );
                }
                Err(_) => ps.push(
                    line,
                    code::NOT_A_NUMBER,
                    format!("objective `{obj}` is not a number"),
                    "write a number, or `inf` when no solution is known",
                ),
            }
        },
    )?;
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Runs

/// One offline plan of a scenario, as the checker recomputed it from the plan's actions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Robots used.
    pub vehicles: usize,
    /// Total distance.
    pub distance: f64,
    /// Total cost under the scenario's parameters.
    pub cost: f64,
    /// Hand-overs.
    pub transfers: usize,
    /// Items the planner rejected (hard windows).
    pub rejected: usize,
    /// Rules the plan breaks (0: the checker accepts it).
    pub violations: usize,
    /// The first violation, for the report.
    pub first_violation: Option<String>,
    /// Planning time (the checker not included).
    pub seconds: f64,
}

impl Outcome {
    /// Every item planned and the plan checker-valid.
    pub fn solved(&self) -> bool {
        self.rejected == 0 && self.violations == 0
    }
}

/// Plans `sc` offline with the auction (with or without transfer and joint bids) and checks the
/// plan.
pub fn run(sc: &Scenario, transfers: bool) -> Outcome {
    run_improved(sc, transfers, None)
}

/// [`run`], then the schedule improver within `improve` (seed 1) when given; the seconds
/// include it.
pub fn run_improved(sc: &Scenario, transfers: bool, improve: Option<Budget>) -> Outcome {
    let opts = AuctionOptions {
        transfers,
        joint: transfers,
        cache: true,
        ..AuctionOptions::default()
    };
    let started = Instant::now();
    let (mut sched, _) = solve(sc, opts);
    if let Some(budget) = improve {
        let io = ImproveOptions {
            transfers,
            ..ImproveOptions::default()
        };
        improve::improve(sc, &mut sched, budget, io);
    }
    let seconds = started.elapsed().as_secs_f64();
    let plan = plan_file(sc, &sched);
    let report = check(sc, &plan);
    Outcome {
        vehicles: report.summary.robots_used,
        distance: report.summary.distance,
        cost: report.summary.cost,
        transfers: report.summary.transfers,
        rejected: plan.rejected.len(),
        violations: report.violations.len(),
        first_violation: report.violations.first().map(|v| v.to_string()),
        seconds,
    }
}

/// Runs `f` on every input on a pool of `jobs` threads, results in input order; `done` is
/// called (from the workers) after each one.
///
/// # Errors
/// When the thread pool cannot be built.
pub fn par_map<T: Sync, R: Send>(
    jobs: usize,
    inputs: &[T],
    f: impl Fn(&T) -> R + Sync,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<R>, rayon::ThreadPoolBuildError> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()?;
    Ok(pool.install(|| {
        inputs
            .par_iter()
            .map(|x| {
                let r = f(x);
                done();
                r
            })
            .collect()
    }))
}

/// One Li & Lim instance planned.
#[derive(Clone, Debug, PartialEq)]
pub struct LiLimResult {
    /// Instance name (`lc101`).
    pub instance: String,
    /// Fleet size K.
    pub fleet: usize,
    /// Pickup-and-delivery pairs.
    pub requests: usize,
    /// The plan.
    pub outcome: Outcome,
    /// The best-known result, when the table has the instance.
    pub best: Option<BestKnown>,
}

impl LiLimResult {
    /// Distance over the best-known distance, in percent (`None` without a best-known value).
    pub fn gap_pct(&self) -> Option<f64> {
        let b = self.best.as_ref()?;
        Some(100.0 * (self.outcome.distance - b.distance) / b.distance)
    }
    /// Every request served within hard windows by at most K robots, checker-valid.
    pub fn valid(&self) -> bool {
        self.outcome.solved() && self.outcome.vehicles <= self.fleet
    }
}

/// Plans a Li & Lim scenario (transfers off unless asked), improves it within `improve` when
/// given, and compares it with `best`.
pub fn run_lilim(
    instance: &str,
    sc: &Scenario,
    transfers: bool,
    best: Option<BestKnown>,
    improve: Option<Budget>,
) -> LiLimResult {
    LiLimResult {
        instance: instance.to_string(),
        fleet: sc.robots.len(),
        requests: sc.items.len(),
        outcome: run_improved(sc, transfers, improve),
        best,
    }
}

/// One PDPT instance planned with and without transfers.
#[derive(Clone, Debug, PartialEq)]
pub struct PdptResult {
    /// Instance name (the file name without `.txt`).
    pub instance: String,
    /// Group (the folder it came from).
    pub group: String,
    /// Requests.
    pub requests: usize,
    /// Vehicles.
    pub vehicles: usize,
    /// Transfer stations.
    pub stations: usize,
    /// Planned with transfer and joint bids.
    pub with: Outcome,
    /// Planned with insertions only.
    pub without: Outcome,
    /// The published result, when the table has the instance.
    pub best: Option<Published>,
}

impl PdptResult {
    /// Gap of an arm's cost over the published objective in percent, when both exist and the
    /// arm served every request.
    pub fn gap_pct(&self, o: &Outcome) -> Option<f64> {
        let best = self.best.as_ref()?.objective?;
        o.solved()
            .then(|| 100.0 * (o.cost - best) / best.max(f64::MIN_POSITIVE))
    }
}

/// Plans a PDPT scenario both ways (each improved within `improve` when given) and compares
/// with `best`.
pub fn run_pdpt(
    instance: &str,
    group: &str,
    sc: &Scenario,
    best: Option<Published>,
    improve: Option<Budget>,
) -> PdptResult {
    PdptResult {
        instance: instance.to_string(),
        group: group.to_string(),
        requests: sc.items.len(),
        vehicles: sc.robots.len(),
        stations: sc.transfer_points.as_ref().map_or(0, Vec::len),
        with: run_improved(sc, true, improve),
        without: run_improved(sc, false, improve),
        best,
    }
}

// ---------------------------------------------------------------------------------------------
// Tables and CSV

fn opt(x: Option<f64>, decimals: usize) -> String {
    x.map_or("–".to_string(), |x| format!("{x:.decimals$}"))
}

fn mean_max(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / xs.len() as f64;
    (mean, xs.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

fn validity(o: &Outcome) -> String {
    match (o.violations, o.rejected) {
        (0, 0) => "yes".to_string(),
        (0, r) => format!("{r} rejected"),
        (v, _) => format!("NO ({v} violations)"),
    }
}

/// The Li & Lim results as a Markdown table, then the summary: instances valid, vehicles
/// against best known, mean and max distance gap, total planning time.
pub fn lilim_table(rows: &[LiLimResult]) -> String {
    let mut out = String::from(
        "| instance | K | vehicles | best veh. | distance | best distance | gap % | seconds | valid |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    for r in rows {
        let o = &r.outcome;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {:.2} | {} | {} | {:.3} | {} |",
            r.instance,
            r.fleet,
            o.vehicles,
            r.best
                .as_ref()
                .map_or("–".to_string(), |b| b.vehicles.to_string()),
            o.distance,
            opt(r.best.as_ref().map(|b| b.distance), 2),
            opt(r.gap_pct(), 2),
            o.seconds,
            if r.valid() {
                "yes".to_string()
            } else {
                validity(o)
            },
        );
    }
    out.push('\n');
    out.push_str(&lilim_summary(rows));
    out
}

/// The summary lines under [`lilim_table`].
pub fn lilim_summary(rows: &[LiLimResult]) -> String {
    let valid = rows.iter().filter(|r| r.valid()).count();
    let with_best: Vec<&LiLimResult> = rows.iter().filter(|r| r.best.is_some()).collect();
    let cmp = |f: fn(usize, usize) -> bool| {
        with_best
            .iter()
            .filter(|r| {
                f(
                    r.outcome.vehicles,
                    r.best.as_ref().map_or(0, |b| b.vehicles),
                )
            })
            .count()
    };
    let gaps: Vec<f64> = rows.iter().filter_map(LiLimResult::gap_pct).collect();
    let (mean, max) = mean_max(&gaps);
    let extra: usize = with_best
        .iter()
        .map(|r| {
            r.outcome
                .vehicles
                .saturating_sub(r.best.as_ref().map_or(0, |b| b.vehicles))
        })
        .sum();
    let seconds: f64 = rows.iter().map(|r| r.outcome.seconds).sum();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "- instances: {}; all requests served within hard windows by at most K robots and \
         checker-valid: {valid}",
        rows.len()
    );
    let _ = writeln!(
        out,
        "- vehicles against best known ({} instances): equal {}, more {} ({extra} vehicles in \
         all), fewer {}",
        with_best.len(),
        cmp(|a, b| a == b),
        cmp(|a, b| a > b),
        cmp(|a, b| a < b)
    );
    let _ = writeln!(
        out,
        "- distance gap to best known: mean {mean:.2} %, max {max:.2} %"
    );
    let _ = writeln!(out, "- planning time: {seconds:.1} s in all");
    out
}

/// Columns of [`lilim_csv`].
pub const LILIM_CSV_HEADER: &str = "instance,fleet,requests,vehicles,distance,best_vehicles,\
best_distance,gap_pct,seconds,rejected,transfers,violations,valid";

/// One row per Li & Lim instance.
pub fn lilim_csv(rows: &[LiLimResult]) -> String {
    let mut out = format!("{LILIM_CSV_HEADER}\n");
    for r in rows {
        let o = &r.outcome;
        let _ = writeln!(
            out,
            "{},{},{},{},{:.4},{},{},{},{:.4},{},{},{},{}",
            r.instance,
            r.fleet,
            r.requests,
            o.vehicles,
            o.distance,
            r.best
                .as_ref()
                .map_or(String::new(), |b| b.vehicles.to_string()),
            r.best
                .as_ref()
                .map_or(String::new(), |b| format!("{:.4}", b.distance)),
            r.gap_pct().map_or(String::new(), |g| format!("{g:.4}")),
            o.seconds,
            o.rejected,
            o.transfers,
            o.violations,
            r.valid()
        );
    }
    out
}

/// The PDPT results folded per group, as a Markdown table: instances, solved with and without
/// transfers (every request served, checker-valid), instances only transfers solve, mean and max
/// gap to the published objective for each arm (over instances that arm solved and that have a
/// published value), mean transfers, and planning time.
pub fn pdpt_table(rows: &[PdptResult]) -> String {
    let mut groups: Vec<&str> = Vec::new();
    for r in rows {
        if !groups.contains(&r.group.as_str()) {
            groups.push(&r.group);
        }
    }
    let mut out = String::from(
        "| group | n | published | solved with | solved without | only with | \
         gap with % (mean / max) | gap without % (mean / max) | cost with / without | \
         transfers | seconds |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    let mut line = |name: &str, rs: &[&PdptResult]| {
        let solved = |f: fn(&PdptResult) -> &Outcome| rs.iter().filter(|r| f(r).solved()).count();
        let only = rs
            .iter()
            .filter(|r| r.with.solved() && !r.without.solved())
            .count();
        let published = rs
            .iter()
            .filter(|r| r.best.as_ref().is_some_and(|b| b.objective.is_some()))
            .count();
        let gaps = |f: fn(&PdptResult) -> &Outcome| {
            let g: Vec<f64> = rs.iter().filter_map(|r| r.gap_pct(f(r))).collect();
            let (mean, max) = mean_max(&g);
            format!(
                "{} / {}",
                opt(Some(mean).filter(|x| x.is_finite()), 2),
                opt(Some(max).filter(|x| x.is_finite()), 2)
            )
        };
        let both: Vec<f64> = rs
            .iter()
            .filter(|r| r.with.solved() && r.without.solved() && r.without.cost > 0.0)
            .map(|r| r.with.cost / r.without.cost)
            .collect();
        let transfers = rs.iter().map(|r| r.with.transfers as f64).sum::<f64>() / rs.len() as f64;
        let seconds: f64 = rs.iter().map(|r| r.with.seconds + r.without.seconds).sum();
        let _ = writeln!(
            out,
            "| {name} | {} | {published} | {} | {} | {only} | {} | {} | {} | {transfers:.2} | {seconds:.2} |",
            rs.len(),
            solved(|r| &r.with),
            solved(|r| &r.without),
            gaps(|r| &r.with),
            gaps(|r| &r.without),
            opt(Some(mean_max(&both).0).filter(|x| x.is_finite()), 3),
        );
    };
    for g in &groups {
        let rs: Vec<&PdptResult> = rows.iter().filter(|r| r.group == *g).collect();
        line(g, &rs);
    }
    if groups.len() > 1 {
        let all: Vec<&PdptResult> = rows.iter().collect();
        line("**all**", &all);
    }
    out
}

/// Columns of [`pdpt_csv`].
pub const PDPT_CSV_HEADER: &str = "instance,group,requests,vehicles,stations,published,\
proven_optimal,cost_with,transfers,rejected_with,violations_with,seconds_with,gap_with_pct,\
cost_without,rejected_without,violations_without,seconds_without,gap_without_pct";

/// One row per PDPT instance.
pub fn pdpt_csv(rows: &[PdptResult]) -> String {
    let mut out = format!("{PDPT_CSV_HEADER}\n");
    let g = |x: Option<f64>| x.map_or(String::new(), |g| format!("{g:.4}"));
    for r in rows {
        let (w, wo) = (&r.with, &r.without);
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{},{:.4},{},{},{},{:.4},{},{:.4},{},{},{:.4},{}",
            r.instance,
            r.group,
            r.requests,
            r.vehicles,
            r.stations,
            g(r.best.as_ref().and_then(|b| b.objective)),
            r.best.as_ref().is_some_and(|b| b.proven_optimal),
            w.cost,
            w.transfers,
            w.rejected,
            w.violations,
            w.seconds,
            g(r.gap_pct(w)),
            wo.cost,
            wo.rejected,
            wo.violations,
            wo.seconds,
            g(r.gap_pct(wo)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_keep_quoted_commas() {
        assert_eq!(
            csv_fields(r#"lc101,10,828.9,"a, ""b"" c""#),
            vec!["lc101", "10", "828.9", r#"a, "b" c"#]
        );
    }

    #[test]
    fn best_known_rows_are_read_and_bad_rows_named() {
        let t = "instance,vehicles,distance,source\nlc101,10,828.9369,\"x, y\"\n";
        let b = read_best_known(t).unwrap();
        assert_eq!(b["lc101"].vehicles, 10);
        let err = read_best_known("instance,vehicles,distance\nlc101,ten,1\n").unwrap_err();
        assert!(err.has(code::NOT_A_NUMBER, 2), "{err}");
        let err = read_best_known("instance,distance\n").unwrap_err();
        assert!(err.has(code::BAD_HEADER, 1), "{err}");
    }

    #[test]
    fn published_rows_allow_no_solution() {
        let t = "instance,set,objective,proven_optimal,reported_gap,model,source\n\
                 a,PDPT,512.79,yes,0,Lyu,\"s\"\nb,PDPT,inf,no,,,\n";
        let p = read_published(t).unwrap();
        assert_eq!(p["a"].objective, Some(512.79));
        assert!(p["a"].proven_optimal);
        assert_eq!(p["b"].objective, None);
    }

    #[test]
    fn scenario_json_names_the_file_first() {
        let sc = crate::generate::paper_grid(&crate::generate::GridSpec::paper(2, 2), 1);
        let text = scenario_json(&sc, "a \"quoted\" name");
        assert!(text.starts_with("{\n  \"name\": \"a \\\"quoted\\\" name\",\n  \"format\""));
        assert!(baton::format::read_scenario(&text).is_ok());
    }

    #[test]
    fn import_errors_list_every_line() {
        let mut ps = Problems::new("test");
        ps.push(7, code::NOT_A_NUMBER, "`x` is `a`", "fix it");
        ps.push(2, code::BAD_HEADER, "bad", "fix");
        let err = ps.finish(|| ()).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("not a valid test file (2 problems):\n  line 2: [bad_header]"));
        assert!(text.contains("line 7: [not_a_number] `x` is `a`\n      hint: fix it"));
    }
}
