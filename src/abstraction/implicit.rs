//! The implicit abstraction (issue 11): the same transitions as the stored tables of
//! [`super::build`], computed on demand for affine modes, so that nothing proportional to the
//! transitions is ever held.
//!
//! - **Successors** of (q, p): the post Φ_p x_q + ψ_p and the lattice points within η of it, by
//!   the very code the stored build runs ([`Geometry::affine_post`], [`Geometry::successors`]),
//!   so the lists are identical, bit for bit of every float operation.
//! - **Predecessors** of (t, p): the points q with ‖h·Φ_p k_q + ψ_p − x_t‖ ≤ η, a lattice
//!   ellipsoid. With h·Φ_p = Q R (Householder QR, R upper triangular) the condition reads
//!   ‖R k − Qᵀ(x_t − ψ_p)‖ ≤ η, and the points are enumerated axis by axis from the last
//!   (Fincke–Pohst): given k_{j+1..n}, the admissible k_j form one interval. The enumeration runs
//!   with a radius η + `slack`, larger than every rounding error of the float computations
//!   involved (bounded per mode in [`Implicit::new`], which refuses the mode otherwise), and
//!   each level's interval is clipped to the lattice, never dropped ([`Candidates`]: a stiff
//!   mode's half-width (η + slack)/|R_jj| can pass 10¹⁷ cells, issue 26), so it finds a superset
//!   of the predecessors; each candidate is then confirmed by the forward test itself
//!   ([`Geometry::emits`]). Every backward edge is therefore exactly a forward edge, and
//!   every forward edge is found (docs/theory.md, "The implicit abstraction").
//!
//! Predecessors and successors come out in increasing flat order, as the stored tables hold them.

use super::{Flat, Geometry, Transitions};
use crate::certify::Certified;

/// Why a system has no implicit abstraction (the stored tables are used instead).
#[derive(Clone, Debug, PartialEq)]
pub enum Inapplicable {
    /// Mode p is nonlinear: its posts come from the Taylor integrator, not from Φ, ψ.
    Nonlinear(usize),
    /// Mode p's rounding-error bound is not small against η (an ill-conditioned Φ_p, or lattice
    /// indices so large that floats lose the cell): the enumeration could not be trusted cheaply.
    IllConditioned(usize),
    /// Mode p's enumeration may try this many candidates per target, more than
    /// [`MOST_CANDIDATES_PER_SUCCESSOR`] times the successors of a post: the lattice ellipsoid
    /// of its predecessors is long and oblique (a nearly singular Φ_p whose flat direction is
    /// not an axis), so its bounding box holds far more points than it. The enumeration would be
    /// complete but slow; the stored tables are exact at a cost proportional to the transitions.
    Costly { mode: usize, candidates: f64 },
}

/// How many candidates per successor of a post one target's enumeration may be bounded by
/// before the implicit abstraction is left for the stored tables ([`Inapplicable::Costly`]).
pub const MOST_CANDIDATES_PER_SUCCESSOR: f64 = 4096.0;

/// One mode's predecessor geometry.
struct Backward {
    /// R of h·Φ = Q R, row-major, upper triangular (R_jj ≠ 0).
    r: Vec<f64>,
    /// Qᵀ, row-major.
    qt: Vec<f64>,
    /// (η + slack)²: the enumeration radius, squared.
    radius2: f64,
    /// 1 / R_jj, for the interval centres (a product's extra rounding is within the widening
    /// of the interval ends).
    inv_diag: Vec<f64>,
    /// (η + slack) / |R_{n−1,n−1}|: the last axis's half-width, the same for every target.
    half_last: f64,
}

/// One mode's constants of the 2-D enumeration ([`Implicit::pre_2d`]), unpacked from
/// [`Backward`] and the forward geometry (the same values).
#[derive(Clone, Copy)]
struct Pre2 {
    qt: [f64; 4],
    r01: f64,
    r11: f64,
    inv_r00: f64,
    inv_r11: f64,
    half_last: f64,
    radius2: f64,
    psi: [f64; 2],
    phi1: f64,
    phi3: f64,
    eta2: f64,
}

