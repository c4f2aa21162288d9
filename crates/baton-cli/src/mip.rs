//! `baton mip`: the paper's earlier scheduler, the optimal MIP without transfers (crate
//! `baton-mip`, HiGHS). Offline it plans every item at once; `--online` re-solves at every
//! request in the simulator, as the CoBots' scheduler did, and checks the executed history.
//! Exit 0 when a plan was found and the checker finds it valid, 1 when not (no plan within the
//! time limit, infeasible, or invalid), 2 on bad input.

use crate::files::{load_scenario, write_output};
use crate::show::{num, row, summary};
use crate::Outcome;
use anyhow::{anyhow, bail};
use baton::auction::{solve as auction, AuctionOptions};
use baton::check::{check, check_history};
use baton::format::{plan_file, write_plan, PlanFile, Summary};
use baton::model::Scenario;
use baton_mip::model::Stage;
use baton_mip::{solve_within_limit, MipOptions, MipReplanner, SolveRecord, Solved, Status};
use baton_sim::sim::{simulate, simulate_with, SimConfig};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

/// Arguments of `baton mip`.
#[derive(Debug, Args)]
pub struct MipArgs {
    /// The scenario file (`baton-scenario/1`; `-` reads standard input).
    scenario: PathBuf,
    /// Wall-clock seconds per solve (online: per request). Past it the best plan found so far
    /// is used, reported with its gap.
    #[arg(long, value_name = "S", value_parser = positive)]
    time_limit: Option<f64>,
    /// Run online in simulated time: each item is requested at its `release` time and the MIP
    /// re-solved over every item not yet picked up (items aboard stay with their robot).
    #[arg(long)]
    online: bool,
    /// Also plan with the auction (with and without transfers, offline or online alike) and
    /// print the three side by side.
    #[arg(long)]
    compare: bool,
    /// Where to write the plan (offline) or executed history (online), `baton-plan/1`.
    #[arg(long, short, value_name = "PLAN")]
    out: Option<PathBuf>,
}

/// A finite number of seconds > 0.
fn positive(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("must be a finite number of seconds > 0, got {s}"))
    }
}

/// Runs `baton mip`.
pub fn run(args: MipArgs) -> Outcome {
    let sc = load_scenario(&args.scenario)?;
    let opts = MipOptions {
        time_limit: args.time_limit,
        ..MipOptions::default()
    };
    if args.online {
        online(&sc, &args, opts)
    } else {
        offline(&sc, &args, opts)
    }
}

/// The solver's verdict in words: `optimal (gap 0)`, `time limit: feasible, gap 12.5%`, ...
pub fn verdict(s: &Solved) -> String {
    // Stopped in the first stage, the gap is on the number of rejections, not the cost.
    let on = if s.stage == Stage::Served {
        " in rejected items, while maximising items served"
    } else {
        ""
    };
    match (s.status, s.gap) {
        (Status::Optimal, _) => "optimal (relative gap 0)".to_string(),
        (Status::TimeLimit, Some(g)) => format!("time limit: feasible, gap {}{on}", percent(g)),
        (Status::TimeLimit, None) => "time limit: no plan found".to_string(),
        (Status::Infeasible, _) => "infeasible: no plan serves every item that must be".into(),
    }
}

fn percent(g: f64) -> String {
    if g.is_finite() {
        format!("{:.2}%", 100.0 * g)
    } else {
        "unbounded".to_string()
    }
}

