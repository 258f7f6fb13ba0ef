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
//! (0 adversarial, 1 choice); problem u8 (0 safety, 1 reach-avoid); has_steps u8; spacing, eta,
//! epsilon, tau_s f64; lo\[n\] i64; shape\[n\] u64; n state names; m mode names (a string is a
//! u32 byte length and that many UTF-8 bytes); states u64; mask_bytes u32; allowed
//! (states × mask_bytes bytes); and, if has_steps, steps u32 × states.
//!
//! The loader never panics and never allocates more than the input justifies: it checks the
//! magic, the version, the declared payload length and the checksum before parsing, and every
//! count against the bytes left before allocating. Errors are [`FormatError`] variants holding
//! facts; all their wording is in its `Display` impl.

use std::ffi::OsString;
use std::fmt;
use std::fs;
use std::io::{self, Write as _};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::controller::{Controller, Problem};
use crate::syntax::ast::Semantics;

/// The first 8 bytes of every ctrl.bin.
pub const MAGIC: [u8; 8] = *b"SWCCTRL\0";

/// The format version this build writes, and the only one it reads.
pub const VERSION: u32 = 1;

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
    /// whose product overflows, a non-finite or non-positive parameter, set bits above m, ….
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
                "ctrl.bin format version {found} is not supported (this swc reads version \
                 {VERSION}); rebuild the controller with this swc"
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
                    "problem" => "must be 0 (safety) or 1 (reach-avoid)",
                    "has_steps" => "must be 0 or 1",
                    "spacing" | "eta" | "epsilon" | "tau_s" => "must be finite and positive",
                    "shape" => {
                        "every entry must be at least 1 and their product must fit in 64 bits"
                    }
                    "lo" => "+ shape − 1 must fit in an i64, with finite coordinates",
                    "states" => "points × modes × dwell steps must fit in 64 bits",
                    "allowed" => "bits above the last mode must be zero",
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
    let t = &CRC_SLICES;
    let mut c = !0u32;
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
    !c
}

// ---- writing --------------------------------------------------------------------------------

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

/// The ctrl.bin bytes of `c`.
///
/// # Panics
///
/// If `c` breaks an invariant the loader checks (sizes that disagree, no state variable or no
/// mode, `dwell_steps == Some(0)`, a non-positive parameter, bits set above the last mode, …):
/// that is a bug in whatever built `c`, and writing the file would only defer the error.
pub fn encode(c: &Controller) -> Vec<u8> {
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
    let mask_bytes = c.mask_bytes();
    assert_eq!(
        c.allowed.len(),
        states * mask_bytes,
        "ctrl.bin: allowed has the wrong length"
    );
    assert!(
        high_bits_clear(&c.allowed, m),
        "ctrl.bin: allowed bits set above the last mode"
    );
    if let Some(steps) = &c.steps {
        assert_eq!(steps.len(), states, "ctrl.bin: steps has the wrong length");
    }

    let names: usize = c
        .state_names
        .iter()
        .chain(&c.mode_names)
        .map(|s| 4 + s.len())
        .sum();
    let steps_len = c.steps.as_ref().map_or(0, |s| 4 * s.len());
    // The header first, with the payload length patched in at the end: one buffer, one copy of
    // the (megabytes of) allowed sets.
    let mut p = Vec::with_capacity(
        MIN_LEN
            + 8
            + 4
            + c.system.len()
            + 4 * 3
            + 3
            + 8 * 4
            + 16 * n
            + names
            + 12
            + c.allowed.len()
            + steps_len,
    );
    p.extend_from_slice(&MAGIC);
    put_u32(&mut p, VERSION);
    put_u64(&mut p, 0);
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
    put_u32(&mut p, mask_bytes as u32);
    p.extend_from_slice(&c.allowed);
    if let Some(steps) = &c.steps {
        for &s in steps {
            put_u32(&mut p, s);
        }
    }
    let payload = (p.len() - HEADER) as u64;
    p[12..20].copy_from_slice(&payload.to_le_bytes());
    let crc = crc32(&p);
    put_u32(&mut p, crc);
    p
}

/// Distinguishes the temporary files of concurrent writes within one process.
static WRITES: AtomicU64 = AtomicU64::new(0);

