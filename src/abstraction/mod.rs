//! Stage 4, abstraction: `build(&Certified) -> Abstraction`, the lattice abstraction T_{τs,η}
//! restricted to the domain C (paper, Sec. 4.1 and the end of Sec. 4).
//!
//! States are the lattice points of C, numbered with the first axis varying fastest. For every
//! (point q, mode p) the post x(τs, q, p) = Φ_p q + ψ_p is computed exactly (affine flow), and its
//! successors are every lattice point q' of C with ‖x(τs, q, p) − q'‖ ≤ η (DESIGN.md,
//! "Transitions"; successors outside C are not part of the model).
//!
//! The graph is stored as one successor table per mode ([`Posts`]: row q lists its successors in
//! increasing order), about 4 bytes per transition plus 4 per row. Rows are computed in parallel
//! with rayon over fixed blocks of points, and each block's lists stay where they were computed
//! (no concatenation: the copy, and the first touch of a second array, was a third of the
//! stage), so the tables are identical for any thread count. Predecessor tables are plain
//! compressed sparse rows ([`Csr`]). The dwell-time product (q, p, i) is *not* stored: the games
//! in `synthesis` walk this base graph and handle the mode and counter themselves.

pub mod graph;
pub mod implicit;

use crate::certify::Certified;
use crate::lattice::MAX_INDEX;
use rayon::prelude::*;

/// A flat point index: `u32` in the stored tables (and wherever the points fit it), `u64` on the
/// implicit path past 2³² points. The code that lists successors is generic over it, so both
/// widths run the same float operations.
pub trait Flat: Copy + Send + Sync + std::fmt::Debug + PartialEq + 'static {
    fn from_u64(x: u64) -> Self;
    fn get(self) -> usize;
}

impl Flat for u32 {
    #[inline]
    fn from_u64(x: u64) -> u32 {
        x as u32
    }

    #[inline]
    fn get(self) -> usize {
        self as usize
    }
}

impl Flat for u64 {
    #[inline]
    fn from_u64(x: u64) -> u64 {
        x
    }

    #[inline]
    fn get(self) -> usize {
        self as usize
    }
}

/// A compressed sparse row table: row r is `targets[offsets[r]..offsets[r + 1]]`.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Csr {
    pub offsets: Vec<u32>,
    pub targets: Vec<u32>,
}

impl Csr {
    pub fn rows(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        &self.targets[self.offsets[r] as usize..self.offsets[r + 1] as usize]
    }

    /// The transposed table over `columns` rows: row q' lists every r with q' in row r,
    /// increasing.
    pub fn transpose(&self, columns: usize) -> Csr {
        transpose(self.rows(), columns, |r| self.row(r), |_| true)
    }
}

/// log₂ of the points per block of a [`Posts`] table (and per parallel work item of the build).
const BLOCK_SHIFT: u32 = 13;
/// Points per block: fixed, so the split never depends on the thread count.
const CHUNK: usize = 1 << BLOCK_SHIFT;

/// One mode's successor table, as the parallel build produced it: per block of [`CHUNK`] rows,
/// the block's lists concatenated, and the block's bounds `[0, end of row 0, end of row 1, …]`.
/// Row r of block b = r / CHUNK is `blocks[b][bounds[r + b] .. bounds[r + b + 1]]`: two loads
/// and no branch, as in a plain CSR.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Posts {
    rows: usize,
    bounds: Vec<u32>,
    blocks: Vec<Vec<u32>>,
    /// Transitions in the blocks before each block: global edge positions for petgraph.
    before: Vec<u64>,
}

impl Posts {
    /// A table from explicit rows (each increasing), blocked as the build blocks it.
    pub fn from_rows(rows: &[Vec<u32>]) -> Posts {
        let mut bounds = Vec::with_capacity(rows.len() + rows.len().div_ceil(CHUNK));
        let blocks = rows
            .chunks(CHUNK)
            .map(|block| {
                let mut out = Vec::new();
                bounds.push(0);
                for row in block {
                    out.extend_from_slice(row);
                    bounds.push(out.len() as u32);
                }
                out
            })
            .collect();
        Posts::new(rows.len(), bounds, blocks)
    }

