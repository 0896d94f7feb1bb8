//! `maxillo face osteotomy`: the face after an orthognathic osteotomy (the paper's Figure 6).
//!
//! ```text
//! maxillo face osteotomy [--model patient.inp] (--plan plan.toml | --advance-mandible 5 |
//!         --advance-maxilla MM | --setback-mandible MM) [--nonlinear] --out DIR
//! ```
//!
//! The plan ([`maxillo_face::osteotomy::plan`]) moves the mandible's tooth-bearing segment
//! (sagittal split), the maxilla (Le Fort I) or the chin (genioplasty) rigidly; the rest of
//! the bone stays fixed and the soft tissue follows (linear, or `--nonlinear` large
//! deformation). Without `--model` the generic atlas is operated on; a `face match` deck
//! brings its `landmarks.json` from the same folder. Writes `predicted.vtu`, `osteotomy.inp`
//! (the deck solved, with `SEG_*` node sets), `skin_before.stl`, `skin_after.stl`,
//! `landmarks.csv`, pictures (before and after, front and profile, the profile overlay)
//! and `summary.json` (ratios and their clinical check). Units: mm, N, MPa; LPS.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context, Result};
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::osteotomy::mucosa::MovingJaws;
use maxillo_face::osteotomy::predict::SolveRecord;
use maxillo_face::osteotomy::{
    Deformation, Kinematics, Move, Plan, Prediction, Segment, SurgeryModel,
};
use maxillo_fem::solve::linear::{nodal_strain_stress, von_mises};
use maxillo_geometry::TriMesh;
use maxillo_io::vtu::Values;
use serde_json::{json, Value};

use crate::face::{profile_of_moving_side, view_name};
use crate::render::{self, Caption, View};
use crate::{output, plot, results};

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// A patient model from `maxillo face match` (patient.inp; its landmarks.json beside
    /// it is used when present). Without it: the generic atlas.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// The osteotomy plan (TOML, `[[move]]` tables).
    #[arg(long, conflicts_with_all = ["advance_mandible", "advance_maxilla", "setback_mandible"])]
    pub plan: Option<PathBuf>,
    /// Advance the mandible's tooth-bearing segment by MM (sagittal split).
    #[arg(long, value_name = "MM", conflicts_with = "setback_mandible")]
    pub advance_mandible: Option<f64>,
    /// Advance the maxilla by MM (Le Fort I).
    #[arg(long, value_name = "MM")]
    pub advance_maxilla: Option<f64>,
    /// Set the mandible back by MM.
    #[arg(long, value_name = "MM")]
    pub setback_mandible: Option<f64>,
    /// Large deformation: neo-Hookean skin and the muscle law, Newton over increments.
    #[arg(long)]
    pub nonlinear: bool,
    /// The lips' and cheeks' inner surfaces over the teeth slide without friction on the
    /// moving bone and teeth (contact) instead of being free (the generic atlas only).
    #[arg(long, conflicts_with_all = ["nonlinear", "response", "model"])]
    pub sliding: bool,
    /// Predict from the unit responses `maxillo face planner` wrote in this folder (linear,
    /// small rotations linearised) instead of solving.
    #[arg(long, value_name = "DIR", conflicts_with = "nonlinear")]
    pub response: Option<PathBuf>,
    /// Equal increments of the bone motion for --nonlinear, 1 ..= 1000.
    #[arg(long, default_value_t = 10, requires = "nonlinear")]
    pub increments: usize,
}

/// The checked inputs.
struct Config {
    plan: Plan,
    /// The plan's file, or the shortcut flags, for messages.
    plan_source: String,
    model: Option<PathBuf>,
    deformation: Deformation,
}

fn shortcut(flag: &str, v: f64) -> Result<f64> {
    let max = maxillo_face::osteotomy::plan::MAX_TRANSLATION;
    if !(v.is_finite() && (0.0..=max).contains(&v)) {
        bail!("--{flag} {v}: expected a distance in mm, 0 ..= {max}");
    }
    Ok(v)
}

