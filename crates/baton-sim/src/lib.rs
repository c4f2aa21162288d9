//! # baton-sim: generators, simulator and experiments for Baton
//!
//! ## Layout
//! - [`generate`]: the paper's grid scenario and its lower bound.
//! - [`sim`]: the execution simulator (robots drive the online planner's schedule, with faults).
//! - [`faults`]: fault specifications (delays, deaths, cancellations, blocked edges).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod faults;
pub mod generate;
pub mod sim;
