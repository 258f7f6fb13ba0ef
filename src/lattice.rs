//! The lattice `[ℝⁿ]_η` = { k·(2η/√n) : k ∈ ℤⁿ } (paper, Sec. 4.1) restricted to a box, and boxes
//! expressed as ranges of integer indices.
//!
//! Membership is decided on integer indices, never on coordinates. Converting a box edge to an
//! index is the one place where floating point meets the lattice: `1.3 / 0.00025` is
//! 5199.999… or 5200.000…1 depending on rounding, and the user means 5200. An edge within
//! [`SNAP`] of a cell of a lattice point (|k·h − x| ≤ 10⁻⁹·h, decided on the exact product by a
//! fused multiply-add) is snapped to it; otherwise the index is rounded inwards exactly (the
//! smallest k with k·h ≥ lo, the largest with k·h ≤ hi). docs/theory.md explains why
//! this errs on the safe side (the guaranteed sets are computed from the lattice points actually
//! taken, and avoid boxes only grow).

use crate::model::BoxSet;

/// Tolerance for snapping a box edge onto the lattice, in cells (multiples of the spacing h).
pub const SNAP: f64 = 1e-9;
/// Largest index magnitude accepted (coordinates k·h stay exact integers times h).
pub const MAX_INDEX: f64 = (1u64 << 50) as f64;

/// The lattice points of a box: spacing h and, per axis, the index range [lo, hi].
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice {
    pub spacing: f64,
    pub lo: Vec<i64>,
    pub hi: Vec<i64>,
}

/// A box on the lattice: per axis, the indices it contains (closed ranges; may be empty when
/// `lo > hi`).
#[derive(Clone, Debug, PartialEq)]
pub struct IndexBox {
    pub lo: Vec<i64>,
    pub hi: Vec<i64>,
}

impl IndexBox {
    pub fn is_empty(&self) -> bool {
        self.lo.iter().zip(&self.hi).any(|(l, h)| l > h)
    }

    pub fn contains(&self, k: &[i64]) -> bool {
        k.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(k, (l, h))| l <= k && k <= h)
    }

    /// Whether some point of this box lies in none of `holes`, decided exactly: the holes'
    /// edges cut the box into at most (2k + 1)ⁿ cells, each inside a hole or outside all, and a
    /// cell is tested by one of its points. `None` if that would be more than `max_cells` cells.
    pub fn has_point_outside(&self, holes: &[IndexBox], max_cells: u128) -> Option<bool> {
        if self.is_empty() {
            return Some(false);
        }
        let n = self.lo.len();
        // Per axis, the starts of the cells: the box's low end and every hole edge inside it.
        let cuts: Vec<Vec<i64>> = (0..n)
            .map(|i| {
                let mut c = vec![self.lo[i]];
                for h in holes.iter().filter(|h| !h.is_empty()) {
                    for x in [h.lo[i], h.hi[i].saturating_add(1)] {
                        if x > self.lo[i] && x <= self.hi[i] {
                            c.push(x);
                        }
                    }
                }
                c.sort_unstable();
                c.dedup();
                c
            })
            .collect();
        let cells = cuts
            .iter()
            .try_fold(1u128, |acc, c| acc.checked_mul(c.len() as u128))?;
        if cells > max_cells {
            return None;
        }
        let mut digit = vec![0usize; n];
        let mut point = vec![0i64; n];
        loop {
            for i in 0..n {
                point[i] = cuts[i][digit[i]];
            }
            if !holes.iter().any(|h| h.contains(&point)) {
                return Some(true);
            }
            let mut i = 0;
            loop {
                if i == n {
                    return Some(false);
                }
                digit[i] += 1;
                if digit[i] < cuts[i].len() {
                    break;
                }
                digit[i] = 0;
                i += 1;
            }
        }
    }

    /// Clipped to `other`.
    pub fn intersect(&self, other: &IndexBox) -> IndexBox {
        IndexBox {
            lo: self
                .lo
                .iter()
                .zip(&other.lo)
                .map(|(a, b)| *a.max(b))
                .collect(),
            hi: self
                .hi
                .iter()
                .zip(&other.hi)
                .map(|(a, b)| *a.min(b))
                .collect(),
        }
    }

    /// Number of lattice points, exact.
    pub fn count(&self) -> u128 {
        if self.is_empty() {
            return 0;
        }
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| (h - l + 1) as u128)
            .product()
    }
}

