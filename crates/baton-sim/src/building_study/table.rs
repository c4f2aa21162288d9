//! The study's summaries as one Markdown table, a row per cell, with a legend.

use super::summary::CellSummary;
use super::windows_name;
use crate::experiment::Estimate;
use std::fmt::Write;

/// Columns of [`table`]'s header row, in order.
pub const TABLE_COLUMNS: [&str; 15] = [
    "site",
    "free robots",
    "windows",
    "need hand-over %",
    "delivered % with",
    "delivered % without",
    "Δ delivered % (paired)",
    "cost with",
    "cost without",
    "cost with / without (paired)",
    "lateness with (s)",
    "lateness without (s)",
    "transfers",
    "latency with (ms)",
    "latency without (ms)",
];

/// `mean ± half-width` with `digits` decimals.
fn pm(e: Estimate, digits: usize) -> String {
    format!("{:.*} ± {:.*}", digits, e.mean, digits, e.ci95)
}

/// The table, then the legend (and a bold line when any run was invalid or timed out).
pub fn table(summaries: &[CellSummary]) -> String {
    let mut out = format!("| {} |\n", TABLE_COLUMNS.join(" | "));
    out.push_str("|---|---|---|");
    out.push_str(&"---:|".repeat(TABLE_COLUMNS.len() - 3));
    out.push('\n');
    for s in summaries {
        let c = s.cell;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.site.name(),
            c.mix.name(),
            windows_name(c.windows),
            s.need_handover_pct.mean,
            pm(s.with.delivered_pct, 1),
            pm(s.without.delivered_pct, 1),
            pm(s.delivered_gain, 1),
            pm(s.with.cost, 0),
            pm(s.without.cost, 0),
            pm(s.cost_ratio, 3),
            pm(s.with.lateness, 0),
            pm(s.without.lateness, 0),
            pm(s.with.transfers, 1),
            pm(s.with.latency_ms, 2),
            pm(s.without.latency_ms, 3),
        );
    }
    let trials = summaries.first().map_or(0, |s| s.with.cost.n);
    let _ = writeln!(
        out,
        "\nEvery value: mean ± half-width of the 95% confidence interval (1.96·sd/√n) over \
         {trials} trials; \"paired\" columns are taken per trial on the same scenario, then \
         averaged. Free robots: how many of the fleet ride lifts (tower) or drive the whole \
         office (office); the others keep to their floor or wing. Need hand-over: items no \
         single robot can carry from pickup to dropoff inside its zone (no plan without \
         transfers can deliver them). Cost: distance + lateness (k_late = 1 per second) + \
         transfer cost, recomputed by the checker from the executed history; rejected items \
         cost nothing, so compare cost only beside delivered %. Latency: wall-clock planning \
         time per request, mean over a run's requests."
    );
    let invalid = summaries.iter().map(|s| s.invalid).sum();
    let timed_out = summaries.iter().map(|s| s.timed_out).sum();
    out.push_str(&crate::experiment::failed_runs_line(invalid, timed_out));
    out
}
