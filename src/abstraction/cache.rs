//! A saved abstraction (`swc synth --abstraction-cache FILE`, issue 35): the stored successor
//! tables written to a file after they are built, and read back instead of built when a later
//! spec has the same abstraction — a user trying objectives, sets or semantics on one system
//! pays for the abstraction once (47 s per variant of a 6.86·10⁶-point pendulum before).
//!
//! **When a file is used.** The abstraction is a function of exactly what [`super::build`]
//! reads: the lattice (lowest index and points per axis, the spacing h), η, and per mode its
//! flow — Φ and ψ of an affine mode, the Taylor integrator (tape, degree, steps, step) of a
//! nonlinear one. The sets, the objective, the semantics, the dwell time and the certificate's
//! other consequences do not enter it (the dwell product is walked, not stored). The file
//! carries [`key`], a 128-bit FNV-1a hash of a text that spells every one of those inputs bit
//! for bit (floats by their bits, the tape by its derived `Debug`), with this swc's version and
//! the file format's; a file with another key is not read further.
//!
//! **Checks before use.** The file's declared sizes are compared with the spec's lattice and
//! the memory budget before anything is allocated; every row must be increasing and within the
//! lattice; the 64-bit checksum over the whole file must match (accidental damage); and the rows
//! of every 16th block of [`super::CHUNK`] points of every mode (and the last block) are
//! computed again from the spec and must be equal — so a file written by a build with other
//! numerics (a changed swc) is caught even if its version string is the same. A file that fails
//! any check is rebuilt and replaced, with the reason reported. A cache file is trusted like the
//! program itself against deliberate forgery (the checksum is not cryptographic): take one only
//! from your own runs; `swc verify` checks any controller against the spec independently.
//!
//! **Layout** (little-endian): the magic `SWCABS\0` and format byte, the key (16 bytes), the
//! dimension n and the modes m (u32 each), the points (u64), lo (n × i64), shape (n × u64), the
//! transitions of each mode (m × u64); then per mode the successor count of every row (u32 per
//! point) followed by the successors themselves (u32 each, row by row); last the checksum (u64)
//! of every byte before it.

use super::{Abstraction, CHUNK, Certified, Geometry, Posts};
use std::io::{Read, Write};
use std::path::Path;

/// The first bytes of a cache file; the last one is the format's version.
const MAGIC: [u8; 8] = *b"SWCABS\0\x01";

/// Every 16th block of rows is computed again when a file is read.
const CHECK_EVERY: usize = 16;

/// What became of a cache file in one synthesis.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CacheUse {
    /// The abstraction was read from the file.
    Reused,
    /// The abstraction was built and written to the file; `replaced` says why a file that was
    /// there was not used.
    Saved { replaced: Option<String> },
    /// The abstraction was built but could not be written (the reason); the controller is
    /// unaffected.
    NotSaved(String),
    /// The implicit abstraction was used: nothing is stored, so nothing was cached.
    Implicit,
}

/// The key of `c`'s abstraction: FNV-1a, 128 bits, of a text naming every input of the build.
pub fn key(c: &Certified) -> u128 {
    let mut text = format!(
        "swc {} abstraction format {} lo {:?} shape {:?} eta {:016x} h {:016x}",
        env!("CARGO_PKG_VERSION"),
        MAGIC[7],
        c.lattice.lo,
        c.lattice.shape(),
        c.eta.to_bits(),
        c.lattice.spacing.to_bits()
    );
    for (p, m) in c.modes.iter().enumerate() {
        match (m.affine(), m.nonlinear()) {
            (Some((_, _, f)), _) => {
                text += &format!(" mode {p} affine phi");
                for v in f.phi.iter() {
                    text += &format!(" {:016x}", v.to_bits());
                }
                text += " psi";
                for v in f.psi.iter() {
                    text += &format!(" {:016x}", v.to_bits());
                }
            }
            (None, Some(nl)) => text += &format!(" mode {p} taylor {:?}", nl.flow),
            (None, None) => text += &format!(" mode {p} none"),
        }
    }
    fnv128(text.as_bytes())
}

fn fnv128(bytes: &[u8]) -> u128 {
    let mut h: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    for &b in bytes {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000_0000_0100_0000_0000_0000_0000_013b);
    }
    h
}

/// A 64-bit checksum of a byte stream, 8 bytes at a time (a multiply–rotate mix; not
/// cryptographic: it catches damage, not forgery).
#[derive(Default)]
struct Checksum {
    h: u64,
    pending: Vec<u8>,
}

