//! Place names as people type them: a request's pickup and dropoff, an edge's two ends. The
//! exact name first; else the one name equal to it without regard to case ("Lab" is lab); two
//! or more such names are ambiguous and the error names them; no match gets the nearest names
//! as suggestions ("did you mean …"). Ops keep the map's own spelling, so the log replays
//! through the exact lookup.

use super::Core;
use crate::error::{code, ApiError};
use baton::map::NodeId;

/// How a typed name matched the map's names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Match {
    /// The map's spelling of the place.
    Found(String),
    /// Several names equal it without regard to case.
    Ambiguous(Vec<String>),
    /// None did; the nearest names, best first (possibly none).
    Unknown(Vec<String>),
}

/// Typed names longer than this get no suggestions (no map names places so).
const LONGEST_TYPED: usize = 64;
/// Suggestions are at most this many edits away.
const MOST_EDITS: usize = 3;
/// At most this many suggestions.
const SUGGESTIONS: usize = 3;

/// Matches `typed` (trimmed) against `names`.
pub fn resolve<'a>(typed: &str, names: impl Iterator<Item = &'a str> + Clone) -> Match {
    let t = typed.trim();
    if let Some(n) = names.clone().find(|&n| n == t) {
        return Match::Found(n.to_string());
    }
    let lower = t.to_lowercase();
    let same: Vec<String> = names
        .clone()
        .filter(|n| n.to_lowercase() == lower)
        .map(str::to_string)
        .collect();
    match same.len() {
        1 => Match::Found(same.into_iter().next().unwrap_or_default()),
        0 => Match::Unknown(nearest(&lower, names)),
        _ => Match::Ambiguous(same),
    }
}

/// The names most like `lower` (already lower case): those it starts or that start it (at
/// least two characters typed), then those at most [`MOST_EDITS`] edits away, nearest first.
fn nearest<'a>(lower: &str, names: impl Iterator<Item = &'a str>) -> Vec<String> {
    if lower.is_empty() || lower.chars().count() > LONGEST_TYPED {
        return Vec::new();
    }
    let mut scored: Vec<(usize, &str)> = names
        .filter_map(|n| {
            let l = n.to_lowercase();
            let prefix =
                lower.chars().count() >= 2 && (l.starts_with(lower) || lower.starts_with(&l));
            let d = if prefix { 0 } else { edits(lower, &l) };
            (d <= MOST_EDITS).then_some((d, n))
        })
        .collect();
    scored.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(b.1)));
    scored
        .into_iter()
        .take(SUGGESTIONS)
        .map(|(_, n)| n.to_string())
        .collect()
}

