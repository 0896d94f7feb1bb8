//! From significant lines (see `source.rs`, which reads files and expands `*INCLUDE`) to
//! keyword blocks: keyword lines split into a keyword and its parameters, data lines into
//! fields.

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use super::error::DeckError;

/// Where a line came from: index into the deck's file list, the path, the 1-based line.
#[derive(Clone, Debug)]
pub(crate) struct Loc {
    pub file_index: usize,
    pub file: Rc<Path>,
    pub line: usize,
}

impl Loc {
    pub fn path(&self) -> PathBuf {
        self.file.to_path_buf()
    }
}

impl std::fmt::Display for Loc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}", self.file.display(), self.line)
    }
}

/// One significant line of the deck, includes expanded.
#[derive(Debug)]
pub(crate) struct RawLine {
    pub loc: Loc,
    pub text: String,
}

impl RawLine {
    pub(crate) fn is_keyword(&self) -> bool {
        self.text.starts_with('*')
    }
}

/// A keyword parameter: `KEY=VALUE` or a bare `FLAG` (value `None`). Keys are upper case.
#[derive(Debug)]
pub(crate) struct Param {
    pub key: String,
    pub value: Option<String>,
    used: Cell<bool>,
}

/// Splits `*KEY WORD, A=1, FLAG` into `("KEY WORD", [A=1, FLAG])`.
pub(crate) fn split_keyword(text: &str) -> (String, Vec<Param>) {
    let body = text.trim_start_matches('*');
    let mut parts = body.split(',');
    let keyword = normalize(parts.next().unwrap_or(""));
    let params = parts
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let (key, value) = match p.split_once('=') {
                Some((k, v)) => (k, Some(v.trim().trim_matches('"').trim().to_string())),
                None => (p, None),
            };
            Param {
                key: normalize(key),
                value,
                used: Cell::new(false),
            }
        })
        .collect();
    (keyword, params)
}

/// Upper case, inner whitespace collapsed to one space.
fn normalize(s: &str) -> String {
    s.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_uppercase()
}

/// A data line split at commas; a trailing comma (continuation) is dropped and noted.
#[derive(Debug)]
pub(crate) struct DataLine {
    pub loc: Loc,
    pub text: String,
    /// Where each field (trimmed) lies in `text`: byte offsets start..end.
    spans: Vec<(u32, u32)>,
    /// The line ended with a comma: its record continues on the next line.
    pub continued: bool,
}

impl DataLine {
    fn new(raw: RawLine) -> Self {
        let base = raw.text.as_ptr() as usize;
        // Lines are at most MAX_LINE_BYTES (1 MiB) long: the offsets fit 32 bits.
        let mut spans: Vec<(u32, u32)> = raw
            .text
            .split(',')
            .map(|f| {
                let f = f.trim();
                let start = f.as_ptr() as usize - base;
                (start as u32, (start + f.len()) as u32)
            })
            .collect();
        let continued = spans.len() > 1 && spans.last().is_some_and(|&(a, b)| a == b);
        if continued {
            spans.pop();
        }
        DataLine {
            loc: raw.loc,
            text: raw.text,
            spans,
            continued,
        }
    }

    /// Number of fields (a trailing empty one after a continuation comma not counted).
    pub fn field_count(&self) -> usize {
        self.spans.len()
    }

    /// The fields, trimmed, empty ones included.
    pub fn fields(&self) -> impl Iterator<Item = &str> + '_ {
        self.spans
            .iter()
            .map(|&(a, b)| &self.text[a as usize..b as usize])
    }

    fn field(&self, i: usize) -> Option<&str> {
        self.spans
            .get(i)
            .map(|&(a, b)| &self.text[a as usize..b as usize])
    }

    /// Field `i` (0-based), `None` when absent or empty.
    pub fn get(&self, i: usize) -> Option<&str> {
        self.field(i).filter(|f| !f.is_empty())
    }

    pub fn bad_field(&self, i: usize, expected: &'static str) -> DeckError {
        bad_field(&self.loc, i, self.field(i).unwrap_or(""), expected)
    }

    /// Field `i` as a finite number.
    pub fn f64(&self, i: usize, expected: &'static str) -> Result<f64, DeckError> {
        self.get(i)
            .and_then(parse_f64)
            .ok_or_else(|| self.bad_field(i, expected))
    }

    /// Field `i` as a finite number, or `default` when absent or empty.
    pub fn f64_or(&self, i: usize, default: f64, expected: &'static str) -> Result<f64, DeckError> {
        match self.get(i) {
            None => Ok(default),
            Some(_) => self.f64(i, expected),
        }
    }

    /// Field `i` as a positive integer label.
    pub fn label(&self, i: usize, expected: &'static str) -> Result<u64, DeckError> {
        self.get(i)
            .and_then(parse_label)
            .ok_or_else(|| self.bad_field(i, expected))
    }
}

pub(crate) fn bad_field(loc: &Loc, i: usize, value: &str, expected: &'static str) -> DeckError {
    DeckError::BadField {
        file: loc.path(),
        line: loc.line,
        field: i + 1,
        value: value.to_string(),
        expected,
    }
}

