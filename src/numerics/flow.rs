//! The flow of an affine mode over one sampling period, x(τ) = Φ x(0) + ψ, and a rigorous bound
//! on the floating-point error of the posts computed with it (the paper, end of Sec. 4:
//! "replace η by η + e").
//!
//! Φ̃ and ψ̃, the matrices every stage uses, come from nalgebra's matrix exponential (Padé) of
//! the augmented matrix [[A, b], [0, 0]]·τ. The exact Φ and ψ are *enclosed* by a Taylor
//! polynomial with a remainder bound, scaled and squared in interval arithmetic
//! ([`enclose_augmented_exp`]); the distance between Φ̃, ψ̃ and the enclosure, plus the rounding
//! of evaluating Φ̃q + ψ̃, bounds the error of every post ([`flow_error`]). Used by `certify`
//! (to fold e into η) and by every later stage that computes posts.

use crate::numerics::interval::{IMatrix, Interval, UNIT_ROUNDOFF, next_up};
use nalgebra::{DMatrix, DVector};

/// x ↦ Φ x + ψ: one sampling period of an affine mode.
#[derive(Clone, Debug, PartialEq)]
pub struct AffineFlow {
    pub phi: DMatrix<f64>,
    pub psi: DVector<f64>,
}

impl AffineFlow {
    /// Φ x + ψ.
    pub fn apply(&self, x: &[f64]) -> DVector<f64> {
        let n = x.len();
        let mut out = self.psi.clone();
        for i in 0..n {
            for j in 0..n {
                out[i] += self.phi[(i, j)] * x[j];
            }
        }
        out
    }
}

fn augmented(a: &DMatrix<f64>, b: &DVector<f64>, tau: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 1, n + 1);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = a[(i, j)] * tau;
        }
        m[(i, n)] = b[i] * tau;
    }
    m
}

fn split(e: &DMatrix<f64>, n: usize) -> AffineFlow {
    AffineFlow {
        phi: e.view((0, 0), (n, n)).into_owned(),
        psi: e.view((0, n), (n, 1)).column(0).into_owned(),
    }
}

/// The flow over time `tau`, by nalgebra's matrix exponential.
pub fn affine_flow(a: &DMatrix<f64>, b: &DVector<f64>, tau: f64) -> AffineFlow {
    split(&augmented(a, b, tau).exp(), a.nrows())
}

/// e^{A s} and Γ_s = ∫₀^s e^{Aσ} dσ, from nalgebra's exponential of [[A, I], [0, 0]]·s: over
/// a time s with a constant input u, x(s) = e^{A s}x(0) + Γ_s u (the closed loop's disturbed
/// plant, with u = b + w; a float computation, not a proof).
pub fn input_flow(a: &DMatrix<f64>, s: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = a[(i, j)] * s;
        }
        m[(i, n + i)] = s;
    }
    let e = m.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, n)).into_owned(),
    )
}

/// The augmented matrix [[A, b], [0, 0]]·τ with entries enclosed (A·τ is not a float).
fn augmented_enclosure(a: &DMatrix<f64>, b: &DVector<f64>, tau: f64) -> IMatrix {
    let n = a.nrows();
    let t = Interval::point(tau);
    IMatrix::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
        (true, true) => Interval::point(a[(i, j)]) * t,
        (true, false) => Interval::point(b[i]) * t,
        _ => Interval::ZERO,
    })
}