/// k·h − x with one rounding (a fused multiply-add): its sign is the exact sign of the real
/// k·h − x, and its size is exact to half an ulp.
fn offset(k: f64, h: f64, x: f64) -> f64 {
    k.mul_add(h, -x)
}

/// The index k whose point k·h is within [`SNAP`] of a cell of `x`, if any: in cells, not
/// relative to the index, so a box far from the origin gains no point that lies a fraction of a
/// cell outside it (decided on the exact product, not on the rounded quotient x/h). The written
/// edge itself is only known to its float, so the tolerance is at least 4 ulps of x: 4u·|x/h|
/// cells, which passes 10⁻⁹ of a cell beyond |x/h| ≈ 10⁶ and 10⁻³ of a cell beyond 2³⁸.
fn snapped(x: f64, h: f64) -> Option<f64> {
    let k = (x / h).round();
    let tolerance = (SNAP * h).max(4.0 * f64::EPSILON * x.abs());
    (offset(k, h, x).abs() <= tolerance).then_some(k)
}

/// The smallest index whose point is ≥ `x` (up to snapping).
pub fn index_at_or_above(x: f64, h: f64) -> Option<i64> {
    let r = x / h;
    if !r.is_finite() || r.abs() > MAX_INDEX {
        return None;
    }
    if let Some(k) = snapped(x, h) {
        return Some(k as i64);
    }
    // The rounded quotient's ceiling, corrected on the exact sign of k·h − x.
    let mut k = r.ceil();
    while offset(k - 1.0, h, x) >= 0.0 {
        k -= 1.0;
    }
    while offset(k, h, x) < 0.0 {
        k += 1.0;
    }
    Some(k as i64)
}

/// The largest index whose point is ≤ `x` (up to snapping).
pub fn index_at_or_below(x: f64, h: f64) -> Option<i64> {
    let r = x / h;
    if !r.is_finite() || r.abs() > MAX_INDEX {
        return None;
    }
    if let Some(k) = snapped(x, h) {
        return Some(k as i64);
    }
    let mut k = r.floor();
    while offset(k + 1.0, h, x) <= 0.0 {
        k += 1.0;
    }
    while offset(k, h, x) > 0.0 {
        k -= 1.0;
    }
    Some(k as i64)
}

/// Calls `f(k)` for a superset of the lattice indices k with ‖center − k·h‖ ≤ radius, in odometer
/// order (axis 0 fastest), visiting about as many candidates as the ball holds instead of the
/// (2⌈radius/h⌉ + 3)ⁿ of its bounding box (issue 14: a 9ⁿ scan does not finish in 8-D).
///
/// Axis by axis from the last, a partial sum of squares over the axes fixed so far prunes: a
/// candidate is dropped only when that partial sum already exceeds radius²·(1 + 10⁻⁹), and a
/// sum of nonnegative terms in any order is at least its part minus a relative n·u, so every
/// point within `radius` (the caller's exact test, in its own order) is visited. Each axis
/// ranges one index beyond ⌊(c − radius)/h⌋ … ⌈(c + radius)/h⌉.
pub fn for_each_candidate(center: &[f64], h: f64, radius: f64, f: impl FnMut(&[i64])) {
    for_each_candidate_in(center, h, radius, None, f)
}

