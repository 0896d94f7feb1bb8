//! Mesh-Matching speed: the default atlas matched to a synthetic patient's whole-head
//! skin and skull surfaces (1 mm marching cubes, a few hundred thousand triangles).
//! Prints the sizes and the time of each stage.
//!
//! Run: `cargo bench -p maxillo-face --bench patient_match -j 1`

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use maxillo_face::anatomy::{Head, HeadParams, SkeletalClass};
use maxillo_face::atlas::{Atlas, AtlasParams};
use maxillo_face::patient::{match_atlas, PatientOptions};

fn main() {
    println!("host: {}", maxillo_geometry::host::describe());
    let atlas = Atlas::generate(&AtlasParams::default()).expect("default atlas");
    let params = HeadParams {
        skeletal_class: SkeletalClass::III,
        scale: 1.08,
        ..HeadParams::default()
    };
    let head = Head::new(params).expect("head");
    let t = Instant::now();
    let (skin, skull) = common::head_surfaces(&head, 1.0);
    println!(
        "surfaces (1 mm grid, not part of the matching): skin {} triangles, skull {} triangles, {:.2} s",
        skin.triangles.len(),
        skull.triangles.len(),
        t.elapsed().as_secs_f64()
    );
    println!(
        "atlas: {} nodes, {} elements, {} threads",
        atlas.model.mesh.num_nodes(),
        atlas.model.mesh.elements.len(),
        rayon::current_num_threads()
    );
    let t = Instant::now();
    let p = match match_atlas(&atlas, &skin, &skull, &PatientOptions::default()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("matching failed: {e}");
            std::process::exit(1);
        }
    };
    let total = t.elapsed().as_secs_f64();
    let pt = p.timings;
    let tm = p.report.timings;
    println!(
        "match_atlas {total:.3} s: surface query structures {:.3} s, surface-only registration {:.3} s, profile pairing {:.3} s ({} pairs), final registration {:.3} s (alignment {:.3} s, elastic {:.3} s, apply {:.3} s, repair {:.3} s)",
        pt.surfaces_s, pt.surface_only_s, pt.profile_s, p.correspondences.len(), pt.final_s,
        tm.alignment_s, tm.elastic_s, tm.apply_s, tm.repair_s
    );
    for l in &p.report.levels {
        println!(
            "  level {:>4.0} mm: {:>6} control points, {} iterations, rms {:?} mm, {} symmetric terms",
            l.spacing, l.control_points, l.iterations, l.rms, l.symmetric_terms
        );
    }
    for g in &p.report.groups {
        println!(
            "  {}: {} nodes, mean {:.3} mm, p95 {:.3} mm, max {:.3} mm",
            g.name, g.nodes, g.mean, g.p95, g.max
        );
    }
    println!(
        "  elements invalid before/after repair {}/{}, min scaled Jacobian {:.3} -> {:.3}",
        p.report.repair.invalid_before,
        p.report.repair.invalid_after,
        p.report.repair.min_scaled_jacobian_before,
        p.report.repair.min_scaled_jacobian_after
    );
}
