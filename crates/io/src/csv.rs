//! Nodal displacement tables: maxillo's `displacements.csv` (`node,ux,uy,uz`), the same
//! layout as the benchmarks' CalculiX `.ccx.csv` files, and the displacement blocks of
//! CalculiX's `.dat` output (`*NODE PRINT, NSET=...` with `U`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::atomic;

/// Displacements by node label.
pub type Displacements = BTreeMap<u64, [f64; 3]>;

/// A table that cannot be written or read.
#[derive(Debug, Error)]
pub enum CsvError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}:{line}: {expected}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        expected: &'static str,
    },
    #[error("{} node labels but {} displacement rows", labels, rows)]
    Length { labels: usize, rows: usize },
}

/// Writes `node,ux,uy,uz` with the deck's node labels, one row per node in the given order,
/// each value in the shortest form that reads back to the same `f64` (e.g. `-6.838893e-4`).
/// 2D models pass `uz = 0`. The file is written whole or not at all.
///
/// # Errors
/// [`CsvError::Length`] when `labels` and `u` differ in length; [`CsvError::Io`].
pub fn write_displacements(path: &Path, labels: &[u64], u: &[[f64; 3]]) -> Result<(), CsvError> {
    if labels.len() != u.len() {
        return Err(CsvError::Length {
            labels: labels.len(),
            rows: u.len(),
        });
    }
    atomic::write_with(path, |w| {
        writeln!(w, "node,ux,uy,uz")?;
        for (label, [x, y, z]) in labels.iter().zip(u) {
            writeln!(w, "{label},{x:e},{y:e},{z:e}")?;
        }
        Ok(())
    })
    .map_err(|source| CsvError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a `node,ux,uy,uz` table (a header line, then one row per node).
///
/// # Errors
/// [`CsvError::Io`]; [`CsvError::Parse`] for a row that is not a label and three numbers.
pub fn read_displacements(path: &Path) -> Result<Displacements, CsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_displacements(&text, path)
}

/// Parses a `node,ux,uy,uz` table; `name` is used in messages.
///
/// # Errors
/// [`CsvError::Parse`] for a row that is not a label and three numbers.
pub fn parse_displacements(text: &str, name: &Path) -> Result<Displacements, CsvError> {
    let mut out = Displacements::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (n == 0 && line.starts_with(|c: char| c.is_ascii_alphabetic())) {
            continue;
        }
        let row = parse_row(line.split(',')).ok_or_else(|| CsvError::Parse {
            path: name.to_path_buf(),
            line: n + 1,
            expected: "a row: node label, ux, uy, uz",
        })?;
        out.insert(row.0, row.1);
    }
    Ok(out)
}

fn parse_row<'a>(mut fields: impl Iterator<Item = &'a str>) -> Option<(u64, [f64; 3])> {
    let label = fields.next()?.trim().parse().ok()?;
    let mut u = [0.0; 3];
    for v in &mut u {
        *v = fields.next()?.trim().parse().ok()?;
    }
    fields.next().is_none().then_some((label, u))
}

/// One displacement block of a CalculiX `.dat` file.
#[derive(Clone, Debug, PartialEq)]
pub struct DatDisplacements {
    /// The node set named in the header, as printed (upper case).
    pub set: String,
    /// The step time of the block.
    pub time: f64,
    pub values: Displacements,
}

/// Reads every displacement block of a CalculiX `.dat` file, in file order. A block is the
/// header ` displacements (vx,vy,vz) for set NALL and time  0.1000000E+01` followed by lines
/// `node ux uy uz`; other blocks (stresses, forces) are skipped.
///
/// # Errors
/// [`CsvError::Io`]; [`CsvError::Parse`] for a header without a readable time.
pub fn read_ccx_dat(path: &Path) -> Result<Vec<DatDisplacements>, CsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_ccx_dat(&text, path)
}

/// Parses the text of a CalculiX `.dat` file; `name` is used in messages.
///
/// # Errors
/// [`CsvError::Parse`] for a displacement header without a readable set and time.
pub fn parse_ccx_dat(text: &str, name: &Path) -> Result<Vec<DatDisplacements>, CsvError> {
    let mut blocks: Vec<DatDisplacements> = Vec::new();
    let mut in_block = false;
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("displacements") {
            let header = parse_header(rest).ok_or_else(|| CsvError::Parse {
                path: name.to_path_buf(),
                line: n + 1,
                expected: "a header: displacements (vx,vy,vz) for set NAME and time T",
            })?;
            blocks.push(header);
            in_block = true;
            continue;
        }
        if !in_block || t.is_empty() {
            continue;
        }
        match (parse_row(t.split_whitespace()), blocks.last_mut()) {
            (Some((label, u)), Some(block)) => {
                block.values.insert(label, u);
            }
            _ => in_block = false,
        }
    }
    Ok(blocks)
}

fn parse_header(rest: &str) -> Option<DatDisplacements> {
    let (_, after) = rest.split_once("for set")?;
    let (set, time) = after.split_once("and time")?;
    Some(DatDisplacements {
        set: set.trim().to_string(),
        time: time.trim().parse().ok()?,
        values: Displacements::new(),
    })
}