impl Checksum {
    fn update(&mut self, mut bytes: &[u8]) {
        if !self.pending.is_empty() {
            let take = (8 - self.pending.len()).min(bytes.len());
            self.pending.extend_from_slice(&bytes[..take]);
            bytes = &bytes[take..];
            if self.pending.len() == 8 {
                let w = u64::from_le_bytes(self.pending[..].try_into().unwrap_or([0; 8]));
                self.mix(w);
                self.pending.clear();
            }
        }
        let mut words = bytes.chunks_exact(8);
        for w in words.by_ref() {
            self.mix(u64::from_le_bytes(w.try_into().unwrap_or([0; 8])));
        }
        self.pending.extend_from_slice(words.remainder());
    }

    fn mix(&mut self, w: u64) {
        self.h = (self.h ^ w)
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .rotate_left(29);
    }

    fn finish(mut self) -> u64 {
        let tail = std::mem::take(&mut self.pending);
        let mut last = [0u8; 8];
        last[..tail.len()].copy_from_slice(&tail);
        self.mix(u64::from_le_bytes(last) ^ ((tail.len() as u64) << 56));
        self.h
    }
}

/// A writer that checksums what passes through it.
struct Summed<W: Write> {
    w: W,
    sum: Checksum,
}

impl<W: Write> Summed<W> {
    fn put(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.sum.update(bytes);
        self.w.write_all(bytes)
    }
}

