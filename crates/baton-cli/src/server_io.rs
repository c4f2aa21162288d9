//! What `baton serve` and `baton fleet-sim` share: logging to stderr ([`init_logging`]) and
//! reading the robot token file a server writes ([`read_tokens`]).

use anyhow::{bail, Context};
use baton_fleet::fleet::SimRobot;
use std::path::Path;

/// Warnings and errors to stderr (`RUST_LOG` chooses more, e.g. `RUST_LOG=info`). Secrets are
/// never logged: requests are traced by method and path only.
pub(crate) fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Reads robot tokens, keeping only the fleet file's robots when given.
pub(crate) fn read_tokens(file: &Path, fleet: Option<&Path>) -> anyhow::Result<Vec<SimRobot>> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read the token file {}", file.display()))?;
    let map: std::collections::BTreeMap<String, String> = serde_json::from_str(&text)
        .with_context(|| {
            format!(
                "{} is not a JSON object of robot id → token",
                file.display()
            )
        })?;
    let wanted: Option<Vec<String>> = match fleet {
        None => None,
        Some(f) => {
            let text = std::fs::read_to_string(f)
                .with_context(|| format!("cannot read the fleet file {}", f.display()))?;
            let v: serde_json::Value = serde_json::from_str(&text)
                .with_context(|| format!("{} is not JSON", f.display()))?;
            let ids = v["robots"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter_map(|r| r["id"].as_str().map(str::to_string))
                        .collect()
                })
                .unwrap_or_default();
            Some(ids)
        }
    };
    let mut out = Vec::new();
    match wanted {
        None => {
            for (id, token) in map {
                out.push(SimRobot { id, token });
            }
        }
        Some(ids) => {
            for id in ids {
                let Some(token) = map.get(&id) else {
                    bail!("no token for robot {id:?} in {}", file.display());
                };
                out.push(SimRobot {
                    id,
                    token: token.clone(),
                });
            }
        }
    }
    Ok(out)
}
