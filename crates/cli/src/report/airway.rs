//! The report's sections for the airway: `airway simulate`, `sweep` and `pcrit`.

use serde_json::Value;

use super::html::{num, pairs, text, Page};
use super::sections::Ctx;

/// Pa per cmH2O.
const PA_PER_CMH2O: f64 = 98.0665;

/// Clinical CPAP, cmH2O (the range `--cpap` documents: 400 to 2000 Pa).
const CPAP_CLINICAL_CMH2O: (f64, f64) = (4.0, 20.0);

/// A value in Pa shown with cmH2O.
fn pa(v: &Value) -> String {
    v.as_f64().map_or("n/a".into(), |p| {
        format!("{} Pa = {} cmH2O", num(p), num(p / PA_PER_CMH2O))
    })
}

/// "inside" / "outside" of `lo..=hi`, with the cell class.
fn verdict(v: Option<f64>, lo: f64, hi: f64) -> (String, &'static str) {
    match v {
        Some(x) if (lo..=hi).contains(&x) => ("inside".into(), "inside"),
        Some(_) => ("outside".into(), "outside"),
        None => ("n/a".into(), ""),
    }
}

/// The FLI row of a results table.
fn fli_row(fli: &Value) -> Vec<(String, &'static str)> {
    let (v, c) = verdict(fli.as_f64(), 0.0, 1.0);
    vec![
        ("flow-limitation index FLI = 1 - Phi/Phi_rigid".into(), ""),
        (text(fli), "num"),
        ("0 (no limitation, as rigid) ..= 1 (no flow)".into(), ""),
        (v, c),
    ]
}

/// `maxillo airway simulate`: the breath, FLI, CPAP, the plots.
pub fn simulate(page: &mut Page, ctx: &Ctx, s: &Value) {
    let r = &s["results"];
    page.h2("Airflow over the breath");
    let l_s = |v: &Value| {
        v.as_f64()
            .map_or("n/a".into(), |x| format!("{} L/s", num(x * 1e3)))
    };
    let mm2 = |v: &Value| {
        v.as_f64()
            .map_or("n/a".into(), |x| format!("{} mm^2", num(x * 1e6)))
    };
    let cpap = &s["inputs"]["pressures"]["p_nose"];
    let cpap_cm = cpap.as_f64().map(|p| p / PA_PER_CMH2O);
    let (cv, cc) = if cpap_cm == Some(0.0) {
        ("none applied".to_string(), "")
    } else {
        verdict(cpap_cm, CPAP_CLINICAL_CMH2O.0, CPAP_CLINICAL_CMH2O.1)
    };
    page.table(
        &["quantity", "value", "physiological range", ""],
        &[
            fli_row(&r["flow_limitation_index"]),
            vec![
                ("CPAP (mask pressure at the nose)".into(), ""),
                (pa(cpap), "num"),
                ("clinical CPAP 4 ..= 20 cmH2O (400 ..= 2000 Pa)".into(), ""),
                (cv, cc),
            ],
        ],
    );
    page.facts(&[
        (
            "peak flow",
            format!(
                "{} at t = {} s",
                l_s(&r["peak_flow"]),
                text(&r["peak_flow_time"])
            ),
        ),
        ("flow at peak pressure", l_s(&r["flow_at_peak_pressure"])),
        (
            "rigid-velum flow at peak pressure",
            l_s(&r["rigid_flow_at_peak_pressure"]),
        ),
        (
            "smallest area",
            format!(
                "{} at t = {} s",
                mm2(&r["min_area"]),
                text(&r["min_area_time"])
            ),
        ),
        ("area at rest", mm2(&r["initial_min_area"])),
        ("closure", text(&r["closure"])),
        ("closure time (s)", text(&r["closure_time"])),
        ("velum Young's modulus", pa(&s["inputs"]["tissue"]["young"])),
        ("mesh", text(&s["mesh"])),
        ("integrator", text(&s["inputs"]["method"])),
    ]);
    page.h3("Integrator statistics");
    page.object(&s["statistics"]);
    page.h3("Timings (s)");
    page.object(&s["timings_s"]);
    page.h2("Plots");
    ctx.picture(
        page,
        "command.png",
        "the pressure command p1 - p2 over the breath (Figure 9)",
    );
    ctx.picture(page, "outline.png", "the velum outline, reference (grey) and deformed, at six times, in mm, at true scale (deformation scale 1) (Figure 10)");
    ctx.picture(
        page,
        "flow.png",
        "the volume flow in L/s, deformable against rigid velum",
    );
    ctx.other_pictures(page, &["command.png", "outline.png", "flow.png"]);
}

