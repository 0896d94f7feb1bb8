//! What the `maxillo serve` tests share: a `face planner` folder of the default atlas, the
//! server started on it (killed when dropped, also when an assert fails) and a small HTTP
//! client by hand.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

use serde_json::Value;

pub const BIN: &str = env!("CARGO_BIN_EXE_maxillo");

pub fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// One `face planner` folder of the default atlas for every test of a test binary (under
/// cargo's scratch folder for tests).
pub fn planner_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| planner("serve-planner", &[]))
}

/// A `face planner --sliding` folder of the generic atlas, written once per test binary.
#[allow(dead_code)]
pub fn sliding_planner_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| planner("serve-planner-sliding", &["--sliding"]))
}

fn planner(name: &str, extra: &[&str]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{}", std::process::id()));
    let out = Command::new(BIN)
        .args(["face", "planner", "--out", p(&dir)])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// A running `maxillo serve`, killed when dropped (also when an assert fails).
pub struct Server {
    child: Child,
    pub port: u16,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

pub fn start() -> Server {
    start_with(&[])
}

/// A server on the planner folder with `extra` flags.
pub fn start_with(extra: &[&str]) -> Server {
    start_on(planner_dir(), extra)
}

/// A server on the planner folder `dir` with `extra` flags.
pub fn start_on(dir: &Path, extra: &[&str]) -> Server {
    let child = Command::new(BIN)
        .args(["serve", "--model", p(dir), "--port", "0"])
        .args(extra)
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
pub struct Answer {
    pub status: u16,
    pub headers: String,
    pub body: Vec<u8>,
}

impl Answer {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("{e}: not JSON: {}", self.text()))
    }
}

/// One HTTP/1.1 request (raw target, so that nothing normalises the path), connection
/// closed after it.
pub fn http(port: u16, method: &str, target: &str, host: &str, body: &[u8]) -> Answer {
    http_with(port, method, target, &format!("Host: {host}\r\n"), body)
}

/// As [`http`], with the header lines `headers` (each ending in CRLF).
pub fn http_with(port: u16, method: &str, target: &str, headers: &str, body: &[u8]) -> Answer {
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

pub fn dechunk(mut b: &[u8]) -> Vec<u8> {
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

pub fn post(s: &Server, route: &str, body: &str) -> Answer {
    http(
        s.port,
        "POST",
        route,
        &format!("127.0.0.1:{}", s.port),
        body.as_bytes(),
    )
}

pub fn get(s: &Server, target: &str) -> Answer {
    http(s.port, "GET", target, &format!("127.0.0.1:{}", s.port), b"")
}

/// Asserts that `a` and `b` agree to `tol` everywhere.
pub fn close(a: &[f64], b: &[f64], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() <= tol, "{what}[{k}]: {x} vs {y}");
    }
}

/// Asserts that two JSON landmark lists (`[{name, displacement}, ...]`) name the same
/// landmarks in the same order and that their displacements agree to `tol` mm.
#[allow(dead_code)]
pub fn same_landmarks(a: &Value, b: &Value, tol: f64) {
    let (a, b) = (a.as_array().unwrap(), b.as_array().unwrap());
    assert_eq!(a.len(), b.len(), "landmark counts");
    for (l, m) in a.iter().zip(b) {
        assert_eq!(l["name"], m["name"]);
        close(
            &floats(&l["displacement"]),
            &floats(&m["displacement"]),
            tol,
            l["name"].as_str().unwrap(),
        );
    }
}

/// A JSON array of numbers.
pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}
