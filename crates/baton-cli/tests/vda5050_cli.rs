//! `baton serve --vda5050` as an operator runs it: the real binary, a Mosquitto broker and two
//! virtual AGVs of the independent npm package `vda-5050-lib` (`tests/vda5050/agvs.mjs`). The
//! vehicles deliver what is requested; after `kill -9` and a restart on the same data the
//! requests are all still there, nobody is dead, and the vehicles are driven again.
//!
//! Needs `mosquitto` and the npm packages of `tests/vda5050` (the README's test command
//! installs both).

mod server;

use serde_json::{json, Value};
use server::{free_port, wait_up};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A child process killed when dropped.
struct Proc(Child);

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn mosquitto(dir: &Path, port: u16) -> Proc {
    mosquitto_with(dir, port, "")
}

/// Mosquitto on `port` with `more` lines of configuration for its listener.
fn mosquitto_with(dir: &Path, port: u16, more: &str) -> Proc {
    let conf = dir.join("mosquitto.conf");
    std::fs::write(
        &conf,
        format!("listener {port} 127.0.0.1\n{more}allow_anonymous true\npersistence false\n"),
    )
    .unwrap();
    let bin = ["/usr/sbin/mosquitto", "mosquitto"]
        .into_iter()
        .find(|b| Command::new(b).arg("-h").output().is_ok())
        .expect("mosquitto is installed (scripts/deps.sh)");
    Proc(
        Command::new(bin)
            .arg("-c")
            .arg(&conf)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    )
}

/// Two virtual AGVs at the office's dock (34, 6), their clock at `lapse`× like the server's,
/// each with the settings of `extra` too (see tests/vda5050/agvs.mjs).
fn agvs(dir: &Path, broker: u16, lapse: f64, extra: &Value) -> Proc {
    let cfg = dir.join("agvs.json");
    let agv = |s: &str| {
        let mut a = json!({"serialNumber": s, "x": 34, "y": 6, "speed": 0.7, "lastNodeId": "dock"});
        for (k, v) in extra.as_object().into_iter().flatten() {
            a[k] = v.clone();
        }
        a
    };
    let v = json!({"broker": format!("mqtt://127.0.0.1:{broker}"), "interfaceName": "uagv",
                   "manufacturer": "baton-demo", "mapId": "office", "timeLapse": lapse,
                   "stateInterval": 1000, "agvs": [agv("agv-1"), agv("agv-2")]});
    std::fs::write(&cfg, v.to_string()).unwrap();
    Proc(
        Command::new("node")
            .arg(repo().join("tests/vda5050/agvs.mjs"))
            .arg(&cfg)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("node is installed"),
    )
}

/// The office fleet file without its REST robot.
fn fleet(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("examples/office-fleet-vda5050.json")).unwrap();
    let mut f: Value = serde_json::from_str(&text).unwrap();
    let robots = f["robots"].as_array_mut().unwrap();
    robots.retain(|r| r["id"] == "agv-1" || r["id"] == "agv-2");
    let path = dir.join("fleet.json");
    std::fs::write(&path, f.to_string()).unwrap();
    path
}

fn serve(dir: &Path, port: u16, broker: u16, lapse: f64) -> Proc {
    let url = format!("mqtt://127.0.0.1:{broker}");
    serve_on(dir, port, &url, lapse, &[])
}

/// `baton serve` with the office map and two-vehicle fleet, bridged to the broker at `url`.
fn serve_on(dir: &Path, port: u16, url: &str, lapse: f64, more: &[&str]) -> Proc {
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("serve.log"))
        .unwrap();
    Proc(
        Command::new(env!("CARGO_BIN_EXE_baton"))
            .arg("serve")
            .arg("--map")
            .arg(repo().join("examples/office-map.json"))
            .arg("--fleet")
            .arg(fleet(dir))
            .arg("--data")
            .arg(dir.join("data"))
            .args(["--addr", &format!("127.0.0.1:{port}")])
            .args(["--speedup", &lapse.to_string(), "--dead-timeout", "60"])
            .args(["--vda5050", url])
            .args(more)
            .stdout(Stdio::null())
            .stderr(Stdio::from(log))
            .spawn()
            .unwrap(),
    )
}

async fn get(c: &reqwest::Client, base: &str, path: &str, token: &str) -> Value {
    c.get(format!("{base}{path}"))
        .bearer_auth(token)
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap_or(Value::Null)
}

