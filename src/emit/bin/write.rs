//! Writing ctrl.bin: the header and names from a small buffer, then the packed sets and the
//! steps streamed, checksummed on the way ([`encode_to`]); [`write`] through `emit`'s atomic write.

use super::crc::Checksummed;
use super::*;

/// Bytes per stored steps value: 4 in version 1; in version 2 the narrowest of 1, 2, 4 whose
/// all-ones value (losing) is above every finite steps.
fn steps_width(c: &Controller) -> usize {
    let most = c
        .steps
        .iter()
        .flatten()
        .filter(|&&k| k != UNREACHABLE)
        .max()
        .copied();
    width_for(version_of(c), most)
}

/// [`steps_width`] in `version` with `most` the largest finite steps (none: no finite steps).
fn width_for(version: u32, most: Option<u32>) -> usize {
    if version < 2 {
        return 4;
    }
    match most.unwrap_or(0) {
        0..0xff => 1,
        0xff..0xffff => 2,
        _ => 4,
    }
}

/// Bytes of the stored steps of `states` states (with the width byte in version 2).
#[cfg(test)]
pub(super) fn steps_len(c: &Controller, states: usize) -> usize {
    let w = steps_width(c);
    w * states + (version_of(c) >= 2) as usize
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
    stream(c, &head(c, false, None), out, None, None)
}

/// The bytes before the allowed sets (header and payload length included) and how the steps are
/// stored: every invariant of `c` asserted, before anything is written.
struct Head {
    bytes: Vec<u8>,
    version: u32,
    width: usize,
    /// Bytes of the packed allowed sets.
    packed_len: usize,
}

/// The sets handed to [`write_streamed`]: called with a sink that takes the packed stream piece
/// by piece, in order.
pub type Pieces<'a> = dyn FnMut(&mut dyn FnMut(&[u8]) -> io::Result<()>) -> io::Result<()> + 'a;

/// The steps of a target game handed to [`write_streamed`], one value per state in order
/// ([`UNREACHABLE`] for a losing one), piece by piece.
pub type StepPieces<'a> =
    dyn FnMut(&mut dyn FnMut(&[u32]) -> io::Result<()>) -> io::Result<()> + 'a;

/// The steps of [`write_streamed`]: the largest finite value (none: every state loses), which
/// fixes their width in the header, and the values.
pub struct StreamedSteps<'a, 'b> {
    pub most: Option<u32>,
    pub pieces: &'a mut StepPieces<'b>,
}

