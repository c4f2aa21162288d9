//! `results.csv`: one row per run.

use super::RunResult;

/// Columns of [`csv`], in order. The first seventeen are those of the online-only experiment
/// before the offline arms and the readings came, in the same order.
pub const CSV_HEADER: &str = "items,trial,seed,transfers,cost,distance,lateness,late_items,\
transfers_made,delivered,lower_bound,planning_seconds_total,latency_mean_us,latency_p99_us,\
latency_max_us,valid,timed_out,improve_iterations,mode,window";

/// One CSV row (no newline); numbers in Rust's shortest round-trip form.
pub fn csv_row(r: &RunResult) -> String {
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        r.spec.items,
        r.spec.trial,
        r.spec.seed,
        if r.spec.transfers { "on" } else { "off" },
        r.cost,
        r.distance,
        r.lateness,
        r.late_items,
        r.transfers_made,
        r.delivered,
        r.lower_bound,
        r.planning_seconds,
        r.latency_mean_us(),
        r.latency_p99_us(),
        r.latency_max_us(),
        r.valid,
        r.timed_out,
        r.improve_iterations,
        r.spec.mode.name(),
        r.spec.reading.name(),
    )
}

/// The whole CSV: header, then one row per run, each line ending in a newline.
pub fn csv(results: &[RunResult]) -> String {
    let mut out = String::with_capacity(64 * (results.len() + 1));
    out.push_str(CSV_HEADER);
    out.push('\n');
    for r in results {
        out.push_str(&csv_row(r));
        out.push('\n');
    }
    out
}