/// [`for_each_candidate`] restricted to the index box `within` = (lowest index, points) per
/// axis: the same candidates that lie in the box, in the same order, at a cost bounded by the
/// lattice's real neighbours (a one-point 28-D lattice visits one candidate, not the ~10⁹ of
/// the ball around it that lie outside).
pub fn for_each_candidate_in(
    center: &[f64],
    h: f64,
    radius: f64,
    within: Option<(&[i64], &[u64])>,
    mut f: impl FnMut(&[i64]),
) {
    let n = center.len();
    if n == 0
        || radius.is_nan()
        || radius < 0.0
        || h.is_nan()
        || h <= 0.0
        || center.iter().any(|c| !c.is_finite())
    {
        return;
    }
    let mut ranges: Vec<(i64, i64)> = center
        .iter()
        .map(|c| {
            (
                ((c - radius) / h).floor() as i64 - 1,
                ((c + radius) / h).ceil() as i64 + 1,
            )
        })
        .collect();
    if let Some((lo, shape)) = within {
        for (j, r) in ranges.iter_mut().enumerate() {
            let last = lo[j].saturating_add(shape[j].min(i64::MAX as u64) as i64 - 1);
            *r = (r.0.max(lo[j]), r.1.min(last));
            if r.0 > r.1 {
                return;
            }
        }
    }
    let mut walk = Walk {
        center,
        h,
        bound: radius * radius * (1.0 + 1e-9),
        k: ranges.iter().map(|r| r.0).collect(),
        ranges,
    };
    walk.axis(n - 1, 0.0, &mut f);
}

/// The state of [`for_each_candidate`]'s walk: the indices fixed so far in `k`.
struct Walk<'a> {
    center: &'a [f64],
    h: f64,
    bound: f64,
    ranges: Vec<(i64, i64)>,
    k: Vec<i64>,
}

impl Walk<'_> {
    /// Axis `j` and below, with `partial` the sum of squares over the axes above `j`.
    fn axis(&mut self, j: usize, partial: f64, f: &mut dyn FnMut(&[i64])) {
        let (lo, hi) = self.ranges[j];
        for v in lo..=hi {
            let d = self.center[j] - v as f64 * self.h;
            let sum = partial + d * d;
            if sum > self.bound {
                continue;
            }
            self.k[j] = v;
            if j == 0 {
                f(&self.k);
            } else {
                self.axis(j - 1, sum, f);
            }
        }
    }
}

/// The lattice indices inside a box, or `None` if an index would be out of range.
pub fn index_box(b: &BoxSet, h: f64) -> Option<IndexBox> {
    let mut lo = Vec::with_capacity(b.lo.len());
    let mut hi = Vec::with_capacity(b.lo.len());
    for i in 0..b.lo.len() {
        lo.push(index_at_or_above(b.lo[i], h)?);
        hi.push(index_at_or_below(b.hi[i], h)?);
    }
    Some(IndexBox { lo, hi })
}

impl Lattice {
    /// The lattice of parameter η restricted to the domain box, or `None` if indices overflow.
    pub fn new(eta: f64, domain: &BoxSet) -> Option<Lattice> {
        let n = domain.lo.len();
        let spacing = 2.0 * eta / (n as f64).sqrt();
        let b = index_box(domain, spacing)?;
        Some(Lattice {
            spacing,
            lo: b.lo,
            hi: b.hi,
        })
    }

    pub fn dimension(&self) -> usize {
        self.lo.len()
    }