/// `streamed`: the sets are not in `c` (which then holds none) but come in pieces; `steps`:
/// neither are the steps (`Some(most)`, the largest finite one, if they come in pieces).
fn head(c: &Controller, streamed: bool, steps: Option<Option<u32>>) -> Head {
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
    let lattice = match &c.cells {
        None => vec![c.spacing, c.eta, c.epsilon, c.tau_s],
        Some(g) => {
            assert!(
                c.lo.iter().all(|&l| l == 0) && g.counts == c.shape && g.dimension() == n,
                "ctrl.bin: cells that disagree with the shape"
            );
            assert!(
                cells_ok(&g.origin, &g.widths, &c.shape),
                "ctrl.bin: cells out of range"
            );
            vec![c.tau_s]
        }
    };
    for (i, &lo) in c.lo.iter().enumerate() {
        assert!(
            c.cells.is_some() || lattice_axis_ok(lo, c.shape[i], c.spacing),
            "ctrl.bin: lattice axis {i} out of range"
        );
    }
    for &v in &lattice {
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
    if streamed {
        assert!(
            c.allowed.states() == 0 && c.steps.is_none(),
            "ctrl.bin: streamed sets, and sets or steps in the controller"
        );
    } else if steps.is_some() {
        panic!("ctrl.bin: streamed steps without streamed sets");
    } else {
        assert!(
            c.allowed.modes() == m && c.allowed.states() == states,
            "ctrl.bin: allowed has the wrong length"
        );
        debug_assert_eq!(c.allowed.packed().len(), packed_len);
    }
    if let Some(steps) = &c.steps {
        assert_eq!(steps.len(), states, "ctrl.bin: steps has the wrong length");
    }

    let names: usize = c
        .state_names
        .iter()
        .chain(&c.mode_names)
        .map(|s| 4 + s.len())
        .sum();
    let version = version_of(c);
    let width = match steps {
        Some(most) => width_for(version, most),
        None => steps_width(c),
    };
    let has_steps = c.steps.is_some() || steps.is_some();
    let steps_len = if has_steps {
        (version >= 2) as usize + width * states
    } else {
        0
    };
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
    p.push(has_steps as u8);
    for v in lattice {
        put_f64(&mut p, v);
    }
    for &lo in &c.lo {
        p.extend_from_slice(&lo.to_le_bytes());
    }
    for &k in &c.shape {
        put_u64(&mut p, k);
    }
    if let Some(g) = &c.cells {
        for &v in g.origin.iter().chain(&g.widths) {
            put_f64(&mut p, v);
        }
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
        packed_len,
    }
}

/// Writes `head`, the sets (of `c`, or the `pieces`) and the steps of `c`, and the CRC-32 of all
/// of it.
fn stream(
    c: &Controller,
    head: &Head,
    out: &mut dyn io::Write,
    pieces: Option<&mut Pieces>,
    steps: Option<&mut StepPieces>,
) -> io::Result<()> {
    let (version, width) = (head.version, head.width);
    let payload = le_u64(&head.bytes[12..20]);
    let mut w = Checksummed {
        out,
        crc: !0u32,
        written: 0,
    };
    w.put(&head.bytes)?;
    match pieces {
        None => w.put(c.allowed.packed())?,
        Some(pieces) => {
            let before = w.written;
            pieces(&mut |bytes| w.put(bytes))?;
            assert_eq!(
                w.written - before,
                head.packed_len as u64,
                "ctrl.bin: the streamed sets' length"
            );
        }
    }
    let losing = losing_value(width);
    let mut block = Vec::with_capacity(width << 14);
    let mut put_steps = |w: &mut Checksummed, values: &[u32]| -> io::Result<()> {
        for chunk in values.chunks(1 << 14) {
            block.clear();
            for &s in chunk {
                let v = if s == UNREACHABLE { losing } else { s };
                block.extend_from_slice(&v.to_le_bytes()[..width]);
            }
            w.put(&block)?;
        }
        Ok(())
    };
    if (c.steps.is_some() || steps.is_some()) && version >= 2 {
        w.put(&[width as u8])?;
    }
    if let Some(values) = &c.steps {
        put_steps(&mut w, values)?;
    } else if let Some(pieces) = steps {
        let before = w.written;
        pieces(&mut |values| put_steps(&mut w, values))?;
        assert_eq!(
            w.written - before,
            (width * c.states()) as u64,
            "ctrl.bin: the streamed steps' length"
        );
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
    let head = head(c, false, None);
    crate::emit::write_atomic_with(path, &mut |w| stream(c, &head, w, None, None))
}

/// [`write`] of a controller whose allowed sets (and steps) arrive in pieces (the distributed
/// synthesis: each rank's slab in turn, never the whole lattice's sets in one process): `c`
/// holds everything else (`c.allowed` of no state, no steps), `pieces` hands the packed stream
/// on in order, and `steps` the steps of a target game. The bytes are those of [`write`] for `c`
/// with those sets and steps.
///
/// # Panics
///
/// As [`encode_to`], and if the pieces do not add up to the sets' (or the steps') length.
pub fn write_streamed(
    c: &Controller,
    path: &Path,
    pieces: &mut Pieces,
    steps: Option<StreamedSteps>,
) -> io::Result<()> {
    let (most, mut steps) = match steps {
        Some(s) => (Some(s.most), Some(s.pieces)),
        None => (None, None),
    };
    let head = head(c, true, most);
    crate::emit::write_atomic_with(path, &mut |w| {
        stream(c, &head, w, Some(&mut *pieces), steps.as_deref_mut())
    })
}
