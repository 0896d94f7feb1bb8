//! From files to significant lines: the deck and every file it includes, read with bounds.
//!
//! - Only regular files are read (checked on the metadata before opening): a directory, a
//!   FIFO, a socket or a device (`/dev/zero`, `/dev/urandom`) is refused, never read.
//! - The deck and its included files together hold at most [`MAX_DECK_BYTES`] (2 GiB) and
//!   [`MAX_DECK_LINES`] significant lines (50 million); one line holds at most
//!   [`MAX_LINE_BYTES`] (1 MiB).
//! - Lines end at `\n`, `\r\n` or a lone `\r` (old Mac files).
//! - Text is UTF-8; a `**` comment line may hold any bytes (Latin-1 comments are skipped
//!   unread), any other line with bytes that are not UTF-8 is an error naming the line.
//! - An include cycle is detected by canonical path, and includes nest at most
//!   [`MAX_INCLUDE_DEPTH`] deep.
//! - In safe mode ([`ReadOptions::safe`]) `*INCLUDE` reaches only files inside the deck's
//!   own folder, after following symbolic links; absolute paths are refused.

use std::fs;
use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::rc::Rc;

use super::error::{DeckError, Refusal};
use super::lines::{split_keyword, Loc, Param, RawLine};

/// The most bytes the deck and all the files it includes may hold together: 2 GiB.
pub const MAX_DECK_BYTES: u64 = 2 << 30;
/// The most bytes one line may hold: 1 MiB.
pub const MAX_LINE_BYTES: usize = 1 << 20;
/// The most significant (not blank, not comment) lines the deck and its includes may hold
/// together: 50 million, so that a deck of tiny lines cannot take tens of GiB of memory.
pub const MAX_DECK_LINES: usize = 50_000_000;
/// Includes nest at most this deep.
pub const MAX_INCLUDE_DEPTH: usize = 16;

/// How a deck is read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadOptions {
    /// Safe mode, for decks from untrusted sources: `*INCLUDE` may only name files inside
    /// the deck's own folder (no absolute paths, no `..` or symbolic link leading out of it).
    /// Device files and other non-regular files are refused in every mode.
    pub safe: bool,
    /// The most significant lines of the deck and its includes together
    /// ([`MAX_DECK_LINES`] by default).
    pub max_lines: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            safe: false,
            max_lines: MAX_DECK_LINES,
        }
    }
}

/// The state of one read: options, the folder safe mode confines includes to, the files
/// being expanded (for cycles) and the lines so far.
pub(crate) struct Reader<'a> {
    options: &'a ReadOptions,
    /// Canonical folder of the deck (safe mode).
    root: Option<PathBuf>,
    /// Canonical paths of the files being expanded, outermost first.
    stack: Vec<PathBuf>,
    /// Bytes read so far over all files.
    total: u64,
    pub files: Vec<PathBuf>,
    pub lines: Vec<RawLine>,
}

