//! `report.html` through the binary: `--report` on `face osteotomy`, `maxillo report DIR` on
//! `airway simulate` and `solve` folders, and bad input. Each page must parse without a
//! single HTML error, load nothing from elsewhere, embed only pictures that decode as PNG,
//! and (for the surgery) show landmarks.csv row by row.

use std::path::Path;
use std::process::{Command, Output};

use base64::Engine;
use html5ever::driver::ParseOpts;
use html5ever::tendril::TendrilSink;
use html5ever::tokenizer::TokenizerOpts;
use html5ever::tree_builder::TreeBuilderOpts;
use markup5ever_rcdom::{Handle, NodeData, RcDom};
use sha2::{Digest, Sha256};

fn maxillo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_maxillo"))
        .args(args)
        .output()
        .expect("the maxillo binary runs")
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 temp path")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// An element's attribute.
fn attr(node: &Handle, name: &str) -> Option<String> {
    match &node.data {
        NodeData::Element { attrs, .. } => attrs
            .borrow()
            .iter()
            .find(|a| &*a.name.local == name)
            .map(|a| a.value.to_string()),
        _ => None,
    }
}

fn tag(node: &Handle) -> Option<String> {
    match &node.data {
        NodeData::Element { name, .. } => Some(name.local.to_string()),
        _ => None,
    }
}

/// Every element of the tree, depth first.
fn elements(node: &Handle, out: &mut Vec<Handle>) {
    if tag(node).is_some() {
        out.push(node.clone());
    }
    for c in node.children.borrow().iter() {
        elements(c, out);
    }
}

/// The text under a node.
fn text_of(node: &Handle) -> String {
    let mut s = String::new();
    if let NodeData::Text { contents } = &node.data {
        s.push_str(&contents.borrow());
    }
    for c in node.children.borrow().iter() {
        s.push_str(&text_of(c));
    }
    s
}

/// Parses the page strictly and checks what every report must hold; returns the DOM (kept
/// alive by the caller: dropping it empties its nodes) and the page.
fn check_page(path: &Path) -> (RcDom, String) {
    let html = std::fs::read_to_string(path).expect("report.html is written and UTF-8");
    assert!(
        html.starts_with("<!DOCTYPE html>"),
        "no <!DOCTYPE html>: {}",
        &html[..40.min(html.len())]
    );
    let opts = ParseOpts {
        tokenizer: TokenizerOpts {
            exact_errors: true,
            ..Default::default()
        },
        tree_builder: TreeBuilderOpts {
            exact_errors: true,
            ..Default::default()
        },
    };
    let dom = html5ever::parse_document(RcDom::default(), opts).one(html.as_str());
    assert!(
        dom.errors.borrow().is_empty(),
        "HTML parse errors: {:?}",
        dom.errors.borrow()
    );
    let lower = html.to_ascii_lowercase();
    for bad in [
        "http:",
        "https:",
        "src=\"//",
        "href=\"//",
        "<link",
        "<script",
        "<iframe",
        "url(",
    ] {
        assert!(!lower.contains(bad), "{bad} in {}", path.display());
    }
    for el in &all(&dom) {
        if let Some(href) = attr(el, "href") {
            assert!(href.starts_with('#'), "href {href}");
        }
        let Some(src) = attr(el, "src") else { continue };
        let data = src
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| panic!("src is not an embedded PNG: {}", &src[..40.min(src.len())]));
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(data)
            .expect("the picture base64-decodes");
        image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
            .expect("the picture decodes as PNG");
    }
    (dom, html)
}

fn all(dom: &RcDom) -> Vec<Handle> {
    let mut v = Vec::new();
    elements(&dom.document, &mut v);
    v
}

fn pictures(all: &[Handle]) -> usize {
    all.iter()
        .filter(|e| tag(e).as_deref() == Some("img"))
        .count()
}

/// The rows of the table inside `<div id="landmarks">`, header first.
fn landmark_table(all: &[Handle]) -> Vec<Vec<String>> {
    let div = all
        .iter()
        .find(|e| attr(e, "id").as_deref() == Some("landmarks"))
        .expect("a landmark table");
    let mut inner = Vec::new();
    elements(div, &mut inner);
    inner
        .iter()
        .filter(|e| tag(e).as_deref() == Some("tr"))
        .map(|tr| {
            tr.children
                .borrow()
                .iter()
                .filter(|c| matches!(tag(c).as_deref(), Some("td" | "th")))
                .map(text_of)
                .collect()
        })
        .collect()
}

