//! # `baton`: the command line of Baton
//!
//! Generates scenarios, plans them with the auction of Coltin & Veloso, and checks plans with the
//! independent checker. Files are `baton-scenario/1` and `baton-plan/1` JSON (docs/formats.md).
//!
//! ```text
//! baton generate grid --items 240 --seed 1 --out s.json
//! baton solve s.json --out p.json        # summary on stderr, plan to p.json
//! baton check s.json p.json              # exit 0 valid, 1 invalid
//! baton simulate s.json --out h.json     # online, in simulated time; the history re-checked
//! baton experiment fig6 --trials 10      # the paper's Fig. 6, with and without transfers
//! baton serve --demo                     # the fleet server with a simulated office fleet
//! baton fleet-sim --server http://127.0.0.1:8080   # simulated robots over the HTTP API
//! baton mip s.json --online --compare    # the optimal MIP without transfers, re-solved online
//! baton example cobot-a --svg a.svg      # the paper's Fig. 4 on an office floor
//! ```
//!
//! ## Exit codes
//! - 0: done (for `check`: the plan is valid);
//! - 1: `check` found violations, `simulate` produced an invalid history, or `experiment` had
//!   invalid or timed-out runs;
//! - 2: the input could not be used (missing or unreadable file, invalid JSON or scenario, bad
//!   arguments), with every problem of the file listed on stderr; or the output could not be
//!   written.
//!
//! ## Layout
//! - `generate`: `baton generate grid`.
//! - `solve`: `baton solve`.
//! - `check`: `baton check`.
//! - `simulate`: `baton simulate`.
//! - `experiment`: `baton experiment fig6`; `experiment_building`: `baton experiment building`.
//! - `serve`: `baton serve` (the HTTP API, `baton_server`).
//! - `fleet_sim`: `baton fleet-sim`, and its `--load` benchmark.
//! - `server_io`: what `serve` and `fleet_sim` share (logging, the robot token file).
//! - `mip` (feature `mip`): `baton mip`, the optimal MIP baseline; `mip_bench`: `baton
//!   mip-bench`, its time against problem size.
//! - `example` (feature `mip`): `baton example cobot-a | cobot-b`, the paper's CoBot examples;
//!   `timeline` draws their robot timelines as SVG.
//! - `files`: reading inputs (every format error at once) and writing outputs.
//! - `show`: numbers and summaries as people read them.
//! - `window`: `--window`, the two readings of the paper's window (`generate`, `experiment`).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod bench;
mod check;
#[cfg(feature = "mip")]
mod example;
mod experiment;
mod experiment_building;
mod files;
mod fleet_sim;
mod generate;
mod generate_building;
mod import;
mod import_rmf;
#[cfg(feature = "mip")]
mod mip;
#[cfg(feature = "mip")]
mod mip_bench;
mod scale;
mod serve;
mod server_io;
mod show;
mod simulate;
mod solve;
#[cfg(feature = "mip")]
mod timeline;
mod vda;
mod window;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Online pickup-and-delivery planning with transfers for robot fleets.
#[derive(Debug, Parser)]
#[command(name = "baton", version, about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// Write a generated scenario (`baton-scenario/1`).
    #[command(subcommand)]
    Generate(generate::Generate),
    /// Plan every item of a scenario offline and write the plan (`baton-plan/1`).
    Solve(solve::SolveArgs),
    /// Check a plan against its scenario with the independent checker.
    Check(check::CheckArgs),
    /// Run a scenario online in simulated time (requests at their release times, optional
    /// faults), write the executed history and check it.
    Simulate(simulate::SimulateArgs),
    /// Run one of the paper's experiments.
    #[command(subcommand)]
    Experiment(experiment::Experiment),
    /// Convert a public benchmark instance (Li & Lim, PDPT) into a scenario.
    #[command(subcommand)]
    Import(import::Import),
    /// Plan public benchmark instances and compare with their published results.
    #[command(subcommand)]
    Bench(bench::Bench),
    /// Run the fleet server: HTTP API v1 with an embedded store (see docs/server.md).
    Serve(Box<serve::ServeArgs>),
    /// Simulated robots that drive against a server over its HTTP API; `--load` runs the load
    /// benchmark.
    FleetSim(fleet_sim::FleetSimArgs),
    /// Plan with the optimal MIP without transfers (HiGHS): offline, or `--online` re-solving
    /// at every request as the paper's earlier scheduler did.
    #[cfg(feature = "mip")]
    Mip(mip::MipArgs),
    /// Time the MIP on growing problems (robots × items, hard and soft) until it stops
    /// finishing within the limit; prints a Markdown table.
    #[cfg(feature = "mip")]
    MipBench(mip_bench::MipBenchArgs),
    /// The paper's CoBot examples (Section VI-A): `cobot-a` (Fig. 4), `cobot-b` (Fig. 5).
    #[cfg(feature = "mip")]
    #[command(subcommand)]
    Example(example::Example),
}

/// What a command reports back to `main`: success, or the exit code a finding calls for
/// (`check`, `simulate` and `experiment` have findings). Errors are returned separately and
/// always exit 2.
pub(crate) type Outcome = anyhow::Result<ExitCode>;

/// The exit code of a command that ran to the end: 0 when its verdict holds (`ok`: the
/// checker accepted every plan or history it made, every acknowledged request was durable),
/// 1 when not. Bad input exits 2 through the error path instead.
pub(crate) fn exit_code(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with code 0; usage errors to stderr with code 2.
            let _ = e.print();
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    let outcome = match cli.command {
        Command::Generate(g) => generate::run(g),
        Command::Solve(args) => solve::run(args),
        Command::Check(args) => check::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Experiment(e) => experiment::run(e),
        Command::Import(i) => import::run(i),
        Command::Bench(b) => bench::run(b),
        Command::Serve(a) => serve::run(*a),
        Command::FleetSim(a) => fleet_sim::run(a),
        #[cfg(feature = "mip")]
        Command::Mip(a) => mip::run(a),
        #[cfg(feature = "mip")]
        Command::MipBench(a) => mip_bench::run(a),
        #[cfg(feature = "mip")]
        Command::Example(e) => example::run(e),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }
}
