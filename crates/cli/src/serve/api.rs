//! The planner's JSON API. Every route takes the plan as the request body, in the TOML of
//! `face osteotomy --plan` ([`maxillo_face::osteotomy::plan`]), checked the same way: a
//! bad plan is `400` with `{"error": message}`.
//!
//! - `POST /api/predict`: the fast prediction (the unit responses combined, as `face
//!   osteotomy --response`; with `serve --sliding` the contact iterations run on the
//!   flexibility): every node's displacement, the landmarks and the ratios.
//! - `POST /api/check`: how deep the fast prediction puts soft tissue inside the moved
//!   bone and teeth, with a warning beyond 0.1 mm, and the ratios (the page asks after
//!   each move); with the mucosa sliding also that prediction at the page's vertices and
//!   landmarks, which the page then shows instead of its own combination.
//! - `POST /api/solve`: the full large-deformation solve of `face osteotomy --nonlinear`
//!   (off the async executor), and its difference from the fast prediction.
//! - `POST /api/skin.stl`: the predicted skin, binary STL (as `skin_after.stl`).
//! - `POST /api/plan.toml`: the plan checked and given back as a file to save.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use axum::body::Bytes;
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use maxillo_face::osteotomy::ratios::RatioCheck;
use maxillo_face::osteotomy::{
    Deformation, Kinematics, LandmarkMove, Plan, Prediction, RigidMotion,
};
use serde_json::{json, Value};

use super::scene::Scene;
use super::Loaded;

/// The increments of the full solve (as `face osteotomy --nonlinear`'s default).
pub(crate) const SOLVE_INCREMENTS: usize = 10;

/// The name plans have in error messages.
const PLAN: &str = "the plan";

/// What the server holds.
pub(crate) struct AppState {
    pub loaded: Loaded,
    pub scene: Scene,
    /// `/api/model`, serialised once.
    pub model_json: String,
    /// Whether a full solve is running (one at a time).
    pub solving: AtomicBool,
}

pub(crate) type Shared = Arc<AppState>;

/// An error answer: a status and a message, sent as `{"error": message}`.
#[derive(Debug)]
pub(crate) struct ApiError {
    pub status: StatusCode,
    pub message: String,
}

impl ApiError {
    pub fn new(status: StatusCode, message: impl Into<String>) -> ApiError {
        ApiError {
            status,
            message: message.into(),
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let body = json!({"error": self.message}).to_string();
        (
            self.status,
            [(header::CONTENT_TYPE, "application/json")],
            body,
        )
            .into_response()
    }
}

/// A JSON answer.
pub(crate) fn json_response(v: &Value) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], v.to_string()).into_response()
}

/// The plan of a request body and its rigid motions on the model.
fn plan_of(s: &AppState, body: &[u8]) -> Result<(Plan, Vec<RigidMotion>), ApiError> {
    let bad = |m: String| ApiError::new(StatusCode::BAD_REQUEST, m);
    let text = std::str::from_utf8(body).map_err(|_| {
        bad(
            "the plan is not UTF-8 text: expected the TOML of `maxillo face osteotomy --plan`"
                .into(),
        )
    })?;
    let plan = Plan::parse(text, PLAN).map_err(|e| bad(e.to_string()))?;
    let motions = s
        .loaded
        .surgery
        .motions(&plan, PLAN)
        .map_err(|e| bad(e.to_string()))?;
    Ok((plan, motions))
}

/// The fast prediction, as `face osteotomy --response`: every node's displacement (mm),
/// the landmarks and the ratios, with the mucosa sliding the contact iterations on the
/// flexibility; `422` when they do not settle.
fn fast(s: &AppState, motions: &[RigidMotion]) -> Result<Prediction, ApiError> {
    s.loaded
        .planner
        .prediction(&s.loaded.surgery, motions)
        .map_err(|e| {
            ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("the fast prediction failed: {e}"),
            )
        })
}

fn landmarks_json(landmarks: &[LandmarkMove]) -> Vec<Value> {
    landmarks
        .iter()
        .map(|l| json!({"name": l.name, "kind": l.kind, "position": l.position, "displacement": l.displacement, "magnitude": l.magnitude()}))
        .collect()
}

