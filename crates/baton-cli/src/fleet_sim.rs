//! `baton fleet-sim`: simulated robots that fetch their plans and report their state over a
//! server's real HTTP API (loopback), with faults on demand; and, with `--load`, the load
//! benchmark (a server, 80 robots and request clients, all in this process on loopback).

use crate::server_io::read_tokens;
use crate::Outcome;
use anyhow::{bail, Context};
use baton_fleet::fleet::{parse_faults, run_fleet, FleetOptions};
use baton_fleet::load::{run_load, LoadOptions};
use baton_server::Durability;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

/// `baton fleet-sim`.
#[derive(Debug, Args)]
pub struct FleetSimArgs {
    /// Server base URL (loopback), e.g. http://127.0.0.1:8080.
    #[arg(long, value_name = "URL", required_unless_present = "load")]
    pub server: Option<String>,
    /// Fleet file: which robots to simulate (their `id`s); default every robot in the token file.
    #[arg(long, value_name = "FILE")]
    pub fleet: Option<PathBuf>,
    /// Robot tokens, `{"robot id": "token"}` (the server writes it to its data folder).
    #[arg(
        long,
        value_name = "FILE",
        default_value = "baton-data/robot-tokens.json"
    )]
    pub token_file: PathBuf,
    /// The server's speed-up, if you want it checked (robots always run on the server's clock).
    #[arg(long)]
    pub speedup: Option<f64>,
    /// Faults: `dead:ROBOT@T`, `stall:ROBOT@T+SECS`, `silent:ROBOT@T+SECS`, comma-separated, in
    /// server seconds.
    #[arg(long, default_value = "")]
    pub faults: String,
    /// Report at least every this many server seconds (default: a quarter of the dead timeout).
    #[arg(long)]
    pub heartbeat: Option<f64>,
    /// Report only actions and heartbeats, not every hop.
    #[arg(long)]
    pub quiet_hops: bool,
    /// Stop after this many wall-clock seconds (default: run until Ctrl-C). With --load: the
    /// measured seconds.
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Run the load benchmark instead (in-process server on loopback; see docs/server.md).
    #[arg(long)]
    pub load: bool,
    /// --load: robots.
    #[arg(long, default_value_t = 80)]
    pub robots: usize,
    /// --load: live items to hold the run near.
    #[arg(long, default_value_t = 240)]
    pub live: usize,
    /// --load: requests per second offered.
    #[arg(long, default_value_t = 120.0)]
    pub rate: f64,
    /// --load: request clients.
    #[arg(long, default_value_t = 16)]
    pub clients: usize,
    /// --load: the server's speed-up.
    #[arg(long, default_value_t = 1000.0)]
    pub load_speedup: f64,
    /// --load: warm-up seconds before measuring.
    #[arg(long, default_value_t = 10.0)]
    pub warmup: f64,
    /// --load: at most this many requests.
    #[arg(long, default_value_t = 20_000)]
    pub max_requests: usize,
    /// --load: plan with insertions only (no transfer bids).
    #[arg(long)]
    pub no_transfers: bool,
    /// --load: commit durability (`full` or `normal`).
    #[arg(long, default_value = "full", value_parser = ["full", "normal"])]
    pub sync: String,
}

/// Only loopback servers: a simulated fleet never drives against another machine.
fn check_loopback(url: &str) -> anyhow::Result<()> {
    let host = url
        .strip_prefix("http://")
        .ok_or_else(|| anyhow::anyhow!("--server must be an http:// URL on loopback"))?
        .split(['/', ':'])
        .next()
        .unwrap_or("");
    let ok = host == "localhost"
        || host == "[" // [::1]
        || host
            .parse::<std::net::Ipv4Addr>()
            .is_ok_and(|a| a.is_loopback());
    if !ok || (host == "[" && !url.starts_with("http://[::1]")) {
        bail!("--server must be on loopback (127.0.0.0/8, localhost or [::1]), not {host:?}");
    }
    Ok(())
}

