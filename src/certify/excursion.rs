//! Between sampling instants: a proven bound on how far the plant moves within one sampling
//! period. The theorems (and so the guarantees `swc check` prints) speak of the sampling
//! instants t_k = k·τs only; a fast mode can cross an avoid box between two of them. This module
//! bounds the excursion so that the report can also state what holds at every time, and so that
//! `guarantee plant` can synthesise against boxes shrunk and inflated by it
//! (docs/theory.md, "Between sampling instants"). The closed loop reads it through
//! `closed_loop::excursion`.
//!
//! For an affine mode p and a start x at a sampling instant, x(t) − x = (Φ(t) − I)x + ψ(t),
//! affine in x, so over a box X of starts its largest norm is at a vertex of X (a norm is
//! convex). [0, τs] is cut at t_k; at each t_k the exact flow is enclosed and
//! D_k ≥ max over X's vertices of ‖(Φ(t_k) − I)v + ψ(t_k)‖ by interval evaluation. Within a
//! piece the plant moves at most (t_{k+1} − t_k)·√(λmax/λmin)·sup ‖A y + b‖ over the states y
//! at t_k (the certificate makes e^{A s} a contraction in the M_p-norm, A_pᵀM_p + M_pA_p ⪯
//! −2κ_p M_p, and ‖v‖₂ ≤ ‖v‖_{M_p}/√λmin ≤ √(λmax/λmin)·‖v‖₂); A(Φ(t_k)x + ψ(t_k)) + b is affine
//! in x too, so that supremum is again at a vertex. δ ≤ max_k D_k + that. Up to 8 dimensions
//! every vertex is evaluated on 64 pieces; beyond, the box itself on 16 pieces (each x_j once
//! per row: only rounding widens it, but the coordinate-wise maxima need not belong to one
//! point). Every operation is rounded outward ([`crate::numerics::interval`]), and the eigenvalue
//! bounds are certify's proven ones: the result is an upper bound, not an estimate. For a
//! nonlinear mode the bound is the largest excursion of the reach tubes from a grid of cells of
//! the box, the disturbance taken as an interval input (`certify::nonlinear::excursion`), or
//! where a tube is not proven τs·(‖sup_R |f|‖₂ + sup_W ‖w‖₂) (the speed bound that closes the
//! region R). A disturbance adds, per affine mode, its proven effect d_p/√λmin(M_p)
//! (`certify::robust`).

use super::{MatrixCertificate, ModeCertificate};
use crate::numerics::interval::Interval;

/// Up to this dimension every vertex of the box of starts is evaluated.
const VERTEX_DIMENSION: usize = 8;
/// Sub-intervals of [0, τs]: with vertices, and with the box.
const VERTEX_PIECES: usize = 64;
const BOX_PIECES: usize = 16;

/// ‖v‖₂ over an interval vector, rounded up (`None` if unbounded).
fn norm_hi(v: &[Interval]) -> Option<f64> {
    let sum = v
        .iter()
        .fold(Interval::ZERO, |acc, x| acc + x.abs().square());
    sum.sqrt().map(|r| r.hi()).filter(|r| r.is_finite())
}

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τs], every mode, and every start x(0) in the
/// box [lo, hi] (module doc), with the disturbances of `robust` (`certify::robust`): per affine
/// mode its proven effect d_p on V_p over one period, per nonlinear mode in its reach tubes
/// (any w in W ∪ {0}'s hull), or τs·sup ‖w‖₂ on top of the speed bound.
pub fn per_period(
    modes: &[ModeCertificate],
    matrices: &[MatrixCertificate],
    tau_s: f64,
    robust: Option<&super::robust::Robust>,
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let effects = robust.map(|r| r.effect.as_slice());
    let n = lo.len();
    let start: Vec<Interval> = (0..n)
        .map(|j| Interval::new(lo[j], hi[j]).unwrap_or(Interval::ENTIRE))
        .collect();
    // The starts evaluated: every vertex of the box (as point intervals), or the box itself.
    let starts: Vec<Vec<Interval>> = if n <= VERTEX_DIMENSION {
        (0u32..1 << n)
            .map(|corner| {
                (0..n)
                    .map(|j| Interval::point(if corner >> j & 1 == 1 { hi[j] } else { lo[j] }))
                    .collect()
            })
            .collect()
    } else {
        vec![start.clone()]
    };
    let pieces = if n <= VERTEX_DIMENSION {
        VERTEX_PIECES
    } else {
        BOX_PIECES
    };
    let mut worst: f64 = 0.0;
    for (p, mode) in modes.iter().enumerate() {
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
            // A disturbance adds at most sup ‖w‖₂ to the speed.
            let push = robust.and_then(|r| r.push[p]).unwrap_or(0.0);
            let by_speed = ((Interval::point(speed) + push) * tau_s).hi();
            // The reach tubes from cells of the box, the disturbance taken as an interval input
            // (W ∪ {0}'s hull: the undisturbed plant, which `simulate` runs without a
            // disturbance, must move no farther than δ either): where every one is proven, the
            // displacement they enclose.
            let w: Option<Vec<Interval>> =
                robust.and_then(|r| r.boxes[p].as_ref()).map(|(l, h)| {
                    l.iter()
                        .zip(h)
                        .map(|(&a, &b)| {
                            Interval::new(a.min(0.0), b.max(0.0)).unwrap_or(Interval::ENTIRE)
                        })
                        .collect()
                });
            let by_tubes = super::nonlinear::excursion(&nl.rhs, w.as_deref(), tau_s, &start)
                .unwrap_or(f64::INFINITY);
            worst = worst.max(by_speed.min(by_tubes));
            continue;
        };
        let cert = &matrices[if matrices.len() == 1 { 0 } else { p }];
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
        let disturbed = match effects.and_then(|e| e[p]) {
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
        let times: Vec<f64> = (0..=pieces)
            .map(|k| {
                if k == pieces {
                    tau_s
                } else {
                    tau_s * k as f64 / pieces as f64
                }
            })
            .collect();
        for k in 0..pieces {
            let e = (k > 0).then(|| crate::numerics::flow::enclose_augmented_exp(a, b, times[k]));
            // Over the starts: the displacement at t_k and the speed there, each at its worst.
            let (mut moved, mut speed): (f64, f64) = (0.0, 0.0);
            for x in &starts {
                let (at, shift) = match &e {
                    // t_0 = 0: the start itself, no displacement.
                    None => (x.clone(), 0.0),
                    Some(e) => {
                        let image: Vec<Interval> = (0..n)
                            .map(|i| (0..n).fold(e.get(i, n), |v, j| v + e.get(i, j) * x[j]))
                            .collect();
                        let shift: Vec<Interval> = (0..n)
                            .map(|i| {
                                (0..n).fold(e.get(i, n), |v, j| {
                                    let phi = if i == j {
                                        e.get(i, j) - Interval::ONE
                                    } else {
                                        e.get(i, j)
                                    };
                                    v + phi * x[j]
                                })
                            })
                            .collect();
                        let Some(d) = norm_hi(&shift) else {
                            return f64::INFINITY;
                        };
                        (image, d)
                    }
                };
                let Some(s) = norm_hi(&field(&at)) else {
                    return f64::INFINITY;
                };
                moved = moved.max(shift);
                speed = speed.max(s);
            }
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