/// Writes `c` to `path` atomically: into a temporary file in the same directory (named after the
/// target and the process id), flushed to disk, then renamed onto `path`. A crash leaves either
/// the old file or the new one under `path`, never a partial one; on error the temporary file is
/// removed.
pub fn write(c: &Controller, path: &Path) -> io::Result<()> {
    let bytes = encode(c);
    let Some(name) = path.file_name() else {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} does not name a file", path.display()),
        ));
    };
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(
        ".{}.{}.tmp",
        std::process::id(),
        WRITES.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(true)
            .open(&tmp)?;
        f.write_all(&bytes)?;
        f.sync_all()?;
        drop(f);
        fs::rename(&tmp, path)
    })();
    match result {
        Ok(()) => {
            sync_parent(path);
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Makes the rename durable where the platform allows it (best effort: the file under `path`
/// is complete either way).
fn sync_parent(path: &Path) {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if let Ok(d) = fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

// ---- reading --------------------------------------------------------------------------------

/// Reads and validates the ctrl.bin at `path`.
pub fn read(path: &Path) -> Result<Controller, ReadError> {
    let bytes = fs::read(path)?;
    Ok(decode(&bytes)?)
}

fn le_u32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

fn le_u64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Parses and validates ctrl.bin bytes. Never panics; allocates at most about the input's size.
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
    if version != VERSION {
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
    payload(&bytes[HEADER..len - TRAILER])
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

/// No mask has a bit set for a mode ≥ m (only the last byte of a mask can).
fn high_bits_clear(allowed: &[u8], m: usize) -> bool {
    let mask_bytes = m.div_ceil(8);
    if m % 8 == 0 || mask_bytes == 0 {
        return true;
    }
    let high = !((1u8 << (m % 8)) - 1);
    allowed
        .chunks_exact(mask_bytes)
        .all(|mask| mask[mask_bytes - 1] & high == 0)
}

fn payload(bytes: &[u8]) -> Result<Controller, FormatError> {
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
    let problem = match r.u8("problem")? {
        0 => Problem::Safety,
        1 => Problem::ReachAvoid,
        _ => return Err(FormatError::Invalid { field: "problem" }),
    };
    let has_steps = match r.u8("has_steps")? {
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
    let mask_bytes = (m as u64).div_ceil(8);
    let stored_mask_bytes = r.u32("mask_bytes")?;
    if stored_mask_bytes as u64 != mask_bytes {
        return Err(FormatError::LengthMismatch {
            field: "mask_bytes",
            expected: mask_bytes,
            found: stored_mask_bytes as u64,
        });
    }
    let allowed_len = states
        .checked_mul(mask_bytes)
        .ok_or(FormatError::Invalid { field: "states" })?;
    let allowed = r.take("allowed", allowed_len)?;
    if !high_bits_clear(allowed, m as usize) {
        return Err(FormatError::Invalid { field: "allowed" });
    }
    let allowed = allowed.to_vec();
    let steps = if has_steps {
        let steps_len = states
            .checked_mul(4)
            .ok_or(FormatError::Invalid { field: "steps" })?;
        let raw = r.take("steps", steps_len)?;
        Some(
            raw.chunks_exact(4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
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
    use crate::controller::UNREACHABLE;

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
            allowed: vec![0b01, 0b11, 0b10, 0b00, 0b11],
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
            allowed: (0..states).map(|s| (s % 8) as u8).collect(),
            steps: Some(
                (0..states as u32)
                    .map(|s| if s % 8 == 0 { UNREACHABLE } else { s })
                    .collect(),
            ),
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
            allowed,
            steps: None,
        }
    }

    fn all() -> Vec<Controller> {
        vec![plain(), dwell(), nine()]
    }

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
        mask_bytes: usize,
        allowed: usize,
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
        let end = allowed + c.allowed.len() + c.steps.as_ref().map_or(0, |s| 4 * s.len());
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
            mask_bytes: states + 8,
            allowed,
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
            assert_eq!(le_u32(&buf[8..12]), VERSION);
            assert_eq!(le_u64(&buf[12..20]), (buf.len() - MIN_LEN) as u64);
            assert_eq!(o.end + TRAILER, buf.len());
            assert_eq!(le_u64(&buf[20..28]), c.spec_hash);
            assert_eq!(le_u32(&buf[o.n..]) as usize, c.dimension());
            assert_eq!(le_u32(&buf[o.m..]) as usize, c.modes());
            assert_eq!(le_u64(&buf[o.states..]) as usize, c.states());
            assert_eq!(le_u32(&buf[o.mask_bytes..]) as usize, c.mask_bytes());
            assert_eq!(&buf[o.allowed..o.allowed + c.allowed.len()], &c.allowed[..]);
            assert_eq!(le_u32(&buf[buf.len() - 4..]), crc32(&buf[..buf.len() - 4]));
        }
        assert_eq!(nine().mask_bytes(), 2);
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
            vec![OsString::from("ctrl.bin")],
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
        for v in [0u32, 2, u32::MAX] {
            let mut buf = encode(&dwell());
            patch(&mut buf, 8, &v.to_le_bytes());
            assert_eq!(
                decode(&buf),
                Err(FormatError::UnsupportedVersion { found: v })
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
            matches!(e, Err(FormatError::Truncated { field: "allowed", need, .. }) if need == 1 << 40),
            "{e:?}"
        );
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
        // A mode bit above m (plain has 2 modes; nine has 9).
        assert_eq!(edited(&p, |b, o| b[o.allowed + 1] |= 0b100), inv("allowed"));
        assert_eq!(
            edited(&nine(), |b, o| b[o.allowed + 3] |= 0b10),
            inv("allowed")
        );
        // A wrong mask width.
        assert_eq!(
            edited(&nine(), |b, o| b[o.mask_bytes] = 1),
            Err(FormatError::LengthMismatch {
                field: "mask_bytes",
                expected: 2,
                found: 1
            })
        );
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
            "ctrl.bin format version 7 is not supported (this swc reads version 1); rebuild \
             the controller with this swc"
        );
    }
}
