//! Numbers of a quadratic certificate V(x,y) = √((x−y)ᵀM(x−y)), computed with eigenvalues and
//! rounded *towards the safe side*: every lower bound (λmin, κ_p) is decreased and every upper
//! bound (λmax, μ) increased by an allowance for floating-point error, so a condition that
//! passes here holds for the exact numbers too (docs/theory.md, "Tolerances").

use nalgebra::{DMatrix, SymmetricEigen};

const U: f64 = f64::EPSILON;

/// Eigenvalue bounds of a symmetric matrix: λmin rounded down, λmax rounded up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum {
    pub min: f64,
    pub max: f64,
}

/// The allowance for the error of a symmetric eigenvalue computation: backward stable
/// algorithms are exact for a matrix within c·n·u·‖S‖ of S.
fn allowance(s: &DMatrix<f64>) -> f64 {
    16.0 * s.nrows() as f64 * U * s.norm()
}

/// Eigenvalue bounds of the symmetric matrix `s`.
pub fn spectrum(s: &DMatrix<f64>) -> Spectrum {
    let sym = (s + s.transpose()) / 2.0;
    let eig = SymmetricEigen::new(sym.clone()).eigenvalues;
    let d = allowance(&sym);
    Spectrum {
        min: eig.min() - d,
        max: eig.max() + d,
    }
}

/// Eigenvalue bounds of the pencil (G, M), i.e. of M^{-1/2} G M^{-1/2}, for M positive definite.
/// Computed as L⁻¹ G L⁻ᵀ with M = L Lᵀ; the allowance grows with the condition of L, through
/// which the error of L⁻¹ propagates. `None` if M is not numerically positive definite.
pub fn pencil_spectrum(g: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<Spectrum> {
    let chol = m.clone().cholesky()?;
    let l = chol.l();
    let linv = l.clone().try_inverse()?;
    let s = &linv * g * linv.transpose();
    let s = (&s + s.transpose()) / 2.0;
    let eig = SymmetricEigen::new(s.clone()).eigenvalues;
    let n = m.nrows() as f64;
    let cond_l = l.norm() * linv.norm();
    let d = allowance(&s) + 32.0 * n * U * (1.0 + cond_l) * linv.norm_squared() * g.norm();
    Some(Spectrum {
        min: eig.min() - d,
        max: eig.max() + d,
    })
}

/// κ_p: the largest κ with AᵀM + MA ⪯ −2κM (eq. 2.2 for V = √((x−y)ᵀM(x−y))), rounded down.
///
/// d/dt V² = eᵀ(AᵀM + MA)e along e = x − y, and V̇ ≤ −κV ⇔ eᵀ(AᵀM + MA)e ≤ −2κ eᵀMe, so κ_p is
/// −λmax(AᵀM + MA, M)/2.
pub fn decay_rate(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<f64> {
    let g = a.transpose() * m + m * a;
    pencil_spectrum(&g, m).map(|s| -s.max / 2.0)
}

/// μ_{p,p'} = √λmax(M_{p'}⁻¹ M_p): the smallest μ with V_p ≤ μ V_{p'} (eq. 2.4), rounded up.
pub fn reset_factor(mp: &DMatrix<f64>, mq: &DMatrix<f64>) -> Option<f64> {
    pencil_spectrum(mp, mq).map(|s| s.max.max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// κ_p by brute force for n = 2: the minimum over directions of −eᵀGe / (2 eᵀMe).
    fn decay_rate_by_sampling(a: &DMatrix<f64>, m: &DMatrix<f64>) -> f64 {
        let g = a.transpose() * m + m * a;
        (0..200_000)
            .map(|k| {
                let t = std::f64::consts::PI * k as f64 / 200_000.0;
                let e = nalgebra::DVector::from_row_slice(&[t.cos(), t.sin()]);
                -(e.transpose() * &g * &e)[0] / (2.0 * (e.transpose() * m * &e)[0])
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn boost() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (xc, xl, rc, rl, r0) = (70.0, 3.0, 0.005, 0.05, 1.0);
        let a1 = DMatrix::from_row_slice(2, 2, &[-rl / xl, 0.0, 0.0, -1.0 / (xc * (r0 + rc))]);
        let a2 = DMatrix::from_row_slice(
            2,
            2,
            &[
                -(rl + r0 * rc / (r0 + rc)) / xl,
                -(r0 / (r0 + rc)) / xl / 5.0,
                5.0 * (r0 / (r0 + rc)) / xc,
                -1.0 / (xc * (r0 + rc)),
            ],
        );
        let m = DMatrix::from_row_slice(2, 2, &[1.0224, 0.0084, 0.0084, 1.0031]);
        (a1, a2, m)
    }

    #[test]
    fn boost_rates_match_the_paper_and_brute_force() {
        let (a1, a2, m) = boost();
        let k1 = decay_rate(&a1, &m).unwrap();
        let k2 = decay_rate(&a2, &m).unwrap();
        assert!((k1 - 0.014215).abs() < 5e-7, "{k1}");
        assert!((k2 - 0.014001).abs() < 5e-7, "{k2}");
        // The sampled minimum can only be above the true one, and close to it.
        for (a, k) in [(&a1, k1), (&a2, k2)] {
            let sampled = decay_rate_by_sampling(a, &m);
            assert!(sampled >= k && sampled - k < 1e-9, "{sampled} vs {k}");
        }
    }

    #[test]
    fn reset_factor_of_the_dwell_example() {
        let m1 = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        let m2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let mu = reset_factor(&m1, &m2).unwrap();
        assert!(mu >= 2f64.sqrt() && mu - 2f64.sqrt() < 1e-12);
        assert!((reset_factor(&m1, &m1).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bounds_err_on_the_safe_side() {
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        let s = spectrum(&m);
        assert!(s.min < 1.0 && s.min > 1.0 - 1e-13);
        assert!(s.max > 2.0 && s.max < 2.0 + 1e-13);
        assert!(
            pencil_spectrum(&m, &DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0])).is_none()
        );
    }
}
