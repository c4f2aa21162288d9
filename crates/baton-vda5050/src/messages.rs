//! The VDA 5050 2.0.0 messages as serde types, and the MQTT topics they travel on.
//!
//! One type per topic, named after its schema: [`Order`] and [`InstantActions`] (master control
//! → vehicle), [`State`], [`Visualization`], [`Connection`] and [`Factsheet`] (vehicle → master
//! control). Field names are the schemas' (camelCase on the wire), optional fields are `Option`s
//! left out when `None`, enumerations are upper case on the wire. Every message but the
//! factsheet starts with the five [`Header`] fields, which are flattened into the message as the
//! specification wants ("the header is not a JSON object").
//!
//! Deserializing is as lenient as the schemas: unknown fields are ignored, optional ones may be
//! missing. What is required by the schema is required here too, except in [`Factsheet`], which
//! takes whatever part of a factsheet a vehicle sends. Passing deserialization is not passing the
//! schema: [`crate::schema::Schemas`] validates a message's JSON against the official schema.
//!
//! Where the official 2.0.0 schemas and the specification's text disagree, the types follow what
//! real vehicles accept and what validates; each such place says so in its doc (and
//! `schemas/README.md` lists the schemas' quirks).

mod factsheet;
mod order;
mod state;

pub use factsheet::{
    AgvClass, AgvKinematic, Factsheet, LoadSet, LoadSpecification, PhysicalParameters,
    TypeSpecification,
};
pub use order::{
    Action, ActionParameter, BlockingType, Edge, InstantActions, Node, NodePosition, Order,
    OrientationType,
};
pub use state::{
    ActionState, ActionStatus, AgvPosition, BatteryState, BoundingBoxReference, Connection,
    ConnectionState, EStop, EdgeState, Error, ErrorLevel, ErrorReference, Info, InfoLevel,
    InfoReference, Load, LoadDimensions, NodeState, OperatingMode, SafetyState, State, Velocity,
    Visualization,
};

use serde::{Deserialize, Serialize};

/// The protocol version Baton speaks, the `version` of every message it sends.
pub const VERSION: &str = "2.0.0";

/// The major version as it appears in topics (`uagv/v2/...`).
pub const MAJOR_VERSION: &str = "v2";

/// The interface name of the suggested topic layout, the default for every robot.
pub const DEFAULT_INTERFACE: &str = "uagv";

/// The five header fields every message starts with (flattened into it on the wire).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Header {
    /// Per topic and sender, incremented by 1 with each message sent.
    pub header_id: u32,
    /// ISO 8601 UTC, e.g. `2026-12-23T22:04:05.123Z` (see [`crate::timestamp`]).
    pub timestamp: String,
    /// Protocol version `[Major].[Minor].[Patch]`, [`VERSION`] for what Baton sends.
    pub version: String,
    /// The vehicle's manufacturer.
    pub manufacturer: String,
    /// The vehicle's serial number.
    pub serial_number: String,
}

impl Header {
    /// A header stamped now, with [`VERSION`].
    pub fn new(
        header_id: u32,
        manufacturer: impl Into<String>,
        serial_number: impl Into<String>,
    ) -> Header {
        Header {
            header_id,
            timestamp: crate::timestamp::now(),
            version: VERSION.to_string(),
            manufacturer: manufacturer.into(),
            serial_number: serial_number.into(),
        }
    }
}

/// The six subtopics of VDA 5050 2.0.0 (section 6.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `order`: master control → vehicle.
    Order,
    /// `instantActions`: master control → vehicle.
    InstantActions,
    /// `state`: vehicle → master control.
    State,
    /// `visualization`: vehicle → visualization systems (optional).
    Visualization,
    /// `connection`: vehicle (and its broker-held last will) → master control.
    Connection,
    /// `factsheet`: vehicle → master control.
    Factsheet,
}

impl Topic {
    /// All six, in the specification's order.
    pub const ALL: [Topic; 6] = [
        Topic::Order,
        Topic::InstantActions,
        Topic::State,
        Topic::Visualization,
        Topic::Connection,
        Topic::Factsheet,
    ];

