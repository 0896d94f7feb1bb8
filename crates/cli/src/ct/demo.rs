//! The CT stage of `maxillo demo`.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use maxillo_imaging::surface_io;
use serde_json::{json, Value};

use super::{phantom, surfaces, ClassArg, Orientation, PhantomArgs, SurfacesArgs};
use crate::output::write_json;
use crate::render::{self, View};

/// The CT stage of the demo: a 1.5 mm phantom, its surfaces, and front and profile
/// pictures of both, all under `out/ct/`. Returns a summary (sizes, accuracy, timings).
///
/// # Errors
/// When a file cannot be written.
pub fn demo(out: &Path) -> Result<Value> {
    let dir = out.join("ct");
    let nii = dir.join("head.nii.gz");
    let t0 = Instant::now();
    let ph = PhantomArgs {
        out: Some(nii.clone()),
        dicom: None,
        voxel: 1.5,
        fov: None,
        noise: 10.0,
        seed: 1,
        blur: 0.0,
        orientation: Orientation::Identity,
        truth: false,
        truth_voxel: Some(0.75),
        scale: 1.0,
        face_height: maxillo_face::anatomy::BASE_FACE_HEIGHT,
        mandible_length: 1.0,
        class: ClassArg::I,
        chin: 0.0,
        soft_tissue: 1.0,
    };
    let phantom_summary = phantom(&ph)?;
    let sa = SurfacesArgs {
        ct: nii,
        out: dir.join("surfaces"),
        series: None,
        skin_threshold: -300.0,
        bone_threshold: 300.0,
        components: 1,
        fill_cavities: false,
        smooth: 10,
        decimate: 0,
        format: "stl".into(),
    };
    let surf = surfaces(&sa)?;
    let mut pictures = Vec::new();
    for name in ["skin", "skull"] {
        let mesh = surface_io::read_stl(&sa.out.join(format!("{name}.stl")))?;
        let three_quarter = View::Custom {
            forward: [-0.6, 0.8, -0.15],
            up: [0.0, 0.0, 1.0],
        };
        for (view, tag) in [
            (View::Front, "front"),
            (View::Profile, "profile"),
            (three_quarter, "three_quarter"),
        ] {
            let caption = render::Caption {
                title: format!(
                    "Synthetic head CT (1.5 mm voxels): {name} surface at {} HU",
                    if name == "skin" {
                        sa.skin_threshold
                    } else {
                        sa.bone_threshold
                    }
                ),
                view: match tag {
                    "front" => "front".into(),
                    "profile" => "profile, from the patient's right".into(),
                    _ => "three-quarter, from the patient's front left".into(),
                },
                colours: None,
                legend: Vec::new(),
                note: Some(format!(
                    "{} triangles, {} smoothing iterations; LPS (x left, y post., z sup.)",
                    mesh.triangles.len(),
                    sa.smooth
                )),
            };
            let img = render::render_captioned(
                &mesh.vertices,
                &mesh.triangles,
                None,
                &[],
                view,
                (700, 700),
                &caption,
            );
            let path = dir.join(format!("{name}_{tag}.png"));
            render::save_png(&img, &path)?;
            pictures.push(format!("ct/{name}_{tag}.png"));
        }
    }
    let summary = json!({
        "stage": "ct",
        "phantom": "ct/head.nii.gz",
        "voxel_mm": 1.5,
        "skin_triangles": surf.skin.triangles,
        "skull_triangles": surf.skull.triangles,
        "skin_area_mm2": surf.skin.area_mm2,
        "skull_euler_characteristic": surf.skull.euler_characteristic,
        "truth": phantom_summary.truth,
        "pictures": pictures,
        "seconds": t0.elapsed().as_secs_f64(),
    });
    write_json(&dir.join("summary.json"), &summary)?;
    Ok(summary)
}
