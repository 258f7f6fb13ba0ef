//! `ctrl.bin`: the versioned, checksummed binary controller file — [`encode`] / [`write()`] a
//! [`Controller`], [`decode`] / [`read`] it back.
//!
//! Layout (all integers little-endian; `docs/formats.md` documents it byte by byte):
//!
//! ```text
//! magic "SWCCTRL\0" (8) · version u32 · payload length u64 · payload · CRC-32 u32
//! ```
//!
//! The CRC-32 (IEEE 802.3, reflected polynomial `0xEDB88320`) covers every byte before it. The
//! payload is spec_hash u64; system name; n u32; m u32; dwell_steps u32 (0 = none); semantics u8
//! (0 adversarial, 1 choice); problem u8 (0 safety, 1 reach-avoid, and from version 2 on
//! 2 reach-and-stay, 3 recurrence); has_steps u8; spacing, eta,
//! epsilon, tau_s f64 (version 3, a controller on cells: tau_s only); lo\[n\] i64; shape\[n\] u64;
//! (version 3: origin\[n\], widths\[n\] f64, the cells); n state names; m mode names (a string is a
//! u32 byte length and that many UTF-8 bytes); states u64; bits u32 (= m); allowed
//! (⌈states × m / 8⌉ bytes); and, if has_steps, steps u32 × states (version 1) or
//! steps_width u8 (1, 2 or 4) and steps as that many bytes × states (version 2: the narrowest
//! width whose all-ones value, which stands for "losing", is above every finite steps).
//!
//! `allowed` is bit-packed, m bits per state with no per-state padding: the bit of (state s,
//! mode p) is bit b = s·m + p of the stream, i.e. bit b % 8 (least significant first) of byte
//! b / 8; the padding bits of the last byte are zero. In memory ([`Controller::allowed`], a
//! [`ModeSets`]) the sets are this very stream: [`encode`] copies it, [`decode`] keeps it.
//!
//! The loader never panics and never allocates more than the input justifies (the sets are kept
//! packed, a copy of their bytes): it checks the magic, the version,
//! the declared payload length and the checksum before parsing, and every count against the
//! bytes left before allocating. Errors are [`FormatError`] variants holding facts; all their
//! wording is in its `Display` impl.

use std::fmt;
use std::fs;
use std::io;
use std::path::Path;

use crate::closed_loop::controller::{Controller, ModeSets, Problem, UNREACHABLE};
use crate::vocab::Semantics;

/// The first 8 bytes of every ctrl.bin.
pub const MAGIC: [u8; 8] = *b"SWCCTRL\0";

/// The newest format version, the one this build writes for reach-and-stay and recurrence
/// controllers. Version 2 differs from version 1 in two places: the problem byte is 2 or 3
/// (only those: a version 2 file holds no other problem), and the steps table starts with a
/// width byte and stores each value in that many bytes. Safety and reach-avoid controllers are
/// still written as version 1 (byte for byte what an older swc writes, and what it can read);
/// this build reads both.
pub const VERSION: u32 = 3;

/// The oldest format version this build reads.
pub const OLDEST_VERSION: u32 = 1;

/// The version a controller of `problem` on the lattice is written with: the oldest that can
/// hold it.
pub fn version_for(problem: Problem) -> u32 {
    match problem {
        Problem::Safety | Problem::ReachAvoid => 1,
        Problem::ReachStay | Problem::Recurrence => 2,
    }
}

/// The version `c` is written with: 3 for a controller on cells (issue 31: version 2's layout
/// for every problem, with the cells' origin and widths in place of spacing, η and ε), else
/// [`version_for`] its problem.
pub fn version_of(c: &Controller) -> u32 {
    if c.cells.is_some() {
        3
    } else {
        version_for(c.problem)
    }
}

/// Bytes before the payload: magic, version, payload length.
const HEADER: usize = 8 + 4 + 8;

/// Bytes after the payload: the CRC-32.
const TRAILER: usize = 4;

/// The smallest possible file: header and checksum around an empty payload.
const MIN_LEN: usize = HEADER + TRAILER;

