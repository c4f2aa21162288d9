//! Which robots of the fleet are VDA 5050 vehicles, and how to reach them: the `vda5050`
//! objects of the fleet file, and the broker's address and credentials.
//!
//! ```json
//! {"vda5050": {"mapId": "office", "manufacturer": "acme"},
//!  "robots": [{"id": "agv-1", "start": "dock", "capacity": 1, "speed": 1.0,
//!              "vda5050": {"serialNumber": "0001",
//!                          "pick": [{"key": "stationType", "value": "floor"}],
//!                          "drop": [{"key": "stationType", "value": "floor"}]}}]}
//! ```
//!
//! A robot without a `vda5050` object speaks Baton's REST protocol; one fleet may mix both.
//! Per robot: `manufacturer` (default: the top level's), `serialNumber` (default: the robot
//! id), `interfaceName` (default `uagv`), and the `actionParameters` its `pick` and `drop`
//! need (a `loadId` naming the item is always added). At the top level: `mapId` (default
//! `map`), the `mapId` of every node position, and `allowedDeviationXY` (default 0.5 m),
//! how near a node a vehicle must pass.

use crate::messages::{ActionParameter, DEFAULT_INTERFACE};
use serde_json::Value;

/// One VDA 5050 vehicle.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// The Baton robot id.
    pub robot: String,
    /// Topic level `interfaceName`.
    pub interface: String,
    /// Topic level and header `manufacturer`.
    pub manufacturer: String,
    /// Topic level and header `serialNumber`.
    pub serial: String,
    /// Extra `actionParameters` of its `pick` actions.
    pub pick: Vec<ActionParameter>,
    /// Extra `actionParameters` of its `drop` actions.
    pub drop: Vec<ActionParameter>,
}

/// The bridge's part of a fleet file.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetConfig {
    /// The `mapId` of every node position.
    pub map_id: String,
    /// `allowedDeviationXY` of the nodes, metres.
    pub allowed_deviation: f64,
    /// The vehicles, in fleet file order.
    pub vehicles: Vec<Vehicle>,
}

/// A problem of the fleet file's `vda5050` parts, naming the field.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct ConfigError {
    /// JSON path, e.g. `robots[2].vda5050.serialNumber`.
    pub field: String,
    /// Why.
    pub reason: String,
}

fn err(field: impl Into<String>, reason: impl Into<String>) -> ConfigError {
    ConfigError {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Whether `s` may be a topic level: VDA 5050 section 6.3 allows `A-Z a-z 0-9 _ . : -` in a
/// serial number; the other levels must not contain `/`, `$` or MQTT's wildcards either.
fn topic_level_problem(s: &str, serial: bool) -> Option<&'static str> {
    if s.is_empty() {
        return Some("must not be empty");
    }
    if serial {
        let ok = s
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | ':' | '-'));
        return (!ok).then_some("may contain only A-Z, a-z, 0-9, `_`, `.`, `:` and `-`");
    }
    s.chars()
        .any(|c| matches!(c, '/' | '$' | '+' | '#'))
        .then_some("must not contain `/`, `$`, `+` or `#`")
}

fn string_at(v: &Value, key: &str, field: &str, errors: &mut Vec<ConfigError>) -> Option<String> {
    match v.get(key) {
        None | Some(Value::Null) => None,
        Some(Value::String(s)) => Some(s.clone()),
        Some(_) => {
            errors.push(err(format!("{field}.{key}"), "must be a string"));
            None
        }
    }
}

fn params_at(
    v: &Value,
    key: &str,
    field: &str,
    errors: &mut Vec<ConfigError>,
) -> Vec<ActionParameter> {
    let Some(list) = v.get(key) else {
        return Vec::new();
    };
    let Some(list) = list.as_array() else {
        errors.push(err(
            format!("{field}.{key}"),
            "must be a list of {\"key\", \"value\"} objects",
        ));
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, p) in list.iter().enumerate() {
        let f = format!("{field}.{key}[{i}]");
        match (p.get("key").and_then(Value::as_str), p.get("value")) {
            (Some("loadId"), _) => errors.push(err(
                format!("{f}.key"),
                "`loadId` is set by Baton to the item's id",
            )),
            (Some(k), Some(val)) if !k.is_empty() => out.push(ActionParameter::new(k, val.clone())),
            _ => errors.push(err(f, "needs a non-empty string `key` and a `value`")),
        }
    }
    out
}

