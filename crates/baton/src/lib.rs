//! # Baton: online pickup-and-delivery planning with transfers
//!
//! A planning library for fleets of mobile robots that pick items up and deliver them within
//! time windows, handing items from one robot to another when that is cheaper or sooner — the
//! auction of Coltin & Veloso, "Online Pickup and Delivery Planning with Transfers for Mobile
//! Robots".
//!
//! ## Where to start
//! - **Offline**: [`auction::solve`] plans a [`model::Scenario`]; [`check::check`] validates the
//!   plan; [`mod@format`] reads and writes both.
//! - **Online**: [`online::Planner`] (`request`, `advance`, `cancel`, …) keeps one schedule alive.
//! - **One bid**: [`auction::Auction::run`] → the round loop (`auction/mod.rs`, Algorithm 1) →
//!   insertion bids ([`insert::best_insertion`]) and transfer bids
//!   ([`transfer::best_transfer_parts`] → `transfer/mod.rs` `search_transfer` → `holder.rs`,
//!   `delivers.rs` / `retrieves.rs`, `bounds.rs`, `price.rs`) → pricing
//!   ([`delta::Evaluator::delta_below`] on the timing kernel, `timing/`) → the winners applied
//!   ([`moves::apply`]) → plans re-timed ([`stn::refresh`]). The lower bounds are listed, with
//!   their proofs and guarding tests, in `docs/transfer-bounds.md`.
//!
//! ## Modules
//! - [`units`]: `Time`, `Dist`, `Cost` newtypes.
//! - [`tol`]: every numeric tolerance the planner uses.
//! - [`map`]: the [`map::Map`] trait; grid, Euclidean and graph maps.
//! - [`model`]: robots, items, parameters, scenarios.
//! - [`schedule`]: actions, plans, schedules, time bounds, lateness.
//! - `timing` (crate-private): the timing kernel — slot graph, forward pass, delay walk.
//! - [`stn`]: the temporal network over whole plans: earliest and latest times, deadlocks.
//! - [`delta`]: pricing a candidate move incrementally, without touching the schedule.
//! - [`moves`]: a move (the new sequences a bid gives some robots) and applying it.
//! - [`insert`]: the insertion heuristic.
//! - [`points`]: transfer-point choosers.
//! - [`transfer`]: `insert_transfer(m, r, s)`, joint bids and their lower bounds.
//! - [`auction`]: Algorithm 1, the bid book, the plan index of the transfer rounds, the fleet
//!   rule, resale, rejection reasons.
//! - [`relay`]: empty relays (a robot that hands an item on where it received it, at once) and
//!   collapsing them into one hand-over.
//! - [`improve`]: the schedule improver (ruin and recreate within a budget).
//! - [`online`]: the online planner (Section V), with request validation and lateness.
//! - [`check`]: the independent schedule checker.
//! - [`deadline`]: when budgeted work stops, checked inside the long loops.
//! - [`mod@format`]: the `baton-scenario/1` and `baton-plan/1` files, plan summaries.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod auction;
pub mod check;
pub mod deadline;
pub mod delta;
pub mod format;
pub mod improve;
pub mod insert;
pub mod map;
pub mod model;
pub mod moves;
pub mod online;
pub mod points;
pub mod relay;
pub mod schedule;
pub mod stn;
pub(crate) mod timing;
pub mod tol;
pub mod transfer;
pub mod units;