fn config(a: &Args) -> Result<Config> {
    if !(1..=1000).contains(&a.increments) {
        bail!("--increments {}: expected 1 ..= 1000", a.increments);
    }
    let deformation = if a.nonlinear {
        Deformation::Nonlinear {
            increments: a.increments,
        }
    } else {
        Deformation::Linear
    };
    let (plan, plan_source) = if let Some(path) = &a.plan {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the plan {}", path.display()))?;
        let name = path.display().to_string();
        (Plan::parse(&text, &name)?, name)
    } else {
        let mut moves = Vec::new();
        let mut mandible = None;
        if let Some(v) = a.advance_mandible {
            mandible = Some(shortcut("advance-mandible", v)?);
        }
        if let Some(v) = a.setback_mandible {
            mandible = Some(-shortcut("setback-mandible", v)?);
        }
        if let Some(v) = mandible {
            moves.push(Move {
                advance: v,
                ..Move::new(Segment::Mandible)
            });
        }
        if let Some(v) = a.advance_maxilla {
            moves.push(Move {
                advance: shortcut("advance-maxilla", v)?,
                ..Move::new(Segment::Maxilla)
            });
        }
        if moves.is_empty() {
            bail!("no surgery given: expected --plan FILE, --advance-mandible MM, --advance-maxilla MM or --setback-mandible MM");
        }
        (Plan { moves }, "the command line".to_string())
    };
    if let Some(m) = &a.model {
        if !m.is_file() {
            bail!(
                "--model {}: no such file (expected a patient.inp from `maxillo face match`)",
                m.display()
            );
        }
    }
    Ok(Config {
        plan,
        plan_source,
        model: a.model.clone(),
        deformation,
    })
}

/// The soft landmarks `face match` carried to the patient (`landmarks.json` beside the
/// deck), by name.
fn carried_landmarks(deck: &Path) -> Result<Option<BTreeMap<String, [f64; 3]>>> {
    let path = deck.with_file_name("landmarks.json");
    if !path.is_file() {
        return Ok(None);
    }
    let bad = || {
        format!(
            "{}: expected a list of {{name, kind, position: [x, y, z]}}",
            path.display()
        )
    };
    let text = std::fs::read_to_string(&path).with_context(bad)?;
    let v: Value = serde_json::from_str(&text).with_context(bad)?;
    let list = v.get("landmarks").cloned().unwrap_or(v);
    let mut out = BTreeMap::new();
    for l in list.as_array().with_context(bad)? {
        let name = l["name"].as_str().with_context(bad)?;
        let p = l["position"].as_array().with_context(bad)?;
        let q: Vec<f64> = p.iter().filter_map(Value::as_f64).collect();
        if q.len() != 3 || q.iter().any(|x| !x.is_finite()) {
            bail!(
                "{}: landmark {name}: the position is not three finite numbers",
                path.display()
            );
        }
        if l["kind"]
            .as_str()
            .is_some_and(|k| k.eq_ignore_ascii_case("soft"))
        {
            out.insert(name.to_string(), [q[0], q[1], q[2]]);
        }
    }
    Ok(Some(out))
}

/// The model operated on: the generic atlas, or a `face match` deck with the atlas it
/// was matched from; its name; whether soft landmarks came from `landmarks.json`.
pub(crate) fn load_model(path: Option<&Path>) -> Result<(Atlas, SurgeryModel, String, bool)> {
    let atlas = Atlas::generate(&AtlasParams::default())?;
    match path {
        None => {
            let s = SurgeryModel::of_atlas(&atlas)?;
            Ok((atlas, s, "the generic atlas".to_string(), false))
        }
        Some(path) => {
            let deck = maxillo_io::deck::read(path)?;
            let carried = carried_landmarks(path)?;
            let s = SurgeryModel::of_patient(&atlas, deck.model, carried.as_ref())
                .with_context(|| format!("{}", path.display()))?;
            Ok((atlas, s, path.display().to_string(), carried.is_some()))
        }
    }
}