fn ratios_json(ratios: &[RatioCheck]) -> Vec<Value> {
    ratios
        .iter()
        .map(|r| json!({"ratio": r.name, "value": r.value, "range": [r.range.0, r.range.1], "source": r.source, "inside": r.inside, "soft_advance_mm": r.soft_advance, "hard_advance_mm": r.hard_advance}))
        .collect()
}

/// The largest displacement magnitude of a field (3 per node), mm.
fn max_magnitude(u: &[f64]) -> f64 {
    u.chunks_exact(3)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max)
}

/// How deep the fast prediction puts soft tissue inside the moved bone and teeth, mm,
/// and the warning when that is beyond what sliding allows.
fn penetration(p: &Prediction) -> (f64, Vec<String>) {
    let depth = p.solve.max_penetration_mm.unwrap_or(0.0);
    let warnings = if depth > CHECK_DEPTH {
        vec![if p.solve.sliding {
            format!(
                "the fast prediction puts soft tissue {depth:.2} mm inside the moved bone or teeth"
            )
        } else {
            format!("the fast prediction puts soft tissue {depth:.2} mm inside the moved bone or teeth (linear, the mucosa free): `maxillo serve --sliding` (a `face planner --sliding` folder) keeps it out")
        }]
    } else {
        Vec::new()
    };
    (depth, warnings)
}

/// Penetration beyond this is warned about, mm (as `face osteotomy` does).
const CHECK_DEPTH: f64 = 0.1;

/// `POST /api/check`: what the fast prediction of the plan leaves outside the model's
/// validity (soft tissue inside the bone or teeth). With the mucosa sliding the page's
/// own combination of the responses leaves the contact out, so the answer also has the
/// sliding prediction at the page's vertices and landmarks.
pub(crate) async fn check(State(s): State<Shared>, body: Bytes) -> Result<Response, ApiError> {
    let (_, motions) = plan_of(&s, &body)?;
    let p = fast(&s, &motions)?;
    let (depth, warnings) = penetration(&p);
    let mut out = json!({
        "max_penetration_mm": depth,
        "warnings": warnings,
        "sliding": p.solve.sliding,
        "clinical_check": ratios_json(&p.ratios),
    });
    if p.solve.sliding {
        out["contact_iterations"] = p.solve.contact_iterations.into();
        out["landmarks"] = landmarks_json(&p.landmarks).into();
        out["vertex_displacements_mm"] = s.scene.at_vertices(&p.u).into();
    }
    Ok(json_response(&out))
}

/// `POST /api/predict`.
pub(crate) async fn predict(State(s): State<Shared>, body: Bytes) -> Result<Response, ApiError> {
    let (_, motions) = plan_of(&s, &body)?;
    let t = Instant::now();
    let p = fast(&s, &motions)?;
    let time_s = t.elapsed().as_secs_f64();
    let (depth, warnings) = penetration(&p);
    Ok(json_response(&json!({
        "max_penetration_mm": depth,
        "warnings": warnings,
        "prediction": if p.solve.sliding {
            "combination of the unit responses, the mucosa sliding in contact on the flexibility (small rotations linearised)"
        } else {
            "combination of the unit responses (small rotations linearised)"
        },
        "sliding": p.solve.sliding,
        "contact_iterations": p.solve.contact_iterations,
        "units": "mm; DICOM LPS",
        "motions": motions,
        "max_displacement_mm": max_magnitude(&p.u),
        "landmarks": landmarks_json(&p.landmarks),
        "clinical_check": ratios_json(&p.ratios),
        "displacements_mm": p.u,
        "time_s": time_s,
    })))
}

/// Clears the running flag however the solve ends.
struct Solving<'a>(&'a AtomicBool);

impl Drop for Solving<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::SeqCst);
    }
}