/// Why bytes are not a valid ctrl.bin. Facts only; the wording is in the `Display` impl.
#[derive(Debug, Clone, PartialEq)]
pub enum FormatError {
    /// Fewer bytes than the fixed header and checksum need.
    TooShort { len: usize },
    /// The first 8 bytes are not [`MAGIC`].
    BadMagic,
    /// A version this loader does not know.
    UnsupportedVersion { found: u32 },
    /// The stored CRC-32 differs from the one computed over the bytes before it.
    ChecksumMismatch { stored: u32, computed: u32 },
    /// `field` needs `need` bytes but only `have` are left in the payload.
    Truncated {
        field: &'static str,
        need: u64,
        have: u64,
    },
    /// A stored count or length (`found`) differs from the one the rest implies (`expected`).
    LengthMismatch {
        field: &'static str,
        expected: u64,
        found: u64,
    },
    /// A value outside its domain: a bad enum tag, non-UTF-8 text, a zero dimension, a count
    /// whose product overflows, a non-finite or non-positive parameter, set padding bits, ….
    Invalid { field: &'static str },
    /// Bytes left inside the payload after the last field.
    TrailingBytes { count: u64 },
}

impl fmt::Display for FormatError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FormatError::TooShort { len } => write!(
                f,
                "not a ctrl.bin file: it is {len} bytes long, shorter than the smallest \
                 ctrl.bin ({MIN_LEN} bytes)"
            ),
            FormatError::BadMagic => {
                write!(
                    f,
                    "not a ctrl.bin file: it does not start with \"SWCCTRL\\0\""
                )
            }
            FormatError::UnsupportedVersion { found } => write!(
                f,
                "ctrl.bin format version {found} is not supported (this swc reads versions \
                 {OLDEST_VERSION} to {VERSION}); rebuild the controller with this swc"
            ),
            FormatError::ChecksumMismatch { stored, computed } => write!(
                f,
                "ctrl.bin is corrupt: stored CRC-32 {stored:#010x}, computed {computed:#010x}"
            ),
            FormatError::Truncated { field, need, have } => write!(
                f,
                "ctrl.bin is malformed: `{field}` needs {need} bytes but only {have} are left"
            ),
            FormatError::LengthMismatch {
                field,
                expected,
                found,
            } => write!(
                f,
                "ctrl.bin is malformed: `{field}` is {found}, but the rest of the file implies \
                 {expected}"
            ),
            FormatError::Invalid { field } => {
                let rule = match *field {
                    "n" | "m" => "must be at least 1",
                    "semantics" => "must be 0 (adversarial) or 1 (choice)",
                    "problem" => {
                        "must be 0 (safety) or 1 (reach-avoid) in version 1, 2 (reach-and-stay) \
                         or 3 (recurrence) in version 2"
                    }
                    "has_steps" => "must be 0 or 1, and 1 for reach-and-stay and recurrence",
                    "steps_width" => "must be 1, 2 or 4",
                    "spacing" | "eta" | "epsilon" | "tau_s" => "must be finite and positive",
                    "shape" => {
                        "every entry must be at least 1 and their product must fit in 64 bits"
                    }
                    "lo" => "+ shape − 1 must fit in an i64, with finite coordinates",
                    "states" => {
                        "points × modes × dwell steps, and states × modes, must fit in 64 bits"
                    }
                    "allowed" => "the padding bits after the last state's modes must be zero",
                    "steps" => "states × 4 must fit in 64 bits",
                    "system" | "state name" | "mode name" => "must be UTF-8 text",
                    _ => "is out of range",
                };
                write!(f, "ctrl.bin is malformed: `{field}` {rule}")
            }
            FormatError::TrailingBytes { count } => write!(
                f,
                "ctrl.bin is malformed: {count} unexpected bytes after the last field"
            ),
        }
    }
}

impl std::error::Error for FormatError {}

/// Why [`read`] failed: the file could not be read, or its bytes are not a valid ctrl.bin.
#[derive(Debug)]
pub enum ReadError {
    Io(io::Error),
    Format(FormatError),
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "cannot read ctrl.bin: {e}"),
            ReadError::Format(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ReadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Io(e) => Some(e),
            ReadError::Format(e) => Some(e),
        }
    }
}

impl From<io::Error> for ReadError {
    fn from(e: io::Error) -> ReadError {
        ReadError::Io(e)
    }
}

impl From<FormatError> for ReadError {
    fn from(e: FormatError) -> ReadError {
        ReadError::Format(e)
    }
}

// ---- shared by the reader and the writer ---------------------------------------------------

/// The stored value of a losing state in `width` bytes: all ones.
fn losing_value(width: usize) -> u32 {
    if width >= 4 {
        u32::MAX
    } else {
        (1u32 << (8 * width)) - 1
    }
}

/// Lattice axis `lo .. lo + shape − 1`: representable indices with finite coordinates.
/// Cells whose every edge is a finite number: finite origins, positive finite widths, and
/// origin + count·width finite.
pub(crate) fn cells_ok(origin: &[f64], widths: &[f64], shape: &[u64]) -> bool {
    origin.len() == shape.len()
        && widths.len() == shape.len()
        && (0..shape.len()).all(|i| {
            origin[i].is_finite()
                && widths[i].is_finite()
                && widths[i] > 0.0
                && (origin[i] + shape[i] as f64 * widths[i]).is_finite()
        })
}

fn lattice_axis_ok(lo: i64, shape: u64, spacing: f64) -> bool {
    let Some(Ok(extent)) = shape.checked_sub(1).map(i64::try_from) else {
        return false;
    };
    let Some(hi) = lo.checked_add(extent) else {
        return false;
    };
    (lo as f64 * spacing).is_finite() && (hi as f64 * spacing).is_finite()
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

mod crc;
mod read;
mod write;

pub use read::{decode, read, read_declared};
pub use write::{Pieces, StepPieces, StreamedSteps, encode, encode_to, write, write_streamed};

#[cfg(test)]
mod tests;
