//! `maxillo face atlas`: the generic face model, its deck, VTU and pictures.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::quality::{self, Quality};
use maxillo_io::deck::write::WriteOptions;
use maxillo_io::vtu::Values;
use serde::Serialize;

use super::pictures::atlas_pictures;
use super::{hybrid_to_full, Resolution};
use crate::output;
use crate::results;

#[derive(clap::Args, Debug, Clone)]
#[command(allow_negative_numbers = true)]
pub struct AtlasArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub resolution: Resolution,
    /// Write atlas.inp with element types CalculiX accepts (C3D8, C3D6).
    #[arg(long)]
    pub calculix: bool,
}

/// What `face atlas` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct AtlasSummary {
    pub units: &'static str,
    pub params: AtlasParams,
    pub elements: usize,
    pub nodes: usize,
    pub dofs: usize,
    pub deck_element_types: &'static str,
    pub quality: Quality,
    pub landmarks: BTreeMap<String, AtlasLandmark>,
    pub muscles: Vec<MuscleEntry>,
    pub load_step: Option<String>,
    pub outputs: Vec<String>,
    pub time_s: AtlasTimes,
}

/// A landmark node of the atlas: its label and position, mm.
#[derive(Debug, Clone, Serialize)]
pub struct AtlasLandmark {
    pub node: u64,
    pub position: [f64; 3],
}

/// A muscle of the atlas: its elements and bone insertions.
#[derive(Debug, Clone, Serialize)]
pub struct MuscleEntry {
    pub name: String,
    pub elements: usize,
    pub insertions: Vec<[f64; 3]>,
}

/// Time to build and to write the atlas, s.
#[derive(Debug, Clone, Serialize)]
pub struct AtlasTimes {
    pub generate: f64,
    pub write: f64,
}

/// `face atlas`: builds and writes the atlas; returns the summary.
pub fn atlas(args: &AtlasArgs) -> Result<AtlasSummary> {
    let params = args.resolution.params()?;
    let t = Instant::now();
    let atlas = Atlas::generate(&params)?;
    let t_generate = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let options = if args.calculix {
        hybrid_to_full()
    } else {
        WriteOptions::default()
    };
    let deck = maxillo_io::deck::write::to_string(&atlas.model, &options)?;
    output::ensure_dir(&args.out)?;
    output::write_bytes(&args.out.join("atlas.inp"), deck.as_bytes())?;
    write_atlas_vtu(&args.out.join("atlas.vtu"), &atlas)?;
    let pictures = atlas_pictures(&args.out, &atlas)?;
    let t_write = t.elapsed().as_secs_f64();
    let q = quality::quality(&atlas.model);
    let summary = AtlasSummary {
        units: "mm, N, MPa; DICOM LPS coordinates",
        params,
        elements: atlas.model.mesh.elements.len(),
        nodes: atlas.model.mesh.num_nodes(),
        dofs: 3 * atlas.model.mesh.num_nodes(),
        deck_element_types: if args.calculix {
            "C3D8, C3D6 (for CalculiX)"
        } else {
            "C3D8H, C3D6H"
        },
        quality: q,
        landmarks: landmark_positions(&atlas),
        muscles: atlas
            .muscles
            .iter()
            .map(|m| MuscleEntry {
                name: m.name.clone(),
                elements: m.elements.len(),
                insertions: m.insertions.clone(),
            })
            .collect(),
        load_step: atlas.model.steps.first().map(|s| s.name.clone()),
        outputs: [
            vec!["atlas.inp".to_string(), "atlas.vtu".to_string()],
            pictures,
        ]
        .concat(),
        time_s: AtlasTimes {
            generate: t_generate,
            write: t_write,
        },
    };
    output::write_json(&args.out.join("summary.json"), &summary)?;
    Ok(summary)
}

fn landmark_positions(atlas: &Atlas) -> BTreeMap<String, AtlasLandmark> {
    atlas
        .landmarks
        .iter()
        .map(|(name, &n)| {
            let mark = AtlasLandmark {
                node: atlas.model.mesh.node_labels[n],
                position: atlas.model.mesh.coords[n],
            };
            (name.clone(), mark)
        })
        .collect()
}

fn write_atlas_vtu(path: &Path, atlas: &Atlas) -> Result<()> {
    let model = &atlas.model;
    let fibres: Vec<[f64; 3]> = atlas.fibres.iter().map(|f| f.unwrap_or([0.0; 3])).collect();
    let layer: Vec<i64> = atlas.element_layer.iter().map(|&l| l as i64).collect();
    let mut muscle = vec![-1i64; model.mesh.elements.len()];
    for (mi, m) in atlas.muscles.iter().enumerate() {
        for &e in &m.elements {
            muscle[e] = mi as i64;
        }
    }
    let cells = results::cell_fields(model);
    let mut cell_data: Vec<(&str, Values)> = cells
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    cell_data.push(("fibre", Values::Vectors(&fibres)));
    cell_data.push(("layer", Values::Integers(&layer)));
    cell_data.push(("muscle", Values::Integers(&muscle)));
    let node_sets: Vec<(String, Vec<i64>)> = model
        .node_sets
        .iter()
        .map(|(name, nodes)| {
            let mut v = vec![0i64; model.mesh.num_nodes()];
            for &a in nodes {
                v[a] = 1;
            }
            (format!("nset_{name}"), v)
        })
        .collect();
    let point_data: Vec<(&str, Values)> = node_sets
        .iter()
        .map(|(n, v)| (n.as_str(), Values::Integers(v)))
        .collect();
    crate::results::write_vtu(path, &model.mesh, &point_data, &cell_data)?;
    Ok(())
}
