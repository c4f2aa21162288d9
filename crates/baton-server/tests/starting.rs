//! A server that is still opening its store listens and answers every call `503 starting`
//! with `Retry-After`, health check included; once the app is handed over, the same calls are
//! served by it.

mod common;

use baton_server::starting::StartGate;
use baton_server::Server;
use serde_json::json;

#[tokio::test]
async fn calls_before_the_store_is_open_get_503_starting_and_then_the_app() {
    let dir = tempfile::tempdir().unwrap();
    let gate = StartGate::new();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let (stop, mut rx) = tokio::sync::watch::channel(false);
    let task = tokio::spawn(baton_server::run(listener, gate.router(), async move {
        let _ = rx.changed().await;
    }));
    let client = reqwest::Client::new();
    let body = json!({"pickup": "mailroom", "dropoff": "R204", "window": "soft"});
    for (method, path) in [("GET", "/healthz"), ("POST", "/api/v1/requests")] {
        let r = client
            .request(method.parse().unwrap(), format!("{base}{path}"))
            .bearer_auth("op_not_checked_yet")
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 503, "{method} {path}");
        assert_eq!(r.headers()["retry-after"], "1");
        let b: serde_json::Value = r.json().await.unwrap();
        assert_eq!(b["code"], "starting", "{b}");
    }
    assert!(!gate.is_open());

    let server = Server::open(common::office(dir.path(), 0.0)).unwrap();
    let operator = server.secrets.operator.clone().unwrap();
    gate.open(baton_server::app(server.engine.clone()));
    assert!(gate.is_open());
    let r = client.get(format!("{base}/healthz")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let r = client
        .post(format!("{base}/api/v1/requests"))
        .bearer_auth(&operator)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    // The calls refused while starting did nothing: this is the first request.
    let b: serde_json::Value = r.json().await.unwrap();
    assert_eq!(b["id"], "m1", "{b}");
    let _ = stop.send(true);
    let _ = task.await;
    server.engine.stop();
}