    /// Points per axis.
    pub fn shape(&self) -> Vec<u64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(l, h)| if h >= l { (h - l + 1) as u64 } else { 0 })
            .collect()
    }

    /// At most how many lattice points lie within η of any point (a post's successors): along
    /// each axis those within η = h·√n/2 of a coordinate span at most √n spacings, so at most
    /// ⌈√n⌉ + 1 values (and at most the axis's points); the product over the axes, saturating.
    /// A bound on memory (one post's list), never used for what is proven.
    pub fn most_successors(&self) -> u128 {
        let n = self.dimension();
        let per_axis = (n as f64).sqrt().ceil() as u128 + 1;
        self.shape().iter().fold(1u128, |acc, &s| {
            acc.saturating_mul((s as u128).min(per_axis))
        })
    }

    /// The whole lattice as an index box.
    pub fn bounds(&self) -> IndexBox {
        IndexBox {
            lo: self.lo.clone(),
            hi: self.hi.clone(),
        }
    }

    /// Number of points, exact.
    pub fn points(&self) -> u128 {
        self.bounds().count()
    }

    /// The coordinate of index `k` on any axis.
    pub fn coordinate(&self, k: i64) -> f64 {
        k as f64 * self.spacing
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A seeded xorshift generator, uniform in [0, 1): the tests' random centres and radii.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The pruned walk visits every lattice point within the radius (exact test, natural order,
    /// as the callers do), in odometer order, and far fewer candidates than the bounding box.
    #[test]
    fn candidates_cover_the_ball_in_odometer_order() {
        let mut next = uniform(12345);
        for n in 1..=6usize {
            for _ in 0..40 {
                let h = 0.1 + next();
                let radius = h * (n as f64).sqrt() / 2.0 * (0.5 + next());
                let center: Vec<f64> = (0..n).map(|_| (next() - 0.5) * 20.0).collect();
                let mut seen = Vec::new();
                for_each_candidate(&center, h, radius, |k| seen.push(k.to_vec()));
                // Odometer order: axis 0 fastest = lexicographic on the reversed vector.
                for w in seen.windows(2) {
                    let (a, b): (Vec<i64>, Vec<i64>) = (
                        w[0].iter().rev().copied().collect(),
                        w[1].iter().rev().copied().collect(),
                    );
                    assert!(a < b, "{a:?} then {b:?}");
                }
                // Brute force over a generous box.
                let r = (radius / h).ceil() as i64 + 2;
                let base: Vec<i64> = center.iter().map(|c| (c / h).round() as i64).collect();
                let mut k: Vec<i64> = base.iter().map(|b| b - r).collect();
                let mut inside = 0;
                loop {
                    let d2: f64 = (0..n).map(|j| (center[j] - k[j] as f64 * h).powi(2)).sum();
                    if d2 <= radius * radius {
                        inside += 1;
                        assert!(
                            seen.contains(&k),
                            "n={n}: {k:?} within the radius not visited"
                        );
                    }
                    let mut j = 0;
                    while j < n && k[j] == base[j] + r {
                        k[j] = base[j] - r;
                        j += 1;
                    }
                    if j == n {
                        break;
                    }
                    k[j] += 1;
                }
                assert!(
                    seen.len() <= 4 * inside.max(1) * n,
                    "n={n}: {} visited, {inside} inside",
                    seen.len()
                );
            }
        }
    }

    /// Restricted to an index box, the walk visits exactly the unrestricted candidates that lie
    /// in it, in the same order; and a one-point 28-D box costs one visit (issue 27: verify
    /// scanned the ~10⁹ candidates of the ball around it, 36 s).
    #[test]
    fn candidates_within_a_box_are_those_of_the_ball_in_it() {
        let mut next = uniform(777);
        for n in 1..=5usize {
            for _ in 0..40 {
                let h = 0.1 + next();
                let radius = h * (n as f64).sqrt() / 2.0 * (0.5 + 2.0 * next());
                let center: Vec<f64> = (0..n).map(|_| (next() - 0.5) * 4.0).collect();
                let lo: Vec<i64> = (0..n).map(|_| (next() * 8.0) as i64 - 6).collect();
                let shape: Vec<u64> = (0..n).map(|_| 1 + (next() * 6.0) as u64).collect();
                let inside =
                    |k: &[i64]| (0..n).all(|j| k[j] >= lo[j] && k[j] < lo[j] + shape[j] as i64);
                let mut all = Vec::new();
                for_each_candidate(&center, h, radius, |k| {
                    if inside(k) {
                        all.push(k.to_vec())
                    }
                });
                let mut clipped = Vec::new();
                for_each_candidate_in(&center, h, radius, Some((&lo, &shape)), |k| {
                    clipped.push(k.to_vec())
                });
                assert_eq!(
                    clipped, all,
                    "n={n} center {center:?} lo {lo:?} shape {shape:?}"
                );
            }
        }
        let n = 28;
        let (h, eta) = (2.0 * 0.05 / (n as f64).sqrt(), 0.05);
        let mut visits = 0;
        for_each_candidate_in(
            &vec![0.0; n],
            h,
            eta,
            Some((&vec![0; n], &vec![1; n])),
            |_| visits += 1,
        );
        assert_eq!(visits, 1);
    }

    use crate::diag::Span;

    fn boxed(lo: &[f64], hi: &[f64]) -> BoxSet {
        BoxSet {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            span: Span::default(),
        }
    }

    #[test]
    fn boost_edges_snap_onto_the_lattice() {
        let eta = 1.0 / (4000.0 * 2f64.sqrt());
        let l = Lattice::new(eta, &boxed(&[1.3, 5.7], &[1.7, 5.8])).unwrap();
        assert_eq!(l.lo, vec![5200, 22800]);
        assert_eq!(l.hi, vec![6800, 23200]);
        assert_eq!(l.points(), 642_001);
    }

    #[test]
    fn off_lattice_edges_round_inwards() {
        // spacing 0.1: [0.05, 0.31] holds 0.1, 0.2, 0.3.
        let b = index_box(&boxed(&[0.05], &[0.31]), 0.1).unwrap();
        assert_eq!((b.lo[0], b.hi[0]), (1, 3));
        let b = index_box(&boxed(&[-0.31], &[-0.05]), 0.1).unwrap();
        assert_eq!((b.lo[0], b.hi[0]), (-3, -1));
        // A box between two points is empty.
        assert!(index_box(&boxed(&[0.01], &[0.09]), 0.1).unwrap().is_empty());
    }

    #[test]
    fn snapping_matches_brute_force_on_decimal_edges() {
        // For decimals d/1000 and spacings 1/m, the snapped index is exactly the rational one.
        for m in [3u32, 7, 40, 400, 4000] {
            let h = 1.0 / m as f64;
            for d in -3000i64..3000 {
                let x = d as f64 / 1000.0;
                // x / h = d·m / 1000 exactly in rationals.
                let num = d * m as i64;
                let ceil = num.div_euclid(1000) + i64::from(num.rem_euclid(1000) != 0);
                let floor = num.div_euclid(1000);
                assert_eq!(index_at_or_above(x, h), Some(ceil), "x={x} m={m}");
                assert_eq!(index_at_or_below(x, h), Some(floor), "x={x} m={m}");
            }
        }
    }

    /// Issue 14: the tolerance is in cells, not relative to the index, so a box 10⁹ cells from
    /// the origin takes the same points as at the origin (10, not 11 with a lower edge 0.4 cells
    /// past a point).
    #[test]
    fn snapping_far_from_the_origin_is_in_cells() {
        let h = 0.001;
        for shift in [0.0, 1e3, 1e6] {
            let b = index_box(&boxed(&[shift + 0.0004], &[shift + 0.01]), h).unwrap();
            assert_eq!(b.count(), 10, "shift {shift}: {b:?}");
            // Exactly rounded inwards: the points taken are inside the box, their neighbours not.
            let (lo, hi) = (b.lo[0] as f64, b.hi[0] as f64);
            assert!(lo * h >= shift + 0.0004 - 1e-9 * h && (lo - 1.0) * h < shift + 0.0004);
            assert!(hi * h <= shift + 0.01 + 1e-9 * h && (hi + 1.0) * h > shift + 0.01);
        }
    }

    #[test]
    fn huge_indices_are_refused() {
        assert_eq!(index_at_or_above(1e300, 1e-10), None);
        assert_eq!(index_at_or_above(f64::NAN, 1.0), None);
    }

    #[test]
    fn points_outside_holes_are_found_exactly() {
        let b = |lo: [i64; 2], hi: [i64; 2]| IndexBox {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        };
        let target = b([0, 0], [9, 9]);
        // Two holes that together cover the box, and one that leaves a corner.
        let cover = [b([0, 0], [9, 4]), b([-5, 5], [20, 9])];
        assert_eq!(target.has_point_outside(&cover, 1000), Some(false));
        let corner = [b([0, 0], [9, 4]), b([0, 5], [8, 9])];
        assert_eq!(target.has_point_outside(&corner, 1000), Some(true));
        // Brute force on random holes.
        let mut seed = 7u64;
        let mut next = |m: i64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as i64).rem_euclid(m)
        };
        for _ in 0..300 {
            let holes: Vec<IndexBox> = (0..3)
                .map(|_| {
                    let (a, c) = (next(12) - 1, next(12) - 1);
                    b([a, c], [a + next(8), c + next(8)])
                })
                .collect();
            let brute =
                (0..=9).any(|x| (0..=9).any(|y| !holes.iter().any(|h| h.contains(&[x, y]))));
            assert_eq!(
                target.has_point_outside(&holes, 1000),
                Some(brute),
                "{holes:?}"
            );
        }
    }
}

