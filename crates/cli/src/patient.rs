//! `maxillo face match`: a patient's face model from the patient's CT (the paper's
//! Figure 5). The atlas (built in, or any hexahedron/wedge deck with node sets `SKIN` and
//! `SKULL_FIXED`) is registered onto the skin and skull surfaces by Mesh-Matching
//! (`maxillo_face::patient`), and written as a deck that `maxillo solve` and CalculiX run.
//!
//! Writes `patient.inp`, `patient.vtu` (point data `distance_to_target_mm`: skin nodes to the
//! skin, bone nodes to the skull, 0 elsewhere; cell data `scaled_jacobian`), `landmarks.json`
//! (the atlas's landmarks carried to the patient, `{name, kind, position}` in LPS mm),
//! front and profile renders of the model over the CT skin coloured by distance, and
//! `summary.json` (distances, element validity, quality, time per stage).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use maxillo_face::anatomy::Head;
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::patient::{self, PatientOptions, SKIN_SET, SKULL_SET};
use maxillo_fem::model::Model;
use maxillo_geometry::TriMesh;
use maxillo_io::deck::write::WriteOptions;
use maxillo_io::vtu::Values;
use maxillo_registration::scaled_jacobian;
use serde_json::{json, Value};

use crate::ct::{self, SurfacesArgs, Timings};
use crate::output;
use crate::progress::Progress;
use crate::render::{self, Caption, View};

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct MatchArgs {
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// The patient's CT: a .nii/.nii.gz file, a .nrrd/.nhdr file or a DICOM folder.
    #[arg(long, conflicts_with_all = ["skin", "skull"], required_unless_present = "skin")]
    pub ct: Option<PathBuf>,
    /// SeriesInstanceUID to read when the DICOM folder holds several series.
    #[arg(long, requires = "ct")]
    pub series: Option<String>,
    /// Air/tissue threshold for the skin, in the CT's values (HU for a calibrated CT).
    #[arg(long, default_value_t = -300.0, requires = "ct")]
    pub skin_threshold: f64,
    /// Bone threshold for the skull, in the CT's values.
    #[arg(long, default_value_t = 300.0, requires = "ct")]
    pub bone_threshold: f64,
    /// The skin surface already extracted (STL, LPS mm).
    #[arg(long, requires = "skull")]
    pub skin: Option<PathBuf>,
    /// The skull surface already extracted (STL, LPS mm).
    #[arg(long, requires = "skin")]
    pub skull: Option<PathBuf>,
    /// The model to match: any deck of C3D8/C3D6 elements with node sets SKIN (outer surface
    /// nodes) and SKULL_FIXED (nodes on the bone); default the built-in atlas.
    #[arg(long)]
    pub atlas: Option<PathBuf>,
    /// name,x,y,z rows (LPS mm) of atlas landmarks on the patient, to start the alignment.
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Write patient.inp with C3D8/C3D6 (CalculiX has no hybrid elements).
    #[arg(long)]
    pub calculix: bool,
}

/// The model being matched: the built-in atlas (with its muscles and landmarks) or a deck.
enum Source {
    Atlas(Box<Atlas>),
    Deck(Box<Model>),
}