/// Polls `path` until `ok` holds (at most `secs`); the last answer either way.
async fn until(
    c: &reqwest::Client,
    base: &str,
    path: &str,
    token: &str,
    secs: u64,
    ok: impl Fn(&Value) -> bool,
) -> Value {
    let end = Instant::now() + Duration::from_secs(secs);
    loop {
        let v = get(c, base, path, token).await;
        if ok(&v) || Instant::now() > end {
            return v;
        }
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
}

fn statuses(list: &Value) -> Vec<(String, String)> {
    list.as_array()
        .or_else(|| list["requests"].as_array())
        .map(|a| {
            a.iter()
                .map(|r| {
                    let s = |k: &str| r[k].as_str().unwrap_or("").to_string();
                    (s("id"), s("status"))
                })
                .collect()
        })
        .unwrap_or_default()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_drives_virtual_agvs_and_a_kill_9_loses_nothing() {
    let dir = std::env::temp_dir().join(format!("baton-vda5050-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (broker, port, lapse) = (free_port(), free_port(), 5.0);
    let _mosq = mosquitto(&dir, broker);
    std::thread::sleep(Duration::from_millis(500));
    let _agvs = agvs(&dir, broker, lapse, &json!({}));
    let mut srv = serve(&dir, port, broker, lapse);
    let (c, base) = (reqwest::Client::new(), format!("http://127.0.0.1:{port}"));
    wait_up(&c, &base).await;
    let op = std::fs::read_to_string(dir.join("data/operator-token"))
        .unwrap()
        .trim()
        .to_string();
    let st = until(&c, &base, "/api/v1/vda5050", &op, 30, |s| {
        s["counts"]["states_applied"].as_u64().unwrap_or(0) >= 2
    })
    .await;
    assert!(
        st["counts"]["states_applied"].as_u64().unwrap_or(0) >= 2,
        "both vehicles heard: {st}"
    );

    let mut ids = Vec::new();
    for (from, to) in [
        ("R104", "R203"),
        ("kitchen", "printer"),
        ("mailroom", "lab"),
    ] {
        let r = c
            .post(format!("{base}/api/v1/requests"))
            .bearer_auth(&op)
            .json(&json!({"pickup": from, "dropoff": to, "window": "soft"}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status().as_u16(), 201);
        let v: Value = r.json().await.unwrap();
        ids.push(v["id"].as_str().unwrap().to_string());
    }
    // One delivered by a vehicle, then kill -9 mid-work.
    let list = until(&c, &base, "/api/v1/requests", &op, 120, |l| {
        statuses(l).iter().any(|(_, s)| s == "delivered")
    })
    .await;
    assert!(
        statuses(&list).iter().any(|(_, s)| s == "delivered"),
        "a vehicle delivered a request: {list}\n{}",
        std::fs::read_to_string(dir.join("serve.log")).unwrap_or_default()
    );
    srv.0.kill().unwrap(); // SIGKILL
    srv.0.wait().unwrap();

    drop(srv);
    let _srv = serve(&dir, port, broker, lapse);
    wait_up(&c, &base).await;
    let after = get(&c, &base, "/api/v1/requests", &op).await;
    let known: Vec<String> = statuses(&after).into_iter().map(|(id, _)| id).collect();
    for id in &ids {
        assert!(known.contains(id), "{id} survived the kill: {after}");
    }
    let done = until(&c, &base, "/api/v1/requests", &op, 240, |l| {
        let s = statuses(l);
        ids.iter()
            .all(|id| s.iter().any(|(i, st)| i == id && st == "delivered"))
    })
    .await;
    let s = statuses(&done);
    for id in &ids {
        assert!(
            s.iter().any(|(i, st)| i == id && st == "delivered"),
            "{id} delivered after the restart: {done}\n{}",
            std::fs::read_to_string(dir.join("serve.log")).unwrap_or_default()
        );
    }
    let robots = get(&c, &base, "/api/v1/robots", &op).await;
    let dead: Vec<&Value> = robots["robots"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["status"] == "dead")
        .collect();
    assert!(dead.is_empty(), "nobody dead after the restart: {robots}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A vehicle whose retained factsheet says it is slower than the fleet file plans it stops
/// the server at start, with the reason.
#[test]
fn a_factsheet_that_does_not_fit_the_fleet_file_stops_the_server() {
    let dir = std::env::temp_dir().join(format!("baton-vda5050-sheet-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (broker, port) = (free_port(), free_port());
    let _mosq = mosquitto(&dir, broker);
    std::thread::sleep(Duration::from_millis(500));
    let _agvs = agvs(
        &dir,
        broker,
        1.0,
        &json!({"speed": 0.3, "publishFactsheet": true}),
    );
    std::thread::sleep(Duration::from_secs(3)); // connected, factsheets retained
    let mut srv = serve(&dir, port, broker, 1.0);
    let end = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(s) = srv.0.try_wait().unwrap() {
            break Some(s);
        }
        if Instant::now() > end {
            break None;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let log = std::fs::read_to_string(dir.join("serve.log")).unwrap_or_default();
    let status = status.unwrap_or_else(|| panic!("the server kept running:\n{log}"));
    assert!(!status.success(), "{log}");
    assert!(
        log.contains("factsheet does not fit") && log.contains("speedMax 0.3"),
        "the reason, naming the speed: {log}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `openssl` with `args` in `dir`.
fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("openssl is installed (scripts/deps.sh)");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A CA of our own and a broker certificate it signed, for localhost: ca.pem, server.pem and
/// server.key in `dir`.
fn certificates(dir: &Path) {
    let days = ["-days", "2"];
    openssl(
        dir,
        &[
            &[
                "req",
                "-x509",
                "-newkey",
                "rsa:2048",
                "-nodes",
                "-keyout",
                "ca.key",
                "-out",
                "ca.pem",
                "-subj",
                "/CN=Baton test CA",
            ][..],
            &days,
        ]
        .concat(),
    );
    openssl(
        dir,
        &[
            "req",
            "-newkey",
            "rsa:2048",
            "-nodes",
            "-keyout",
            "server.key",
            "-out",
            "server.csr",
            "-subj",
            "/CN=localhost",
        ],
    );
    std::fs::write(
        dir.join("ext.cnf"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\n\
         keyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth\n",
    )
    .unwrap();
    openssl(
        dir,
        &[
            &[
                "x509",
                "-req",
                "-in",
                "server.csr",
                "-CA",
                "ca.pem",
                "-CAkey",
                "ca.key",
                "-CAcreateserial",
                "-out",
                "server.pem",
                "-extfile",
                "ext.cnf",
            ][..],
            &days,
        ]
        .concat(),
    );
    // Mosquitto started as root reads its files as the user `mosquitto`: a throwaway key.
    use std::os::unix::fs::PermissionsExt;
    let readable = std::fs::Permissions::from_mode(0o644);
    std::fs::set_permissions(dir.join("server.key"), readable).unwrap();
}

/// `mqtts://`: with `--vda5050-ca` naming the plant's own CA the bridge connects over TLS and
/// takes the vehicles' states; without it the broker's certificate is not trusted and the
/// bridge stays unconnected; a CA file with no certificate is refused at start.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mqtts_with_the_plants_own_ca() {
    let dir = std::env::temp_dir().join(format!("baton-vda5050-tls-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    certificates(&dir);
    let (tls, plain, port) = (free_port(), free_port(), free_port());
    let d = dir.display();
    // A TLS listener for Baton, and a plain one for the virtual AGVs.
    let _mosq = mosquitto_with(
        &dir,
        tls,
        &format!(
            "cafile {d}/ca.pem\ncertfile {d}/server.pem\nkeyfile {d}/server.key\n\
             listener {plain} 127.0.0.1\n"
        ),
    );
    std::thread::sleep(Duration::from_millis(500));
    let _agvs = agvs(&dir, plain, 1.0, &json!({}));
    let (c, base) = (reqwest::Client::new(), format!("http://127.0.0.1:{port}"));
    let url = format!("mqtts://localhost:{tls}");
    let ca = dir.join("ca.pem");

    let bad = dir.join("not-a-ca.pem");
    std::fs::write(&bad, "hello").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_baton"))
        .args(["serve", "--map"])
        .arg(repo().join("examples/office-map.json"))
        .arg("--fleet")
        .arg(fleet(&dir))
        .arg("--data")
        .arg(dir.join("bad-data"))
        .args([
            "--addr",
            &format!("127.0.0.1:{port}"),
            "--vda5050",
            &url,
            "--vda5050-ca",
        ])
        .arg(&bad)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("holds no PEM certificate"),
        "{err}"
    );

    {
        let _srv = serve_on(&dir, port, &url, 1.0, &[]);
        wait_up(&c, &base).await;
        let op = std::fs::read_to_string(dir.join("data/operator-token")).unwrap();
        tokio::time::sleep(Duration::from_secs(3)).await;
        let st = get(&c, &base, "/api/v1/vda5050", op.trim()).await;
        assert_eq!(st["connected"], false, "an unknown CA is not trusted: {st}");
    }
    let _srv = serve_on(
        &dir,
        port,
        &url,
        1.0,
        &["--vda5050-ca", ca.to_str().unwrap()],
    );
    wait_up(&c, &base).await;
    let op = std::fs::read_to_string(dir.join("data/operator-token")).unwrap();
    let st = until(&c, &base, "/api/v1/vda5050", op.trim(), 30, |s| {
        s["connected"] == true && s["counts"]["states_applied"].as_u64().unwrap_or(0) >= 2
    })
    .await;
    assert_eq!(st["connected"], true, "{st}");
    assert!(
        st["counts"]["states_applied"].as_u64().unwrap_or(0) >= 2,
        "{st}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
