//! The planner page in headless Chromium: it loads, the mandible moves 5 mm by query
//! parameter, the face on screen changes, the page's landmarks equal the API's, its update
//! (median of 9) takes under 50 ms and its full solve button answers; on a `face planner
//! --sliding` folder it shows the server's contact prediction once the sliders rest.
//! Skipped where Chromium is absent; under CI=true that fails.

mod serve_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;
use serve_support::{post, same_landmarks, sliding_planner_dir, start, start_on};

fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser"].iter().find_map(|name| {
        let out = Command::new("which").arg(name).output().ok()?;
        let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
        (out.status.success() && !path.is_empty()).then(|| PathBuf::from(path))
    });
    found.or_else(|| Some(PathBuf::from("/usr/bin/chromium")).filter(|p| p.is_file()))
}

/// The page's own account of its last update (`#prediction-json`) in a dumped DOM.
fn page_prediction(dom: &str) -> Value {
    let start = dom
        .find("<pre id=\"prediction-json\"")
        .expect("the page's prediction");
    let text = &dom[start..];
    let text = &text[text.find('>').unwrap() + 1..text.find("</pre>").unwrap()];
    serde_json::from_str(
        &text
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&"),
    )
    .unwrap()
}

/// Runs headless Chromium on `url` with the flags `what` (`--screenshot=...`, `--dump-dom`);
/// its standard output.
fn headless(chromium: &Path, dir: &Path, what: &[&str], url: &str) -> String {
    let profile = tempfile::tempdir_in(dir).unwrap();
    let stdout = dir.join(format!(
        "stdout-{}",
        profile.path().file_name().unwrap().to_string_lossy()
    ));
    let mut child = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
        ])
        .args([
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
        ])
        .args([
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--window-size=1200,800",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(what)
        .arg(url)
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish {what:?} {url} in 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    std::fs::read_to_string(&stdout).unwrap_or_default()
}

/// The face region of a screenshot: the middle of the drawing, left of the 440 px panel.
fn face_pixels(path: &Path) -> Vec<[u8; 3]> {
    let img = image::open(path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1200, 800), "{}", path.display());
    let mut v = Vec::new();
    for y in 100..680 {
        for x in 80..680 {
            let q = img.get_pixel(x, y).0;
            v.push(q);
        }
    }
    v
}

#[test]
fn the_page_moves_the_face_in_a_browser() {
    let Some(chromium) = chromium() else {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true: chromium is missing (apt-get install chromium)"
        );
        println!("skipped: no chromium on this machine (apt-get install chromium)");
        return;
    };
    let server = start();
    let tmp = tempfile::tempdir().unwrap();
    let url = format!("http://127.0.0.1:{}/", server.port);
    let (still, moved) = (tmp.path().join("0mm.png"), tmp.path().join("5mm.png"));
    headless(
        &chromium,
        tmp.path(),
        &[&format!("--screenshot={}", still.display())],
        &url,
    );
    headless(
        &chromium,
        tmp.path(),
        &[&format!("--screenshot={}", moved.display())],
        &format!("{url}?mandible.advance=5"),
    );
    let (a, b) = (face_pixels(&still), face_pixels(&moved));
    let face = a.iter().filter(|q| q.iter().any(|&c| c > 60)).count();
    assert!(
        face > a.len() / 5,
        "the face covers {face} of {} pixels",
        a.len()
    );
    let changed = a
        .iter()
        .zip(&b)
        .filter(|(p, q)| (0..3).any(|k| p[k].abs_diff(q[k]) > 24))
        .count();
    println!(
        "pixels changed by the 5 mm advancement: {changed} of {}",
        a.len()
    );
    assert!(
        changed > a.len() / 20,
        "{changed} of {} pixels changed",
        a.len()
    );

    let dom = headless(
        &chromium,
        tmp.path(),
        &["--dump-dom"],
        &format!("{url}?mandible.advance=5&repeat=8"),
    );
    let page = page_prediction(&dom);
    assert_eq!(page["webgl"], true, "WebGL in headless Chromium");
    let ms = page["update_ms"].as_f64().unwrap();
    println!(
        "the page's update after a slider move: median {ms:.1} ms of {}",
        page["update_ms_each"]
    );
    assert!(ms < 50.0, "update {ms} ms");
    let api = post(
        &server,
        "/api/predict",
        "[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n",
    )
    .json();
    same_landmarks(&page["landmarks"], &api["landmarks"], 1e-9);
    // The full solve button (?solve=1), its answer waited for in virtual time.
    let dom = headless(
        &chromium,
        tmp.path(),
        &["--virtual-time-budget=60000", "--dump-dom"],
        &format!("{url}?mandible.advance=5&solve=1"),
    );
    let summary = dom
        .split("id=\"solve-summary\">")
        .nth(1)
        .and_then(|s| s.split('<').next())
        .unwrap_or("");
    println!("the page's full solve: {summary}");
    assert!(
        summary.starts_with("largest on the skin"),
        "the full solve on the page: {summary:?}"
    );
    // With the mucosa sliding the page shows the server's contact prediction once the
    // sliders rest: the landmarks of `/api/predict`, which slides.
    let sliding = start_on(sliding_planner_dir(), &[]);
    let dom = headless(
        &chromium,
        tmp.path(),
        &["--virtual-time-budget=10000", "--dump-dom"],
        &format!("http://127.0.0.1:{}/?mandible.advance=5", sliding.port),
    );
    let page = page_prediction(&dom);
    let contact = dom
        .split("id=\"contact\" role=\"status\">")
        .nth(1)
        .and_then(|s| s.split('<').next())
        .unwrap_or("");
    let check = dom
        .split("id=\"check\" class=\"warning\" role=\"status\">")
        .nth(1)
        .and_then(|s| s.split('<').next())
        .unwrap_or("");
    println!("the sliding page: {contact} {check}");
    assert_eq!(page["sliding"], true, "{contact:?} {check:?}");
    assert!(
        contact.starts_with("mucosa sliding: contact solved"),
        "{contact:?}"
    );
    let api = post(
        &sliding,
        "/api/predict",
        "[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n",
    )
    .json();
    assert_eq!(api["sliding"], true);
    same_landmarks(&page["landmarks"], &api["landmarks"], 1e-9);
}
