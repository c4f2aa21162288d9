//! What the bridge counts: messages refused (by reason), reports the server refused, the
//! processing time of each message, and each vehicle's last known link state. Served at
//! `GET /api/v1/vda5050` (any signed-in caller) and read by the tests and the benchmark.

use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::Mutex;

/// Why an incoming message was ignored, or something else worth counting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Count {
    /// The payload is not JSON.
    NotJson,
    /// The JSON breaks the topic's official schema (or the types' stricter reading of it).
    Schema,
    /// No robot of the fleet has this (interface, manufacturer, serial number).
    UnknownVehicle,
    /// The serial number is a robot's, under another manufacturer (in the topic or header).
    WrongManufacturer,
    /// A `headerId` not above the last one seen from this vehicle on this topic.
    StaleHeader,
    /// The server refused a report made from a state (the claim did not hold).
    ReportRefused,
    /// A message Baton was about to publish failed its schema (a defect; it is still sent).
    OutgoingInvalid,
    /// Messages published.
    Published,
    /// State messages applied.
    StatesApplied,
    /// Times the broker connection was lost.
    BrokerLost,
    /// A factsheet that does not fit the fleet file.
    FactsheetMismatch,
}

/// Longest run of processing times kept, for the percentiles.
const KEEP: usize = 100_000;

/// The bridge's counters (shared; cheap to lock).
#[derive(Debug, Default)]
pub struct Stats {
    inner: Mutex<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    counts: BTreeMap<Count, u64>,
    /// Seconds from a state message's arrival to the end of its processing (the report
    /// applied and committed, the answering orders published).
    took: std::collections::VecDeque<f64>,
    connected: bool,
    vehicles: BTreeMap<String, VehicleStatus>,
    last_refusals: Vec<String>,
}

/// One vehicle as the bridge last saw it.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct VehicleStatus {
    /// `manufacturer/serialNumber`.
    pub vehicle: String,
    /// Last `connection` state (`ONLINE`, `OFFLINE`, `CONNECTIONBROKEN`), if any.
    pub connection: Option<String>,
    /// The current `orderId`, if an order is out.
    pub order_id: Option<String>,
    /// Its latest `orderUpdateId`.
    pub order_update_id: u32,
    /// A FATAL error is active.
    pub fatal: bool,
    /// States received.
    pub states: u64,
}

/// Processing-time percentiles, milliseconds.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Percentiles {
    /// Messages measured.
    pub count: usize,
    /// Median.
    pub p50_ms: f64,
    /// 99th percentile.
    pub p99_ms: f64,
    /// Slowest.
    pub max_ms: f64,
}

/// `GET /api/v1/vda5050`.
#[derive(Clone, Debug, Serialize)]
pub struct StatusView {
    /// Connected to the broker now.
    pub connected: bool,
    /// Counters by name.
    pub counts: BTreeMap<Count, u64>,
    /// State processing time.
    pub processing: Percentiles,
    /// Each VDA 5050 robot by id.
    pub vehicles: BTreeMap<String, VehicleStatus>,
    /// The last few reasons a message or report was refused.
    pub last_refusals: Vec<String>,
}

impl Stats {
    fn with<T>(&self, f: impl FnOnce(&mut Inner) -> T) -> T {
        let mut g = self.inner.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut g)
    }

    /// Counts one `c`.
    pub fn bump(&self, c: Count) {
        self.with(|i| *i.counts.entry(c).or_default() += 1);
    }

    /// Counts one `c` with the reason it happened (logged, and kept among the last refusals).
    pub fn refuse(&self, c: Count, reason: String) {
        tracing::warn!("vda5050: {reason}");
        self.with(|i| {
            *i.counts.entry(c).or_default() += 1;
            if i.last_refusals.len() >= 20 {
                i.last_refusals.remove(0);
            }
            i.last_refusals.push(reason);
        });
    }

    /// How many `c` so far.
    pub fn count(&self, c: Count) -> u64 {
        self.with(|i| i.counts.get(&c).copied().unwrap_or(0))
    }

    /// Records one message's processing time.
    pub fn took(&self, seconds: f64) {
        self.with(|i| {
            if i.took.len() >= KEEP {
                i.took.pop_front();
            }
            i.took.push_back(seconds);
        });
    }

    /// Sets the broker link state.
    pub fn set_connected(&self, on: bool) {
        self.with(|i| i.connected = on);
    }

    /// Updates a vehicle's status.
    pub fn vehicle(&self, robot: &str, f: impl FnOnce(&mut VehicleStatus)) {
        self.with(|i| f(i.vehicles.entry(robot.to_string()).or_default()));
    }

    /// Processing-time percentiles so far.
    pub fn percentiles(&self) -> Percentiles {
        let mut t: Vec<f64> = self.with(|i| i.took.iter().copied().collect());
        t.sort_by(f64::total_cmp);
        let at = |q: f64| -> f64 {
            if t.is_empty() {
                return 0.0;
            }
            let k = ((t.len() as f64 * q).ceil() as usize).clamp(1, t.len()) - 1;
            t[k] * 1000.0
        };
        Percentiles {
            count: t.len(),
            p50_ms: at(0.5),
            p99_ms: at(0.99),
            max_ms: t.last().map_or(0.0, |m| m * 1000.0),
        }
    }

    /// The whole status.
    pub fn view(&self) -> StatusView {
        let processing = self.percentiles();
        self.with(|i| StatusView {
            connected: i.connected,
            counts: i.counts.clone(),
            processing,
            vehicles: i.vehicles.clone(),
            last_refusals: i.last_refusals.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_of_known_times() {
        let s = Stats::default();
        for i in 1..=100 {
            s.took(i as f64 / 1000.0);
        }
        let p = s.percentiles();
        assert_eq!(p.count, 100);
        assert!((p.p50_ms - 50.0).abs() < 1e-9);
        assert!((p.p99_ms - 99.0).abs() < 1e-9);
        assert!((p.max_ms - 100.0).abs() < 1e-9);
        s.refuse(Count::NotJson, "x".into());
        assert_eq!(s.count(Count::NotJson), 1);
        assert_eq!(s.view().last_refusals, ["x"]);
    }
}
