//! Disturbances and measurement errors (issue 30): what a bounded additive disturbance
//! ẋ = f_p(x) + w(t), w(t) ∈ W_p, does to the certificate over one sampling period, and what a
//! measurement error |x̂_i − x_i| ≤ z_i does to the initial relation (docs/theory.md,
//! "Disturbances and measurement errors").
//!
//! For an affine mode, two trajectories from x and q, one disturbed, differ after τs by
//! e^{A τs}(x − q) + ∫₀^τs e^{Aσ} w(τs − σ) dσ, so
//! V_p(x', post_p(q)) ≤ e^{−κ_p τs} V_p(x, q) + d_p with
//!
//!   d_p = ∫₀^τs sup_{w∈W_p} ‖e^{Aσ} w‖_{M_p} dσ,
//!
//! bounded above on K pieces [s_k, s_{k+1}] of [0, τs] by Σ_k S_k·(1 − e^{−κ_p ℓ_k})/κ_p with
//! S_k ≥ sup_{w∈W} ‖e^{A s_k} w‖_{M_p} (the exact exponential enclosed, the norm convex in w so
//! its supremum over the box is at a vertex), because ‖e^{A(σ − s_k)}‖_{M_p} ≤ e^{−κ_p(σ − s_k)}.
//! The cruder bound of any δ-GAS certificate, (1 − e^{−κ_p τs})/κ_p · sup_W ‖w‖_{M_p}, is
//! computed beside it for the report; the piecewise one is never larger (its first piece is the
//! crude one's supremum, and each later S_k ≤ e^{−κ_p s_k} S_0).

use crate::numerics::flow::enclose_augmented_exp;
use crate::numerics::interval::{IMatrix, Interval};
use nalgebra::{DMatrix, DVector};

/// Pieces of [0, τs] for the disturbance integral (a power of two, so τs/K is exact).
pub const PIECES: u32 = 32;

/// Up to this many axes along which W has width, the supremum of the norm is taken over every
/// vertex (2¹² of them); beyond, by the triangle inequality from the centre.
const VERTEX_AXES: usize = 12;

/// ‖u‖_M over an interval vector, rounded up: √(Σ_ij M_ij u_i u_j) in interval arithmetic.
pub fn m_norm_hi(u: &[Interval], m: &DMatrix<f64>) -> f64 {
    let n = u.len();
    let mut q = Interval::ZERO;
    for i in 0..n {
        for j in 0..n {
            q = q + u[i] * u[j] * m[(i, j)];
        }
    }
    // NaN (never seen: interval 0·∞ is 0) must not become 0.
    let top = if q.hi().is_nan() {
        f64::INFINITY
    } else {
        q.hi().max(0.0)
    };
    Interval::point(top)
        .sqrt()
        .map_or(f64::INFINITY, Interval::hi)
}

/// sup_{w ∈ [lo, hi]} ‖E w‖_M for every matrix E in the interval matrix `e`, rounded up.
pub fn sup_norm(e: &IMatrix, m: &DMatrix<f64>, lo: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let apply = |w: &[Interval]| -> Vec<Interval> {
        (0..n)
            .map(|i| (0..n).fold(Interval::ZERO, |acc, j| acc + e.get(i, j) * w[j]))
            .collect()
    };
    let wide: Vec<usize> = (0..n).filter(|&j| lo[j] < hi[j]).collect();
    if wide.len() <= VERTEX_AXES {
        let mut best: f64 = 0.0;
        for corner in 0u32..(1u32 << wide.len()) {
            let mut w: Vec<Interval> = (0..n).map(|j| Interval::point(lo[j])).collect();
            for (bit, &j) in wide.iter().enumerate() {
                if corner >> bit & 1 == 1 {
                    w[j] = Interval::point(hi[j]);
                }
            }
            best = best.max(m_norm_hi(&apply(&w), m));
        }
        best
    } else {
        // w = c + Σ_j r_j u_j e_j with |u_j| ≤ 1: ‖E w‖ ≤ ‖E c‖ + Σ_j r_j ‖E e_j‖.
        let centre: Vec<Interval> = (0..n)
            .map(|j| (Interval::point(lo[j]) + hi[j]) / 2.0)
            .collect();
        let mut total = Interval::point(m_norm_hi(&apply(&centre), m));
        for j in 0..n {
            let r = ((Interval::point(hi[j]) - lo[j]) / 2.0).hi();
            let mut unit = vec![Interval::ZERO; n];
            unit[j] = Interval::ONE;
            total = total + Interval::point(m_norm_hi(&apply(&unit), m)) * r;
        }
        total.hi()
    }
}

