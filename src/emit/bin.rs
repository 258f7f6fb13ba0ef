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
//! epsilon, tau_s f64; lo\[n\] i64; shape\[n\] u64; n state names; m mode names (a string is a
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
pub const VERSION: u32 = 2;

/// The oldest format version this build reads.
pub const OLDEST_VERSION: u32 = 1;

/// The version a controller of `problem` is written with: the oldest that can hold it.
pub fn version_for(problem: Problem) -> u32 {
    match problem {
        Problem::Safety | Problem::ReachAvoid => 1,
        Problem::ReachStay | Problem::Recurrence => 2,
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

// ---- CRC-32 ---------------------------------------------------------------------------------

/// The byte-wise CRC-32 table of the reflected IEEE polynomial, built at compile time.
const CRC_TABLE: [u32; 256] = crc_table();
/// Slicing-by-8 tables: `CRC_SLICES[k][b]` is the CRC of byte b followed by k zero bytes.
const CRC_SLICES: [[u32; 256]; 8] = crc_slices();

const fn crc_slices() -> [[u32; 256]; 8] {
    let mut t = [[0u32; 256]; 8];
    t[0] = crc_table();
    let mut k = 1;
    while k < 8 {
        let mut i = 0;
        while i < 256 {
            let prev = t[k - 1][i];
            t[k][i] = (prev >> 8) ^ t[0][(prev & 0xff) as usize];
            i += 1;
        }
        k += 1;
    }
    t
}

const fn crc_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

/// CRC-32 (IEEE 802.3, as zlib and PNG): initial value and final xor `0xFFFFFFFF`.
/// Eight bytes per step (slicing-by-8); a controller file is megabytes.
fn crc32(data: &[u8]) -> u32 {
    !crc32_update(!0u32, data)
}

/// The CRC register after `data`, from register `c` (the initial value and the final xor are the
/// caller's): the checksum of a file written in pieces.
fn crc32_update(mut c: u32, data: &[u8]) -> u32 {
    let t = &CRC_SLICES;
    let mut chunks = data.chunks_exact(8);
    for w in &mut chunks {
        let lo = c ^ u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
        let hi = u32::from_le_bytes([w[4], w[5], w[6], w[7]]);
        c = t[7][(lo & 0xff) as usize]
            ^ t[6][((lo >> 8) & 0xff) as usize]
            ^ t[5][((lo >> 16) & 0xff) as usize]
            ^ t[4][(lo >> 24) as usize]
            ^ t[3][(hi & 0xff) as usize]
            ^ t[2][((hi >> 8) & 0xff) as usize]
            ^ t[1][((hi >> 16) & 0xff) as usize]
            ^ t[0][(hi >> 24) as usize];
    }
    for &b in chunks.remainder() {
        c = CRC_TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
    }
    c
}

/// A writer that checksums what passes through it.
struct Checksummed<'a> {
    out: &'a mut dyn io::Write,
    crc: u32,
    written: u64,
}

impl Checksummed<'_> {
    fn put(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.crc = crc32_update(self.crc, bytes);
        self.written += bytes.len() as u64;
        self.out.write_all(bytes)
    }
}

// ---- writing --------------------------------------------------------------------------------

/// Bytes per stored steps value: 4 in version 1; in version 2 the narrowest of 1, 2, 4 whose
/// all-ones value (losing) is above every finite steps.
fn steps_width(c: &Controller) -> usize {
    if version_for(c.problem) < 2 {
        return 4;
    }
    let max = c
        .steps
        .iter()
        .flatten()
        .filter(|&&k| k != UNREACHABLE)
        .max()
        .copied()
        .unwrap_or(0);
    match max {
        0..0xff => 1,
        0xff..0xffff => 2,
        _ => 4,
    }
}

/// Bytes of the stored steps of `states` states (with the width byte in version 2).
#[cfg(test)]
fn steps_len(c: &Controller, states: usize) -> usize {
    let w = steps_width(c);
    w * states + (version_for(c.problem) >= 2) as usize
}

