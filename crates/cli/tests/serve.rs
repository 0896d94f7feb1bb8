//! `maxillo serve` end to end: the server started on a `face planner` folder of the generic
//! atlas, spoken to over HTTP by hand. Its prediction equals `face osteotomy --response`
//! (displacements and landmarks to 1e-9, the skin STL byte for byte); bad plans are 400 with
//! a message; traversal, oversized bodies, unknown routes, other hosts and origins are
//! refused; it listens on 127.0.0.1 only. The browser test loads the page in headless
//! Chromium, moves the mandible 5 mm by query parameter, and checks that the face changed on
//! screen, that the page's landmarks equal the API's, that the page's update (median of 9)
//! took under 50 ms and that its full solve button answers (skipped where Chromium is absent,
//! failed then under CI=true).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_maxillo");

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// One `face planner` folder of the default atlas for every test of this file (under
/// cargo's scratch folder for tests).
fn planner_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("serve-planner-{}", std::process::id()));
        let out = Command::new(BIN)
            .args(["face", "planner", "--out", p(&dir)])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        dir
    })
}

/// A running `maxillo serve`, killed when dropped (also when an assert fails).
struct Server {
    child: Child,
    port: u16,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn start() -> Server {
    let child = Command::new(BIN)
        .args(["serve", "--model", p(planner_dir()), "--port", "0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut server = Server { child, port: 0 };
    let mut line = String::new();
    let stdout = server.child.stdout.take().unwrap();
    BufReader::new(stdout).read_line(&mut line).unwrap();
    let url = line
        .split_whitespace()
        .find(|w| w.starts_with("http://"))
        .unwrap_or_else(|| panic!("no URL in {line:?}"));
    let port = url
        .trim_start_matches("http://127.0.0.1:")
        .trim_end_matches('/');
    server.port = port.parse().unwrap_or_else(|_| panic!("no port in {url}"));
    server
}

/// An HTTP answer: status, headers (lower-case names), body.
struct Answer {
    status: u16,
    headers: String,
    body: Vec<u8>,
}

impl Answer {
    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("{e}: not JSON: {}", self.text()))
    }
}

/// One HTTP/1.1 request (raw target, so that nothing normalises the path), connection
/// closed after it.
fn http(port: u16, method: &str, target: &str, host: &str, body: &[u8]) -> Answer {
    http_with(port, method, target, &format!("Host: {host}\r\n"), body)
}

/// As [`http`], with the header lines `headers` (each ending in CRLF).
fn http_with(port: u16, method: &str, target: &str, headers: &str, body: &[u8]) -> Answer {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
    let head = format!(
        "{method} {target} HTTP/1.1\r\n{headers}Connection: close\r\nContent-Type: application/toml\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    // A refused body may be cut short by the server: what it answered is still read.
    let _ = s.write_all(head.as_bytes()).and_then(|_| s.write_all(body));
    let mut raw = Vec::new();
    let _ = s.read_to_end(&mut raw);
    let split = raw
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .unwrap_or_else(|| panic!("no HTTP answer to {method} {target}: {raw:?}"));
    let headers = String::from_utf8_lossy(&raw[..split]).to_lowercase();
    let status = headers.split_whitespace().nth(1).unwrap().parse().unwrap();
    let mut body = raw[split + 4..].to_vec();
    if headers.contains("transfer-encoding: chunked") {
        body = dechunk(&body);
    }
    Answer {
        status,
        headers,
        body,
    }
}

fn dechunk(mut b: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    while let Some(end) = b.windows(2).position(|w| w == b"\r\n") {
        let size =
            usize::from_str_radix(std::str::from_utf8(&b[..end]).unwrap().trim(), 16).unwrap();
        if size == 0 {
            break;
        }
        out.extend_from_slice(&b[end + 2..end + 2 + size]);
        b = &b[end + 4 + size..];
    }
    out
}

fn post(s: &Server, route: &str, body: &str) -> Answer {
    http(
        s.port,
        "POST",
        route,
        &format!("127.0.0.1:{}", s.port),
        body.as_bytes(),
    )
}

fn get(s: &Server, target: &str) -> Answer {
    http(s.port, "GET", target, &format!("127.0.0.1:{}", s.port), b"")
}

/// A plan moving all three segments, rotations about default and landmark pivots.
const PLAN: &str = r#"
[[move]]
segment = "mandible"
advance = 5.0
pitch = 3.0
left = -0.5

[[move]]
segment = "maxilla"
advance = 2.0
up = 1.5
yaw = 1.0

[[move]]
segment = "chin"
advance = 2.5
roll = -2.0
pivot = "Pg"
"#;

/// The `displacement_mm` array of an ascii VTU.
fn vtu_displacements(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text.find("Name=\"displacement_mm\"").unwrap();
    let data = &text[start..];
    let data = &data[data.find('>').unwrap() + 1..data.find("</DataArray>").unwrap()];
    data.split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol, "{what}[{k}]: {x} vs {y}");
    }
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn prediction_equals_face_osteotomy_response() {
    let server = start();
    let tmp = tempfile::tempdir().unwrap();
    let plan = tmp.path().join("plan.toml");
    std::fs::write(&plan, PLAN).unwrap();
    let out = tmp.path().join("osteotomy");
    let run = Command::new(BIN)
        .args([
            "--vtu",
            "ascii",
            "face",
            "osteotomy",
            "--response",
            p(planner_dir()),
        ])
        .args(["--plan", p(&plan), "--out", p(&out)])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );

    let a = post(&server, "/api/predict", PLAN);
    assert_eq!(a.status, 200, "{}", a.text());
    let api = a.json();
    close(
        &floats(&api["displacements_mm"]),
        &vtu_displacements(&out.join("predicted.vtu")),
        1e-9,
        "displacement",
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let (ours, theirs) = (
        api["landmarks"].as_array().unwrap(),
        summary["landmarks"].as_array().unwrap(),
    );
    assert_eq!(ours.len(), theirs.len());
    assert!(ours.len() >= 14, "{} landmarks", ours.len());
    for (l, m) in ours.iter().zip(theirs) {
        assert_eq!(l["name"], m["name"]);
        close(
            &floats(&l["displacement"]),
            &floats(&m["displacement"]),
            1e-9,
            l["name"].as_str().unwrap(),
        );
    }
    let csv = std::fs::read_to_string(out.join("landmarks.csv")).unwrap();
    for (row, l) in csv.lines().skip(1).zip(ours) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[0], l["name"].as_str().unwrap());
        let d: Vec<f64> = f[5..8].iter().map(|x| x.parse().unwrap()).collect();
        close(&d, &floats(&l["displacement"]), 6e-5, f[0]);
    }
    for (r, q) in api["clinical_check"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["clinical_check"].as_array().unwrap())
    {
        assert_eq!(r["ratio"], q["ratio"]);
        assert_eq!(r["inside"], q["inside"]);
    }

    let stl = post(&server, "/api/skin.stl", PLAN);
    assert_eq!(stl.status, 200);
    assert!(
        stl.headers.contains("content-disposition: attachment"),
        "{}",
        stl.headers
    );
    assert!(
        stl.body == std::fs::read(out.join("skin_after.stl")).unwrap(),
        "the STL differs from skin_after.stl"
    );

    let saved = post(&server, "/api/plan.toml", PLAN);
    assert_eq!((saved.status, saved.text().as_str()), (200, PLAN));
    let model = get(&server, "/api/model").json();
    assert_eq!(
        floats(&model["responses"][0]).len(),
        floats(&model["positions"]).len()
    );
}

#[test]
fn bad_plans_are_400_with_a_message() {
    let server = start();
    let cases: [(&str, &str); 10] = [
        ("[[move]]\nsegment = \"jaw\"\n", "unknown segment"),
        (
            "[[move]]\nsegment = \"mandible\"\nforward = 2.0\n",
            "forward",
        ),
        (
            "[[move]]\nsegment = \"mandible\"\nadvance = nan\n",
            "not a finite number",
        ),
        (
            "[[move]]\nsegment = \"mandible\"\nadvance = 60.0\n",
            "beyond the 25 mm",
        ),
        (
            "[[move]]\nsegment = \"chin\"\npitch = 5.0\npivot = \"XX\"\n",
            "no landmark",
        ),
        (
            "[[move]]\nsegment = \"chin\"\npivot = [1.0, 2.0]\n",
            "pivot",
        ),
        (
            "[[move]]\nsegment = \"maxilla\"\n[[move]]\nsegment = \"maxilla\"\n",
            "moved twice",
        ),
        ("", "moves nothing"),
        ("this is not toml", "line 1"),
        (
            "[[move]]\nsegment = \"mandible\"\nup = -inf\n",
            "not a finite number",
        ),
    ];
    for route in [
        "/api/predict",
        "/api/solve",
        "/api/skin.stl",
        "/api/plan.toml",
    ] {
        for (plan, said) in cases {
            let a = post(&server, route, plan);
            assert_eq!(a.status, 400, "{route} {plan:?}: {}", a.text());
            let message = a.json()["error"].as_str().unwrap_or("").to_string();
            assert!(message.contains(said), "{route} {plan:?}: {message}");
        }
    }
    let a = http(
        server.port,
        "POST",
        "/api/predict",
        &format!("127.0.0.1:{}", server.port),
        b"\xff\xfe[[move]]",
    );
    assert_eq!(a.status, 400, "{}", a.text());
    assert!(a.json()["error"].as_str().unwrap().contains("UTF-8"));
    assert_eq!(
        get(&server, "/").status,
        200,
        "the server survives bad plans"
    );
}

