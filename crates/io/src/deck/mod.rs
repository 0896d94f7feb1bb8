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
//! `keywords.rs`, registered in its `KEYWORDS` table.
//!
//! [`Step`]: maxillo_fem::model::Step

mod build;
mod error;
mod keywords;
mod lines;
pub mod write;

use std::path::{Path, PathBuf};

use maxillo_fem::model::Model;

pub use error::DeckError;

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

/// Reads the deck at `path`; `*INCLUDE` paths are relative to the including file.
///
/// # Errors
/// [`DeckError`] naming the file and line for anything that cannot be read, is malformed,
/// refers to something undefined, or is not supported.
pub fn read(path: &Path) -> Result<Deck, DeckError> {
    let bytes = std::fs::read(path).map_err(|source| DeckError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_str(&String::from_utf8_lossy(&bytes), path)
}

/// Parses deck text; `name` is used in messages and as the base for relative `*INCLUDE`s.
///
/// # Errors
/// As [`read`].
pub fn parse_str(text: &str, name: impl AsRef<Path>) -> Result<Deck, DeckError> {
    let mut files = Vec::new();
    let raw = lines::expand(name.as_ref(), text, &mut files)?;
    let mut builder = build::Builder::default();
    for block in lines::Blocks::new(raw) {
        keywords::dispatch(&mut builder, &block?)?;
    }
    builder.finish(files)
}