/// The stored value of a losing state in `width` bytes: all ones.
fn losing_value(width: usize) -> u32 {
    if width >= 4 {
        u32::MAX
    } else {
        (1u32 << (8 * width)) - 1
    }
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_u64(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_str(out: &mut Vec<u8>, s: &str) {
    let len = u32::try_from(s.len()).expect("ctrl.bin: a name longer than 4 GiB");
    put_u32(out, len);
    out.extend_from_slice(s.as_bytes());
}

/// The ctrl.bin bytes of `c` ([`encode_to`] into memory).
///
/// # Panics
///
/// As [`encode_to`].
pub fn encode(c: &Controller) -> Vec<u8> {
    let mut out = Vec::new();
    encode_to(c, &mut out).expect("writing to memory does not fail");
    out
}

/// Streams the ctrl.bin bytes of `c` to `out`: the header and the names from a small buffer, then
/// the allowed sets as they are in memory (already packed) and the steps in blocks, the checksum
/// computed on the way — the file is never held whole.
///
/// # Panics
///
/// If `c` breaks an invariant the loader checks (sizes that disagree, no state variable or no
/// mode, `dwell_steps == Some(0)`, a non-positive parameter, sets of another size, …):
/// that is a bug in whatever built `c`, and writing the file would only defer the error.
pub fn encode_to(c: &Controller, out: &mut dyn io::Write) -> io::Result<()> {
    stream(c, &head(c), out)
}

/// The bytes before the allowed sets (header and payload length included) and how the steps are
/// stored: every invariant of `c` asserted, before anything is written.
struct Head {
    bytes: Vec<u8>,
    version: u32,
    width: usize,
}

fn head(c: &Controller) -> Head {
    let n = c.dimension();
    let m = c.modes();
    assert!(
        n >= 1 && m >= 1,
        "ctrl.bin: a controller without states or modes"
    );
    assert_eq!(c.lo.len(), n, "ctrl.bin: lo and shape differ in length");
    assert_eq!(
        c.state_names.len(),
        n,
        "ctrl.bin: state names and shape differ in length"
    );
    assert!(c.dwell_steps != Some(0), "ctrl.bin: dwell_steps is Some(0)");
    assert!(
        c.shape.iter().all(|&k| k >= 1),
        "ctrl.bin: an empty lattice axis"
    );
    for (i, &lo) in c.lo.iter().enumerate() {
        assert!(
            lattice_axis_ok(lo, c.shape[i], c.spacing),
            "ctrl.bin: lattice axis {i} out of range"
        );
    }
    for v in [c.spacing, c.eta, c.epsilon, c.tau_s] {
        assert!(
            v.is_finite() && v > 0.0,
            "ctrl.bin: a non-positive parameter"
        );
    }
    let states = c.states();
    let packed_len = states
        .checked_mul(m)
        .expect("ctrl.bin: states × modes overflows")
        .div_ceil(8);
    assert!(
        c.allowed.modes() == m && c.allowed.states() == states,
        "ctrl.bin: allowed has the wrong length"
    );
    debug_assert_eq!(c.allowed.packed().len(), packed_len);
    if let Some(steps) = &c.steps {
        assert_eq!(steps.len(), states, "ctrl.bin: steps has the wrong length");
    }

    let names: usize = c
        .state_names
        .iter()
        .chain(&c.mode_names)
        .map(|s| 4 + s.len())
        .sum();
    let width = steps_width(c);
    let version = version_for(c.problem);
    let steps_len = c
        .steps
        .as_ref()
        .map_or(0, |s| (version >= 2) as usize + width * s.len());
    // Everything before the allowed sets, in one small buffer.
    let mut p = Vec::with_capacity(HEADER + 8 + 4 + c.system.len() + 64 + 16 * n + names);
    p.extend_from_slice(&MAGIC);
    put_u32(&mut p, version);
    put_u64(&mut p, 0); // the payload length, patched below
    put_u64(&mut p, c.spec_hash);
    put_str(&mut p, &c.system);
    put_u32(&mut p, n as u32);
    put_u32(
        &mut p,
        u32::try_from(m).expect("ctrl.bin: more than 2³² modes"),
    );
    put_u32(&mut p, c.dwell_steps.unwrap_or(0));
    p.push(match c.semantics {
        Semantics::Adversarial => 0,
        Semantics::Choice => 1,
    });
    p.push(match c.problem {
        Problem::Safety => 0,
        Problem::ReachAvoid => 1,
        Problem::ReachStay => 2,
        Problem::Recurrence => 3,
    });
    p.push(c.steps.is_some() as u8);
    for v in [c.spacing, c.eta, c.epsilon, c.tau_s] {
        put_f64(&mut p, v);
    }
    for &lo in &c.lo {
        p.extend_from_slice(&lo.to_le_bytes());
    }
    for &k in &c.shape {
        put_u64(&mut p, k);
    }
    for s in c.state_names.iter().chain(&c.mode_names) {
        put_str(&mut p, s);
    }
    put_u64(&mut p, states as u64);
    put_u32(&mut p, m as u32);
    let payload = (p.len() - HEADER + packed_len + steps_len) as u64;
    p[12..20].copy_from_slice(&payload.to_le_bytes());
    Head {
        bytes: p,
        version,
        width,
    }
}

/// Writes `head`, the sets and the steps of `c`, and the CRC-32 of all of it.
fn stream(c: &Controller, head: &Head, out: &mut dyn io::Write) -> io::Result<()> {
    let (version, width) = (head.version, head.width);
    let payload = le_u64(&head.bytes[12..20]);
    let mut w = Checksummed {
        out,
        crc: !0u32,
        written: 0,
    };
    w.put(&head.bytes)?;
    w.put(c.allowed.packed())?;
    if let Some(steps) = &c.steps {
        if version >= 2 {
            w.put(&[width as u8])?;
        }
        let losing = losing_value(width);
        let mut block = Vec::with_capacity(width << 14);
        for chunk in steps.chunks(1 << 14) {
            block.clear();
            for &s in chunk {
                let v = if s == UNREACHABLE { losing } else { s };
                block.extend_from_slice(&v.to_le_bytes()[..width]);
            }
            w.put(&block)?;
        }
    }
    assert_eq!(
        w.written,
        HEADER as u64 + payload,
        "ctrl.bin: payload length"
    );
    let crc = !w.crc;
    w.out.write_all(&crc.to_le_bytes())
}

/// Writes `c` to `path` with [`super::write_atomic`]: a crash leaves either the old file or the
/// new one under `path`, never a partial one; links are followed, devices and FIFOs written
/// through, temporary files created exclusively under unpredictable names.
pub fn write(c: &Controller, path: &Path) -> io::Result<()> {
    // The invariants are asserted first: a broken controller leaves no temporary file behind.
    let head = head(c);
    super::write_atomic_with(path, &mut |w| stream(c, &head, w))
}

// ---- reading --------------------------------------------------------------------------------

/// Reads and validates the ctrl.bin at `path`.
pub fn read(path: &Path) -> Result<Controller, ReadError> {
    let bytes = read_declared(path)?;
    Ok(decode(&bytes)?)
}

/// The bytes of a ctrl.bin, read no further than its header declares: the 20-byte header
/// first, then header + payload length + trailer, plus one byte to notice trailing data (which
/// `decode` then rejects). A huge or endless file (a sparse 20 GiB file, `/dev/zero`) costs no
/// more than what its header declares, and a declared length beyond the file's size is not
/// allocated: reading stops at the end of the file and `decode` reports the mismatch.
pub fn read_declared(path: &Path) -> io::Result<Vec<u8>> {
    use std::io::Read as _;
    let file = fs::File::open(path)?;
    let mut bytes = Vec::with_capacity(HEADER);
    file.take(HEADER as u64).read_to_end(&mut bytes)?;
    if bytes.len() < HEADER || bytes[..8] != MAGIC {
        return Ok(bytes);
    }
    let declared = le_u64(&bytes[12..20]);
    let want = declared.saturating_add((TRAILER + 1) as u64);
    // Re-open to read on from the header (a FIFO or device has no size to trust).
    let mut file = fs::File::open(path)?;
    io::copy(&mut (&mut file).take(HEADER as u64), &mut io::sink())?;
    let mut rest = Vec::new();
    file.take(want).read_to_end(&mut rest)?;
    bytes.extend_from_slice(&rest);
    Ok(bytes)
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Parses and validates ctrl.bin bytes. Never panics; allocates at most about the input's size
/// (the allowed sets are copied as they are, packed; the steps widen to 4 bytes each).
pub fn decode(bytes: &[u8]) -> Result<Controller, FormatError> {
    let len = bytes.len();
    if len < MAGIC.len() {
        return Err(FormatError::TooShort { len });
    }
    if bytes[..8] != MAGIC {
        return Err(FormatError::BadMagic);
    }
    if len < 12 {
        return Err(FormatError::TooShort { len });
    }
    let version = le_u32(&bytes[8..12]);
    if !(OLDEST_VERSION..=VERSION).contains(&version) {
        return Err(FormatError::UnsupportedVersion { found: version });
    }
    if len < MIN_LEN {
        return Err(FormatError::TooShort { len });
    }
    let declared = le_u64(&bytes[12..20]);
    let actual = (len - MIN_LEN) as u64;
    if declared != actual {
        return Err(FormatError::LengthMismatch {
            field: "payload length",
            expected: actual,
            found: declared,
        });
    }
    let stored = le_u32(&bytes[len - TRAILER..]);
    let computed = crc32(&bytes[..len - TRAILER]);
    if stored != computed {
        return Err(FormatError::ChecksumMismatch { stored, computed });
    }
    payload(&bytes[HEADER..len - TRAILER], version)
}

/// The unread rest of the payload. Every read checks the length first.
struct Reader<'a> {
    rest: &'a [u8],
}

impl<'a> Reader<'a> {
    fn left(&self) -> u64 {
        self.rest.len() as u64
    }

    /// Fails unless `need` more bytes are left (without consuming them).
    fn need(&self, field: &'static str, need: u64) -> Result<(), FormatError> {
        let have = self.left();
        if need > have {
            return Err(FormatError::Truncated { field, need, have });
        }
        Ok(())
    }

    fn take(&mut self, field: &'static str, n: u64) -> Result<&'a [u8], FormatError> {
        self.need(field, n)?;
        // n ≤ rest.len(), so it fits in usize.
        let (head, tail) = self.rest.split_at(n as usize);
        self.rest = tail;
        Ok(head)
    }

    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], FormatError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(field, N as u64)?);
        Ok(a)
    }

    fn u8(&mut self, field: &'static str) -> Result<u8, FormatError> {
        Ok(self.array::<1>(field)?[0])
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, FormatError> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    fn u64(&mut self, field: &'static str) -> Result<u64, FormatError> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    fn i64(&mut self, field: &'static str) -> Result<i64, FormatError> {
        Ok(i64::from_le_bytes(self.array(field)?))
    }

    /// A finite, positive f64.
    fn positive(&mut self, field: &'static str) -> Result<f64, FormatError> {
        let v = f64::from_le_bytes(self.array(field)?);
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(FormatError::Invalid { field })
        }
    }

    fn string(&mut self, field: &'static str) -> Result<String, FormatError> {
        let len = self.u32(field)?;
        let bytes = self.take(field, len as u64)?;
        match std::str::from_utf8(bytes) {
            Ok(s) => Ok(s.to_owned()),
            Err(_) => Err(FormatError::Invalid { field }),
        }
    }

    /// `count` strings; each takes at least 4 bytes, checked before allocating.
    fn strings(
        &mut self,
        list: &'static str,
        field: &'static str,
        count: u32,
    ) -> Result<Vec<String>, FormatError> {
        self.need(list, count as u64 * 4)?;
        let mut v = Vec::with_capacity(count as usize);
        for _ in 0..count {
            v.push(self.string(field)?);
        }
        Ok(v)
    }
}

