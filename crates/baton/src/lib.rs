//! # Baton: online pickup-and-delivery planning with transfers
//!
//! A planning library for fleets of mobile robots that pick items up and deliver them within
//! time windows, handing items from one robot to another when that is cheaper or sooner — the
//! auction of Coltin & Veloso, "Online Pickup and Delivery Planning with Transfers for Mobile
//! Robots".
//!
//! ## Layout
//! - [`units`]: `Time`, `Dist`, `Cost` newtypes.
//! - [`map`]: the [`map::Map`] trait; grid, Euclidean and graph maps.
//! - [`model`]: robots, items, parameters, scenarios.
//! - [`schedule`]: actions, plans, schedules.
//! - [`stn`]: the temporal network: earliest and latest times, deadlock detection.
//! - [`insert`]: the insertion heuristic (evaluate, then apply).
//! - [`auction`]: Algorithm 1.
//! - [`improve`]: the schedule improver (ruin and recreate within a budget).
//! - [`check`]: the independent schedule checker.
//! - [`tol`]: every numeric tolerance the planner uses.
//! - [`mod@format`]: the `baton-scenario/1` and `baton-plan/1` files.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod auction;
pub mod check;
pub mod delta;
pub mod format;
pub mod improve;
pub mod insert;
pub mod map;
pub mod model;
pub mod moves;
pub mod online;
pub mod points;
pub mod schedule;
pub mod stn;
pub(crate) mod timing;
pub mod tol;
pub mod transfer;
pub mod units;
