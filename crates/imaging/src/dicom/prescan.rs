//! A walk over a DICOM file's element headers, before the parser sees it, refusing two
//! kinds of hostile file: sequences nested deeper than a bound (the parser recurses, so
//! depth would overflow its stack) and values claiming more bytes than the file holds (the
//! parser would allocate and zero that much, up to 4 GiB for a file of a few hundred bytes).
//!
//! The walk reads the file meta group (explicit VR little endian) for the transfer syntax,
//! then the data set's element headers with an explicit stack: sequences (VR SQ, or
//! undefined length) and their items are entered, encapsulated pixel data are skipped
//! fragment by fragment, and every other value is skipped by its length. Deflated data sets
//! cannot be walked; they are left to the parser, which refuses them as unsupported.

use std::path::Path;

use dicom_core::dictionary::DataDictionary;
use dicom_core::{Tag, VR};
use dicom_dictionary_std::StandardDataDictionary;

use crate::ImagingError;

const UNDEFINED: u32 = 0xFFFF_FFFF;
const ITEM: (u16, u16) = (0xFFFE, 0xE000);
const ITEM_END: (u16, u16) = (0xFFFE, 0xE00D);
const SEQUENCE_END: (u16, u16) = (0xFFFE, 0xE0DD);
const PIXEL_DATA: (u16, u16) = (0x7FE0, 0x0010);

/// Byte order and VR encoding of the data set.
#[derive(Clone, Copy)]
struct Syntax {
    explicit: bool,
    big_endian: bool,
}

struct Cursor<'a> {
    b: &'a [u8],
    at: usize,
    big_endian: bool,
}

impl Cursor<'_> {
    fn take<const N: usize>(&mut self) -> Option<[u8; N]> {
        let s = self.b.get(self.at..self.at.checked_add(N)?)?;
        self.at += N;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        if self.big_endian {
            a.reverse();
        }
        Some(a)
    }
    fn u16(&mut self) -> Option<u16> {
        self.take::<2>().map(u16::from_le_bytes)
    }
    fn u32(&mut self) -> Option<u32> {
        self.take::<4>().map(u32::from_le_bytes)
    }
    fn vr(&mut self) -> Option<[u8; 2]> {
        let s = self.b.get(self.at..self.at + 2)?;
        self.at += 2;
        Some([s[0], s[1]])
    }
    fn skip(&mut self, n: u32) {
        self.at = self.at.saturating_add(n as usize).min(self.b.len());
    }
}

/// VRs written with a 4-byte length (after 2 reserved bytes) in explicit VR: all but the
/// short ones, unknown VRs included (the parser reads those as UN, which is long).
fn long_vr(vr: [u8; 2]) -> bool {
    !matches!(
        &vr,
        b"AE"
            | b"AS"
            | b"AT"
            | b"CS"
            | b"DA"
            | b"DS"
            | b"DT"
            | b"FL"
            | b"FD"
            | b"IS"
            | b"LO"
            | b"LT"
            | b"PN"
            | b"SH"
            | b"SL"
            | b"SS"
            | b"ST"
            | b"TM"
            | b"UI"
            | b"UL"
            | b"US"
    )
}

/// Checks that the DICOM file `b` (preamble included) nests no more than `max_depth`
/// sequences and that no value runs past its end.
///
/// # Errors
/// [`ImagingError::Dicom`] naming the byte offset where the depth limit is passed, or the
/// element whose length exceeds what remains of the file. Other malformed headers end the
/// walk without error: the parser reports them.
pub(crate) fn check(path: &Path, b: &[u8], max_depth: usize) -> Result<(), ImagingError> {
    let Some(syntax) = meta_syntax(path, b)? else {
        return Ok(());
    };
    let (c, start) = syntax;
    let mut at_start = Cursor {
        b,
        at: start,
        big_endian: c.big_endian,
    };
    walk(path, &mut at_start, c, max_depth)
}

/// The error for a value of `len` bytes at `at` that runs past the end of `b`.
fn check_len(
    path: &Path,
    b: &[u8],
    tag: (u16, u16),
    at: usize,
    len: u32,
) -> Result<(), ImagingError> {
    if len == UNDEFINED || at.saturating_add(len as usize) <= b.len() {
        return Ok(());
    }
    Err(ImagingError::Dicom {
        path: path.to_path_buf(),
        reason: format!(
            "element ({:04X},{:04X}) at byte {at} declares {len} bytes, but the file holds only \
             {} bytes after it (truncated or corrupt)",
            tag.0,
            tag.1,
            b.len().saturating_sub(at)
        ),
    })
}