/// `face osteotomy`: predicts and writes; returns the summary.
pub fn run(a: &Args) -> Result<Value> {
    let cfg = config(a)?;
    let t = Instant::now();
    let (atlas, mut surgery, model_name, carried) = load_model(cfg.model.as_deref())?;
    surgery.sliding = a.sliding;
    let motions = surgery.motions(&cfg.plan, &cfg.plan_source)?;
    let t_model = t.elapsed().as_secs_f64();
    let p = match &a.response {
        None => surgery.predict(&motions, Kinematics::Exact, cfg.deformation)?,
        Some(dir) => {
            let planner = crate::planner::load(dir, &surgery)?;
            let t = Instant::now();
            let u = planner.predict(&motions);
            let time_s = t.elapsed().as_secs_f64();
            let (landmarks, ratios) = surgery.assess(&motions, Kinematics::Linearised, &u);
            let max_penetration_mm = surgery.head.as_ref().map(|head| {
                let jaws = MovingJaws {
                    head,
                    surgery: &surgery,
                    motions: &motions,
                    occlusal_z: surgery.occlusal_z(),
                };
                surgery.penetration(&jaws, &u)
            });
            Prediction {
                motions: motions.clone(),
                u,
                landmarks,
                ratios,
                solve: SolveRecord {
                    deformation: Deformation::Linear,
                    sliding: false,
                    contact_iterations: 0,
                    max_penetration_mm,
                    equations: planner.equations,
                    prescribed_nodes: surgery.segments.bone.len(),
                    increments: 0,
                    time_s,
                },
                step: surgery.step("OSTEOTOMY", &motions, Kinematics::Linearised),
            }
        }
    };
    output::check_finite("the predicted displacements", &p.u)?;
    let mut summary = write(&a.out, &atlas, &surgery, &p)?;
    summary["model"] = json!(model_name);
    summary["soft_landmarks_from"] = json!(if carried {
        "landmarks.json beside the model (nearest skin node)"
    } else {
        "the atlas's landmark nodes"
    });
    summary["plan"] = json!(cfg.plan_source);
    summary["prediction"] = json!(match &a.response {
        None => "full solve".to_string(),
        Some(d) => format!(
            "combination of the unit responses in {} (small rotations linearised)",
            d.display()
        ),
    });
    summary["time_s"]["model"] = json!(t_model);
    if cfg.model.is_some() && a.nonlinear {
        let w = "the patient's large-deformation model uses the atlas's generic fibre directions for the muscle law";
        eprintln!("warning: face osteotomy: {w}");
        if let Some(list) = summary["warnings"].as_array_mut() {
            list.push(json!(w));
        }
    }
    output::write_json(&a.out.join("summary.json"), &summary)?;
    Ok(summary)
}

/// The skin's element faces, their vertices (displaced by `u` when given), triangles,
/// edges and per-vertex scalars.
struct Skin {
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    edges: Vec<[u32; 2]>,
    nodes: Vec<usize>,
}

fn skin(coords: &[[f64; 3]], faces: &[Vec<usize>], u: Option<&[f64]>) -> Skin {
    let mut index = BTreeMap::new();
    let mut s = Skin {
        vertices: vec![],
        triangles: vec![],
        edges: vec![],
        nodes: vec![],
    };
    let mut edges = std::collections::BTreeSet::new();
    for f in faces {
        let ids: Vec<u32> = f
            .iter()
            .map(|&a| {
                *index.entry(a).or_insert_with(|| {
                    let d = u.map_or([0.0; 3], |u| [u[3 * a], u[3 * a + 1], u[3 * a + 2]]);
                    s.vertices.push([0, 1, 2].map(|k| coords[a][k] + d[k]));
                    s.nodes.push(a);
                    (s.vertices.len() - 1) as u32
                })
            })
            .collect();
        for k in 1..ids.len().saturating_sub(1) {
            s.triangles.push([ids[0], ids[k], ids[k + 1]]);
        }
        for k in 0..ids.len() {
            let (x, y) = (ids[k], ids[(k + 1) % ids.len()]);
            edges.insert([x.min(y), x.max(y)]);
        }
    }
    s.edges = edges.into_iter().collect();
    s
}

fn picture(
    out: &Path,
    name: &str,
    s: &Skin,
    colours: Option<&[f64]>,
    view: View,
    title: &str,
    note: Option<String>,
) -> Result<String> {
    let caption = Caption {
        title: title.to_string(),
        view: view_name(view),
        colours: colours.map(|c| {
            (
                0.0,
                c.iter().copied().fold(0.0, f64::max),
                "|u| (mm)".to_string(),
            )
        }),
        note,
        legend: Vec::new(),
    };
    let img = render::render_captioned(
        &s.vertices,
        &s.triangles,
        colours,
        &s.edges,
        view,
        (900, 900),
        &caption,
    );
    render::save_png(&img, &out.join(name))?;
    Ok(name.to_string())
}

fn write_stl(path: &Path, s: &Skin) -> Result<()> {
    let mesh = TriMesh {
        vertices: s.vertices.clone(),
        triangles: s.triangles.clone(),
    };
    output::write_atomic(path, |w| {
        Ok(maxillo_imaging::surface_io::write_stl(w, &mesh)?)
    })
}