    fn new(rows: usize, bounds: Vec<u32>, blocks: Vec<Vec<u32>>) -> Posts {
        debug_assert_eq!(bounds.len(), rows + blocks.len());
        let mut before = Vec::with_capacity(blocks.len());
        let mut acc = 0u64;
        for b in &blocks {
            before.push(acc);
            acc += b.len() as u64;
        }
        Posts {
            rows,
            bounds,
            blocks,
            before,
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The successors of row r, increasing.
    #[inline]
    pub fn row(&self, r: usize) -> &[u32] {
        let b = r >> BLOCK_SHIFT;
        let i = r + b;
        &self.blocks[b][self.bounds[i] as usize..self.bounds[i + 1] as usize]
    }

    /// The position of row r's first transition among all transitions of the table.
    pub fn position(&self, r: usize) -> u64 {
        let b = r >> BLOCK_SHIFT;
        self.before[b] + self.bounds[r + b] as u64
    }

    /// Number of transitions.
    pub fn transitions(&self) -> usize {
        self.blocks.iter().map(Vec::len).sum()
    }

    /// The predecessor table over `columns` points: row q' lists every r with q' in row r,
    /// increasing (the lists the games walk).
    pub fn transpose(&self, columns: usize) -> Csr {
        transpose(self.rows(), columns, |r| self.row(r), |_| true)
    }

    /// [`Posts::transpose`] of the rows r with `keep[r]` only. The games pass the safe points:
    /// an unsafe point is never winning, so no update ever needs to reach it, and the lists of
    /// the (many) points inside an avoid box or outside the safe set come out empty.
    pub fn transpose_kept(&self, columns: usize, keep: &[bool]) -> Csr {
        assert_eq!(keep.len(), self.rows(), "one flag per row");
        transpose(self.rows(), columns, |r| self.row(r), |r| keep[r])
    }
}

/// The transposed table of `rows` rows over `columns` columns, taking the rows r with `keep(r)`.
fn transpose<'a>(
    rows: usize,
    columns: usize,
    row: impl Fn(usize) -> &'a [u32],
    keep: impl Fn(usize) -> bool,
) -> Csr {
    // Counts at t + 2, prefix sums so that offsets[t + 1] is the start of row t, then the
    // scatter advances offsets[t + 1] to the end of row t = the start of row t + 1: the
    // offsets come out right with no second array (the classic shifted counting sort).
    let mut offsets = crate::memory::zeroed::<u32>(columns + 2);
    let mut edges = 0usize;
    for r in (0..rows).filter(|&r| keep(r)) {
        let list = row(r);
        edges += list.len();
        for &t in list {
            offsets[t as usize + 2] += 1;
        }
    }
    let mut acc = 0u32;
    for o in offsets.iter_mut() {
        acc += *o;
        *o = acc;
    }
    let mut targets = crate::memory::zeroed::<u32>(edges);
    for r in (0..rows).filter(|&r| keep(r)) {
        for &t in row(r) {
            let f = &mut offsets[t as usize + 1];
            targets[*f as usize] = r as u32;
            *f += 1;
        }
    }
    offsets.truncate(columns + 1);
    Csr { offsets, targets }
}

/// The lattice abstraction over the domain: per mode, the successor lists of every point.
#[derive(Clone, Debug, PartialEq)]
pub struct Abstraction {
    /// Points per axis.
    pub shape: Vec<u64>,
    /// Lowest lattice index per axis (point q has indices lo + the digits of q).
    pub lo: Vec<i64>,
    /// `posts[p].row(q)`: the successors of q under mode p.
    pub posts: Vec<Posts>,
}

impl Abstraction {
    pub fn points(&self) -> usize {
        self.shape.iter().product::<u64>() as usize
    }

    pub fn modes(&self) -> usize {
        self.posts.len()
    }

    /// The successors of point `q` under mode `p`, increasing.
    #[inline]
    pub fn post(&self, q: u32, p: usize) -> &[u32] {
        self.posts[p].row(q as usize)
    }

    /// Number of transitions (q, p, q').
    pub fn transitions(&self) -> usize {
        self.posts.iter().map(Posts::transitions).sum()
    }

    /// Lattice indices of flat point `q`.
    pub fn indices(&self, q: u32) -> Vec<i64> {
        let mut rest = q as u64;
        self.shape
            .iter()
            .zip(&self.lo)
            .map(|(&s, &l)| {
                let k = rest % s;
                rest /= s;
                l + k as i64
            })
            .collect()
    }

    /// Bytes held by the tables: 4 per row end and 4 per transition.
    pub fn bytes(&self) -> usize {
        self.posts
            .iter()
            .map(|c| 4 * (c.rows() + c.transitions()))
            .sum()
    }
}

/// Division by a fixed divisor d < 2³² for dividends < 2³², by a multiply and a shift: the
/// hot loops decompose state indices, and a hardware division costs tens of cycles.
/// With M = ⌊2⁶⁴/d⌋ + 1, M·d = 2⁶⁴ + e with 0 < e ≤ d, so x·M/2⁶⁴ = x/d + x·e/(d·2⁶⁴), and the
/// excess is below 2³²·d/(d·2⁶⁴) = 2⁻³² < 1/d for x, d < 2³²: it cannot carry x/d past the next
/// integer (the fractional part of x/d is at most (d−1)/d). A test checks values near multiples.
#[derive(Clone, Copy, Debug)]
pub struct FastDiv {
    d: u64,
    m: u128,
}

impl FastDiv {
    pub fn new(d: usize) -> FastDiv {
        assert!(d > 0 && (d as u64) < (1 << 32), "divisor out of range");
        FastDiv {
            d: d as u64,
            m: (u64::MAX / d as u64) as u128 + 1,
        }
    }