fn offline(sc: &Scenario, args: &MipArgs, opts: MipOptions) -> Outcome {
    let started = Instant::now();
    let Some(out) = solve_within_limit(sc, &opts).map_err(|e| anyhow!("{e}"))? else {
        return past_the_limit(sc, args, started);
    };
    let s = &out.solved;
    let mut text = format!(
        "MIP without transfers: {} items, {} robots ({} columns, {} rows)\n",
        sc.items.len(),
        sc.robots.len(),
        s.columns,
        s.rows
    );
    text.push_str(&row("status", &verdict(s)));
    text.push('\n');
    if let Some(o) = s.objective {
        text.push_str(&row(
            "objective",
            &format!("{} (bound {})", num(o), num(s.bound)),
        ));
        text.push('\n');
    }
    text.push_str(&row("solve time", &format!("{:.3} s", s.seconds)));
    text.push('\n');
    let Some(sched) = &out.schedule else {
        eprint!("{text}");
        return Ok(ExitCode::from(1));
    };
    let plan = plan_file(sc, sched);
    let report = check(sc, &plan);
    text.push_str("plan (times and cost from Baton's temporal network):\n");
    text.push_str(&summary(&plan.summary));
    for rej in &sched.rejected {
        let id = sc.items.get(rej.item).map_or("?", |it| it.id.as_str());
        text.push_str(&format!("  rejected {id}: {}\n", rej.reason));
    }
    text.push_str(&checked(report.is_valid(), &report.to_string()));
    if args.compare {
        text.push_str(&compare_offline(sc, "MIP, no transfers", &plan.summary));
    }
    answer(&text, args, &plan, "plan", report.is_valid())
}

/// `baton mip` when HiGHS had not returned by [`baton_mip::held::answer_by`] the limit: the best plan known is
/// the solve's warm start, the auction's plan without transfers (the solver's incumbent is
/// never worse, but it is out of reach until HiGHS returns), reported and written as a plan
/// stopped by the time limit.
fn past_the_limit(sc: &Scenario, args: &MipArgs, started: Instant) -> Outcome {
    let plan = auction_plan(sc, false);
    let report = check(sc, &plan);
    let mut text = format!(
        "MIP without transfers: {} items, {} robots\n",
        sc.items.len(),
        sc.robots.len()
    );
    let why = "time limit: HiGHS had not returned (its presolve does not check the limit); \
               the warm start is reported";
    text.push_str(&row("status", why));
    text.push('\n');
    text.push_str(&row(
        "solve time",
        &format!("{:.3} s", started.elapsed().as_secs_f64()),
    ));
    text.push('\n');
    text.push_str("plan (the auction's, without transfers; the MIP's warm start):\n");
    text.push_str(&summary(&plan.summary));
    text.push_str(&checked(report.is_valid(), &report.to_string()));
    if args.compare {
        text.push_str(&compare_offline(
            sc,
            "MIP warm start, no transfers",
            &plan.summary,
        ));
    }
    answer(&text, args, &plan, "plan", report.is_valid())
}

/// `--compare` offline: the MIP's plan (`name`) beside the auction's with and without transfers.
fn compare_offline(sc: &Scenario, name: &str, mip: &Summary) -> String {
    let rows = [
        (name, mip.clone()),
        ("auction, no transfers", auction_plan(sc, false).summary),
        ("auction, transfers", auction_plan(sc, true).summary),
    ];
    compare_table(&rows)
}

fn checked(valid: bool, report: &str) -> String {
    if valid {
        "checker: valid\n".to_string()
    } else {
        format!("checker: INVALID\n{report}")
    }
}

/// The auction's plan of `sc`, with or without transfers.
fn auction_plan(sc: &Scenario, transfers: bool) -> PlanFile {
    let opts = AuctionOptions {
        transfers,
        joint: transfers,
        ..AuctionOptions::default()
    };
    let (sched, _) = auction(sc, opts);
    plan_file(sc, &sched)
}

/// The end of every `baton mip` run: `file` written where `--out` says (`what` names it in
/// errors), the report on standard error, and the exit code of the check.
fn answer(text: &str, args: &MipArgs, file: &PlanFile, what: &str, valid: bool) -> Outcome {
    if args.out.is_some() {
        write_output(args.out.as_deref(), &write_plan(file), what)?;
    }
    eprint!("{text}");
    Ok(crate::exit_code(valid))
}

