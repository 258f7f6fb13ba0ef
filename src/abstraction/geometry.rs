//! What one mode's successor computation needs and does: the post of a lattice point (Φq + ψ
//! from tabulated partial sums, or the Taylor integrator), the candidate box around it, and the
//! integer rounding without libm.

use super::tables::Flat;
use crate::lattice::MAX_INDEX;

/// x rounded to the nearest integer (ties to even), for |x| < 2⁵¹: adding 1.5·2⁵² leaves no
/// fraction bits, and the integer then sits in the low bits of the sum's representation. Plain
/// float and integer operations: no libm call (the baseline x86-64 target has no rounding
/// instruction) and none of the range checks of a saturating `as` cast, for every candidate box
/// of every post.
#[inline]
pub(super) fn round_to_int(x: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 · 2⁵²
    (x + MAGIC).to_bits() as i64 - MAGIC.to_bits() as i64
}

/// ⌊x⌋ for |x| < 2⁵⁰ (callers check against `MAX_INDEX`).
#[inline]
pub(super) fn floor(x: f64) -> i64 {
    let r = round_to_int(x);
    r - ((r as f64 > x) as i64)
}

/// ⌈x⌉ for |x| < 2⁵⁰.
#[inline]
pub(super) fn ceil(x: f64) -> i64 {
    let r = round_to_int(x);
    r + (((r as f64) < x) as i64)
}

/// [`Geometry::successors_in`] tabulates the squared distances of up to this many candidate
/// indices per axis (the lattice [ℝⁿ]_η has about √n + 1 per axis for a ball of radius η).
const SQUARES: usize = 4;

