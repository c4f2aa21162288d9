//! What the tests that run the real `baton serve` share: a free loopback port, and waiting
//! for the server to answer.
#![allow(dead_code)]

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// A loopback port nobody listens on now, never handed out twice by this process, and below
/// the kernel's ephemeral range (32768 and up on Linux).
///
/// The tests kill a server and restart it on the same port, while other tests of the same
/// binary start servers in parallel. A port from `bind(0)` is an ephemeral one: while the
/// killed server was down, another test's `bind(0)` could be handed it, and the restart would
/// then fail to listen while the test talked to the other test's server (its tokens refused:
/// seen once in CI). Ports counted out of 20000–29999 by one process-wide counter cannot be
/// handed to anyone else that way.
pub fn free_port() -> u16 {
    static NEXT: AtomicU32 = AtomicU32::new(0);
    // Test binaries run one at a time; the offset keeps two of them from one start apart anyway.
    let offset = (std::process::id() % 50) * 200;
    for _ in 0..10_000 {
        let i = NEXT.fetch_add(1, Ordering::Relaxed);
        let port = (20_000 + (offset + i) % 10_000) as u16;
        if std::net::TcpListener::bind(("127.0.0.1", port)).is_ok() {
            return port;
        }
    }
    panic!("no free loopback port in 20000-29999")
}

/// Waits until `GET {base}/healthz` answers 200 (at most a minute: a start replays the log).
pub async fn wait_up(c: &reqwest::Client, base: &str) {
    let end = Instant::now() + Duration::from_secs(60);
    while Instant::now() < end {
        if let Ok(r) = c.get(format!("{base}/healthz")).send().await {
            if r.status().is_success() {
                return;
            }
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    panic!("the server did not come up");
}