/// `maxillo airway sweep`: one run per pressure and stiffness.
pub fn sweep(page: &mut Page, ctx: &Ctx, s: &Value) {
    page.h2("Runs");
    let rows: Vec<Vec<(String, &str)>> = s["runs"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|run| {
            let r = &run["results"];
            let (v, c) = verdict(r["flow_limitation_index"].as_f64(), 0.0, 1.0);
            vec![
                (text(&run["pmax"]), "num"),
                (text(&run["young"]), "num"),
                (text(&r["flow_limitation_index"]), "num"),
                (v, c),
                (
                    r["peak_flow"]
                        .as_f64()
                        .map_or("n/a".into(), |x| num(x * 1e3)),
                    "num",
                ),
                (
                    r["min_area"]
                        .as_f64()
                        .map_or("n/a".into(), |x| num(x * 1e6)),
                    "num",
                ),
                (text(&r["closure"]), ""),
            ]
        })
        .collect();
    page.table(
        &[
            "pmax (Pa)",
            "E (Pa)",
            "FLI",
            "FLI within 0 ..= 1",
            "peak flow (L/s)",
            "smallest area (mm^2)",
            "closure",
        ],
        &rows,
    );
    page.para("FLI = 1 - Phi/Phi_rigid at peak pressure: 0 is no flow limitation (the rigid airway's flow), 1 no flow.");
    page.facts(&[
        ("inputs", pairs(&s["inputs"])),
        ("total time (s)", text(&s["timings_s"]["total"])),
    ]);
    page.h2("Plots");
    ctx.picture(
        page,
        "figure11.png",
        "volume flow over the breath for each pressure drop (Figure 11)",
    );
    ctx.picture(
        page,
        "figure12.png",
        "volume flow over the breath for each velum stiffness (Figure 12)",
    );
    ctx.other_pictures(page, &["figure11.png", "figure12.png"]);
}

/// `maxillo airway pcrit`: the critical closing pressure and the CPAP that removes flow
/// limitation.
pub fn pcrit(page: &mut Page, ctx: &Ctx, s: &Value) {
    let r = &s["results"];
    page.h2("Pcrit and CPAP (quasi-static)");
    let normal = s["published"]["pcrit_normal_cmh2o"]
        .as_f64()
        .unwrap_or(-15.0);
    let apnea = (
        s["published"]["pcrit_apnea_cmh2o"][0]
            .as_f64()
            .unwrap_or(0.0),
        s["published"]["pcrit_apnea_cmh2o"][1]
            .as_f64()
            .unwrap_or(5.0),
    );
    let pcrit = r["pcrit_cmh2o"].as_f64();
    let pcrit_class = match pcrit {
        Some(p) if (apnea.0..=apnea.1).contains(&p) => (
            "inside the obstructive sleep apnea range".to_string(),
            "outside",
        ),
        Some(p) if p > apnea.1 => (
            "above the obstructive sleep apnea range".to_string(),
            "outside",
        ),
        Some(_) => (
            "below 0 cmH2O: open at atmospheric pressure, as in normal subjects".to_string(),
            "inside",
        ),
        None => (
            "the channel stays open down to -100 kPa".to_string(),
            "inside",
        ),
    };
    let cpap = r["cpap_cmh2o"].as_f64();
    let (cv, cc) = verdict(cpap, CPAP_CLINICAL_CMH2O.0, CPAP_CLINICAL_CMH2O.1);
    page.table(
        &["quantity", "value", "physiological range", ""],
        &[
            vec![
                ("Pcrit".into(), ""),
                (pa(&r["pcrit_pa"]), "num"),
                (
                    format!(
                        "normal subjects about {} cmH2O; obstructive sleep apnea {} ..= {} cmH2O",
                        num(normal),
                        num(apnea.0),
                        num(apnea.1)
                    ),
                    "",
                ),
                pcrit_class,
            ],
            vec![
                ("CPAP removing flow limitation".into(), ""),
                (pa(&r["cpap_pa"]), "num"),
                ("clinical CPAP 4 ..= 20 cmH2O".into(), ""),
                (cv, cc),
            ],
            fli_row(&r["quasi_static_fli_at_pmax"]),
        ],
    );
    page.h3("Definitions");
    page.object(&s["definitions"]);
    ctx.other_pictures(page, &[]);
}