/// The cells of the over-approximating abstraction (issue 31): the domain split into closed
/// boxes of width `widths[i]` along axis i, `counts[i]` of them; cell k (per axis index
/// 0 ≤ k_i < counts_i) is ∏ [origin_i + k_i·w_i, origin_i + (k_i + 1)·w_i]. Cells share their
/// faces; a point on a face belongs to both (the abstraction's transitions are computed for
/// closed cells, so either choice is sound).
#[derive(Clone, Debug, PartialEq)]
pub struct CellGrid {
    pub origin: Vec<f64>,
    pub widths: Vec<f64>,
    pub counts: Vec<u64>,
}

impl CellGrid {
    /// Per axis how far outside the exact cell [o + k·w, o + (k + 1)·w] a point can be that
    /// [`CellGrid::cell_of`] (and the C controller) assigns to it: the rounding of (x − o)/w,
    /// and the 10⁻⁹ of a width by which the domain's edge cells reach outside it.
    pub fn classification_fuzz(&self) -> Vec<f64> {
        use crate::numerics::interval::{Interval, UNIT_ROUNDOFF};
        (0..self.dimension())
            .map(|i| {
                let reach = self.origin[i].abs() + self.counts[i] as f64 * self.widths[i] * 1.0001;
                (Interval::point(8.0 * UNIT_ROUNDOFF) * reach + self.widths[i] * 1.0000001e-9).hi()
            })
            .collect()
    }

