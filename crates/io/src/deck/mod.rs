//! Abaqus/CalculiX input decks (`.inp`).
//!
//! [`read`] turns a deck into a [`Model`]: nodes and elements with the deck's labels kept,
//! sets, materials, per-element sections and orientations, and one [`Step`] per
//! `*STEP ... *END STEP` holding its complete boundary conditions and loads (Abaqus rules:
//! model-data `*BOUNDARY` applies to every step, history data carries over from step to
//! step, `OP=NEW` starts afresh).
//!
//! Keywords that do not change the answer (output requests) are accepted and listed in
//! [`Deck::ignored`]; any other keyword maxillo does not implement is an error, so a deck
//! never silently gives a different answer than CalculiX. Each keyword is one function in
//! `keywords/` (by kind: model, material, section, loads, step), registered in its
//! `KEYWORDS` table.
//!
//! Reading is bounded (`source.rs`): only regular files, at most [`MAX_DECK_BYTES`] in all,
//! lines of at most [`MAX_LINE_BYTES`], LF, CRLF or CR line endings, UTF-8 outside `**`
//! comments, include cycles refused; [`ReadOptions::safe`] keeps `*INCLUDE` inside the
//! deck's folder. Sets are unions of unique members, so nested sets cannot multiply.
//!
//! [`Step`]: maxillo_fem::model::Step

mod build;
mod error;
mod keywords;
mod lines;
mod source;
pub mod write;

use std::path::{Path, PathBuf};

use maxillo_fem::model::Model;

pub use error::{DeckError, Refusal, MAX_ECHO_CHARS};
pub use source::{ReadOptions, MAX_DECK_BYTES, MAX_DECK_LINES, MAX_INCLUDE_DEPTH, MAX_LINE_BYTES};

/// A deck read into an engine model.
#[derive(Clone, Debug)]
pub struct Deck {
    pub model: Model,
    /// What was accepted but ignored (output requests, parameters without effect), one entry
    /// each as `file:line: what`.
    pub ignored: Vec<String>,
    /// The deck file first, then each included file in the order it was included.
    pub files: Vec<PathBuf>,
    /// Where each element of `model.mesh` is defined: (index into `files`, 1-based line).
    pub element_lines: Vec<(usize, usize)>,
}

impl Deck {
    /// `file:line` where element `e` (0-based index) is defined, for messages.
    pub fn element_location(&self, e: usize) -> Option<String> {
        let &(f, line) = self.element_lines.get(e)?;
        Some(format!("{}:{line}", self.files.get(f)?.display()))
    }
}

/// Reads the deck at `path`; `*INCLUDE` paths are relative to the including file. Same as
/// [`read_with`] with the default (not safe) [`ReadOptions`].
///
/// # Errors
/// As [`read_with`].
pub fn read(path: &Path) -> Result<Deck, DeckError> {
    read_with(path, &ReadOptions::default())
}

/// Reads the deck at `path` with `options`.
///
/// The deck and its included files must be regular files, together at most
/// [`MAX_DECK_BYTES`] (2 GiB) and `options.max_lines` significant lines
/// ([`MAX_DECK_LINES`] by default), with lines of at most [`MAX_LINE_BYTES`] (1 MiB), in UTF-8
/// (other bytes only in `**` comments); lines may end in LF, CRLF or CR.
///
/// # Errors
/// [`DeckError`] naming the file and line for anything that cannot be read, is refused, is
/// malformed, refers to something undefined, or is not supported. Tokens from the deck are
/// cut at [`MAX_ECHO_CHARS`] characters in the message.
pub fn read_with(path: &Path, options: &ReadOptions) -> Result<Deck, DeckError> {
    let bytes = source::read_deck_file(path)?;
    parse_bytes(&bytes, path, options)
}

/// Parses deck text; `name` is used in messages and as the base for relative `*INCLUDE`s.
///
/// # Errors
/// As [`read_with`].
pub fn parse_str(text: &str, name: impl AsRef<Path>) -> Result<Deck, DeckError> {
    parse_bytes(text.as_bytes(), name.as_ref(), &ReadOptions::default())
}

/// Parses the bytes of a deck named `name` with `options`.
///
/// # Errors
/// As [`read_with`].
pub fn parse_bytes(bytes: &[u8], name: &Path, options: &ReadOptions) -> Result<Deck, DeckError> {
    parse_inner(bytes, name, options).map_err(DeckError::clipped)
}

fn parse_inner(bytes: &[u8], name: &Path, options: &ReadOptions) -> Result<Deck, DeckError> {
    let mut reader = source::Reader::new(name, options);
    reader.expand(name, bytes, 0)?;
    let source::Reader { files, lines, .. } = reader;
    let mut builder = build::Builder::default();
    for block in lines::Blocks::new(lines) {
        keywords::dispatch(&mut builder, &block?)?;
    }
    builder.finish(files)
}