/// Runs `face match`; returns the summary.
pub fn run(a: &MatchArgs) -> Result<Value> {
    let progress = Progress::new();
    let mut times = Timings::default();
    let t0 = Instant::now();
    let source = times.time("model", &progress, || load_model(a))?;
    let (skin, skull, surfaces) = target_surfaces(a, &mut times, &progress)?;
    let model = match &source {
        Source::Atlas(at) => &at.model,
        Source::Deck(m) => m,
    };
    // the landmarks' similarity starts the alignment (the model stays in its own frame,
    // where the generic head's landmarks and profile are)
    let start = match &a.landmarks {
        Some(path) => Some(landmark_alignment(path, &source)?),
        None => None,
    };
    let atlas_min_sj = min_scaled_jacobian(model);
    let mut attempts = Vec::new();
    let mut matched = None;
    for (k, mut options) in PatientOptions::default()
        .escalation()
        .into_iter()
        .enumerate()
    {
        options.registration.initial = start;
        let m = times.time(&format!("mesh_matching_{}", k + 1), &progress, || {
            match_once(&source, model, &skin, &skull, &options)
        })?;
        let invalid = invalid_elements(&m.0);
        attempts.push(json!({
            "spacings_mm": options.registration.elastic.spacings,
            "lambda": options.registration.elastic.lambda,
            "invalid_elements_after_repair": invalid,
        }));
        if invalid == 0 {
            matched = Some(m);
            break;
        }
    }
    let Some(matched) = matched else {
        bail!(
            "no registration gave a valid patient model ({} tries, each leaving inverted elements after repair); nothing was written",
            attempts.len()
        );
    };
    let (patient_model, patient_atlas, landmarks, report, distances) = matched;
    let patient_min_sj = min_scaled_jacobian(&patient_model);
    let (skin_stats, skull_stats) = (
        stats(&patient_model, SKIN_SET, &distances),
        stats(&patient_model, SKULL_SET, &distances),
    );
    let invalid_after = invalid_elements(&patient_model);
    times.time("write", &progress, || -> Result<()> {
        let options = if a.calculix {
            crate::face::hybrid_to_full()
        } else {
            WriteOptions::default()
        };
        let deck =
            maxillo_io::deck::write::to_string(&short_orientations(&patient_model), &options)?;
        output::write_bytes(&a.out.join("patient.inp"), deck.as_bytes())?;
        write_vtu(&a.out.join("patient.vtu"), &patient_model, &distances)?;
        let marks = landmark_list(&landmarks, patient_atlas.as_ref(), &patient_model);
        output::write_json(&a.out.join("landmarks.json"), &json!(marks))?;
        pictures(a, &patient_model, &skin, &distances)
    })?;
    let summary = json!({
        "units": "mm; coordinates DICOM LPS (x left, y posterior, z superior)",
        "inputs": {
            "ct": a.ct.as_ref().map(|p| p.display().to_string()),
            "skin": a.skin.as_ref().map(|p| p.display().to_string()),
            "skull": a.skull.as_ref().map(|p| p.display().to_string()),
            "atlas": a.atlas.as_ref().map_or("built-in".to_string(), |p| p.display().to_string()),
            "landmarks": a.landmarks.as_ref().map(|p| p.display().to_string()),
            "skin_threshold": a.skin_threshold,
            "bone_threshold": a.bone_threshold,
        },
        "method": "similarity (principal axes, trimmed ICP with scale) then hierarchical cubic B-spline free-form deformation (40, 20, 10, 5 mm), Gauss-Newton on skin-to-skin and bone-to-skull distances with a bending regulariser; fibres mapped by the deformation gradient; inverted or poor elements repaired by moving free nodes",
        "surfaces": surfaces,
        "nodes": patient_model.mesh.num_nodes(),
        "elements": patient_model.mesh.elements.len(),
        "skin_distance_mm": skin_stats,
        "skull_distance_mm": skull_stats,
        "elements_invalid_before_repair": report["repair"]["invalid_before"],
        "elements_invalid_after_repair": invalid_after,
        "min_scaled_jacobian": { "atlas": atlas_min_sj, "patient": patient_min_sj },
        "scaled_jacobians": scaled_jacobians(&patient_model),
        "registration": report,
        "attempts": attempts,
        "outputs": ["patient.inp", "patient.vtu", "landmarks.json", "patient_front.png", "patient_profile.png", "summary.json"],
        "time_s": { "stages": times.json(), "total": t0.elapsed().as_secs_f64() },
    });
    output::write_json(&a.out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// One registration: the moved model, the moved atlas (built-in atlas only), the mapped
/// landmarks, the report and the nodes' distances to their targets ([`node_distances`]).
type Matched = (
    Model,
    Option<Atlas>,
    BTreeMap<String, [f64; 3]>,
    Value,
    Vec<f64>,
);

fn match_once(
    source: &Source,
    model: &Model,
    skin: &TriMesh,
    skull: &TriMesh,
    options: &PatientOptions,
) -> Result<Matched> {
    Ok(match source {
        Source::Atlas(at) => {
            let mut at = (**at).clone();
            at.model = model.clone();
            let p = patient::match_atlas(&at, skin, skull, options)?;
            let report = json!(p.report);
            let d = node_distances(&p.atlas.model, &p.report.groups, &p.group_nodes);
            (p.atlas.model.clone(), Some(p.atlas), p.landmarks, report, d)
        }
        Source::Deck(_) => {
            let fibres = deck_fibres(model);
            let m = patient::match_model(model, &fibres, skin, skull, options, None)?;
            let report = json!(m.report);
            let d = node_distances(&m.model, &m.report.groups, &m.group_nodes);
            (m.model, None, BTreeMap::new(), report, d)
        }
    })
}

/// The built-in atlas, or the deck `--atlas` (checked for its node sets and element shapes).
fn load_model(a: &MatchArgs) -> Result<Source> {
    let Some(path) = &a.atlas else {
        return Ok(Source::Atlas(Box::new(Atlas::generate(
            &AtlasParams::default(),
        )?)));
    };
    let deck = maxillo_io::deck::read(path)?;
    let model = deck.model;
    for set in [SKIN_SET, SKULL_SET] {
        if model.node_sets.get(set).is_none_or(|s| s.is_empty()) {
            bail!(
                "{}: the deck has no node set {set} (face match needs NSET={SKIN_SET} on the outer skin and NSET={SKULL_SET} on the bone)",
                path.display()
            );
        }
    }
    Ok(Source::Deck(Box::new(model)))
}

/// The skin and skull surfaces: extracted from `--ct`, or read from `--skin`/`--skull`.
fn target_surfaces(
    a: &MatchArgs,
    times: &mut Timings,
    progress: &Progress,
) -> Result<(TriMesh, TriMesh, Value)> {
    if let Some(ct_path) = &a.ct {
        let sa = SurfacesArgs {
            ct: ct_path.clone(),
            out: a.out.clone(),
            series: a.series.clone(),
            skin_threshold: a.skin_threshold,
            bone_threshold: a.bone_threshold,
            components: 1,
            fill_cavities: false,
            smooth: 10,
            decimate: 0,
            format: "stl".into(),
        };
        let (_, skin, skull) = ct::read_and_extract(&sa, times, progress)?;
        let info = json!({ "from": "ct", "skin": skin.info, "skull": skull.info });
        return Ok((skin.mesh, skull.mesh, info));
    }
    let (Some(skin), Some(skull)) = (&a.skin, &a.skull) else {
        bail!("face match needs --ct CT, or --skin SKIN.stl and --skull SKULL.stl");
    };
    let read = |p: &PathBuf| {
        maxillo_imaging::surface_io::read_stl(p)
            .with_context(|| format!("cannot read the surface {}", p.display()))
    };
    let (skin, skull) = times.time("read_surfaces", progress, || -> Result<_> {
        Ok((read(skin)?, read(skull)?))
    })?;
    let info = json!({
        "from": "files",
        "skin_triangles": skin.triangles.len(),
        "skull_triangles": skull.triangles.len(),
    });
    Ok((skin, skull, info))
}

/// The similarity carrying the model's landmarks onto the `--landmarks` positions.
fn landmark_alignment(path: &PathBuf, source: &Source) -> Result<maxillo_registration::Similarity> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the landmarks {}", path.display()))?;
    let known: BTreeMap<String, [f64; 3]> = match source {
        Source::Atlas(at) => at
            .landmarks
            .iter()
            .map(|(n, &i)| (n.clone(), at.model.mesh.coords[i]))
            .collect(),
        Source::Deck(_) => bail!(
            "{}: --landmarks needs the built-in atlas (a deck has no named landmarks)",
            path.display()
        ),
    };
    let (mut src, mut dst) = (Vec::new(), Vec::new());
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || (k == 0 && line.starts_with("name")) {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let place = format!("{}:{}", path.display(), k + 1);
        if f.len() != 4 {
            bail!("{place}: expected name,x,y,z");
        }
        let Some(&p) = known.get(f[0]) else {
            let names: Vec<&str> = known.keys().map(String::as_str).collect();
            bail!(
                "{place}: unknown landmark {:?}; the atlas has {}",
                f[0],
                names.join(", ")
            );
        };
        let mut q = [0.0; 3];
        for d in 0..3 {
            q[d] = f[d + 1]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| {
                    format!("{place}: coordinate {:?} is not a finite number", f[d + 1])
                })?;
        }
        src.push(p);
        dst.push(q);
    }
    if src.len() < 3 {
        bail!(
            "{}: at least 3 landmarks are needed for the alignment, found {}",
            path.display(),
            src.len()
        );
    }
    maxillo_registration::umeyama(&src, &dst, None, true).with_context(|| {
        format!(
            "{}: the landmarks are collinear or coincide",
            path.display()
        )
    })
}

