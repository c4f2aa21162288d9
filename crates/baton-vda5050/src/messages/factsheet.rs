//! `factsheet`: what a vehicle type can do (section 7), typed only where master control uses it.

use super::{BoundingBoxReference, LoadDimensions};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A vehicle's factsheet (topic `factsheet`).
///
/// Typed: the header, [`TypeSpecification`], [`PhysicalParameters`] and
/// [`LoadSpecification`]; the other sections are kept as JSON. Every section and every field of
/// the typed ones is optional here, the schema's required ones included, so that a partial
/// factsheet (vda-5050-lib's virtual vehicle publishes an empty one) still reads and gives what
/// it has. The header is inline rather than a [`super::Header`]: the factsheet's `headerId` and
/// `timestamp` are optional (section 7.1.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct Factsheet {
    /// The header's `headerId` (optional in a factsheet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub header_id: Option<u32>,
    /// The header's `timestamp` (optional in a factsheet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timestamp: Option<String>,
    /// Protocol version.
    pub version: String,
    /// The vehicle's manufacturer.
    pub manufacturer: String,
    /// The vehicle's serial number.
    pub serial_number: String,
    /// Class and capabilities of the type.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub type_specification: Option<TypeSpecification>,
    /// Speeds and dimensions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub physical_parameters: Option<PhysicalParameters>,
    /// String and array length limits and timing, as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol_limits: Option<Value>,
    /// Supported optional parameters and actions (`agvActions`), as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub protocol_features: Option<Value>,
    /// Wheels and envelopes, as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_geometry: Option<Value>,
    /// Load handling devices and the load sets they handle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_specification: Option<LoadSpecification>,
    /// Localization details, as JSON.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub localization_parameters: Option<Value>,
}

/// Class and capabilities of a vehicle type (`typeSpecification`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct TypeSpecification {
    /// The manufacturer's series name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series_name: Option<String>,
    /// Free text about the series.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series_description: Option<String>,
    /// Kinematics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_kinematic: Option<AgvKinematic>,
    /// Class.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_class: Option<AgvClass>,
    /// Maximum load mass, kg.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_load_mass: Option<f64>,
    /// Localization types (`NATURAL`, `REFLECTOR`, …), as strings: the text calls them examples.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub localization_types: Vec<String>,
    /// Navigation types by priority, as strings (the schema spells `PHYSICAL_LINDE_GUIDED`, the
    /// text `PHYSICAL_LINE_GUIDED`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub navigation_types: Vec<String>,
}

/// A vehicle type's kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum AgvKinematic {
    /// `DIFF`: differential drive.
    Diff,
    /// `OMNI`: omnidirectional.
    Omni,
    /// `THREEWHEEL`: three-wheel driven or similar.
    Threewheel,
}

/// A vehicle type's class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum AgvClass {
    /// `FORKLIFT`.
    Forklift,
    /// `CONVEYOR`: carries conveyors.
    Conveyor,
    /// `TUGGER`.
    Tugger,
    /// `CARRIER`: a load carrier, with or without lifting unit.
    Carrier,
}

/// Speeds and dimensions of a vehicle type (`physicalParameters`), SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct PhysicalParameters {
    /// Minimal controlled continuous speed, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_min: Option<f64>,
    /// Maximum speed, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_max: Option<f64>,
    /// Maximum acceleration with maximum load, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration_max: Option<f64>,
    /// Maximum deceleration with maximum load, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deceleration_max: Option<f64>,
    /// Minimum height, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_min: Option<f64>,
    /// Maximum height, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height_max: Option<f64>,
    /// Width, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width: Option<f64>,
    /// Length, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
}

/// Load handling of a vehicle type (`loadSpecification`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct LoadSpecification {
    /// The load handling devices (valid `loadPosition`s and `lhd` parameters); none (missing or
    /// empty): the vehicle has no load handling device.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load_positions: Vec<String>,
    /// The load sets the vehicle handles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load_sets: Vec<LoadSet>,
}

/// One kind of load a vehicle type handles, and how.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "camelCase")]
pub struct LoadSet {
    /// The set's unique name (`DEFAULT`, `SET1`, …); `""` when missing.
    #[serde(default)]
    pub set_name: String,
    /// The load type (`EPAL`, …); `""` when missing.
    #[serde(default)]
    pub load_type: String,
    /// The devices this set is valid for; empty: all of them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub load_positions: Vec<String>,
    /// The bounding box reference, as in a state's loads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bounding_box_reference: Option<BoundingBoxReference>,
    /// The load's dimensions, as in a state's loads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_dimensions: Option<LoadDimensions>,
    /// Maximum weight of the load type, kg. The schema spells it `maxWeigth` (written so);
    /// the text's `maxWeight` is read too.
    #[serde(
        default,
        rename = "maxWeigth",
        alias = "maxWeight",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_weight: Option<f64>,
    /// Minimum load handling height, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_loadhandling_height: Option<f64>,
    /// Maximum load handling height, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_loadhandling_height: Option<f64>,
    /// Minimum load handling depth, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_loadhandling_depth: Option<f64>,
    /// Maximum load handling depth, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_loadhandling_depth: Option<f64>,
    /// Minimum load handling tilt, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_loadhandling_tilt: Option<f64>,
    /// Maximum load handling tilt, rad.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_loadhandling_tilt: Option<f64>,
    /// Speed limit with this load, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_speed_limit: Option<f64>,
    /// Acceleration limit with this load, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_acceleration_limit: Option<f64>,
    /// Deceleration limit with this load, m/s².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agv_deceleration_limit: Option<f64>,
    /// Approximate time to pick the load up, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pick_time: Option<f64>,
    /// Approximate time to drop the load, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drop_time: Option<f64>,
    /// Free text (a number in the schema, a string in the text: kept as JSON).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<Value>,
}
