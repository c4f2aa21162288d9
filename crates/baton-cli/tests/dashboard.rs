//! The dashboard in a real browser: the real `baton serve --demo` binary on a free loopback
//! port, driven by `tests/browser/dashboard.mjs` (playwright-core) in Debian's headless
//! Chromium. The script signs in, requests a delivery through the form and sees it delivered by
//! the demo fleet, cancels another, and as the operator marks a robot dead and sees its work
//! re-planned (see the script for each step); and `usability.mjs`, the page for the people who
//! use it (issue 24: following a request, form errors, alerts, undo, phone, accessibility).
//!
//! It needs Node.js, Chromium (`/usr/bin/chromium`, or `BATON_CHROMIUM`) and
//! `tests/browser/node_modules`: `scripts/test` installs what is missing. Without them the test
//! fails and says how to install them; it never skips.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Kills the server when the test ends, however it ends.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn browser_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/browser")
}

/// What the browser test needs, or why it cannot run (with the command that fixes it).
fn prerequisites() -> Result<(), String> {
    let node = Command::new("node").arg("--version").output();
    if !node.is_ok_and(|o| o.status.success()) {
        return Err("Node.js is missing: install it (Debian: apt-get install nodejs npm), then run scripts/test".into());
    }
    let chromium = std::env::var("BATON_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    if !Path::new(&chromium).exists() {
        return Err(format!(
            "Chromium is missing at {chromium}: apt-get install chromium (scripts/test does this when run as root), or set BATON_CHROMIUM"
        ));
    }
    for module in ["playwright-core", "axe-core"] {
        if !browser_dir().join("node_modules").join(module).exists() {
            return Err(format!(
                "{module} is missing: npm ci --prefix tests/browser (scripts/test does this)"
            ));
        }
    }
    Ok(())
}

/// Starts the demo: no random demo requests (the test makes its own), time ×20, a fresh store.
/// Returns the server and its base URL, read from its first line.
fn start_demo(data: &Path) -> (Server, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--demo", "--demo-every", "0", "--speedup", "20"])
        .args(["--addr", "127.0.0.1:0", "--data"])
        .arg(data)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("baton serve starts");
    let stderr = child.stderr.take().expect("stderr piped");
    let server = Server(child);
    let (tx, rx) = mpsc::channel();
    // Read (and keep draining) what the server prints, so it never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on ").nth(1) {
                let url = rest
                    .split_whitespace()
                    .next()
                    .unwrap_or_default()
                    .to_string();
                let _ = tx.send(url);
            }
            if line.contains("panicked") {
                eprintln!("server: {line}");
            }
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(30))
        .expect("baton serve prints the address it listens on");
    (server, url)
}

#[test]
fn dashboard_in_headless_chromium() {
    run_script("dashboard.mjs", "dashboard-map.png");
}

/// Issue 24: the page for the people who use it (tests/browser/usability.mjs: follow my
/// request, form errors, alerts, operator undo, phone layout, axe-core, live region).
#[test]
fn usability_in_headless_chromium() {
    run_script("usability.mjs", "dashboard-phone-cards.png");
}

/// Runs `tests/browser/SCRIPT` against a fresh demo server and checks that it passed and took
/// the screenshot `shot`.
fn run_script(script: &str, shot: &str) {
    if let Err(why) = prerequisites() {
        panic!("the dashboard browser test cannot run: {why}");
    }
    let data = tempfile::tempdir().unwrap();
    let (_server, url) = start_demo(data.path());
    // Secrets files are written before the server listens; the demo key just after.
    for _ in 0..100 {
        if data.path().join("demo-person-key").exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let shots = std::env::var("BATON_DASHBOARD_SHOTS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| data.path().join("shots"));
    let out = Command::new("node")
        .arg(browser_dir().join(script))
        .arg(&url)
        .arg(data.path())
        .arg(&shots)
        .stdin(Stdio::null())
        .output()
        .expect("node runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{stdout}");
    assert!(
        out.status.success(),
        "the browser test failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains("all steps passed"), "{stdout}");
    assert!(shots.join(shot).exists(), "{shot} taken");
}