/// Writes `a`, the abstraction of `c`, to `path`: into a temporary file beside it, then renamed
/// over it, so that an interrupted write never leaves a damaged cache.
pub fn save(path: &Path, c: &Certified, a: &Abstraction) -> std::io::Result<()> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    let tmp = path.with_file_name(format!(
        ".{}.swc-tmp-{}",
        path.file_name().and_then(|f| f.to_str()).unwrap_or("abs"),
        std::process::id()
    ));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = Summed {
            w: std::io::BufWriter::with_capacity(1 << 20, file),
            sum: Checksum::default(),
        };
        w.put(&MAGIC)?;
        w.put(&key(c).to_le_bytes())?;
        w.put(&(a.shape.len() as u32).to_le_bytes())?;
        w.put(&(a.modes() as u32).to_le_bytes())?;
        w.put(&(a.points() as u64).to_le_bytes())?;
        for &l in &a.lo {
            w.put(&l.to_le_bytes())?;
        }
        for &s in &a.shape {
            w.put(&s.to_le_bytes())?;
        }
        for posts in &a.posts {
            w.put(&(posts.transitions() as u64).to_le_bytes())?;
        }
        let mut buf: Vec<u8> = Vec::with_capacity(1 << 16);
        for posts in &a.posts {
            for r in 0..posts.rows() {
                buf.extend_from_slice(&(posts.row(r).len() as u32).to_le_bytes());
                if buf.len() >= 1 << 16 {
                    w.put(&buf)?;
                    buf.clear();
                }
            }
            for r in 0..posts.rows() {
                for &t in posts.row(r) {
                    buf.extend_from_slice(&t.to_le_bytes());
                }
                if buf.len() >= 1 << 16 {
                    w.put(&buf)?;
                    buf.clear();
                }
            }
        }
        w.put(&buf)?;
        let sum = std::mem::take(&mut w.sum).finish();
        w.w.write_all(&sum.to_le_bytes())?;
        let file = w.w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Some(d) = dir {
            // The rename made durable where the platform allows (best effort).
            if let Ok(d) = std::fs::File::open(d) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A reader that checksums what it reads.
struct Summing<R: Read> {
    r: R,
    sum: Checksum,
}

impl<R: Read> Summing<R> {
    fn take(&mut self, buf: &mut [u8]) -> Result<(), String> {
        self.r
            .read_exact(buf)
            .map_err(|e| format!("it ends early ({e})"))?;
        self.sum.update(buf);
        Ok(())
    }

    fn u32(&mut self) -> Result<u32, String> {
        let mut b = [0u8; 4];
        self.take(&mut b)?;
        Ok(u32::from_le_bytes(b))
    }

    fn u64(&mut self) -> Result<u64, String> {
        let mut b = [0u8; 8];
        self.take(&mut b)?;
        Ok(u64::from_le_bytes(b))
    }
}

/// The abstraction of `c` from the file at `path`: `Ok(None)` if there is no file, `Err(why)`
/// if it is not `c`'s abstraction or fails a check (module docs). Allocates at most
/// `max_bytes` for the tables.
pub fn load(path: &Path, c: &Certified, max_bytes: u128) -> Result<Option<Abstraction>, String> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(format!("it cannot be read ({e})")),
    };
    let mut r = Summing {
        r: std::io::BufReader::with_capacity(1 << 20, file),
        sum: Checksum::default(),
    };
    let mut magic = [0u8; 8];
    r.take(&mut magic)
        .map_err(|_| "it is not an swc abstraction file".to_string())?;
    if magic[..7] != MAGIC[..7] {
        return Err("it is not an swc abstraction file".into());
    }
    if magic[7] != MAGIC[7] {
        return Err(format!(
            "it has format version {}; this swc writes {}",
            magic[7], MAGIC[7]
        ));
    }
    let mut k = [0u8; 16];
    r.take(&mut k)?;
    if u128::from_le_bytes(k) != key(c) {
        return Err(
            "it was built for other dynamics, another lattice or another swc (its key differs)"
                .into(),
        );
    }
    let shape = c.lattice.shape();
    let n = shape.len();
    let m = c.modes.len();
    let points: u64 = shape.iter().product();
    let (file_n, file_m, file_points) = (r.u32()?, r.u32()?, r.u64()?);
    if (file_n as usize, file_m as usize, file_points) != (n, m, points) {
        return Err(format!(
            "it declares {file_n} axes, {file_m} modes and {file_points} points; the spec has {n}, {m} and {points}"
        ));
    }
    for j in 0..n {
        let lo = r.u64()? as i64;
        if lo != c.lattice.lo[j] {
            return Err(format!("its lattice starts at index {lo} on axis {j}"));
        }
    }
    for (j, &s) in shape.iter().enumerate() {
        if r.u64()? != s {
            return Err(format!(
                "its lattice has another number of points on axis {j}"
            ));
        }
    }
    let mut transitions = Vec::with_capacity(m);
    for _ in 0..m {
        transitions.push(r.u64()?);
    }
    let need = transitions
        .iter()
        .fold(points as u128 * m as u128, |a, &t| {
            a.saturating_add(t as u128)
        })
        .saturating_mul(4);
    if need > max_bytes {
        return Err(format!(
            "its tables would take {}, more than the memory budget of {}",
            crate::numfmt::bytes(need),
            crate::numfmt::bytes(max_bytes)
        ));
    }
    let points = points as usize;
    let mut posts = Vec::with_capacity(m);
    let mut bytes = vec![0u8; 4 * CHUNK];
    for (p, &total) in transitions.iter().enumerate() {
        // The row counts, as the blocks' bounds.
        let blocks_n = points.div_ceil(CHUNK);
        let mut bounds: Vec<u32> = Vec::new();
        bounds
            .try_reserve_exact(points + blocks_n)
            .map_err(|_| "its tables do not fit in memory".to_string())?;
        let mut sizes: Vec<usize> = Vec::with_capacity(blocks_n);
        let mut sum = 0u64;
        for b in 0..blocks_n {
            let rows = CHUNK.min(points - b * CHUNK);
            r.take(&mut bytes[..4 * rows])?;
            bounds.push(0);
            let mut acc = 0u64;
            for w in bytes[..4 * rows].chunks_exact(4) {
                acc += u32::from_le_bytes([w[0], w[1], w[2], w[3]]) as u64;
                if acc > u32::MAX as u64 {
                    return Err(format!("a block of mode {p} has more than 2³² transitions"));
                }
                bounds.push(acc as u32);
            }
            sizes.push(acc as usize);
            sum += acc;
        }
        if sum != total {
            return Err(format!(
                "its rows of mode {p} hold {sum} transitions, not the {total} it declares"
            ));
        }
        let mut blocks: Vec<Vec<u32>> = Vec::with_capacity(blocks_n);
        for (b, &size) in sizes.iter().enumerate() {
            let mut block: Vec<u32> = Vec::new();
            block
                .try_reserve_exact(size)
                .map_err(|_| "its tables do not fit in memory".to_string())?;
            let mut left = size;
            while left > 0 {
                let now = left.min(CHUNK);
                r.take(&mut bytes[..4 * now])?;
                block.extend(
                    bytes[..4 * now]
                        .chunks_exact(4)
                        .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]])),
                );
                left -= now;
            }
            // Every row increasing and within the lattice.
            let base = b * (CHUNK + 1);
            for row in 0..CHUNK.min(points - b * CHUNK) {
                let list = &block[bounds[base + row] as usize..bounds[base + row + 1] as usize];
                if list.iter().any(|&t| t as usize >= points)
                    || list.windows(2).any(|w| w[0] >= w[1])
                {
                    return Err(format!(
                        "row {} of mode {p} is not an increasing list of lattice points",
                        b * CHUNK + row
                    ));
                }
            }
            blocks.push(block);
        }
        posts.push(Posts::new(points, bounds, blocks));
    }
    let computed = std::mem::take(&mut r.sum).finish();
    let stored = r.u64()?;
    if computed != stored {
        return Err("its checksum does not match: the file is damaged".into());
    }
    let mut rest = [0u8; 1];
    if r.r.read(&mut rest).map_err(|e| e.to_string())? != 0 {
        return Err("it has bytes after its checksum".into());
    }
    let a = Abstraction {
        shape,
        lo: c.lattice.lo.clone(),
        posts,
    };
    spot_check(c, &a)?;
    Ok(Some(a))
}