    /// (x / d, x % d) for x < 2³².
    #[inline]
    pub fn divmod(self, x: usize) -> (usize, usize) {
        let q = ((x as u128 * self.m) >> 64) as u64;
        (q as usize, (x as u64 - q * self.d) as usize)
    }
}

/// The transitions a game reads, stored ([`Stored`]) or computed on demand
/// ([`implicit::Implicit`]): one interface, so that a solver written once runs on both.
pub trait Transitions: Sync {
    /// What a query needs between calls (nothing for stored tables; buffers for the implicit
    /// abstraction). One per thread, and one per list held at a time.
    type Buf: Default + Send;
    fn points(&self) -> usize;
    fn modes(&self) -> usize;
    /// The successors of point `q` under mode `p`, increasing.
    fn post<'a>(&'a self, q: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32];
    /// The predecessors of point `t` under mode `p` (the points whose successors contain t),
    /// increasing; for stored tables, those the predecessor tables were built with.
    fn pre<'a>(&'a self, t: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32];
    /// Calls `f(q, successors of q under p)` for every q in `range`, in increasing q. Stored
    /// tables look each row up; the implicit abstraction computes a run of consecutive rows by
    /// the stored build's row routine (no division per point, the first partial sums
    /// tabulated), which is cheaper than a [`Transitions::post`] per point.
    fn each_post(
        &self,
        p: usize,
        range: std::ops::Range<usize>,
        buf: &mut Self::Buf,
        mut f: impl FnMut(usize, &[u32]),
    ) {
        for q in range {
            f(q, self.post(q as u32, p, buf));
        }
    }
    /// [`Transitions::pre`], where the points q with `!keep(q)` may be left out: a hint, so the
    /// caller still tests what it needs of each q. The implicit abstraction then skips their
    /// forward confirmation; stored tables hand out their whole list.
    fn pre_hint<'a>(
        &'a self,
        t: u32,
        p: usize,
        buf: &'a mut Self::Buf,
        keep: impl Fn(usize) -> bool,
    ) -> &'a [u32] {
        let _ = keep;
        self.pre(t, p, buf)
    }
}

/// A reference to transitions is transitions (so that an arena can own its `Transitions`,
/// stored tables by value, the implicit abstraction by reference).
impl<T: Transitions> Transitions for &T {
    type Buf = T::Buf;

    fn points(&self) -> usize {
        (**self).points()
    }

    fn modes(&self) -> usize {
        (**self).modes()
    }

    #[inline]
    fn post<'a>(&'a self, q: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32] {
        (**self).post(q, p, buf)
    }

    #[inline]
    fn pre<'a>(&'a self, t: u32, p: usize, buf: &'a mut Self::Buf) -> &'a [u32] {
        (**self).pre(t, p, buf)
    }

    fn each_post(
        &self,
        p: usize,
        range: std::ops::Range<usize>,
        buf: &mut Self::Buf,
        f: impl FnMut(usize, &[u32]),
    ) {
        (**self).each_post(p, range, buf, f)
    }

    #[inline]
    fn pre_hint<'a>(
        &'a self,
        t: u32,
        p: usize,
        buf: &'a mut Self::Buf,
        keep: impl Fn(usize) -> bool,
    ) -> &'a [u32] {
        (**self).pre_hint(t, p, buf, keep)
    }
}

/// Stored successor tables with their predecessor tables.
pub struct Stored<'a> {
    pub abstraction: &'a Abstraction,
    pub preds: &'a [Csr],
}

impl Transitions for Stored<'_> {
    type Buf = ();

    fn points(&self) -> usize {
        self.abstraction.points()
    }

    fn modes(&self) -> usize {
        self.abstraction.modes()
    }

    #[inline]
    fn post<'a>(&'a self, q: u32, p: usize, _: &'a mut ()) -> &'a [u32] {
        self.abstraction.post(q, p)
    }

    #[inline]
    fn pre<'a>(&'a self, t: u32, p: usize, _: &'a mut ()) -> &'a [u32] {
        self.preds[p].row(t as usize)
    }

    fn each_post(
        &self,
        p: usize,
        range: std::ops::Range<usize>,
        _: &mut (),
        mut f: impl FnMut(usize, &[u32]),
    ) {
        let posts = &self.abstraction.posts[p];
        for q in range {
            f(q, posts.row(q));
        }
    }
}

