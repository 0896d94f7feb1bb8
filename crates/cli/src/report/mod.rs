//! `maxillo report DIR` and `--report`: `DIR/report.html`, one self-contained page that
//! opens in any browser, offline.
//!
//! The page says what was run (`run.json`: the command line, the inputs and their SHA-256,
//! the maxillo version, the date in UTC, the units), gathers every warning in one place, and
//! shows each command's results: for `face osteotomy` the plan, the landmark table (as in
//! landmarks.csv), the soft/hard ratios against their published ranges, the displacement
//! maps and the profile; for `face match` the distances to the CT surfaces, the element
//! quality and the repair; for `face muscle` the muscles and the deformed face; for
//! `airway simulate`, `sweep` and `pcrit` the plots, FLI, Pcrit and CPAP against their
//! physiological ranges; for `solve` the model size, steps, timings and largest
//! displacement. A `maxillo demo` folder gets one section per stage. Any other maxillo
//! folder gets the general part: the run, its pictures, its summary values and warnings.
//! Pictures are embedded as base64 PNG; charts are inline SVG.

mod airway;
mod html;
mod run_info;
mod sections;
mod surgery;
mod svg;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde_json::Value;

use html::{esc, pairs, text, Page};
pub use run_info::{record, Invocation};

/// The file a report is written to.
pub const REPORT_HTML: &str = "report.html";

#[derive(clap::Args, Debug)]
pub struct Args {
    /// An output folder of a maxillo command (it holds summary.json).
    pub dir: PathBuf,
}

/// `maxillo report DIR`.
pub fn run(args: &Args) -> Result<()> {
    write(&args.dir)?;
    eprintln!(
        "wrote {}: open it in a browser",
        args.dir.join(REPORT_HTML).display()
    );
    Ok(())
}

/// Writes `dir/report.html` whole or not at all.
///
/// # Errors
/// The folder is missing, has no summary.json, or a JSON file in it is corrupt (the error
/// names the file); nothing is written then.
pub fn write(dir: &Path) -> Result<()> {
    let html = build(dir)?;
    crate::output::write_bytes(&dir.join(REPORT_HTML), html.as_bytes())
}

/// Reads a JSON file; errors name it.
pub(crate) fn read_json(path: &Path) -> Result<Value> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    serde_json::from_slice(&bytes).map_err(|e| {
        anyhow::anyhow!(
            "{} is not valid JSON ({e}); the report needs the file as maxillo wrote it, nothing was written",
            path.display()
        )
    })
}

/// The summary.json of a folder.
fn summary_of(dir: &Path) -> Result<Value> {
    if dir.exists() && !dir.is_dir() {
        bail!(
            "{} is a file: `maxillo report` takes the output folder of a maxillo command",
            dir.display()
        );
    }
    if !dir.is_dir() {
        bail!(
            "{}: no such folder; `maxillo report` takes the output folder of a maxillo command",
            dir.display()
        );
    }
    let path = dir.join("summary.json");
    if !path.is_file() {
        bail!(
            "{} is missing: `maxillo report` takes the output folder of a maxillo command, which holds its summary.json; nothing was written",
            path.display()
        );
    }
    read_json(&path)
}

/// What wrote a folder, from run.json or else from the shape of its summary.
fn kind_of(run: Option<&Value>, summary: &Value) -> String {
    if let Some(c) = run.and_then(|r| r["command"].as_str()) {
        return c.to_string();
    }
    if summary["demo"] == "maxillo" {
        "demo".into()
    } else if let Some(c) = summary["command"].as_str() {
        c.to_string()
    } else if summary.get("clinical_check").is_some() {
        "face osteotomy".into()
    } else if summary.get("skin_distance_mm").is_some() {
        "face match".into()
    } else if summary.get("muscles").is_some() && summary.get("max_displacement").is_some() {
        "face muscle".into()
    } else if summary.get("deck").is_some() && summary.get("dofs").is_some() {
        "solve".into()
    } else {
        String::new()
    }
}

/// The whole page for `dir`.
fn build(dir: &Path) -> Result<String> {
    let summary = summary_of(dir)?;
    let run = run_info::read(dir)?;
    let kind = kind_of(run.as_ref(), &summary);
    let mut page = Page::default();
    run_section(&mut page, run.as_ref(), &summary);
    if kind == "demo" {
        demo(&mut page, dir, &summary)?;
    } else {
        results(&mut page, dir, "", &kind, &summary);
    }
    let title = if kind.is_empty() {
        "maxillo report".to_string()
    } else {
        format!("maxillo report: {kind}")
    };
    Ok(page.finish(&title))
}

/// The results of one command's folder (`label` prefixes file names in captions and
/// warnings: a demo stage's sub-folder).
fn results(page: &mut Page, dir: &Path, label: &str, kind: &str, summary: &Value) {
    collect_warnings(page, label, summary);
    let ctx = sections::Ctx { dir, label };
    for name in summary["outputs"].as_array().into_iter().flatten() {
        if let Some(name) = name.as_str() {
            if !dir.join(name).exists() {
                page.warnings.push(format!(
                    "report: summary.json lists {} but the folder lacks it",
                    ctx.name(name)
                ));
            }
        }
    }
    match kind {
        "face osteotomy" => surgery::osteotomy(page, &ctx, summary),
        "face match" => surgery::patient(page, &ctx, summary),
        "face muscle" => sections::muscle(page, &ctx, summary),
        "airway simulate" => airway::simulate(page, &ctx, summary),
        "airway sweep" => airway::sweep(page, &ctx, summary),
        "airway pcrit" => airway::pcrit(page, &ctx, summary),
        "solve" => sections::solve(page, &ctx, summary),
        _ => sections::general(page, &ctx, summary),
    }
}

