//! `baton serve --vda5050 URL`: the VDA 5050 bridge beside the HTTP API (crates/baton-vda5050,
//! docs/vda5050.md). The fleet file's `robots[].vda5050` objects say which robots are VDA 5050
//! vehicles; the others keep Baton's REST protocol.

use anyhow::{bail, Context};
use baton_vda5050::bridge::{self, Count, Handle};
use baton_vda5050::config;
use std::path::Path;
use std::time::Duration;

/// How long a new bridge waits for the vehicles' retained factsheets before it starts: one
/// that does not fit the fleet file stops the server (see [`baton_vda5050::factsheet`]).
const FACTSHEET_WAIT: Duration = Duration::from_millis(1500);

/// The bridge, started, and its status route; `None` without `--vda5050`.
pub async fn start(
    url: Option<&str>,
    credentials: Option<&Path>,
    ca: Option<&Path>,
    fleet_text: Option<&str>,
    engine: &baton_server::Engine,
) -> anyhow::Result<Option<(Handle, axum::Router)>> {
    let Some(url) = url else {
        return Ok(None);
    };
    let Some(fleet_text) = fleet_text else {
        bail!("--vda5050 needs --fleet FILE: its robots' `vda5050` objects say which robots are VDA 5050 vehicles");
    };
    let fleet = config::read(fleet_text).map_err(|errs| {
        let lines: Vec<String> = errs.iter().map(|e| format!("  {e}")).collect();
        anyhow::anyhow!(
            "the fleet file's vda5050 parts are invalid:\n{}",
            lines.join("\n")
        )
    })?;
    if fleet.vehicles.is_empty() {
        bail!("--vda5050: no robot of the fleet file has a `vda5050` object");
    }
    let mut broker = config::broker(url).map_err(|e| anyhow::anyhow!("{e}"))?;
    broker.credentials = config::credentials(credentials, &|k| std::env::var(k).ok())
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    if let Some(ca) = ca {
        if !broker.tls {
            bail!("--vda5050-ca is for an mqtts:// broker; {url} is plain MQTT");
        }
        let pem = std::fs::read(ca)
            .with_context(|| format!("--vda5050-ca: cannot read {}", ca.display()))?;
        if !String::from_utf8_lossy(&pem).contains("-----BEGIN CERTIFICATE-----") {
            bail!(
                "--vda5050-ca: {} holds no PEM certificate (-----BEGIN CERTIFICATE-----)",
                ca.display()
            );
        }
        broker.ca = Some(pem);
    }
    let n = fleet.vehicles.len();
    let handle = bridge::start(
        engine.clone(),
        fleet,
        broker.clone(),
        bridge::Options::default(),
    )
    .await
    .context("cannot start the VDA 5050 bridge")?;
    tokio::time::sleep(FACTSHEET_WAIT).await;
    if handle.stats.count(Count::FactsheetMismatch) > 0 {
        let why = handle.stats.view().last_refusals.join("\n  ");
        handle.stop().await;
        bail!("a vehicle's factsheet does not fit the fleet file:\n  {why}");
    }
    eprintln!(
        "  VDA 5050: {n} vehicle(s) on {}://{}:{} ({}), status at /api/v1/vda5050",
        if broker.tls { "mqtts" } else { "mqtt" },
        broker.host,
        broker.port,
        if handle.stats.view().connected {
            "connected"
        } else {
            "connecting"
        }
    );
    let routes = baton_vda5050::http::routes(engine, handle.stats.clone());
    Ok(Some((handle, routes)))
}

/// The ids of the fleet file's VDA 5050 robots (not driven by the demo's simulated fleet).
pub fn vehicle_ids(fleet_text: Option<&str>) -> Vec<String> {
    fleet_text
        .and_then(|t| config::read(t).ok())
        .map(|f| f.vehicles.into_iter().map(|v| v.robot).collect())
        .unwrap_or_default()
}
