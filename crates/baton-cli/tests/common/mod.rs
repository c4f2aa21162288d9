//! Running the `baton` binary from the CLI tests.

use std::process::{Command, Stdio};

/// What one run of `baton` produced.
pub struct Run {
    /// Exit code (-1 for a signal).
    pub code: i32,
    /// What it printed on stdout.
    pub stdout: String,
    /// What it printed on stderr.
    pub stderr: String,
}

impl Run {
    /// Asserts the exit code, showing everything the command printed when it differs.
    pub fn expect(self, code: i32) -> Run {
        assert_eq!(
            self.code, code,
            "exit code\n--- stdout\n{}\n--- stderr\n{}",
            self.stdout, self.stderr
        );
        self
    }
}

/// Runs `baton` with `args` and no standard input; a panic fails the test.
pub fn exec<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the baton binary runs");
    let run = Run {
        // A signal (no code) is never a valid outcome; -1 fails every expectation.
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(
        !run.stderr.contains("panicked"),
        "baton panicked:\n{}",
        run.stderr
    );
    run
}