#[test]
fn traversal_oversized_bodies_unknown_routes_and_other_hosts_are_refused() {
    let server = start();
    for target in [
        "/../Cargo.toml",
        "/../../../../etc/passwd",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/planner.js/%2E%2E/%2E%2E/Cargo.toml",
        "/..%2f..%2fetc%2fpasswd",
        "/%252e%252e/etc/passwd",
        "/assets/..%5c..%5cCargo.toml",
    ] {
        let a = get(&server, target);
        assert_eq!(a.status, 400, "{target}: {}", a.text());
        assert!(a.json()["error"].as_str().unwrap().contains("traversal"));
        assert!(!a.text().contains("root:") && !a.text().contains("[package]"));
    }
    let a = get(&server, "/no/such/page");
    assert_eq!(a.status, 404);
    assert!(a.json()["error"].as_str().unwrap().contains("no such page"));
    assert_eq!(
        get(&server, "/api/predict").status,
        405,
        "GET on a POST route"
    );
    let mut big = String::from("[[move]]\nsegment = \"mandible\"\n");
    big.push_str(&"# padding\n".repeat(10_000));
    let a = post(&server, "/api/predict", &big);
    assert_eq!(a.status, 413, "a {} byte body: {}", big.len(), a.text());
    let a = http(server.port, "GET", "/", "attacker.example:80", b"");
    assert_eq!(a.status, 421, "a request for another host: {}", a.text());
    let plan = b"[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n";
    let host = format!("Host: 127.0.0.1:{}\r\n", server.port);
    let other = format!("{host}Origin: http://attacker.example\r\n");
    let a = http_with(server.port, "POST", "/api/solve", &other, plan);
    assert_eq!(a.status, 403, "a page of another origin: {}", a.text());
    let ours = format!("{host}Origin: http://127.0.0.1:{}\r\n", server.port);
    assert_eq!(
        http_with(server.port, "POST", "/api/predict", &ours, plan).status,
        200
    );
    let index = get(&server, "/");
    assert_eq!(index.status, 200);
    assert!(index.headers.contains("x-content-type-options: nosniff"));
    assert!(index
        .headers
        .contains("content-security-policy: default-src 'none'"));
    assert!(
        !index.text().contains("http://") && !index.text().contains("https://"),
        "the page loads nothing from elsewhere"
    );
    for asset in ["/planner.js", "/view.js", "/planner.css", "/model.js"] {
        let a = get(&server, asset);
        assert_eq!(a.status, 200, "{asset}");
        assert!(
            !a.text().contains("https://"),
            "{asset} loads nothing from elsewhere"
        );
    }
}

/// The machine's addresses other than loopback (`ip -o addr`), with the interface index.
fn other_addresses() -> Vec<(IpAddr, u32)> {
    let Ok(out) = Command::new("ip").args(["-o", "addr"]).output() else {
        return Vec::new();
    };
    let mut v = Vec::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let index: u32 = f
            .first()
            .and_then(|i| i.trim_end_matches(':').parse().ok())
            .unwrap_or(0);
        let Some(k) = f.iter().position(|w| *w == "inet" || *w == "inet6") else {
            continue;
        };
        let Some(ip) = f
            .get(k + 1)
            .and_then(|a| a.split('/').next()?.parse::<IpAddr>().ok())
        else {
            continue;
        };
        if !ip.is_loopback() {
            v.push((ip, index));
        }
    }
    v
}

