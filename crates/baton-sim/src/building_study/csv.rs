//! `results.csv` of the building study: one row per run.

use super::{windows_name, RunResult};

/// Columns of [`csv`], in order.
pub const CSV_HEADER: &str = "site,mix,windows,trial,seed,transfers,items,need_handover,\
unbridgeable,delivered,delivered_pct,cost,distance,lateness,transfers_made,latency_mean_ms,\
latency_max_ms,valid,violations,timed_out";

/// The whole CSV: header, then one row per run, each line ending in a newline; numbers in
/// Rust's shortest round-trip form.
pub fn csv(results: &[RunResult]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    for r in results {
        let s = &r.spec;
        out.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            s.cell.site.name(),
            s.cell.mix.name(),
            windows_name(s.cell.windows),
            s.trial,
            s.seed,
            if s.transfers { "on" } else { "off" },
            r.items,
            r.need_handover,
            r.unbridgeable,
            r.delivered,
            r.delivered_pct(),
            r.cost,
            r.distance,
            r.lateness,
            r.transfers_made,
            r.latency_ms,
            r.latency_max_ms,
            r.valid,
            r.violations,
            r.timed_out,
        ));
    }
    out
}
