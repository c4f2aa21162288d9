//! `baton simulate`: run a scenario online in simulated time (requests arrive at their release
//! times, robots drive the plans, faults are injected), write the executed history, and re-check
//! it with the independent checker. Exit 0 when the history is valid, 1 when not.

use crate::files::{load_scenario, write_output};
use crate::show::{num, row, transfers_cut_text};
use crate::Outcome;
use anyhow::{anyhow, bail, Context};
use baton::check::check_history;
use baton::format::write_plan;
use baton::units::Time;
use baton_sim::experiment::{latency_text, mean, percentile};
use baton_sim::faults::parse_faults;
use baton_sim::sim::{simulate, SimConfig, SimOutcome};
use clap::Args;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `baton simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The scenario file (`baton-scenario/1`; `-` reads standard input). Each item is requested
    /// at its `release` time.
    scenario: PathBuf,
    /// Plan with insertions only: no hand-overs between robots.
    #[arg(long)]
    no_transfers: bool,
    /// Which planned items get transfer bids at each request: `all` (the paper's rule) or
    /// `touched` (only pairs of robots the request changed; bounded work at large live sets).
    #[arg(long, value_enum, default_value = "all")]
    transfer_scope: Scope,
    /// Faults to inject: a JSON file, or inline JSON starting with `{`, e.g.
    /// '{"deaths": [{"robot": "r3", "at": 40}], "delay": {"probability": 0.1, "min": 1, "max": 5}}'
    /// (also "cancellations": [{"item", "at"}] and "blocks": [{"from", "to", "at", "reopen_at"}]).
    #[arg(long, value_name = "SPEC")]
    faults: Option<String>,
    /// Seed of the random fault draws (delays): the same seed replays the same run.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where to write the executed history (`baton-plan/1`; `-` for standard output).
    #[arg(long, short, value_name = "HISTORY")]
    out: Option<PathBuf>,
    /// How often every robot reports to the planner, in the scenario's time unit.
    #[arg(long, value_name = "T", default_value_t = 1.0, value_parser = positive)]
    report_interval: f64,
    /// A robot this much later than planned on its next action is handled as delayed (its
    /// pending items are re-auctioned).
    #[arg(long, value_name = "T", default_value_t = 5.0, value_parser = positive)]
    delay_threshold: f64,
    /// A robot silent for this long is handled as dead.
    #[arg(long, value_name = "T", default_value_t = 10.0, value_parser = positive)]
    dead_timeout: f64,
    /// Admission limit: a request is rejected at once, without planning, while this many
    /// accepted requests per working robot wait for their pickup (`PlannerConfig::
    /// max_waiting_per_robot`, as `baton serve --max-waiting`); default: no limit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    max_waiting: Option<u32>,
    /// Idle-time schedule improvement between requests: ruin-and-recreate iterations per
    /// simulated minute (60 time units), spent at each report tick; 0 (default) is off.
    #[arg(long, value_name = "N", default_value_t = 0.0)]
    improve_per_minute: f64,
}

/// `--transfer-scope` (see [`baton::auction::TransferScope`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scope {
    /// Every planned item, every round (the paper).
    All,
    /// Only pairs of robots the request changed.
    Touched,
}

impl From<Scope> for baton::auction::TransferScope {
    fn from(s: Scope) -> Self {
        match s {
            Scope::All => baton::auction::TransferScope::All,
            Scope::Touched => baton::auction::TransferScope::Touched,
        }
    }
}

/// A finite time > 0.
fn positive(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a finite time > 0, got {s}"))
    }
}

