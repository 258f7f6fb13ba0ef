//! The abstraction on cells (issue 31): `build_cover(&Covered) -> Abstraction`, the same tables
//! as the lattice abstraction's (one blocked successor table per mode), so that every game of
//! `synthesis` runs on it unchanged.
//!
//! Row (cell c, mode p) lists every cell that meets the proven box `post_p(centre c) ±
//! (radius_p + z)` (`certify::cover`), increasing; it is empty when the box leaves the domain
//! (the distinguished "outside" successor: under the adversarial games an action with it is
//! never allowed, and an empty row is exactly that), and where it can never be allowed: a cell
//! outside safe ∖ avoid, or a box that reaches one (`kept`), and under `guarantee plant` an
//! action whose trajectories may leave the boxes as written between samples. Rows are computed in parallel over fixed
//! blocks of cells, as the lattice build does, so the tables are the same for any thread count.

use super::tables::{CHUNK, Posts};
use super::{Abstraction, Transitions};
use crate::certify::cover::{CentrePost, Covered};
use crate::numerics::interval::UNIT_ROUNDOFF;
use crate::numerics::taylor::Workspace;
use rayon::prelude::*;

/// Builds the successor tables of every mode.
pub fn build_cover(c: &Covered, meter: &crate::progress::Meter) -> Abstraction {
    let shape = c.grid.counts.clone();
    let n = shape.len();
    let cells: usize = shape.iter().product::<u64>() as usize;
    let blocks_per_mode = cells.div_ceil(CHUNK);
    let keep = kept(c);
    let mut blocks = per_block(c, meter, |p, range| rows(c, p, range, &keep)).into_iter();
    let posts = (0..c.modes.len())
        .map(|_| {
            let mut bounds = Vec::with_capacity(cells + blocks_per_mode);
            let mut lists = Vec::with_capacity(blocks_per_mode);
            for (b, l) in blocks.by_ref().take(blocks_per_mode) {
                bounds.extend_from_slice(&b);
                lists.push(l);
            }
            Posts::new(cells, bounds, lists)
        })
        .collect();
    Abstraction {
        shape,
        lo: vec![0; n],
        posts,
    }
}

/// `block(p, cells)` for every mode p and fixed block of [`CHUNK`] cells, in parallel, in mode
/// then block order (the split never depends on the thread count); the meter counts the rows.
fn per_block<T: Send>(
    c: &Covered,
    meter: &crate::progress::Meter,
    block: impl Fn(usize, std::ops::Range<usize>) -> T + Sync,
) -> Vec<T> {
    let cells = c.grid.cells() as usize;
    let blocks_per_mode = cells.div_ceil(CHUNK);
    meter.start("rows", (cells * c.modes.len()) as u64);
    let items: Vec<(usize, usize)> = (0..c.modes.len())
        .flat_map(|p| (0..blocks_per_mode).map(move |b| (p, b)))
        .collect();
    items
        .into_par_iter()
        .map(|(p, b)| {
            let start = b * CHUNK;
            let end = (start + CHUNK).min(cells);
            let r = block(p, start..end);
            meter.add((end - start) as u64);
            r
        })
        .collect()
}

/// The per-axis range of cells that meet [y − r, y + r] (r ≥ 0), or `None` if that box is not
/// inside the domain. Cell k meets it iff k ≥ (y − r − o)/w − 1 and k ≤ (y + r − o)/w; the
/// quotients are widened by 10⁻⁹ of a cell plus 8u of their magnitudes, so a computed range
/// holds every cell the exact one does (a few more touching ones only make the row larger). The
/// same slack also covers the rounding of `CellGrid::cell_of` when the controller classifies
/// the successor's measurement (about 6u of the same magnitudes): the cell it will see is in
/// the row.
#[inline]
fn axis_range(y: f64, r: f64, o: f64, w: f64, count: u64) -> Option<(i64, i64)> {
    let slack = 1e-9 + 8.0 * UNIT_ROUNDOFF * (y.abs() + r + o.abs()) / w;
    let lo = ((y - r - o) / w - slack).ceil() - 1.0;
    let hi = ((y + r - o) / w + slack).floor();
    (lo >= 0.0 && hi < count as f64).then_some((lo as i64, hi as i64))
}

