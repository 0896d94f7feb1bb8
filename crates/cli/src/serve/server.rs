//! The HTTP server: bound to 127.0.0.1 only, requests naming another host refused (a
//! page elsewhere cannot reach the planner through DNS rebinding) and so are requests a
//! page of another origin sends; bodies limited to [`BODY_LIMIT`] bytes (`413` beyond).
//!
//! | route | what |
//! |---|---|
//! | `GET /`, `/planner.js`, `/view.js`, `/planner.css` | the page ([`super::assets`]) |
//! | `GET /model.js`, `GET /api/model` | the model, its surfaces and unit responses ([`super::scene`]) |
//! | `POST /api/predict`, `/api/check`, `/api/solve`, `/api/skin.stl`, `/api/plan.toml` | [`super::api`] |
//!
//! Anything else is `404`, a path that climbs (`..`, also encoded) `400`.

use std::io::Write;
use std::net::Ipv4Addr;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{Context, Result};
use axum::extract::{DefaultBodyLimit, Request};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;

use super::api::{self, ApiError, AppState, Shared};
use super::assets;
use super::scene::{self, Scene};
use super::Loaded;

/// The largest request body accepted, bytes (a plan is a few hundred).
pub(crate) const BODY_LIMIT: usize = 64 * 1024;

/// The host a `Host` header names, without its port.
fn host_name(h: &str) -> &str {
    if let Some(rest) = h.strip_prefix('[') {
        return rest.split(']').next().unwrap_or("");
    }
    h.rsplit_once(':').map_or(h, |(host, _)| host)
}

fn loopback(host: &str) -> bool {
    host == "127.0.0.1" || host.eq_ignore_ascii_case("localhost")
}

/// Why a request is refused: a `Host` that is not this machine's loopback name (`421`), or
/// a page of another origin sending it (`403`: another site open in the browser cannot run
/// solves).
fn refusal(headers: &HeaderMap) -> Option<ApiError> {
    let named = |name| {
        headers
            .get(name)
            .map(|h: &HeaderValue| h.to_str().unwrap_or("?"))
    };
    if !named(header::HOST).map(host_name).is_none_or(loopback) {
        return Some(ApiError::new(
            StatusCode::MISDIRECTED_REQUEST,
            "the planner answers requests for 127.0.0.1 only",
        ));
    }
    let origin = named(header::ORIGIN)?;
    if origin
        .strip_prefix("http://")
        .map(host_name)
        .is_some_and(loopback)
    {
        return None;
    }
    Some(ApiError::new(
        StatusCode::FORBIDDEN,
        format!("a page from {origin} cannot use the planner: open it at 127.0.0.1"),
    ))
}

/// Refuses what [`refusal`] refuses; marks every answer `nosniff`.
async fn loopback_only(req: Request, next: Next) -> Response {
    if let Some(e) = refusal(req.headers()) {
        return e.into_response();
    }
    let mut r = next.run(req).await;
    r.headers_mut().insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    r
}

fn router(state: Shared) -> Router {
    Router::new()
        .route("/", get(assets::index))
        .route("/planner.js", get(assets::script))
        .route("/view.js", get(assets::view))
        .route("/planner.css", get(assets::style))
        .route("/model.js", get(assets::model_script))
        .route("/api/model", get(api::model))
        .route("/api/predict", post(api::predict))
        .route("/api/check", post(api::check))
        .route("/api/solve", post(api::solve))
        .route("/api/skin.stl", post(api::skin_stl))
        .route("/api/plan.toml", post(api::plan_toml))
        .fallback(assets::fallback)
        .layer(DefaultBodyLimit::max(BODY_LIMIT))
        .layer(middleware::from_fn(loopback_only))
        .with_state(state)
}

/// Binds 127.0.0.1:`port` (0: any free port), prints the URL and serves until the
/// process is interrupted.
///
/// # Errors
/// When the port cannot be bound or the server stops on an I/O error.
pub(crate) fn serve(loaded: Loaded, port: u16) -> Result<()> {
    let scene = Scene::new(&loaded.atlas);
    let model_json = scene::model_json(&loaded, &scene).to_string();
    let name = loaded.name.clone();
    let state = Arc::new(AppState {
        loaded,
        scene,
        model_json,
        solving: AtomicBool::new(false),
    });
    let listener = std::net::TcpListener::bind((Ipv4Addr::LOCALHOST, port))
        .with_context(|| format!("--port {port}: cannot listen on 127.0.0.1:{port}"))?;
    listener.set_nonblocking(true)?;
    let addr = listener.local_addr()?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()
        .context("cannot start the server's runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::from_std(listener)?;
        println!("maxillo serve: the planner for {name} is at http://{addr}/ (Ctrl-C stops it)");
        std::io::stdout().flush()?;
        axum::serve(listener, router(state)).await
    })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::host_name;

    #[test]
    fn host_names_lose_their_port() {
        assert_eq!(host_name("127.0.0.1:8080"), "127.0.0.1");
        assert_eq!(host_name("localhost"), "localhost");
        assert_eq!(host_name("[::1]:80"), "::1");
        assert_eq!(host_name("evil.example:80"), "evil.example");
    }
}