/// Lattice axis `lo .. lo + shape − 1`: representable indices with finite coordinates.
fn lattice_axis_ok(lo: i64, shape: u64, spacing: f64) -> bool {
    let Some(Ok(extent)) = shape.checked_sub(1).map(i64::try_from) else {
        return false;
    };
    let Some(hi) = lo.checked_add(extent) else {
        return false;
    };
    (lo as f64 * spacing).is_finite() && (hi as f64 * spacing).is_finite()
}

fn payload(bytes: &[u8], version: u32) -> Result<Controller, FormatError> {
    let mut r = Reader { rest: bytes };
    let spec_hash = r.u64("spec_hash")?;
    let system = r.string("system")?;
    let n = r.u32("n")?;
    if n == 0 {
        return Err(FormatError::Invalid { field: "n" });
    }
    let m = r.u32("m")?;
    if m == 0 {
        return Err(FormatError::Invalid { field: "m" });
    }
    let dwell_steps = match r.u32("dwell_steps")? {
        0 => None,
        k => Some(k),
    };
    let semantics = match r.u8("semantics")? {
        0 => Semantics::Adversarial,
        1 => Semantics::Choice,
        _ => return Err(FormatError::Invalid { field: "semantics" }),
    };
    // Each problem has one version (`version_for`), so the version a file claims is the one
    // its problem implies (what `swc info` prints).
    let problem = match (r.u8("problem")?, version) {
        (0, 1) => Problem::Safety,
        (1, 1) => Problem::ReachAvoid,
        (2, 2) => Problem::ReachStay,
        (3, 2) => Problem::Recurrence,
        _ => return Err(FormatError::Invalid { field: "problem" }),
    };
    let has_steps = match r.u8("has_steps")? {
        0 if matches!(problem, Problem::ReachStay | Problem::Recurrence) => {
            return Err(FormatError::Invalid { field: "has_steps" });
        }
        0 => false,
        1 => true,
        _ => return Err(FormatError::Invalid { field: "has_steps" }),
    };
    let spacing = r.positive("spacing")?;
    let eta = r.positive("eta")?;
    let epsilon = r.positive("epsilon")?;
    let tau_s = r.positive("tau_s")?;

    r.need("lo", n as u64 * 8)?;
    let mut lo = Vec::with_capacity(n as usize);
    for _ in 0..n {
        lo.push(r.i64("lo")?);
    }
    r.need("shape", n as u64 * 8)?;
    let mut shape = Vec::with_capacity(n as usize);
    let mut points: u64 = 1;
    for _ in 0..n {
        let k = r.u64("shape")?;
        if k == 0 {
            return Err(FormatError::Invalid { field: "shape" });
        }
        points = points
            .checked_mul(k)
            .ok_or(FormatError::Invalid { field: "shape" })?;
        shape.push(k);
    }
    if !lo
        .iter()
        .zip(&shape)
        .all(|(&l, &k)| lattice_axis_ok(l, k, spacing))
    {
        return Err(FormatError::Invalid { field: "lo" });
    }
    let state_names = r.strings("state names", "state name", n)?;
    let mode_names = r.strings("mode names", "mode name", m)?;

    let states = match dwell_steps {
        None => Some(points),
        Some(k) => points
            .checked_mul(m as u64)
            .and_then(|x| x.checked_mul(k as u64)),
    }
    .ok_or(FormatError::Invalid { field: "states" })?;
    let stored_states = r.u64("states")?;
    if stored_states != states {
        return Err(FormatError::LengthMismatch {
            field: "states",
            expected: states,
            found: stored_states,
        });
    }
    let bits = r.u32("bits")?;
    if bits != m {
        return Err(FormatError::LengthMismatch {
            field: "bits",
            expected: m as u64,
            found: bits as u64,
        });
    }
    // states·m fits in 64 bits, so states·⌈m/8⌉ (the unpacked length) does too.
    let allowed_len = states
        .checked_mul(m as u64)
        .ok_or(FormatError::Invalid { field: "states" })?
        .div_ceil(8);
    let packed = r.take("allowed", allowed_len)?;
    // The packed bytes are in memory, so states ≤ 8·len / m fits in usize. They are kept as
    // they are: the controller holds its sets packed.
    let mut bytes = crate::memory::with_capacity(packed.len());
    bytes.extend_from_slice(packed);
    let allowed = ModeSets::from_packed(bytes, m as usize, states as usize)
        .ok_or(FormatError::Invalid { field: "allowed" })?;
    let steps = if has_steps {
        let width = if version >= 2 {
            match r.u8("steps_width")? {
                w @ (1 | 2 | 4) => w as u64,
                _ => {
                    return Err(FormatError::Invalid {
                        field: "steps_width",
                    });
                }
            }
        } else {
            4
        };
        let steps_len = states
            .checked_mul(width)
            .ok_or(FormatError::Invalid { field: "steps" })?;
        let raw = r.take("steps", steps_len)?;
        let losing = losing_value(width as usize);
        Some(
            raw.chunks_exact(width as usize)
                .map(|b| {
                    let mut v = [0u8; 4];
                    v[..b.len()].copy_from_slice(b);
                    match u32::from_le_bytes(v) {
                        x if x == losing => UNREACHABLE,
                        x => x,
                    }
                })
                .collect(),
        )
    } else {
        None
    };
    if r.left() != 0 {
        return Err(FormatError::TrailingBytes { count: r.left() });
    }
    Ok(Controller {
        spec_hash,
        system,
        state_names,
        mode_names,
        spacing,
        eta,
        epsilon,
        tau_s,
        lo,
        shape,
        dwell_steps,
        semantics,
        problem,
        allowed,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_loop::controller::UNREACHABLE;

    fn names(prefix: &str, k: usize) -> Vec<String> {
        (0..k).map(|i| format!("{prefix}{i}")).collect()
    }

    /// 1-D, 2 modes, no dwell, safety, adversarial.
    fn plain() -> Controller {
        Controller {
            spec_hash: 0x0123_4567_89ab_cdef,
            system: "boost".into(),
            state_names: vec!["x".into()],
            mode_names: vec!["on".into(), "off".into()],
            spacing: 0.25,
            eta: 0.125,
            epsilon: 0.5,
            tau_s: 0.1,
            lo: vec![-2],
            shape: vec![5],
            dwell_steps: None,
            semantics: Semantics::Adversarial,
            problem: Problem::Safety,
            allowed: ModeSets::from_sets(vec![0b01, 0b11, 0b10, 0b00, 0b11], 2),
            steps: None,
        }
    }

    /// 2-D, 3 modes, dwell N = 3, reach-avoid with steps, choice; non-ASCII names.
    fn dwell() -> Controller {
        let shape = vec![2u64, 3];
        let states = 6 * 3 * 3;
        Controller {
            spec_hash: 42,
            system: "Schaltsystem ü".into(),
            state_names: vec!["i_l".into(), "v".into()],
            mode_names: vec!["α".into(), "β".into(), "γ".into()],
            spacing: std::f64::consts::SQRT_2 / 4000.0,
            eta: 1.0 / 4000.0,
            epsilon: 0.026,
            tau_s: 0.5,
            lo: vec![3, -7],
            shape,
            dwell_steps: Some(3),
            semantics: Semantics::Choice,
            problem: Problem::ReachAvoid,
            allowed: ModeSets::from_sets((0..states).map(|s| (s % 8) as u8).collect(), 3),
            steps: Some(
                (0..states as u32)
                    .map(|s| if s % 8 == 0 { UNREACHABLE } else { s })
                    .collect(),
            ),
        }
    }

    /// 1-D, 2 modes, dwell N = 2 (the shape of the dwell example), reach-avoid with steps.
    fn dwell_two() -> Controller {
        let states = 7 * 2 * 2; // 28 states · 2 bits = 7 bytes, no padding
        Controller {
            spec_hash: 7,
            system: "two_modes".into(),
            state_names: vec!["x".into()],
            mode_names: vec!["up".into(), "down".into()],
            spacing: 0.5,
            eta: 0.25,
            epsilon: 0.1,
            tau_s: 0.2,
            lo: vec![-3],
            shape: vec![7],
            dwell_steps: Some(2),
            semantics: Semantics::Adversarial,
            problem: Problem::ReachAvoid,
            allowed: ModeSets::from_sets((0..states).map(|s| ((s * 5 + 1) % 4) as u8).collect(), 2),
            steps: Some((0..states as u32).map(|s| s / 3).collect()),
        }
    }

    /// 2-D, 9 modes (mask_bytes = 2), no dwell.
    fn nine() -> Controller {
        let states = 2 * 3;
        let mut allowed = vec![0u8; states * 2];
        allowed[0] = 0xff;
        allowed[1] = 0x01;
        allowed[5] = 0x01; // state 2: only mode 8
        allowed[10] = 0x80;
        Controller {
            spec_hash: u64::MAX,
            system: String::new(),
            state_names: names("x", 2),
            mode_names: names("mode", 9),
            spacing: 1.0,
            eta: 1.0,
            epsilon: 2.0,
            tau_s: 1.0,
            lo: vec![0, 0],
            shape: vec![2, 3],
            dwell_steps: None,
            semantics: Semantics::Adversarial,
            problem: Problem::Safety,
            allowed: ModeSets::from_sets(allowed, 9),
            steps: None,
        }
    }

    /// The reach-and-stay and recurrence variants of `dwell` (version 2 files).
    fn objectives() -> Vec<Controller> {
        [Problem::ReachStay, Problem::Recurrence]
            .into_iter()
            .map(|problem| Controller { problem, ..dwell() })
            .collect()
    }

    fn all() -> Vec<Controller> {
        let mut v = vec![plain(), dwell(), dwell_two(), nine()];
        v.extend(objectives());
        v
    }

    use crate::closed_loop::modeset::tests::reference_pack;

    /// Rewrites the payload length and the CRC after an edit, so that decoding gets past the
    /// checksum and the structural checks are what fire.
    fn reseal(buf: &mut Vec<u8>) {
        buf.truncate(buf.len() - TRAILER);
        let payload = (buf.len() - HEADER) as u64;
        buf[12..20].copy_from_slice(&payload.to_le_bytes());
        let crc = crc32(buf);
        buf.extend_from_slice(&crc.to_le_bytes());
    }

    /// File offsets of the fields after the names, for edits.
    struct Offsets {
        n: usize,
        m: usize,
        dwell: usize,
        semantics: usize,
        spacing: usize,
        lo: usize,
        shape: usize,
        state_names: usize,
        states: usize,
        bits: usize,
        allowed: usize,
        /// One past the last byte of `allowed`.
        allowed_end: usize,
        end: usize,
    }

    fn offsets(c: &Controller) -> Offsets {
        let n = HEADER + 8 + 4 + c.system.len();
        let lo = n + 12 + 3 + 32;
        let shape = lo + 8 * c.dimension();
        let state_names = shape + 8 * c.dimension();
        let strings: usize = c
            .state_names
            .iter()
            .chain(&c.mode_names)
            .map(|s| 4 + s.len())
            .sum();
        let states = state_names + strings;
        let allowed = states + 12;
        let allowed_end = allowed + (c.states() * c.modes()).div_ceil(8);
        let end = allowed_end + c.steps.as_ref().map_or(0, |s| super::steps_len(c, s.len()));
        Offsets {
            n,
            m: n + 4,
            dwell: n + 8,
            semantics: n + 12,
            spacing: n + 15,
            lo,
            shape,
            state_names,
            states,
            bits: states + 8,
            allowed,
            allowed_end,
            end,
        }
    }

    fn patch(buf: &mut Vec<u8>, at: usize, bytes: &[u8]) {
        buf[at..at + bytes.len()].copy_from_slice(bytes);
        reseal(buf);
    }

    /// Encodes `c`, applies `edit`, reseals, decodes.
    fn edited(
        c: &Controller,
        edit: impl FnOnce(&mut Vec<u8>, &Offsets),
    ) -> Result<Controller, FormatError> {
        let mut buf = encode(c);
        edit(&mut buf, &offsets(c));
        reseal(&mut buf);
        decode(&buf)
    }

    #[test]
    fn crc32_check_value() {
        assert_eq!(crc32(b""), 0);
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        // Slicing-by-8 equals the byte-wise definition at every length and alignment.
        let data: Vec<u8> = (0..100u32).map(|i| (i * 37 + 11) as u8).collect();
        for len in 0..data.len() {
            let mut c = !0u32;
            for &b in &data[..len] {
                c = CRC_TABLE[((c ^ b as u32) & 0xff) as usize] ^ (c >> 8);
            }
            assert_eq!(crc32(&data[..len]), !c, "len {len}");
        }
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    #[test]
    fn layout_of_header_and_offsets() {
        for c in all() {
            let buf = encode(&c);
            let o = offsets(&c);
            assert_eq!(&buf[..8], b"SWCCTRL\0");
            assert_eq!(le_u32(&buf[8..12]), version_for(c.problem));
            assert_eq!(le_u64(&buf[12..20]), (buf.len() - MIN_LEN) as u64);
            assert_eq!(o.end + TRAILER, buf.len());
            assert_eq!(le_u64(&buf[20..28]), c.spec_hash);
            assert_eq!(le_u32(&buf[o.n..]) as usize, c.dimension());
            assert_eq!(le_u32(&buf[o.m..]) as usize, c.modes());
            assert_eq!(le_u64(&buf[o.states..]) as usize, c.states());
            assert_eq!(le_u32(&buf[o.bits..]) as usize, c.modes());
            assert_eq!(
                &buf[o.allowed..o.allowed_end],
                &reference_pack(&c.allowed.to_sets(), c.modes())[..]
            );
            assert_eq!(le_u32(&buf[buf.len() - 4..]), crc32(&buf[..buf.len() - 4]));
        }
        assert_eq!(nine().mask_bytes(), 2);
    }

    #[test]
    fn allowed_is_bit_packed() {
        // plain: 5 states × 2 modes = 10 bits. States 0 … 3 fill byte 0 (two bits each, state 0
        // lowest), state 4 takes the low two bits of byte 1; its six high bits are padding.
        let c = plain();
        let buf = encode(&c);
        let o = offsets(&c);
        assert_eq!(&buf[o.allowed..o.allowed_end], &[0b00_10_11_01_u8, 0b11]);
        assert_eq!(o.allowed_end - o.allowed, 2);
        // nine: 6 states × 9 bits = 54 bits in 7 bytes. State 0 = modes 0 … 8 (bits 0 … 8);
        // state 2 = mode 8 only (bit 26); state 5 = mode 7 (bit 52).
        let c = nine();
        let buf = encode(&c);
        let o = offsets(&c);
        assert_eq!(
            &buf[o.allowed..o.allowed_end],
            &[0xff, 0x01, 0x00, 0b100, 0x00, 0x00, 0b1_0000]
        );
        // dwell: 54 states × 3 bits = 162 bits in 21 bytes.
        let c = dwell();
        assert_eq!(offsets(&c).allowed_end - offsets(&c).allowed, 21);
    }

    #[test]
    fn round_trip() {
        for c in all() {
            let buf = encode(&c);
            assert_eq!(decode(&buf), Ok(c.clone()));
            assert_eq!(
                encode(&decode(&buf).unwrap()),
                buf,
                "encoding is deterministic"
            );
        }
    }

    #[test]
    fn write_read_round_trip() {
        let dir = std::env::temp_dir().join(format!("swc-emit-bin-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ctrl.bin");
        for c in all() {
            write(&c, &path).unwrap(); // the second and third overwrite
            assert_eq!(read(&path).unwrap(), c);
        }
        let left: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            left,
            vec![std::ffi::OsString::from("ctrl.bin")],
            "no temporary file left behind"
        );

        // Writing into a missing directory fails and leaves nothing.
        let missing = dir.join("missing").join("ctrl.bin");
        assert!(write(&plain(), &missing).is_err());
        assert!(!dir.join("missing").exists());

        assert!(matches!(
            read(&dir.join("absent.bin")),
            Err(ReadError::Io(_))
        ));
        fs::write(dir.join("junk.bin"), b"hello, world, not a controller").unwrap();
        assert!(matches!(
            read(&dir.join("junk.bin")),
            Err(ReadError::Format(FormatError::BadMagic))
        ));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_truncation_is_rejected() {
        for c in all() {
            let buf = encode(&c);
            for len in 0..buf.len() {
                let e = decode(&buf[..len]).unwrap_err();
                if len < MIN_LEN {
                    assert_eq!(e, FormatError::TooShort { len }, "len {len}");
                } else {
                    assert!(
                        matches!(
                            e,
                            FormatError::LengthMismatch {
                                field: "payload length",
                                ..
                            }
                        ),
                        "len {len}: {e:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn every_flipped_byte_is_rejected() {
        for c in all() {
            let buf = encode(&c);
            for i in 0..buf.len() {
                let mut bad = buf.clone();
                bad[i] ^= 0x01;
                let e = decode(&bad).unwrap_err();
                match i {
                    0..8 => assert_eq!(e, FormatError::BadMagic),
                    8..12 => assert!(matches!(e, FormatError::UnsupportedVersion { .. })),
                    12..20 => assert!(matches!(
                        e,
                        FormatError::LengthMismatch {
                            field: "payload length",
                            ..
                        }
                    )),
                    _ => assert!(
                        matches!(e, FormatError::ChecksumMismatch { .. }),
                        "byte {i}: {e:?}"
                    ),
                }
            }
        }
    }

    #[test]
    fn wrong_magic() {
        let mut buf = encode(&plain());
        buf[..8].copy_from_slice(b"SWCCTRL1");
        reseal(&mut buf);
        assert_eq!(decode(&buf), Err(FormatError::BadMagic));
        assert_eq!(decode(b"PK\x03\x04"), Err(FormatError::TooShort { len: 4 }));
        assert_eq!(decode(&[0u8; 100]), Err(FormatError::BadMagic));
    }

    #[test]
    fn wrong_version() {
        for v in [0u32, 3, u32::MAX] {
            let mut buf = encode(&dwell());
            patch(&mut buf, 8, &v.to_le_bytes());
            assert_eq!(
                decode(&buf),
                Err(FormatError::UnsupportedVersion { found: v })
            );
        }
    }

    #[test]
    fn versions_and_objectives() {
        // Safety and reach-avoid stay version 1; the new objectives are version 2.
        assert_eq!(le_u32(&encode(&plain())[8..12]), 1);
        assert_eq!(le_u32(&encode(&dwell())[8..12]), 1);
        for c in objectives() {
            let buf = encode(&c);
            assert_eq!(le_u32(&buf[8..12]), 2);
            assert_eq!(decode(&buf), Ok(c.clone()));
            // Version 1 has no such problem.
            let mut v1 = buf.clone();
            patch(&mut v1, 8, &1u32.to_le_bytes());
            assert_eq!(decode(&v1), Err(FormatError::Invalid { field: "problem" }));
            // And these problems carry steps.
            let mut none = c.clone();
            none.steps = None;
            assert_eq!(
                decode(&encode(&none)),
                Err(FormatError::Invalid { field: "has_steps" })
            );
        }
        // Version 2 holds only its own problems.
        let mut v2 = encode(&dwell());
        patch(&mut v2, 8, &2u32.to_le_bytes());
        assert_eq!(decode(&v2), Err(FormatError::Invalid { field: "problem" }));
        // Version 2 stores steps in the narrowest width that keeps all ones for "losing".
        for (max, width) in [
            (0u32, 1usize),
            (254, 1),
            (255, 2),
            (65534, 2),
            (65535, 4),
            (u32::MAX - 1, 4),
        ] {
            let mut c = objectives()[0].clone();
            let st = c.steps.as_mut().unwrap();
            st[1] = max;
            for k in st.iter_mut().skip(2) {
                if *k != UNREACHABLE {
                    *k = 0;
                }
            }
            let buf = encode(&c);
            let o = offsets(&c);
            assert_eq!(buf[o.allowed_end] as usize, width, "max {max}");
            assert_eq!(o.end - o.allowed_end, 1 + width * c.states());
            assert_eq!(decode(&buf), Ok(c.clone()), "max {max}");
            let mut bad = buf.clone();
            patch(&mut bad, o.allowed_end, &[3]);
            assert_eq!(
                decode(&bad),
                Err(FormatError::Invalid {
                    field: "steps_width"
                })
            );
        }
    }

    #[test]
    fn declared_payload_length_must_match() {
        let buf = encode(&plain());
        let actual = (buf.len() - MIN_LEN) as u64;
        for declared in [0, actual - 1, actual + 1, u64::MAX] {
            let mut bad = buf.clone();
            bad[12..20].copy_from_slice(&declared.to_le_bytes());
            let l = bad.len();
            let crc = crc32(&bad[..l - 4]);
            bad[l - 4..].copy_from_slice(&crc.to_le_bytes());
            assert_eq!(
                decode(&bad),
                Err(FormatError::LengthMismatch {
                    field: "payload length",
                    expected: actual,
                    found: declared
                })
            );
        }
        // Bytes after the checksum.
        let mut long = buf.clone();
        long.push(0);
        assert!(matches!(
            decode(&long),
            Err(FormatError::LengthMismatch {
                field: "payload length",
                ..
            })
        ));
    }

    #[test]
    fn huge_string_length_is_truncated_not_allocated() {
        let e = edited(&plain(), |b, _| {
            b[28..32].copy_from_slice(&u32::MAX.to_le_bytes())
        });
        assert!(
            matches!(
                e,
                Err(FormatError::Truncated {
                    field: "system",
                    need: 0xFFFF_FFFF,
                    ..
                })
            ),
            "{e:?}"
        );
        let e = edited(&dwell(), |b, o| {
            b[o.state_names..o.state_names + 4].copy_from_slice(&u32::MAX.to_le_bytes())
        });
        assert!(
            matches!(
                e,
                Err(FormatError::Truncated {
                    field: "state name",
                    ..
                })
            ),
            "{e:?}"
        );
    }

    #[test]
    fn huge_counts_are_rejected_before_allocating() {
        // n and m near 2³²: the name lists cannot fit.
        let e = edited(&plain(), |b, o| {
            b[o.n..o.n + 4].copy_from_slice(&u32::MAX.to_le_bytes())
        });
        assert!(
            matches!(e, Err(FormatError::Truncated { field: "lo", .. })),
            "{e:?}"
        );
        let e = edited(&plain(), |b, o| {
            b[o.m..o.m + 4].copy_from_slice(&u32::MAX.to_le_bytes())
        });
        assert!(
            matches!(
                e,
                Err(FormatError::Truncated {
                    field: "mode names",
                    ..
                })
            ),
            "{e:?}"
        );
        // A stored states count that disagrees with the shape.
        let e = edited(&plain(), |b, o| {
            b[o.states..o.states + 8].copy_from_slice(&u64::MAX.to_le_bytes())
        });
        assert_eq!(
            e,
            Err(FormatError::LengthMismatch {
                field: "states",
                expected: 5,
                found: u64::MAX
            })
        );
        // A consistent but huge lattice: 2⁴⁰ states whose masks are not in the file.
        let e = edited(&plain(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
            b[o.states..o.states + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
        });
        assert!(
            matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 1 << 38),
            "{e:?}"
        );
        // The same for 9 modes (3·2³⁹ states × 9 bits) and for 3 modes with dwell N = 3
        // (9·2⁴⁰ states × 3 bits): not a multiple of one byte per state.
        let e = edited(&nine(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 39).to_le_bytes());
            b[o.states..o.states + 8].copy_from_slice(&(3u64 << 39).to_le_bytes());
        });
        assert!(
            matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 27 << 36),
            "{e:?}"
        );
        let e = edited(&dwell(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 40).to_le_bytes());
            b[o.shape + 8..o.shape + 16].copy_from_slice(&1u64.to_le_bytes());
            b[o.states..o.states + 8].copy_from_slice(&(9u64 << 40).to_le_bytes());
        });
        assert!(
            matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 27 << 37),
            "{e:?}"
        );
        // states fits in 64 bits but states × m does not.
        let e = edited(&plain(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 63).to_le_bytes());
            b[o.states..o.states + 8].copy_from_slice(&(1u64 << 63).to_le_bytes());
        });
        assert_eq!(e, Err(FormatError::Invalid { field: "states" }));
        // Shape product overflow.
        let e = edited(&nine(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 33).to_le_bytes());
            b[o.shape + 8..o.shape + 16].copy_from_slice(&(1u64 << 33).to_le_bytes());
        });
        assert_eq!(e, Err(FormatError::Invalid { field: "shape" }));
        // points × m × N overflow.
        let e = edited(&dwell(), |b, o| {
            b[o.shape..o.shape + 8].copy_from_slice(&(1u64 << 62).to_le_bytes());
            b[o.shape + 8..o.shape + 16].copy_from_slice(&1u64.to_le_bytes());
        });
        assert_eq!(e, Err(FormatError::Invalid { field: "states" }));
    }

    #[test]
    fn trailing_bytes_in_payload() {
        for c in all() {
            let e = edited(&c, |b, o| {
                b.splice(o.end..o.end, [7, 7, 7]);
            });
            assert_eq!(e, Err(FormatError::TrailingBytes { count: 3 }));
        }
    }

    #[test]
    fn invalid_values() {
        let inv = |field| Err(FormatError::Invalid { field });
        let p = plain();
        assert_eq!(edited(&p, |b, o| b[o.n..o.n + 4].fill(0)), inv("n"));
        assert_eq!(edited(&p, |b, o| b[o.m..o.m + 4].fill(0)), inv("m"));
        assert_eq!(edited(&p, |b, o| b[o.semantics] = 2), inv("semantics"));
        assert_eq!(edited(&p, |b, o| b[o.semantics + 1] = 9), inv("problem"));
        assert_eq!(edited(&p, |b, o| b[o.semantics + 2] = 2), inv("has_steps"));
        for (k, field) in ["spacing", "eta", "epsilon", "tau_s"]
            .into_iter()
            .enumerate()
        {
            for v in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
                let e = edited(&p, |b, o| {
                    let at = o.spacing + 8 * k;
                    b[at..at + 8].copy_from_slice(&v.to_le_bytes())
                });
                assert_eq!(e, inv(field), "{field} = {v}");
            }
        }
        assert_eq!(
            edited(&p, |b, o| b[o.shape..o.shape + 8].fill(0)),
            inv("shape")
        );
        assert_eq!(
            edited(&p, |b, o| b[o.lo..o.lo + 8]
                .copy_from_slice(&i64::MAX.to_le_bytes())),
            inv("lo")
        );
        // Non-UTF-8 text.
        assert_eq!(edited(&p, |b, _| b[32] = 0xff), inv("system"));
        assert_eq!(
            edited(&p, |b, o| b[o.state_names + 4] = 0xc3),
            inv("state name")
        );
        // A padding bit after the last state's modes (plain: 10 bits, so bits 2 … 7 of the
        // last byte; nine: 54 bits, bits 6 and 7).
        assert_eq!(
            edited(&p, |b, o| b[o.allowed_end - 1] |= 0b100),
            inv("allowed")
        );
        assert_eq!(
            edited(&nine(), |b, o| b[o.allowed_end - 1] |= 0b0100_0000),
            inv("allowed")
        );
        // A bits value other than m (the old mask_bytes, 8·mask_bytes, 0, huge).
        for (c, m) in [(nine(), 9u64), (plain(), 2), (dwell(), 3)] {
            for found in [0u32, 1, 2, 8, 16, m as u32 + 1, u32::MAX] {
                if found as u64 == m {
                    continue;
                }
                assert_eq!(
                    edited(&c, |b, o| b[o.bits..o.bits + 4]
                        .copy_from_slice(&found.to_le_bytes())),
                    Err(FormatError::LengthMismatch {
                        field: "bits",
                        expected: m,
                        found: found as u64
                    })
                );
            }
        }
    }

    #[test]
    fn every_padding_bit_is_rejected() {
        for c in all() {
            let o = offsets(&c);
            let used = c.states() * c.modes() % 8;
            if used == 0 {
                continue; // dwell_two: 56 bits, no padding
            }
            for bit in used..8 {
                assert_eq!(
                    edited(&c, |b, o| b[o.allowed_end - 1] |= 1 << bit),
                    Err(FormatError::Invalid { field: "allowed" }),
                    "bit {bit}"
                );
            }
            // The last used bit is data, not padding: setting it changes the controller.
            let mut buf = encode(&c);
            buf[o.allowed_end - 1] ^= 1 << (used - 1);
            reseal(&mut buf);
            let d = decode(&buf).unwrap();
            let s = c.states() - 1;
            let p = c.modes() - 1;
            assert_ne!(d.is_allowed(s, p), c.is_allowed(s, p));
        }
    }

    /// xorshift64*: deterministic pseudo-random bytes for the packing tests.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
        }
    }

    /// `states` allowed sets of m modes: random (density about `percent` %), or all full.
    fn random_allowed(rng: &mut Rng, states: usize, m: usize, percent: u64) -> Vec<u8> {
        let mask_bytes = m.div_ceil(8);
        let mut allowed = vec![0u8; states * mask_bytes];
        for s in 0..states {
            for p in 0..m {
                if rng.next() % 100 < percent {
                    allowed[s * mask_bytes + p / 8] |= 1 << (p % 8);
                }
            }
        }
        allowed
    }

    /// 1-D, `states` lattice points, m modes, no dwell.
    fn lattice(states: usize, m: usize, allowed: Vec<u8>) -> Controller {
        Controller {
            spec_hash: (states * 31 + m) as u64,
            system: "random".into(),
            state_names: vec!["x".into()],
            mode_names: names("p", m),
            spacing: 1.0,
            eta: 0.5,
            epsilon: 0.25,
            tau_s: 0.1,
            lo: vec![0],
            shape: vec![states as u64],
            dwell_steps: None,
            semantics: Semantics::Choice,
            problem: Problem::Safety,
            allowed: ModeSets::from_sets(allowed, m),
            steps: None,
        }
    }

    #[test]
    fn random_masks_round_trip() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let counts = [
            1usize, 2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 63, 64, 65, 100, 257, 1000,
        ];
        for m in 1..=10 {
            for &states in &counts {
                for percent in [0, 10, 50, 90, 100] {
                    let sets = random_allowed(&mut rng, states, m, percent);
                    let c = lattice(states, m, sets.clone());
                    let buf = encode(&c);
                    let o = offsets(&c);
                    let reference = reference_pack(&sets, m);
                    assert_eq!(reference.len(), (states * m).div_ceil(8));
                    assert_eq!(
                        &buf[o.allowed..o.allowed_end],
                        &reference[..],
                        "m {m}, {states} states"
                    );
                    assert_eq!(o.end + TRAILER, buf.len());
                    assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {states} states");
                    assert_eq!(decode(&buf).unwrap().allowed.to_sets(), sets);
                    // Any set padding bit is rejected.
                    let used = states * m % 8;
                    if used != 0 {
                        let mut bad = buf.clone();
                        bad[o.allowed_end - 1] |= 0x80;
                        reseal(&mut bad);
                        assert_eq!(decode(&bad), Err(FormatError::Invalid { field: "allowed" }));
                    }
                }
            }
        }
        // With dwell time and steps: states = points · m · N.
        for m in 1..=10 {
            for (points, n) in [(1u64, 1u32), (3, 2), (5, 3), (7, 1)] {
                let states = points as usize * m * n as usize;
                let mut c = lattice(states, m, random_allowed(&mut rng, states, m, 50));
                c.shape = vec![points];
                c.dwell_steps = Some(n);
                c.problem = Problem::ReachAvoid;
                c.steps = Some((0..states as u32).map(|s| s ^ 0x55).collect());
                let buf = encode(&c);
                assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {points} × {n}");
                assert_eq!(
                    buf.len(),
                    offsets(&c).end + TRAILER,
                    "m {m}, {points} × {n}"
                );
            }
        }
        // The generic paths for wider sets, byte-aligned or not.
        for m in [15usize, 16, 17, 24, 31] {
            for &states in &counts {
                let sets = random_allowed(&mut rng, states, m, 50);
                let c = lattice(states, m, sets.clone());
                let buf = encode(&c);
                assert_eq!(decode(&buf), Ok(c.clone()), "m {m}, {states} states");
                let o = offsets(&c);
                assert_eq!(
                    &buf[o.allowed..o.allowed_end],
                    &reference_pack(&sets, m)[..]
                );
                assert_eq!(decode(&buf).unwrap().allowed.to_sets(), sets);
            }
        }
    }

    #[test]
    fn steps_and_dwell_lengths() {
        // has_steps set without steps in the file.
        let e = edited(&plain(), |b, o| b[o.semantics + 2] = 1);
        assert_eq!(
            e,
            Err(FormatError::Truncated {
                field: "steps",
                need: 20,
                have: 0
            })
        );
        // Steps cleared: their bytes become trailing.
        let d = dwell();
        let e = edited(&d, |b, o| b[o.semantics + 2] = 0);
        assert_eq!(e, Err(FormatError::TrailingBytes { count: 4 * 54 }));
        // Dwell removed: states no longer match.
        let e = edited(&d, |b, o| b[o.dwell..o.dwell + 4].fill(0));
        assert_eq!(
            e,
            Err(FormatError::LengthMismatch {
                field: "states",
                expected: 6,
                found: 54
            })
        );
    }

    #[test]
    fn every_error_has_wording() {
        let errors = [
            FormatError::TooShort { len: 3 },
            FormatError::BadMagic,
            FormatError::UnsupportedVersion { found: 7 },
            FormatError::ChecksumMismatch {
                stored: 1,
                computed: 2,
            },
            FormatError::Truncated {
                field: "allowed",
                need: 10,
                have: 2,
            },
            FormatError::LengthMismatch {
                field: "states",
                expected: 5,
                found: 6,
            },
            FormatError::Invalid { field: "eta" },
            FormatError::TrailingBytes { count: 3 },
        ];
        for e in errors {
            let s = e.to_string();
            assert!(s.len() > 20, "{s}");
            assert!(!s.contains('{'), "{s}");
        }
        assert_eq!(
            FormatError::UnsupportedVersion { found: 7 }.to_string(),
            "ctrl.bin format version 7 is not supported (this swc reads versions 1 to 2); \
             rebuild the controller with this swc"
        );
    }
}
