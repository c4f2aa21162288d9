//! `baton mip-bench`: how long the exact MIP takes as problems grow, to show where it stops and
//! the auction takes over. For each window kind and robot count, item counts grow until a solve
//! no longer finishes within the time limit (60 s by default); each row is one offline solve of
//! a scenario of the paper's kind on a smaller grid with longer windows
//! (`baton_sim::generate::paper_grid`: robots with stations, capacity 3, one block a minute,
//! K_late = 50), with the auction's cost beside it. Prints a Markdown table (docs/mip.md).

use crate::show::num;
use crate::Outcome;
use anyhow::bail;
use baton::auction::{solve as auction, AuctionOptions};
use baton::format::plan_file;
use baton::model::WindowKind;
use baton_mip::model::Stage;
use baton_mip::{solve, MipOptions, Status};
use baton_sim::generate::{paper_grid, GridSpec};
use clap::Args;
use std::io::Write;
use std::process::ExitCode;

/// Arguments of `baton mip-bench`.
#[derive(Debug, Args)]
pub struct MipBenchArgs {
    /// Robot counts to try.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    robots: Vec<usize>,
    /// Item counts to try, in order; a series stops at its first solve past the limit.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "2,3,4,5,6,7,8,9,10,12,14,16,20,24,28,32"
    )]
    items: Vec<usize>,
    /// Window kinds: hard, soft.
    #[arg(long, value_delimiter = ',', default_value = "hard,soft")]
    windows: Vec<String>,
    /// Seconds per solve.
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    time_limit: f64,
    /// Grid size in blocks (the paper's is 30; smaller keeps windows meaningful for few items).
    #[arg(long, default_value_t = 10)]
    size: u32,
    /// Window length m_E − m_S in minutes (the paper's is 10; at one block a minute that
    /// leaves most hard-window items unservable, which makes the MIP trivially small).
    #[arg(long, default_value_t = 30.0)]
    window: f64,
    /// Scenario seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// Runs `baton mip-bench`.
pub fn run(args: MipBenchArgs) -> Outcome {
    if !(args.time_limit.is_finite() && args.time_limit > 0.0) {
        bail!("--time-limit: must be a finite number of seconds > 0");
    }
    if !(args.window.is_finite() && args.window > 0.0) {
        bail!("--window: must be a finite number of minutes > 0");
    }
    if args.size < 6 {
        bail!("--size: must be at least 6 blocks (pickup and dropoff are 5 apart)");
    }
    let mut kinds = Vec::new();
    for w in &args.windows {
        kinds.push(match w.as_str() {
            "hard" => WindowKind::Hard,
            "soft" => WindowKind::Soft,
            other => bail!("--windows: `{other}` is neither hard nor soft"),
        });
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| windows | robots | items | status | MIP time (s) | gap | rejected | MIP cost | auction cost (no transfers / transfers) | columns × rows |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|")?;
    for &kind in &kinds {
        for &nr in &args.robots {
            for &ni in &args.items {
                let mut spec = GridSpec::paper(ni, nr);
                spec.size = args.size;
                spec.windows = kind;
                spec.window = args.window;
                let sc = paper_grid(&spec, args.seed);
                let opts = MipOptions {
                    time_limit: Some(args.time_limit),
                    ..MipOptions::default()
                };
                let res = solve(&sc, &opts)?;
                let s = &res.solved;
                let (cost, rejected) = match &res.schedule {
                    Some(sched) => (num(sched.cost().0), sched.rejected.len().to_string()),
                    None => ("–".into(), "–".into()),
                };
                let price = |transfers: bool| {
                    let (sched, _) = auction(
                        &sc,
                        AuctionOptions {
                            transfers,
                            joint: transfers,
                            ..AuctionOptions::default()
                        },
                    );
                    let p = plan_file(&sc, &sched);
                    format!("{} ({} rej.)", num(p.summary.cost), p.summary.rejected)
                };
                writeln!(
                    out,
                    "| {} | {nr} | {ni} | {} | {:.2} | {} | {rejected} | {cost} | {} / {} | {} × {} |",
                    if kind == WindowKind::Hard { "hard" } else { "soft" },
                    match s.status {
                        Status::Optimal => "optimal".to_string(),
                        Status::TimeLimit if s.routes.is_some() => "time limit (feasible)".into(),
                        Status::TimeLimit => "time limit (no plan)".into(),
                        Status::Infeasible => "infeasible".into(),
                    },
                    s.seconds,
                    match (s.gap, s.stage) {
                        (None, _) => "–".to_string(),
                        // Stopped while maximising items served: the gap is in rejections.
                        (Some(g), Stage::Served) => format!("{:.1}% (in items)", 100.0 * g),
                        (Some(g), Stage::Cost(_)) => format!("{:.1}%", 100.0 * g),
                    },
                    price(false),
                    price(true),
                    s.columns,
                    s.rows
                )?;
                out.flush()?;
                if s.status == Status::TimeLimit {
                    break;
                }
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
