//! Reading inputs and writing outputs. Every input problem becomes an error that `main` turns into
//! exit code 2; a file that fails validation lists *every* problem the reader found, each with its
//! code, field path, reason and hint, so the user can fix the file in one go.

use anyhow::{anyhow, Context, Result};
use baton::format::{read_plan, read_scenario, FormatError, PlanFile};
use baton::model::Scenario;
use std::io::{Read, Write};
use std::path::Path;

/// The path that means standard input (for reading) or output (for writing).
const STDIO: &str = "-";

/// The whole text of `path` (`-`: standard input); `what` names the file in messages.
fn read_text(path: &Path, what: &str) -> Result<String> {
    if path.as_os_str() == STDIO {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .with_context(|| format!("cannot read the {what} from standard input"))?;
        return Ok(text);
    }
    std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the {what} file `{}`", path.display()))
}

/// Reads and validates a `baton-scenario/1` file.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    let text = read_text(path, "scenario")?;
    read_scenario(&text).map_err(|e| invalid(path, "baton-scenario/1", &e))
}

/// Reads a `baton-plan/1` file (structure only; correctness is the checker's).
pub fn load_plan(path: &Path) -> Result<PlanFile> {
    let text = read_text(path, "plan")?;
    read_plan(&text).map_err(|e| invalid(path, "baton-plan/1", &e))
}

/// One error listing every problem of a file, one problem per line and its hint below it.
fn invalid(path: &Path, format: &str, e: &FormatError) -> anyhow::Error {
    let n = e.errors.len();
    let name = if path.as_os_str() == STDIO {
        "standard input".to_string()
    } else {
        format!("`{}`", path.display())
    };
    let mut msg = format!(
        "{name} is not a valid {format} file ({n} problem{}):",
        if n == 1 { "" } else { "s" }
    );
    for fe in &e.errors {
        let at = if fe.path.is_empty() {
            "(file)"
        } else {
            &fe.path
        };
        msg.push_str(&format!(
            "\n  [{}] {at}: {}\n      hint: {}",
            fe.code, fe.reason, fe.hint
        ));
    }
    msg.push_str("\n(the formats are described in docs/formats.md)");
    anyhow!(msg)
}

/// Writes `text` and a final newline to `out`, or to standard output when `out` is `None` or `-`.
pub fn write_output(out: Option<&Path>, text: &str, what: &str) -> Result<()> {
    match out {
        Some(path) if path.as_os_str() != STDIO => {
            let mut body = String::with_capacity(text.len() + 1);
            body.push_str(text);
            body.push('\n');
            std::fs::write(path, body)
                .with_context(|| format!("cannot write the {what} to `{}`", path.display()))
        }
        _ => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|()| stdout.write_all(b"\n"))
                .and_then(|()| stdout.flush())
                .with_context(|| format!("cannot write the {what} to standard output"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use baton::format::FieldError;

    #[test]
    fn every_problem_is_listed_with_its_hint() {
        let e = FormatError {
            errors: vec![
                FieldError::new("missing_field", "items[0].latest", "no `latest`", "add it"),
                FieldError::new("not_json", "", "line 1, column 2: oops", "fix the JSON"),
            ],
        };
        let text = invalid(Path::new("s.json"), "baton-scenario/1", &e).to_string();
        assert!(text.starts_with("`s.json` is not a valid baton-scenario/1 file (2 problems):"));
        assert!(text.contains("[missing_field] items[0].latest: no `latest`\n      hint: add it"));
        assert!(text.contains("[not_json] (file): line 1, column 2: oops"));
    }

    #[test]
    fn a_missing_file_is_named() {
        let err = load_scenario(Path::new("/nonexistent/baton/s.json")).unwrap_err();
        let text = format!("{err:#}");
        assert!(text.contains("cannot read the scenario file `/nonexistent/baton/s.json`"));
    }
}