/// (1 − e^{−κℓ})/κ for ℓ ≥ 0, rounded up (= ∫₀^ℓ e^{−κσ} dσ).
fn decayed_length(kappa: f64, length: Interval) -> f64 {
    let k = Interval::point(kappa);
    (-(-(k * length)).exp_m1() / k).hi()
}

/// d_p for an affine mode ẋ = A x + b + w, w ∈ [lo, hi], with certificate matrix M and proven
/// rate κ_p > 0 (A ᵀM + MA ⪯ −2κ_p M): an upper bound on ‖x(τs) − y(τs)‖_M − e^{−κ_p τs}‖x(0) −
/// y(0)‖_M over every disturbance, y the undisturbed trajectory (module doc). +∞ if an
/// enclosure is unbounded.
pub fn affine_effect(
    a: &DMatrix<f64>,
    m: &DMatrix<f64>,
    kappa: f64,
    tau_s: f64,
    lo: &[f64],
    hi: &[f64],
) -> f64 {
    let n = lo.len();
    let zero = DVector::zeros(n);
    let piece = tau_s / PIECES as f64;
    let mut total = Interval::ZERO;
    for k in 0..PIECES {
        let start = piece * k as f64;
        let end = if k + 1 == PIECES {
            tau_s
        } else {
            piece * (k + 1) as f64
        };
        let exp = if k == 0 {
            IMatrix::identity(n)
        } else {
            let aug = enclose_augmented_exp(a, &zero, start);
            IMatrix::from_fn(n, n, |i, j| aug.get(i, j))
        };
        let s = sup_norm(&exp, m, lo, hi);
        let length = Interval::point(end) - start;
        total = total + Interval::point(s) * decayed_length(kappa, length);
    }
    let d = total.hi();
    if d.is_nan() { f64::INFINITY } else { d }
}

/// The bound any δ-GAS certificate gives, (1 − e^{−κ τs})/κ · sup_W ‖w‖_M, rounded up: what a
/// nonlinear mode will use, and the report's comparison for an affine one.
pub fn crude_effect(m: &DMatrix<f64>, kappa: f64, tau_s: f64, lo: &[f64], hi: &[f64]) -> f64 {
    let n = lo.len();
    let sup = sup_norm(&IMatrix::identity(n), m, lo, hi);
    (Interval::point(sup) * decayed_length(kappa, Interval::point(tau_s))).hi()
}

/// sup over the box of ‖w‖₂, rounded up (at the vertex of the largest |w_i| per axis).
pub fn push_bound(lo: &[f64], hi: &[f64]) -> f64 {
    lo.iter()
        .zip(hi)
        .fold(Interval::ZERO, |acc, (l, h)| {
            acc + Interval::point(l.abs().max(h.abs())).square()
        })
        .sqrt()
        .map_or(f64::INFINITY, Interval::hi)
}

/// ‖z‖₂, rounded up: the farthest the measured state can be from the plant's.
pub fn measurement_radius(z: &[f64]) -> f64 {
    z.iter()
        .fold(Interval::ZERO, |acc, &v| acc + Interval::point(v).square())
        .sqrt()
        .map_or(f64::INFINITY, Interval::hi)
}

