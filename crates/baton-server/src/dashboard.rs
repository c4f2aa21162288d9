//! The dashboard: plain HTML, CSS and JavaScript modules (`crates/baton-server/dashboard/`)
//! served at `/`, with no build step.
//!
//! The files are compiled into the binary with `include_str!`, so `baton serve` is still one
//! file to install and the page always matches the API it was built with. A crate such as
//! rust-embed would do the same with a directory walk and a proc macro; for a handful of files
//! a fixed table is simpler, costs no dependency and makes the list of served paths explicit
//! (nothing else under the folder is reachable).
//!
//! The page holds no secret: it asks for a person's key or the operator token, keeps it in
//! the tab's `sessionStorage`, and sends it as `Authorization: Bearer` on every API call (the
//! event stream too, read with `fetch`), so the server's access control applies unchanged.

use axum::http::{header, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;

/// One embedded file: URL path, content type, text.
struct Asset {
    path: &'static str,
    mime: &'static str,
    text: &'static str,
}

macro_rules! asset {
    ($name:literal, $mime:expr) => {
        Asset {
            path: concat!("/dashboard/", $name),
            mime: $mime,
            text: include_str!(concat!("../dashboard/", $name)),
        }
    };
}

const JS: &str = "text/javascript; charset=utf-8";

/// Every file of the dashboard.
const ASSETS: &[Asset] = &[
    asset!("index.html", "text/html; charset=utf-8"),
    asset!("style.css", "text/css; charset=utf-8"),
    asset!("app.js", JS),
    asset!("api.js", JS),
    asset!("state.js", JS),
    asset!("geometry.js", JS),
    asset!("mapview.js", JS),
    asset!("timeline.js", JS),
    asset!("lists.js", JS),
    asset!("form.js", JS),
    asset!("alerts.js", JS),
    asset!("detail.js", JS),
    asset!("labels.js", JS),
    asset!("operator.js", JS),
    asset!("page.js", JS),
    asset!("frame.js", JS),
    asset!("events.js", JS),
    asset!("connection.js", JS),
    asset!("refresh.js", JS),
    asset!("requests-view.js", JS),
    asset!("map-input.js", JS),
    asset!("session.js", JS),
];

/// Only this server's own files, scripts and API: no CDN, no inline script.
const CSP: &str = "default-src 'self'; img-src 'self' data:; style-src 'self'; \
                   script-src 'self'; connect-src 'self'; frame-ancestors 'none'";

/// With `BATON_DASHBOARD_DIR` set, files are read from that folder at each request instead
/// (for working on the page without rebuilding the server); only the same file names.
fn text_of(a: &Asset) -> std::borrow::Cow<'static, str> {
    if let Some(dir) = std::env::var_os("BATON_DASHBOARD_DIR") {
        let name = a.path.trim_start_matches("/dashboard/");
        if let Ok(t) = std::fs::read_to_string(std::path::Path::new(&dir).join(name)) {
            return t.into();
        }
    }
    a.text.into()
}

fn serve(a: &Asset) -> Response {
    (
        StatusCode::OK,
        [
            (header::CONTENT_TYPE, HeaderValue::from_static(a.mime)),
            (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
            (
                header::X_CONTENT_TYPE_OPTIONS,
                HeaderValue::from_static("nosniff"),
            ),
            (
                header::CONTENT_SECURITY_POLICY,
                HeaderValue::from_static(CSP),
            ),
        ],
        text_of(a),
    )
        .into_response()
}

/// The dashboard's routes: `/` (the page) and `/dashboard/<file>`.
pub fn routes<S: Clone + Send + Sync + 'static>() -> Router<S> {
    let mut r = Router::new().route("/", get(|| async { serve(&ASSETS[0]) }));
    for a in ASSETS {
        r = r.route(a.path, get(move || async move { serve(a) }));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_module_the_page_imports_is_served() {
        // Each `import … from './x.js'` (either quote) in a served file names a served file.
        let mut imports = 0;
        for a in ASSETS {
            for line in a.text.lines() {
                for quote in ['"', '\''] {
                    let Some(rest) = line.split(&format!(" from {quote}./")).nth(1) else {
                        continue;
                    };
                    let name = rest.split(quote).next().unwrap_or_default();
                    let path = format!("/dashboard/{name}");
                    assert!(
                        ASSETS.iter().any(|b| b.path == path),
                        "{} imports {name}, which is not served",
                        a.path
                    );
                    imports += 1;
                }
            }
        }
        // The page is split into modules: the check above must have found their imports.
        assert!(imports >= 5, "only {imports} module imports found");
        let html = ASSETS[0].text;
        assert!(html.contains("/dashboard/app.js") && html.contains("/dashboard/style.css"));
        assert!(!html.contains("http://") && !html.contains("https://"));
    }
}