/// Cost, distance, transfers, delivered and rejected of each plan, one line each.
pub fn compare_table(rows: &[(&str, Summary)]) -> String {
    let head = ["", "cost", "distance", "transfers", "delivered", "rejected"].map(String::from);
    let body: Vec<[String; 6]> = rows
        .iter()
        .map(|(name, s)| {
            [
                name.to_string(),
                num(s.cost),
                num(s.distance),
                s.transfers.to_string(),
                s.delivered.to_string(),
                s.rejected.to_string(),
            ]
        })
        .collect();
    // Each column as wide as its widest cell, two spaces apart: costs run to a dozen digits.
    let mut width = head.clone().map(|h| h.chars().count());
    for cells in &body {
        for (w, c) in width.iter_mut().zip(cells) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut t = String::new();
    for cells in std::iter::once(&head).chain(&body) {
        let mut line = format!("{:<w$}", cells[0], w = width[0]);
        for (c, w) in cells.iter().zip(width).skip(1) {
            line.push_str(&format!("  {c:>w$}"));
        }
        t.push_str(line.trim_end());
        t.push('\n');
    }
    t
}

/// One line on the re-solves of an online run.
pub fn solves_line(records: &[SolveRecord]) -> String {
    let solved: Vec<&SolveRecord> = records.iter().filter(|r| r.status.is_some()).collect();
    let optimal = solved
        .iter()
        .filter(|r| r.status == Some(Status::Optimal))
        .count();
    let worst = solved.iter().filter_map(|r| r.gap).fold(0.0_f64, f64::max);
    let secs: f64 = solved.iter().map(|r| r.seconds).sum();
    let timed_out = records.iter().filter(|r| r.past_limit()).count();
    let declined = records.len() - solved.len() - timed_out;
    let mut s = format!(
        "{} re-solves, {optimal} optimal, largest gap {}, {secs:.3} s in all",
        solved.len(),
        percent(worst)
    );
    let slowest = records
        .iter()
        .map(|r| r.answered_in)
        .fold(0.0_f64, f64::max);
    s.push_str(&format!("; slowest request {slowest:.3} s"));
    if timed_out > 0 {
        s.push_str(&format!(
            "; {timed_out} request(s) left to the auction past the time limit (HiGHS had not \
             returned, or an earlier solve still ran)"
        ));
    }
    if declined > 0 {
        s.push_str(&format!(
            "; {declined} request(s) left to the auction (schedule held a transfer or return)"
        ));
    }
    s
}

fn online(sc: &Scenario, args: &MipArgs, opts: MipOptions) -> Outcome {
    let replanner = Arc::new(MipReplanner::new(opts));
    let cfg = SimConfig::default();
    let out = simulate_with(sc, &cfg, Some(replanner.clone()));
    if out.timed_out {
        bail!("the simulation did not finish: the plans never completed");
    }
    let report = check_history(sc, &out.history);
    let mut text = format!(
        "online MIP without transfers: {} requests, {} robots\n",
        sc.items.len(),
        sc.robots.len()
    );
    text.push_str(&row("MIP", &solves_line(&replanner.records())));
    text.push('\n');
    text.push_str("executed history:\n");
    text.push_str(&summary(&out.history.summary));
    text.push_str(&row("ended at", &num(out.end_time.0)));
    text.push('\n');
    text.push_str(&checked(report.is_valid(), &report.to_string()));
    if args.compare {
        let mut rows = vec![("online MIP, no transfers", out.history.summary.clone())];
        for (name, transfers) in [
            ("online auction, no transfers", false),
            ("online auction, transfers", true),
        ] {
            let c = cfg.for_run(cfg.seed, transfers);
            rows.push((name, simulate(sc, &c).history.summary));
        }
        text.push_str(&compare_table(&rows));
    }
    answer(&text, args, &out.history, "history", report.is_valid())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compare_columns_stay_apart_whatever_the_cost() {
        let big = Summary {
            cost: 221936.290988,
            distance: 1936.290988,
            delivered: 53,
            ..Summary::default()
        };
        let small = Summary {
            cost: 6.0,
            distance: 6.0,
            delivered: 2,
            ..Summary::default()
        };
        let t = compare_table(&[("MIP (optimal, no transfers)", big), ("auction", small)]);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 3, "{t}");
        // Every number is its own word after the name, the cost whole.
        let words: Vec<&str> = lines[1].split_whitespace().collect();
        let cells = &words[words.len() - 5..];
        assert_eq!(cells[0], num(221936.290988), "{t}");
        assert_eq!(cells[1..], ["1936.290988", "0", "53", "0"], "{t}");
        // Right-aligned: every line ends at the same column.
        let ends: Vec<usize> = lines.iter().map(|l| l.chars().count()).collect();
        assert!(ends.iter().all(|&e| e == ends[0]), "{t}");
    }
}
