//! The exact flow of an affine mode over one sampling period, x(τ) = Φ x(0) + ψ, and an
//! evaluation of its floating-point error e (the paper, end of Sec. 4: "replace η by η + e").
//!
//! Φ and ψ come from the matrix exponential of the augmented matrix [[A, b], [0, 0]]·τ
//! (nalgebra's Padé approximant). The error is evaluated by a second, independent computation
//! (Taylor series with scaling and squaring): the two agree to near machine precision, and their
//! disagreement, amplified, bounds the error of the first. Used by `certify` (to fold e into
//! η) and by every later stage that computes posts.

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

/// The same flow by a different method: Taylor series of exp(X / 2^s), then s squarings.
pub fn affine_flow_taylor(a: &DMatrix<f64>, b: &DVector<f64>, tau: f64) -> AffineFlow {
    let x = augmented(a, b, tau);
    let norm = x.abs().row_sum().max();
    let s = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let y = &x / 2f64.powi(s);
    let dim = x.nrows();
    let mut sum = DMatrix::identity(dim, dim);
    let mut term = DMatrix::identity(dim, dim);
    for k in 1..=30 {
        term = &term * &y / k as f64;
        sum += &term;
        if term.abs().max() < 1e-18 * sum.abs().max() {
            break;
        }
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    split(&sum, a.nrows())
}

/// An evaluation of the error |computed post − exact post| of `p` (the flow of `a`, `b` over
/// `tau` by [`affine_flow`]) for every x with ‖x‖ ≤ `radius`: four times the disagreement with
/// the second method, plus the rounding of evaluating Φ x + ψ. It is tiny (~1e-14 for the
/// examples) but it is added to η, never assumed zero.
pub fn flow_error(
    p: &AffineFlow,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    tau: f64,
    radius: f64,
) -> f64 {
    let q = affine_flow_taylor(a, b, tau);
    let n = a.nrows() as f64;
    let u = f64::EPSILON;
    let disagreement = (&p.phi - &q.phi).norm() * radius + (&p.psi - &q.psi).norm();
    let rounding = 2.0 * (n + 1.0) * u * (p.phi.norm() * radius + p.psi.norm());
    4.0 * disagreement + rounding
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
    fn two_methods_agree_on_a_rotation() {
        // ẋ = [[0, 1], [-1, 0]] x: Φ is a rotation by τ.
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = DVector::from_row_slice(&[1.0, 0.0]);
        let (p, q) = (affine_flow(&a, &b, 2.0), affine_flow_taylor(&a, &b, 2.0));
        assert!((p.phi[(0, 0)] - 2f64.cos()).abs() < 1e-14);
        assert!((p.phi[(0, 1)] - 2f64.sin()).abs() < 1e-14);
        assert!((&p.phi - &q.phi).norm() < 1e-13);
        // ψ = ∫0^τ e^{A s} b ds = [sin τ, cos τ - 1].
        assert!((p.psi[0] - 2f64.sin()).abs() < 1e-14);
        assert!((p.psi[1] - (2f64.cos() - 1.0)).abs() < 1e-14);
        assert!(flow_error(&p, &a, &b, 2.0, 10.0) < 1e-11);
    }
}
