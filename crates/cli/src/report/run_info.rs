//! `run.json`: what was run, recorded in every output folder before the command starts, so
//! a report can say how its results were made.
//!
//! It holds the command line, the command's name, the maxillo version, the start time
//! (UTC), the units of the command and every input file named on the command line with its
//! size and SHA-256 checksum (folders are listed, not hashed).

use std::io::Read;
use std::path::Path;

use anyhow::{Context, Result};
use serde_json::{json, Value};
use sha2::{Digest, Sha256};

use crate::output;

/// The file name of the record.
pub const RUN_JSON: &str = "run.json";

/// How the process was started: the command line and the subcommand's words.
#[derive(Debug, Clone, Default)]
pub struct Invocation {
    /// The command line, program name first.
    pub argv: Vec<String>,
    /// The subcommand, e.g. `face osteotomy`.
    pub command: String,
    /// `--report`: write report.html into the output folder after a successful run.
    pub report: bool,
}

/// The units each command's results are in.
fn units_of(command: &str) -> &'static str {
    let first = command.split_whitespace().next().unwrap_or("");
    match first {
        "face" => {
            "mm, N, MPa, tonne/mm^3, s; coordinates DICOM LPS (x left, y posterior, z superior)"
        }
        "ct" => "mm and Hounsfield units; coordinates DICOM LPS",
        "airway" => "SI: m, Pa, kg/m^3, s (flows m^3/s, areas m^2)",
        "solve" | "example" => "those of the deck (maxillo is unit-agnostic, as Abaqus/CalculiX)",
        "demo" => "per stage: the face model in mm, N, MPa; the airway in SI",
        _ => "not recorded",
    }
}

/// Writes `dir/run.json` for `inv`; the value after `--out` is the output, not an input.
///
/// # Errors
/// An input file cannot be read, or run.json cannot be written.
pub fn record(dir: &Path, inv: &Invocation) -> Result<()> {
    let mut inputs = Vec::new();
    let mut skip_next = false;
    for arg in inv.argv.iter().skip(1) {
        if std::mem::take(&mut skip_next) {
            continue;
        }
        if arg == "--out" {
            skip_next = true;
            continue;
        }
        if arg.starts_with("--out=") {
            continue;
        }
        let candidate = match arg.split_once('=') {
            Some((flag, value)) if flag.starts_with("--") => value,
            _ => arg.as_str(),
        };
        let path = Path::new(candidate);
        if candidate.is_empty() || candidate.starts_with('-') {
            continue;
        }
        if path.is_file() {
            let (sha256, bytes) = sha256_of(path)?;
            inputs.push(json!({"path": candidate, "bytes": bytes, "sha256": sha256}));
        } else if path.is_dir() {
            inputs.push(json!({"path": candidate, "folder": true}));
        }
    }
    let record = json!({
        "command": inv.command,
        "argv": inv.argv,
        "maxillo_version": env!("CARGO_PKG_VERSION"),
        "started_utc": utc_now(),
        "units": units_of(&inv.command),
        "inputs": inputs,
    });
    output::write_json(&dir.join(RUN_JSON), &record)
}

/// The SHA-256 of a file (lower-case hex) and its size in bytes.
fn sha256_of(path: &Path) -> Result<(String, u64)> {
    let mut file = std::fs::File::open(path)
        .with_context(|| format!("cannot read the input {}", path.display()))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = file
            .read(&mut buf)
            .with_context(|| format!("cannot read the input {}", path.display()))?;
        if n == 0 {
            break;
        }
        bytes += n as u64;
        hasher.update(&buf[..n]);
    }
    let hex = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok((hex, bytes))
}

/// The time now in UTC, `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_of(secs)
}

/// Seconds since 1970 as an ISO 8601 UTC time (the civil calendar from days, after
/// Howard Hinnant's `civil_from_days`).
fn utc_of(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// Reads `dir/run.json`: `Ok(None)` where there is none.
///
/// # Errors
/// The file exists but cannot be read or is not JSON.
pub fn read(dir: &Path) -> Result<Option<Value>> {
    let path = dir.join(RUN_JSON);
    if !path.exists() {
        return Ok(None);
    }
    super::read_json(&path).map(Some)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calendar_and_checksum() {
        assert_eq!(utc_of(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc_of(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc_of(1_797_508_017), "2026-12-17T11:46:57Z");
        let tmp = tempfile::tempdir().unwrap();
        let f = tmp.path().join("abc.txt");
        std::fs::write(&f, "abc").unwrap();
        let (h, n) = sha256_of(&f).unwrap();
        assert_eq!(n, 3);
        assert_eq!(
            h,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