    /// Where the plant can start a period, per axis: the hull of `domain` and of the cells
    /// [o, o + N·w] (rounded outward: the check accepts N·w within 10⁻⁹ of a width of the
    /// extent, so the last cell may reach past the domain), grown by `pad` (z and the
    /// classification fuzz).
    pub fn starts_hull(
        &self,
        domain: &BoxSet,
        pad: &[f64],
    ) -> Vec<crate::numerics::interval::Interval> {
        use crate::numerics::interval::Interval;
        (0..self.dimension())
            .map(|i| {
                let o = Interval::point(self.origin[i]);
                let end =
                    o + Interval::point(self.counts[i] as f64) * Interval::point(self.widths[i]);
                let lo = domain.lo[i].min(o.lo());
                let hi = domain.hi[i].max(end.hi());
                Interval::new(lo, hi).unwrap_or(Interval::ENTIRE) + Interval::symmetric(pad[i])
            })
            .collect()
    }

    pub fn dimension(&self) -> usize {
        self.widths.len()
    }

    /// The centre of cell `k` on axis `i`: origin + (k + ½)·w.
    #[inline]
    pub fn centre(&self, i: usize, k: i64) -> f64 {
        self.origin[i] + (k as f64 + 0.5) * self.widths[i]
    }

    /// The cell that contains `x` (⌊(x − o)/w⌋: the upper one on a shared face), the nearest one within 10⁻⁹
    /// of a cell outside the domain), or `None` outside the domain.
    pub fn cell_of(&self, x: &[f64]) -> Option<Vec<i64>> {
        let mut k = Vec::with_capacity(x.len());
        for i in 0..self.dimension() {
            let t = (x[i] - self.origin[i]) / self.widths[i];
            if !t.is_finite() {
                return None;
            }
            let c = t.floor();
            let c = if c == self.counts[i] as f64 && t <= c + SNAP {
                c - 1.0
            } else if c == -1.0 && t >= -SNAP {
                0.0
            } else {
                c
            };
            if c < 0.0 || c >= self.counts[i] as f64 {
                return None;
            }
            k.push(c as i64);
        }
        Some(k)
    }