/// Runs `baton fleet-sim`.
pub fn run(a: FleetSimArgs) -> Outcome {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    crate::server_io::init_logging();
    if a.load {
        return rt.block_on(load(a));
    }
    let server = a.server.clone().unwrap_or_default();
    check_loopback(&server)?;
    let faults = parse_faults(&a.faults).map_err(|e| anyhow::anyhow!("--faults: {e}"))?;
    let robots = read_tokens(&a.token_file, a.fleet.as_deref())?;
    if robots.is_empty() {
        bail!("no robots to simulate");
    }
    rt.block_on(async move {
        if let Some(x) = a.speedup {
            let clock: baton_server::wire::ClockView = reqwest::get(format!("{server}/api/v1/clock"))
                .await
                .context("cannot reach the server")?
                .json()
                .await?;
            if (clock.speedup - x).abs() > 1e-9 * x.abs().max(1.0) {
                bail!(
                    "the server runs at ×{} but --speedup says ×{x}; robots follow the server's clock",
                    clock.speedup
                );
            }
        }
        let n = robots.len();
        let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
        let secs = a.seconds;
        tokio::spawn(async move {
            match secs {
                Some(s) => tokio::time::sleep(Duration::from_secs_f64(s.max(0.0))).await,
                None => {
                    let _ = tokio::signal::ctrl_c().await;
                }
            }
            let _ = stop_tx.send(true);
        });
        eprintln!("baton fleet-sim: {n} robots against {server}");
        let outs = run_fleet(
            FleetOptions {
                server: server.clone(),
                robots,
                faults,
                heartbeat: a.heartbeat,
                report_hops: !a.quiet_hops,
            },
            stop_rx,
        )
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        for o in outs {
            eprintln!(
                "  {:<10} actions {:>4}  reports {:>5}  refused {:>3}  retries {:>3}{}",
                o.id,
                o.actions,
                o.reports,
                o.refused,
                o.retries,
                if o.died { "  (died)" } else { "" }
            );
        }
        Ok(ExitCode::SUCCESS)
    })
}

async fn load(a: FleetSimArgs) -> Outcome {
    let dir = tempfile::tempdir().context("cannot make a temporary data folder")?;
    let mut o = LoadOptions::standard(dir.path().to_path_buf());
    o.robots = a.robots;
    o.live_target = a.live;
    o.rate = a.rate;
    o.clients = a.clients.max(1);
    o.speedup = a.load_speedup;
    o.warmup = a.warmup;
    o.seconds = a.seconds.unwrap_or(30.0);
    o.max_requests = a.max_requests;
    o.transfers = !a.no_transfers;
    o.durability = if a.sync == "normal" {
        Durability::Normal
    } else {
        Durability::Full
    };
    eprintln!(
        "baton fleet-sim --load: {} robots, live target {}, {} req/s offered, {} s warm-up + {} s measured",
        o.robots, o.live_target, o.rate, o.warmup, o.seconds
    );
    let r = run_load(&o).await.map_err(|e| anyhow::anyhow!("{e}"))?;
    println!("setup         {}", r.setup);
    println!(
        "answered      {} in {:.0} s = {:.1} requests/s",
        r.answered, r.seconds, r.rate
    );
    println!(
        "accepted      {} ({:.1}%)",
        r.accepted,
        100.0 * r.accepted as f64 / r.answered.max(1) as f64
    );
    println!("errors        {}", r.errors);
    println!(
        "latency       p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
        r.p50_ms, r.p99_ms, r.max_ms
    );
    println!(
        "live items    mean {:.0}, min {}, max {}",
        r.live_mean, r.live_min, r.live_max
    );
    println!(
        "delivered     {} (request to delivery: mean {:.1} server minutes, {:+.1} against the \
         time promised at acceptance; {:.2} hand-overs each)",
        r.delivered,
        r.in_system / 60.0,
        r.slip / 60.0,
        r.handovers
    );
    println!(
        "hand-overs    {} halves; a robot stood {:.1} server minutes at the meeting point \
         for its partner at each, on average",
        r.halves.0,
        r.halves.1 / 60.0
    );
    println!(
        "durable       {} of {} acknowledged requests found after reopening the store",
        r.durable, r.acknowledged
    );
    println!("engine time   over the whole run (warm-up included):");
    let rows = r
        .engine
        .ops
        .iter()
        .map(|(k, t)| (*k, t))
        .chain([("commit", &r.engine.commits), ("batch", &r.engine.batches)]);
    for (kind, t) in rows {
        println!(
            "  {kind:<12} {:>7} × mean {:>7.3} ms, max {:>8.1} ms, total {:>6.1} s",
            t.count,
            1000.0 * t.seconds / t.count.max(1) as f64,
            1000.0 * t.max,
            t.seconds
        );
    }
    Ok(crate::exit_code(
        r.durable == r.acknowledged && r.errors == 0,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_loopback_servers() {
        assert!(check_loopback("http://127.0.0.1:8080").is_ok());
        assert!(check_loopback("http://localhost:1").is_ok());
        assert!(check_loopback("http://[::1]:8080").is_ok());
        assert!(check_loopback("http://10.0.0.1:8080").is_err());
        assert!(check_loopback("http://example.com").is_err());
        assert!(check_loopback("https://127.0.0.1").is_err());
    }
}