/// The lattice abstraction of an affine system, computed on demand.
pub struct Implicit {
    pub shape: Vec<u64>,
    /// At most how many successors a post has (`Lattice::most_successors`).
    pub most_successors: u128,
    pub lo: Vec<i64>,
    h: f64,
    /// Division by the first axis's length (2-D points, which fit u32 there).
    by_s0: Option<super::FastDiv>,
    forward: Vec<Geometry<'static>>,
    backward: Vec<Backward>,
    /// Per mode in 2-D (else empty).
    pre2: Vec<Pre2>,
    /// The lowest and highest index of each of the first two axes.
    lo2: [i64; 2],
    hi2: [i64; 2],
}

/// Buffers one thread reuses across calls (no allocation per query).
#[derive(Default, Clone)]
pub struct Scratch {
    digit: Vec<u64>,
    x: Vec<f64>,
    post: Vec<f64>,
    from: Vec<i64>,
    to: Vec<i64>,
    k: Vec<i64>,
    z: Vec<f64>,
    sums: Vec<f64>,
    /// Φ_ij·x_j for j ≥ 1 on the current line of candidates (row-major n × n).
    prod: Vec<f64>,
    /// The target's coordinates.
    xt: Vec<f64>,
}

impl Scratch {
    fn fit(&mut self, n: usize) {
        if self.x.len() != n {
            *self = Scratch {
                digit: vec![0; n],
                x: vec![0.0; n],
                post: vec![0.0; n],
                from: vec![0; n],
                to: vec![0; n],
                k: vec![0; n],
                z: vec![0.0; n],
                sums: vec![0.0; n + 1],
                prod: vec![0.0; n * n],
                xt: vec![0.0; n],
            };
        }
    }
}

const U: f64 = f64::EPSILON / 2.0;

/// The lattice indices of one axis that one level of the enumeration must try: every index of
/// the axis in a real interval, the interval first clipped to the axis (issue 26). There is no
/// third case: an interval that reaches past the float range of exact indices (a near-singular
/// Φ_p makes the half-width (η + slack)/|R_jj| huge) is clipped, never dropped, and a NaN end
/// counts as unbounded, so the candidates are a superset of the predecessors by construction;
/// the forward confirmation decides.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Candidates {
    /// No index of the axis lies in the interval.
    None,
    /// The indices first..=last (first ≤ last), all of them on the axis.
    Some(i64, i64),
}

impl Candidates {
    /// The indices lo..=hi of the axis that lie in [a, z] (or might: ends are rounded
    /// outward to the axis's indices by exact ⌈ ⌉ and ⌊ ⌋ after clipping).
    #[inline]
    fn within(a: f64, z: f64, lo: i64, hi: i64) -> Candidates {
        // Clipped to the axis widened by one cell, so that ⌈a⌉ and ⌊z⌋ are exact (|·| < 2⁵⁰:
        // the lattice's indices are, `lattice::MAX_INDEX`). `f64::max`/`min` return the other
        // operand for a NaN, which thus becomes the axis's end: every index is a candidate.
        let (below, above) = (lo as f64 - 1.0, hi as f64 + 1.0);
        let a = a.max(below).min(above);
        let z = z.min(above).max(below);
        debug_assert!(a.abs() <= 2.0 * super::MAX_INDEX && z.abs() <= 2.0 * super::MAX_INDEX);
        let first = super::ceil(a).max(lo);
        let last = super::floor(z).min(hi);
        if first <= last {
            Candidates::Some(first, last)
        } else {
            Candidates::None
        }
    }
}

/// A bound on the candidates one target's enumeration tries, and (times n) on the nodes it
/// visits: every prefix k_{j..n} visited lies in the projection of the ellipsoid
/// ‖R k − z‖ ≤ radius onto those axes, whose extent along axis i is radius·‖row i of R⁻¹‖₂
/// (the ellipsoid's bounding box, the same for every z), and on the lattice. So per target at
/// most ∏ᵢ min(sᵢ, 2·radius·‖(R⁻¹)ᵢ‖ + 3) candidates (+3: the outward widening and both ends).
/// Only a cost estimate: R⁻¹ is computed in floats, and a bound that is not finite counts as
/// the whole axis.
fn candidates_bound(r: &nalgebra::DMatrix<f64>, radius: f64, shape: &[u64]) -> f64 {
    let n = shape.len();
    let inverse = r
        .clone()
        .solve_upper_triangular(&nalgebra::DMatrix::identity(n, n));
    (0..n)
        .map(|i| {
            let axis = shape[i] as f64;
            let row = inverse.as_ref().map_or(f64::INFINITY, |m| m.row(i).norm());
            let extent = 2.0 * radius * row + 3.0;
            if extent.is_finite() {
                extent.min(axis)
            } else {
                axis
            }
        })
        .product()
}