#[test]
fn osteotomy_with_report_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("plan.toml");
    let plan_text = "[[move]]\nsegment = \"mandible\"\nadvance = 5\n";
    std::fs::write(&plan, plan_text).unwrap();
    let out = tmp.path().join("surgery");
    let o = maxillo(&[
        "face",
        "osteotomy",
        "--plan",
        p(&plan),
        "--out",
        p(&out),
        "--report",
    ]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("report.html in a browser"));
    let (dom, html) = check_page(&out.join("report.html"));
    let all = all(&dom);
    // The landmark table is landmarks.csv, row by row and value by value.
    let csv = std::fs::read_to_string(out.join("landmarks.csv")).unwrap();
    let want: Vec<Vec<String>> = csv
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert!(want.len() > 10);
    assert_eq!(landmark_table(&all), want);
    // The ratios against their ranges, the pictures (4 maps and the profile), the run.
    assert!(html.contains("Pg&#39;/Pg") && html.contains("class=\"inside\""));
    assert_eq!(pictures(&all), 5);
    assert!(html.contains("front view") && html.contains("from the patient&#39;s right"));
    assert!(html.contains("deformation scale 1"));
    let sha = format!("{:x}", Sha256::digest(plan_text.as_bytes()));
    assert!(html.contains(&sha), "the plan's SHA-256");
    assert!(html.contains("face osteotomy") && html.contains(env!("CARGO_PKG_VERSION")));
    assert!(html.contains("(UTC)") && html.contains("mm, N, MPa"));
    // Warnings in one place: the summary's are all shown.
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for w in summary["warnings"].as_array().unwrap() {
        let w = w.as_str().unwrap().replace('\'', "&#39;");
        assert!(html.contains(&w), "warning {w}");
    }
    let run: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["command"], "face osteotomy");
    assert_eq!(run["inputs"][0]["sha256"], sha.as_str());
}

#[test]
fn report_on_an_airway_simulate_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("airway");
    ok(&maxillo(&[
        "airway",
        "simulate",
        "--cpap",
        "600",
        "--out",
        p(&out),
    ]));
    assert!(!out.join("report.html").exists());
    ok(&maxillo(&["report", p(&out)]));
    let (dom, html) = check_page(&out.join("report.html"));
    assert_eq!(pictures(&all(&dom)), 3);
    assert!(html.contains("flow-limitation index") && html.contains("CPAP"));
    assert!(html.contains("4 ..= 20 cmH2O") && html.contains("airway simulate"));
    // A picture gone: the report still comes, and says so among the warnings.
    std::fs::remove_file(out.join("flow.png")).unwrap();
    ok(&maxillo(&["report", p(&out)]));
    let (dom, html) = check_page(&out.join("report.html"));
    assert_eq!(pictures(&all(&dom)), 2);
    assert!(html.contains("report: the picture flow.png is missing"));
}

const DECK: &str = "*HEADING\nsix-element bar\n*NODE, NSET=NALL\n\
    1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 1, 1, 0\n5, 0, 0, 1\n6, 1, 0, 1\n7, 0, 1, 1\n8, 1, 1, 1\n\
    *ELEMENT, TYPE=C3D8, ELSET=EALL\n1, 1, 2, 4, 3, 5, 6, 8, 7\n\
    *NSET, NSET=FIX\n1, 3, 5, 7\n*NSET, NSET=TIP\n2, 4, 6, 8\n\
    *MATERIAL, NAME=M\n*ELASTIC\n1.0, 0.3\n\
    *SOLID SECTION, ELSET=EALL, MATERIAL=M\n*BOUNDARY\nFIX, 1, 3\n\
    *STEP\n*STATIC\n*BOUNDARY\nTIP, 1, 1, 0.01\n*END STEP\n";

#[test]
fn report_on_a_solve_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let deck = tmp.path().join("bar.inp");
    std::fs::write(&deck, DECK).unwrap();
    let out = tmp.path().join("solved");
    ok(&maxillo(&["solve", p(&deck), "--out", p(&out)]));
    ok(&maxillo(&["report", p(&out)]));
    let (_, html) = check_page(&out.join("report.html"));
    let sha = format!("{:x}", Sha256::digest(DECK.as_bytes()));
    assert!(html.contains(&sha), "the deck's SHA-256");
    assert!(html.contains("maxillo report: solve") && html.contains("Steps"));
    assert!(html.contains("degrees of freedom") && html.contains("largest displacement"));
    assert!(html.contains("Timings"));
}

