//! The page: HTML, style and script from `crates/cli/assets/planner/`, built into the
//! binary; nothing is read from disk and nothing is loaded from elsewhere (the
//! Content-Security-Policy allows this server only).

use axum::extract::State;
use axum::http::{header, HeaderValue, StatusCode, Uri};
use axum::response::{IntoResponse, Response};

use super::api::{ApiError, Shared};

const INDEX: &str = include_str!("../../assets/planner/index.html");
const SCRIPT: &str = include_str!("../../assets/planner/planner.js");
const VIEW: &str = include_str!("../../assets/planner/view.js");
const STYLE: &str = include_str!("../../assets/planner/planner.css");

/// This server only: no other origin, no inline script or style.
const POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

fn asset(content_type: &'static str, body: String) -> Response {
    let mut r = body.into_response();
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(POLICY),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    r
}

/// `GET /`.
pub(crate) async fn index() -> Response {
    asset("text/html; charset=utf-8", INDEX.to_string())
}

/// `GET /planner.js`.
pub(crate) async fn script() -> Response {
    asset("text/javascript; charset=utf-8", SCRIPT.to_string())
}

/// `GET /view.js`.
pub(crate) async fn view() -> Response {
    asset("text/javascript; charset=utf-8", VIEW.to_string())
}

/// `GET /planner.css`.
pub(crate) async fn style() -> Response {
    asset("text/css; charset=utf-8", STYLE.to_string())
}

/// `GET /model.js`: the model as a script, so that the page has it before it loads (the
/// first picture is drawn before the load event).
pub(crate) async fn model_script(State(s): State<Shared>) -> Response {
    asset(
        "text/javascript; charset=utf-8",
        format!("window.MAXILLO_MODEL = {};\n", s.model_json),
    )
}

/// Percent-decodes a path (bytes that do not decode stay as they are).
fn decode(path: &str) -> String {
    let b = path.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((16 * h + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether a path climbs out of its folder (`..` as a segment, also percent-encoded, or
/// a backslash).
pub(crate) fn climbs(path: &str) -> bool {
    let mut p = path.to_string();
    for _ in 0..3 {
        let d = decode(&p);
        if d == p {
            break;
        }
        p = d;
    }
    p.contains('\\') || p.split('/').any(|s| s == ".." || s == ".")
}

/// Every other route: `400` for a path that climbs, `404` otherwise.
pub(crate) async fn fallback(uri: Uri) -> ApiError {
    let path = uri.path();
    if climbs(path) {
        return ApiError::new(
            StatusCode::BAD_REQUEST,
            "path traversal refused: the planner serves its own page and API only",
        );
    }
    ApiError::new(
        StatusCode::NOT_FOUND,
        format!(
            "{path}: no such page (the planner serves /, /planner.js, /view.js, /planner.css, /model.js and /api/model, /api/predict, /api/check, /api/solve, /api/skin.stl, /api/plan.toml)"
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::climbs;

    #[test]
    fn climbing_paths_are_seen() {
        for p in [
            "/../etc/passwd",
            "/a/%2e%2e/b",
            "/%2E%2E/x",
            "/.%2e/x",
            "/%252e%252e/x",
            "/a\\..\\b",
            "/%5c..",
        ] {
            assert!(climbs(p), "{p}");
        }
        for p in ["/", "/planner.js", "/api/predict", "/a..b", "/%zz"] {
            assert!(!climbs(p), "{p}");
        }
    }
}
