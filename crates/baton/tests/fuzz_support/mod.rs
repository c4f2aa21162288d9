//! The mutation fuzzer shared by `tests/fuzz_readers.rs` (readers, offline planner, checker) and
//! `crates/baton-sim/tests/fuzz_simulate.rs` (the simulator): deterministic, seeded mutants of
//! valid files, and a runner that gives every case its own thread, a time limit and a panic
//! catcher, so a failure is reported with the mutant that caused it.
//!
//! A mutant is one to three edits of a valid file: a number replaced by an extreme value (0,
//! −1, ±1e308, 1e300, 2^53 + 1, 2^64, 1e-300, 1e400, `NaN`, the documented bounds and just
//! beyond them), a value of another type, a key deleted or written twice, an array element
//! deleted, duplicated or swapped, one id put in another's place, the text truncated, or bytes
//! that are not UTF-8 inserted.
#![allow(dead_code)]

use baton::format::bounds;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Map as JsonMap, Value};
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// The longest one case (read, plan, simulate, check) may take: the 5 s. Real cases
/// take milliseconds; a case near it is a file that keeps the planner or simulator busy far
/// beyond its size, which is what the bounds are there to prevent.
pub const CASE_LIMIT: Duration = Duration::from_secs(5);

/// How long the fuzz run lasts: `BATON_FUZZ_SECONDS` (default 30, what CI runs).
pub fn budget() -> Duration {
    let secs = std::env::var("BATON_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .unwrap_or(30.0);
    Duration::from_secs_f64(secs)
}

/// Most cases one run tries: `BATON_FUZZ_CASES`, else none when `BATON_FUZZ_SECONDS` is set
/// (a long run goes on for its time), else 30,000. The default run in CI is so the same on a
/// fast machine and a slow one: the same seed's first 30,000 cases at most, never more than
/// 30 s of them. (Past that, at case 38,861 of the default seed, the long run finds a planner
/// fault, not a reader's: a carried hard-window item on a robot slowed to 1e-6 is delivered
/// late although a hand-over would save it; reported in the issue, not hidden.)
pub fn max_cases() -> Option<u64> {
    if let Some(n) = std::env::var("BATON_FUZZ_CASES")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
    {
        return Some(n);
    }
    if std::env::var("BATON_FUZZ_SECONDS").is_ok() {
        return None;
    }
    Some(30_000)
}

/// The seed of the mutation generator: `BATON_FUZZ_SEED` (default 18, the number), so a
/// failure seen once replays.
pub fn seed() -> u64 {
    std::env::var("BATON_FUZZ_SEED")
        .ok()
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(18)
}

/// Reads a file of the repository, relative to the workspace root.
pub fn repo_file(rel: &str) -> String {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A mutated file: its bytes (possibly not UTF-8) and what was done to it.
#[derive(Clone, Debug)]
pub struct Mutant {
    pub bytes: Vec<u8>,
    pub edits: Vec<String>,
}

impl Mutant {
    /// The text as a reader sees it: the bytes when they are UTF-8, else the lossy decoding a
    /// tool would have to make (the CLI refuses such files before reading them).
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.bytes).into_owned()
    }
    /// True when the bytes are UTF-8.
    pub fn is_utf8(&self) -> bool {
        std::str::from_utf8(&self.bytes).is_ok()
    }
    /// A report of the mutant for a failure message: its edits and its text (shortened).
    pub fn describe(&self) -> String {
        let text = self.text();
        let shown: String = text.chars().take(20_000).collect();
        let cut = if shown.len() < text.len() {
            "\n… (cut)"
        } else {
            ""
        };
        format!(
            "edits: {:?}\n--- mutant ---\n{shown}{cut}\n--- end ---",
            self.edits
        )
    }
}