/// Levenshtein distance between `a` and `b`, by characters.
fn edits(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            let swap = prev[j] + usize::from(ca != cb);
            cur[j + 1] = swap.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// `“a”`, `“a” or “b”`, `“a”, “b” or “c”`.
fn either(names: &[String]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("“{n}”")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// The error for a name that matched several places (`names`): plain words, naming the field.
fn ambiguous(field: &str, typed: &str, names: &[String]) -> ApiError {
    ApiError::invalid(
        code::AMBIGUOUS_NODE,
        field,
        format!(
            "`{field}`: “{}” could be {}; type the name exactly as one of them",
            typed.trim(),
            either(names)
        ),
    )
}

/// The error for a name that matched no place, with the nearest names `near` as suggestions.
fn unknown(field: &str, typed: &str, near: &[String]) -> ApiError {
    let t = typed.trim();
    let hint = if near.is_empty() {
        String::new()
    } else {
        format!("; did you mean {}?", either(near))
    };
    let message = if t.is_empty() {
        format!("`{field}` is empty: give the name of a place{hint}")
    } else if t != typed && near.iter().any(|n| n == t) {
        // Only the spaces around it differ: say so, or the suggestion reads as the same name.
        format!(
            "`{field}`: “{typed}” has spaces around it; the place is called “{t}”, without them"
        )
    } else {
        format!("`{field}`: there is no place called “{t}”{hint}")
    };
    ApiError::invalid(code::UNKNOWN_NODE, field, message)
}

impl Core {
    fn names(&self) -> Vec<String> {
        let m = &*self.base;
        (0..m.len())
            .filter_map(|n| NodeId::try_from(n).ok())
            .map(|n| m.name(n))
            .collect()
    }

    /// The map's spelling of the place `typed` names, for field `field` (exact, else the
    /// unique case-insensitive match); refused with a plain message otherwise.
    pub fn place(&self, field: &str, typed: &str) -> Result<String, ApiError> {
        let m = &*self.base;
        if let Some(n) = m.node(typed) {
            return Ok(m.name(n));
        }
        let names = self.names();
        match resolve(typed, names.iter().map(String::as_str)) {
            Match::Found(n) => Ok(n),
            Match::Ambiguous(v) => Err(ambiguous(field, typed, &v)),
            Match::Unknown(near) => Err(unknown(field, typed, &near)),
        }
    }

    /// The refusal for a name the exact lookup did not find (an op names places exactly):
    /// a case-insensitive match is offered as a suggestion.
    pub(super) fn no_place(&self, field: &str, typed: &str) -> ApiError {
        let names = self.names();
        let near = match resolve(typed, names.iter().map(String::as_str)) {
            Match::Found(n) => vec![n],
            Match::Ambiguous(v) | Match::Unknown(v) => v,
        };
        unknown(field, typed, &near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NAMES: [&str; 6] = ["lab", "Lab2", "mailroom", "R204", "cs3", "kitchen"];

    fn r(typed: &str) -> Match {
        resolve(typed, NAMES.iter().copied())
    }

    #[test]
    fn exact_then_unique_case_insensitive() {
        assert_eq!(r("lab"), Match::Found("lab".into()));
        assert_eq!(r("LAB"), Match::Found("lab".into()));
        assert_eq!(r(" MailRoom "), Match::Found("mailroom".into()));
        assert_eq!(r("r204"), Match::Found("R204".into()));
    }

    #[test]
    fn two_names_equal_but_for_case_are_ambiguous() {
        let names = ["Lab", "lab", "LAB", "kitchen"];
        assert_eq!(
            resolve("lab", names.iter().copied()),
            Match::Found("lab".into())
        );
        let m = resolve("lAb", names.iter().copied());
        assert_eq!(
            m,
            Match::Ambiguous(vec!["Lab".into(), "lab".into(), "LAB".into()])
        );
        let Match::Ambiguous(v) = &m else {
            panic!("{m:?}")
        };
        let e = ambiguous("pickup", "lAb", v);
        assert_eq!((e.code, e.field.as_str()), ("ambiguous_node", "pickup"));
        assert_eq!(
            e.message,
            "`pickup`: “lAb” could be “Lab”, “lab” or “LAB”; type the name exactly as one of them"
        );
    }

    #[test]
    fn near_misses_get_suggestions() {
        assert_eq!(r("mailrom"), Match::Unknown(vec!["mailroom".into()]));
        assert_eq!(r("kitch"), Match::Unknown(vec!["kitchen".into()]));
        let e = unknown("dropoff", "mailrom", &["mailroom".to_string()]);
        assert_eq!(
            e.message,
            "`dropoff`: there is no place called “mailrom”; did you mean “mailroom”?"
        );
        assert!(!e.message.contains("GET"));
        assert_eq!(r("zzzzzzzzzz"), Match::Unknown(vec![]));
        assert_eq!(r("attic"), Match::Unknown(vec![]));
        let e = unknown("pickup", "attic", &[]);
        assert_eq!(e.message, "`pickup`: there is no place called “attic”");
        let e = unknown("pickup", "  ", &[]);
        assert_eq!(e.message, "`pickup` is empty: give the name of a place");
        // Spaces around an exact name: said as such, not as a suggestion of the same name.
        let e = unknown("node", " mailroom ", &["mailroom".to_string()]);
        assert_eq!(
            e.message,
            "`node`: “ mailroom ” has spaces around it; the place is called “mailroom”, without them"
        );
    }

    #[test]
    fn edit_distance() {
        assert_eq!(edits("", "abc"), 3);
        assert_eq!(edits("mailrom", "mailroom"), 1);
        assert_eq!(edits("kitten", "sitting"), 3);
        assert_eq!(edits("ünï", "uni"), 2);
    }
}