/// A finite number in Abaqus syntax (`1.5`, `2.`, `.5`, `1e3`, `1.0D0`).
pub(crate) fn parse_f64(s: &str) -> Option<f64> {
    let v: f64 = if s.contains(['d', 'D']) {
        s.replace(['d', 'D'], "e").parse().ok()?
    } else {
        s.parse().ok()?
    };
    v.is_finite().then_some(v)
}

/// A positive integer (node and element labels, set members).
pub(crate) fn parse_label(s: &str) -> Option<u64> {
    s.parse::<u64>().ok().filter(|&v| v > 0)
}

/// A keyword line with its data lines.
#[derive(Debug)]
pub(crate) struct Block {
    /// Upper case, without the star: `SOLID SECTION`.
    pub keyword: String,
    pub loc: Loc,
    params: Vec<Param>,
    pub data: Vec<DataLine>,
    /// Nothing follows this block: missing data means a truncated file.
    pub at_end: bool,
}

impl Block {
    /// `*SOLID SECTION`, for messages.
    pub fn name(&self) -> String {
        format!("*{}", self.keyword)
    }

    /// The value of `KEY=VALUE` (`Some("")` for a bare flag).
    pub fn value(&self, key: &str) -> Option<&str> {
        let p = self.params.iter().find(|p| p.key == key)?;
        p.used.set(true);
        Some(p.value.as_deref().unwrap_or(""))
    }

    /// True when the flag or parameter `key` is present.
    pub fn flag(&self, key: &str) -> bool {
        self.value(key).is_some()
    }

    /// The value of a required parameter.
    ///
    /// # Errors
    /// [`DeckError::MissingParameter`] when absent or empty.
    pub fn require(&self, key: &'static str) -> Result<&str, DeckError> {
        self.value(key)
            .filter(|v| !v.is_empty())
            .ok_or_else(|| DeckError::MissingParameter {
                file: self.loc.path(),
                line: self.loc.line,
                keyword: self.name(),
                parameter: key,
            })
    }

    /// A required set/material/orientation name, upper case.
    pub fn require_name(&self, key: &'static str) -> Result<String, DeckError> {
        self.require(key).map(str::to_ascii_uppercase)
    }

    pub fn bad_param(&self, key: &str, value: &str, expected: &'static str) -> DeckError {
        DeckError::BadParameter {
            file: self.loc.path(),
            line: self.loc.line,
            keyword: self.name(),
            parameter: key.to_string(),
            value: value.to_string(),
            expected,
        }
    }

    /// The data lines, which must not be empty.
    ///
    /// # Errors
    /// [`DeckError::MissingData`] when there are none.
    pub fn require_data(&self, expected: &'static str) -> Result<&[DataLine], DeckError> {
        if self.data.is_empty() {
            Err(DeckError::MissingData {
                file: self.loc.path(),
                line: self.loc.line,
                keyword: self.name(),
                expected,
                at_end: self.at_end,
            })
        } else {
            Ok(&self.data)
        }
    }

    /// Parameters no handler asked for, as `KEY` or `KEY=VALUE`.
    pub fn unused_params(&self) -> Vec<String> {
        self.params
            .iter()
            .filter(|p| !p.used.get())
            .map(|p| match &p.value {
                Some(v) => format!("{}={v}", p.key),
                None => p.key.clone(),
            })
            .collect()
    }

    pub fn unsupported(&self, note: impl Into<String>) -> DeckError {
        DeckError::Unsupported {
            file: self.loc.path(),
            line: self.loc.line,
            keyword: self.name(),
            note: note.into(),
        }
    }

    pub fn misplaced(&self, expected: &'static str) -> DeckError {
        DeckError::Misplaced {
            file: self.loc.path(),
            line: self.loc.line,
            keyword: self.name(),
            expected,
        }
    }
}

/// Groups lines into blocks, one per keyword line.
pub(crate) struct Blocks {
    lines: std::iter::Peekable<std::vec::IntoIter<RawLine>>,
}

impl Blocks {
    pub fn new(lines: Vec<RawLine>) -> Self {
        Blocks {
            lines: lines.into_iter().peekable(),
        }
    }
}

impl Iterator for Blocks {
    type Item = Result<Block, DeckError>;

    fn next(&mut self) -> Option<Self::Item> {
        let first = self.lines.next()?;
        if !first.is_keyword() {
            return Some(Err(DeckError::Misplaced {
                file: first.loc.path(),
                line: first.loc.line,
                // The first field only: never more of the file than the offending token.
                keyword: format!(
                    "data line {:?}",
                    first.text.split(',').next().unwrap_or_default()
                ),
                expected: "a keyword line (starting with *) must come first",
            }));
        }
        let mut text = first.text;
        // A keyword line ending in a comma continues on the next line, when that line holds
        // parameters (a data line never has `=`).
        while text.ends_with(',') {
            match self
                .lines
                .next_if(|l| !l.is_keyword() && l.text.contains('='))
            {
                Some(next) => text.push_str(&next.text),
                None => break,
            }
        }
        let (keyword, params) = split_keyword(&text);
        let mut data = Vec::new();
        while let Some(line) = self.lines.next_if(|l| !l.is_keyword()) {
            data.push(DataLine::new(line));
        }
        Some(Ok(Block {
            keyword,
            loc: first.loc,
            params,
            data,
            at_end: self.lines.peek().is_none(),
        }))
    }
}