/// The rows of every [`CHECK_EVERY`]-th block of every mode, and of the last block, computed
/// again from `c` as [`super::build`] computes them, against `a`'s.
fn spot_check(c: &Certified, a: &Abstraction) -> Result<(), String> {
    use rayon::prelude::*;
    let points = a.points();
    let blocks = points.div_ceil(CHUNK);
    let geometries = super::geometries(c);
    let work: Vec<(usize, usize)> = (0..a.modes())
        .flat_map(|p| {
            (0..blocks)
                .filter(move |&b| b % CHECK_EVERY == 0 || b + 1 == blocks)
                .map(move |b| (p, b))
        })
        .collect();
    work.into_par_iter().try_for_each(|(p, b)| {
        let g: &Geometry = &geometries[p];
        let start = b * CHUNK;
        let rows = CHUNK.min(points - start);
        let mut ends = vec![0u32; rows];
        let lists: Vec<u32> = g.rows(start..start + rows, &mut ends);
        let mut from = 0usize;
        for (i, &end) in ends.iter().enumerate() {
            let fresh = &lists[from..end as usize];
            if fresh != a.posts[p].row(start + i) {
                return Err(format!(
                    "the successors of lattice point {} under mode {} differ from a fresh computation (a file of another swc build?)",
                    start + i,
                    c.system.modes[p].name
                ));
            }
            from = end as usize;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn certified(name: &str) -> Certified {
        let path = format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"));
        crate::driver::check(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("swc-cache-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join("a.abs")
    }

    /// What is saved reads back equal, for an affine and a nonlinear spec; another spec's key
    /// refuses it; a missing file is `None`.
    #[test]
    fn saved_abstractions_read_back_equal() {
        for name in ["boost_coarse.sw", "pendulum.sw"] {
            let c = certified(name);
            let a = super::super::build(&c);
            let path = scratch(name);
            assert_eq!(load(&path, &c, u128::MAX), Ok(None));
            save(&path, &c, &a).unwrap();
            assert_eq!(load(&path, &c, u128::MAX).unwrap().as_ref(), Some(&a));
            let e = load(&path, &c, 1000).unwrap_err();
            assert!(e.contains("memory budget"), "{e}");
            let other = certified(if name == "pendulum.sw" {
                "boost_coarse.sw"
            } else {
                "pendulum.sw"
            });
            assert!(
                load(&path, &other, u128::MAX)
                    .unwrap_err()
                    .contains("key differs")
            );
            std::fs::remove_dir_all(path.parent().unwrap()).ok();
        }
    }

    /// A file whose rows are well-formed and checksummed but not what this swc computes (a
    /// successor dropped from a row of the first block) is caught by the recomputation.
    #[test]
    fn rows_that_differ_from_a_fresh_computation_are_caught() {
        let c = certified("boost_coarse.sw");
        let a = super::super::build(&c);
        let mut rows: Vec<Vec<u32>> = (0..a.points())
            .map(|q| a.post(q as u32, 1).to_vec())
            .collect();
        let q = rows.iter().position(|r| r.len() >= 2).unwrap();
        rows[q].pop();
        let mut b = a.clone();
        b.posts[1] = Posts::from_rows(&rows);
        let path = scratch("forged");
        save(&path, &c, &b).unwrap();
        let e = load(&path, &c, u128::MAX).unwrap_err();
        assert!(e.contains("differ from a fresh computation"), "{e}");
        std::fs::remove_dir_all(path.parent().unwrap()).ok();
    }
}
