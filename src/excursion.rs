//! Between sampling instants: a proven bound on how far the plant moves within one sampling
//! period. The theorems (and so the guarantees `swc check` prints) speak of the sampling
//! instants t_k = k·τs only; a fast mode can cross an avoid box between two of them. This module
//! bounds the excursion so that the report can also state what holds at every time.
//!
//! For an affine mode p and a start x at a sampling instant, x(t) − x = ∫₀ᵗ e^{A_p s}(A_p x + b_p) ds.
//! The certificate makes e^{A_p s} a contraction in the M_p-norm (A_pᵀM_p + M_pA_p ⪯ −2κ_p M_p,
//! κ_p > 0), and ‖v‖₂ ≤ ‖v‖_{M_p}/√λmin ≤ √(λmax/λmin)·‖v‖₂, so for t ∈ [0, τs]
//!
//!   ‖x(t) − x‖₂ ≤ τs · √(λmax(M_p)/λmin(M_p)) · ‖A_p x + b_p‖₂,
//!
//! and over a box X of starts ‖A_p x + b_p‖₂ ≤ ‖(max_{x∈X} |(A_p x + b_p)_i|)_i‖₂, each maximum
//! taken at a vertex coordinate-wise. Every operation is rounded outward ([`crate::interval`]),
//! and the eigenvalue bounds are certify's proven ones: the result is an upper bound, not an
//! estimate. Not for nonlinear modes (none are certified yet).

use crate::certify::Certified;
use crate::interval::Interval;

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τs], every mode, and every start x(0) in the
/// box [lo, hi].
pub fn per_period(c: &Certified, lo: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let start: Vec<Interval> = (0..n)
        .map(|j| Interval::new(lo[j], hi[j]).unwrap_or(Interval::ENTIRE))
        .collect();
    let mut worst: f64 = 0.0;
    for (p, mode) in c.modes.iter().enumerate() {
        let cert = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }];
        let (lmin, lmax) = (cert.spectrum.min, cert.spectrum.max);
        if !(lmin > 0.0) {
            return f64::INFINITY;
        }
        // √(λmax/λmin), and ‖A x + b‖₂ over the box: each coordinate enclosed over the box
        // (an affine function of each x_j, so its range is reached at the vertices and the
        // interval sum is exact up to outward rounding).
        let Some(ratio) = (Interval::point(lmax) / Interval::point(lmin)).sqrt() else {
            return f64::INFINITY;
        };
        let mut norm2 = Interval::ZERO;
        for i in 0..n {
            let mut v = Interval::point(mode.b[i]);
            for (j, x) in start.iter().enumerate() {
                v = v + *x * mode.a[(i, j)];
            }
            norm2 = norm2 + v.abs().square();
        }
        let Some(norm) = norm2.sqrt() else {
            return f64::INFINITY;
        };
        let delta = (ratio * norm * c.tau_s).hi();
        worst = worst.max(delta);
    }
    if worst.is_finite() {
        worst
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound holds on sampled trajectories of the paper's examples, and is not absurdly
    /// loose (within a factor of 3 of the largest sampled excursion of the boost converter).
    #[test]
    fn bounds_sampled_excursions() {
        for (spec, factor) in [("boost_coarse.sw", 3.0), ("dwell.sw", 30.0)] {
            let text =
                std::fs::read_to_string(format!("{}/specs/{spec}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let c = crate::driver::check(&text).unwrap();
            let d = &c.system.domain;
            let bound = per_period(&c, &d.lo, &d.hi);
            let mut seen: f64 = 0.0;
            for m in &c.modes {
                let sub = crate::flow::affine_flow(&m.a, &m.b, c.tau_s / 50.0);
                for k in 0..=20 {
                    for l in 0..=20 {
                        let x0 = [
                            d.lo[0] + (d.hi[0] - d.lo[0]) * k as f64 / 20.0,
                            d.lo[1] + (d.hi[1] - d.lo[1]) * l as f64 / 20.0,
                        ];
                        let mut x = x0.to_vec();
                        for _ in 0..50 {
                            x = sub.apply(&x).iter().copied().collect();
                            let dist = ((x[0] - x0[0]).powi(2) + (x[1] - x0[1]).powi(2)).sqrt();
                            assert!(dist <= bound, "{spec}: {dist} > {bound}");
                            seen = seen.max(dist);
                        }
                    }
                }
            }
            assert!(bound < factor * seen, "{spec}: bound {bound}, seen {seen}");
        }
    }
}
