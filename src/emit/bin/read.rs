//! Reading ctrl.bin: no further than the header declares ([`read_declared`]), then every field
//! validated before anything is allocated for it ([`decode`]).

use super::crc::crc32;
use super::*;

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
        (0, 1 | 3) => Problem::Safety,
        (1, 1 | 3) => Problem::ReachAvoid,
        (2, 2 | 3) => Problem::ReachStay,
        (3, 2 | 3) => Problem::Recurrence,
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
    // Version 3 (cells) has no lattice parameters.
    let on_cells = version >= 3;
    let (spacing, eta, epsilon) = if on_cells {
        (0.0, 0.0, 0.0)
    } else {
        (
            r.positive("spacing")?,
            r.positive("eta")?,
            r.positive("epsilon")?,
        )
    };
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
    let cells = if on_cells {
        if lo.iter().any(|&l| l != 0) {
            return Err(FormatError::Invalid { field: "lo" });
        }
        r.need("cells", n as u64 * 16)?;
        let mut v = Vec::with_capacity(2 * n as usize);
        for _ in 0..2 * n {
            v.push(f64::from_le_bytes(r.array("cells")?));
        }
        let widths = v.split_off(n as usize);
        if !cells_ok(&v, &widths, &shape) {
            return Err(FormatError::Invalid { field: "cells" });
        }
        Some(crate::lattice::CellGrid {
            origin: v,
            widths,
            counts: shape.clone(),
        })
    } else {
        if !lo
            .iter()
            .zip(&shape)
            .all(|(&l, &k)| lattice_axis_ok(l, k, spacing))
        {
            return Err(FormatError::Invalid { field: "lo" });
        }
        None
    };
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
        cells,
    })
}