/// The data set's syntax and start offset, from the file meta group; `None` when the file
/// has no meta group this walk understands, or a deflated data set.
fn meta_syntax(path: &Path, b: &[u8]) -> Result<Option<(Syntax, usize)>, ImagingError> {
    if b.get(128..132) != Some(b"DICM") {
        return Ok(None);
    }
    let mut c = Cursor {
        b,
        at: 132,
        big_endian: false,
    };
    let mut ts = String::new();
    loop {
        let here = c.at;
        let Some(group) = c.u16() else {
            return Ok(None);
        };
        if group != 0x0002 {
            c.at = here;
            break;
        }
        let header = c.u16().zip(c.vr()).and_then(|(element, vr)| {
            let len = if long_vr(vr) {
                c.skip(2);
                c.u32()?
            } else {
                c.u16()? as u32
            };
            Some((element, len))
        });
        let Some((element, len)) = header else {
            return Ok(None);
        };
        check_len(path, b, (group, element), c.at, len)?;
        if element == 0x0010 && len != UNDEFINED {
            let v = &b[c.at..c.at + len as usize];
            ts = String::from_utf8_lossy(v)
                .trim_end_matches(['\0', ' '])
                .to_string();
        }
        c.skip(len);
    }
    let syntax = match ts.as_str() {
        "1.2.840.10008.1.2" => Syntax {
            explicit: false,
            big_endian: false,
        },
        "1.2.840.10008.1.2.2" => Syntax {
            explicit: true,
            big_endian: true,
        },
        "1.2.840.10008.1.2.1.99" | "1.2.840.10008.1.2.8.1" => return Ok(None),
        _ => Syntax {
            explicit: true,
            big_endian: false,
        },
    };
    Ok(Some((syntax, c.at)))
}

/// Walks element headers from `c`, tracking open sequences and items with their ends.
fn walk(path: &Path, c: &mut Cursor, s: Syntax, max_depth: usize) -> Result<(), ImagingError> {
    // Open containers: (is a sequence, end offset for a defined length).
    let mut open: Vec<(bool, Option<usize>)> = Vec::new();
    let mut depth = 0usize;
    loop {
        while let Some(&(seq, Some(end))) = open.last() {
            if c.at < end {
                break;
            }
            open.pop();
            depth -= usize::from(seq);
        }
        let Some((group, element)) = c.u16().zip(c.u16()) else {
            return Ok(());
        };
        let tag = (group, element);
        if group == 0xFFFE {
            let Some(len) = c.u32() else { return Ok(()) };
            if tag == ITEM {
                check_len(path, c.b, tag, c.at, len)?;
                open.push((false, end_of(c.at, len)));
            } else if tag == ITEM_END || tag == SEQUENCE_END {
                if let Some((seq, _)) = open.pop() {
                    depth -= usize::from(seq);
                }
            }
            continue;
        }
        let (vr, len) = if s.explicit {
            let Some(vr) = c.vr() else { return Ok(()) };
            let len = if long_vr(vr) {
                c.skip(2);
                c.u32()
            } else {
                c.u16().map(u32::from)
            };
            let Some(len) = len else { return Ok(()) };
            (Some(vr), len)
        } else {
            let Some(len) = c.u32() else { return Ok(()) };
            (None, len)
        };
        let is_sq = match vr {
            Some(vr) => &vr == b"SQ",
            None => StandardDataDictionary
                .by_tag(Tag(group, element))
                .is_some_and(|e| e.vr.relaxed() == VR::SQ),
        };
        check_len(path, c.b, tag, c.at, len)?;
        if tag == PIXEL_DATA && len == UNDEFINED {
            skip_fragments(c);
        } else if is_sq || len == UNDEFINED {
            depth += 1;
            if depth > max_depth {
                return Err(ImagingError::Dicom {
                    path: path.to_path_buf(),
                    reason: format!(
                        "sequences nested more than {max_depth} deep (at byte {}); expected a \
                         CT slice (a few levels at most), the file is corrupt or hostile",
                        c.at
                    ),
                });
            }
            open.push((true, end_of(c.at, len)));
        } else {
            c.skip(len);
        }
    }
}

fn end_of(at: usize, len: u32) -> Option<usize> {
    (len != UNDEFINED).then(|| at.saturating_add(len as usize))
}

/// Skips the items of encapsulated pixel data, up to and including its delimiter.
fn skip_fragments(c: &mut Cursor) {
    while let Some(tag) = c.u16().zip(c.u16()) {
        let Some(len) = c.u32() else { return };
        if tag == SEQUENCE_END {
            return;
        }
        c.skip(len);
    }
}
