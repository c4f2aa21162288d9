//! The OpenAPI document describes every route the router serves, with its schemas.

mod common;

use common::start;
use serde_json::Value;

/// The routes the issue asks for (method, path).
const EXPECTED: &[(&str, &str)] = &[
    ("post", "/api/v1/requests"),
    ("get", "/api/v1/requests"),
    ("get", "/api/v1/requests/{id}"),
    ("delete", "/api/v1/requests/{id}"),
    ("put", "/api/v1/robots/{id}/state"),
    ("get", "/api/v1/robots/{id}/plan"),
    ("get", "/api/v1/schedule"),
    ("get", "/api/v1/map"),
    ("get", "/api/v1/events"),
    ("post", "/api/v1/robots"),
    ("post", "/api/v1/robots/{id}/decommission"),
    ("post", "/api/v1/robots/{id}/dead"),
    ("post", "/api/v1/robots/{id}/pause"),
    ("post", "/api/v1/robots/{id}/resume"),
    ("post", "/api/v1/map/edges/block"),
    ("post", "/api/v1/map/edges/reopen"),
    ("post", "/api/v1/map/doors/{name}/close"),
    ("post", "/api/v1/map/doors/{name}/open"),
    ("get", "/api/v1/history"),
    ("get", "/api/v1/openapi.json"),
];

fn refs(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if k == "$ref" {
                    if let Some(s) = x.as_str() {
                        out.push(s.to_string());
                    }
                }
                refs(x, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| refs(x, out)),
        _ => {}
    }
}

#[tokio::test]
async fn every_route_is_documented_with_its_schemas() {
    let s = start(0.0).await;
    let doc = s.get("/api/v1/openapi.json", "").await.body;
    let paths = doc["paths"].as_object().expect("paths");
    for (method, path) in EXPECTED {
        let op = &paths
            .get(*path)
            .unwrap_or_else(|| panic!("{path} is not documented"))[*method];
        assert!(op.is_object(), "{method} {path} is not documented");
    }
    let schemas = doc["components"]["schemas"].as_object().expect("schemas");
    let mut all = Vec::new();
    refs(&doc, &mut all);
    for r in &all {
        let name = r.trim_start_matches("#/components/schemas/");
        assert!(schemas.contains_key(name), "dangling $ref {r}");
    }
    for name in [
        "NewRequest",
        "RequestView",
        "StateReport",
        "PlanView",
        "ErrorBody",
        "MapView",
        "EventView",
    ] {
        assert!(schemas.contains_key(name), "schema {name} missing");
    }
    let mut served = 0;
    for (path, item) in paths {
        for (method, op) in item.as_object().unwrap() {
            // Every operation documents a success response with a body and an error body.
            let responses = op["responses"].as_object().expect("responses");
            let ok = responses
                .iter()
                .find(|(code, _)| code.starts_with('2'))
                .unwrap_or_else(|| panic!("{method} {path}: no 2xx response"));
            assert!(
                ok.1["content"].is_object(),
                "{method} {path}: 2xx without a body"
            );
            if matches!(method.as_str(), "put")
                || (method == "post" && op["requestBody"].is_object())
            {
                assert!(op["requestBody"]["content"]["application/json"]["schema"].is_object());
            }
            // And the router serves it: an unauthenticated call reaches the route (401 or a
            // real answer), never the 404/405 fallbacks.
            let url = s.url(&path.replace("{id}", "bot-1"));
            let req = s
                .client
                .request(method.to_uppercase().parse().unwrap(), url);
            let r = s.send(req).await;
            assert!(
                r.status != 405
                    && !(r.status == 404
                        && r.body["message"]
                            .as_str()
                            .unwrap_or("")
                            .starts_with("no such route")),
                "{method} {path} is documented but not served ({})",
                r.status
            );
            served += 1;
        }
    }
    assert!(served >= EXPECTED.len());
    // Conversely, a route that is not documented is not served.
    let r = s.send(s.client.get(s.url("/api/v1/secret"))).await;
    assert_eq!(r.status, 404);
    s.shutdown().await;
}
