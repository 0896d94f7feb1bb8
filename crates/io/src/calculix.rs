//! Running CalculiX (`ccx`) on a deck, for comparisons, with committed reference answers
//! where `ccx` is not installed.
//!
//! [`answer`] runs `ccx` when it is on the `PATH` and reads its `.dat` displacement output;
//! it also keeps a copy of that `.dat` as the reference file named by the caller (written
//! when missing, or always when `MAXILLO_UPDATE_CCX_REFERENCE=1`). Without `ccx` it reads
//! the committed reference instead, and says so on stderr. In CI (`CI=true`) a missing
//! `ccx` is an error, so a comparison never passes there without CalculiX itself.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::csv::{self, DatDisplacements};

/// Why no CalculiX answer could be had.
#[derive(Debug, thiserror::Error)]
pub enum CalculixError {
    /// `ccx` is missing where it must run.
    #[error("ccx (CalculiX) is not installed and CI=true: install calculix-ccx")]
    MissingInCi,
    /// `ccx` is missing and there is no committed reference for this deck.
    #[error("ccx (CalculiX) is not installed and there is no reference answer {0}")]
    NoReference(PathBuf),
    /// `ccx` ran and failed.
    #[error("ccx failed on {deck}: {log}")]
    Failed { deck: PathBuf, log: String },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The `.dat` output could not be read.
    #[error(transparent)]
    Dat(#[from] csv::CsvError),
}

/// A reference file name for a deck: `PREFIX-HASH.dat`, the hash (64-bit FNV-1a) of the
/// deck's text, so a changed deck never meets a stale answer.
pub fn reference_name(prefix: &str, deck: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in deck.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{prefix}-{h:016x}.dat")
}

/// Whether `ccx` runs here.
pub fn available() -> bool {
    Command::new("ccx").arg("-v").output().is_ok()
}

/// Whether the environment says this is a CI run (`CI=true`).
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v.eq_ignore_ascii_case("true") || v == "1")
}

/// Runs `ccx` on `deck` (the deck's text) as `dir/job.inp` with one thread and returns every
/// displacement block of `dir/job.dat`.
///
/// # Errors
/// `ccx` cannot be started, fails or reports `*ERROR`; the `.dat` file cannot be read.
pub fn run(deck: &str, dir: &Path) -> Result<Vec<DatDisplacements>, CalculixError> {
    let job = dir.join("job.inp");
    std::fs::write(&job, deck).map_err(|source| CalculixError::Io {
        path: job.clone(),
        source,
    })?;
    let out = Command::new("ccx")
        .args(["-i", "job"])
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .output()
        .map_err(|source| CalculixError::Io {
            path: PathBuf::from("ccx"),
            source,
        })?;
    let log = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() || log.contains("*ERROR") {
        let tail: String = log.lines().rev().take(8).collect::<Vec<_>>().join(" | ");
        return Err(CalculixError::Failed {
            deck: job,
            log: tail,
        });
    }
    Ok(csv::read_ccx_dat(&dir.join("job.dat"))?)
}

/// CalculiX's displacement blocks for `deck`: from `ccx` run in `dir` when it is installed
/// (keeping its `.dat` as `reference`), else from the committed `reference`.
///
/// # Errors
/// [`CalculixError::MissingInCi`] without `ccx` in CI; [`CalculixError::NoReference`]
/// without `ccx` or a reference; any error of [`run`].
pub fn answer(
    deck: &str,
    dir: &Path,
    reference: &Path,
) -> Result<Vec<DatDisplacements>, CalculixError> {
    if available() {
        let blocks = run(deck, dir)?;
        let update = std::env::var("MAXILLO_UPDATE_CCX_REFERENCE").is_ok_and(|v| v == "1");
        if update || !reference.exists() {
            let io = |source| CalculixError::Io {
                path: reference.to_path_buf(),
                source,
            };
            if let Some(parent) = reference.parent() {
                std::fs::create_dir_all(parent).map_err(io)?;
            }
            std::fs::copy(dir.join("job.dat"), reference).map_err(io)?;
        }
        return Ok(blocks);
    }
    if in_ci() {
        return Err(CalculixError::MissingInCi);
    }
    if !reference.exists() {
        return Err(CalculixError::NoReference(reference.to_path_buf()));
    }
    eprintln!(
        "ccx not installed: comparing with the committed CalculiX answer {}",
        reference.display()
    );
    Ok(csv::read_ccx_dat(reference)?)
}