/// Per cell: in safe ∖ avoid. Every winning state of every game is (the games are adversarial
/// and within safe ∖ avoid), so a row of another cell, or with a successor outside, is never
/// allowed: it is stored empty, which the games read the same way (the controller is the one
/// the full rows give; the tables hold a fraction).
fn kept(c: &Covered) -> Vec<bool> {
    let g = &c.grid;
    let n = g.dimension();
    let cells = g.cells() as usize;
    let mut keep = vec![false; cells];
    let mut k = vec![0i64; n];
    for flag in keep.iter_mut() {
        *flag = c.safe.iter().any(|b| b.contains(&k)) && !c.avoid.iter().any(|b| b.contains(&k));
        for i in 0..n {
            if k[i] + 1 < g.counts[i] as i64 {
                k[i] += 1;
                break;
            }
            k[i] = 0;
        }
    }
    keep
}

/// The rows of cells `range` under mode `p`: (the block's bounds starting with 0, its lists).
/// Rows of cells outside `keep`, and rows that reach one, are empty ([`kept`]).
fn rows(
    c: &Covered,
    p: usize,
    range: std::ops::Range<usize>,
    keep: &[bool],
) -> (Vec<u32>, Vec<u32>) {
    let g = &c.grid;
    let n = g.dimension();
    let mode = &c.modes[p];
    let r: Vec<f64> = (0..n)
        .map(|i| crate::numerics::interval::next_up(mode.radius[i] + c.measurement[i]))
        .collect();
    let strides: Vec<usize> = (0..n)
        .scan(1usize, |acc, i| {
            let s = *acc;
            *acc *= g.counts[i] as usize;
            Some(s)
        })
        .collect();
    let mut bounds = Vec::with_capacity(range.len() + 1);
    bounds.push(0u32);
    let mut out: Vec<u32> = Vec::with_capacity(range.len() * 8);
    let mut ws = Workspace::default();
    let (mut k, mut x, mut y) = (vec![0i64; n], vec![0.0; n], vec![0.0; n]);
    let (mut from, mut to, mut at) = (vec![0i64; n], vec![0i64; n], vec![0i64; n]);
    // The indices of the first cell, then an odometer.
    let mut rest = range.start;
    for i in 0..n {
        k[i] = (rest % g.counts[i] as usize) as i64;
        rest /= g.counts[i] as usize;
    }
    for cell in range {
        // Under `guarantee plant`, an action whose trajectories may leave the boxes as written
        // between samples is never allowed (`certify::between`).
        if !keep[cell] || c.between.as_ref().is_some_and(|b| !b.holds(p, &k)) {
            bounds.push(out.len() as u32);
            advance(&mut k, g);
            continue;
        }
        for i in 0..n {
            x[i] = g.centre(i, k[i]);
        }
        match &mode.post {
            CentrePost::Affine(f) => {
                for i in 0..n {
                    let mut acc = f.psi[i];
                    for j in 0..n {
                        acc += f.phi[(i, j)] * x[j];
                    }
                    y[i] = acc;
                }
            }
            CentrePost::Taylor(_) => mode.post.apply_into(&x, &mut y, &mut ws),
        }
        let mut inside = true;
        for i in 0..n {
            match axis_range(y[i], r[i], g.origin[i], g.widths[i], g.counts[i]) {
                Some((a, b)) if y[i].is_finite() => {
                    from[i] = a;
                    to[i] = b;
                }
                _ => {
                    inside = false;
                    break;
                }
            }
        }
        if inside {
            // Every cell of the box, first axis fastest: increasing flat indices; the row is
            // dropped at its first cell outside `keep`.
            let start = out.len();
            at.copy_from_slice(&from);
            'cells: loop {
                let base: usize = (1..n).map(|i| at[i] as usize * strides[i]).sum();
                for k0 in from[0]..=to[0] {
                    let t = base + k0 as usize;
                    if !keep[t] {
                        out.truncate(start);
                        break 'cells;
                    }
                    out.push(t as u32);
                }
                for i in 1..n {
                    if at[i] < to[i] {
                        at[i] += 1;
                        continue 'cells;
                    }
                    at[i] = from[i];
                }
                break;
            }
        }
        bounds.push(out.len() as u32);
        advance(&mut k, g);
    }
    (bounds, out)
}