fn plan_title(p: &Prediction) -> String {
    let parts: Vec<String> = p
        .motions
        .iter()
        .map(|m| {
            let t = m.translation;
            let r = m.rotation.map(f64::to_degrees);
            let mut s = format!(
                "{} advance {:.1} up {:.1} left {:.1} mm",
                m.segment, -t[1], t[2], t[0]
            );
            if r.iter().any(|x| x.abs() > 1e-9) {
                s += &format!(", pitch {:.1} roll {:.1} yaw {:.1} deg", -r[0], -r[1], r[2]);
            }
            s
        })
        .collect();
    parts.join("; ")
}

fn write(out: &Path, atlas: &Atlas, surgery: &SurgeryModel, p: &Prediction) -> Result<Value> {
    let t = Instant::now();
    output::ensure_dir(out)?;
    let model = &surgery.model;
    let coords = &model.mesh.coords;
    let u3 = results::nodal_vectors(&p.u, 3);
    let mag: Vec<f64> = u3
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .collect();
    let (_, stress) = nodal_strain_stress(model, &p.u)?;
    let vm: Vec<f64> = stress.iter().map(von_mises).collect();
    let mut seg_id = vec![0i64; coords.len()];
    for (k, seg) in [Segment::Mandible, Segment::Maxilla, Segment::Chin]
        .iter()
        .enumerate()
    {
        for &a in &surgery.segments.nodes[seg] {
            seg_id[a] = k as i64 + 1;
        }
    }
    results::write_vtu(
        &out.join("predicted.vtu"),
        &model.mesh,
        &[
            ("displacement_mm", Values::Vectors(&u3)),
            ("von_mises_mpa", Values::Scalars(&vm)),
            ("segment", Values::Integers(&seg_id)),
        ],
        &[],
    )?;
    let mut deck = model.clone();
    deck.steps = vec![p.step.clone()];
    deck.heading = format!("maxillo osteotomy: {} (units mm, N, MPa)", plan_title(p));
    let text = maxillo_io::deck::write::to_string(&deck, &Default::default())?;
    output::write_bytes(&out.join("osteotomy.inp"), text.as_bytes())?;

    let faces = atlas.layer_outer_faces(2 * atlas.params.layers - 1);
    let before = skin(coords, &faces, None);
    let after = skin(coords, &faces, Some(&p.u));
    write_stl(&out.join("skin_before.stl"), &before)?;
    write_stl(&out.join("skin_after.stl"), &after)?;
    let colours: Vec<f64> = after.nodes.iter().map(|&a| mag[a]).collect();
    let side = profile_of_moving_side(coords, &mag);
    let title = plan_title(p);
    let umax = mag.iter().copied().fold(0.0, f64::max);
    let note = Some(format!(
        "skin at true scale; colour: displacement magnitude (largest {umax:.2} mm)"
    ));
    let mut pictures = Vec::new();
    for (view, tag) in [(View::Front, "front"), (side, "profile")] {
        pictures.push(picture(
            out,
            &format!("before_{tag}.png"),
            &before,
            None,
            view,
            &format!("Before: {title}"),
            None,
        )?);
        pictures.push(picture(
            out,
            &format!("after_{tag}.png"),
            &after,
            Some(&colours),
            view,
            &format!("After: {title}"),
            note.clone(),
        )?);
    }
    pictures.push(profile_overlay(out, atlas, surgery, p, &title)?);

    let mut csv = String::from("name,kind,x,y,z,dx,dy,dz,d\n");
    for l in &p.landmarks {
        let (x, d) = (l.position, l.displacement);
        csv += &format!(
            "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}\n",
            l.name,
            l.kind,
            x[0],
            x[1],
            x[2],
            d[0],
            d[1],
            d[2],
            l.magnitude()
        );
    }
    output::write_bytes(&out.join("landmarks.csv"), csv.as_bytes())?;

    let ratios: serde_json::Map<String, Value> = p
        .ratios
        .iter()
        .filter_map(|r| r.value.map(|v| (r.name.to_string(), json!(v))))
        .collect();
    let check: Vec<Value> = p
        .ratios
        .iter()
        .map(|r| json!({"ratio": r.name, "value": r.value, "range": [r.range.0, r.range.1], "source": r.source, "inside": r.inside,
                        "soft_advance_mm": r.soft_advance, "hard_advance_mm": r.hard_advance}))
        .collect();
    let mut warnings: Vec<String> = p
        .ratios
        .iter()
        .filter(|r| r.inside == Some(false))
        .map(|r| {
            format!(
                "{} = {:.2} lies outside the published range {} - {}",
                r.name,
                r.value.unwrap_or(f64::NAN),
                r.range.0,
                r.range.1
            )
        })
        .collect();
    if p.solve.deformation == Deformation::Linear
        && p.motions
            .iter()
            .any(|m| m.translation.iter().any(|x| x.abs() > 8.0))
    {
        warnings.push("a move over 8 mm: large deformation (--nonlinear) differs visibly from the linear answer".into());
    }
    if let Some(d) = p.solve.max_penetration_mm.filter(|&d| d > 0.1) {
        warnings.push(format!("soft tissue penetrates the moved bone or teeth by {d:.2} mm: --sliding keeps the mucosa on their surface"));
    }
    for w in &warnings {
        eprintln!("warning: face osteotomy: {w}");
    }
    let outputs: Vec<String> = [
        "predicted.vtu",
        "osteotomy.inp",
        "skin_before.stl",
        "skin_after.stl",
        "landmarks.csv",
        "summary.json",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(pictures)
    .collect();
    Ok(json!({
        "units": "mm, N, MPa; DICOM LPS coordinates (x left, y posterior, z superior); ratios: soft over hard antero-posterior motion",
        "analysis": match p.solve.deformation {
            Deformation::Linear => "linear static, small deformation".to_string(),
            Deformation::Nonlinear { increments } => format!("nonlinear static (NLGEOM, total Lagrangian), neo-Hookean skin and hyperelastic muscles, {increments} increments"),
        },
        "boundary": format!("moved segments: rigid motion prescribed on their bone-attached nodes; the rest of the bone fixed; a 10 mm layer of tissue with a fixed top caps the model's upper cut edge (the nose and cheeks it omits); lips and cheeks over the teeth {}", if p.solve.sliding { "slide without friction on the moving bone and teeth (contact)" } else { "are free (no contact)" }),
        "motions": p.motions.iter().map(|m| json!({"segment": m.segment, "translation_mm": m.translation, "rotation_deg": m.rotation.map(f64::to_degrees), "pivot_mm": m.pivot})).collect::<Vec<_>>(),
        "segments": surgery.segments.nodes.iter().map(|(s, v)| (s.set_name(), json!(v.len()))).collect::<serde_json::Map<_, _>>(),
        "cuts_mm": surgery.segments.cuts,
        "ratios": ratios,
        "clinical_check": check,
        "landmarks": p.landmarks.iter().map(|l| json!({"name": l.name, "kind": l.kind, "position": l.position, "displacement": l.displacement, "magnitude": l.magnitude()})).collect::<Vec<_>>(),
        "max_displacement_mm": umax,
        "profile_view": crate::face::view_name(side),
        "nodes": coords.len(),
        "elements": model.mesh.elements.len(),
        "solver": p.solve,
        "warnings": warnings,
        "outputs": outputs,
        "time_s": {"solve": p.solve.time_s, "write": t.elapsed().as_secs_f64()},
    }))
}

/// The mid-sagittal skin profile before and after, seen from the side (anterior to the
/// right).
fn profile_overlay(
    out: &Path,
    atlas: &Atlas,
    surgery: &SurgeryModel,
    p: &Prediction,
    title: &str,
) -> Result<String> {
    let coords = &surgery.model.mesh.coords;
    let mut mid: Vec<usize> = atlas.model.node_sets["SKIN"]
        .iter()
        .copied()
        .filter(|&a| atlas.mirror_nodes[a] == a)
        .collect();
    mid.sort_by(|&a, &b| coords[b][2].total_cmp(&coords[a][2]));
    let line = |u: bool| -> Vec<(f64, f64)> {
        mid.iter()
            .map(|&a| {
                let d = if u {
                    [p.u[3 * a + 1], p.u[3 * a + 2]]
                } else {
                    [0.0, 0.0]
                };
                (-(coords[a][1] + d[0]), coords[a][2] + d[1])
            })
            .collect()
    };
    let name = "profile_overlay.png";
    plot::lines_to_scale(
        &out.join(name),
        &format!("Skin profile seen from the patient's right (to scale): {title}"),
        "anterior (mm, -y)",
        "superior (mm, z)",
        &[
            plot::Curve {
                label: "before".into(),
                points: line(false),
            },
            plot::Curve {
                label: "after".into(),
                points: line(true),
            },
        ],
    )?;
    Ok(name.to_string())
}