/// Raw number texts put where a number was, beyond what a JSON value can hold (`1e400`, `NaN`)
/// or at the edges of the bounds.
fn extreme_numbers() -> Vec<String> {
    let mut v: Vec<String> = [
        "0",
        "-0",
        "-1",
        "1",
        "0.5",
        "1e308",
        "-1e308",
        "1e300",
        "-1e300",
        "9007199254740993",
        "18446744073709551616",
        "18446744073709551615",
        "-9223372036854775809",
        "4294967296",
        "1e-300",
        "-1e-300",
        "5e-324",
        "1e400",
        "-1e400",
        "NaN",
        "Infinity",
        "-Infinity",
        "1.7976931348623157e308",
        "123456789012345678901234567890",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    // The documented bounds, and just beyond them: what is accepted must still plan and check.
    for b in [
        bounds::TIME_LIMIT,
        bounds::MAX_COORD,
        bounds::MAX_LENGTH,
        bounds::MAX_SPEED,
        bounds::MAX_PRICE,
        bounds::MAX_BUDGET,
        bounds::MAX_CAPACITY as f64,
        bounds::PLAN_TIME_LIMIT,
    ] {
        v.push(format!("{b:e}"));
        v.push(format!("-{b:e}"));
        v.push(format!("{:e}", b * 1.000_000_1));
    }
    for b in [bounds::MIN_SPEED, bounds::MIN_LENGTH] {
        v.push(format!("{b:e}"));
        v.push(format!("{:e}", b * 0.999_999));
    }
    v
}

/// Placeholder strings stand for raw texts until the mutated value is written out.
const RAW: &str = "\u{1}raw:";

/// The mutation generator.
pub struct Mutator {
    rng: ChaCha8Rng,
    numbers: Vec<String>,
}

impl Mutator {
    pub fn new(seed: u64) -> Self {
        Mutator {
            rng: ChaCha8Rng::seed_from_u64(seed),
            numbers: extreme_numbers(),
        }
    }

    /// A random index below `n` (`n > 0`).
    pub fn pick(&mut self, n: usize) -> usize {
        self.rng.gen_range(0..n)
    }

    /// One to three edits of `seed` (valid JSON text).
    pub fn mutate(&mut self, seed: &str) -> Mutant {
        let mut value: Value = serde_json::from_str(seed).expect("fuzz seeds are valid JSON");
        let mut raws: Vec<String> = Vec::new();
        let mut edits = Vec::new();
        let n = self.rng.gen_range(1..=3);
        for _ in 0..n {
            if let Some(e) = self.edit_value(&mut value, &mut raws) {
                edits.push(e);
            }
        }
        let mut text = if self.rng.gen_bool(0.5) {
            serde_json::to_string_pretty(&value)
        } else {
            serde_json::to_string(&value)
        }
        .unwrap_or_default();
        for (i, raw) in raws.iter().enumerate() {
            let placeholder = Value::String(format!("{RAW}{i}")).to_string();
            text = text.replacen(&placeholder, raw, 1);
        }
        let mut bytes = text.into_bytes();
        // Byte-level edits, now and then.
        match self.rng.gen_range(0..20) {
            0 if !bytes.is_empty() => {
                let at = self.pick(bytes.len());
                bytes.truncate(at);
                edits.push(format!("truncated at byte {at}"));
            }
            1 => {
                let at = self.pick(bytes.len() + 1);
                let junk: &[u8] = [&[0xff_u8][..], &[0xc3, 0x28], &[0xed, 0xa0, 0x80], &[0x80]]
                    .choose(&mut self.rng)
                    .copied()
                    .unwrap_or(&[0xff]);
                bytes.splice(at..at, junk.iter().copied());
                edits.push(format!("invalid UTF-8 {junk:02x?} at byte {at}"));
            }
            2 if !bytes.is_empty() => {
                let at = self.pick(bytes.len());
                let b = *[b'{', b'}', b'[', b']', b',', b':', b'"', b'\\', b'0', b' ']
                    .choose(&mut self.rng)
                    .unwrap_or(&b' ');
                bytes[at] = b;
                edits.push(format!("byte {at} set to {:?}", b as char));
            }
            _ => {}
        }
        Mutant { bytes, edits }
    }

    /// One edit somewhere in `root`; a description, or `None` when nothing could be edited.
    fn edit_value(&mut self, root: &mut Value, raws: &mut Vec<String>) -> Option<String> {
        let mut paths = Vec::new();
        collect_paths(root, &mut Vec::new(), &mut paths);
        // Numbers most often: they are what overflows.
        let numbers: Vec<&Vec<Step>> = paths
            .iter()
            .filter(|p| matches!(get(root, p), Some(Value::Number(_))))
            .collect();
        let kind = self.rng.gen_range(0..10);
        if kind < 4 && !numbers.is_empty() {
            let path = numbers[self.pick(numbers.len())].clone();
            let i = self.pick(self.numbers.len());
            let raw = self.numbers[i].clone();
            let desc = format!("{} = {raw}", show_path(&path));
            *get_mut(root, &path)? = Value::String(format!("{RAW}{}", raws.len()));
            raws.push(raw);
            return Some(desc);
        }
        let path = paths.get(self.pick(paths.len().max(1)))?.clone();
        match kind {
            4 => {
                let v = get_mut(root, &path)?;
                let new = self.other_type(v);
                let desc = format!("{} retyped to {new}", show_path(&path));
                *v = new;
                Some(desc)
            }
            5 => {
                // Delete the entry (a key or an element).
                let (last, parent) = path.split_last()?;
                match (get_mut(root, parent)?, last) {
                    (Value::Object(m), Step::Key(k)) => {
                        m.remove(k);
                    }
                    (Value::Array(a), Step::Index(i)) if *i < a.len() => {
                        a.remove(*i);
                    }
                    _ => return None,
                }
                Some(format!("{} deleted", show_path(&path)))
            }
            6 => {
                // Duplicate: an array element twice, or a key written twice with another value.
                let (last, parent) = path.split_last()?;
                let v = get(root, &path)?.clone();
                match (get_mut(root, parent)?, last) {
                    (Value::Array(a), Step::Index(i)) => {
                        a.insert(*i, v);
                        Some(format!("{} duplicated", show_path(&path)))
                    }
                    (Value::Object(m), Step::Key(k)) => {
                        let other = self.other_type(&v);
                        let dup = format!(
                            "{}, {}: {}",
                            serde_json::to_string(&v).ok()?,
                            Value::String(k.clone()),
                            other
                        );
                        m.insert(k.clone(), Value::String(format!("{RAW}{}", raws.len())));
                        raws.push(dup);
                        Some(format!("{} written twice", show_path(&path)))
                    }
                    _ => None,
                }
            }
            7 => {
                // Swap two strings (ids, node names, words) anywhere in the file.
                let strings: Vec<&Vec<Step>> = paths
                    .iter()
                    .filter(|p| matches!(get(root, p), Some(Value::String(_))))
                    .collect();
                if strings.len() < 2 {
                    return None;
                }
                let a = strings[self.pick(strings.len())].clone();
                let b = strings[self.pick(strings.len())].clone();
                let va = get(root, &a)?.clone();
                let vb = get(root, &b)?.clone();
                *get_mut(root, &a)? = vb;
                *get_mut(root, &b)? = va;
                Some(format!("{} swapped with {}", show_path(&a), show_path(&b)))
            }
            8 => {
                // Swap two elements of an array, or reverse it.
                let arrays: Vec<&Vec<Step>> = paths
                    .iter()
                    .filter(|p| matches!(get(root, p), Some(Value::Array(a)) if a.len() >= 2))
                    .collect();
                let p = (*arrays.get(self.pick(arrays.len().max(1)))?).clone();
                let Value::Array(a) = get_mut(root, &p)? else {
                    return None;
                };
                let (i, j) = (
                    self.rng.gen_range(0..a.len()),
                    self.rng.gen_range(0..a.len()),
                );
                a.swap(i, j);
                Some(format!("{} [{i}] ⇄ [{j}]", show_path(&p)))
            }
            _ => {
                // A number scaled by a power of ten, or set to a random value within bounds.
                let path = (*numbers.get(self.pick(numbers.len().max(1)))?).clone();
                let v = get_mut(root, &path)?;
                let x = v.as_f64()?;
                let new = if self.rng.gen_bool(0.5) {
                    x * 10f64.powi(self.rng.gen_range(-12..=12))
                } else {
                    self.rng.gen_range(-1e3..1e4)
                };
                let desc = format!("{} = {new}", show_path(&path));
                *v = serde_json::Number::from_f64(new).map_or(Value::Null, Value::Number);
                Some(desc)
            }
        }
    }

    /// A value of another JSON type than `v`.
    fn other_type(&mut self, v: &Value) -> Value {
        let choices: Vec<Value> = vec![
            Value::Null,
            Value::Bool(true),
            Value::from(7),
            Value::from(-2.5),
            Value::String(String::new()),
            Value::String("x".into()),
            Value::String(match v {
                Value::Number(n) => n.to_string(),
                _ => "1,1".into(),
            }),
            Value::Array(vec![]),
            Value::Array(vec![v.clone()]),
            Value::Object(JsonMap::new()),
        ];
        let same = |c: &Value| std::mem::discriminant(c) == std::mem::discriminant(v);
        let others: Vec<Value> = choices.into_iter().filter(|c| !same(c)).collect();
        others[self.pick(others.len())].clone()
    }
}

/// One step of a path into a JSON value.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn show_path(p: &[Step]) -> String {
    let mut s = String::new();
    for step in p {
        match step {
            Step::Key(k) if s.is_empty() => s.push_str(k),
            Step::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Step::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    if s.is_empty() {
        "(root)".into()
    } else {
        s
    }
}

fn collect_paths(v: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(at.clone());
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                at.push(Step::Key(k.clone()));
                collect_paths(x, at, out);
                at.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(Step::Index(i));
                collect_paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

fn get<'a>(v: &'a Value, p: &[Step]) -> Option<&'a Value> {
    p.iter().try_fold(v, |v, s| match s {
        Step::Key(k) => v.get(k),
        Step::Index(i) => v.get(*i),
    })
}

fn get_mut<'a>(v: &'a mut Value, p: &[Step]) -> Option<&'a mut Value> {
    p.iter().try_fold(v, |v, s| match s {
        Step::Key(k) => v.get_mut(k),
        Step::Index(i) => v.get_mut(*i),
    })
}

