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

pub mod cache;
pub mod cover;
mod geometry;
pub mod graph;
pub mod implicit;
mod tables;

pub(crate) use geometry::Geometry;
use geometry::*;
use tables::*;
pub use tables::{Csr, Flat, Posts};

use crate::certify::Certified;
use crate::lattice::MAX_INDEX;
use rayon::prelude::*;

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

/// Per mode what its successors are computed from (everything [`build`] reads of `c`, which is
/// also what [`cache::key`] spells): the geometry over Φ row-major and ψ as flat arrays (empty
/// for a nonlinear mode, whose posts come from the Taylor integrator).
fn geometries(c: &Certified) -> Vec<Geometry<'_>> {
    let shape = c.lattice.shape();
    let n = shape.len();
    // Flat arrays: the hot loop allocates nothing.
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
    flows
        .iter()
        .zip(&c.modes)
        .map(|((phi, psi), m)| {
            let taylor = m.nonlinear().map(|nl| &nl.flow);
            Geometry::new(
                phi,
                psi,
                taylor,
                c.eta,
                c.lattice.spacing,
                &c.lattice.lo,
                &shape,
            )
        })
        .collect()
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
    let geometries = geometries(c);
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
                    g.successors_any(&post, &mut from, &mut to, &mut k, &mut general.1);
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
