//! The files of `face osteotomy` besides its summary: the predicted field, the deck, the
//! skin surfaces, pictures and the landmark table.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use maxillo_face::atlas::Atlas;
use maxillo_face::osteotomy::{Prediction, Segment, SurgeryModel};
use maxillo_fem::solve::linear::{nodal_strain_stress, von_mises};
use maxillo_geometry::TriMesh;
use maxillo_io::vtu::Values;

use crate::face::{profile_of_moving_side, view_name};
use crate::render::{self, Caption, View};
use crate::{output, plot, results};

/// What [`write_files`] wrote.
pub(super) struct Written {
    /// The files written (with `summary.json`, written next).
    pub outputs: Vec<String>,
    pub max_displacement_mm: f64,
    /// The view of the profile pictures (the side that moves most).
    pub profile_view: String,
    pub time_s: f64,
}

/// Writes every file but `summary.json`: the predicted field (`predicted.vtu`), the deck
/// solved, the skin before and after (STL, pictures), the profile overlay and
/// `landmarks.csv`.
pub(super) fn write_files(
    out: &Path,
    atlas: &Atlas,
    surgery: &SurgeryModel,
    p: &Prediction,
) -> Result<Written> {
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
    Ok(Written {
        outputs,
        max_displacement_mm: umax,
        profile_view: view_name(side),
        time_s: t.elapsed().as_secs_f64(),
    })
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

/// The plan in words, for titles and the deck's heading.
pub(super) fn plan_title(p: &Prediction) -> String {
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