/// The scaled matrix's norm bound: ‖Y‖_∞ ≤ 2. The Taylor polynomial then needs ~33 terms (in
/// Horner form their rounding hardly adds up), and each squaring saved halves the wrapping
/// (the enclosure of a rotation by 2 rad is 1e-15 wide, against 1e-14 with ‖Y‖ ≤ 1/2).
const SCALED_NORM: f64 = 2.0;
/// The remainder allowed, relative to ‖exp(Y)‖ ≥ 1/e: far below an ulp.
const REMAINDER: f64 = 1e-24;
/// An enclosure of exp(X), X = [[A, b], [0, 0]]·τ, for the exact f64 entries of A, b and τ, so
/// of [[Φ, ψ], [0, 1]] with the *exact* flow Φ = e^{Aτ}, ψ = ∫₀^τ e^{As} b ds.
///
/// Scaling and squaring in interval arithmetic: Y = X/2^s with ‖Y‖_∞ ≤ 2 (the bound rounded
/// up, 2^s exact), T = Σ_{k ≤ K} Y^k/k! (in Horner form) plus, in every entry, [−r, r] with
/// r = ν^{K+1}/(K+1)! · 1/(1 − ν/(K+2)) ≥ ‖Σ_{k > K} Y^k/k!‖_∞ (ν ≥ ‖Y‖_∞; the tail is dominated
/// by a geometric series), K the smallest with r ≤ 10⁻²⁴, the last row set to its exact value [0, …, 0, 1] (Y's last row is
/// zero), then T squared s times. Every real matrix in the interval X is covered, so the
/// result contains exp(X). Entries are unbounded if the scaling would need more than 1000
/// squarings (‖X‖ beyond 2¹⁰⁰⁰).
pub fn enclose_augmented_exp(a: &DMatrix<f64>, b: &DVector<f64>, tau: f64) -> IMatrix {
    let x = augmented_enclosure(a, b, tau);
    let dim = x.rows();
    let norm = x.norm_inf();
    let mut s = 0i32;
    let mut nu = norm;
    while nu.is_nan() || nu > SCALED_NORM {
        if s >= 1000 || nu.is_nan() {
            return IMatrix::from_fn(dim, dim, |_, _| Interval::ENTIRE);
        }
        s += 1;
        nu = norm * 2f64.powi(-s); // exact: a power of two (norm ≥ 2^-1 here, no underflow)
    }
    let y = x.scale(Interval::point(2f64.powi(-s)));
    let nu = Interval::point(y.norm_inf());
    // The remainder after the terms up to K, r_K = ν^{K+1}/(K+1)! · 1/(1 − ν/(K+2)): the
    // smallest K with r_K ≤ REMAINDER (at most 60).
    let remainder = |k: u32| {
        let factorial = (1..=k + 1).fold(Interval::ONE, |acc, j| acc * j as f64);
        let geometric = Interval::ONE / (Interval::ONE - nu / (k + 2) as f64);
        (nu.powi(k + 1) / factorial * geometric).hi()
    };
    let mut terms = 1;
    while terms < 60 && remainder(terms) > REMAINDER {
        terms += 1;
    }
    let r = remainder(terms);
    // Horner: I + Y(I + Y/2(I + … (I + Y/K))), so the rounding of the small inner terms is
    // scaled down by the outer products instead of adding an ulp of 1 per term.
    let identity = IMatrix::identity(dim);
    let mut sum = identity.clone();
    for k in (1..=terms).rev() {
        sum = identity.add(&y.mul(&sum).map(|v| v / k as f64));
    }
    let mut t = sum.map(|v| v + Interval::symmetric(r));
    for j in 0..dim {
        let exact = if j == dim - 1 {
            Interval::ONE
        } else {
            Interval::ZERO
        };
        t.set(dim - 1, j, exact);
    }
    for _ in 0..s {
        t = t.mul(&t);
    }
    t
}

