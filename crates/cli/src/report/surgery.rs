//! The report's sections for the surgery (`face osteotomy`) and the patient model
//! (`face match`).

use serde_json::Value;

use super::html::{num, text, Page};
use super::sections::{profile_view, Ctx};
use super::svg;

/// `maxillo face osteotomy`: the plan, the landmarks, the ratios, the pictures.
pub fn osteotomy(page: &mut Page, ctx: &Ctx, s: &Value) {
    page.h2("Plan");
    page.facts(&[
        ("plan from", text(&s["plan"])),
        ("model", text(&s["model"])),
        ("analysis", text(&s["analysis"])),
        ("prediction", text(&s["prediction"])),
        ("boundary conditions", text(&s["boundary"])),
        ("soft landmarks from", text(&s["soft_landmarks_from"])),
        (
            "skin Young's modulus, dermis / hypodermis (kPa)",
            format!(
                "{} / {} ({})",
                text(&s["tissue"]["dermis_young_kpa"]),
                text(&s["tissue"]["hypodermis_young_kpa"]),
                text(&s["tissue"]["source"])
            ),
        ),
        ("nodes", text(&s["nodes"])),
        ("elements", text(&s["elements"])),
        ("largest displacement (mm)", text(&s["max_displacement_mm"])),
    ]);
    let motions: Vec<Vec<(String, &str)>> = s["motions"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|m| {
            vec![
                (text(&m["segment"]), ""),
                (text(&m["translation_mm"]), ""),
                (text(&m["rotation_deg"]), ""),
                (text(&m["pivot_mm"]), ""),
            ]
        })
        .collect();
    page.h3("Segment motions (LPS: x left, y posterior, z superior)");
    page.table(
        &[
            "segment",
            "translation (mm)",
            "rotation (deg)",
            "pivot (mm)",
        ],
        &motions,
    );
    if s["cuts_mm"].is_object() {
        page.h3("Osteotomy cuts (mm)");
        page.object(&s["cuts_mm"]);
    }
    ratios(page, s);
    landmarks(page, ctx);
    page.h2("Displacement maps");
    let side = profile_view(s);
    let scale = "skin at true scale (deformation scale 1); colour: displacement magnitude in mm, colour bar in the picture";
    ctx.picture(page, "before_front.png", "before surgery, front view");
    ctx.picture(
        page,
        "after_front.png",
        &format!("predicted after surgery, front view; {scale}"),
    );
    ctx.picture(
        page,
        "before_profile.png",
        &format!("before surgery, {side}"),
    );
    ctx.picture(
        page,
        "after_profile.png",
        &format!("predicted after surgery, {side}; {scale}"),
    );
    page.h2("Profile before and after");
    ctx.picture(
        page,
        "profile_overlay.png",
        "the mid-sagittal skin profile before and after, seen from the patient's right, drawn to scale (1 mm the same along both axes; displacement scale 1)",
    );
    page.h3("Solver");
    page.object(&s["solver"]);
}

/// The soft/hard ratios against their published ranges.
fn ratios(page: &mut Page, s: &Value) {
    page.h2("Soft-to-hard tissue ratios");
    let checks: Vec<&Value> = s["clinical_check"]
        .as_array()
        .into_iter()
        .flatten()
        .collect();
    let rows: Vec<Vec<(String, &str)>> = checks
        .iter()
        .map(|c| {
            let range = format!("{} - {}", text(&c["range"][0]), text(&c["range"][1]));
            let (verdict, class) = match c["inside"].as_bool() {
                Some(true) => ("inside", "inside"),
                Some(false) => ("OUTSIDE", "outside"),
                None => ("not assessed (the segment did not move)", ""),
            };
            vec![
                (text(&c["ratio"]), ""),
                (c["value"].as_f64().map_or("n/a".into(), num), "num"),
                (range, ""),
                (verdict.to_string(), class),
                (text(&c["soft_advance_mm"]), "num"),
                (text(&c["hard_advance_mm"]), "num"),
                (text(&c["source"]), ""),
            ]
        })
        .collect();
    page.table(
        &[
            "ratio",
            "value",
            "published range",
            "",
            "soft advance (mm)",
            "hard advance (mm)",
            "source",
        ],
        &rows,
    );
    let bars: Vec<svg::RangeBar> = checks
        .iter()
        .filter_map(|c| {
            Some(svg::RangeBar {
                name: text(&c["ratio"]),
                lo: c["range"][0].as_f64()?,
                hi: c["range"][1].as_f64()?,
                value: c["value"].as_f64(),
            })
        })
        .collect();
    if !bars.is_empty() {
        page.raw(&svg::range_chart(&bars));
        page.raw("<p class=\"muted\">Each bar is a published range; the dot is the predicted ratio (green inside, red outside).</p>\n");
    }
}

