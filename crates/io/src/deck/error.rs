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
    /// The deck file itself is refused (not a regular file, or too large).
    #[error("{}: cannot read the deck: {reason}", file.display())]
    BadDeckFile { file: PathBuf, reason: Refusal },
    /// An `*INCLUDE` that is refused before its file is read.
    #[error("{}:{line}: *INCLUDE, INPUT={}: {reason}", file.display(), include.display())]
    BadInclude {
        file: PathBuf,
        line: usize,
        /// The `INPUT=` value as written.
        include: PathBuf,
        reason: Refusal,
    },
    #[error("{}:{line}: the line is {bytes} bytes long; maxillo reads lines of at most {limit} bytes", file.display())]
    LineTooLong {
        file: PathBuf,
        line: usize,
        bytes: usize,
        limit: usize,
    },
    #[error("{}:{line}: the deck and its included files have more than {limit} lines (blank and ** comment lines not counted)", file.display())]
    TooManyLines {
        file: PathBuf,
        line: usize,
        limit: usize,
    },
    #[error("{}:{line}: byte {byte} of the line (0x{value:02X}) is not UTF-8 text; maxillo reads decks as UTF-8 and accepts other bytes only in ** comment lines", file.display())]
    Encoding {
        file: PathBuf,
        line: usize,
        /// 1-based position of the first offending byte in the (trimmed) line.
        byte: usize,
        value: u8,
    },
    /// A deck without elements: there is no model to solve.
    #[error("{}: the deck defines no elements ({nodes} nodes): expected *NODE and *ELEMENT data", file.display())]
    EmptyModel { file: PathBuf, nodes: usize },
}

/// Why a file named by the deck is refused before it is read.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum Refusal {
    #[error("it is {kind}; maxillo reads only regular files")]
    NotRegular { kind: &'static str },
    #[error("{bytes} bytes take the deck and its included files past the limit of {limit} bytes (2 GiB)")]
    TooLarge { bytes: u64, limit: u64 },
    #[error(
        "safe mode: absolute include paths are refused (give a path relative to the deck's folder)"
    )]
    Absolute,
    #[error("safe mode: the file lies outside the deck's folder (after following .. and symbolic links)")]
    OutsideFolder,
    #[error("the file is already being read: includes nested in a cycle")]
    Cycle,
    #[error("includes nested more than {limit} deep")]
    TooDeep { limit: usize },
}

/// Tokens longer than this are cut in messages.
pub const MAX_ECHO_CHARS: usize = 80;

/// `s` cut to [`MAX_ECHO_CHARS`] characters, with an ellipsis when cut.
pub(crate) fn clip(s: &str) -> String {
    match s.char_indices().nth(MAX_ECHO_CHARS) {
        None => s.to_string(),
        Some((at, _)) => format!("{}...", &s[..at]),
    }
}

fn clip_in_place(s: &mut String) {
    if s.chars().nth(MAX_ECHO_CHARS).is_some() {
        *s = clip(s);
    }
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
            | DeckError::UnterminatedStep { file, .. }
            | DeckError::BadDeckFile { file, .. }
            | DeckError::BadInclude { file, .. }
            | DeckError::LineTooLong { file, .. }
            | DeckError::TooManyLines { file, .. }
            | DeckError::Encoding { file, .. }
            | DeckError::EmptyModel { file, .. } => file,
        }
    }

    /// The same error with every token taken from the deck (values, names, keywords,
    /// include paths) cut at [`MAX_ECHO_CHARS`] characters, so that a message never
    /// echoes more of a file than the offending token's start.
    pub fn clipped(mut self) -> Self {
        match &mut self {
            DeckError::Unsupported { keyword, note, .. } => {
                clip_in_place(keyword);
                clip_in_place(note);
            }
            DeckError::Misplaced { keyword, .. }
            | DeckError::MissingParameter { keyword, .. }
            | DeckError::MissingData { keyword, .. } => clip_in_place(keyword),
            DeckError::BadParameter {
                keyword,
                parameter,
                value,
                ..
            } => {
                clip_in_place(keyword);
                clip_in_place(parameter);
                clip_in_place(value);
            }
            DeckError::BadField { value, .. } => clip_in_place(value),
            DeckError::FieldCount { expected, .. } => clip_in_place(expected),
            DeckError::UnknownElementType { name, .. } => clip_in_place(name),
            DeckError::NodeCount { kind, .. } => clip_in_place(kind),
            DeckError::Duplicate { label, first, .. } => {
                clip_in_place(label);
                clip_in_place(first);
            }
            DeckError::Undefined { name, .. } => clip_in_place(name),
            DeckError::Invalid { what, .. } => clip_in_place(what),
            DeckError::MissingInclude { include, .. } | DeckError::BadInclude { include, .. } => {
                let mut s = include.to_string_lossy().into_owned();
                if s.chars().nth(MAX_ECHO_CHARS).is_some() {
                    clip_in_place(&mut s);
                    *include = PathBuf::from(s);
                }
            }
            _ => {}
        }
        self
    }

    /// The 1-based line the error points at (`None` when the file itself cannot be read).
    pub fn line(&self) -> Option<usize> {
        match self {
            DeckError::Io { .. } | DeckError::BadDeckFile { .. } | DeckError::EmptyModel { .. } => {
                None
            }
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
            | DeckError::UnterminatedStep { line, .. }
            | DeckError::BadInclude { line, .. }
            | DeckError::LineTooLong { line, .. }
            | DeckError::TooManyLines { line, .. }
            | DeckError::Encoding { line, .. } => Some(*line),
        }
    }
}
