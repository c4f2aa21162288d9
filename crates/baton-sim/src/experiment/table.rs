//! The summaries as Markdown tables: [`table`] for the online arms (the paper's Fig. 6),
//! [`offline_table`] for the offline ones next to the online baseline.

use super::stats::{latency_text, Estimate};
use super::summary::{ArmSummary, OfflineSummary, SizeSummary};
use std::fmt::Write;

/// The online arms as a Markdown table, one row per size, with a legend below.
pub fn table(summaries: &[SizeSummary]) -> String {
    let mut out = String::new();
    out.push_str(
        "| items | cost with transfers | cost without | with / without (paired) | transfers \
         | with / bound | without / bound | latency with (mean, p99) | latency without (mean, p99) \
         |\n",
    );
    out.push_str("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for s in summaries {
        let _ = writeln!(
            out,
            "| {} | {:.1} ± {:.1} | {:.1} ± {:.1} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:.3} ± {:.3} \
             | {:.3} ± {:.3} | {}, {} | {}, {} |",
            s.items,
            s.cost_with.mean,
            s.cost_with.std,
            s.cost_without.mean,
            s.cost_without.std,
            s.ratio.mean,
            s.ratio.ci95,
            s.transfers.mean,
            s.transfers.ci95,
            s.bound_with.mean,
            s.bound_with.ci95,
            s.bound_without.mean,
            s.bound_without.ci95,
            latency_text(s.latency_with.mean_us),
            latency_text(s.latency_with.p99_us),
            latency_text(s.latency_without.mean_us),
            latency_text(s.latency_without.p99_us),
        );
    }
    let trials = summaries.first().map_or(0, |s| s.ratio.n);
    let _ = writeln!(
        out,
        "\nCosts: mean ± standard deviation over {trials} trials. Ratios and transfers: mean ± \
         half-width of the 95% confidence interval (1.96·sd/√n); \"with / without\" is the ratio \
         per trial on the same scenario, \"bound\" the lower bound of baton_sim::bound. \
         Latency: wall-clock time of the planner per request, pooled over the runs."
    );
    let invalid = summaries.iter().map(|s| s.invalid).sum();
    let timed_out = summaries.iter().map(|s| s.timed_out).sum();
    out.push_str(&failed_runs_line(invalid, timed_out));
    out
}

/// The line under a results table that says how many runs had an invalid history or timed
/// out; empty when none did.
pub(crate) fn failed_runs_line(invalid: usize, timed_out: usize) -> String {
    if invalid + timed_out == 0 {
        return String::new();
    }
    format!("\n**{invalid} runs had an invalid history and {timed_out} timed out.**\n")
}

/// A cost cell: mean, and its ratio to the lower bound per trial.
fn cost_cell(a: Option<&ArmSummary>) -> String {
    a.map_or("—".into(), |a| {
        format!("{:.1} ({:.3})", a.cost.mean, a.bound.mean)
    })
}

/// A ratio cell: mean ± 95% half-width.
fn ratio_cell(e: Option<Estimate>) -> String {
    e.map_or("—".into(), |e| format!("{:.3} ± {:.3}", e.mean, e.ci95))
}

/// The offline arms as two Markdown tables (costs, then paired ratios), one row per size
/// with offline runs, with a legend; empty when none ran offline.
pub fn offline_table(summaries: &[SizeSummary]) -> String {
    let rows: Vec<(&SizeSummary, &OfflineSummary)> = summaries
        .iter()
        .filter_map(|s| s.offline.as_ref().map(|o| (s, o)))
        .collect();
    if rows.is_empty() {
        return String::new();
    }
    let mut out = String::from(
        "| items | lower bound | online with | online without | offline with | offline without \
         | improved without |\n|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (s, o) in &rows {
        let online = |cost: Estimate, bound: Estimate| ArmSummary {
            cost,
            bound,
            ..Default::default()
        };
        let _ = writeln!(
            out,
            "| {} | {:.1} | {} | {} | {} | {} | {} |",
            s.items,
            s.lower_bound.mean,
            cost_cell(Some(&online(s.cost_with, s.bound_with))),
            cost_cell(Some(&online(s.cost_without, s.bound_without))),
            cost_cell(Some(&o.with)),
            cost_cell(Some(&o.without)),
            cost_cell(o.improved_without.as_ref()),
        );
    }
    out.push_str(
        "\n| items | offline with / without | offline without / online without \
         | offline with / improved without | online with / improved without \
         | transfers offline | seconds per run (offline with, without, improved) \
         |\n|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (s, o) in &rows {
        let secs =
            |a: Option<&ArmSummary>| a.map_or("—".into(), |a| format!("{:.2}", a.seconds.mean));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {:.1} | {}, {}, {} |",
            s.items,
            ratio_cell(Some(o.with_vs_without)),
            ratio_cell(Some(o.without_vs_online)),
            ratio_cell(o.with_vs_improved_without),
            ratio_cell(o.online_with_vs_improved_without),
            o.with.transfers.mean,
            secs(Some(&o.with)),
            secs(Some(&o.without)),
            secs(o.improved_without.as_ref()),
        );
    }
    let trials = rows[0].1.with.cost.n;
    let _ = writeln!(
        out,
        "\nFirst table: mean cost over {trials} trials, and in brackets the mean of cost / lower \
         bound per trial. Offline: every request known at 0, one auction; improved: the offline \
         plan without transfers improved by ruin and recreate. Second table: ratios of costs per \
         trial on the same scenario, mean ± half-width of the 95% confidence interval; transfers \
         per run; wall-clock planning seconds per run (improved: the auction's time included)."
    );
    out
}