#[test]
fn bad_folders_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("missing");
    let o = maxillo(&["report", p(&missing)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing: no such folder"));
    assert!(!missing.exists());

    let file = tmp.path().join("file.txt");
    std::fs::write(&file, "not a folder").unwrap();
    let o = maxillo(&["report", p(&file)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("file.txt is a file"));

    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let o = maxillo(&["report", p(&empty)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("summary.json is missing"));
    assert_eq!(std::fs::read_dir(&empty).unwrap().count(), 0);

    let corrupt = tmp.path().join("corrupt");
    std::fs::create_dir(&corrupt).unwrap();
    std::fs::write(corrupt.join("summary.json"), "{\"deck\": ").unwrap();
    let o = maxillo(&["report", p(&corrupt)]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("summary.json is not valid JSON"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!corrupt.join("report.html").exists());

    // A good summary with a corrupt run.json: the error names run.json.
    std::fs::write(corrupt.join("summary.json"), "{\"warnings\": [\"w1\"]}").unwrap();
    std::fs::write(corrupt.join("run.json"), "[1,").unwrap();
    let o = maxillo(&["report", p(&corrupt)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("run.json is not valid JSON"));
    assert!(!corrupt.join("report.html").exists());

    // Without run.json the report still works and says the command is unknown.
    std::fs::remove_file(corrupt.join("run.json")).unwrap();
    ok(&maxillo(&["report", p(&corrupt)]));
    let (_, html) = check_page(&corrupt.join("report.html"));
    assert!(html.contains("unknown") && html.contains("w1"));

    // --report on a command with no output folder is refused before any work.
    let o = maxillo(&["ct", "phantom", "--report"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--report"));
}

#[test]
fn the_strict_parser_catches_bad_html() {
    let dom = html5ever::parse_document(RcDom::default(), ParseOpts::default())
        .one("<html><body><p>unclosed <b>bold</p></div>");
    assert!(!dom.errors.borrow().is_empty());
}

#[test]
fn muscle_sweep_and_pcrit_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let muscle = tmp.path().join("muscle");
    ok(&maxillo(&[
        "face",
        "muscle",
        "--muscle",
        "zygomaticus-major-left",
        "--force",
        "1",
        "--out",
        p(&muscle),
        "--report",
    ]));
    let (dom, html) = check_page(&muscle.join("report.html"));
    assert_eq!(pictures(&all(&dom)), 4);
    assert!(html.contains("from the patient&#39;s left") && html.contains("deformation scale 1"));
    assert!(
        html.contains("small-strain theory"),
        "the summary's warnings"
    );

    let sweep = tmp.path().join("sweep");
    let args = ["airway", "sweep", "--pmax", "200,800", "--young", "10000"];
    ok(&maxillo(
        &[&args[..], &["--out", p(&sweep), "--report"]].concat(),
    ));
    let (dom, html) = check_page(&sweep.join("report.html"));
    assert_eq!(pictures(&all(&dom)), 2);
    assert!(html.contains("FLI") && html.contains("airway sweep"));

    let pcrit = tmp.path().join("pcrit");
    ok(&maxillo(&["airway", "pcrit", "--out", p(&pcrit)]));
    ok(&maxillo(&["report", p(&pcrit)]));
    let (_, html) = check_page(&pcrit.join("report.html"));
    assert!(html.contains("Pcrit") && html.contains("obstructive sleep apnea"));
    assert!(html.contains("clinical CPAP 4 ..= 20 cmH2O"));
}

/// The whole demo (about 20 s): one page with a section per stage, the patient model's
/// quality histogram among them; no path names a temporary folder.
#[test]
fn the_demo_writes_one_report_for_every_stage() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo-out");
    let o = maxillo(&["demo", "--out", p(&out)]);
    ok(&o);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("report.html in a browser"));
    assert!(
        stderr.contains("planner: maxillo serve --model"),
        "{stderr}"
    );
    let (dom, html) = check_page(&out.join("report.html"));
    assert!(pictures(&all(&dom)) >= 20);
    for stage in [
        "Stage 1", "Stage 2", "Stage 3", "Stage 4a", "Stage 4b", "Stage 6",
    ] {
        assert!(html.contains(stage), "{stage}");
    }
    assert!(html.contains("scaled Jacobian of each element"));
    assert!(html.contains("Distance to the CT surfaces"));
    assert!(
        !html.contains("report: the picture"),
        "a picture is missing"
    );
    assert!(!html.contains("maxillo-partial"), "a staging path is shown");
}
