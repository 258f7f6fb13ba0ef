//! Numbers of a quadratic certificate V(x,y) = √((x−y)ᵀM(x−y)), *proven* for the exact f64
//! inputs: floating-point eigenvalue computations only give starting guesses, and each
//! reported bound is established by showing a matrix positive definite with the interval
//! Cholesky test ([`IMatrix::is_positive_definite`]) on entries enclosed in interval
//! arithmetic (docs/theory.md, "Tolerances"):
//!
//! - λmin(M) ≥ ℓ because M − ℓI ≻ 0, and λmax(M) ≤ ū because ūI − M ≻ 0;
//! - κ_p ≥ κ because −(AᵀM + MA) − 2κM ≻ 0, its entries enclosed to an ulp by exact dot
//!   products of the f64 entries of A and M (so the cancellation in forming AᵀM + MA costs
//!   nothing);
//! - V_p ≤ μ V_p' because s·M_p' − M_p ≻ 0 with μ = √s rounded up.
//!
//! A guess that cannot be proven is moved to the safe side by a margin growing geometrically
//! (×4 from about one rounding error of the inputs) until the proof succeeds.

use crate::numerics::interval::{IMatrix, Interval, UNIT_ROUNDOFF as U};
use nalgebra::{DMatrix, SymmetricEigen};

/// Proven eigenvalue bounds of a symmetric positive definite matrix: every eigenvalue lies in
/// [min, max], and min > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum {
    pub min: f64,
    pub max: f64,
}

/// Float estimates of the extreme eigenvalues of the symmetric matrix `s`.
pub fn estimate(s: &DMatrix<f64>) -> (f64, f64) {
    let eig = SymmetricEigen::new(s.clone()).eigenvalues;
    (eig.min(), eig.max())
}

/// The largest candidate below `est` for which `proven` holds: est − δ for δ = δ0, 4δ0, …
/// while above `floor`, then floor + (est − floor)/2ᵏ. `None` if none is proven.
pub(crate) fn prove_below(
    est: f64,
    delta0: f64,
    floor: f64,
    proven: impl Fn(f64) -> bool,
) -> Option<f64> {
    if !est.is_finite() || est <= floor {
        return None;
    }
    let mut delta = delta0.max(f64::MIN_POSITIVE);
    for _ in 0..64 {
        let t = est - delta;
        if !t.is_finite() || t <= floor {
            break;
        }
        if proven(t) {
            return Some(t);
        }
        delta *= 4.0;
    }
    if floor.is_finite() {
        let mut gap = (est - floor) / 2.0;
        for _ in 0..24 {
            let t = floor + gap;
            if t > floor && proven(t) {
                return Some(t);
            }
            gap /= 4.0;
        }
    }
    None
}

/// The smallest candidate above `est` for which `proven` holds: est + δ, δ = δ0, 4δ0, …
fn prove_above(est: f64, delta0: f64, proven: impl Fn(f64) -> bool) -> Option<f64> {
    if !est.is_finite() {
        return None;
    }
    let mut delta = delta0.max(f64::MIN_POSITIVE);
    for _ in 0..64 {
        let t = est + delta;
        if !t.is_finite() {
            break;
        }
        if proven(t) {
            return Some(t);
        }
        delta *= 4.0;
    }
    None
}

/// M − t·I (or t·I − M when `negate`), entries enclosed exactly to an ulp.
fn shifted(m: &DMatrix<f64>, t: f64, negate: bool) -> IMatrix {
    let sign = if negate { -1.0 } else { 1.0 };
    IMatrix::from_fn(m.nrows(), m.ncols(), |i, j| {
        let entry = Interval::point(sign * m[(i, j)]);
        if i == j {
            entry - Interval::point(sign * t)
        } else {
            entry
        }
    })
}

/// Proven bounds of the eigenvalues of the symmetric matrix `m` (exactly symmetric, as
/// `certify` makes it), if it is proven positive definite; otherwise `Err` with the float
/// estimate of λmin.
pub fn spectrum(m: &DMatrix<f64>) -> Result<Spectrum, f64> {
    let (lmin, lmax) = estimate(m);
    let delta0 = U * m.norm();
    let min = prove_below(lmin, delta0, 0.0, |t| {
        shifted(m, t, false).is_positive_definite()
    })
    .ok_or(lmin)?;
    let max =
        prove_above(lmax, delta0, |t| shifted(m, t, true).is_positive_definite()).ok_or(lmin)?;
    Ok(Spectrum { min, max })
}