/// "What was run": the command line, inputs with checksums, version, date, units.
fn run_section(page: &mut Page, run: Option<&Value>, summary: &Value) {
    page.h2("What was run");
    let units = summary
        .get("units")
        .filter(|u| !u.is_null())
        .map(pairs)
        .or_else(|| run.map(|r| text(&r["units"])))
        .unwrap_or_else(|| "not recorded".into());
    let Some(run) = run else {
        page.facts(&[
            ("command", "unknown: the folder has no run.json (it was written by an earlier maxillo or by hand)".into()),
            ("report written by", format!("maxillo {}", env!("CARGO_PKG_VERSION"))),
            ("report date (UTC)", run_info::utc_now()),
            ("units", units),
        ]);
        page.warnings.push(
            "report: no run.json in the folder: the command line and inputs are unknown".into(),
        );
        return;
    };
    // The program by its name, not the path it was started from.
    let argv: Vec<String> = run["argv"]
        .as_array()
        .map(|a| a.iter().map(text).collect())
        .unwrap_or_default();
    let argv: Vec<String> = argv
        .iter()
        .enumerate()
        .map(|(i, a)| match Path::new(a).file_name() {
            Some(name) if i == 0 => name.to_string_lossy().into_owned(),
            _ => a.clone(),
        })
        .collect();
    page.raw(&format!(
        "<p>Command line: <code>{}</code></p>\n",
        esc(&argv.join(" "))
    ));
    page.facts(&[
        ("command", text(&run["command"])),
        ("maxillo version", text(&run["maxillo_version"])),
        ("run started (UTC)", text(&run["started_utc"])),
        ("report written (UTC)", run_info::utc_now()),
        ("units", units),
    ]);
    let rows: Vec<Vec<(String, &str)>> = run["inputs"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|i| {
            if i["folder"] == true {
                vec![
                    (text(&i["path"]), ""),
                    ("folder (not hashed)".into(), ""),
                    (String::new(), ""),
                ]
            } else {
                vec![
                    (text(&i["path"]), ""),
                    (text(&i["sha256"]), ""),
                    (text(&i["bytes"]), "num"),
                ]
            }
        })
        .collect();
    if rows.is_empty() {
        page.para("Inputs: none named on the command line (built-in data).");
    } else {
        page.h3("Inputs");
        page.table(&["path", "SHA-256", "bytes"], &rows);
    }
}

/// Every entry under a warnings- or validity-like key of `v`, and a run that did not
/// complete.
fn collect_warnings(page: &mut Page, label: &str, v: &Value) {
    let prefix = if label.is_empty() {
        String::new()
    } else {
        format!("{label}/")
    };
    if v["completed"] == false {
        page.warnings.push(format!(
            "{prefix}summary.json: the run did not complete (stopped: {})",
            text(&v["stopped"])
        ));
    }
    walk_warnings(page, &prefix, "", v);
}

fn walk_warnings(page: &mut Page, prefix: &str, path: &str, v: &Value) {
    let Some(map) = v.as_object() else {
        if let Some(a) = v.as_array() {
            for (i, x) in a.iter().enumerate() {
                walk_warnings(page, prefix, &format!("{path}[{i}]"), x);
            }
        }
        return;
    };
    for (k, x) in map {
        let here = if path.is_empty() {
            k.clone()
        } else {
            format!("{path}.{k}")
        };
        let lower = k.to_ascii_lowercase();
        if lower.contains("warning") || lower.contains("validity") {
            let items: Vec<&Value> = match x {
                Value::Array(a) => a.iter().collect(),
                Value::Null => Vec::new(),
                other => vec![other],
            };
            for item in items {
                page.warnings
                    .push(format!("{prefix}summary.json {here}: {}", text(item)));
            }
        } else {
            walk_warnings(page, prefix, &here, x);
        }
    }
}

/// The stages `maxillo demo` writes, each in its sub-folder.
const DEMO_STAGES: &[(&str, &str)] = &[
    (
        "square-block",
        "Stage 1: the square block (the paper's Figures 1-2)",
    ),
    (
        "slab/result",
        "Stage 2: a two-layer soft-tissue slab deck through `maxillo solve`",
    ),
    (
        "ct",
        "Stage 3: synthetic head CT to skin and skull surfaces",
    ),
    (
        "patient",
        "Stage 4a: the patient model (Mesh-Matching, Figure 5)",
    ),
    (
        "surgery",
        "Stage 4b: surgery, a 5 mm mandibular advancement (Figure 6)",
    ),
    ("face", "Stage 5a: the face atlas (Figure 3)"),
    (
        "face/zygomaticus",
        "Stage 5b: the zygomaticus major pulling with 1 N (Figure 4)",
    ),
    ("airway", "Stage 6: the airway sweep (Figures 11-12)"),
];

/// A `maxillo demo` folder: one section per stage, from the sub-folders.
fn demo(page: &mut Page, dir: &Path, summary: &Value) -> Result<()> {
    page.para(&format!(
        "The whole maxillo pipeline on built-in data, in {} s. Each stage below is an output folder of its own.",
        text(&summary["wall_time_s"])
    ));
    for (sub, title) in DEMO_STAGES {
        page.raw("<hr>\n");
        page.h2(title);
        let stage = dir.join(sub);
        let path = stage.join("summary.json");
        if !path.is_file() {
            page.warnings
                .push(format!("report: the demo stage {sub} has no summary.json"));
            continue;
        }
        let s = read_json(&path)?;
        let kind = match *sub {
            "slab/result" => "solve".to_string(),
            _ => kind_of(None, &s),
        };
        page.depth = 1;
        results(page, &stage, sub, &kind, &s);
        page.depth = 0;
    }
    Ok(())
}
