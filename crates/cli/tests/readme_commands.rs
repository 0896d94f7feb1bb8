//! Every `maxillo` command line the README quotes runs and exits 0, with its placeholders
//! (DIR, DECK.inp, CT, NAME, N, head.nii.gz) filled in.

use std::path::Path;
use std::process::Command;

/// The `maxillo ...` lines inside the README's code blocks, comments removed (blocks marked
/// ```text are synopses with optional parts in brackets, not command lines).
fn quoted_command_lines(readme: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let (mut in_code, mut synopsis) = (false, false);
    for line in readme.lines() {
        if let Some(fence) = line.trim_start().strip_prefix("```") {
            in_code = !in_code;
            synopsis = in_code && fence.trim() == "text";
            continue;
        }
        let line = line.trim();
        if in_code && !synopsis && line.starts_with("maxillo ") {
            let command = line.split(" #").next().unwrap_or(line).trim();
            lines.push(command.to_string());
        }
    }
    lines
}

#[test]
fn every_command_line_in_the_readme_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let lines = quoted_command_lines(&readme);
    assert!(lines.len() >= 10, "README command lines: {lines:?}");
    let tmp = tempfile::tempdir().unwrap();
    let deck = root.join("benchmarks/decks/cantilever_hex.inp");
    let head = tmp.path().join("head.nii.gz");
    // The phantom comes first: later lines read it as CT.
    let mut ordered: Vec<&String> = lines.iter().filter(|l| l.contains("ct phantom")).collect();
    ordered.extend(lines.iter().filter(|l| !l.contains("ct phantom")));
    for (k, line) in ordered.into_iter().enumerate() {
        let dir = tmp.path().join(format!("out-{k}"));
        let args: Vec<String> = line
            .split_whitespace()
            .skip(1)
            .map(|w| match w {
                "DIR" => dir.display().to_string(),
                "DECK.inp" => deck.display().to_string(),
                "CT" => head.display().to_string(),
                "head.nii.gz" => head.display().to_string(),
                "NAME" => "zygomaticus_major_l".to_string(),
                "N" => "1".to_string(),
                w => w.to_string(),
            })
            .collect();
        let out = Command::new(env!("CARGO_BIN_EXE_maxillo"))
            .args(&args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README line `{line}` failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        println!("ok: {line}");
    }
}