/// Float estimates of the extreme eigenvalues of the pencil (G, M), i.e. of L⁻¹GL⁻ᵀ with
/// M = LLᵀ, for M positive definite.
pub fn pencil_estimate(g: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<(f64, f64)> {
    let chol = m.clone().cholesky()?;
    let linv = chol.l().try_inverse()?;
    let s = &linv * g * linv.transpose();
    let s = (&s + s.transpose()) / 2.0;
    Some(estimate(&s))
}

/// The entries of −(AᵀM + MA) − 2κM, each enclosed by an exact dot product of the f64
/// entries (AᵀM + MA is symmetric for symmetric M, so the enclosures of (i, j) and (j, i)
/// contain the same real).
fn decay_matrix(a: &DMatrix<f64>, m: &DMatrix<f64>, kappa: f64) -> IMatrix {
    let n = a.nrows();
    let two_kappa = 2.0 * kappa; // exact
    IMatrix::from_fn(n, n, |i, j| {
        Interval::dot(
            (0..n)
                .flat_map(|k| [(-a[(k, i)], m[(k, j)]), (-m[(i, k)], a[(k, j)])])
                .chain(std::iter::once((-two_kappa, m[(i, j)]))),
        )
    })
}

/// κ_p: the largest κ with AᵀM + MA ⪯ −2κM (eq. 2.2 for V = √((x−y)ᵀM(x−y))), proven: `Ok(κ)`
/// with κ > 0 and −(AᵀM + MA) − 2κM ≻ 0 for the exact inputs; `Err(estimate)` when no κ > 0 is
/// proven, with the float estimate of κ_p (from AᵀM + MA formed to an ulp).
///
/// d/dt V² = eᵀ(AᵀM + MA)e along e = x − y, and V̇ ≤ −κV ⇔ eᵀ(AᵀM + MA)e ≤ −2κ eᵀMe, so κ_p is
/// −λmax(AᵀM + MA, M)/2. `m` must be symmetric and positive definite.
pub fn decay_rate(a: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<f64, f64> {
    let g = decay_matrix(a, m, 0.0).map(|x| -x);
    let g = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| g.get(i, j).mid());
    let estimate = match pencil_estimate(&g, m) {
        Some((_, top)) => -top / 2.0,
        None => return Err(f64::NAN),
    };
    let (lmin, _) = self::estimate(m);
    let scale = (g.norm() + 2.0 * estimate.abs() * m.norm()) / lmin.max(f64::MIN_POSITIVE);
    prove_below(estimate, U * scale, 0.0, |k| {
        decay_matrix(a, m, k).is_positive_definite()
    })
    .ok_or(estimate)
}

/// μ_{p,p'} = √λmax(M_{p'}⁻¹ M_p): the smallest μ with V_p ≤ μ V_{p'} (eq. 2.4), proven and
/// rounded up: s·M_{p'} − M_p ≻ 0 (entries exact to an ulp) for a float s, and μ = √s rounded
/// up, so μ²M_{p'} − M_p ≻ 0. `None` if no bound is proven.
pub fn reset_factor(mp: &DMatrix<f64>, mq: &DMatrix<f64>) -> Option<f64> {
    if mp == mq {
        return Some(1.0);
    }
    let (_, top) = pencil_estimate(mp, mq)?;
    let top = top.max(0.0);
    let n = mp.nrows();
    let s = prove_above(top, 4.0 * U * top.max(f64::MIN_POSITIVE), |s| {
        IMatrix::from_fn(n, n, |i, j| {
            Interval::dot([(s, mq[(i, j)]), (-1.0, mp[(i, j)])])
        })
        .is_positive_definite()
    })?;
    Interval::point(s).sqrt().map(Interval::hi)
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
        assert!(mu > 2f64.sqrt() && mu - 2f64.sqrt() < 1e-12, "{mu}");
        assert_eq!(reset_factor(&m1, &m1), Some(1.0));
    }

    #[test]
    fn bounds_err_on_the_safe_side() {
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        let s = spectrum(&m).unwrap();
        assert!(s.min < 1.0 && s.min > 1.0 - 1e-13, "{s:?}");
        assert!(s.max > 2.0 && s.max < 2.0 + 1e-13, "{s:?}");
        assert!(spectrum(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0])).is_err());
        assert!(spectrum(&DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0])).is_err());
    }

    /// The case: a lightly damped mode whose float κ was 6.66e-12 > 0, though exact
    /// arithmetic on the f64 inputs gives κ ≈ −1.5e-11. It is not proven, and the estimate
    /// (AᵀM + MA formed to an ulp) has the right sign.
    #[test]
    fn rounding_of_forming_the_lyapunov_matrix_is_not_trusted() {
        let a = DMatrix::from_row_slice(
            2,
            2,
            &[
                61541.14732504293,
                195463.7819965302,
                -21809.498359372777,
                -61541.14732504295,
            ],
        );
        let m = DMatrix::from_row_slice(
            2,
            2,
            &[
                1.0,
                2.8217589561657763,
                2.8217589561657763,
                8.962323606701773,
            ],
        );
        let k = decay_rate(&a, &m).unwrap_err();
        assert!(k < 0.0 && k > -1e-10, "{k}");
        // Shifted by −I the mode decays with κ ≈ 1, comfortably proven.
        let shifted = &a - DMatrix::identity(2, 2);
        let k = decay_rate(&shifted, &m).unwrap();
        assert!((k - 1.0).abs() < 1e-9, "{k}");
    }
}