/// The model with its orientation axes rounded to 12 decimals, so that an `*ORIENTATION`
/// data line (six numbers) stays within CalculiX's 132 characters; the deck text is the
/// same on every run.
fn short_orientations(model: &Model) -> Model {
    let mut m = model.clone();
    for s in &mut m.sections {
        if let Some(o) = s.orientation.as_mut() {
            o.axes = o.axes.map(|x| (x * 1e12).round() / 1e12);
        }
    }
    m
}

/// Unit fibre directions of a deck: the local 1 axis of each element's orientation.
fn deck_fibres(model: &Model) -> Vec<Option<[f64; 3]>> {
    model
        .sections
        .iter()
        .map(|s| {
            s.orientation.as_ref().map(|o| {
                let r = o.axes.row(0);
                [r[0], r[1], r[2]]
            })
        })
        .collect()
}

/// Corner scaled Jacobian of every hexahedron and wedge (NaN for other shapes).
fn scaled_jacobians(model: &Model) -> Vec<f64> {
    model
        .mesh
        .elements
        .iter()
        .map(|el| match patient::cell_kind(el.kind.shape) {
            Some(k) => {
                let x: Vec<[f64; 3]> = el.nodes.iter().map(|&n| model.mesh.coords[n]).collect();
                scaled_jacobian(k, &x)
            }
            None => f64::NAN,
        })
        .collect()
}