/// The disturbance and measurement terms of a certified system (docs/theory.md, "Disturbances
/// and measurement errors").
#[derive(Clone, Debug)]
pub struct Robust {
    /// Per mode: d_p, the disturbance's effect over one period in the mode's certificate norm
    /// (rounded up; `None` for a mode without a disturbance).
    pub effect: Vec<Option<f64>>,
    /// Per mode: the crude bound (1 − e^{−κ_p τs})/κ_p · sup_W ‖w‖_{M_p}, for comparison (a
    /// nonlinear mode's d_p is this bound).
    pub crude: Vec<Option<f64>>,
    /// Per mode: sup_W ‖w‖₂, rounded up (a nonlinear mode's excursion adds τs times it).
    pub push: Vec<Option<f64>>,
    /// Per mode: the box W_p as written, (lo, hi) (`None` for a mode without one): what a
    /// nonlinear mode's reach tubes take (`certify::excursion`).
    pub boxes: Vec<Option<(Vec<f64>, Vec<f64>)>>,
    /// d = max_p d_p and the mode attaining it.
    pub effect_max: f64,
    pub effect_mode: usize,
    /// ‖z‖₂ of the measurement error, rounded up (0 without one).
    pub measurement: f64,
    /// What enters the conditions: (d/γ, ‖z‖₂), rounded up (`precision::Conditions`).
    pub shifts: (f64, f64),
    /// At the final ε: the largest factor s (rounded down) such that every disturbance box
    /// scaled by s about 0 still leaves some η > 0 (d/γ·s < f₁ε − e); `None` without a
    /// disturbance. Likewise for the measurement error (‖z‖·s < f₂ε − e).
    pub largest_scale: Option<f64>,
    pub largest_measurement_scale: Option<f64>,
    /// With η given too: the same at this η (the lattice kept), `None` otherwise.
    pub largest_scale_at_eta: Option<f64>,
    pub largest_measurement_scale_at_eta: Option<f64>,
    /// The conditions η and ε were settled with (the two factors and the shifts above).
    pub conditions: super::Conditions,
    /// Whether the largest scales are exact: every disturbed mode affine (d_p then scales with
    /// the box). A disturbed nonlinear mode's R grows with the box and κ_p on it may fall, so
    /// there they are estimates (κ_p and R held as proven at the written size).
    pub scale_exact: bool,
}

/// The terms of a system's disturbances and measurement error, or `None` when it has neither.
/// `kappas` are the proven κ_p (a nonlinear mode's on R, which holds its disturbed trajectories).
pub(super) fn terms(
    system: &crate::model::System,
    certs: &[super::MatrixCertificate],
    common: bool,
    affine: &[Option<(DMatrix<f64>, DVector<f64>)>],
    kappas: &[f64],
    gamma: f64,
) -> Option<Robust> {
    let any_disturbance = system.modes.iter().any(|m| m.disturbance.is_some());
    if !any_disturbance && system.measurement.is_none() {
        return None;
    }
    let tau_s = system.sampling.value;
    let mut effect = Vec::with_capacity(system.modes.len());
    let mut crude = Vec::with_capacity(system.modes.len());
    let mut push = Vec::with_capacity(system.modes.len());
    let boxes = system
        .modes
        .iter()
        .map(|m| m.disturbance.as_ref().map(|w| (w.lo.clone(), w.hi.clone())))
        .collect();
    for (p, mode) in system.modes.iter().enumerate() {
        let Some(w) = &mode.disturbance else {
            effect.push(None);
            crude.push(None);
            push.push(None);
            continue;
        };
        let m = &certs[if common { 0 } else { p }].m;
        let rough = crude_effect(m, kappas[p], tau_s, &w.lo, &w.hi);
        let d = match &affine[p] {
            Some((a, _)) => affine_effect(a, m, kappas[p], tau_s, &w.lo, &w.hi),
            // A nonlinear mode: the bound of any δ-GAS certificate, with κ_p proven on the
            // region R, which holds the disturbed and the undisturbed trajectories.
            None => rough,
        };
        let unbounded = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        effect.push(Some(unbounded(d)));
        crude.push(Some(unbounded(rough)));
        push.push(Some(push_bound(&w.lo, &w.hi)));
    }
    let (effect_mode, effect_max) =
        effect
            .iter()
            .enumerate()
            .fold((0, 0.0f64), |acc, (p, d)| match d {
                Some(d) if *d > acc.1 => (p, *d),
                _ => acc,
            });
    let measurement = system
        .measurement
        .as_ref()
        .map_or(0.0, |z| measurement_radius(&z.z));
    let shift = (Interval::point(effect_max) / gamma).hi();
    Some(Robust {
        effect,
        crude,
        push,
        boxes,
        effect_max,
        effect_mode,
        measurement,
        shifts: (shift, measurement),
        largest_scale: None,
        largest_measurement_scale: None,
        largest_scale_at_eta: None,
        largest_measurement_scale_at_eta: None,
        conditions: super::Conditions {
            factors: (0.0, 0.0),
            shifts: (shift, measurement),
        },
        scale_exact: system
            .modes
            .iter()
            .zip(affine)
            .all(|(m, a)| m.disturbance.is_none() || a.is_some()),
    })
}

