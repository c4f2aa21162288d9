//! # baton-sim: generators, simulator and experiments for Baton
//!
//! ## Layout
//! - [`generate`]: the paper's grid scenario and its lower bound; [`building`]: an office
//!   tower of floors joined by lifts.
//! - [`sim`]: the execution simulator (robots drive the online planner's schedule, with faults).
//! - [`faults`]: fault specifications (delays, deaths, cancellations, blocked edges).
//! - [`experiment`]: the paper's Fig. 6 experiment, online, with and without transfers: runs,
//!   statistics, CSV and table.
//! - [`plot`]: its figures (PNG and SVG).
//! - [`lilim`], [`pdpt`], [`rmf`]: readers of outside formats (Li & Lim and PDPT instances,
//!   Open-RMF navigation graphs), sharing [`bench::ImportError`].
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bench;
pub mod building;
pub mod experiment;
pub mod faults;
pub mod generate;
pub mod lilim;
pub mod pdpt;
pub mod plot;
pub mod rmf;
pub mod sim;
