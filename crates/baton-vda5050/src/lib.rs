//! # baton-vda5050: Baton as a VDA 5050 2.0.0 master control
//!
//! VDA 5050 is the VDA/VDMA interface between a master control and automated guided vehicles,
//! JSON messages over MQTT. This crate speaks version 2.0.0 on the wire (`uagv/v2/...`).
//!
//! ## Modules
//! - [`messages`]: the messages as serde types ([`messages::Order`],
//!   [`messages::InstantActions`], [`messages::State`], [`messages::Visualization`],
//!   [`messages::Connection`], [`messages::Factsheet`]), their [`messages::Header`], and the
//!   MQTT topics ([`messages::Topic`], [`messages::topic`], [`messages::parse_topic`]) with
//!   their QoS and retain flags.
//! - [`schema`]: the six official JSON schemas, embedded, and [`schema::Schemas`], which
//!   validates a message's JSON against its topic's schema.
//! - [`timestamp`]: the messages' ISO 8601 UTC timestamps.
//!
//! The schemas are the official ones (MIT, © VDA), with their quirks; `schemas/README.md`
//! gives their source and lists where they and the specification's text disagree, and what the
//! types do there.
#![warn(missing_docs)]

pub mod messages;
pub mod schema;
pub mod timestamp;

// The bridge (see `bridge` for the run time, `docs/vda5050.md` for the mapping).
pub mod bridge;
pub mod config;
pub mod encode;
pub mod factsheet;
pub mod http;
pub mod orders;
pub mod reports;
pub mod route;
pub mod strays;
#[cfg(test)]
mod test_support;
