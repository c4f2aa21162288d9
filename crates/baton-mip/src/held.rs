//! Time limits that hold although HiGHS does not hold them itself.
//!
//! HiGHS checks its `time_limit` between steps, not inside them, and one round of its presolve
//! can run for seconds past a short limit on a large model (docs/mip.md, measured on Li & Lim
//! lr101). A thread running HiGHS cannot be stopped from outside. So a caller that must answer
//! by a deadline runs the solve on a worker thread and waits for it only until
//! [`answer_by`] the limit: [`within_limit`]. When the worker has not returned, the caller
//! answers without it (the offline command with the warm start, the online replanner by
//! declining the request, which the auction then plans), and the worker runs on until HiGHS
//! looks at its clock and returns, its result dropped.
//!
//! **No pile-up.** A worker left running holds a [`Busy`] flag until it returns. The online
//! replanner starts no new solve while the flag is held: a request that comes meanwhile is
//! declined at once and planned by the auction, so at most one abandoned solve runs at any
//! time, on top of the caller's own thread.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

/// When a solve with a time limit of `s` seconds must have answered: within the budget
/// guarantee of docs/benchmarks.md (max(1.1·S, S + 0.2 s)), less a margin for what the caller
/// does with the answer (check it, write it, apply it).
pub fn answer_by(s: f64) -> Duration {
    Duration::from_secs_f64((1.05 * s).max(s + 0.1).max(0.0))
}

/// Whether a worker started by [`within_limit`] is still running (shared with the worker,
/// which clears it when it returns, whether or not anyone still waits for it).
#[derive(Clone, Debug, Default)]
pub struct Busy(Arc<AtomicBool>);

impl Busy {
    /// A flag no worker holds.
    pub fn new() -> Self {
        Busy::default()
    }

    /// Whether a worker holds it.
    pub fn held(&self) -> bool {
        self.0.load(Ordering::Acquire)
    }
}

/// Runs `work` on a worker thread and waits for its result until [`answer_by`] `limit`
/// seconds (for ever when `limit` is `None`, on the calling thread then). `None` when the
/// worker had not returned by then, or stopped without a result (it panicked); the worker
/// then runs on, holding `busy` until it returns. A worker that answered in time has let go
/// of `busy` before this returns.
pub fn within_limit<T, F>(limit: Option<f64>, busy: &Busy, work: F) -> Option<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let Some(limit) = limit else {
        return Some(work());
    };
    let (tx, rx) = mpsc::channel();
    let flag = busy.0.clone();
    flag.store(true, Ordering::Release);
    let spawned = std::thread::Builder::new()
        .name("baton-mip-solve".into())
        .spawn(move || {
            // Cleared even when `work` panics, so a failed solve never blocks later ones.
            struct Clear(Arc<AtomicBool>);
            impl Drop for Clear {
                fn drop(&mut self) {
                    self.0.store(false, Ordering::Release);
                }
            }
            let clear = Clear(flag);
            let out = work();
            // Cleared before the result is sent, so a caller that has it never sees the flag
            // still held (its next request would be declined for nothing).
            drop(clear);
            // The receiver may be gone (the caller answered without this result).
            let _ = tx.send(out);
        });
    if spawned.is_err() {
        busy.0.store(false, Ordering::Release);
        return None;
    }
    rx.recv_timeout(answer_by(limit)).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn answer_by_stays_inside_the_budget_guarantee() {
        for s in [0.0, 0.05, 0.5, 1.0, 2.0, 10.0, 100.0] {
            let d = answer_by(s).as_secs_f64();
            assert!(d >= s, "{s}: {d}");
            assert!(d <= (1.1 * s).max(s + 0.2), "{s}: {d}");
        }
    }

    #[test]
    fn a_worker_past_the_limit_is_left_holding_the_flag_and_releases_it() {
        let busy = Busy::new();
        let t0 = Instant::now();
        let (go_tx, go_rx) = mpsc::channel::<()>();
        let out = within_limit(Some(0.05), &busy, move || {
            let _ = go_rx.recv(); // blocks until the test lets it return
            7
        });
        let waited = t0.elapsed().as_secs_f64();
        assert_eq!(out, None);
        assert!(
            waited >= 0.05,
            "answered after {waited} s, before the limit"
        );
        assert!(busy.held(), "the abandoned worker holds the flag");
        go_tx.send(()).unwrap();
        let until = Instant::now() + Duration::from_secs(10);
        while busy.held() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(!busy.held(), "the worker cleared the flag when it returned");
    }

    #[test]
    fn a_worker_within_the_limit_answers_and_a_panicking_one_releases_the_flag() {
        let busy = Busy::new();
        for k in 0..200 {
            assert_eq!(within_limit(Some(5.0), &busy, move || k), Some(k));
            assert!(
                !busy.held(),
                "a worker that answered no longer holds the flag"
            );
        }
        assert_eq!(within_limit(None, &busy, || 4), Some(4));
        let out: Option<u32> = within_limit(Some(5.0), &busy, || panic!("solver failed"));
        assert_eq!(out, None);
        let until = Instant::now() + Duration::from_secs(10);
        while busy.held() && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(!busy.held());
    }
}