/// What kind of non-regular file `meta` describes, for messages.
fn kind_of(meta: &fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Why reading a file failed: refused before reading, or an I/O error.
pub(crate) enum ReadFailure {
    Refused(Refusal),
    Io(std::io::Error),
}

/// Reads a regular file of at most `budget` bytes; anything else is refused before it is
/// opened (so a FIFO cannot block and a device cannot stream forever).
pub(crate) fn read_regular(path: &Path, budget: u64) -> Result<Vec<u8>, ReadFailure> {
    let meta = fs::metadata(path).map_err(ReadFailure::Io)?;
    if !meta.is_file() {
        return Err(ReadFailure::Refused(Refusal::NotRegular {
            kind: kind_of(&meta),
        }));
    }
    if meta.len() > budget {
        return Err(ReadFailure::Refused(Refusal::TooLarge {
            bytes: meta.len(),
            limit: MAX_DECK_BYTES,
        }));
    }
    let file = fs::File::open(path).map_err(ReadFailure::Io)?;
    // The file may have been replaced between the check and the open.
    let meta = file.metadata().map_err(ReadFailure::Io)?;
    if !meta.is_file() {
        return Err(ReadFailure::Refused(Refusal::NotRegular {
            kind: kind_of(&meta),
        }));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(meta.len()).unwrap_or(0));
    // A file growing while it is read stops at the budget.
    file.take(budget.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(ReadFailure::Io)?;
    if bytes.len() as u64 > budget {
        return Err(ReadFailure::Refused(Refusal::TooLarge {
            bytes: bytes.len() as u64,
            limit: MAX_DECK_BYTES,
        }));
    }
    Ok(bytes)
}

/// Reads the deck file at `path` (a regular file of at most [`MAX_DECK_BYTES`]).
///
/// # Errors
/// [`DeckError::Io`] when it cannot be read, [`DeckError::BadDeckFile`] when it is not a
/// regular file or too large.
pub(crate) fn read_deck_file(path: &Path) -> Result<Vec<u8>, DeckError> {
    read_regular(path, MAX_DECK_BYTES).map_err(|f| match f {
        ReadFailure::Io(source) => DeckError::Io {
            file: path.to_path_buf(),
            source,
        },
        ReadFailure::Refused(reason) => DeckError::BadDeckFile {
            file: path.to_path_buf(),
            reason,
        },
    })
}

/// True for `/x`, `\x`, `C:x` and other paths that do not start inside the including
/// file's folder.
fn is_absolute_like(input: &str) -> bool {
    let p = Path::new(input);
    p.is_absolute()
        || p.has_root()
        || input.starts_with(['/', '\\'])
        || input.as_bytes().get(1) == Some(&b':')
        || p.components().any(|c| matches!(c, Component::Prefix(_)))
}

impl<'a> Reader<'a> {
    /// A reader for the deck named `path` (which need not exist when the text is given
    /// directly: includes are then relative to its folder, or to the working folder).
    pub fn new(path: &Path, options: &'a ReadOptions) -> Self {
        let canonical = fs::canonicalize(path).ok();
        let root = if options.safe {
            let folder = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            fs::canonicalize(folder).ok()
        } else {
            None
        };
        Reader {
            options,
            root,
            stack: canonical.into_iter().collect(),
            total: 0,
            files: Vec::new(),
            lines: Vec::new(),
        }
    }

    /// Splits `bytes` (the content of `path`) into significant lines, expanding includes.
    ///
    /// # Errors
    /// [`DeckError::LineTooLong`], [`DeckError::Encoding`], [`DeckError::BadDeckFile`] for a
    /// deck over the size limit, and the include errors of [`Reader::include`].
    pub fn expand(&mut self, path: &Path, bytes: &[u8], depth: usize) -> Result<(), DeckError> {
        self.total = self.total.saturating_add(bytes.len() as u64);
        if self.total > MAX_DECK_BYTES {
            return Err(DeckError::BadDeckFile {
                file: path.to_path_buf(),
                reason: Refusal::TooLarge {
                    bytes: self.total,
                    limit: MAX_DECK_BYTES,
                },
            });
        }
        let file_index = self.files.len();
        self.files.push(path.to_path_buf());
        let file: Rc<Path> = Rc::from(path);
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let (mut i, mut number) = (0usize, 0usize);
        while i < bytes.len() {
            let start = i;
            while i < bytes.len() && bytes[i] != b'\n' && bytes[i] != b'\r' {
                i += 1;
            }
            let raw = &bytes[start..i];
            if i < bytes.len() {
                i += if bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n') {
                    2
                } else {
                    1
                };
            }
            number += 1;
            let loc = Loc {
                file_index,
                file: file.clone(),
                line: number,
            };
            if raw.len() > MAX_LINE_BYTES {
                return Err(DeckError::LineTooLong {
                    file: loc.path(),
                    line: number,
                    bytes: raw.len(),
                    limit: MAX_LINE_BYTES,
                });
            }
            let trimmed = raw.trim_ascii();
            if trimmed.is_empty() || trimmed.starts_with(b"**") {
                continue;
            }
            let text = std::str::from_utf8(trimmed).map_err(|e| DeckError::Encoding {
                file: loc.path(),
                line: number,
                byte: e.valid_up_to() + 1,
                value: trimmed.get(e.valid_up_to()).copied().unwrap_or(0),
            })?;
            if self.lines.len() >= self.options.max_lines {
                return Err(DeckError::TooManyLines {
                    file: loc.path(),
                    line: number,
                    limit: self.options.max_lines,
                });
            }
            let line = RawLine {
                loc,
                text: text.trim().to_string(),
            };
            if line.text.starts_with('*') {
                let (keyword, params) = split_keyword(&line.text);
                if keyword == "INCLUDE" {
                    self.include(&line, &params, depth)?;
                    continue;
                }
            }
            self.lines.push(line);
        }
        Ok(())
    }

    /// Expands one `*INCLUDE, INPUT=path` (relative to the including file).
    ///
    /// # Errors
    /// [`DeckError::MissingParameter`] without `INPUT=`, [`DeckError::MissingInclude`] for a
    /// file that cannot be read, [`DeckError::BadInclude`] for one that is refused: not a
    /// regular file, too large, a cycle, nested too deep, or (safe mode) outside the deck's
    /// folder.
    fn include(&mut self, line: &RawLine, params: &[Param], depth: usize) -> Result<(), DeckError> {
        let loc = &line.loc;
        let input = params
            .iter()
            .find(|p| p.key == "INPUT")
            .and_then(|p| p.value.clone())
            .filter(|v| !v.is_empty())
            .ok_or_else(|| DeckError::MissingParameter {
                file: loc.path(),
                line: loc.line,
                keyword: "*INCLUDE".into(),
                parameter: "INPUT",
            })?;
        let target = loc
            .file
            .parent()
            .map_or_else(|| PathBuf::from(&input), |dir| dir.join(&input));
        let refuse = |reason: Refusal| DeckError::BadInclude {
            file: loc.path(),
            line: loc.line,
            include: PathBuf::from(&input),
            reason,
        };
        if depth >= MAX_INCLUDE_DEPTH {
            return Err(refuse(Refusal::TooDeep {
                limit: MAX_INCLUDE_DEPTH,
            }));
        }
        if self.options.safe && is_absolute_like(&input) {
            return Err(refuse(Refusal::Absolute));
        }
        let missing = |source| DeckError::MissingInclude {
            file: loc.path(),
            line: loc.line,
            include: target.clone(),
            source,
        };
        let canonical = fs::canonicalize(&target).map_err(missing)?;
        if self.options.safe {
            match &self.root {
                Some(root) if canonical.starts_with(root) => {}
                _ => return Err(refuse(Refusal::OutsideFolder)),
            }
        }
        if self.stack.contains(&canonical) {
            return Err(refuse(Refusal::Cycle));
        }
        let budget = MAX_DECK_BYTES.saturating_sub(self.total);
        let bytes = read_regular(&canonical, budget).map_err(|f| match f {
            ReadFailure::Io(source) => missing(source),
            ReadFailure::Refused(reason) => refuse(reason),
        })?;
        self.stack.push(canonical);
        let result = self.expand(&target, &bytes, depth + 1);
        self.stack.pop();
        result
    }
}