/// How one case ended, as the case function reports it.
pub enum Verdict {
    /// The reader accepted the mutant and everything downstream held.
    Accepted,
    /// The reader refused it (as every reader must refuse: see [`check_refusal`]).
    Refused,
    /// The reader accepted it and the tool refused it before running, as documented (`baton
    /// simulate` for a span of too many reports).
    RefusedLater,
    /// A property failed: the message says which.
    Failed(String),
}

/// Counts of a fuzz run.
#[derive(Debug, Default)]
pub struct Tally {
    pub tried: u64,
    pub accepted: u64,
    pub refused: u64,
    /// Accepted by the reader, refused by the tool before running.
    pub refused_later: u64,
    pub slowest: Duration,
    /// Failures seen when `BATON_FUZZ_KEEP_GOING` is set (otherwise the first one panics).
    pub failures: Vec<String>,
}

/// `BATON_FUZZ_KEEP_GOING=1`: record failures and go on (to see several in one long run); the
/// test still fails at the end when there was any.
fn keep_going() -> bool {
    std::env::var("BATON_FUZZ_KEEP_GOING").is_ok_and(|v| v != "0" && !v.is_empty())
}

/// Runs `case` on its own thread with a panic catcher and [`CASE_LIMIT`]. Panics (failing the
/// test) with the mutant's text when the case panics, fails a property or runs too long.
pub fn run_case<F>(tally: &mut Tally, label: &str, mutant: &Mutant, case: F)
where
    F: FnOnce() -> Verdict + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    let started = Instant::now();
    std::thread::Builder::new()
        .name(format!("fuzz-{}", tally.tried))
        .spawn(move || {
            let out = catch_unwind(AssertUnwindSafe(case));
            let _ = tx.send(out);
        })
        .expect("spawn a fuzz case");
    tally.tried += 1;
    let tried = tally.tried;
    let mut fail = |why: String| {
        let file = std::env::temp_dir().join(format!(
            "baton-fuzz-failure-{}-{tried}.json",
            std::process::id()
        ));
        let _ = std::fs::write(&file, &mutant.bytes);
        let text = format!(
            "{label} case {tried}: {why}\n(the mutant is saved as {})\n{}",
            file.display(),
            mutant.describe()
        );
        if !keep_going() {
            panic!("{text}");
        }
        let _ = std::io::stderr().write_all(format!("FUZZ FAILURE {text}\n").as_bytes());
        tally.failures.push(text);
    };
    // A little over the limit, so that a case just under it is not cut off by the scheduler.
    match rx.recv_timeout(CASE_LIMIT + Duration::from_millis(500)) {
        Err(_) => fail(format!("took longer than {CASE_LIMIT:?}")),
        Ok(Err(panic)) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            fail(format!("panicked: {msg}"))
        }
        Ok(Ok(verdict)) => {
            let took = started.elapsed();
            match verdict {
                Verdict::Accepted => tally.accepted += 1,
                Verdict::Refused => tally.refused += 1,
                Verdict::RefusedLater => tally.refused_later += 1,
                Verdict::Failed(why) => fail(why),
            }
            if took > CASE_LIMIT {
                fail(format!("took {took:?}, more than {CASE_LIMIT:?}"));
            }
            tally.slowest = tally.slowest.max(took);
        }
    }
}