    /// The cells whose closed box lies inside `[lo, hi]` shrunk by `z` (per axis index ranges,
    /// possibly empty), the box's edges snapped onto cell edges within [`SNAP`] of a width.
    pub fn inside(&self, lo: &[f64], hi: &[f64], z: &[f64]) -> Option<IndexBox> {
        let n = self.dimension();
        let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let w = self.widths[i];
            let from = index_at_or_above(lo[i] + z[i] - self.origin[i], w)?;
            let to = index_at_or_below(hi[i] - z[i] - self.origin[i], w)? - 1;
            a.push(from.max(0));
            b.push(to.min(self.counts[i] as i64 - 1));
        }
        Some(IndexBox { lo: a, hi: b })
    }

    /// The cells whose closed box meets `[lo, hi]` grown by `z` (touching counts), as index
    /// ranges clipped to the grid (possibly empty).
    pub fn meeting(&self, lo: &[f64], hi: &[f64], z: &[f64]) -> Option<IndexBox> {
        let n = self.dimension();
        let (mut a, mut b) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let w = self.widths[i];
            let from = index_at_or_above(lo[i] - z[i] - self.origin[i], w)? - 1;
            let to = index_at_or_below(hi[i] + z[i] - self.origin[i], w)?;
            a.push(from.max(0));
            b.push(to.min(self.counts[i] as i64 - 1));
        }
        Some(IndexBox { lo: a, hi: b })
    }

    /// The number of cells (saturating: a huge grid stays huge).
    pub fn cells(&self) -> u128 {
        self.counts
            .iter()
            .fold(1u128, |acc, &c| acc.saturating_mul(c as u128))
    }
}

#[cfg(test)]
mod cell_tests {
    use super::*;

    #[test]
    fn cells_of_points_and_boxes() {
        let g = CellGrid {
            origin: vec![0.0, -1.0],
            widths: vec![0.2, 0.5],
            counts: vec![50, 4],
        };
        assert_eq!(g.cell_of(&[0.0, -1.0]), Some(vec![0, 0]));
        assert_eq!(g.cell_of(&[10.0, 1.0]), Some(vec![49, 3]));
        assert_eq!(g.cell_of(&[0.3, 0.0]), Some(vec![1, 2]));
        assert_eq!(g.cell_of(&[10.01, 0.0]), None);
        assert_eq!(g.cell_of(&[-0.01, 0.0]), None);
        assert!((g.centre(0, 0) - 0.1).abs() < 1e-15);
        // [1, 1.2] meets cells 4 (touching at 1.0), 5 and 6 (touching at 1.2).
        let m = g.meeting(&[1.0, -1.0], &[1.2, 1.0], &[0.0, 0.0]).unwrap();
        assert_eq!((m.lo[0], m.hi[0]), (4, 6));
        assert_eq!((m.lo[1], m.hi[1]), (0, 3));
        // Inside [1, 1.2]: cell 5 only; shrunk by 0.01: none.
        let s = g.inside(&[1.0, -1.0], &[1.2, 1.0], &[0.0, 0.0]).unwrap();
        assert_eq!((s.lo[0], s.hi[0]), (5, 5));
        let s = g.inside(&[1.0, -1.0], &[1.2, 1.0], &[0.01, 0.0]).unwrap();
        assert!(s.is_empty());
    }
}