    /// The subtopic's name, the last topic level: `order`, `instantActions`, `state`,
    /// `visualization`, `connection`, `factsheet`.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Order => "order",
            Topic::InstantActions => "instantActions",
            Topic::State => "state",
            Topic::Visualization => "visualization",
            Topic::Connection => "connection",
            Topic::Factsheet => "factsheet",
        }
    }

    /// The topic of a subtopic name (exact, case-sensitive), `None` for any other.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The MQTT QoS level: 1 for `connection`, 0 for the others.
    ///
    /// Section 6.2 names 0 for `order`, `state` and `visualization` and 1 for `connection`; it
    /// names none for `instantActions` and `factsheet`, which take 0 like the other topics.
    pub fn qos(self) -> u8 {
        match self {
            Topic::Connection => 1,
            _ => 0,
        }
    }

    /// Whether messages on this topic are published retained: `connection` (section 6.14:
    /// "all messages of this topic should be send with a retained flag") and `factsheet` (not
    /// said in 2.0.0; retained as vehicles such as vda-5050-lib publish it, so that a master
    /// control that starts later still gets it).
    pub fn retained(self) -> bool {
        matches!(self, Topic::Connection | Topic::Factsheet)
    }

    /// Whether master control publishes on this topic (`order`, `instantActions`); the vehicle
    /// publishes on the others.
    pub fn published_by_master_control(self) -> bool {
        matches!(self, Topic::Order | Topic::InstantActions)
    }
}

/// The MQTT topic `interface/v2/manufacturer/serial/subtopic` (section 6.3), e.g.
/// `uagv/v2/KIT/0001/order`.
pub fn topic(interface: &str, manufacturer: &str, serial: &str, t: Topic) -> String {
    format!(
        "{interface}/{MAJOR_VERSION}/{manufacturer}/{serial}/{}",
        t.name()
    )
}

/// Splits a topic made by [`topic`] into `(interface, manufacturer, serial, topic)`; `None`
/// when it is not `…/v2/<manufacturer>/<serial>/<subtopic>` with a known subtopic and no empty
/// level. The interface may itself have several levels (a cloud broker's prefix).
pub fn parse_topic(s: &str) -> Option<(String, String, String, Topic)> {
    let mut levels = s.rsplitn(5, '/');
    let t = Topic::from_name(levels.next()?)?;
    let serial = levels.next()?;
    let manufacturer = levels.next()?;
    let major = levels.next()?;
    let interface = levels.next()?;
    if major != MAJOR_VERSION
        || serial.is_empty()
        || manufacturer.is_empty()
        || interface.is_empty()
        || interface.split('/').any(str::is_empty)
    {
        return None;
    }
    Some((
        interface.to_string(),
        manufacturer.to_string(),
        serial.to_string(),
        t,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topic_names_round_trip() {
        for t in Topic::ALL {
            assert_eq!(Topic::from_name(t.name()), Some(t));
        }
        assert_eq!(Topic::from_name("Order"), None);
        assert_eq!(Topic::from_name("instantactions"), None);
    }

    #[test]
    fn qos_and_retain_follow_the_specification() {
        let qos: Vec<u8> = Topic::ALL.iter().map(|t| t.qos()).collect();
        assert_eq!(qos, [0, 0, 0, 0, 1, 0]);
        let retained: Vec<Topic> = Topic::ALL.into_iter().filter(|t| t.retained()).collect();
        assert_eq!(retained, [Topic::Connection, Topic::Factsheet]);
    }

    #[test]
    fn topics_are_built_and_parsed() {
        let s = topic("uagv", "KIT", "0001", Topic::Order);
        assert_eq!(s, "uagv/v2/KIT/0001/order");
        assert_eq!(
            parse_topic(&s),
            Some(("uagv".into(), "KIT".into(), "0001".into(), Topic::Order))
        );
        assert_eq!(
            parse_topic("cloud/site1/v2/RobotCompany/SN.1:a-b/instantActions"),
            Some((
                "cloud/site1".into(),
                "RobotCompany".into(),
                "SN.1:a-b".into(),
                Topic::InstantActions
            ))
        );
        for bad in [
            "",
            "uagv/v1/KIT/0001/state",
            "uagv/v2/KIT/0001/status",
            "v2/KIT/0001/state",
            "uagv/v2/KIT//state",
            "uagv/v2//0001/state",
            "/v2/KIT/0001/state",
            "a//b/v2/KIT/0001/state",
            "uagv/v2/KIT/0001/state/extra",
        ] {
            assert_eq!(parse_topic(bad), None, "{bad:?}");
        }
    }
}