impl Implicit {
    /// The implicit abstraction of `c`, or why it has none.
    pub fn new(c: &Certified) -> Result<Implicit, Inapplicable> {
        let shape = c.lattice.shape();
        let most_successors = c.lattice.most_successors();
        let lo = c.lattice.lo.clone();
        let n = shape.len();
        let h = c.lattice.spacing;
        let mut forward = Vec::new();
        let mut backward = Vec::new();
        // The largest |coordinate| of a lattice point of the domain.
        let reach = (0..n)
            .map(|i| {
                (lo[i]
                    .unsigned_abs()
                    .max((lo[i] + shape[i] as i64 - 1).unsigned_abs())) as f64
            })
            .fold(0.0, f64::max)
            * h;
        for (p, m) in c.modes.iter().enumerate() {
            let (_, _, f) = m.affine().ok_or(Inapplicable::Nonlinear(p))?;
            let phi: Vec<f64> = (0..n * n).map(|e| f.phi[(e / n, e % n)]).collect();
            let psi: Vec<f64> = f.psi.iter().copied().collect();
            let b = f.phi.map(|v| v * h);
            let qr = b.clone().qr();
            let (q, r) = (qr.q(), qr.r());
            // How far the float factors are from an exact orthogonal Q and from h·Φ = Q R.
            let eye = nalgebra::DMatrix::<f64>::identity(n, n);
            let orth = (q.transpose() * &q - eye).amax();
            let fact = (&q * &r - &b).amax() / b.amax().max(f64::MIN_POSITIVE);
            let phi_norm = (0..n)
                .map(|i| (0..n).map(|j| f.phi[(i, j)].abs()).sum::<f64>())
                .fold(0.0, f64::max);
            let psi_max = f.psi.amax();
            // A bound on every rounding error of the forward test (post and distance) and of
            // the enumeration (Qᵀw, the partial sums of R k, the sums of squares), in the
            // units of a residual: relative errors of order n·u, orth or fact, on magnitudes at
            // most |Φ|·|x| + |ψ| + |x_t|, with a factor 16 (n + 2)² for the accumulations.
            let magnitude = phi_norm * reach + psi_max + reach + c.eta;
            let err = 16.0 * ((n + 2) * (n + 2)) as f64 * (U + orth + fact) * magnitude;
            let slack = (1e3 * err).max(1e-9 * c.eta);
            let min_diag = (0..n)
                .map(|j| r[(j, j)].abs())
                .fold(f64::INFINITY, f64::min);
            if !(slack <= 1e-3 * c.eta && min_diag > 0.0 && err.is_finite()) {
                return Err(Inapplicable::IllConditioned(p));
            }
            let radius = c.eta + slack;
            let radius2 = radius * radius * (1.0 + 4.0 * U);
            let candidates = candidates_bound(&r, radius, &shape);
            // (A NaN bound is refused too: `candidates_bound` never gives one.)
            let affordable = MOST_CANDIDATES_PER_SUCCESSOR * (most_successors.max(1) as f64);
            if candidates.is_nan() || candidates > affordable {
                return Err(Inapplicable::Costly {
                    mode: p,
                    candidates,
                });
            }
            backward.push(Backward {
                r: (0..n * n).map(|e| r[(e / n, e % n)]).collect(),
                qt: (0..n * n).map(|e| q[(e % n, e / n)]).collect(),
                radius2,
                inv_diag: (0..n).map(|j| 1.0 / r[(j, j)]).collect(),
                half_last: radius2.sqrt() / r[(n - 1, n - 1)].abs(),
            });
            forward.push(Geometry::new(&phi, &psi, None, c.eta, h, &lo, &shape));
        }
        let by_s0 = (shape[0] < 1 << 32).then(|| super::FastDiv::new(shape[0] as usize));
        let pre2 = if n == 2 {
            (0..forward.len())
                .map(|p| {
                    let (g, b): (&Geometry, &Backward) = (&forward[p], &backward[p]);
                    Pre2 {
                        qt: [b.qt[0], b.qt[1], b.qt[2], b.qt[3]],
                        r01: b.r[1],
                        r11: b.r[3],
                        inv_r00: b.inv_diag[0],
                        inv_r11: b.inv_diag[1],
                        half_last: b.half_last,
                        radius2: b.radius2,
                        psi: [g.psi[0], g.psi[1]],
                        phi1: g.phi[1],
                        phi3: g.phi[3],
                        eta2: g.eta * g.eta,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let axis = |i: usize| {
            shape
                .get(i)
                .map_or((0, 0), |&s| (lo[i], lo[i] + s as i64 - 1))
        };
        let (lo2, hi2) = ([axis(0).0, axis(1).0], [axis(0).1, axis(1).1]);
        Ok(Implicit {
            shape,
            most_successors,
            lo,
            h,
            by_s0,
            pre2,
            lo2,
            hi2,
            forward,
            backward,
        })
    }

    pub fn points(&self) -> usize {
        self.shape.iter().product::<u64>() as usize
    }

    pub fn modes(&self) -> usize {
        self.forward.len()
    }

    /// Per axis i, a bound on |k_i − q_i| for every lattice point q and every successor k of q
    /// under any mode: the largest |((Φ − I)x + ψ)_i| over the lattice's box (the value at its
    /// centre plus |Φ − I| times its half-widths, exact for an affine map), plus η, in cells,
    /// widened by a relative 10⁻⁶ and 2 cells so that the rounding of the posts and of this bound
    /// can only enlarge it (a successor is within η + 10⁻⁹ cells of its post); at most the
    /// axis's length − 1. `distributed` sizes a slab's halo with it, and checks every successor
    /// it meets against it.
    pub fn index_reach(&self) -> Vec<u64> {
        let n = self.shape.len();
        let mut reach = vec![0u64; n];
        for g in &self.forward {
            for (i, r) in reach.iter_mut().enumerate() {
                let mut at_centre = g.psi[i];
                let mut spread = 0.0;
                for j in 0..n {
                    let a = g.phi[i * n + j] - (i == j) as u8 as f64;
                    let lo = self.lo[j] as f64 * self.h;
                    let hi = (self.lo[j] + self.shape[j] as i64 - 1) as f64 * self.h;
                    at_centre += a * (lo + hi) / 2.0;
                    spread += a.abs() * (hi - lo) / 2.0;
                }
                let cells = ((at_centre.abs() + spread + g.eta) / self.h) * (1.0 + 1e-6) + 2.0;
                let cells = if cells.is_finite() {
                    cells.ceil()
                } else {
                    f64::MAX
                };
                let d = (cells.min(u64::MAX as f64) as u64).min(self.shape[i] - 1);
                *r = (*r).max(d);
            }
        }
        reach
    }

    fn digits(&self, q: u64, digit: &mut [u64]) {
        let mut rest = q;
        for (d, &s) in digit.iter_mut().zip(&self.shape) {
            *d = rest % s;
            rest /= s;
        }
    }

    /// Appends the successors of point `q` under mode `p`, increasing: the stored table's row.
    pub fn post<I: Flat>(&self, q: u64, p: usize, s: &mut Scratch, out: &mut Vec<I>) {
        let n = self.shape.len();
        let g = &self.forward[p];
        if let (2, Some(by_s0), true) = (n, self.by_s0, q <= u32::MAX as u64) {
            // The stored build's 2-D path for one point: the post from the tabulated first
            // partial sums, then the unrolled candidates (the digits by a multiply and shift).
            let (d1, d0) = by_s0.divmod(q as usize);
            let x1 = g.coords[1][d1];
            let y0 = g.first[0][d0] + g.phi[1] * x1;
            let y1 = g.first[1][d0] + g.phi[3] * x1;
            g.successors_2d(y0, y1, out);
            return;
        }
        s.fit(n);
        self.digits(q, &mut s.digit);
        g.affine_post(&s.digit, &mut s.x, &mut s.post);
        g.successors(&s.post, &mut s.from, &mut s.to, &mut s.k, out);
    }

    /// The concatenated successor lists of the points in `range` under mode `p`, with the end of
    /// each point's list in `ends`: the stored build's own routine ([`Geometry::rows`]), for
    /// sweeps over consecutive points.
    pub fn rows<I: Flat>(
        &self,
        p: usize,
        range: std::ops::Range<usize>,
        ends: &mut [u32],
    ) -> Vec<I> {
        self.forward[p].rows(range, ends)
    }

    /// Appends the predecessors of point `t` under mode `p` (every q with t among the successors
    /// of (q, p)), increasing.
    pub fn pre<I: Flat>(&self, t: u64, p: usize, s: &mut Scratch, out: &mut Vec<I>) {
        self.pre_where(t, p, s, |_| true, out)
    }

    /// [`Implicit::pre`] restricted to the q with `keep(q)`: in 2-D `keep` is asked before the
    /// forward confirmation, which a game can thus skip for the points it no longer cares about
    /// (a mode already removed); elsewhere the list is filtered.
    pub fn pre_where<I: Flat>(
        &self,
        t: u64,
        p: usize,
        s: &mut Scratch,
        keep: impl Fn(usize) -> bool,
        out: &mut Vec<I>,
    ) {
        let n = self.shape.len();
        if let (2, Some(by_s0), true) = (n, self.by_s0, t <= u32::MAX as u64) {
            self.pre_2d(t as u32, by_s0, p, keep, out);
            return;
        }
        let from = out.len();
        self.pre_nd(t, p, s, out);
        let mut kept = from;
        for i in from..out.len() {
            if keep(out[i].get()) {
                out[kept] = out[i];
                kept += 1;
            }
        }
        out.truncate(kept);
    }

    /// The general enumeration (any n).
    fn pre_nd<I: Flat>(&self, t: u64, p: usize, s: &mut Scratch, out: &mut Vec<I>) {
        let n = self.shape.len();
        s.fit(n);
        self.digits(t, &mut s.digit);
        let g = &self.forward[p];
        let b = &self.backward[p];
        // w = x_t − ψ, z = Qᵀ w.
        for i in 0..n {
            s.x[i] = (self.lo[i] + s.digit[i] as i64) as f64 * self.h - g.psi[i];
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += b.qt[i * n + j] * s.x[j];
            }
            s.z[i] = acc;
        }
        // The target's relative indices and coordinates, for the forward confirmation.
        for i in 0..n {
            s.to[i] = s.digit[i] as i64;
            s.xt[i] = (self.lo[i] + s.to[i]) as f64 * self.h;
        }
        s.sums[n] = 0.0;
        self.level(n - 1, p, s, out);
    }

    /// [`Implicit::pre`] for n = 2, unrolled: the same two levels of the enumeration (the
    /// centres by the reciprocals of R's diagonal, the last half-width precomputed), then per
    /// candidate `keep`, the same distance as the forward test and its candidate box
    /// ([`Geometry::lists_2d_at`], the checks of [`Geometry::successors_2d`]).
    fn pre_2d<I: Flat>(
        &self,
        t: u32,
        by_s0: super::FastDiv,
        p: usize,
        keep: impl Fn(usize) -> bool,
        out: &mut Vec<I>,
    ) {
        let g = &self.forward[p];
        let c = &self.pre2[p];
        let (lo, hi) = (self.lo2, self.hi2);
        let (d1, d0) = by_s0.divmod(t as usize);
        let (coords0, coords1) = (&g.coords[0], &g.coords[1]);
        let (xt0, xt1) = (coords0[d0], coords1[d1]);
        let (w0, w1) = (xt0 - c.psi[0], xt1 - c.psi[1]);
        let z0 = c.qt[0] * w0 + c.qt[1] * w1;
        let z1 = c.qt[2] * w0 + c.qt[3] * w1;
        // The target's absolute indices, for the forward test's candidate box.
        let (m0, m1) = ((lo[0] + d0 as i64) as f64, (lo[1] + d1 as i64) as f64);
        let range = |centre: f64, half: f64, axis: usize| {
            let tiny = 1e-6 + 8.0 * U * (centre.abs() + half);
            Candidates::within(
                centre - half - tiny,
                centre + half + tiny,
                lo[axis],
                hi[axis],
            )
        };
        let Candidates::Some(first1, last1) = range(z1 * c.inv_r11, c.half_last, 1) else {
            return;
        };
        let (first0_all, first1_all) = (&g.first[0], &g.first[1]);
        let s0 = (hi[0] - lo[0] + 1) as usize;
        for k1 in first1..=last1 {
            let res = c.r11 * k1 as f64 - z1;
            let rest = c.radius2 - res * res;
            if rest < 0.0 {
                continue;
            }
            let Candidates::Some(first0, last0) = range(
                (z0 - c.r01 * k1 as f64) * c.inv_r00,
                rest.sqrt() * c.inv_r00.abs(),
                0,
            ) else {
                continue;
            };
            let e1 = (k1 - lo[1]) as usize;
            let x1 = coords1[e1];
            let (q0, q1) = (c.phi1 * x1, c.phi3 * x1);
            let base = e1 * s0;
            let (from0, to0) = ((first0 - lo[0]) as usize, (last0 - lo[0]) as usize);
            let firsts = first0_all[from0..=to0].iter().zip(&first1_all[from0..=to0]);
            for (e0, (&f0, &f1)) in (from0..).zip(firsts) {
                if !keep(base + e0) {
                    continue;
                }
                let (y0, y1) = (f0 + q0, f1 + q1);
                let (a, b) = (y0 - xt0, y1 - xt1);
                if a * a + b * b <= c.eta2 && g.lists_2d_at(y0, y1, m0, m1) {
                    out.push(I::from_u64((base + e0) as u64));
                }
            }
        }
    }

    /// Enumerates axis `j` given the (absolute) indices `s.k[j + 1..]` and their residual sum
    /// of squares `s.sums[j + 1]`.
    fn level<I: Flat>(&self, j: usize, p: usize, s: &mut Scratch, out: &mut Vec<I>) {
        let n = self.shape.len();
        let b = &self.backward[p];
        let rest = b.radius2 - s.sums[j + 1];
        if rest < 0.0 {
            return;
        }
        let mut partial = 0.0;
        for l in j + 1..n {
            partial += b.r[j * n + l] * s.k[l] as f64;
        }
        let rjj = b.r[j * n + j];
        let centre = (s.z[j] - partial) / rjj;
        let half = rest.sqrt() / rjj.abs();
        // Widened by a millionth of a cell (and the division's rounding) so that ⌈⌉ and ⌊⌋
        // can only add a candidate.
        let tiny = 1e-6 + 8.0 * U * (centre.abs() + half);
        let axis = (self.lo[j], self.lo[j] + self.shape[j] as i64 - 1);
        let Candidates::Some(first, last) =
            Candidates::within(centre - half - tiny, centre + half + tiny, axis.0, axis.1)
        else {
            return;
        };
        if j == 0 {
            self.confirm_line(p, first, last, s, out);
            return;
        }
        for kj in first..=last {
            s.k[j] = kj;
            let res = rjj * kj as f64 + partial - s.z[j];
            s.sums[j] = s.sums[j + 1] + res * res;
            self.level(j - 1, p, s, out);
        }
    }

    /// Pushes every candidate k_0 ∈ [first, last] (with `s.k[1..]`) whose forward test lists the
    /// target. The post is Φ x + ψ summed exactly as [`Geometry::affine_post`] sums it — the
    /// first partial sum ψ_i + Φ_i0·x_0 from the table `first`, then the products Φ_ij·x_j of the
    /// line, which do not depend on k_0 — and the distance as [`Geometry::emits`] computes it
    /// (which decides when the distance passes: it also checks the candidate bounds).
    fn confirm_line<I: Flat>(
        &self,
        p: usize,
        first: i64,
        last: i64,
        s: &mut Scratch,
        out: &mut Vec<I>,
    ) {
        let n = self.shape.len();
        let g = &self.forward[p];
        let mut base = 0u64;
        let mut stride = self.shape[0];
        for j in 1..n {
            let d = s.k[j] - self.lo[j];
            base += d as u64 * stride;
            stride *= self.shape[j];
            let x = (self.lo[j] + d) as f64 * self.h;
            for i in 0..n {
                s.prod[i * n + j] = g.phi[i * n + j] * x;
            }
        }
        let eta2 = g.eta * g.eta;
        for k0 in first..=last {
            let d0 = (k0 - self.lo[0]) as usize;
            let mut d2 = 0.0;
            for i in 0..n {
                let mut acc = g.first[i][d0];
                for j in 1..n {
                    acc += s.prod[i * n + j];
                }
                s.post[i] = acc;
                let d = acc - s.xt[i];
                d2 += d * d;
            }
            if d2 <= eta2 && g.emits(&s.post, &s.to) {
                out.push(I::from_u64(base + d0 as u64));
            }
        }
    }
}

impl Transitions for Implicit {
    /// The scratch vectors, the list handed out, and the row ends of [`Transitions::each_post`].
    type Buf = (Scratch, Vec<u32>, Vec<u32>);

    fn points(&self) -> usize {
        Implicit::points(self)
    }

    fn modes(&self) -> usize {
        Implicit::modes(self)
    }

    fn post<'a>(&'a self, q: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32] {
        buf.1.clear();
        Implicit::post(self, q as u64, p, &mut buf.0, &mut buf.1);
        &buf.1
    }

    fn pre<'a>(&'a self, t: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32] {
        buf.1.clear();
        Implicit::pre(self, t as u64, p, &mut buf.0, &mut buf.1);
        &buf.1
    }

    fn each_post(
        &self,
        p: usize,
        range: std::ops::Range<usize>,
        buf: &mut Self::Buf,
        mut f: impl FnMut(usize, &[u32]),
    ) {
        // Runs of at most LIST transitions' worth of points, as the sweep of the safety game.
        let piece = (crate::certify::SWEEP_LIST as u128 / self.most_successors).max(1) as usize;
        let ends = &mut buf.2;
        let mut start = range.start;
        while start < range.end {
            let end = range.end.min(start + piece);
            ends.resize(end - start, 0);
            let list = self.rows::<u32>(p, start..end, ends);
            let mut from = 0usize;
            for (i, &e) in ends.iter().enumerate() {
                f(start + i, &list[from..e as usize]);
                from = e as usize;
            }
            start = end;
        }
    }

    fn pre_hint<'a>(
        &'a self,
        t: u32,
        p: usize,
        buf: &'a mut Self::Buf,
        keep: impl Fn(usize) -> bool,
    ) -> &'a [u32] {
        buf.1.clear();
        Implicit::pre_where(self, t as u64, p, &mut buf.0, keep, &mut buf.1);
        &buf.1
    }
}

