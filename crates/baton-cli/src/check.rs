//! `baton check`: the independent checker on a plan (or an executed history) and its scenario.
//! Prints the summary recomputed from the actions and every violation; exit code 0 when valid,
//! 1 when not.

use crate::files::{load_plan, load_scenario};
use crate::show::summary;
use crate::Outcome;
use anyhow::{bail, Context};
use baton::check::{check_history, check_with, CheckOptions, Report};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `baton check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scenario file (`baton-scenario/1`; `-` reads standard input).
    scenario: PathBuf,
    /// The plan file (`baton-plan/1`; `-` reads standard input).
    plan: PathBuf,
    /// The plan is an executed history (visits, returns, dead robots, lost and cancelled items;
    /// upper time bounds become lateness instead of violations).
    #[arg(long)]
    history: bool,
    /// The plan was made without transfers (`baton solve --no-transfers`): it must have no
    /// hand-over, and it may reject a soft-window item that no single robot can carry inside
    /// its zone (no plan without transfers can deliver it).
    #[arg(long, conflicts_with = "history")]
    no_transfers: bool,
    /// The plan was made online under an admission limit (a `baton serve` store's plan, whose
    /// `--max-waiting` may have refused any request): rejections are not judged.
    #[arg(long, conflicts_with = "history")]
    admission: bool,
}

/// Runs `baton check`.
pub fn run(args: CheckArgs) -> Outcome {
    if args.scenario.as_os_str() == "-" && args.plan.as_os_str() == "-" {
        bail!("only one of the scenario and the plan can be read from standard input (`-`)");
    }
    let sc = load_scenario(&args.scenario)?;
    let plan = load_plan(&args.plan)?;
    let report = if args.history {
        check_history(&sc, &plan)
    } else {
        let opts = CheckOptions {
            transfers: !args.no_transfers,
            admission: args.admission,
        };
        check_with(&sc, &plan, opts)
    };
    let what = if args.history { "history" } else { "plan" };
    std::io::stdout()
        .lock()
        .write_all(render(&report, what).as_bytes())
        .context("cannot write the report to standard output")?;
    Ok(crate::exit_code(report.is_valid()))
}

/// The verdict, the recomputed summary, then every violation, one per line.
fn render(report: &Report, what: &str) -> String {
    let n = report.violations.len();
    let mut out = if report.is_valid() {
        format!("valid {what}\n")
    } else {
        format!(
            "invalid {what}: {n} violation{}\n",
            if n == 1 { "" } else { "s" }
        )
    };
    out.push_str("recomputed from the actions:\n");
    out.push_str(&summary(&report.summary));
    if !report.is_valid() {
        out.push_str("violations:\n");
        for v in &report.violations {
            out.push_str(&format!("  {v}\n"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::check::{Rule, Violation};
    use baton::format::Summary;

    #[test]
    fn violations_follow_the_summary() {
        let report = Report {
            violations: vec![Violation {
                rule: Rule::Travel,
                robot: Some("r1".into()),
                item: None,
                action: Some(2),
                message: "robot r1, action 2 (end): too early".into(),
            }],
            summary: Summary::default(),
        };
        let text = render(&report, "plan");
        assert!(text.starts_with("invalid plan: 1 violation\n"));
        assert!(text.ends_with("violations:\n  [travel] robot r1, action 2 (end): too early\n"));
    }
}
