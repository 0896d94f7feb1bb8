//! Helpers shared by the integration tests: optional inputs and hand-made files.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};

/// An input that may be missing on a developer's machine: `Some(path)` when present; when
/// absent, prints one line saying the test is skipped, or fails when `CI` is `true`.
pub fn optional_input(path: &str, what: &str) -> Option<PathBuf> {
    let p = Path::new(path);
    if p.exists() {
        return Some(p.to_path_buf());
    }
    assert!(
        std::env::var("CI").as_deref() != Ok("true"),
        "{what} is required on CI but {} is absent",
        p.display()
    );
    println!("skipped: {what} not found at {}", p.display());
    None
}

/// `bytes` compressed as one gzip member.
pub fn gzip(bytes: &[u8]) -> Vec<u8> {
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    enc.write_all(bytes).unwrap();
    enc.finish().unwrap()
}