/// The landmark table, exactly as landmarks.csv holds it.
fn landmarks(page: &mut Page, ctx: &Ctx) {
    page.h2("Landmarks (mm, LPS)");
    let path = ctx.dir.join("landmarks.csv");
    let Ok(csv) = std::fs::read_to_string(&path) else {
        page.warnings
            .push(format!("report: {} is missing", ctx.name("landmarks.csv")));
        return;
    };
    let mut lines = csv.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map(|h| h.split(',').collect())
        .unwrap_or_default();
    let rows: Vec<Vec<(String, &str)>> = lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .map(|(i, f)| (f.to_string(), if i < 2 { "" } else { "num" }))
                .collect()
        })
        .collect();
    page.raw("<div id=\"landmarks\">\n");
    page.table(&header, &rows);
    page.raw("</div>\n");
    page.para("Position x, y, z before surgery; displacement dx, dy, dz and its length d (as in landmarks.csv).");
}

/// `maxillo face match`: distances to the CT surfaces, element quality, repair.
pub fn patient(page: &mut Page, ctx: &Ctx, s: &Value) {
    page.h2("Patient model");
    page.facts(&[
        ("method", text(&s["method"])),
        ("nodes", text(&s["nodes"])),
        ("elements", text(&s["elements"])),
    ]);
    page.h3("Inputs");
    page.object(&s["inputs"]);
    page.h2("Distance to the CT surfaces (mm)");
    let stats_row = |name: &str, v: &Value| -> Vec<(String, &'static str)> {
        let mut row = vec![(name.to_string(), "")];
        for k in ["nodes", "mean", "p95", "max"] {
            row.push((text(&v[k]), "num"));
        }
        row
    };
    page.table(
        &["surface", "nodes", "mean", "95th percentile", "max"],
        &[
            stats_row("skin nodes to the CT skin", &s["skin_distance_mm"]),
            stats_row("bone nodes to the CT skull", &s["skull_distance_mm"]),
        ],
    );
    page.h2("Element quality");
    page.facts(&[
        (
            "elements invalid before repair",
            text(&s["elements_invalid_before_repair"]),
        ),
        (
            "elements invalid after repair",
            text(&s["elements_invalid_after_repair"]),
        ),
        (
            "smallest scaled Jacobian, atlas",
            text(&s["min_scaled_jacobian"]["atlas"]),
        ),
        (
            "smallest scaled Jacobian, patient",
            text(&s["min_scaled_jacobian"]["patient"]),
        ),
    ]);
    if s["registration"]["repair"].is_object() {
        page.h3("Repaired elements");
        page.object(&s["registration"]["repair"]);
    }
    let hist = &s["scaled_jacobian_histogram"];
    let edges: Vec<f64> = hist["edges"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(Value::as_f64)
        .collect();
    let counts: Vec<usize> = hist["counts"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| c.as_u64().map(|c| c as usize))
        .collect();
    if counts.is_empty() || edges.len() != counts.len() + 1 {
        page.warnings.push(format!(
            "report: {} has no scaled-Jacobian histogram: no quality chart",
            ctx.name("summary.json")
        ));
    } else {
        // The chart starts at 0 unless an element is inverted.
        let first = edges
            .iter()
            .zip(&counts)
            .position(|(&e, &c)| c > 0 || e >= 0.0)
            .unwrap_or(0);
        page.raw(&svg::bars(
            &counts[first..],
            edges[first],
            edges[edges.len() - 1],
            "scaled Jacobian of each element (1 = ideal, <= 0 inverted)",
        ));
    }
    if let Some(a) = s["attempts"].as_array() {
        page.h3("Registration attempts");
        let rows: Vec<Vec<(String, &str)>> = a
            .iter()
            .map(|t| {
                vec![
                    (text(&t["spacings_mm"]), ""),
                    (text(&t["lambda"]), "num"),
                    (text(&t["invalid_elements_after_repair"]), "num"),
                ]
            })
            .collect();
        page.table(
            &["B-spline spacings (mm)", "lambda", "invalid after repair"],
            &rows,
        );
    }
    page.h2("The model over the CT skin");
    let cap = "colour: distance of the model's skin nodes to the CT skin in mm (colour bar in the picture); grey: the CT skin; no deformation scaling";
    ctx.picture(page, "patient_front.png", &format!("front view; {cap}"));
    ctx.picture(
        page,
        "patient_profile.png",
        &format!("profile, from the patient's right; {cap}"),
    );
}
