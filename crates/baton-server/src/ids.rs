//! The one id grammar of the server, for robots, people and items: ASCII letters, digits,
//! `-`, `_` and `.`, 1 to 64 characters, no `..` and not `.` alone. An id that passes is safe
//! as a URL path segment, a file name part and a log word: no spaces, no control, zero-width
//! or bidi characters, no markup, nothing a terminal interprets.
//!
//! Used where ids come in: robot registration (`POST /api/v1/robots`), robots of the fleet
//! file ([`crate::setup::scenario`]), and every `{id}` path parameter (`api::input::Path`).
//! Person and item ids are made by the server and follow it by construction.

/// Longest id, in characters.
pub const MAX_ID_LEN: usize = 64;

/// Why `id` breaks the grammar, in words; `None` when it is a valid id.
pub fn id_problem(id: &str) -> Option<String> {
    if id.is_empty() {
        return Some("is empty; an id has 1 to 64 characters".to_string());
    }
    let n = id.chars().count();
    if n > MAX_ID_LEN {
        return Some(format!(
            "has {n} characters; an id has at most {MAX_ID_LEN}"
        ));
    }
    if let Some((i, c)) = id
        .chars()
        .enumerate()
        .find(|&(_, c)| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')))
    {
        return Some(format!(
            "has {} at character {}; an id has only ASCII letters, digits, `-`, `_` and `.`",
            describe(c),
            i + 1
        ));
    }
    if id.contains("..") {
        return Some("contains `..`".to_string());
    }
    if id == "." {
        return Some("is `.` alone, which a URL path cannot carry".to_string());
    }
    None
}

/// Whether `id` follows the grammar.
pub fn valid_id(id: &str) -> bool {
    id_problem(id).is_none()
}

/// A character named so that a person can see it, even when it is invisible.
fn describe(c: char) -> String {
    if c == ' ' {
        "a space".to_string()
    } else if c.is_control() || !c.is_ascii() {
        format!("the character U+{:04X}", u32::from(c))
    } else {
        format!("`{c}`")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grammar_takes_plain_ids() {
        for id in ["bot-1", "a", "R2_D2", "v1.2", "x".repeat(64).as_str()] {
            assert!(valid_id(id), "{id:?}");
        }
    }

    #[test]
    fn the_grammar_refuses_absurd_ids_and_says_why() {
        let cases = [
            ("", "empty"),
            ("..", "`..`"),
            ("a..b", "`..`"),
            (".", "`.` alone"),
            ("bot-1 ", "a space at character 6"),
            ("bot\u{200b}1", "U+200B"),
            ("bot\u{202e}1", "U+202E"),
            ("<b>x</b>", "`<`"),
            ("a/b", "`/`"),
            ("nul\u{0}", "U+0000"),
            ("é", "U+00E9"),
        ];
        for (id, why) in cases {
            let p = id_problem(id).unwrap_or_else(|| panic!("{id:?} passed"));
            assert!(p.contains(why), "{id:?}: {p}");
        }
        let long = "x".repeat(65);
        assert!(id_problem(&long).unwrap().contains("65 characters"));
    }
}
