//! Running long library calls without the GIL, interruptibly, and never letting a panic out.
//!
//! [`run`] hands the work to a thread of its own and waits for it with the GIL released, so
//! other Python threads (and the other calls of a thread pool) run meanwhile. Every
//! [`POLL`] it takes the GIL back for a moment to ask Python whether a signal arrived: Ctrl-C
//! then raises `KeyboardInterrupt` in the caller at once. The library's planner has no
//! cancellation point, so the abandoned worker finishes its (now unwanted) computation in the
//! background and its result is dropped; it owns all its inputs, so nothing it touches is
//! shared with Python. A panic in the worker becomes [`crate::errors::InternalError`].
//!
//! Short calls (reading a file, checking a small plan) run inline with [`quiet`], which only
//! catches panics.

use crate::errors::{internal, panic_message};
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::Duration;

/// How often a waiting call looks for signals (Ctrl-C).
const POLL: Duration = Duration::from_millis(50);

/// Runs `work` on a worker thread with the GIL released; `KeyboardInterrupt` (or any exception
/// a signal handler raises) interrupts the wait.
pub fn run<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("baton-call".to_string())
        .spawn(move || {
            let out = catch_unwind(AssertUnwindSafe(work)).map_err(|p| panic_message(&*p));
            // The caller may have gone (interrupted): then nobody wants the result.
            let _ = tx.send(out);
        })
        .map_err(|e| internal(&format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver goes into the GIL-free closure and comes back out (it is `Send`, not
        // `Sync`, so it cannot be borrowed there).
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(Ok(value)) => return Ok(value),
            Ok(Err(message)) => return Err(internal(&message)),
            Err(mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(internal("the worker thread ended without an answer"))
            }
        }
    }
}

/// Runs `work` here, the GIL released, turning a panic into `InternalError`. For calls too short
/// to be worth a thread, or that borrow what they work on.
pub fn quiet<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    py.detach(|| catch_unwind(AssertUnwindSafe(work)))
        .map_err(|p| internal(&panic_message(&*p)))
}