fn min_scaled_jacobian(model: &Model) -> f64 {
    scaled_jacobians(model)
        .into_iter()
        .filter(|v| !v.is_nan())
        .fold(f64::INFINITY, f64::min)
}

/// The hexahedra and wedges of a model as registration cells.
fn cells_of(model: &Model) -> Vec<maxillo_registration::Cell> {
    model
        .mesh
        .elements
        .iter()
        .filter_map(|el| {
            patient::cell_kind(el.kind.shape).map(|kind| maxillo_registration::Cell {
                kind,
                nodes: el.nodes.clone(),
            })
        })
        .collect()
}

/// Elements with a non-positive Jacobian at a corner or an integration point.
fn invalid_elements(model: &Model) -> usize {
    let cells = cells_of(model);
    maxillo_registration::invalid_cells(&model.mesh.coords, &cells, 0.0)
        .0
        .len()
}

/// Per node: skin nodes' distance to the skin surface, SKULL_FIXED nodes' to the skull,
/// else 0; taken from the registration's own distances of its groups (`groups[k]` over
/// `nodes[k]`: the skin, then the union of the bone sets) at the final node positions.
fn node_distances(
    model: &Model,
    groups: &[maxillo_registration::GroupStats],
    nodes: &[Vec<usize>],
) -> Vec<f64> {
    let mut d = vec![0.0; model.mesh.num_nodes()];
    let mut skull = vec![false; d.len()];
    for &n in model.node_sets.get(SKULL_SET).into_iter().flatten() {
        skull[n] = true;
    }
    if let (Some(g), Some(ns)) = (groups.get(1), nodes.get(1)) {
        for (&n, &x) in ns.iter().zip(&g.distances) {
            if skull[n] {
                d[n] = x;
            }
        }
    }
    if let (Some(g), Some(ns)) = (groups.first(), nodes.first()) {
        for (&n, &x) in ns.iter().zip(&g.distances) {
            d[n] = x;
        }
    }
    d
}