/// A bound on |computed post − exact post| for every lattice point q with |q_j| ≤ `reach[j]`,
/// where the computed post is what the abstraction evaluates: Φ̃ q̃ + ψ̃ in floating point with
/// Φ̃, ψ̃ = `p` (nalgebra's exponential) and q̃_j = fl(k_j·h) the rounded coordinates, summed as
/// [`AffineFlow::apply`] sums (ψ̃_i, then + Φ̃_ij·q̃_j in j order); the exact post is Φq + ψ
/// with the exact flow. Per coordinate i (docs/theory.md, "The flow error e"):
///
/// - the flow: Σ_j |Φ̃_ij − Φ_ij|·reach_j + |ψ̃_i − ψ_i|, each difference bounded by the farthest
///   end of [`enclose_augmented_exp`];
/// - the evaluation: γ_{n+1}·(|ψ̃_i| + Σ_j |Φ̃_ij|·|q̃_j|), γ_k = k·u/(1 − k·u) (the standard
///   bound for a sum of n + 1 terms, n of them products), with |q̃_j| ≤ (1 + 2u)·reach_j;
/// - the coordinates: Σ_j |Φ̃_ij|·|q̃_j − q_j| ≤ Σ_j |Φ̃_ij|·u·reach_j;
/// - gradual underflow: at most 2⁻¹⁰⁷⁵ absolute per rounded product, (n + 1 + Σ_j |Φ̃_ij|)·2⁻¹⁰⁷⁴.
///
/// The result is the Euclidean norm of these per-coordinate bounds, rounded up; it is
/// +∞ if the enclosure is unbounded.
pub fn flow_error(
    p: &AffineFlow,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    tau: f64,
    reach: &[f64],
) -> f64 {
    let n = a.nrows();
    let e = enclose_augmented_exp(a, b, tau);
    let u = Interval::point(UNIT_ROUNDOFF);
    let nu = Interval::point((n + 1) as f64) * u;
    let gamma = nu / (Interval::ONE - nu);
    // 2⁻¹⁰⁷⁴, the smallest subnormal, from its bits: `2f64.powi(-1074)` is 0 in an
    // unoptimised build (compiler-rt's powi forms 2¹⁰⁷⁴, which overflows, and takes 1/∞),
    // 2⁻¹⁰⁷⁴ where LLVM folds it — the flow error then differed in its last bit by build.
    let tiny = Interval::point(f64::from_bits(1));
    let mut sum_sq = Interval::ZERO;
    for i in 0..n {
        let psi = Interval::point(p.psi[i]);
        let mut flow = (psi - e.get(i, n)).abs();
        let mut magnitude = psi.abs();
        let mut coords = Interval::ZERO;
        let mut phi_sum = Interval::ZERO;
        for j in 0..n {
            let r = Interval::point(reach[j]);
            let phi = Interval::point(p.phi[(i, j)]);
            flow = flow + (phi - e.get(i, j)).abs() * r;
            magnitude = magnitude + phi.abs() * r * Interval::point(next_up(1.0));
            coords = coords + phi.abs() * u * r;
            phi_sum = phi_sum + phi.abs();
        }
        let underflow = (Interval::point((n + 1) as f64) + phi_sum) * tiny;
        let bound = Interval::point((flow + gamma * magnitude + coords + underflow).hi());
        sum_sq = sum_sq + bound.square();
    }
    sum_sq.sqrt().map_or(f64::INFINITY, Interval::hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalar_flow_is_exact() {
        // ẋ = -2x + 4: x(τ) = e^{-2τ} x0 + 2(1 - e^{-2τ}).
        let a = DMatrix::from_element(1, 1, -2.0);
        let b = DVector::from_element(1, 4.0);
        let f = affine_flow(&a, &b, 0.5);
        assert!((f.phi[(0, 0)] - (-1f64).exp()).abs() < 1e-15);
        assert!((f.psi[0] - 2.0 * (1.0 - (-1f64).exp())).abs() < 1e-15);
    }

    #[test]
    fn the_enclosure_contains_the_exact_rotation() {
        // ẋ = [[0, 1], [-1, 0]] x + [1, 0]: Φ is a rotation by τ, ψ = [sin τ, cos τ − 1].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DVector::from_row_slice(&[1.0, 0.0]);
        let p = affine_flow(&a, &b, 2.0);
        let e = enclose_augmented_exp(&a, &b, 2.0);
        let (c, s) = (2f64.cos(), 2f64.sin());
        for (i, j, v) in [
            (0, 0, c),
            (0, 1, s),
            (1, 0, -s),
            (1, 1, c),
            (0, 2, s),
            (1, 2, c - 1.0),
        ] {
            let x = e.get(i, j);
            // libm's cos and sin are within an ulp or two; the enclosure is that tight.
            assert!(
                x.lo() - 4e-16 <= v && v <= x.hi() + 4e-16,
                "({i},{j}) {x:?} vs {v}"
            );
            assert!(x.width() < 2e-15, "({i},{j}) {x:?}");
        }
        assert!((p.phi[(0, 0)] - c).abs() < 1e-14);
        let err = flow_error(&p, &a, &b, 2.0, &[10.0, 10.0]);
        assert!(err > 0.0 && err < 1e-12, "{err}");
    }

    #[test]
    fn a_wrong_flow_is_caught() {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]);
        let b = DVector::from_row_slice(&[1.0, 1.0]);
        let mut p = affine_flow(&a, &b, 0.5);
        let good = flow_error(&p, &a, &b, 0.5, &[1.0, 1.0]);
        p.phi[(0, 0)] += 1e-9;
        let bad = flow_error(&p, &a, &b, 0.5, &[1.0, 1.0]);
        assert!(good < 1e-14 && bad >= 1e-9, "{good} {bad}");
    }
}
