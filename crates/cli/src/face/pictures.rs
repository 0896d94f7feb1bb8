//! The face commands' pictures: element-face surfaces, captions (title, view, colour bar,
//! legend) and the atlas renders.

use std::path::Path;

use anyhow::Result;
use maxillo_face::atlas::Atlas;

use crate::render::{self, Caption, View};

/// Surface for the renderer: vertices, triangles, the element edges, optional per-vertex
/// scalars.
pub(super) struct Surface {
    pub(super) vertices: Vec<[f64; 3]>,
    pub(super) triangles: Vec<[u32; 3]>,
    pub(super) edges: Vec<[u32; 2]>,
    pub(super) scalars: Option<Vec<f64>>,
}

/// The surface of element faces `faces` (node polygons), displaced by `u` when given.
pub(super) fn surface(
    coords: &[[f64; 3]],
    faces: &[Vec<usize>],
    u: Option<&[f64]>,
    scalar: Option<&dyn Fn(usize) -> f64>,
) -> Surface {
    let mut index = std::collections::HashMap::new();
    let mut vertices = Vec::new();
    let mut nodes = Vec::new();
    let mut triangles = Vec::new();
    let mut edges = std::collections::BTreeSet::new();
    for f in faces {
        let mut out = Vec::with_capacity(f.len());
        for &a in f {
            out.push(*index.entry(a).or_insert_with(|| {
                let mut p = coords[a];
                if let Some(u) = u {
                    for d in 0..3 {
                        p[d] += u[3 * a + d];
                    }
                }
                vertices.push(p);
                nodes.push(a);
                (vertices.len() - 1) as u32
            }));
        }
        for k in 1..out.len().saturating_sub(1) {
            triangles.push([out[0], out[k], out[k + 1]]);
        }
        for k in 0..out.len() {
            let (a, b) = (out[k], out[(k + 1) % out.len()]);
            edges.insert([a.min(b), a.max(b)]);
        }
    }
    Surface {
        scalars: scalar.map(|f| nodes.iter().map(|&a| f(a)).collect()),
        vertices,
        triangles,
        edges: edges.into_iter().collect(),
    }
}

pub(super) fn save(
    dir: &Path,
    name: &str,
    s: &Surface,
    view: View,
    caption: Caption,
) -> Result<String> {
    let img = render::render_captioned(
        &s.vertices,
        &s.triangles,
        s.scalars.as_deref(),
        &s.edges,
        view,
        (900, 900),
        &caption,
    );
    render::save_png(&img, &dir.join(name))?;
    Ok(name.to_string())
}

/// A caption with the title, the view's name and, for coloured surfaces, the colour bar.
pub(super) fn caption(
    title: &str,
    view: View,
    colours: Option<(&[f64], &str)>,
    note: Option<String>,
) -> Caption {
    Caption {
        title: title.to_string(),
        view: view_name(view),
        colours: colours.map(|(v, label)| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi, label.to_string())
        }),
        note,
        legend: Vec::new(),
    }
}

/// The name of a view in a caption.
pub(crate) fn view_name(view: View) -> String {
    match view {
        View::Front => "front".into(),
        View::Profile => "profile, from the patient's right".into(),
        View::Custom { forward, .. } if forward[0] < -0.9 => {
            "profile, from the patient's left".into()
        }
        View::Custom { forward, .. } => format!(
            "looking along ({:.2}, {:.2}, {:.2}) LPS",
            forward[0], forward[1], forward[2]
        ),
    }
}

/// The profile view from the side of the face that moves most (`mag` per node, x > 0 the
/// patient's left).
pub(crate) fn profile_of_moving_side(coords: &[[f64; 3]], mag: &[f64]) -> View {
    let (mut left, mut right) = (0.0, 0.0);
    for (p, m) in coords.iter().zip(mag) {
        if p[0] > 0.0 {
            left += m;
        } else {
            right += m;
        }
    }
    if left > right {
        View::Custom {
            forward: [-1.0, 0.0, 0.0],
            up: [0.0, 0.0, 1.0],
        }
    } else {
        View::Profile
    }
}

pub(super) fn atlas_pictures(dir: &Path, atlas: &Atlas) -> Result<Vec<String>> {
    let coords = &atlas.model.mesh.coords;
    let l = atlas.params.layers;
    let skin = surface(coords, &atlas.layer_outer_faces(2 * l - 1), None, None);
    let mt = atlas.muscle_triangles();
    // One colour per muscle kind (left and right alike), passive tissue grey, with a legend.
    let palette: [[f64; 3]; 6] = [
        [0.85, 0.33, 0.10],
        [0.93, 0.69, 0.13],
        [0.47, 0.67, 0.19],
        [0.30, 0.75, 0.93],
        [0.49, 0.18, 0.56],
        [0.64, 0.08, 0.18],
    ];
    let mut colour = vec![[0.85, 0.85, 0.82]; coords.len()];
    let mut kinds = std::collections::BTreeMap::new();
    for (t, mi) in &mt {
        let kind = atlas.muscles[*mi].kind;
        let c = palette[kind as usize % palette.len()];
        kinds.insert(kind as usize, (format!("{kind:?}"), c));
        for &a in t {
            colour[a] = c;
        }
    }
    let muscles = surface(coords, &atlas.layer_outer_faces(l - 1), None, None);
    let vertex_colours: Vec<[f64; 3]> = muscles_nodes(&atlas.layer_outer_faces(l - 1))
        .iter()
        .map(|&a| colour[a])
        .collect();
    let legend: Vec<(String, [f64; 3])> =
        std::iter::once(("passive tissue".to_string(), [0.85, 0.85, 0.82]))
            .chain(kinds.into_values())
            .collect();
    let mut pictures = vec![
        save(
            dir,
            "atlas_front.png",
            &skin,
            View::Front,
            caption(
                "Generic face atlas: skin (dermis) and element edges",
                View::Front,
                None,
                None,
            ),
        )?,
        save(
            dir,
            "atlas_profile.png",
            &skin,
            View::Profile,
            caption(
                "Generic face atlas: skin (dermis) and element edges",
                View::Profile,
                None,
                None,
            ),
        )?,
    ];
    for (view, name) in [
        (View::Front, "muscles_front.png"),
        (View::Profile, "muscles_profile.png"),
    ] {
        let mut c = caption(
            "Face atlas: the six muscles under the skin (left and right)",
            view,
            None,
            None,
        );
        c.legend = legend.clone();
        let img = render::render_rgb(
            &muscles.vertices,
            &muscles.triangles,
            &vertex_colours,
            &muscles.edges,
            view,
            (700, 790),
        );
        let framed = render::frame_captioned(&img, &muscles.vertices, view, (900, 900), &c);
        render::save_png(&framed, &dir.join(name))?;
        pictures.push(name.to_string());
    }
    Ok(pictures)
}

/// The nodes of element faces in the order [`surface`] numbers its vertices.
pub(super) fn muscles_nodes(faces: &[Vec<usize>]) -> Vec<usize> {
    let mut seen = std::collections::HashSet::new();
    faces
        .iter()
        .flatten()
        .copied()
        .filter(|a| seen.insert(*a))
        .collect()
}