/// With ε given, a precision error caused by a disturbance or a measurement error (its term
/// alone leaves no η > 0) is reported as that, at the box or the bound; others unchanged.
pub(super) fn explain(
    errors: Vec<crate::diag::Error>,
    system: &crate::model::System,
    robust: Option<&Robust>,
    c: &super::Conditions,
    e: f64,
) -> Vec<crate::diag::Error> {
    let (Some(r), Some(eps)) = (robust, system.precision.epsilon) else {
        return errors;
    };
    let room = |f: f64| (Interval::point(f) * eps.value - e).lo();
    let disturbance_at = system.modes[r.effect_mode]
        .disturbance
        .as_ref()
        .map(|w| w.span);
    if let Some(at) = disturbance_at
        && r.shifts.0 > 0.0
        && room(c.factors.0) <= r.shifts.0
    {
        return vec![crate::diag::Error::RobustInfeasible {
            at,
            epsilon_at: eps.span,
            what: "disturbance",
            term: r.shifts.0,
            room: room(c.factors.0),
            epsilon: eps.value,
            exact: r.scale_exact,
        }];
    }
    if let Some(z) = &system.measurement
        && r.shifts.1 > 0.0
        && room(c.factors.1) <= r.shifts.1
    {
        return vec![crate::diag::Error::RobustInfeasible {
            at: z.span,
            epsilon_at: eps.span,
            what: "measurement error",
            term: r.shifts.1,
            room: room(c.factors.1),
            epsilon: eps.value,
            exact: true,
        }];
    }
    errors
}

