//! Numbers and summaries as people read them.

use baton::format::Summary;
use std::fmt::Write;

/// A number with at most six decimals and no trailing zeros (`12`, `12.5`, `0.333333`), so the
/// value reads cleanly and still parses back to within 1e-6 of what was computed.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return if x.is_nan() { "n/a" } else { "infinite" }.to_string();
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// The totals of a plan, one `name value` line each, names padded to one column.
pub fn summary(s: &Summary) -> String {
    let mut out = String::new();
    let rows = [
        ("cost", num(s.cost)),
        ("distance", num(s.distance)),
        ("lateness", num(s.lateness)),
        ("late items", s.late_items.to_string()),
        ("transfers", s.transfers.to_string()),
        ("delivered", s.delivered.to_string()),
        ("rejected", s.rejected.to_string()),
        ("robots used", s.robots_used.to_string()),
    ];
    for (name, value) in rows {
        let _ = writeln!(out, "{}", row(name, &value));
    }
    out
}

/// One `name value` line of a summary, the value in the column the summary uses.
pub fn row(name: &str, value: &str) -> String {
    format!("  {name:<13}{value}")
}

/// What the auction line says of runs whose transfer bids were cut
/// ([`baton::auction::IDLE_ROUND_CAP`]): nothing when none was, which is every correct run.
pub fn transfers_cut_text(cut: u64) -> String {
    if cut == 0 {
        String::new()
    } else {
        format!(", transfer bids cut in {cut} runs (a wrong bid won over and over)")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_trimmed() {
        assert_eq!(num(12.0), "12");
        assert_eq!(num(12.5), "12.5");
        assert_eq!(num(1.0 / 3.0), "0.333333");
        assert_eq!(num(-0.0000001), "0");
        assert_eq!(num(f64::INFINITY), "infinite");
    }

    #[test]
    fn summaries_have_one_line_per_total() {
        let s = Summary {
            cost: 10.5,
            delivered: 3,
            ..Summary::default()
        };
        let text = summary(&s);
        assert_eq!(text.lines().count(), 8);
        assert!(text.contains("  cost         10.5\n"));
        assert!(text.contains("  delivered    3\n"));
    }
}
