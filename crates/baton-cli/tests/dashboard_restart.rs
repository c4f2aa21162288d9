//! The dashboard tells the truth after outages, in a real browser: the real `baton serve --demo`
//! on a free loopback port, the page driven by `tests/browser/restart.mjs` (playwright-core) in
//! Debian's headless Chromium, signed in as the operator with requests live.
//!
//! The script first takes the page offline while the server carries on (a hard-window request
//! is dropped by re-planning, another cancelled), then asks this test to kill the server with
//! SIGKILL, keeps it down about five seconds, and asks for it to be started again on the same
//! data folder and port. Each time it checks the disconnected banner and the stopped clock
//! while the server cannot be reached, and that within 5 s of the page reconnecting every
//! request row and robot row equals the server's (`GET /api/v1/requests`, `/robots`) and the
//! banner is gone. It asks by printing `@@ kill` or `@@ start`; this test answers `ok` on its
//! stdin once done.
//!
//! Needs what `tests/dashboard.rs` needs (Node.js, Chromium, `tests/browser/node_modules`);
//! without them it fails saying how to install them, it never skips.

mod server;
use server::free_port;

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// How long the whole browser script may take before the test gives up on it.
const SCRIPT_LIMIT: Duration = Duration::from_secs(300);

/// Kills the process when the test ends, however it ends.
struct Killed(Child);

impl Drop for Killed {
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
    if !browser_dir().join("node_modules/playwright-core").exists() {
        return Err(
            "playwright-core is missing: npm ci --prefix tests/browser (scripts/test does this)"
                .into(),
        );
    }
    Ok(())
}

/// Starts the demo on `port` with data in `data`: no random demo requests (the script makes
/// its own), time ×20. Returns once it listens, with its base URL; None if it exited first.
fn start_demo(data: &Path, port: u16) -> Option<(Killed, String)> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--demo", "--demo-every", "0", "--speedup", "20"])
        .arg("--addr")
        .arg(format!("127.0.0.1:{port}"))
        .arg("--data")
        .arg(data)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("baton serve starts");
    let stderr = child.stderr.take().expect("stderr piped");
    let server = Killed(child);
    let (tx, rx) = mpsc::channel();
    // Read (and keep draining) what the server prints, so it never blocks on a full pipe.
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if let Some(rest) = line.split("listening on ").nth(1) {
                let url = rest.split_whitespace().next().unwrap_or_default();
                let _ = tx.send(url.to_string());
            }
            if line.contains("panicked") || line.contains("error") {
                eprintln!("server: {line}");
            }
        }
    });
    let url = rx.recv_timeout(Duration::from_secs(30)).ok()?;
    Some((server, url))
}

/// Starts it again on the same port, trying for a few seconds if the port is not free yet.
fn restart_demo(data: &Path, port: u16) -> (Killed, String) {
    for _ in 0..10 {
        if let Some(s) = start_demo(data, port) {
            return s;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    panic!("baton serve did not start again on port {port}");
}

fn answer(stdin: &mut ChildStdin, line: &str) {
    writeln!(stdin, "{line}").expect("the script reads its stdin");
    stdin.flush().expect("flush");
}

#[test]
fn dashboard_tells_the_truth_after_a_restart() {
    if let Err(why) = prerequisites() {
        panic!("the dashboard browser test cannot run: {why}");
    }
    let data = tempfile::tempdir().unwrap();
    let port = free_port();
    let (server, url) = start_demo(data.path(), port).expect("baton serve --demo listens");
    let mut server = Some(server);
    for _ in 0..100 {
        if data.path().join("demo-person-key").exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let shots = std::env::var("BATON_DASHBOARD_SHOTS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| data.path().join("shots"));
    let mut node = Command::new("node")
        .arg(browser_dir().join("restart.mjs"))
        .arg(&url)
        .arg(data.path())
        .arg(&shots)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("node runs");
    let mut stdin = node.stdin.take().expect("stdin piped");
    let stdout = node.stdout.take().expect("stdout piped");
    let stderr = node.stderr.take().expect("stderr piped");
    let node = Killed(node);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let errs = std::thread::spawn(move || {
        let mut s = String::new();
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            s.push_str(&line);
            s.push('\n');
        }
        s
    });
    let deadline = std::time::Instant::now() + SCRIPT_LIMIT;
    let mut out = String::new();
    let mut kills = 0;
    loop {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        let line = match rx.recv_timeout(left) {
            Ok(line) => line,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                panic!("the browser script took over {SCRIPT_LIMIT:?}:\n{out}")
            }
        };
        println!("{line}");
        out.push_str(&line);
        out.push('\n');
        match line.trim() {
            "@@ kill" => {
                // Child::kill is SIGKILL on Unix: no shutdown, no last words.
                drop(server.take());
                kills += 1;
                answer(&mut stdin, "ok killed");
            }
            "@@ start" => {
                let (s, again) = restart_demo(data.path(), port);
                assert_eq!(again, url, "the server back at the same address");
                server = Some(s);
                answer(&mut stdin, &format!("ok {again}"));
            }
            _ => {}
        }
    }
    drop(stdin);
    let mut node = node;
    let status = node.0.wait().expect("node exits");
    let stderr = errs.join().unwrap_or_default();
    assert!(
        status.success(),
        "the browser test failed:\n{out}\n{stderr}"
    );
    assert!(out.contains("all steps passed"), "{out}");
    assert_eq!(kills, 1, "the script killed the server once");
    assert!(shots.join("banner-1366x768.png").exists());
    assert!(shots.join("banner-390x844.png").exists());
}