impl Robust {
    /// With the final ε: how far each term could grow (scaled about 0) and leave some η > 0.
    pub(super) fn at(
        mut self,
        c: &super::Conditions,
        e: f64,
        epsilon: f64,
        eta_given: Option<(f64, f64)>,
    ) -> Robust {
        let room = |f: f64, used: f64| (Interval::point(f) * epsilon - used).lo();
        let scale = |room: f64, shift: f64| {
            (shift > 0.0).then(|| (Interval::point(room.max(0.0)) / shift).lo())
        };
        self.largest_scale = scale(room(c.factors.0, e), self.shifts.0);
        self.largest_measurement_scale = scale(room(c.factors.1, e), self.shifts.1);
        // At the given η: what max(η + e, ρ) leaves (`eta_given` = (η, that left-hand side)).
        if let Some((_, lhs)) = eta_given {
            self.largest_scale_at_eta = scale(room(c.factors.0, lhs), self.shifts.0);
            self.largest_measurement_scale_at_eta = scale(room(c.factors.1, lhs), self.shifts.1);
        }
        self.conditions = *c;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotation(omega: f64, damping: f64) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[-damping, omega, -omega, -damping])
    }

    #[test]
    fn no_disturbance_has_no_effect() {
        let a = rotation(1.0, 0.5);
        let m = DMatrix::identity(2, 2);
        assert_eq!(
            affine_effect(&a, &m, 0.5, 0.3, &[0.0, 0.0], &[0.0, 0.0]),
            0.0
        );
    }

    #[test]
    fn scalar_effect_is_the_exact_integral_from_above() {
        // ẋ = −x + w, |w| ≤ 1, M = 1: sup over w of |∫₀^τ e^{−σ} w dσ| = 1 − e^{−τ}.
        let a = DMatrix::from_element(1, 1, -1.0);
        let m = DMatrix::from_element(1, 1, 1.0);
        let d = affine_effect(&a, &m, 1.0, 0.5, &[-1.0], &[1.0]);
        let exact = 1.0 - (-0.5f64).exp();
        assert!(d >= exact && d <= exact * (1.0 + 1e-12), "{d} vs {exact}");
        let crude = crude_effect(&m, 1.0, 0.5, &[-1.0], &[1.0]);
        assert!(crude >= exact && crude <= exact * (1.0 + 1e-12));
    }

    #[test]
    fn a_fast_axis_makes_the_piecewise_bound_sharper_than_the_crude_one() {
        // ẋ = diag(−1, −10) x + w, |w_i| ≤ 1, M = I, κ = 1. The worst disturbance for the end
        // point is constant (each axis apart): x(1) = (1 − e^{−1}, (1 − e^{−10})/10), and its
        // norm is what no sound bound may go below. The crude bound pays √2·(1 − e^{−1}).
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -10.0]);
        let m = DMatrix::identity(2, 2);
        let (lo, hi) = ([-1.0, -1.0], [1.0, 1.0]);
        let d = affine_effect(&a, &m, 1.0, 1.0, &lo, &hi);
        let crude = crude_effect(&m, 1.0, 1.0, &lo, &hi);
        let worst = (1.0 - (-1.0f64).exp()).hypot((1.0 - (-10.0f64).exp()) / 10.0);
        eprintln!("diag(-1, -10): bound {d}, crude {crude}, worst case {worst}");
        assert!(
            worst <= d && d <= 1.1 * worst,
            "bound {d}, worst case {worst}"
        );
        assert!(d < 0.8 * crude, "{d} vs {crude}");
    }

    #[test]
    fn a_rotation_gains_nothing_and_loses_nothing() {
        // A damped rotation is an isometry times e^{−κσ} in the Euclidean norm: the piecewise
        // bound equals the crude one (up to rounding).
        let a = rotation(6.0, 0.2);
        let m = DMatrix::identity(2, 2);
        let (lo, hi) = ([-0.1, -0.01], [0.1, 0.01]);
        let d = affine_effect(&a, &m, 0.2, 1.0, &lo, &hi);
        let crude = crude_effect(&m, 0.2, 1.0, &lo, &hi);
        assert!(
            d <= crude * (1.0 + 1e-9) && d >= crude * (1.0 - 1e-9),
            "{d} vs {crude}"
        );
    }

    #[test]
    fn many_axes_use_the_triangle_bound_soundly() {
        // 14 wide axes (past the vertex enumeration): the triangle bound is at least the
        // vertex supremum of a diagonal map, which is ‖(r_j)‖.
        let n = 14;
        let e = IMatrix::identity(n);
        let m = DMatrix::identity(n, n);
        let lo = vec![-1.0; n];
        let hi = vec![1.0; n];
        let s = sup_norm(&e, &m, &lo, &hi);
        assert!(s >= (n as f64).sqrt());
    }

    #[test]
    fn measurement_radius_is_the_euclidean_norm_from_above() {
        let r = measurement_radius(&[3.0, 4.0]);
        assert!((5.0..=5.0 * (1.0 + 1e-15)).contains(&r));
    }
}
