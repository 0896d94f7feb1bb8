//! What `face match` reads: the model to match, the patient's surfaces, the landmarks.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::patient::{SKIN_SET, SKULL_SET};
use maxillo_geometry::TriMesh;
use maxillo_imaging::extract::SurfaceInfo;
use serde::Serialize;

use super::{MatchArgs, Source};
use crate::ct::{self, SurfacesArgs};
use crate::progress::{Progress, Timings};

/// Where the patient's surfaces came from.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "from", rename_all = "lowercase")]
pub enum SurfaceSource {
    /// Extracted from the CT.
    Ct {
        skin: Box<SurfaceInfo>,
        skull: Box<SurfaceInfo>,
    },
    /// Read from `--skin` and `--skull`.
    Files {
        skin_triangles: usize,
        skull_triangles: usize,
    },
}

/// The most element layers per tissue `face match --layers` takes (and `face osteotomy`
/// looks for in a deck).
pub const MAX_LAYERS: usize = 8;

/// The built-in atlas, or the deck `--atlas` (checked for its node sets and element shapes).
pub(super) fn load_model(a: &MatchArgs) -> Result<Source> {
    let Some(path) = &a.atlas else {
        if !(1..=MAX_LAYERS).contains(&a.layers) {
            bail!("--layers {}: expected 1 ..= {MAX_LAYERS}", a.layers);
        }
        let params = AtlasParams {
            layers: a.layers,
            ..AtlasParams::default()
        };
        return Ok(Source::Atlas(Box::new(Atlas::generate(&params)?)));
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
pub(super) fn target_surfaces(
    a: &MatchArgs,
    times: &mut Timings,
    progress: &Progress,
) -> Result<(TriMesh, TriMesh, SurfaceSource)> {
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
        let info = SurfaceSource::Ct {
            skin: Box::new(skin.info),
            skull: Box::new(skull.info),
        };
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
    let info = SurfaceSource::Files {
        skin_triangles: skin.triangles.len(),
        skull_triangles: skull.triangles.len(),
    };
    Ok((skin, skull, info))
}

/// The similarity carrying the model's landmarks onto the `--landmarks` positions.
pub(super) fn landmark_alignment(
    path: &PathBuf,
    source: &Source,
) -> Result<maxillo_registration::Similarity> {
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