/// The vehicle of fleet file robot `i` (`r`), if it has a `vda5050` object; its problems go to
/// `errors` (including a vehicle that is already one of `others`).
fn vehicle(
    i: usize,
    r: &Value,
    default_mf: Option<&str>,
    others: &[Vehicle],
    errors: &mut Vec<ConfigError>,
) -> Option<Vehicle> {
    let v = r.get("vda5050")?;
    let field = format!("robots[{i}].vda5050");
    if !v.is_object() {
        errors.push(err(field, "must be an object"));
        return None;
    }
    // A missing id is the scenario reader's to report.
    let robot = r.get("id").and_then(Value::as_str)?.to_string();
    let manufacturer = string_at(v, "manufacturer", &field, errors)
        .or_else(|| default_mf.map(str::to_string))
        .unwrap_or_default();
    let serial = string_at(v, "serialNumber", &field, errors).unwrap_or_else(|| robot.clone());
    let interface = string_at(v, "interfaceName", &field, errors)
        .unwrap_or_else(|| DEFAULT_INTERFACE.to_string());
    for (key, value, serial_rules) in [
        ("manufacturer", &manufacturer, false),
        ("serialNumber", &serial, true),
        ("interfaceName", &interface, false),
    ] {
        if let Some(why) = topic_level_problem(value, serial_rules) {
            let hint = if key == "manufacturer" && value.is_empty() {
                " (give it here or in the top-level `vda5050` object)"
            } else {
                ""
            };
            errors.push(err(format!("{field}.{key}"), format!("{why}{hint}")));
        }
    }
    let pick = params_at(v, "pick", &field, errors);
    let drop = params_at(v, "drop", &field, errors);
    let key = (&manufacturer, &serial, &interface);
    if others
        .iter()
        .any(|o| (&o.manufacturer, &o.serial, &o.interface) == key)
    {
        errors.push(err(
            format!("{field}.serialNumber"),
            format!("{manufacturer}/{serial} is already another robot's"),
        ));
    }
    Some(Vehicle {
        robot,
        interface,
        manufacturer,
        serial,
        pick,
        drop,
    })
}

/// The `vda5050` parts of a fleet file's JSON text: every problem at once.
///
/// # Errors
/// The text is not JSON, or a `vda5050` object is malformed, or two robots share a
/// (manufacturer, serial number, interface).
pub fn read(fleet_text: &str) -> Result<FleetConfig, Vec<ConfigError>> {
    let doc: Value = serde_json::from_str(fleet_text)
        .map_err(|e| vec![err("(fleet file)", format!("not JSON: {e}"))])?;
    let mut errors = Vec::new();
    let top = doc.get("vda5050").cloned().unwrap_or(Value::Null);
    if !top.is_null() && !top.is_object() {
        errors.push(err("vda5050", "must be an object"));
    }
    let map_id = string_at(&top, "mapId", "vda5050", &mut errors).unwrap_or_else(|| "map".into());
    let default_mf = string_at(&top, "manufacturer", "vda5050", &mut errors);
    let allowed_deviation = match top.get("allowedDeviationXY") {
        None => 0.5,
        Some(v) => match v.as_f64() {
            Some(d) if d.is_finite() && d >= 0.0 => d,
            _ => {
                errors.push(err(
                    "vda5050.allowedDeviationXY",
                    "must be a number ≥ 0 (metres)",
                ));
                0.5
            }
        },
    };
    let mut vehicles: Vec<Vehicle> = Vec::new();
    let robots = doc
        .get("robots")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    for (i, r) in robots.iter().enumerate() {
        if let Some(v) = vehicle(i, r, default_mf.as_deref(), &vehicles, &mut errors) {
            vehicles.push(v);
        }
    }
    if let Some(why) = topic_level_problem(&map_id, false) {
        errors.push(err("vda5050.mapId", why));
    }
    if errors.is_empty() {
        Ok(FleetConfig {
            map_id,
            allowed_deviation,
            vehicles,
        })
    } else {
        Err(errors)
    }
}

/// The broker to connect to.
#[derive(Clone, Debug, PartialEq)]
pub struct Broker {
    /// Host name or address.
    pub host: String,
    /// Port (default 1883, or 8883 for `mqtts://`).
    pub port: u16,
    /// TLS (`mqtts://`).
    pub tls: bool,
    /// User name and password, if the broker wants them.
    pub credentials: Option<(String, String)>,
    /// For `mqtts://`: the PEM certificates of the authorities to trust for the broker's
    /// certificate instead of the system's (`--vda5050-ca FILE`: a plant's own CA).
    pub ca: Option<Vec<u8>>,
}

/// Parses `mqtt://HOST[:PORT]` or `mqtts://HOST[:PORT]`.
///
/// # Errors
/// Another scheme, no host, a bad port, or credentials in the URL (give them in a file or
/// the environment, so they do not show in process lists).
pub fn broker(url: &str) -> Result<Broker, ConfigError> {
    let field = "--vda5050";
    let (tls, rest) = if let Some(r) = url.strip_prefix("mqtts://") {
        (true, r)
    } else if let Some(r) = url.strip_prefix("mqtt://") {
        (false, r)
    } else {
        return Err(err(field, "must start with mqtt:// or mqtts://"));
    };
    let rest = rest.trim_end_matches('/');
    if rest.contains('@') {
        return Err(err(
            field,
            "put no credentials in the URL: use --vda5050-credentials FILE or the environment variables BATON_VDA5050_USERNAME and BATON_VDA5050_PASSWORD",
        ));
    }
    let (host, port) = match rest.rsplit_once(':') {
        Some((h, p)) if !h.ends_with(']') || h.starts_with('[') => {
            let port = p.parse::<u16>().ok().filter(|&p| p > 0).ok_or_else(|| {
                err(
                    field,
                    format!("the port {p:?} is not a number from 1 to 65535"),
                )
            })?;
            (h.trim_start_matches('[').trim_end_matches(']'), port)
        }
        _ => (rest, if tls { 8883 } else { 1883 }),
    };
    if host.is_empty() || host.contains('/') {
        return Err(err(field, "has no host name"));
    }
    Ok(Broker {
        host: host.to_string(),
        port,
        tls,
        credentials: None,
        ca: None,
    })
}