#[test]
fn listens_on_loopback_only() {
    let server = start();
    // The kernel's table: the listening socket is bound to 127.0.0.1 (0100007F).
    let tcp = std::fs::read_to_string("/proc/net/tcp").unwrap_or_default();
    let port = format!(":{:04X}", server.port);
    let listening: Vec<&str> = tcp
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() > 3 && f[1].ends_with(&port) && f[3] == "0A").then_some(f[1])
        })
        .collect();
    if !tcp.is_empty() {
        assert_eq!(
            listening,
            [format!("0100007F{port}")],
            "listening sockets on the port"
        );
    }
    let v6 = std::fs::read_to_string("/proc/net/tcp6").unwrap_or_default();
    assert!(
        !v6.lines().any(|l| l
            .split_whitespace()
            .nth(1)
            .is_some_and(|a| a.ends_with(&port))),
        "no IPv6 socket"
    );
    let others = other_addresses();
    println!("other addresses: {others:?}");
    for (ip, index) in others {
        let addr = match ip {
            IpAddr::V6(v6) => {
                SocketAddr::V6(std::net::SocketAddrV6::new(v6, server.port, 0, index))
            }
            IpAddr::V4(_) => SocketAddr::new(ip, server.port),
        };
        let c = TcpStream::connect_timeout(&addr, Duration::from_secs(2));
        assert!(c.is_err(), "the planner answers on {addr}");
    }
    assert_eq!(get(&server, "/").status, 200, "and on 127.0.0.1");
}

#[test]
fn full_solve_and_its_difference_from_the_fast_prediction() {
    let server = start();
    let plan = "[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n";
    let a = post(&server, "/api/solve", plan);
    assert_eq!(a.status, 200, "{}", a.text());
    let s = a.json();
    let d = &s["difference_from_fast"];
    let max = d["max_skin_mm"].as_f64().unwrap();
    let landmark = d["max_landmark_mm"].as_f64().unwrap();
    println!(
        "full solve minus fast, 5 mm advancement: skin {max:.3} mm, landmarks {landmark:.3} mm"
    );
    assert!(max > 0.0 && max < 1.0, "{max}");
    assert!(landmark <= max + 1e-12, "{landmark} {max}");
    assert_eq!(
        d["landmarks"].as_array().unwrap().len(),
        s["landmarks"].as_array().unwrap().len()
    );
    // The same solve as `face osteotomy --nonlinear`.
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("plan.toml");
    std::fs::write(&file, plan).unwrap();
    let out = tmp.path().join("nl");
    let run = Command::new(BIN)
        .args([
            "face",
            "osteotomy",
            "--nonlinear",
            "--plan",
            p(&file),
            "--out",
            p(&out),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for (l, m) in s["landmarks"]
        .as_array()
        .unwrap()
        .iter()
        .zip(summary["landmarks"].as_array().unwrap())
    {
        assert_eq!(l["name"], m["name"]);
        close(
            &floats(&l["displacement"]),
            &floats(&m["displacement"]),
            1e-9,
            l["name"].as_str().unwrap(),
        );
    }
}

// ---- the browser -------------------------------------------------------------------------

fn chromium() -> Option<PathBuf> {
    let found = ["chromium", "chromium-browser"].iter().find_map(|name| {
        let out = Command::new("which").arg(name).output().ok()?;
        let path = String::from_utf8_lossy(&out.stdout).trim().to_string();
        (out.status.success() && !path.is_empty()).then(|| PathBuf::from(path))
    });
    found.or_else(|| Some(PathBuf::from("/usr/bin/chromium")).filter(|p| p.is_file()))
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
    let start = dom
        .find("<pre id=\"prediction-json\"")
        .expect("the page's prediction");
    let text = &dom[start..];
    let text = &text[text.find('>').unwrap() + 1..text.find("</pre>").unwrap()];
    let page: Value = serde_json::from_str(
        &text
            .replace("&lt;", "<")
            .replace("&gt;", ">")
            .replace("&amp;", "&"),
    )
    .unwrap();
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
    let ours = page["landmarks"].as_array().unwrap();
    assert_eq!(ours.len(), api["landmarks"].as_array().unwrap().len());
    for (l, m) in ours.iter().zip(api["landmarks"].as_array().unwrap()) {
        assert_eq!(l["name"], m["name"]);
        close(
            &floats(&l["displacement"]),
            &floats(&m["displacement"]),
            1e-9,
            l["name"].as_str().unwrap(),
        );
    }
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
}