#[cfg(test)]
mod tests {
    use super::Candidates;

    #[test]
    fn candidates_are_clipped_never_dropped() {
        let within = Candidates::within;
        assert_eq!(within(2.5, 7.2, 0, 10), Candidates::Some(3, 7));
        assert_eq!(within(-3.0, 3.0, -3, 3), Candidates::Some(-3, 3));
        assert_eq!(within(3.1, 3.9, 0, 10), Candidates::None);
        // Far past the exact float indices (the stiff mode of issue 26): the whole axis.
        assert_eq!(within(-1e18, 1e18, -20, 20), Candidates::Some(-20, 20));
        assert_eq!(
            within(f64::NEG_INFINITY, f64::INFINITY, 0, 4),
            Candidates::Some(0, 4)
        );
        assert_eq!(within(-1e18, 2.0, -20, 20), Candidates::Some(-20, 2));
        // Wholly beyond one end: none.
        assert_eq!(within(1e17, 1e18, -20, 20), Candidates::None);
        assert_eq!(within(f64::INFINITY, f64::INFINITY, 0, 4), Candidates::None);
        assert_eq!(within(-1e18, -1e17, -20, 20), Candidates::None);
        // A NaN end is unbounded on its side.
        assert_eq!(within(f64::NAN, 2.0, 0, 4), Candidates::Some(0, 2));
        assert_eq!(within(1.0, f64::NAN, 0, 4), Candidates::Some(1, 4));
        assert_eq!(within(f64::NAN, f64::NAN, 0, 4), Candidates::Some(0, 4));
    }
}
