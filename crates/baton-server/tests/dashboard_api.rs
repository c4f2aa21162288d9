//! What the dashboard needs from the server: the page and its modules served at `/` (with a
//! policy that allows only the server's own resources), `GET /api/v1/me`, and a driving robot's
//! edge in `GET /api/v1/robots/{id}`. The page itself is tested in a real browser by
//! `crates/baton-cli/tests/dashboard.rs`.

mod common;

use common::start;
use serde_json::json;

#[tokio::test]
async fn the_page_and_its_modules_are_served_with_a_strict_policy() {
    let s = start(0.0).await;
    let r = s.client.get(s.url("/")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let h = r.headers().clone();
    assert!(h["content-type"].to_str().unwrap().starts_with("text/html"));
    let csp = h["content-security-policy"].to_str().unwrap();
    assert!(csp.contains("default-src 'self'") && csp.contains("script-src 'self'"));
    let html = r.text().await.unwrap();
    assert!(html.contains(r#"<script type="module" src="/dashboard/app.js">"#));
    for file in ["app.js", "api.js", "state.js", "style.css"] {
        let r = s
            .client
            .get(s.url(&format!("/dashboard/{file}")))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{file}");
        let ct = r.headers()["content-type"].to_str().unwrap().to_string();
        let want = if file.ends_with(".js") {
            "text/javascript"
        } else {
            "text/css"
        };
        assert!(ct.starts_with(want), "{file}: {ct}");
    }
    // Nothing else under the folder, and no way out of it.
    for path in [
        "/dashboard/nope.js",
        "/dashboard/../Cargo.toml",
        "/dashboard/",
    ] {
        let r = s.get(path, "").await;
        assert_eq!(r.status, 404, "{path}");
        assert_eq!(r.body["code"], "not_found", "{path}");
    }
    s.shutdown().await;
}

#[tokio::test]
async fn me_says_who_the_credentials_belong_to() {
    let s = start(0.0).await;
    let op = s.get("/api/v1/me", &s.operator).await;
    assert_eq!(op.status, 200);
    assert_eq!(op.body, json!({"role": "operator", "id": ""}));
    let ann = s.person("ann").await;
    let me = s.get("/api/v1/me", &ann).await;
    assert_eq!(me.body["role"], "person");
    assert!(!me.body["id"].as_str().unwrap().is_empty());
    let bot = s.get("/api/v1/me", &s.robot_token("bot-1")).await;
    assert_eq!(bot.body, json!({"role": "robot", "id": "bot-1"}));
    assert_eq!(s.get("/api/v1/me", "").await.status, 401);
    assert_eq!(s.get("/api/v1/me", "pk_unknown").await.status, 401);
    s.shutdown().await;
}

#[tokio::test]
async fn a_driving_robot_shows_the_edge_it_drives() {
    let s = start(0.0).await;
    let tok = s.robot_token("bot-1");
    s.engine.clock.set(10.0);
    let drive = json!({"position": {"node": "dock", "next": "cx", "arrival": 16.0}});
    let r = s
        .put("/api/v1/robots/bot-1/state", &tok, drive.clone())
        .await;
    assert_eq!(r.status, 200, "{:?}", r.body);
    let v = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(v["moving"], true);
    assert_eq!(
        (v["from"].as_str(), v["node"].as_str()),
        (Some("dock"), Some("cx"))
    );
    assert_eq!(
        (v["departed"].as_f64(), v["arrival"].as_f64()),
        (Some(10.0), Some(16.0))
    );
    // A heartbeat on the same edge keeps the departure.
    s.engine.clock.set(13.0);
    s.put("/api/v1/robots/bot-1/state", &tok, drive).await;
    let v = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(v["departed"].as_f64(), Some(10.0));
    // Standing: no edge.
    s.engine.clock.set(16.0);
    s.put("/api/v1/robots/bot-1/state", &tok, json!({"node": "cx"}))
        .await;
    let v = s.get("/api/v1/robots/bot-1", &s.operator).await.body;
    assert_eq!(v["moving"], false);
    assert!(v.get("from").is_none() && v.get("departed").is_none());
    // A position from a node that does not exist is refused, naming the field.
    let bad = json!({"position": {"node": "nowhere", "next": "cx", "arrival": 20.0}});
    let r = s.put("/api/v1/robots/bot-1/state", &tok, bad).await;
    assert_eq!(r.status, 422);
    assert_eq!(r.body["field"], "position.node");
    s.shutdown().await;
}

#[tokio::test]
async fn a_request_has_a_story_its_owner_may_read() {
    let s = start(0.0).await;
    let ann = s.person("ann").await;
    let bob = s.person("bob").await;
    let body = json!({"pickup": "mailroom", "dropoff": "R204", "window": "soft"});
    let q = s.post("/api/v1/requests", &ann, body).await;
    assert_eq!(q.status, 201, "{}", q.body);
    let id = q.body["id"].as_str().unwrap().to_string();
    let story = s.get(&format!("/api/v1/requests/{id}/story"), &ann).await;
    assert_eq!(story.status, 200, "{}", story.body);
    assert_eq!(story.body["request"]["id"], id.as_str());
    let steps = story.body["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 1, "{steps:?}");
    assert_eq!(steps[0]["kind"], "request_accepted");
    let robot = q.body["robots"][0].as_str().unwrap();
    assert_eq!(steps[0]["text"], format!("accepted: {robot} will carry it"));
    // Someone else's story is not theirs to read; an unknown one names the field.
    let other = s.get(&format!("/api/v1/requests/{id}/story"), &bob).await;
    assert_eq!(other.status, 403);
    let none = s.get("/api/v1/requests/m999/story", &ann).await;
    assert_eq!(
        (none.status, none.body["field"].as_str()),
        (404, Some("id"))
    );
    s.shutdown().await;
}

#[tokio::test]
async fn a_decommissioned_robot_can_be_recommissioned_once() {
    let s = start(0.0).await;
    let path = "/api/v1/robots/bot-2/recommission";
    let early = s.post(path, &s.operator, json!({})).await;
    assert_eq!(
        (early.status, early.body["field"].as_str()),
        (409, Some("id"))
    );
    let d = s
        .post("/api/v1/robots/bot-2/decommission", &s.operator, json!({}))
        .await;
    assert_eq!(d.status, 200, "{}", d.body);
    let ann = s.person("ann").await;
    let refused = s.post(path, &ann, json!({})).await;
    assert_eq!(refused.status, 403);
    let r = s.post(path, &s.operator, json!({})).await;
    assert_eq!(r.status, 200, "{}", r.body);
    let bot = s.get("/api/v1/robots/bot-2", &s.operator).await;
    assert_eq!(bot.body["status"], "working");
    let plan = s
        .get("/api/v1/robots/bot-2/plan", &s.robot_token("bot-2"))
        .await;
    assert_eq!(plan.body["active"], true, "{}", plan.body);
    let again = s.post(path, &s.operator, json!({})).await;
    assert_eq!(again.status, 409);
    s.shutdown().await;
}
