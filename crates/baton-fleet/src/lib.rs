//! Clients of Baton's fleet server that drive it over its real HTTP API, kept out of the server
//! crate so `baton-server` depends on the planning library alone.
//!
//! # Layout
//! - [`fleet`]: simulated robots ([`fleet::run_fleet`]), used by `baton fleet-sim`, the
//!   `--demo` fleet of `baton serve`, and the server's and the CLI's tests. Start reading there.
//! - [`load`]: the load benchmark ([`load::run_load`], `baton bench load`), which starts a
//!   server on loopback and drives it with a simulated fleet and request clients.
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod fleet;
pub mod load;