/// Credentials from a file (`user` on the first line, password on the second) or, without a
/// file, from `BATON_VDA5050_USERNAME` and `BATON_VDA5050_PASSWORD`; `None` when neither is
/// given.
///
/// # Errors
/// The file cannot be read or lacks a line.
pub fn credentials(
    file: Option<&std::path::Path>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Option<(String, String)>, ConfigError> {
    if let Some(f) = file {
        let text = std::fs::read_to_string(f).map_err(|e| {
            err(
                "--vda5050-credentials",
                format!("cannot read {}: {e}", f.display()),
            )
        })?;
        let mut lines = text.lines();
        let (Some(u), Some(p)) = (lines.next(), lines.next()) else {
            return Err(err(
                "--vda5050-credentials",
                "needs two lines: the user name, then the password",
            ));
        };
        return Ok(Some((
            u.trim().to_string(),
            p.trim_end_matches('\r').to_string(),
        )));
    }
    match (env("BATON_VDA5050_USERNAME"), env("BATON_VDA5050_PASSWORD")) {
        (Some(u), Some(p)) => Ok(Some((u, p))),
        (Some(u), None) => Ok(Some((u, String::new()))),
        _ => Ok(None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mixed_fleet_reads_with_defaults() {
        let c = read(
            r#"{"vda5050": {"mapId": "office", "manufacturer": "acme"},
                "robots": [{"id": "bot-1"},
                           {"id": "agv-1", "vda5050": {"pick": [{"key": "stationType", "value": "floor"}]}},
                           {"id": "agv-2", "vda5050": {"serialNumber": "0002", "interfaceName": "plant"}}]}"#,
        )
        .unwrap();
        assert_eq!(c.map_id, "office");
        assert_eq!(c.vehicles.len(), 2);
        let a = &c.vehicles[0];
        assert_eq!(
            (a.robot.as_str(), a.manufacturer.as_str(), a.serial.as_str()),
            ("agv-1", "acme", "agv-1")
        );
        assert_eq!(a.interface, "uagv");
        assert_eq!(a.pick[0].key, "stationType");
        assert_eq!(c.vehicles[1].serial, "0002");
        assert_eq!(c.vehicles[1].interface, "plant");
    }

    #[test]
    fn problems_name_their_field() {
        let e = read(
            r#"{"robots": [{"id": "a", "vda5050": {"serialNumber": "a/b"}},
                           {"id": "b", "vda5050": {"manufacturer": "m", "pick": [{"key": "loadId", "value": 1}]}},
                           {"id": "c", "vda5050": {"manufacturer": "m", "serialNumber": "b"}}]}"#,
        )
        .unwrap_err();
        let fields: Vec<&str> = e.iter().map(|e| e.field.as_str()).collect();
        assert!(
            fields.contains(&"robots[0].vda5050.serialNumber"),
            "{fields:?}"
        );
        assert!(
            fields.contains(&"robots[0].vda5050.manufacturer"),
            "{fields:?}"
        );
        assert!(
            fields.contains(&"robots[1].vda5050.pick[0].key"),
            "{fields:?}"
        );
        assert!(
            fields.contains(&"robots[2].vda5050.serialNumber"),
            "{fields:?}"
        );
    }

    #[test]
    fn broker_urls() {
        assert_eq!(
            broker("mqtt://127.0.0.1:1884").unwrap(),
            Broker {
                host: "127.0.0.1".into(),
                port: 1884,
                tls: false,
                credentials: None,
                ca: None
            }
        );
        let b = broker("mqtts://broker.example").unwrap();
        assert!(b.tls && b.port == 8883);
        assert!(broker("http://x").is_err());
        assert!(broker("mqtt://u:p@x").is_err());
        assert!(broker("mqtt://x:0").is_err());
        assert!(broker("mqtt://:1883").is_err());
    }

    #[test]
    fn credentials_from_the_environment_or_a_file() {
        let env = |k: &str| match k {
            "BATON_VDA5050_USERNAME" => Some("u".to_string()),
            "BATON_VDA5050_PASSWORD" => Some("p".to_string()),
            _ => None,
        };
        assert_eq!(
            credentials(None, &env).unwrap(),
            Some(("u".into(), "p".into()))
        );
        assert_eq!(credentials(None, &|_| None).unwrap(), None);
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("c");
        std::fs::write(&f, "user\nsecret\n").unwrap();
        assert_eq!(
            credentials(Some(&f), &env).unwrap(),
            Some(("user".into(), "secret".into()))
        );
        std::fs::write(&f, "user\n").unwrap();
        assert!(credentials(Some(&f), &env).is_err());
    }
}