/// The next cell's indices (first axis fastest).
#[inline]
fn advance(k: &mut [i64], g: &crate::lattice::CellGrid) {
    for i in 0..k.len() {
        if k[i] + 1 < g.counts[i] as i64 {
            k[i] += 1;
            return;
        }
        k[i] = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_ranges_hold_every_touching_cell() {
        // Cells of width 0.2 from 0, 50 of them: [0.95, 1.25] meets cells 4 … 6.
        assert_eq!(axis_range(1.1, 0.15, 0.0, 0.2, 50), Some((4, 6)));
        // [1.0, 1.2] touches cells 4 and 6 at their faces: both kept.
        assert_eq!(axis_range(1.1, 0.1, 0.0, 0.2, 50), Some((4, 6)));
        // Leaving the domain on either side.
        assert_eq!(axis_range(0.05, 0.1, 0.0, 0.2, 50), None);
        assert_eq!(axis_range(9.95, 0.1, 0.0, 0.2, 50), None);
        assert_eq!(axis_range(5.0, 0.0, 0.0, 0.2, 50), Some((24, 25)));
    }
}

/// The abstraction on cells stored compactly (`build_cover_tables`): each row is the box of
/// cells it meets — its lowest cell's flat index and per axis the box's extent minus one as a
/// u16, 2n + 4 bytes instead of 4 per transition — and each predecessor list is varint-coded
/// gaps between increasing cells (1–2 bytes per transition for the boxes' neighbours). The same
/// transitions as [`build_cover`]'s lists (a test compares them row by row, wide rows
/// included), through [`Transitions`], so every game runs on it. A row wider than 65 536 cells
/// along an axis would be stored empty (never allowed: sound, and not the lists' controller);
/// `certify::cover::check` refuses such a mode first (`swc::cells::storage`).
pub struct CoverTables {
    shape: Vec<u64>,
    strides: Vec<usize>,
    /// Per mode, per row: the lowest cell, or [`EMPTY`].
    base: Vec<Vec<u32>>,
    /// Per mode, per row, per axis: the box's extent − 1.
    ext: Vec<Vec<u16>>,
    /// Per mode: the byte offset of each cell's predecessor list (cells + 1 entries).
    pre_at: Vec<Vec<u32>>,
    /// Per mode: the predecessor lists, each a sequence of LEB128 gaps (first from −1).
    pre_bytes: Vec<Vec<u8>>,
    transitions: u64,
}

const EMPTY: u32 = u32::MAX;

impl CoverTables {
    /// Transitions stored (rows' cells).
    pub fn transitions(&self) -> u64 {
        self.transitions
    }

    /// Bytes held by the tables.
    pub fn bytes(&self) -> usize {
        self.base.iter().map(|b| 4 * b.len()).sum::<usize>()
            + self.ext.iter().map(|e| 2 * e.len()).sum::<usize>()
            + self.pre_at.iter().map(|b| 4 * b.len()).sum::<usize>()
            + self.pre_bytes.iter().map(Vec::len).sum::<usize>()
    }

    /// Calls `f` with every cell of row (q, p), increasing.
    #[inline]
    fn each_successor(&self, q: usize, p: usize, mut f: impl FnMut(u32)) {
        let base = self.base[p][q];
        if base == EMPTY {
            return;
        }
        let n = self.shape.len();
        let ext = &self.ext[p][q * n..(q + 1) * n];
        let mut at = [0u16; 16];
        loop {
            let mut cell = base as usize;
            for i in 1..n {
                cell += at[i] as usize * self.strides[i];
            }
            for k0 in 0..=ext[0] as usize {
                f((cell + k0) as u32);
            }
            let mut i = 1;
            while i < n {
                if at[i] < ext[i] {
                    at[i] += 1;
                    break;
                }
                at[i] = 0;
                i += 1;
            }
            if i >= n {
                return;
            }
        }
    }
}

/// The buffer of a query on [`CoverTables`].
#[derive(Default)]
pub struct CoverBuf(Vec<u32>);

impl Transitions for CoverTables {
    type Buf = CoverBuf;

    fn points(&self) -> usize {
        self.base.first().map_or(0, Vec::len)
    }

    fn modes(&self) -> usize {
        self.base.len()
    }

    fn post<'a>(&'a self, q: u32, p: usize, buf: &'a mut CoverBuf) -> &'a [u32] {
        buf.0.clear();
        self.each_successor(q as usize, p, |t| buf.0.push(t));
        &buf.0
    }

    fn pre<'a>(&'a self, t: u32, p: usize, buf: &'a mut CoverBuf) -> &'a [u32] {
        buf.0.clear();
        let (from, to) = (
            self.pre_at[p][t as usize] as usize,
            self.pre_at[p][t as usize + 1] as usize,
        );
        let bytes = &self.pre_bytes[p][from..to];
        let (mut prev, mut acc, mut shift) = (-1i64, 0u64, 0u32);
        for &b in bytes {
            acc |= ((b & 0x7f) as u64) << shift;
            if b & 0x80 == 0 {
                prev += acc as i64;
                buf.0.push(prev as u32);
                acc = 0;
                shift = 0;
            } else {
                shift += 7;
            }
        }
        &buf.0
    }
}

/// The bytes of the LEB128 code of `x`.
#[inline]
fn leb_len(x: u64) -> usize {
    (64 - (x | 1).leading_zeros() as usize).div_ceil(7)
}

/// [`build_cover`] stored compactly ([`CoverTables`]): the rows computed in parallel over fixed
/// blocks (the same routine and the same rows), then per mode the predecessor lists in two
/// passes (their byte lengths, then their bytes), each mode's in parallel with the others.
pub fn build_cover_tables(
    c: &Covered,
    meter: &crate::progress::Meter,
) -> Result<CoverTables, String> {
    let shape = c.grid.counts.clone();
    let n = shape.len();
    if n > 16 {
        return Err("the compact tables take at most 16 state variables".into());
    }
    let cells: usize = shape.iter().product::<u64>() as usize;
    let strides: Vec<usize> = (0..n)
        .scan(1usize, |acc, i| {
            let s = *acc;
            *acc *= shape[i] as usize;
            Some(s)
        })
        .collect();
    let blocks_per_mode = cells.div_ceil(CHUNK);
    let keep = kept(c);
    // Per block: its rows as boxes.
    let mut blocks =
        per_block(c, meter, |p, range| boxes(c, p, range, &keep, &strides)).into_iter();
    let mut base = Vec::with_capacity(c.modes.len());
    let mut ext = Vec::with_capacity(c.modes.len());
    for _ in 0..c.modes.len() {
        let mut b = Vec::with_capacity(cells);
        let mut e = Vec::with_capacity(cells * n);
        for (bb, eb) in blocks.by_ref().take(blocks_per_mode) {
            b.extend_from_slice(&bb);
            e.extend_from_slice(&eb);
        }
        base.push(b);
        ext.push(e);
    }
    let mut tables = CoverTables {
        shape,
        strides,
        base,
        ext,
        pre_at: Vec::new(),
        pre_bytes: Vec::new(),
        transitions: 0,
    };
    // Two modes at a time (their temporaries are what the memory estimate counts).
    meter.start("predecessors", c.modes.len() as u64);
    let modes: Vec<usize> = (0..c.modes.len()).collect();
    let mut built: Vec<Result<Predecessors, String>> = Vec::with_capacity(c.modes.len());
    for pair in modes.chunks(2) {
        let done: Vec<Result<Predecessors, String>> = pair
            .par_iter()
            .map(|&p| {
                let r = predecessors(&tables, p, cells);
                meter.add(1);
                r
            })
            .collect();
        built.extend(done);
    }
    for r in built {
        let (at, bytes, count) = r?;
        tables.pre_at.push(at);
        tables.pre_bytes.push(bytes);
        tables.transitions += count;
    }
    Ok(tables)
}

/// One mode's predecessor lists: (offsets, bytes, transitions).
type Predecessors = (Vec<u32>, Vec<u8>, u64);

/// Mode p's predecessor lists.
fn predecessors(t: &CoverTables, p: usize, cells: usize) -> Result<Predecessors, String> {
    // Per cell the last predecessor seen (NONE: none yet; the first gap is counted from −1), then
    // the byte lengths, which become the offsets in place: 8 bytes per cell besides the offsets
    // (`certify::cover::memory_estimate` counts them for two modes at a time).
    const NONE: u32 = u32::MAX;
    let gap_of = |q: usize, last: u32| -> u64 {
        if last == NONE {
            q as u64 + 1
        } else {
            (q - last as usize) as u64
        }
    };
    let mut last = vec![NONE; cells];
    let mut at = vec![0u32; cells + 1];
    let mut count = 0u64;
    let mut overflow = false;
    for q in 0..cells {
        t.each_successor(q, p, |s| {
            let s = s as usize;
            let len = leb_len(gap_of(q, last[s])) as u32;
            match at[s + 1].checked_add(len) {
                Some(v) => at[s + 1] = v,
                None => overflow = true,
            }
            last[s] = q as u32;
            count += 1;
        });
    }
    for i in 0..cells {
        match at[i + 1].checked_add(at[i]) {
            Some(v) => at[i + 1] = v,
            None => overflow = true,
        }
    }
    if overflow {
        return Err("a mode's predecessor lists exceed 4 GiB".into());
    }
    let mut bytes = crate::memory::zeroed::<u8>(at[cells] as usize);
    last.iter_mut().for_each(|x| *x = NONE);
    // The cursors: the offsets themselves, advanced to each list's end, then shifted back.
    let mut cursor = at;
    for q in 0..cells {
        t.each_successor(q, p, |s| {
            let s = s as usize;
            let mut gap = gap_of(q, last[s]);
            last[s] = q as u32;
            loop {
                let b = (gap & 0x7f) as u8;
                gap >>= 7;
                let i = cursor[s] as usize;
                cursor[s] += 1;
                if gap == 0 {
                    bytes[i] = b;
                    break;
                }
                bytes[i] = b | 0x80;
            }
        });
    }
    // cursor[s] is now the end of list s = the start of list s + 1.
    cursor.copy_within(0..cells, 1);
    cursor[0] = 0;
    Ok((cursor, bytes, count))
}

/// The rows of cells `range` under mode `p` as boxes: (lowest cells, extents), as [`rows`]
/// computes them (the same boxes; a row wider than 65 536 cells along an axis stored empty).
fn boxes(
    c: &Covered,
    p: usize,
    range: std::ops::Range<usize>,
    keep: &[bool],
    strides: &[usize],
) -> (Vec<u32>, Vec<u16>) {
    let (bounds, lists) = rows(c, p, range.clone(), keep);
    let n = strides.len();
    let mut base = Vec::with_capacity(range.len());
    let mut ext = vec![0u16; range.len() * n];
    for r in 0..range.len() {
        let row = &lists[bounds[r] as usize..bounds[r + 1] as usize];
        let (Some(&first), Some(&last)) = (row.first(), row.last()) else {
            base.push(EMPTY);
            continue;
        };
        // The box's extents: the last cell minus the first, axis by axis.
        let (mut a, mut b) = (first as usize, last as usize);
        let mut wide = false;
        for i in (0..n).rev() {
            let (ka, kb) = (a / strides[i], b / strides[i]);
            a %= strides[i];
            b %= strides[i];
            match u16::try_from(kb - ka) {
                Ok(e) => ext[r * n + i] = e,
                Err(_) => wide = true,
            }
        }
        base.push(if wide { EMPTY } else { first });
    }
    (base, ext)
}
