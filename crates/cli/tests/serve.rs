//! `maxillo serve` end to end over HTTP: the server started on a `face planner` folder of the
//! generic atlas. Its prediction equals `face osteotomy --response` (displacements and
//! landmarks to 1e-9, the skin STL byte for byte), its full solve `face osteotomy
//! --nonlinear`; bad plans are 400 with a message; traversal, oversized bodies, unknown
//! routes, other hosts and origins are refused; it listens on 127.0.0.1 only; bad flags exit
//! 2 with a message. The page in a browser: `serve_browser.rs`.

mod serve_support;

use std::net::{IpAddr, SocketAddr, TcpStream};
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use serde_json::Value;
use serve_support::{
    close, floats, get, http, http_with, p, planner_dir, post, same_landmarks, sliding_planner_dir,
    start, start_on, BIN,
};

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

/// `face osteotomy ARGS --out OUT`, which must succeed; its summary.
fn osteotomy(args: &[&str], out: &Path) -> Value {
    let run = Command::new(BIN)
        .args(["face", "osteotomy"])
        .args(args)
        .args(["--out", p(out)])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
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
    same_landmarks(&api["landmarks"], &summary["landmarks"], 1e-9);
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
    assert_eq!(model["tissue"], summary["tissue"]);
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
    let summary = osteotomy(&["--nonlinear", "--plan", p(&file)], &tmp.path().join("nl"));
    same_landmarks(&s["landmarks"], &summary["landmarks"], 1e-9);
}

/// `serve --sliding` (on a `face planner --sliding` folder): the full solve keeps the
/// mucosa out of the advanced upper teeth (contact in large deformation), where without it
/// the lips lie 2.9 mm inside them.
#[test]
fn full_solve_with_sliding_mucosa() {
    let plan = "[[move]]\nsegment = \"maxilla\"\nadvance = 5.0\n";
    let mut depth = Vec::new();
    for extra in [&[][..], &["--sliding"][..]] {
        let dir = if extra.is_empty() {
            planner_dir()
        } else {
            sliding_planner_dir()
        };
        let server = start_on(dir, extra);
        let a = post(&server, "/api/solve", plan);
        assert_eq!(a.status, 200, "{}", a.text());
        let s = a.json();
        assert_eq!(s["solver"]["sliding"], !extra.is_empty());
        assert!(s["analysis"]
            .as_str()
            .unwrap()
            .contains(if extra.is_empty() {
                "(no contact)"
            } else {
                "(contact)"
            }));
        depth.push(s["solver"]["max_penetration_mm"].as_f64().unwrap());
    }
    println!(
        "full solve, 5 mm Le Fort I: penetration free {:.3} mm, sliding {:.3} mm",
        depth[0], depth[1]
    );
    assert!(depth[0] > 1.0 && depth[1] <= 0.1, "{depth:?}");
}

/// `POST /api/check` (what the page asks after each move) and `/api/predict` say when the
/// fast prediction, linear with the mucosa free, puts soft tissue inside the moved teeth,
/// with the depth `face osteotomy --response` reports.
#[test]
fn the_fast_prediction_warns_of_tissue_inside_the_teeth() {
    let server = start();
    let plan = "[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n";
    let c = post(&server, "/api/check", plan).json();
    let depth = c["max_penetration_mm"].as_f64().unwrap();
    assert!(depth > 0.5, "{depth}");
    assert!(
        c["warnings"][0].as_str().unwrap().contains("--sliding"),
        "{c}"
    );
    assert_eq!(c["clinical_check"].as_array().unwrap().len(), 5);
    let predicted = post(&server, "/api/predict", plan).json();
    assert_eq!(predicted["max_penetration_mm"], c["max_penetration_mm"]);
    let tmp = tempfile::tempdir().unwrap();
    let summary = osteotomy(
        &["--advance-mandible", "5", "--response", p(planner_dir())],
        &tmp.path().join("fast"),
    );
    close(
        &[depth],
        &[summary["solver"]["max_penetration_mm"].as_f64().unwrap()],
        1e-9,
        "penetration",
    );
    // nothing moved, nothing to warn of
    let still = post(&server, "/api/check", "[[move]]\nsegment = \"mandible\"\n").json();
    assert_eq!(still["max_penetration_mm"], 0.0);
    assert!(still["warnings"].as_array().unwrap().is_empty());
}

/// On a `face planner --sliding` folder the fast prediction slides: `/api/check` and
/// `/api/predict` keep the mucosa out of the moved teeth and equal `face osteotomy
/// --sliding`'s linear solve at every landmark to 1e-8 mm; `/api/check` also gives the
/// page the displacements at its vertices. `--sliding` on a folder solved with the mucosa
/// free is refused.
#[test]
fn the_sliding_fast_prediction_keeps_the_mucosa_out() {
    let server = start_on(sliding_planner_dir(), &[]);
    let model = get(&server, "/api/model").json();
    assert_eq!(model["sliding"], true);
    let plan = "[[move]]\nsegment = \"mandible\"\nadvance = 5.0\n";
    let c = post(&server, "/api/check", plan).json();
    assert_eq!(c["sliding"], true);
    assert!(c["max_penetration_mm"].as_f64().unwrap() <= 0.1, "{c}");
    assert!(c["warnings"].as_array().unwrap().is_empty(), "{c}");
    assert_eq!(
        c["vertex_displacements_mm"].as_array().unwrap().len(),
        model["positions"].as_array().unwrap().len()
    );
    let predicted = post(&server, "/api/predict", plan).json();
    assert_eq!(predicted["sliding"], true);
    let tmp = tempfile::tempdir().unwrap();
    let full = osteotomy(
        &["--advance-mandible", "5", "--sliding"],
        &tmp.path().join("full"),
    );
    assert_eq!(
        predicted["contact_iterations"],
        full["solver"]["contact_iterations"]
    );
    same_landmarks(&predicted["landmarks"], &full["landmarks"], 1e-8);
    drop(server);
    let out = Command::new(BIN)
        .args([
            "serve",
            "--model",
            p(planner_dir()),
            "--sliding",
            "--port",
            "0",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("face planner --sliding"), "{err}");
}

#[test]
fn bad_flags_exit_2_with_a_message() {
    let tmp = tempfile::tempdir().unwrap();
    let taken = std::net::TcpListener::bind(("127.0.0.1", 0)).unwrap();
    let port = taken.local_addr().unwrap().port().to_string();
    let missing = tmp.path().join("missing");
    let cases: [(Vec<&str>, &str); 3] = [
        (vec!["--model", p(&missing)], "no such folder or file"),
        (vec!["--model", p(tmp.path())], "neither response.json"),
        (
            vec!["--model", p(planner_dir()), "--port", &port],
            "cannot listen",
        ),
    ];
    for (args, said) in cases {
        let out = Command::new(BIN).arg("serve").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: {err}");
    }
}
