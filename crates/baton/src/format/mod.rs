//! File formats: `baton-scenario/1` (a problem) and `baton-plan/1` (a schedule or an executed
//! history), both JSON and both documented in `docs/formats.md`.
//!
//! Readers return every problem of a file at once ([`FormatError`]), each with a code, the field
//! path, the cause and what to do, so a user fixes a file in one go. Wire types are kept apart from
//! the domain types of [`crate::model`]: the scenario's are private to this module (the file is
//! the interface), the plan's are public in [`plan`] because tools exchange them.
//!
//! ## Layout
//! - `error`: [`FormatError`], [`FieldError`] and the error [`code`]s.
//! - [`bounds`]: the largest numbers and counts a file may hold, each with why it is safe.
//! - `decode`: walking parsed JSON field by field, collecting errors.
//! - `wire`: the scenario's serde types.
//! - `read`, `read_map`, `read_building` (a graph's levels, lifts, doors, zones, places):
//!   [`read_scenario`]; `feasible`: the checks that need distances (an end
//!   or dropoff no path reaches, a deadline no plan can meet).
//! - `write`, `write_building`: [`write_scenario`].
//! - [`plan`]: the plan file's serde types; `plan_io`: [`read_plan`], [`write_plan`], [`plan_file`].
//!
//! ```
//! use baton::format::{read_scenario, write_scenario};
//! let json = r#"{
//!   "format": "baton-scenario/1",
//!   "map": { "kind": "grid", "width": 4, "height": 4 },
//!   "robots": [{ "id": "r1", "start": "0,0", "capacity": 1, "speed": 1 }],
//!   "items": [{ "id": "m1", "pickup": "1,0", "dropoff": "4,4", "earliest": 0, "latest": 20 }]
//! }"#;
//! let sc = read_scenario(json).unwrap();
//! assert_eq!(sc.items[0].release.0, 0.0);
//! assert_eq!(read_scenario(&write_scenario(&sc)).unwrap().robots, sc.robots);
//!
//! let err = read_scenario(r#"{ "format": "baton-scenario/1", "robots": [], "items": [] }"#).unwrap_err();
//! assert!(err.has("missing_field", "map"));
//! ```

pub mod bounds;
mod decode;
mod error;
mod feasible;
pub mod plan;
mod plan_io;
mod read;
mod read_building;
mod read_map;
mod read_zone;
pub mod summary;
mod wire;
mod write;
mod write_building;

pub use error::{code, FieldError, FormatError};
pub use plan::{ActionEntry, ActionKindWire, PlanFile, RobotPlan, Summary, PLAN_FORMAT};
pub use plan_io::{plan_file, read_plan, write_plan};
pub use read::read_scenario;
pub use wire::SCENARIO_FORMAT;
pub use write::write_scenario;