/// The full solve's difference from the fast prediction: the largest on the skin, and
/// at each landmark (full minus fast, mm).
fn difference(
    s: &AppState,
    full: &[f64],
    fast: &[f64],
    lf: &[LandmarkMove],
    lq: &[LandmarkMove],
) -> Value {
    let scene = &s.scene;
    let (mut max, mut at) = (0.0, 0);
    for &a in &scene.nodes[..scene.skin_vertices] {
        let d = (0..3)
            .map(|k| (full[3 * a + k] - fast[3 * a + k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if d > max {
            (max, at) = (d, a);
        }
    }
    let landmarks: Vec<Value> = lf
        .iter()
        .filter_map(|l| {
            let q = lq.iter().find(|q| q.name == l.name)?;
            let d = [0, 1, 2].map(|k| l.displacement[k] - q.displacement[k]);
            let m = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            Some(json!({"name": l.name, "kind": l.kind, "difference": d, "magnitude": m}))
        })
        .collect();
    json!({
        "max_skin_mm": max,
        "max_skin_at_mm": s.loaded.surgery.model.mesh.coords.get(at),
        "max_landmark_mm": landmarks.iter().filter_map(|l| l["magnitude"].as_f64()).fold(0.0, f64::max),
        "landmarks": landmarks,
    })
}

/// `POST /api/solve`: one at a time; `429` while another runs, `422` when it fails.
pub(crate) async fn solve(State(s): State<Shared>, body: Bytes) -> Result<Response, ApiError> {
    let (_, motions) = plan_of(&s, &body)?;
    if s.solving
        .compare_exchange(false, true, Ordering::SeqCst, Ordering::SeqCst)
        .is_err()
    {
        return Err(ApiError::new(
            StatusCode::TOO_MANY_REQUESTS,
            "a full solve is already running: try again when it ends",
        ));
    }
    let state = Arc::clone(&s);
    let m = motions.clone();
    let run = tokio::task::spawn_blocking(move || {
        let _guard = Solving(&state.solving);
        let deformation = Deformation::Nonlinear {
            increments: SOLVE_INCREMENTS,
        };
        state
            .loaded
            .surgery
            .predict(&m, Kinematics::Exact, deformation)
    })
    .await;
    let full = match run {
        Ok(Ok(p)) => p,
        Ok(Err(e)) => {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                format!("the full solve failed: {e}"),
            ))
        }
        Err(e) => {
            return Err(ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("the full solve stopped: {e}"),
            ))
        }
    };
    let quick = fast(&s, &motions)?;
    let diff = difference(&s, &full.u, &quick.u, &full.landmarks, &quick.landmarks);
    Ok(json_response(&json!({
        "analysis": format!(
            "nonlinear static (NLGEOM, total Lagrangian), neo-Hookean skin and hyperelastic muscles, {SOLVE_INCREMENTS} increments, exact rotations, {}",
            if full.solve.sliding { "the mucosa sliding on the moving bone and teeth (contact)" } else { "the mucosa free (no contact)" }
        ),
        "units": "mm; DICOM LPS",
        "max_displacement_mm": max_magnitude(&full.u),
        "landmarks": landmarks_json(&full.landmarks),
        "clinical_check": ratios_json(&full.ratios),
        "difference_from_fast": diff,
        "vertex_displacements_mm": s.scene.at_vertices(&full.u),
        "solver": full.solve,
    })))
}

/// `POST /api/skin.stl`.
pub(crate) async fn skin_stl(State(s): State<Shared>, body: Bytes) -> Result<Response, ApiError> {
    let (_, motions) = plan_of(&s, &body)?;
    let p = fast(&s, &motions)?;
    let mesh = s.scene.skin_mesh(&s.loaded.surgery.model.mesh.coords, &p.u);
    let mut bytes = Vec::new();
    maxillo_imaging::surface_io::write_stl(&mut bytes, &mesh).map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("cannot write the STL: {e}"),
        )
    })?;
    Ok((
        [
            (header::CONTENT_TYPE, "model/stl"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"skin_predicted.stl\"",
            ),
        ],
        bytes,
    )
        .into_response())
}

/// `POST /api/plan.toml`: the plan, checked, as a file.
pub(crate) async fn plan_toml(State(s): State<Shared>, body: Bytes) -> Result<Response, ApiError> {
    plan_of(&s, &body)?;
    Ok((
        [
            (header::CONTENT_TYPE, "application/toml"),
            (
                header::CONTENT_DISPOSITION,
                "attachment; filename=\"plan.toml\"",
            ),
        ],
        body,
    )
        .into_response())
}

/// `GET /api/model`: the surfaces, responses and landmarks the page combines.
pub(crate) async fn model(State(s): State<Shared>) -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        s.model_json.clone(),
    )
        .into_response()
}
