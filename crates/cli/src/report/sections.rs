//! The report's sections for `solve`, `face muscle` and every other command (the general
//! part), and what they share: the folder being reported and the pictures' captions.

use std::path::Path;

use serde_json::Value;

use super::html::{num, text, Page};

/// The folder of the section and its label in captions and warnings (a demo stage's
/// sub-folder, or empty).
#[derive(Debug)]
pub struct Ctx<'a> {
    pub dir: &'a Path,
    pub label: &'a str,
}

impl Ctx<'_> {
    /// A file's name as captions and warnings show it.
    pub fn name(&self, file: &str) -> String {
        if self.label.is_empty() {
            file.to_string()
        } else {
            format!("{}/{file}", self.label)
        }
    }

    /// Embeds `file` of the folder with `caption`.
    pub fn picture(&self, page: &mut Page, file: &str, caption: &str) {
        page.picture(self.dir, file, &self.name(file), caption);
    }

    /// Embeds every PNG of the folder not in `shown`, sorted by name.
    pub fn other_pictures(&self, page: &mut Page, shown: &[&str]) {
        let mut names: Vec<String> = std::fs::read_dir(self.dir)
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".png") && !n.starts_with('.') && !shown.contains(&n.as_str()))
            .collect();
        names.sort();
        for n in names {
            self.picture(
                page,
                &n,
                "as the command wrote it (title and colour bar in the picture)",
            );
        }
    }
}

/// The view of a profile picture, from the summary (`profile_view`) where recorded.
pub fn profile_view(summary: &Value) -> String {
    summary["profile_view"]
        .as_str()
        .map_or_else(|| "profile (side not recorded)".into(), str::to_string)
}

/// The top-level numbers, strings and booleans of a summary, as a facts table.
fn scalars(page: &mut Page, summary: &Value) {
    let Some(map) = summary.as_object() else {
        return;
    };
    let rows: Vec<(&str, String)> = map
        .iter()
        .filter(|(k, v)| {
            (v.is_number() || v.is_string() || v.is_boolean()) && k.as_str() != "units"
        })
        .map(|(k, v)| (k.as_str(), text(v)))
        .collect();
    if !rows.is_empty() {
        page.facts(&rows);
    }
}

/// Any other command: its summary values and all its pictures.
pub fn general(page: &mut Page, ctx: &Ctx, summary: &Value) {
    page.h2("Results");
    scalars(page, summary);
    for key in ["mesh", "quality", "sizes", "truth"] {
        if summary[key].is_object() {
            page.h3(key);
            page.object(&summary[key]);
        }
    }
    page.h3("Pictures");
    ctx.other_pictures(page, &[]);
}

/// `maxillo solve`: model size, steps, timings, largest displacement.
pub fn solve(page: &mut Page, ctx: &Ctx, s: &Value) {
    page.h2("Model");
    page.facts(&[
        ("deck", text(&s["deck"])),
        ("heading", text(&s["heading"])),
        ("nodes", text(&s["nodes"])),
        ("elements", text(&s["elements"])),
        ("elements by type", text(&s["elements_by_type"])),
        ("degrees of freedom (equations)", text(&s["dofs"])),
        ("matrix nonzeros", text(&s["nonzeros"])),
        ("solver", text(&s["solver"])),
        ("ordering", text(&s["ordering"])),
        ("threads", text(&s["threads"])),
        ("units", text(&s["units"])),
    ]);
    page.h2("Results");
    page.facts(&[
        ("completed", text(&s["completed"])),
        ("largest displacement", text(&s["max_displacement"])),
        ("at node", text(&s["max_displacement_node"])),
        ("peak memory (MB)", text(&s["peak_memory_mb"])),
        ("keywords ignored", text(&s["ignored_keywords"])),
    ]);
    page.h3("Steps");
    let rows: Vec<Vec<(String, &str)>> = s["steps"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|st| {
            let umax = st["max_displacement"].as_f64().map_or("n/a".into(), num);
            let incs = match &st["increments"] {
                Value::Array(a) => a.len().to_string(),
                Value::Null => "1".into(),
                other => text(other),
            };
            vec![
                (text(&st["name"]), ""),
                (text(&st["completed"]), ""),
                (incs, "num"),
                (umax, "num"),
            ]
        })
        .collect();
    page.table(
        &["step", "completed", "increments", "largest displacement"],
        &rows,
    );
    page.h3("Timings (s)");
    page.object(&s["time_s"]);
    ctx.other_pictures(page, &[]);
}

/// `maxillo face muscle`: the muscles, the largest displacement, the deformed face.
pub fn muscle(page: &mut Page, ctx: &Ctx, s: &Value) {
    page.h2("Muscles");
    let rows: Vec<Vec<(String, &str)>> = s["muscles"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|m| {
            vec![
                (text(&m["name"]), ""),
                (text(&m["force_n"]), "num"),
                (text(&m["activation"]), "num"),
            ]
        })
        .collect();
    page.table(&["muscle", "force (N)", "activation"], &rows);
    page.facts(&[
        ("analysis", text(&s["analysis"])),
        ("forces", text(&s["force_distribution"])),
        ("nodes", text(&s["nodes"])),
        ("elements", text(&s["elements"])),
        ("largest displacement (mm)", text(&s["max_displacement"])),
        ("at node", text(&s["max_displacement_node"])),
    ]);
    page.h2("The face before and after");
    let side = profile_view(s);
    let scale = "deformed at true scale (deformation scale 1); colour: displacement magnitude |u| in mm, colour bar in the picture";
    ctx.picture(page, "before_front.png", "before, front view");
    ctx.picture(
        page,
        "after_front.png",
        &format!("after, front view; {scale}"),
    );
    ctx.picture(page, "before_profile.png", &format!("before, {side}"));
    ctx.picture(
        page,
        "after_profile.png",
        &format!("after, {side}; {scale}"),
    );
    if let Some(marks) = s["landmarks"].as_object() {
        page.h3("Landmarks (mm)");
        let rows: Vec<Vec<(String, &str)>> = marks
            .iter()
            .map(|(name, m)| {
                vec![
                    (name.clone(), ""),
                    (text(&m["position"]), ""),
                    (text(&m["displacement"]), ""),
                    (text(&m["magnitude"]), "num"),
                ]
            })
            .collect();
        page.table(&["landmark", "position", "displacement", "|u|"], &rows);
    }
    page.h3("Solver");
    page.object(&s["solver"]);
    ctx.other_pictures(
        page,
        &[
            "before_front.png",
            "after_front.png",
            "before_profile.png",
            "after_profile.png",
        ],
    );
}