/// Runs `baton simulate`.
pub fn run(args: SimulateArgs) -> Outcome {
    let mut sc = load_scenario(&args.scenario)?;
    if !sc.stations.is_empty() {
        // The online planner and the simulator hand items over simultaneously everywhere.
        eprintln!("note: `stations` are not simulated yet: hand-overs there are simultaneous");
        sc.stations.clear();
    }
    // The simulator reports every interval, busy or idle: a span the reader allows can still
    // be hours of reports (see baton::format::bounds::MAX_SIM_REPORTS).
    if let Some(why) = baton::format::bounds::too_long_to_simulate(&sc, args.report_interval) {
        bail!("{why}");
    }
    let mut cfg = SimConfig {
        report_interval: Time(args.report_interval),
        seed: args.seed,
        improve_per_minute: args.improve_per_minute,
        ..SimConfig::default()
    };
    cfg.planner.auction.transfers = !args.no_transfers;
    cfg.planner.auction.joint = !args.no_transfers;
    cfg.planner.transfer_scope = args.transfer_scope.into();
    cfg.planner.delay_threshold = Time(args.delay_threshold);
    cfg.planner.dead_timeout = Time(args.dead_timeout);
    cfg.planner.max_waiting_per_robot = args.max_waiting.map(|n| n as usize);
    if let Some(spec) = &args.faults {
        let text = fault_text(spec)?;
        cfg.faults = parse_faults(&text, &sc).map_err(|e| anyhow!("{e}"))?;
    }
    let started = Instant::now();
    let out = simulate(&sc, &cfg);
    let wall = started.elapsed().as_secs_f64();
    let report = check_history(&sc, &out.history);
    let to_stdout = args.out.as_deref().is_some_and(|p| p.as_os_str() == "-");
    if args.out.is_some() {
        write_output(args.out.as_deref(), &write_plan(&out.history), "history")?;
    }
    let mut text = summary(&out, wall, !args.no_transfers, sc.items.len());
    if report.is_valid() {
        text.push_str("history valid\n");
    } else {
        let n = report.violations.len();
        text.push_str(&format!(
            "history invalid: {n} violation{}\n",
            if n == 1 { "" } else { "s" }
        ));
        for v in &report.violations {
            text.push_str(&format!("  {v}\n"));
        }
    }
    // The report goes where the history does not.
    if to_stdout {
        eprint!("{text}");
    } else {
        print!("{text}");
    }
    Ok(crate::exit_code(report.is_valid()))
}

/// The spec's JSON: inline when it starts with `{`, else the file it names.
fn fault_text(spec: &str) -> anyhow::Result<String> {
    if spec.trim_start().starts_with('{') {
        return Ok(spec.to_string());
    }
    let path = Path::new(spec);
    if !path.exists() {
        bail!(
            "fault spec: `{spec}` is neither inline JSON (starting with `{{`) nor an existing file"
        );
    }
    std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the fault spec file `{}`", path.display()))
}

/// The human summary of a run.
fn summary(out: &SimOutcome, wall: f64, transfers: bool, items: usize) -> String {
    let h = &out.history;
    let s = &h.summary;
    let mut text = format!(
        "simulated {items} requests with {} robots, transfers {}\n",
        h.robots.len(),
        if transfers { "on" } else { "off" }
    );
    let us: Vec<f64> = out.latencies.iter().map(|s| s * 1e6).collect();
    let max = us.iter().copied().fold(0.0, f64::max);
    let rows = [
        ("cost", num(s.cost)),
        ("distance", num(s.distance)),
        ("lateness", num(s.lateness)),
        ("late items", s.late_items.to_string()),
        ("transfers", s.transfers.to_string()),
        ("delivered", s.delivered.to_string()),
        ("rejected", h.rejected.len().to_string()),
        ("lost", h.lost.len().to_string()),
        ("cancelled", h.cancelled.len().to_string()),
        ("ended at", num(out.end_time.0)),
        (
            "latency",
            format!(
                "mean {}, p50 {}, p99 {}, max {} per request",
                latency_text(mean(&us)),
                latency_text(percentile(&us, 0.5)),
                latency_text(percentile(&us, 0.99)),
                latency_text(max),
            ),
        ),
        ("wall time", format!("{wall:.3} s")),
        (
            "auction",
            format!(
                "{} rounds, {} bid parts computed ({} transfer parts), {} from the cache, {} \
                 evaluations{}",
                out.auction.rounds,
                out.auction.cache_misses,
                out.auction.transfer_parts,
                out.auction.cache_hits,
                out.auction.evaluations,
                transfers_cut_text(out.auction.transfers_cut),
            ),
        ),
    ];
    for (name, value) in rows {
        text.push_str(&row(name, &value));
        text.push('\n');
    }
    if out.timed_out {
        text.push_str(
            "warning: the run stopped at the simulator's time limit with work left (some items \
             were never settled)\n",
        );
    }
    text
}
