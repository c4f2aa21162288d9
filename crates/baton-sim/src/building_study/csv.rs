//! `results.csv` of the building study: one row per run.

use super::{windows_name, Cell, Mix, RunResult, RunSpec, Site};
use baton::model::WindowKind;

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

/// Reads back what [`csv`] wrote (to redraw the table and figures without running again):
/// the runs, cells numbered in order of first appearance. Violation messages are not in the
/// file, so `first_violations` stays empty. Errors name the line and the column.
pub fn read_csv(text: &str) -> Result<Vec<RunResult>, String> {
    let mut lines = text.lines();
    if lines.next() != Some(CSV_HEADER) {
        return Err(format!("line 1: the header is not `{CSV_HEADER}`"));
    }
    let mut cells: Vec<Cell> = Vec::new();
    let mut out = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let at = |what: &str| format!("line {}: {what}", i + 2);
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != CSV_HEADER.split(',').count() {
            return Err(at("wrong number of columns"));
        }
        let num = |k: usize| -> Result<f64, String> {
            f[k].parse::<f64>()
                .map_err(|_| at(&format!("column {} is not a number", k + 1)))
        };
        let count = |k: usize| num(k).map(|x| x as usize);
        let flag = |k: usize| -> Result<bool, String> {
            f[k].parse::<bool>()
                .map_err(|_| at(&format!("column {} is not true/false", k + 1)))
        };
        let cell = Cell {
            site: [Site::Tower, Site::Office]
                .into_iter()
                .find(|s| s.name() == f[0])
                .ok_or_else(|| at("unknown site"))?,
            mix: Mix::ALL
                .into_iter()
                .find(|m| m.name() == f[1])
                .ok_or_else(|| at("unknown mix"))?,
            windows: match f[2] {
                "hard" => WindowKind::Hard,
                "soft" => WindowKind::Soft,
                _ => return Err(at("windows is neither hard nor soft")),
            },
        };
        let cell_index = cells.iter().position(|c| *c == cell).unwrap_or_else(|| {
            cells.push(cell);
            cells.len() - 1
        });
        out.push(RunResult {
            spec: RunSpec {
                cell,
                cell_index,
                trial: count(3)?,
                seed: f[4].parse().map_err(|_| at("seed is not a whole number"))?,
                transfers: f[5] == "on",
            },
            items: count(6)?,
            need_handover: count(7)?,
            unbridgeable: count(8)?,
            delivered: count(9)?,
            cost: num(11)?,
            distance: num(12)?,
            lateness: num(13)?,
            transfers_made: count(14)?,
            latency_ms: num(15)?,
            latency_max_ms: num(16)?,
            valid: flag(17)?,
            violations: count(18)?,
            first_violations: Vec::new(),
            timed_out: flag(19)?,
        });
    }
    Ok(out)
}
