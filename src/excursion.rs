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
//! taken at a vertex coordinate-wise. Every operation is rounded outward (IEEE-754 operations are
//! correctly rounded, so one step of `next_up`/`next_down` after each encloses the exact
//! result), and the eigenvalue bounds are certify's safe-side ones: the result is an upper
//! bound, not an estimate. Not for nonlinear modes (none are certified yet).

use crate::certify::Certified;

fn up(x: f64) -> f64 {
    x.next_up()
}

fn down(x: f64) -> f64 {
    x.next_down()
}

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τs], every mode, and every start x(0) in the
/// box [lo, hi].
pub fn per_period(c: &Certified, lo: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let mut worst: f64 = 0.0;
    for (p, mode) in c.modes.iter().enumerate() {
        let cert = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }];
        let (lmin, lmax) = (cert.spectrum.min, cert.spectrum.max);
        if !(lmin > 0.0) {
            return f64::INFINITY;
        }
        let ratio = up(up(lmax / lmin).sqrt());
        // Per coordinate, an interval [l, u] containing (A x + b)_i for every x in the box.
        let mut norm2 = 0.0f64;
        for i in 0..n {
            let (mut l, mut u) = (mode.b[i], mode.b[i]);
            for j in 0..n {
                let a = mode.a[(i, j)];
                let (p1, p2) = (a * lo[j], a * hi[j]);
                // The products rounded outward: the true ones lie in [down(min), up(max)].
                let (small, large) = (down(p1.min(p2)), up(p1.max(p2)));
                l = down(l + small);
                u = up(u + large);
            }
            let m = l.abs().max(u.abs());
            norm2 = up(norm2 + up(m * m));
        }
        let delta = up(up(c.tau_s * ratio) * up(norm2.sqrt()));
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