/// Builds the abstraction of a certified system.
///
/// One parallel pass over every (mode, block of points): each work item writes its rows' ends
/// into its slice of the mode's `ends` (first touched there, spread over the threads) and
/// returns its block's lists, which stay the table's storage.
pub fn build(c: &Certified) -> Abstraction {
    build_metered(c, &crate::progress::Meter::default())
}

/// [`build`], advancing `meter` by the rows computed (points × modes in all).
pub fn build_metered(c: &Certified, meter: &crate::progress::Meter) -> Abstraction {
    let shape = c.lattice.shape();
    let lo = c.lattice.lo.clone();
    let points: usize = shape.iter().product::<u64>() as usize;
    let n = shape.len();
    // Φ row-major and ψ as flat arrays, per mode: the hot loop allocates nothing.
    // (Nonlinear modes: no Φ, ψ; their posts come from the Taylor integrator.)
    let flows: Vec<(Vec<f64>, Vec<f64>)> = c
        .modes
        .iter()
        .map(|m| match m.affine() {
            Some((_, _, f)) => {
                let phi: Vec<f64> = (0..n * n).map(|e| f.phi[(e / n, e % n)]).collect();
                (phi, f.psi.iter().copied().collect())
            }
            None => (Vec::new(), Vec::new()),
        })
        .collect();
    let geometries: Vec<Geometry> = flows
        .iter()
        .zip(&c.modes)
        .map(|((phi, psi), m)| {
            let taylor = m.nonlinear().map(|nl| &nl.flow);
            Geometry::new(phi, psi, taylor, c.eta, c.lattice.spacing, &lo, &shape)
        })
        .collect();
    let blocks_per_mode = points.div_ceil(CHUNK);
    // Zero-initialised by the allocator (fallibly); pages are mapped at the first write, in the
    // pass below.
    // Each block's bounds are CHUNK + 1 entries (the last block's fewer), starting with its 0.
    let mut bounds: Vec<Vec<u32>> = geometries
        .iter()
        .map(|_| crate::memory::lazy_zeroed::<u32>(points + blocks_per_mode))
        .collect();
    let items: Vec<(usize, usize, &mut [u32])> = bounds
        .iter_mut()
        .enumerate()
        .flat_map(|(p, e)| {
            e.chunks_mut(CHUNK + 1)
                .enumerate()
                .map(move |(b, slice)| (p, b, slice))
        })
        .collect();
    meter.start("rows", (points * geometries.len()) as u64);
    let blocks: Vec<Vec<u32>> = items
        .into_par_iter()
        .map(|(p, b, slice)| {
            let start = b * CHUNK;
            let ends = &mut slice[1..];
            let rows = geometries[p].rows(start..start + ends.len(), ends);
            meter.add(ends.len() as u64);
            rows
        })
        .collect();
    let mut blocks = blocks.into_iter();
    let posts = bounds
        .into_iter()
        .map(|e| Posts::new(points, e, blocks.by_ref().take(blocks_per_mode).collect()))
        .collect();
    Abstraction { shape, lo, posts }
}

/// x rounded to the nearest integer (ties to even), for |x| < 2⁵¹: adding 1.5·2⁵² leaves no
/// fraction bits, and the integer then sits in the low bits of the sum's representation. Plain
/// float and integer operations: no libm call (the baseline x86-64 target has no rounding
/// instruction) and none of the range checks of a saturating `as` cast, for every candidate box
/// of every post.
#[inline]
fn round_to_int(x: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²
    (x + MAGIC).to_bits() as i64 - MAGIC.to_bits() as i64
}

/// ⌊x⌋ for |x| < 2⁵⁰ (callers check against `MAX_INDEX`).
#[inline]
fn floor(x: f64) -> i64 {
    let r = round_to_int(x);
    r - ((r as f64 > x) as i64)
}

/// ⌈x⌉ for |x| < 2⁵⁰.
#[inline]
fn ceil(x: f64) -> i64 {
    let r = round_to_int(x);
    r + (((r as f64) < x) as i64)
}

/// What one mode's successor computation needs (owned: the implicit abstraction keeps one per
/// mode for the whole synthesis).
pub(crate) struct Geometry<'a> {
    phi: Vec<f64>,
    psi: Vec<f64>,
    /// A nonlinear mode's integrator (then `phi`, `psi` are empty).
    taylor: Option<&'a crate::numerics::taylor::TaylorFlow>,
    eta: f64,
    h: f64,
    /// 1 / h, computed once (the same value every candidate box was computed with before).
    inv_h: f64,
    lo: Vec<i64>,
    shape: Vec<u64>,
    /// `coords[i][k]` = (lo_i + k)·h, the coordinate of index k on axis i.
    coords: Vec<Vec<f64>>,
    /// `first[i][k]` = ψ_i + Φ_i0·coords[0][k]: the first partial sum of post coordinate i,
    /// which depends on the first axis only. Tabulating products and partial sums changes no
    /// floating-point operation, only how often it is done.
    first: Vec<Vec<f64>>,
}