/// mean, p95 and max of the distances of a node set.
fn stats(model: &Model, set: &str, d: &[f64]) -> Value {
    let mut v: Vec<f64> = model
        .node_sets
        .get(set)
        .into_iter()
        .flatten()
        .map(|&n| d[n])
        .collect();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return Value::Null;
    }
    let p95 = v[((0.95 * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    json!({
        "nodes": v.len(),
        "mean": v.iter().sum::<f64>() / v.len() as f64,
        "p95": p95,
        "max": v[v.len() - 1],
    })
}

fn write_vtu(path: &std::path::Path, model: &Model, distances: &[f64]) -> Result<()> {
    let sj = scaled_jacobians(model);
    let cells = crate::results::cell_fields(model);
    let mut cell_data: Vec<(&str, Values)> = cells
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    cell_data.push(("scaled_jacobian", Values::Scalars(&sj)));
    let point_data = [("distance_to_target_mm", Values::Scalars(distances))];
    crate::results::write_vtu(path, &model.mesh, &point_data, &cell_data)?;
    Ok(())
}

/// The landmarks of the patient model as `{name, kind, position}` (LPS mm): the generic
/// head's landmarks mapped by the registration, else the atlas's landmark nodes.
fn landmark_list(
    mapped: &BTreeMap<String, [f64; 3]>,
    atlas: Option<&Atlas>,
    model: &Model,
) -> Vec<Value> {
    let kinds: BTreeMap<String, String> = atlas
        .and_then(|at| Head::new(at.params.head).ok())
        .map(|h| {
            h.landmarks()
                .into_iter()
                .map(|l| {
                    (
                        l.name.to_string(),
                        json!(l.kind).as_str().unwrap_or("").to_string(),
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let round = |p: [f64; 3]| p.map(|x| (x * 1e4).round() / 1e4);
    let mut out: Vec<Value> = mapped
        .iter()
        .map(|(n, &p)| json!({ "name": n, "kind": kinds.get(n).cloned().unwrap_or_default(), "position": round(p) }))
        .collect();
    if out.is_empty() {
        if let Some(at) = atlas {
            out = at
                .landmarks
                .iter()
                .map(|(n, &i)| json!({ "name": n, "kind": "soft", "position": round(model.mesh.coords[i]) }))
                .collect();
        }
    }
    out
}

/// The patient model's outer skin over the CT skin, front and profile, coloured by distance.
fn pictures(a: &MatchArgs, model: &Model, ct_skin: &TriMesh, distances: &[f64]) -> Result<()> {
    let skin_nodes: std::collections::HashSet<usize> = model
        .node_sets
        .get(SKIN_SET)
        .into_iter()
        .flatten()
        .copied()
        .collect();
    // The model's boundary faces made only of SKIN nodes, as triangles.
    let cells = cells_of(model);
    let tris: Vec<[usize; 3]> = maxillo_registration::boundary_triangles(&cells)
        .into_iter()
        .filter(|t| t.iter().all(|n| skin_nodes.contains(n)))
        .collect();
    let bbox =
        model
            .mesh
            .coords
            .iter()
            .fold(([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]), |(l, h), p| {
                (
                    [0, 1, 2].map(|k| l[k].min(p[k])),
                    [0, 1, 2].map(|k| h[k].max(p[k])),
                )
            });
    let margin = 15.0;
    let inside =
        |p: [f64; 3]| (0..3).all(|k| p[k] > bbox.0[k] - margin && p[k] < bbox.1[k] + margin);
    // The CT skin around the model, its vertices renumbered after the model's nodes.
    let mut remap = std::collections::HashMap::new();
    let mut ct_vertices = Vec::new();
    let nn = model.mesh.num_nodes() as u32;
    let mut ct_triangles = Vec::new();
    for t in &ct_skin.triangles {
        if t.iter().all(|&i| inside(ct_skin.vertices[i as usize])) {
            ct_triangles.push(t.map(|i| {
                *remap.entry(i).or_insert_with(|| {
                    ct_vertices.push(ct_skin.vertices[i as usize]);
                    nn + ct_vertices.len() as u32 - 1
                })
            }));
        }
    }
    let model_triangles: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|n| n as u32)).collect();
    let hi = distances.iter().copied().fold(0.0, f64::max);
    let mut scalars = distances.to_vec();
    scalars.extend(std::iter::repeat_n(f64::NAN, ct_vertices.len()));
    let triangles: Vec<[u32; 3]> = model_triangles
        .iter()
        .chain(&ct_triangles)
        .copied()
        .collect();
    for (view, name) in [
        (View::Front, "patient_front.png"),
        (View::Profile, "patient_profile.png"),
    ] {
        let caption = Caption {
            title: "Patient model over the CT skin: distance of the skin nodes to the CT skin".into(),
            view: crate::face::view_name(view),
            colours: Some((0.0, hi, "distance (mm)".into())),
            legend: Vec::new(),
            note: Some(
                "grey: the CT skin; coloured: the matched model's skin (drawn 2 mm toward the viewer)"
                    .into(),
            ),
        };
        // The model's nodes moved 2 mm toward the camera so they are not hidden where they
        // lie on the CT skin.
        let toward = match view {
            View::Front => [0.0, -2.0, 0.0],
            _ => [-2.0, 0.0, 0.0],
        };
        let mut vertices: Vec<[f64; 3]> = model
            .mesh
            .coords
            .iter()
            .map(|p| [0, 1, 2].map(|k| p[k] + toward[k]))
            .collect();
        vertices.extend_from_slice(&ct_vertices);
        let img = render::render_captioned(
            &vertices,
            &triangles,
            Some(&scalars),
            &[],
            view,
            (900, 900),
            &caption,
        );
        render::save_png(&img, &a.out.join(name))?;
    }
    Ok(())
}