/// What one mode's successor computation needs (owned: the implicit abstraction keeps one per
/// mode for the whole synthesis).
pub(crate) struct Geometry<'a> {
    pub(super) phi: Vec<f64>,
    pub(super) psi: Vec<f64>,
    /// A nonlinear mode's integrator (then `phi`, `psi` are empty).
    pub(super) taylor: Option<&'a crate::numerics::taylor::TaylorFlow>,
    pub(super) eta: f64,
    pub(super) h: f64,
    /// 1 / h, computed once (the same value every candidate box was computed with before).
    pub(super) inv_h: f64,
    pub(super) lo: Vec<i64>,
    pub(super) shape: Vec<u64>,
    /// `coords[i][k]` = (lo_i + k)·h, the coordinate of index k on axis i.
    pub(super) coords: Vec<Vec<f64>>,
    /// `first[i][k]` = ψ_i + Φ_i0·coords[0][k]: the first partial sum of post coordinate i,
    /// which depends on the first axis only. Tabulating products and partial sums changes no
    /// floating-point operation, only how often it is done.
    pub(super) first: Vec<Vec<f64>>,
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
    pub(super) fn rows<I: Flat>(&self, range: std::ops::Range<usize>, ends: &mut [u32]) -> Vec<I> {
        let n = self.shape.len();
        match (n, self.taylor.is_none()) {
            (2, true) => return self.rows_2d(range, ends),
            (3, true) => return self.rows_in::<3, I>(range, ends),
            (4, true) => return self.rows_in::<4, I>(range, ends),
            _ => {}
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
            let d0 = digit[0] as usize;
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
                // Φ q + ψ, summed in the same order as `AffineFlow::apply`, from the first
                // partial sum ψ_i + Φ_i0·x_0 (tabulated: the same operation).
                for i in 0..n {
                    let mut acc = self.first[i][d0];
                    for j in 1..n {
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

    /// [`Geometry::rows`] of an affine mode for N axes known at compile time: the same post
    /// by the same operations in the same order (the first partial sum, then + Φ_ij·x_j for
    /// j = 1.. in turn), the products Φ_ij·x_j (j ≥ 1) formed once per line of axis 0.
    fn rows_in<const N: usize, I: Flat>(
        &self,
        range: std::ops::Range<usize>,
        ends: &mut [u32],
    ) -> Vec<I> {
        let mut succ = Vec::with_capacity(range.len() * 2);
        let mut digit = [0usize; N];
        let mut rest = range.start;
        for i in 0..N {
            digit[i] = rest % self.shape[i] as usize;
            rest /= self.shape[i] as usize;
        }
        let products = |digit: &[usize; N]| {
            let mut p = [[0.0f64; N]; N];
            for i in 0..N {
                for j in 1..N {
                    p[i][j] = self.phi[i * N + j] * self.coords[j][digit[j]];
                }
            }
            p
        };
        let mut line = products(&digit);
        let s0 = self.shape[0] as usize;
        for end in ends.iter_mut().take(range.len()) {
            let mut post = [0.0f64; N];
            for i in 0..N {
                let mut acc = self.first[i][digit[0]];
                for j in 1..N {
                    acc += line[i][j];
                }
                post[i] = acc;
            }
            digit[0] += 1;
            if digit[0] == s0 {
                digit[0] = 0;
                for i in 1..N {
                    if digit[i] + 1 < self.shape[i] as usize {
                        digit[i] += 1;
                        break;
                    }
                    digit[i] = 0;
                }
                line = products(&digit);
            }
            self.successors_in::<N, I>(&post, &mut succ);
            *end = succ.len() as u32;
        }
        succ
    }

    /// [`Geometry::rows`] for n = 2, unrolled. It performs the same floating-point operations in
    /// the same order as the general path (same post, same squared distance), so the two give
    /// identical tables (a test checks it).
    pub(super) fn rows_2d<I: Flat>(
        &self,
        range: std::ops::Range<usize>,
        ends: &mut [u32],
    ) -> Vec<I> {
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
        match self.shape.len() {
            2 => self.successors_in::<2, I>(post, out),
            3 => self.successors_in::<3, I>(post, out),
            4 => self.successors_in::<4, I>(post, out),
            _ => self.successors_any(post, from, to, k, out),
        }
    }

    /// [`Geometry::successors`] for any number of axes (the definition the unrolled paths
    /// follow operation for operation; tests compare them).
    pub(crate) fn successors_any<I: Flat>(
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
        let eta2 = eta * eta;
        k.copy_from_slice(from);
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

    /// [`Geometry::successors`] for N axes known at compile time (2 to 4: the loops unrolled,
    /// the indices on the stack). The same candidate box by the same operations; then each
    /// axis's squared distances (post_i − x_i)² once per candidate index (when no axis has
    /// more than `SQUARES`), not once per candidate point: the same operations on the same
    /// numbers, summed in the same order (axis 0 first), so the same list.
    #[inline(never)]
    fn successors_in<const N: usize, I: Flat>(&self, post: &[f64], out: &mut Vec<I>) {
        let (eta, inv_h) = (self.eta, self.inv_h);
        let (mut from, mut to) = ([0usize; N], [0usize; N]);
        for i in 0..N {
            let a = (post[i] - eta) * inv_h - 1e-9;
            let b = (post[i] + eta) * inv_h + 1e-9;
            if !(a.abs() < MAX_INDEX && b.abs() < MAX_INDEX) {
                return;
            }
            let a = (ceil(a) - self.lo[i]).max(0);
            let b = (floor(b) - self.lo[i]).min(self.shape[i] as i64 - 1);
            if a > b {
                return;
            }
            (from[i], to[i]) = (a as usize, b as usize);
        }
        let eta2 = eta * eta;
        let mut stride = [1u64; N];
        for i in 1..N {
            stride[i] = stride[i - 1] * self.shape[i - 1];
        }
        let tabulated = (0..N).all(|i| to[i] - from[i] < SQUARES);
        let mut sq = [[0.0f64; SQUARES]; N];
        if tabulated {
            for i in 0..N {
                for c in 0..=to[i] - from[i] {
                    let d = post[i] - self.coords[i][from[i] + c];
                    sq[i][c] = d * d;
                }
            }
        }
        // Odometer over axes 1.., each step a run along axis 0 (flat indices increase).
        let mut k = from;
        loop {
            let mut base = 0u64;
            for i in 1..N {
                base += k[i] as u64 * stride[i];
            }
            for k0 in from[0]..=to[0] {
                let d2 = if tabulated {
                    let mut d2 = sq[0][k0 - from[0]];
                    for i in 1..N {
                        d2 += sq[i][k[i] - from[i]];
                    }
                    d2
                } else {
                    let d = post[0] - self.coords[0][k0];
                    let mut d2 = d * d;
                    for i in 1..N {
                        let d = post[i] - self.coords[i][k[i]];
                        d2 += d * d;
                    }
                    d2
                };
                if d2 <= eta2 {
                    out.push(I::from_u64(base + k0 as u64));
                }
            }
            let mut i = 1;
            loop {
                if i == N {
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
    use super::Geometry;

    /// A small deterministic generator (xorshift), for reproducible cases.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Random affine geometries in 1 to 5 dimensions, with η from a third of a cell to 2.5
    /// cells (more than `SQUARES` candidates per axis: the untabulated path), and posts inside,
    /// on the lattice, halfway between points and off the domain: the unrolled paths list
    /// exactly what the general one does, and `rows` what the general post and list give.
    #[test]
    fn unrolled_successors_and_rows_equal_the_general_path() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut compared = 0usize;
        for case in 0..60 {
            let n = 1 + case % 5;
            let shape: Vec<u64> = (0..n).map(|_| 3 + (rng.next() * 6.0) as u64).collect();
            let lo: Vec<i64> = (0..n).map(|_| (rng.next() * 20.0) as i64 - 10).collect();
            let h = 0.05 + rng.next() * 0.2;
            let eta = h * [0.3, (n as f64).sqrt() / 2.0, 1.0, 2.5][case % 4];
            let phi: Vec<f64> = (0..n * n)
                .map(|e| if e % (n + 1) == 0 { 0.5 } else { 0.0 } + 0.4 * (rng.next() - 0.5))
                .collect();
            let psi: Vec<f64> = (0..n).map(|_| 0.3 * (rng.next() - 0.5)).collect();
            let g = Geometry::new(&phi, &psi, None, eta, h, &lo, &shape);
            let (mut from, mut to, mut k) = (vec![0; n], vec![0; n], vec![0; n]);
            for _ in 0..300 {
                let post: Vec<f64> = (0..n)
                    .map(|i| {
                        let cell = lo[i] as f64 - 2.0 + rng.next() * (shape[i] as f64 + 4.0);
                        // On a point, halfway, or anywhere.
                        match (rng.next() * 3.0) as u32 {
                            0 => cell.round() * h,
                            1 => (cell.floor() + 0.5) * h,
                            _ => cell * h,
                        }
                    })
                    .collect();
                let (mut a, mut b) = (Vec::<u32>::new(), Vec::<u32>::new());
                g.successors(&post, &mut from, &mut to, &mut k, &mut a);
                g.successors_any(&post, &mut from, &mut to, &mut k, &mut b);
                assert_eq!(a, b, "n = {n}, η = {eta}, h = {h}, post {post:?}");
                compared += a.len();
            }
            // rows against the general post (ψ + Σ Φ_ij x_j in order) and list, point by point.
            let points = shape.iter().product::<u64>() as usize;
            let (mut want, mut want_ends) = (Vec::<u32>::new(), Vec::new());
            for q in 0..points {
                let (mut rest, mut x) = (q as u64, vec![0.0; n]);
                for i in 0..n {
                    x[i] = (lo[i] + (rest % shape[i]) as i64) as f64 * h;
                    rest /= shape[i];
                }
                let post: Vec<f64> = (0..n)
                    .map(|i| (0..n).fold(psi[i], |acc, j| acc + phi[i * n + j] * x[j]))
                    .collect();
                g.successors_any(&post, &mut from, &mut to, &mut k, &mut want);
                want_ends.push(want.len() as u32);
            }
            for start in [0, 1, points / 3] {
                let mut ends = vec![0u32; points - start];
                let got = g.rows::<u32>(start..points, &mut ends);
                let skip = if start == 0 { 0 } else { want_ends[start - 1] };
                assert_eq!(got, want[skip as usize..], "n = {n}, rows from {start}");
                let shifted: Vec<u32> = want_ends[start..].iter().map(|e| e - skip).collect();
                assert_eq!(ends, shifted, "n = {n}, ends from {start}");
            }
        }
        assert!(compared > 10_000, "only {compared} successors compared");
    }
}
