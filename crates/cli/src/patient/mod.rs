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

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use maxillo_face::atlas::Atlas;
use maxillo_face::patient::quality::{self, DistanceStats, Histogram};
use maxillo_face::patient::{
    match_until_valid, Attempt, PatientError, Subject, SKIN_SET, SKULL_SET,
};
use maxillo_fem::model::Model;
use maxillo_io::deck::write::WriteOptions;
use maxillo_registration::MatchReport;
use serde::Serialize;

use crate::output;
use crate::progress::{Progress, Timings};

pub(crate) mod inputs;
mod outputs;

use inputs::SurfaceSource;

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
    /// Element layers per tissue (dermis, hypodermis) of the built-in atlas, 1 ..= 8 (1:
    /// the paper's two layers). `face osteotomy` finds them from the deck.
    #[arg(long, default_value_t = 1, conflicts_with = "atlas")]
    pub layers: usize,
}

/// The model being matched: the built-in atlas (with its muscles and landmarks) or a deck.
enum Source {
    Atlas(Box<Atlas>),
    Deck(Box<Model>),
}

/// What `face match` writes into `summary.json` (and returns).
#[derive(Debug, Clone, Serialize)]
pub struct MatchSummary {
    pub units: &'static str,
    pub inputs: MatchInputs,
    pub method: &'static str,
    pub surfaces: SurfaceSource,
    pub nodes: usize,
    pub elements: usize,
    pub skin_distance_mm: Option<DistanceStats>,
    pub skull_distance_mm: Option<DistanceStats>,
    pub elements_invalid_before_repair: usize,
    pub elements_invalid_after_repair: usize,
    pub min_scaled_jacobian: MinScaledJacobian,
    pub scaled_jacobian_histogram: Histogram,
    pub registration: MatchReport,
    pub attempts: Vec<Attempt>,
    pub outputs: [&'static str; 6],
    pub time_s: MatchTimes,
}

/// The options `face match` ran with.
#[derive(Debug, Clone, Serialize)]
pub struct MatchInputs {
    pub ct: Option<String>,
    pub skin: Option<String>,
    pub skull: Option<String>,
    pub atlas: String,
    pub landmarks: Option<String>,
    pub skin_threshold: f64,
    pub bone_threshold: f64,
}

/// The smallest corner scaled Jacobian before and after matching.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MinScaledJacobian {
    pub atlas: f64,
    pub patient: f64,
}

/// Wall-clock time per stage and in all, s.
#[derive(Debug, Clone, Serialize)]
pub struct MatchTimes {
    pub stages: std::collections::BTreeMap<String, f64>,
    pub total: f64,
}

const METHOD: &str = "similarity (principal axes, trimmed ICP with scale) then hierarchical cubic B-spline free-form deformation (40, 20, 10, 5 mm), Gauss-Newton on skin-to-skin and bone-to-skull distances with a bending regulariser; fibres mapped by the deformation gradient; inverted or poor elements repaired by moving free nodes";

fn path_text(p: &Option<PathBuf>) -> Option<String> {
    p.as_ref().map(|p| p.display().to_string())
}

/// Runs `face match`; returns the summary.
pub fn run(a: &MatchArgs) -> Result<MatchSummary> {
    let progress = Progress::new();
    let mut times = Timings::default();
    let t0 = Instant::now();
    let source = times.time("model", &progress, || inputs::load_model(a))?;
    let (skin, skull, surfaces) = inputs::target_surfaces(a, &mut times, &progress)?;
    let subject = match &source {
        Source::Atlas(at) => Subject::Atlas(at),
        Source::Deck(m) => Subject::Deck(m),
    };
    // the landmarks' similarity starts the alignment (the model stays in its own frame,
    // where the generic head's landmarks and profile are)
    let start = match &a.landmarks {
        Some(path) => Some(inputs::landmark_alignment(path, &source)?),
        None => None,
    };
    let atlas_min_sj = quality::min_scaled_jacobian(subject.model());
    progress.phase("mesh_matching");
    let matched = match_until_valid(subject, &skin, &skull, start).map_err(|e| match e {
        PatientError::NoValidModel { .. } => anyhow::anyhow!("{e}; nothing was written"),
        e => e.into(),
    })?;
    for (k, t) in matched.attempts.iter().enumerate() {
        times.record(&format!("mesh_matching_{}", k + 1), t.seconds);
    }
    let model = &matched.model;
    let distances = &matched.distances;
    times.time("write", &progress, || -> Result<()> {
        let options = if a.calculix {
            crate::face::hybrid_to_full()
        } else {
            WriteOptions::default()
        };
        let deck =
            maxillo_io::deck::write::to_string(&outputs::short_orientations(model), &options)?;
        output::write_bytes(&a.out.join("patient.inp"), deck.as_bytes())?;
        outputs::write_vtu(&a.out.join("patient.vtu"), model, distances)?;
        let marks = outputs::landmark_list(&matched.landmarks, matched.atlas.as_ref(), model);
        output::write_json(&a.out.join("landmarks.json"), &marks)?;
        outputs::pictures(&a.out, model, &skin, distances)
    })?;
    let summary = MatchSummary {
        units: "mm; coordinates DICOM LPS (x left, y posterior, z superior)",
        inputs: MatchInputs {
            ct: path_text(&a.ct),
            skin: path_text(&a.skin),
            skull: path_text(&a.skull),
            atlas: path_text(&a.atlas).unwrap_or_else(|| match a.layers {
                1 => "built-in".into(),
                n => format!("built-in, {n} element layers per tissue"),
            }),
            landmarks: path_text(&a.landmarks),
            skin_threshold: a.skin_threshold,
            bone_threshold: a.bone_threshold,
        },
        method: METHOD,
        surfaces,
        nodes: model.mesh.num_nodes(),
        elements: model.mesh.elements.len(),
        skin_distance_mm: quality::distance_stats(model, SKIN_SET, distances),
        skull_distance_mm: quality::distance_stats(model, SKULL_SET, distances),
        elements_invalid_before_repair: matched.report.repair.invalid_before,
        elements_invalid_after_repair: quality::invalid_elements(model),
        min_scaled_jacobian: MinScaledJacobian {
            atlas: atlas_min_sj,
            patient: quality::min_scaled_jacobian(model),
        },
        scaled_jacobian_histogram: quality::scaled_jacobian_histogram(model),
        registration: matched.report.clone(),
        attempts: matched.attempts.clone(),
        outputs: [
            "patient.inp",
            "patient.vtu",
            "landmarks.json",
            "patient_front.png",
            "patient_profile.png",
            "summary.json",
        ],
        time_s: MatchTimes {
            stages: times.map(),
            total: t0.elapsed().as_secs_f64(),
        },
    };
    output::write_json(&a.out.join("summary.json"), &summary)?;
    Ok(summary)
}