impl<'a> Geometry<'a> {
    pub(crate) fn new(
        phi: &[f64],
        psi: &[f64],
        taylor: Option<&'a crate::numerics::taylor::TaylorFlow>,
        eta: f64,
        h: f64,
        lo: &[i64],
        shape: &[u64],
    ) -> Self {
        let n = shape.len();
        let coords: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..shape[i] as i64)
                    .map(|k| (lo[i] + k) as f64 * h)
                    .collect()
            })
            .collect();
        let first = if taylor.is_some() {
            Vec::new()
        } else {
            (0..n)
                .map(|i| coords[0].iter().map(|&x| psi[i] + phi[i * n] * x).collect())
                .collect()
        };
        Geometry {
            phi: phi.to_vec(),
            psi: psi.to_vec(),
            taylor,
            eta,
            h,
            inv_h: 1.0 / h,
            lo: lo.to_vec(),
            shape: shape.to_vec(),
            coords,
            first,
        }
    }

    /// The concatenated successor lists of the points in `range`, with the end of each point's
    /// list written to `ends` (one per point of the range).
    fn rows<I: Flat>(&self, range: std::ops::Range<usize>, ends: &mut [u32]) -> Vec<I> {
        let n = self.shape.len();
        if n == 2 && self.taylor.is_none() {
            return self.rows_2d(range, ends);
        }
        let mut ws = crate::numerics::taylor::Workspace::default();
        let mut succ = Vec::with_capacity(range.len() * 2);
        let mut x = vec![0.0; n];
        let mut post = vec![0.0; n];
        let mut from = vec![0i64; n];
        let mut to = vec![0i64; n];
        let mut k = vec![0i64; n];
        // The digits of q (first axis fastest), advanced by an odometer: no division per row.
        let mut digit = vec![0u64; n];
        let mut rest = range.start as u64;
        for i in 0..n {
            digit[i] = rest % self.shape[i];
            rest /= self.shape[i];
        }
        for end in ends.iter_mut().take(range.len()) {
            for i in 0..n {
                x[i] = (self.lo[i] + digit[i] as i64) as f64 * self.h;
            }
            for i in 0..n {
                if digit[i] + 1 < self.shape[i] {
                    digit[i] += 1;
                    break;
                }
                digit[i] = 0;
            }
            if let Some(t) = self.taylor {
                t.apply_into(&x, &mut post, &mut ws);
            } else {
                // Φ q + ψ, summed in the same order as `AffineFlow::apply`.
                for i in 0..n {
                    let mut acc = self.psi[i];
                    for j in 0..n {
                        acc += self.phi[i * n + j] * x[j];
                    }
                    post[i] = acc;
                }
            }
            self.successors(&post, &mut from, &mut to, &mut k, &mut succ);
            *end = succ.len() as u32;
        }
        succ
    }

    /// [`Geometry::rows`] for n = 2, unrolled. It performs the same floating-point operations in
    /// the same order as the general path (same post, same squared distance), so the two give
    /// identical tables (a test checks it).
    fn rows_2d<I: Flat>(&self, range: std::ops::Range<usize>, ends: &mut [u32]) -> Vec<I> {
        let mut succ = Vec::with_capacity(range.len() * 2);
        let (s0, s1) = (self.shape[0] as i64, self.shape[1] as i64);
        let (p01, p11) = (self.phi[1], self.phi[3]);
        let xs1 = &self.coords[1];
        let (f0, f1) = (&self.first[0], &self.first[1]);
        let mut d0 = range.start % s0 as usize;
        let mut d1 = range.start / s0 as usize;
        // p01·x1 and p11·x1 for the current line.
        let (mut t0, mut t1) = (p01 * xs1[d1], p11 * xs1[d1]);
        for end in ends.iter_mut().take(range.len()) {
            // c + p·x0 + p'·x1, evaluated left to right as in the general path.
            let y0 = f0[d0] + t0;
            let y1 = f1[d0] + t1;
            d0 += 1;
            if d0 == s0 as usize {
                d0 = 0;
                d1 += 1;
                if d1 < s1 as usize {
                    (t0, t1) = (p01 * xs1[d1], p11 * xs1[d1]);
                }
            }
            self.successors_2d(y0, y1, &mut succ);
            *end = succ.len() as u32;
        }
        succ
    }

    /// The successors of the post (y0, y1) for n = 2, increasing: the candidate ranges and the
    /// squared distance of [`Geometry::successors`], unrolled (the same operations in the same
    /// order). Shared by [`Geometry::rows_2d`] and the implicit abstraction's 2-D path.
    #[inline(always)]
    pub(crate) fn successors_2d<I: Flat>(&self, y0: f64, y1: f64, succ: &mut Vec<I>) {
        let eta = self.eta;
        let (inv_h, eta2) = (self.inv_h, eta * eta);
        let (lo0, lo1) = (self.lo[0], self.lo[1]);
        let (s0, s1) = (self.shape[0] as i64, self.shape[1] as i64);
        let (xs0, xs1) = (&self.coords[0], &self.coords[1]);
        let (a0, b0) = ((y0 - eta) * inv_h - 1e-9, (y0 + eta) * inv_h + 1e-9);
        let (a1, b1) = ((y1 - eta) * inv_h - 1e-9, (y1 + eta) * inv_h + 1e-9);
        // Far outside (or not finite): no candidate. Then each axis's candidate range,
        // leaving as soon as one is empty (a post off the domain, the common case at edges).
        if a0.abs() < MAX_INDEX
            && b0.abs() < MAX_INDEX
            && a1.abs() < MAX_INDEX
            && b1.abs() < MAX_INDEX
        {
            let (from1, to1) = ((ceil(a1) - lo1).max(0), (floor(b1) - lo1).min(s1 - 1));
            let (from0, to0) = ((ceil(a0) - lo0).max(0), (floor(b0) - lo0).min(s0 - 1));
            let mut k1 = from1;
            while k1 <= to1 && from0 <= to0 {
                let e1 = y1 - xs1[k1 as usize];
                let e1s = e1 * e1;
                let base = k1 * s0;
                let mut k0 = from0;
                while k0 <= to0 {
                    let e0 = y0 - xs0[k0 as usize];
                    if e0 * e0 + e1s <= eta2 {
                        succ.push(I::from_u64((k0 + base) as u64));
                    }
                    k0 += 1;
                }
                k1 += 1;
            }
        }
    }

    /// Whether [`Geometry::successors_2d`] of the post (y0, y1) lists the domain point with
    /// indices `lo + k`, given that its distance test passes: the same finiteness checks
    /// and candidate box, computed by the same operations.
    /// (`m0`, `m1`: the point's absolute indices lo + k, as floats.)
    #[inline]
    pub(crate) fn lists_2d_at(&self, y0: f64, y1: f64, m0: f64, m1: f64) -> bool {
        let (eta, inv_h) = (self.eta, self.inv_h);
        let (a0, b0) = ((y0 - eta) * inv_h - 1e-9, (y0 + eta) * inv_h + 1e-9);
        let (a1, b1) = ((y1 - eta) * inv_h - 1e-9, (y1 + eta) * inv_h + 1e-9);
        // The clipping to the domain of successors_2d never removes a point of the domain, and
        // for an integer m (exact in f64 below 2⁵³) and |a| < MAX_INDEX, where `ceil` and
        // `floor` are exact, ⌈a⌉ ≤ m ⇔ a ≤ m and m ≤ ⌊b⌋ ⇔ m ≤ b: no rounding to integers.
        a0.abs() < MAX_INDEX
            && b0.abs() < MAX_INDEX
            && a1.abs() < MAX_INDEX
            && b1.abs() < MAX_INDEX
            && a0 <= m0
            && m0 <= b0
            && a1 <= m1
            && m1 <= b1
    }

    /// Φ x + ψ at the lattice point with indices `lo + digit`, into `post`: the coordinates and
    /// the sums of [`Geometry::rows`], in the same order (affine modes only).
    pub(crate) fn affine_post(&self, digit: &[u64], x: &mut [f64], post: &mut [f64]) {
        let n = self.shape.len();
        for i in 0..n {
            x[i] = (self.lo[i] + digit[i] as i64) as f64 * self.h;
        }
        for i in 0..n {
            let mut acc = self.psi[i];
            for j in 0..n {
                acc += self.phi[i * n + j] * x[j];
            }
            post[i] = acc;
        }
    }

    /// Whether [`Geometry::successors`] of `post` lists the point with indices `lo + k`: the
    /// same candidate bounds and the same distance, so that a predecessor confirmed here is
    /// exactly a forward transition.
    pub(crate) fn emits(&self, post: &[f64], k: &[i64]) -> bool {
        let n = self.shape.len();
        let (eta, h) = (self.eta, self.h);
        let inv_h = self.inv_h;
        let mut d2 = 0.0;
        for i in 0..n {
            let a = (post[i] - eta) * inv_h - 1e-9;
            let b = (post[i] + eta) * inv_h + 1e-9;
            if !(a.abs() < MAX_INDEX && b.abs() < MAX_INDEX) {
                return false;
            }
            let a = (ceil(a) - self.lo[i]).max(0);
            let b = (floor(b) - self.lo[i]).min(self.shape[i] as i64 - 1);
            if k[i] < a || k[i] > b {
                return false;
            }
        }
        for i in 0..n {
            let d = post[i] - (self.lo[i] + k[i]) as f64 * h;
            d2 += d * d;
        }
        d2 <= eta * eta
    }

    /// Appends, in increasing flat order, every lattice point of the domain within η of `post`.
    pub(crate) fn successors<I: Flat>(
        &self,
        post: &[f64],
        from: &mut [i64],
        to: &mut [i64],
        k: &mut [i64],
        out: &mut Vec<I>,
    ) {
        let n = self.shape.len();
        let (eta, h) = (self.eta, self.h);
        let inv_h = self.inv_h;
        // Candidate indices per axis, relative to lo and clipped to the domain. The bounds are
        // widened by 1e-9 of a cell so that rounding can only add a candidate, never lose one;
        // the distance test below decides.
        for i in 0..n {
            // Multiplying by 1/h may round differently from dividing; the 1e-9 widening covers
            // it, since only a superset of candidates is needed here.
            let a = (post[i] - eta) * inv_h - 1e-9;
            let b = (post[i] + eta) * inv_h + 1e-9;
            // Far outside the domain (or not finite): no candidate.
            if !(a.abs() < MAX_INDEX && b.abs() < MAX_INDEX) {
                return;
            }
            let a = (ceil(a) - self.lo[i]).max(0);
            let b = (floor(b) - self.lo[i]).min(self.shape[i] as i64 - 1);
            if a > b {
                return;
            }
            from[i] = a;
            to[i] = b;
        }
        k.copy_from_slice(from);
        let eta2 = eta * eta;
        // Odometer over the candidate box, first axis fastest, so flat indices increase.
        loop {
            let mut d2 = 0.0;
            let mut flat: u64 = 0;
            let mut stride: u64 = 1;
            for i in 0..n {
                let d = post[i] - (self.lo[i] + k[i]) as f64 * h;
                d2 += d * d;
                flat += k[i] as u64 * stride;
                stride *= self.shape[i];
            }
            if d2 <= eta2 {
                out.push(I::from_u64(flat));
            }
            let mut i = 0;
            loop {
                if i == n {
                    return;
                }
                if k[i] < to[i] {
                    k[i] += 1;
                    break;
                }
                k[i] = from[i];
                i += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver;

    fn certified(name: &str) -> Certified {
        let path = format!("{}/specs/{name}", env!("CARGO_MANIFEST_DIR"));
        driver::check(&std::fs::read_to_string(path).unwrap()).unwrap()
    }

    /// Every transition and every non-transition of the coarse boost abstraction, against a
    /// brute-force scan over all pairs of lattice points computed from the definition.
    #[test]
    fn coarse_boost_matches_the_definition_by_brute_force() {
        let c = certified("boost_coarse.sw");
        let a = build(&c);
        assert_eq!(a.points(), 85);
        assert_eq!(a.modes(), 2);
        let h = c.lattice.spacing;
        for q in 0..a.points() as u32 {
            let xq: Vec<f64> = a.indices(q).iter().map(|k| *k as f64 * h).collect();
            for p in 0..a.modes() {
                let post = c.modes[p].post(&xq);
                let expected: Vec<u32> = (0..a.points() as u32)
                    .filter(|&q2| {
                        let y: Vec<f64> = a.indices(q2).iter().map(|k| *k as f64 * h).collect();
                        let d2: f64 = (0..2).map(|i| (post[i] - y[i]).powi(2)).sum();
                        d2.sqrt() <= c.eta
                    })
                    .collect();
                assert_eq!(a.post(q, p), expected.as_slice(), "q={q} p={p}");
            }
        }
        assert!(a.transitions() > 0);
    }

    #[test]
    fn unrolled_2d_path_equals_the_general_one() {
        for name in ["boost_coarse.sw", "dwell.sw"] {
            let c = certified(name);
            let shape = c.lattice.shape();
            for m in &c.modes {
                let (_, _, f) = m.affine().unwrap();
                let phi: Vec<f64> = (0..4).map(|e| f.phi[(e / 2, e % 2)]).collect();
                let psi: Vec<f64> = f.psi.iter().copied().collect();
                let g = Geometry::new(
                    &phi,
                    &psi,
                    None,
                    c.eta,
                    c.lattice.spacing,
                    &c.lattice.lo,
                    &shape,
                );
                let points = shape.iter().product::<u64>() as usize;
                // The general path, forced by calling it directly.
                let mut general = (Vec::new(), Vec::<u32>::new());
                let n = 2;
                let (mut x, mut post) = (vec![0.0; n], vec![0.0; n]);
                let (mut from, mut to, mut k) = (vec![0; n], vec![0; n], vec![0; n]);
                for q in 0..points {
                    x[0] = (c.lattice.lo[0] + (q as u64 % shape[0]) as i64) as f64 * g.h;
                    x[1] = (c.lattice.lo[1] + (q as u64 / shape[0]) as i64) as f64 * g.h;
                    for i in 0..n {
                        let mut acc = psi[i];
                        for j in 0..n {
                            acc += phi[i * n + j] * x[j];
                        }
                        post[i] = acc;
                    }
                    let before = general.1.len();
                    g.successors(&post, &mut from, &mut to, &mut k, &mut general.1);
                    general.0.push((general.1.len() - before) as u32);
                }
                // Ends are cumulative counts within the range.
                let cumulative = |counts: &[u32]| -> Vec<u32> {
                    let mut acc = 0;
                    counts
                        .iter()
                        .map(|&c| {
                            acc += c;
                            acc
                        })
                        .collect()
                };
                let mut ends = vec![0u32; points];
                assert_eq!(g.rows_2d::<u32>(0..points, &mut ends), general.1, "{name}");
                assert_eq!(ends, cumulative(&general.0), "{name}");
                let mut ends = vec![0u32; points - 7];
                let skip: usize = general.0[..7].iter().map(|c| *c as usize).sum();
                assert_eq!(
                    g.rows_2d::<u32>(7..points, &mut ends),
                    general.1[skip..].to_vec()
                );
                assert_eq!(ends, cumulative(&general.0[7..]), "{name}");
            }
        }
    }

    #[test]
    fn identical_for_any_thread_count() {
        let c = certified("boost.sw");
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| build(&c));
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| build(&c));
        assert_eq!(one, two);
        assert_eq!(one.points(), 642_001);
    }
}

