//! The abstraction on cells (issue 31): `build_cover(&Covered) -> Abstraction`, the same tables
//! as the lattice abstraction's (one blocked successor table per mode), so that every game of
//! `synthesis` runs on it unchanged.
//!
//! Row (cell c, mode p) lists every cell that meets the proven box `post_p(centre c) ±
//! (radius_p + z)` (`certify::cover`), increasing; it is empty when the box leaves the domain
//! (the distinguished "outside" successor: under the adversarial games an action with it is
//! never allowed, and an empty row is exactly that), and where it can never be allowed: a cell
//! outside safe ∖ avoid, or a box that reaches one (`kept`). Rows are computed in parallel over fixed
//! blocks of cells, as the lattice build does, so the tables are the same for any thread count.

use super::Abstraction;
use super::tables::{CHUNK, Posts};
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
    meter.start("rows", (cells * c.modes.len()) as u64);
    let items: Vec<(usize, usize)> = (0..c.modes.len())
        .flat_map(|p| (0..blocks_per_mode).map(move |b| (p, b)))
        .collect();
    let blocks: Vec<(Vec<u32>, Vec<u32>)> = items
        .into_par_iter()
        .map(|(p, b)| {
            let start = b * CHUNK;
            let end = (start + CHUNK).min(cells);
            let r = rows(c, p, start..end, &keep);
            meter.add((end - start) as u64);
            r
        })
        .collect();
    let mut blocks = blocks.into_iter();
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
        if !keep[cell] {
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