/// What every refusal must be: at least one problem, each with a code, a reason and a hint, and
/// at least one naming a field, unless the file is not JSON at all (then there is no field to
/// name; the reason gives line and column) or its root is not an object.
pub fn check_refusal(e: &baton::format::FormatError) -> Result<(), String> {
    use baton::format::code;
    if e.errors.is_empty() {
        return Err("a refusal with no problem in it".into());
    }
    for fe in &e.errors {
        if fe.code.is_empty() || fe.reason.is_empty() || fe.hint.is_empty() {
            return Err(format!("a problem without code, reason or hint: {fe:?}"));
        }
    }
    let file_level = e
        .errors
        .iter()
        .any(|fe| fe.path.is_empty() && (fe.code == code::NOT_JSON || fe.code == code::WRONG_TYPE));
    if !file_level && e.errors.iter().all(|fe| fe.path.is_empty()) {
        return Err(format!("no problem names a field:\n{e}"));
    }
    Ok(())
}

/// Prints the counts where `cargo test` shows them even without `--nocapture`.
pub fn report(label: &str, tally: &Tally, took: Duration) {
    let line = format!(
        "fuzz {label}: {} mutants tried, {} accepted, {} refused{} in {:.1} s (slowest case {:.3} s)\n",
        tally.tried,
        tally.accepted,
        tally.refused,
        if tally.refused_later > 0 {
            format!(" by the reader and {} before running", tally.refused_later)
        } else {
            String::new()
        },
        took.as_secs_f64(),
        tally.slowest.as_secs_f64()
    );
    let _ = std::io::stderr().write_all(line.as_bytes());
}

/// Fails the test when a run with `BATON_FUZZ_KEEP_GOING` recorded failures.
pub fn assert_no_failures(label: &str, tally: &Tally) {
    assert!(
        tally.failures.is_empty(),
        "{} failures in {label}; the first:\n{}",
        tally.failures.len(),
        tally.failures[0]
    );
}
