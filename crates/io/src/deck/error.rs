//! Errors reading a deck. Every variant names the file and line, and what was expected.

use std::path::PathBuf;

use maxillo_fem::material::MaterialError;
use thiserror::Error;

/// A deck that cannot be read. `file:line` points at the offending line (1-based).
#[derive(Debug, Error)]
pub enum DeckError {
    #[error("{}: cannot read the deck: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}:{line}: cannot read the included file {}: {source}", file.display(), include.display())]
    MissingInclude {
        file: PathBuf,
        line: usize,
        include: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}:{line}: {keyword} is not supported by maxillo{}", file.display(), note_suffix(note))]
    Unsupported {
        file: PathBuf,
        line: usize,
        keyword: String,
        /// What is not supported about it, or an empty string.
        note: String,
    },
    #[error("{}:{line}: {keyword}: {expected}", file.display())]
    Misplaced {
        file: PathBuf,
        line: usize,
        keyword: String,
        expected: &'static str,
    },
    #[error("{}:{line}: {keyword} needs the parameter {parameter}=", file.display())]
    MissingParameter {
        file: PathBuf,
        line: usize,
        keyword: String,
        parameter: &'static str,
    },
    #[error("{}:{line}: {keyword}, {parameter}={value}: expected {expected}", file.display())]
    BadParameter {
        file: PathBuf,
        line: usize,
        keyword: String,
        parameter: String,
        value: String,
        expected: &'static str,
    },
    #[error("{}:{line}: {keyword} needs data lines ({expected}), but {}", file.display(), if *at_end { "the file ends" } else { "the next keyword follows" })]
    MissingData {
        file: PathBuf,
        line: usize,
        keyword: String,
        expected: &'static str,
        /// True when the file ends right after the keyword (a truncated deck).
        at_end: bool,
    },
    #[error("{}:{line}: field {field} is {value:?}, expected {expected}", file.display())]
    BadField {
        file: PathBuf,
        line: usize,
        /// 1-based position of the field on the line.
        field: usize,
        value: String,
        expected: &'static str,
    },
    #[error("{}:{line}: {found} values, expected {expected}", file.display())]
    FieldCount {
        file: PathBuf,
        line: usize,
        found: usize,
        expected: String,
    },
    #[error("{}:{line}: unknown element type {name}; maxillo supports {supported}", file.display())]
    UnknownElementType {
        file: PathBuf,
        line: usize,
        name: String,
        supported: String,
    },
    #[error("{}:{line}: element {element} ({kind}) has {found} nodes, expected {expected}", file.display())]
    NodeCount {
        file: PathBuf,
        line: usize,
        element: u64,
        kind: String,
        found: usize,
        expected: usize,
    },
    #[error("{}:{line}: {what} {label} is defined twice (first at {first})", file.display())]
    Duplicate {
        file: PathBuf,
        line: usize,
        /// "node", "element", "material", ...
        what: &'static str,
        label: String,
        /// `file:line` of the first definition.
        first: String,
    },
    #[error("{}:{line}: element {element} references node {node}, which is not defined", file.display())]
    UndefinedElementNode {
        file: PathBuf,
        line: usize,
        element: u64,
        node: u64,
    },
    #[error("{}:{line}: {what} {name} is not defined", file.display())]
    Undefined {
        file: PathBuf,
        line: usize,
        /// "node", "element", "node set", "element set", "material", "orientation",
        /// "distribution".
        what: &'static str,
        name: String,
    },
    #[error("{}:{line}: {source}", file.display())]
    Material {
        file: PathBuf,
        line: usize,
        #[source]
        source: MaterialError,
    },
    #[error("{}:{line}: {what}: {expected}", file.display())]
    Invalid {
        file: PathBuf,
        line: usize,
        /// The entity or value at fault, e.g. "orientation OR1" or "DLOAD P7 on element 12".
        what: String,
        expected: String,
    },
    #[error("{}:{line}: element {element} has no *SOLID SECTION", file.display())]
    MissingSection {
        file: PathBuf,
        line: usize,
        element: u64,
    },
    #[error("{}:{line}: the *STEP started here has no *END STEP", file.display())]
    UnterminatedStep { file: PathBuf, line: usize },
}

fn note_suffix(note: &str) -> String {
    if note.is_empty() {
        String::new()
    } else {
        format!(" ({note})")
    }
}

impl DeckError {
    /// The file the error points into.
    pub fn file(&self) -> &std::path::Path {
        match self {
            DeckError::Io { file, .. }
            | DeckError::MissingInclude { file, .. }
            | DeckError::Unsupported { file, .. }
            | DeckError::Misplaced { file, .. }
            | DeckError::MissingParameter { file, .. }
            | DeckError::BadParameter { file, .. }
            | DeckError::MissingData { file, .. }
            | DeckError::BadField { file, .. }
            | DeckError::FieldCount { file, .. }
            | DeckError::UnknownElementType { file, .. }
            | DeckError::NodeCount { file, .. }
            | DeckError::Duplicate { file, .. }
            | DeckError::UndefinedElementNode { file, .. }
            | DeckError::Undefined { file, .. }
            | DeckError::Material { file, .. }
            | DeckError::Invalid { file, .. }
            | DeckError::MissingSection { file, .. }
            | DeckError::UnterminatedStep { file, .. } => file,
        }
    }

    /// The 1-based line the error points at (`None` when the file itself cannot be read).
    pub fn line(&self) -> Option<usize> {
        match self {
            DeckError::Io { .. } => None,
            DeckError::MissingInclude { line, .. }
            | DeckError::Unsupported { line, .. }
            | DeckError::Misplaced { line, .. }
            | DeckError::MissingParameter { line, .. }
            | DeckError::BadParameter { line, .. }
            | DeckError::MissingData { line, .. }
            | DeckError::BadField { line, .. }
            | DeckError::FieldCount { line, .. }
            | DeckError::UnknownElementType { line, .. }
            | DeckError::NodeCount { line, .. }
            | DeckError::Duplicate { line, .. }
            | DeckError::UndefinedElementNode { line, .. }
            | DeckError::Undefined { line, .. }
            | DeckError::Material { line, .. }
            | DeckError::Invalid { line, .. }
            | DeckError::MissingSection { line, .. }
            | DeckError::UnterminatedStep { line, .. } => Some(*line),
        }
    }
}
