//! # baton-sim: generators, simulator and experiments for Baton
//!
//! ## Layout
//! - [`generate`]: the paper's grid scenario, under either reading of its window;
//!   [`building`]: an office tower of floors joined by lifts.
//! - [`bound`]: the lower bound of the experiments' "cost / bound" columns.
//! - [`lilim_gen`]: Li & Lim-style PDPTW instances of any size, in their text format.
//! - [`sim`]: the execution simulator (robots drive the online planner's schedule, with faults).
//! - [`faults`]: fault specifications (delays, deaths, cancellations, blocked edges).
//! - [`experiment`]: the paper's Fig. 6 experiment, online (and offline, optionally improved),
//!   with and without transfers: runs, statistics, CSV and tables.
//! - [`building_study`]: the building study (issue 22): paired runs with and without transfers
//!   on the tower and an imported office graph, across fleet mixes and window kinds.
//! - [`plot`]: the experiments' figures (PNG and SVG).
//! - [`lilim`], [`pdpt`], [`rmf`]: readers of outside formats (Li & Lim and PDPT instances,
//!   Open-RMF navigation graphs), sharing [`bench::ImportError`].
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bench;
pub mod bound;
pub mod building;
pub mod building_study;
pub mod experiment;
pub mod faults;
pub mod generate;
pub mod lilim;
pub mod lilim_gen;
pub mod pdpt;
pub mod plot;
pub mod rmf;
pub mod sim;
