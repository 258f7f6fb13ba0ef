//! Between sampling instants: a proven bound on how far the plant moves within one sampling
//! period. The theorems (and so the guarantees `swc check` prints) speak of the sampling
//! instants t_k = k·τs only; a fast mode can cross an avoid box between two of them. This module
//! bounds the excursion so that the report can also state what holds at every time.
//!
//! For an affine mode p and a start x at a sampling instant, x(t) − x = ∫₀ᵗ e^{A_p s}(A_p x + b_p) ds.
//! The certificate makes e^{A_p s} a contraction in the M_p-norm (A_pᵀM_p + M_pA_p ⪯ −2κ_p M_p,
//! κ_p > 0), and ‖v‖₂ ≤ ‖v‖_{M_p}/√λmin ≤ √(λmax/λmin)·‖v‖₂, so for t ∈ [0, τs]
//!
//!   ‖x(t) − x‖₂ ≤ t · √(λmax(M_p)/λmin(M_p)) · ‖A_p x + b_p‖₂,
//!
//! and over a box X of starts ‖A_p x + b_p‖₂ ≤ ‖(max_{x∈X} |(A_p x + b_p)_i|)_i‖₂, each maximum
//! taken at a vertex coordinate-wise. Applied on short pieces of the period, from the exactly
//! enclosed flow at each piece's start ([`per_period`]). Every operation is rounded outward ([`crate::numerics::interval`]),
//! and the eigenvalue bounds are certify's proven ones: the result is an upper bound, not an
//! estimate. For a nonlinear mode the bound is τs·sup_R ‖f‖ (the speed bound that closes the
//! region R, `certify::nonlinear`). A disturbance adds, per affine mode, its proven effect
//! d_p/√λmin(M_p) (`certify::robust`).

use crate::certify::Certified;
use crate::numerics::interval::Interval;

/// Sub-intervals of [0, τs] (see [`per_period`]).
const PIECES: usize = 16;

/// ‖v‖₂ over an interval vector, rounded up (`None` if unbounded).
fn norm_hi(v: &[Interval]) -> Option<f64> {
    let sum = v
        .iter()
        .fold(Interval::ZERO, |acc, x| acc + x.abs().square());
    sum.sqrt().map(|r| r.hi()).filter(|r| r.is_finite())
}

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τs], every mode, and every start x(0) in the
/// box [lo, hi].
///
/// [0, τs] is cut at t_k = k·τs/K (K = 16). At each t_k the flow is enclosed exactly
/// ([`crate::numerics::flow::enclose_augmented_exp`]): D_k ≥ sup ‖x(t_k) − x‖ by interval evaluation of
/// (Φ(t_k) − I)x + ψ(t_k) over the box, and Y_k ⊇ {x(t_k)} likewise. Within [t_k, t_{k+1}] the
/// plant moves at most (t_{k+1} − t_k)·√(λmax/λmin)·sup_{y∈Y_k} ‖A y + b‖ (the module's
/// contraction argument from t_k). So δ ≤ max_k D_k + that, and the displacement of a vector
/// field that turns within a period is not counted as path length.
pub fn per_period(c: &Certified, lo: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let start: Vec<Interval> = (0..n)
        .map(|j| Interval::new(lo[j], hi[j]).unwrap_or(Interval::ENTIRE))
        .collect();
    let mut worst: f64 = 0.0;
    for (p, mode) in c.modes.iter().enumerate() {
        let Some((a, b, _)) = mode.affine() else {
            // A nonlinear mode: from any start in the ε-inflated domain the trajectory stays in
            // R for the period, where |f_i| ≤ speed_i, so ‖x(t) − x‖₂ ≤ τs·‖speed‖₂
            // (`certify::nonlinear`; the boxes passed here lie in the ε-inflated domain).
            let Some(nl) = mode.nonlinear() else {
                return f64::INFINITY;
            };
            let Some(speed) = norm_hi(
                &nl.speed
                    .iter()
                    .map(|&v| Interval::point(v))
                    .collect::<Vec<_>>(),
            ) else {
                return f64::INFINITY;
            };
            worst = worst.max((Interval::point(speed) * c.tau_s).hi());
            continue;
        };
        let cert = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }];
        let (lmin, lmax) = (cert.spectrum.min, cert.spectrum.max);
        if lmin.is_nan() || lmin <= 0.0 {
            return f64::INFINITY;
        }
        let Some(ratio) = (Interval::point(lmax) / Interval::point(lmin)).sqrt() else {
            return f64::INFINITY;
        };
        // A disturbance moves the plant off the undisturbed flow by ∫₀ᵗ e^{A(t−s)} w(s) ds,
        // whose M_p-norm is at most d_p for every t ≤ τs (the integrand's bound is
        // non-negative, so the integral up to t is at most the one up to τs): in the Euclidean
        // norm at most d_p/√λmin (docs/theory.md, "Disturbances and measurement errors").
        let disturbed = match c.robust.as_ref().and_then(|r| r.effect[p]) {
            None => Interval::ZERO,
            Some(d) => match Interval::point(lmin).sqrt() {
                Some(root) => Interval::point(d) / root,
                None => return f64::INFINITY,
            },
        };
        // A x + b over an interval vector (each x_j once per row: exact up to rounding).
        let field = |x: &[Interval]| -> Vec<Interval> {
            (0..n)
                .map(|i| (0..n).fold(Interval::point(b[i]), |v, j| v + x[j] * a[(i, j)]))
                .collect()
        };
        let times: Vec<f64> = (0..=PIECES)
            .map(|k| {
                if k == PIECES {
                    c.tau_s
                } else {
                    c.tau_s * k as f64 / PIECES as f64
                }
            })
            .collect();
        for k in 0..PIECES {
            // x(t_k) and x(t_k) − x over the box (t_0 = 0: the box itself, no displacement).
            let (at, moved) = if k == 0 {
                (start.clone(), 0.0)
            } else {
                let e = crate::numerics::flow::enclose_augmented_exp(a, b, times[k]);
                let image: Vec<Interval> = (0..n)
                    .map(|i| (0..n).fold(e.get(i, n), |v, j| v + e.get(i, j) * start[j]))
                    .collect();
                let shift: Vec<Interval> = (0..n)
                    .map(|i| {
                        (0..n).fold(e.get(i, n), |v, j| {
                            let phi = if i == j {
                                e.get(i, j) - Interval::ONE
                            } else {
                                e.get(i, j)
                            };
                            v + phi * start[j]
                        })
                    })
                    .collect();
                let Some(d) = norm_hi(&shift) else {
                    return f64::INFINITY;
                };
                (image, d)
            };
            let Some(speed) = norm_hi(&field(&at)) else {
                return f64::INFINITY;
            };
            let span = Interval::point(times[k + 1]) - Interval::point(times[k]);
            let delta = (Interval::point(moved) + ratio * speed * span + disturbed).hi();
            worst = worst.max(delta);
        }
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
        for (spec, factor) in [("boost_coarse.sw", 3.0), ("dwell.sw", 3.0)] {
            let text =
                std::fs::read_to_string(format!("{}/specs/{spec}", env!("CARGO_MANIFEST_DIR")))
                    .unwrap();
            let c = crate::driver::check(&text).unwrap();
            let d = &c.system.domain;
            let bound = per_period(&c, &d.lo, &d.hi);
            let mut seen: f64 = 0.0;
            for m in &c.modes {
                let (a, b, _) = m.affine().unwrap();
                let sub = crate::numerics::flow::affine_flow(a, b, c.tau_s / 50.0);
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