#[cfg(test)]
mod rounding_tests {
    /// Against the library's floor and ceil near integers, halves and the ends of the range.
    #[test]
    fn floor_and_ceil_match_the_library() {
        let mut xs = vec![0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 1e-300, -1e-300];
        for k in [0i64, 1, 2, 3, 7, 1000, 123_456_789, 1 << 40, (1 << 50) - 1] {
            for sign in [1.0, -1.0] {
                let x = sign * k as f64;
                xs.extend([x, x + 0.5, x - 0.5, x + 0.25, x - 0.75]);
                xs.extend([
                    x.next_up(),
                    x.next_down(),
                    (x + 0.5).next_up(),
                    (x - 0.5).next_down(),
                ]);
            }
        }
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..100_000 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let scale = [1.0, 1e3, 1e6, 1e12, 1e15][(seed % 5) as usize];
            xs.push(((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * scale);
        }
        for x in xs {
            if x.abs() < super::MAX_INDEX {
                assert_eq!(super::floor(x), x.floor() as i64, "floor {x:e}");
                assert_eq!(super::ceil(x), x.ceil() as i64, "ceil {x:e}");
            }
        }
    }
}

#[cfg(test)]
mod transpose_tests {
    use super::{Csr, Posts};

    #[test]
    fn transpose_inverts_rows() {
        let c = Csr {
            offsets: vec![0, 2, 2, 5],
            targets: vec![0, 3, 1, 2, 3],
        };
        let t = c.transpose(4);
        assert_eq!(t.row(0), &[0]);
        assert_eq!(t.row(1), &[2]);
        assert_eq!(t.row(2), &[2]);
        assert_eq!(t.row(3), &[0, 2]);
        assert_eq!(t.transpose(3), c);
        let posts = Posts::from_rows(&[vec![0, 3], vec![], vec![1, 2, 3]]);
        assert_eq!(posts.transpose(4), t);
        let kept = posts.transpose_kept(4, &[false, true, true]);
        assert_eq!(kept.row(0), &[] as &[u32]);
        assert_eq!(kept.row(3), &[2]);
        assert_eq!(kept.targets.len(), 3);
    }

    /// Rows across block boundaries, positions, transitions.
    #[test]
    fn posts_rows_span_blocks() {
        let rows: Vec<Vec<u32>> = (0..3 * super::CHUNK + 5)
            .map(|r| (0..(r % 3) as u32).map(|k| r as u32 + k).collect())
            .collect();
        let posts = Posts::from_rows(&rows);
        assert_eq!(posts.rows(), rows.len());
        let mut position = 0u64;
        for (r, row) in rows.iter().enumerate() {
            assert_eq!(posts.row(r), row.as_slice(), "row {r}");
            assert_eq!(posts.position(r), position, "row {r}");
            position += row.len() as u64;
        }
        assert_eq!(posts.transitions() as u64, position);
    }
}
