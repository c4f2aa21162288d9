//! `baton solve`: plan every item of a scenario offline (all requests known at time 0) with the
//! auction, write the plan, and tell the user how good it is next to the lower bound.

use crate::files::{load_scenario, write_output};
use crate::show::{num, row, summary, transfers_cut_text};
use crate::Outcome;
use baton::auction::{solve, AuctionOptions, AuctionStats};
use baton::format::{plan_file, write_plan, PlanFile};
use baton::improve::{Budget, ImproveOptions, Improver};
use baton::model::Scenario;
use baton::schedule::Schedule;
use baton_sim::generate::lower_bound;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `baton solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The scenario file (`baton-scenario/1`; `-` reads standard input).
    scenario: PathBuf,
    /// Plan without transfers: only insertion bids, no hand-overs at all.
    #[arg(long)]
    no_transfers: bool,
    /// Improve the auction's plan with the schedule improver for this many seconds.
    #[arg(long, value_name = "SECONDS", conflicts_with = "improve_iterations")]
    improve: Option<f64>,
    /// Improve for this many ruin-and-recreate iterations instead (reproducible).
    #[arg(long, value_name = "N")]
    improve_iterations: Option<u64>,
    /// Seed of the improver's random generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Where to write the plan (default: standard output).
    #[arg(long, short)]
    out: Option<PathBuf>,
}

/// Runs `baton solve`.
pub fn run(args: SolveArgs) -> Outcome {
    let sc = load_scenario(&args.scenario)?;
    let opts = AuctionOptions {
        transfers: !args.no_transfers,
        joint: !args.no_transfers,
        cache: true,
        ..AuctionOptions::default()
    };
    let budget = budget(args.improve, args.improve_iterations)?;
    let started = Instant::now();
    let (mut sched, stats) = solve(&sc, opts);
    let auction_cost = sched.cost();
    let improved = budget.map(|b| {
        let io = ImproveOptions {
            transfers: !args.no_transfers,
            seed: args.seed,
        };
        let at = Instant::now();
        // As `baton::improve::improve`, keeping the improver to read its time to best.
        let extra: Vec<_> = sched.rejected.iter().map(|r| r.item).collect();
        let mut imp = Improver::new(io);
        imp.improve(&sc, &mut sched, b, &|_| true, &extra);
        (imp.stats, imp.best_after, at.elapsed())
    });
    let took = started.elapsed();
    let plan = plan_file(&sc, &sched);
    write_output(args.out.as_deref(), &write_plan(&plan), "plan")?;
    eprint!("{}", report(&sc, &sched, &plan, &stats, opts, took));
    if let Some((st, best_after, spent)) = improved {
        eprintln!(
            "{}",
            row(
                "improver",
                &format!(
                    "{} iterations ({} cut short), {} improvements, cost {} -> {}, {:.3} s \
                     (best after {:.3} s); ejection pool: {} of {} attempts emptied a robot, \
                     {} steps",
                    st.iterations,
                    st.cut_short,
                    st.improvements,
                    num(auction_cost.0),
                    num(sched.cost().0),
                    spent.as_secs_f64(),
                    best_after.as_secs_f64(),
                    st.ejection_successes,
                    st.ejection_attempts,
                    st.ejection_steps
                )
            )
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The human summary printed on stderr.
fn report(
    sc: &Scenario,
    sched: &Schedule,
    plan: &PlanFile,
    stats: &AuctionStats,
    opts: AuctionOptions,
    took: Duration,
) -> String {
    let mut out = format!(
        "planned {} items with {} robots, transfers {}\n",
        sc.items.len(),
        sc.robots.len(),
        if opts.transfers { "on" } else { "off" }
    );
    out.push_str(&summary(&plan.summary));
    let lb = lower_bound(sc);
    let ratio = if lb.is_finite() && lb > 0.0 {
        format!(" (cost / bound = {:.3})", plan.summary.cost / lb)
    } else {
        String::new()
    };
    out.push_str(&row("lower bound", &format!("{}{ratio}", num(lb))));
    out.push('\n');
    out.push_str(&row("planning", &format!("{:.3} s", took.as_secs_f64())));
    out.push('\n');
    let looked_up = stats.cache_hits + stats.cache_misses;
    let hit_rate = if looked_up > 0 {
        100.0 * stats.cache_hits as f64 / looked_up as f64
    } else {
        0.0
    };
    out.push_str(&row(
        "auction",
        &format!(
            "{} rounds, {} evaluations, {hit_rate:.1}% of bids from the cache{}",
            stats.rounds,
            stats.evaluations,
            transfers_cut_text(stats.transfers_cut)
        ),
    ));
    out.push('\n');
    if !sched.rejected.is_empty() {
        out.push_str("rejected items:\n");
        for rej in &sched.rejected {
            let id = sc.items.get(rej.item).map_or("?", |it| it.id.as_str());
            out.push_str(&format!("  {id}: {}\n", rej.reason));
        }
    }
    out
}

/// The improver's budget from `--improve SECONDS` or `--improve-iterations N`.
pub(crate) fn budget(
    seconds: Option<f64>,
    iterations: Option<u64>,
) -> anyhow::Result<Option<Budget>> {
    match (seconds, iterations) {
        (Some(s), _) if !(s.is_finite() && s >= 0.0) => {
            anyhow::bail!("--improve takes a number of seconds ≥ 0, not {s}")
        }
        (Some(s), _) => Ok(Some(Budget::Time(Duration::from_secs_f64(s)))),
        (None, Some(n)) => Ok(Some(Budget::Iterations(n))),
        (None, None) => Ok(None),
    }
}
