//! # baton-sim: generators, simulator and experiments for Baton
//!
//! ## Layout
//! - [`generate`]: the paper's grid scenario and its lower bound.
//! - [`sim`]: the execution simulator (robots drive the online planner's schedule, with faults).
//! - [`faults`]: fault specifications (delays, deaths, cancellations, blocked edges).
//! - [`experiment`]: the paper's Fig. 6 experiment, online, with and without transfers: runs,
//!   statistics, CSV and table.
//! - [`plot`]: its figures (PNG and SVG).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bench;
pub mod experiment;
pub mod faults;
pub mod generate;
pub mod lilim;
pub mod pdpt;
pub mod plot;
pub mod sim;
