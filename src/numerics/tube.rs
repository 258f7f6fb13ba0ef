//! A validated enclosure of one sampling period of a nonlinear mode (issue 29): every trajectory
//! of ẋ = f(x) (+ w(t), a bounded disturbance) from a box of starts, over [0, τ], enclosed in
//! boxes — proven, not sampled.
//!
//! One step of h from an enclosure X of x(t_k) (docs/theory.md, "The reach tube"):
//!
//! 1. *A-priori enclosure* (Picard–Lindelöf): a box E with X + [0, h]·f(E) in the interior of E.
//!    Then no solution from X leaves E within [0, h], and every one lies in
//!    E' = X + [0, h]·f(E) ⊆ E over the step. E starts at X + [0, h]·f(X), inflated by a tenth of
//!    its width, and is grown from its image a few times; where that fails the period is redone
//!    with steps of half the length.
//! 2. *Taylor step*: x(t_k + h) ∈ Σ_{j≤K} x_[j](X)·h^j + x_[K+1](E')·h^{K+1}, the Lagrange remainder
//!    over the a-priori enclosure, all Taylor coefficients enclosed by running the mode's tape
//!    (`numerics::taylor`) in interval arithmetic; intersected with E'. Where f is not smooth
//!    on the boxes (an `abs`, `min` or `max` that may switch) the step is the first-order one,
//!    x(t_k + h) ∈ X + h·f(E').
//!
//! 3. *Against wrapping* (where the caller gives f's interval Jacobian): the step from the centre
//!    z of X alone (a point, so tight), and every other start within e^{μh}·‖y − z‖∞ of it, μ
//!    the logarithmic ∞-norm over the Jacobian's enclosure on E' (a one-sided Lipschitz bound:
//!    both trajectories stay in the convex E'); intersected with the step of 2.
//!
//! 4. *The excursion*: x(t) − x(0) = (x(t_k) − x(0)) + (x(t) − x(t_k)) for t in step k. The
//!    second term is the undisturbed increment Σ_{1≤j≤K} x_[j](X_k)·s^j plus the remainder over
//!    E' (and the disturbance's drift), and also the integral of ẋ, whose values lie in the box
//!    f(E'_k) + W: in [0, h]·(f(E'_k) + W); each enclosure is intersected with the other and
//!    with E'_k − X₀, and the first term is the same sum over the earlier steps. The largest
//!    Euclidean norm over the steps bounds how far any trajectory moves within the period, at
//!    one time for all axes together.
//!
//! *A disturbance* ẋ = f(x) + w(t), w measurable with values in a box W (issue 30): the a-priori
//! enclosure takes f(E) + (W ∪ {0})'s hull, so E' holds the disturbed and the undisturbed
//! trajectories from X; the Taylor step encloses the undisturbed ones, and a disturbed one is
//! within sup‖w‖∞·(e^{μh} − 1)/μ of the undisturbed one from the same start (D⁺‖e‖∞ ≤
//! μ‖e‖∞ + ‖w‖∞, both in the convex E'); the centre's bound of 3 adds the same, and the step is
//! intersected with the first-order one X + h·(f(E') + W). Without a Jacobian (and a W other
//! than {0}) only the first-order step is taken.
//!
//! The tube is the hull of the E' of every step. The direct step alone wraps: over a box its
//! width grows like e^{‖|J|‖t} where the exact set's may shrink; 3 gives back the shrinking of a
//! mode that contracts in the ∞-norm (a stiff one above all), and small start boxes keep the
//! rest small. What it does not do: a full mean-value (Lohner, QR-rotated) form, which would
//! also keep a mode tight that contracts only in another norm.

use super::interval::{DomainKind, IMatrix, Interval};
use super::taylor::Tape;

/// How the tube is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TubeOptions {
    /// The degree K of the Taylor polynomial of a step.
    pub order: usize,
    /// Steps per period at first (a power of two); doubled while a step cannot be validated.
    pub first_steps: usize,
    /// The most steps per period (a power of two).
    pub max_steps: usize,
}

impl Default for TubeOptions {
    fn default() -> Self {
        TubeOptions {
            order: 4,
            first_steps: 8,
            max_steps: 1024,
        }
    }
}

/// Every trajectory from the start box over one period, enclosed.
#[derive(Clone, Debug, PartialEq)]
pub struct Tube {
    /// Holds x(t) for every start and every t ∈ [0, τ].
    pub hull: Vec<Interval>,
    /// Holds x(τ) for every start.
    pub end: Vec<Interval>,
    /// sup |f_i| over the tube, rounded up (f alone: a disturbance adds sup |w_i|).
    pub speed: Vec<f64>,
    /// The steps per period the enclosure took.
    pub steps: usize,
    /// sup ‖x(t) − x(0)‖₂ over every start and every t ∈ [0, τ], rounded up: the excursion
    /// within the period, from the integral of ẋ over the steps (module doc, item 4).
    pub excursion: f64,
}

/// Why no tube was proven.
#[derive(Clone, Debug, PartialEq)]
pub enum TubeFailure {
    /// f (or a Taylor coefficient) has no value somewhere in `at`, a box the enclosure of the
    /// trajectories could not avoid even at the smallest step.
    Undefined { kind: DomainKind, at: Vec<Interval> },
    /// No a-priori enclosure even at the smallest step, or the enclosure grew without bound:
    /// the trajectories may leave every bounded box within the period. `at` is the last
    /// enclosure of x(t_k).
    Unbounded { at: Vec<Interval> },
}

/// The largest width, relative to the start's, before the tube counts as unbounded.
const GROWTH_LIMIT: f64 = 1e6;

/// f over a box (the order-1 Taylor coefficients).
fn field(
    tape: &Tape,
    x: &[Interval],
    c: &mut Vec<Interval>,
    ch: &mut Vec<bool>,
) -> Result<Vec<Interval>, DomainKind> {
    tape.coefficients(x, 1, c, ch).map_err(|f| f.kind)?;
    Ok((0..x.len()).map(|i| c[i * 2 + 1]).collect())
}

fn plus_segment(x: &[Interval], seg: Interval, f: &[Interval]) -> Vec<Interval> {
    x.iter().zip(f).map(|(&a, &b)| a + seg * b).collect()
}

/// X + seg·(f + W) (X + seg·f without a disturbance), without building f + W.
fn plus_segment_w(
    x: &[Interval],
    seg: Interval,
    f: &[Interval],
    w: Option<&[Interval]>,
) -> Vec<Interval> {
    match w {
        None => plus_segment(x, seg, f),
        Some(w) => x
            .iter()
            .zip(f)
            .zip(w)
            .map(|((&a, &b), &d)| a + seg * (b + d))
            .collect(),
    }
}

fn strictly_inside(a: &[Interval], b: &[Interval]) -> bool {
    a.iter()
        .zip(b)
        .all(|(a, b)| b.lo() < a.lo() && a.hi() < b.hi())
}

fn finite(x: &[Interval]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// The a-priori enclosure E' of a step and f over it.
type Enclosure = (Vec<Interval>, Vec<Interval>);

/// f + W over a box: the velocity of a disturbed trajectory there (f alone without W).
fn plus_w(f: &[Interval], w: Option<&[Interval]>) -> Vec<Interval> {
    match w {
        None => f.to_vec(),
        Some(w) => f.iter().zip(w).map(|(a, b)| *a + *b).collect(),
    }
}

/// The a-priori enclosure E' of step 1 (module doc), with f over it; `Err(None)` when no E was
/// found (the period is redone with smaller steps), `Err(Some((kind, box)))` when f has no value on a box
/// tried. With a disturbance box `w`, E holds X + [0, h]·(f(E) + W) in its interior.
fn a_priori(
    tape: &Tape,
    x: &[Interval],
    h: f64,
    w: Option<&[Interval]>,
    c: &mut Vec<Interval>,
    ch: &mut Vec<bool>,
) -> Result<Enclosure, Option<(DomainKind, Vec<Interval>)>> {
    let seg = Interval::new(0.0, h).ok_or(None)?;
    let fx = field(tape, x, c, ch).map_err(|k| Some((k, x.to_vec())))?;
    let mut e = plus_segment_w(x, seg, &fx, w);
    let mut undefined = None;
    for _ in 0..6 {
        if !finite(&e) {
            break;
        }
        // Inflated: a tenth of the width, and a little absolutely (a component that does not
        // move must still lie in the interior).
        let trial: Vec<Interval> = e
            .iter()
            .map(|v| *v + Interval::symmetric(0.1 * v.width() + 1e-12 * (1.0 + v.mag())))
            .collect();
        let f = match field(tape, &trial, c, ch) {
            Ok(f) => f,
            Err(k) => {
                undefined = Some((k, trial));
                break;
            }
        };
        let image = plus_segment_w(x, seg, &f, w);
        if finite(&image) && strictly_inside(&image, &trial) {
            // f over the smaller box, for the speed and the first-order step.
            let f_in = field(tape, &image, c, ch).unwrap_or(f);
            return Ok((image, f_in));
        }
        e = image;
    }
    Err(undefined)
}

/// The interval Jacobian of f over a box, where the caller has one (`None` where it has no
/// enclosure there).
pub type JacobianFn<'a> = &'a (dyn Fn(&[Interval]) -> Option<IMatrix> + Sync);

/// μ∞ of every matrix of an interval matrix, rounded up: max_i (sup J_ii + Σ_{j≠i} sup |J_ij|),
/// the logarithmic norm of the ∞-norm (`None` if not finite).
fn log_norm_inf(j: &IMatrix) -> Option<f64> {
    let mut mu = f64::NEG_INFINITY;
    for i in 0..j.rows() {
        let row = (0..j.cols())
            .filter(|&k| k != i)
            .fold(Interval::point(j.get(i, i).hi()), |acc, k| {
                acc + Interval::point(j.get(i, k).mag())
            });
        mu = mu.max(row.hi());
    }
    mu.is_finite().then_some(mu)
}

/// The Taylor polynomial of degree K over the box `x`: Σ_{j≤K} x_[j](x)·h^j (`Err` where the
/// coefficients have no enclosure).
fn taylor_polynomial(
    tape: &Tape,
    x: &[Interval],
    h: Interval,
    order: usize,
    c: &mut Vec<Interval>,
    ch: &mut Vec<bool>,
) -> Result<Vec<Interval>, DomainKind> {
    tape.coefficients(x, order, c, ch).map_err(|f| f.kind)?;
    let w = order + 1;
    Ok((0..x.len())
        .map(|i| {
            (0..order)
                .rev()
                .fold(c[i * w + order], |acc, j| acc * h + c[i * w + j])
        })
        .collect())
}

/// Σ_{1≤j≤K} x_[j]·s^j per component, from the Taylor coefficients `c` of a box (K = `order`,
/// as [`taylor_polynomial`] leaves them): the undisturbed increment x(t_k + s) − x(t_k) up to
/// the remainder, for every start in the box.
fn increments(c: &[Interval], n: usize, order: usize, s: Interval) -> Vec<Interval> {
    if order == 0 {
        // The polynomial is its constant term: no increment (the remainder holds it all).
        return vec![Interval::ZERO; n];
    }
    let w = order + 1;
    (0..n)
        .map(|i| {
            (1..order)
                .rev()
                .fold(c[i * w + order], |acc, j| acc * s + c[i * w + j])
                * s
        })
        .collect()
}

/// The Lagrange remainder of a step over the a-priori enclosure `e`: x_[K+1](e)·h^{K+1}.
fn remainder(
    tape: &Tape,
    e: &[Interval],
    h: Interval,
    order: usize,
    c: &mut Vec<Interval>,
    ch: &mut Vec<bool>,
) -> Result<Vec<Interval>, DomainKind> {
    tape.coefficients(e, order + 1, c, ch).map_err(|f| f.kind)?;
    let hk = h.powi(order as u32 + 1);
    Ok((0..e.len())
        .map(|i| c[i * (order + 2) + order + 1] * hk)
        .collect())
}

/// (e^{μh} − 1)/μ, rounded up (h at μ = 0): with D⁺‖e‖∞ ≤ μ‖e‖∞ + ‖w‖∞ and e(0) = 0, a
/// disturbed trajectory is within sup ‖w‖∞ times this of the undisturbed one after h (`None`
/// if not finite).
fn drift_factor(mu: f64, h: f64) -> Option<f64> {
    if mu == 0.0 {
        return Some(h);
    }
    let m = Interval::point(mu);
    let v = ((m * Interval::point(h)).exp() - Interval::ONE) / m;
    v.hi().is_finite().then(|| v.hi().max(0.0))
}

/// ‖v‖₂ over a box, rounded up (∞ if not finite).
fn norm_hi(v: &[Interval]) -> f64 {
    v.iter()
        .fold(Interval::ZERO, |acc, x| acc + x.abs().square())
        .sqrt()
        .map(|r| r.hi())
        .filter(|r| r.is_finite())
        .unwrap_or(f64::INFINITY)
}

/// One period in `steps` steps; `Err((true, ..))` asks for smaller steps, `Err((false, ..))`
/// is final.
fn attempt(
    tape: &Tape,
    jacobian: Option<JacobianFn<'_>>,
    w: Option<&[Interval]>,
    start: &[Interval],
    tau: f64,
    steps: usize,
    order: usize,
) -> Result<Tube, (bool, TubeFailure)> {
    let n = start.len();
    // τ/2^s is exact: the steps add up to τ.
    let h = tau / steps as f64;
    let hi = Interval::point(h);
    let seg = Interval::new(0.0, h).unwrap_or(Interval::ENTIRE);
    // With a disturbance the a-priori enclosures hold the undisturbed trajectories too (W ∪ {0}):
    // the Taylor step from X is the undisturbed one, and the log-norm bound compares the two.
    let w0: Option<Vec<Interval>> = w.map(|w| w.iter().map(|v| v.hull(Interval::ZERO)).collect());
    let w_mag = w.map_or(0.0, |w| w.iter().map(|v| v.mag()).fold(0.0, f64::max));
    let (mut c, mut ch) = (Vec::new(), Vec::new());
    let mut x = start.to_vec();
    let mut hull = start.to_vec();
    let mut speed = vec![0.0f64; n];
    // x(t_k) − x(0) ∈ Σ_{j<k} h·(f(E'_j) + W), for every start (module doc, item 4).
    let mut moved = vec![Interval::ZERO; n];
    let mut excursion: f64 = 0.0;
    let scale = start.iter().map(|v| v.width()).fold(1.0, f64::max);
    for _ in 0..steps {
        let (e, fe) = match a_priori(tape, &x, h, w0.as_deref(), &mut c, &mut ch) {
            Ok(v) => v,
            Err(None) => return Err((true, TubeFailure::Unbounded { at: x })),
            Err(Some((kind, at))) => return Err((true, TubeFailure::Undefined { kind, at })),
        };
        // The velocity of a (disturbed) trajectory over the step.
        let velocity = plus_w(&fe, w);
        for i in 0..n {
            hull[i] = hull[i].hull(e[i]);
            speed[i] = speed[i].max(fe[i].mag());
        }
        let mu = jacobian.and_then(|j| j(&e)).as_ref().and_then(log_norm_inf);
        // How far a disturbed trajectory drifts from the undisturbed one over the step (∞-norm);
        // 0 without a disturbance, unknown without a log-norm bound.
        let drift = if w_mag > 0.0 {
            mu.and_then(|m| drift_factor(m, h))
                .map(|f| (Interval::point(w_mag) * f).hi())
                .filter(|d| d.is_finite())
        } else {
            Some(0.0)
        };
        let first_order: Vec<Interval> =
            x.iter().zip(&velocity).map(|(&a, &b)| a + hi * b).collect();
        // The Taylor step (grown by the drift), or the first-order one where the coefficients
        // have no enclosure or the drift no bound.
        let rem = remainder(tape, &e, hi, order, &mut c, &mut ch);
        let step = |poly: Vec<Interval>, rem: &[Interval], grow: f64| -> Vec<Interval> {
            poly.iter()
                .zip(rem)
                .map(|(p, r)| {
                    let v = *p + *r;
                    if grow > 0.0 {
                        v + Interval::symmetric(grow)
                    } else {
                        v
                    }
                })
                .collect()
        };
        let poly = taylor_polynomial(tape, &x, hi, order, &mut c, &mut ch);
        // The excursion (module doc, item 4): x(t) − x(0) = (x(t_k) − x(0)) + (x(t) − x(t_k)),
        // the second term the undisturbed increment from X (the Taylor polynomial without its
        // constant term, from the coefficients just computed over X, and the remainder) plus the
        // drift, or the first-order integral h·(f(E') + W); both taken where both hold.
        let first_within: Vec<Interval> = (0..n).map(|i| moved[i] + seg * velocity[i]).collect();
        let first_end: Vec<Interval> = (0..n).map(|i| moved[i] + hi * velocity[i]).collect();
        let (within, end) = match (&rem, &poly, drift) {
            (Ok(r), Ok(_), Some(d)) => {
                let grow = Interval::symmetric(d);
                let within = increments(&c, n, order, seg);
                let end = increments(&c, n, order, hi);
                let tight = |m: Interval, inc: Interval, r: Interval, f: Interval| {
                    let v = m + inc + r + grow;
                    v.intersect(f).unwrap_or(f)
                };
                (
                    (0..n)
                        .map(|i| {
                            tight(
                                moved[i],
                                within[i],
                                r[i].hull(Interval::ZERO),
                                first_within[i],
                            )
                        })
                        .collect::<Vec<_>>(),
                    (0..n)
                        .map(|i| tight(moved[i], end[i], r[i], first_end[i]))
                        .collect(),
                )
            }
            _ => (first_within, first_end),
        };
        let within: Vec<Interval> = within
            .iter()
            .zip(e.iter().zip(start))
            .map(|(v, (a, b))| v.intersect(*a - *b).unwrap_or(*v))
            .collect();
        excursion = excursion.max(norm_hi(&within));
        moved = end;
        let mut next: Vec<Interval> = match (&rem, poly, drift) {
            (Ok(r), Ok(p), Some(d)) if w.is_none() => step(p, r, d),
            (Ok(r), Ok(p), Some(d)) => step(p, r, d)
                .iter()
                .zip(&first_order)
                .map(|(a, b)| a.intersect(*b).unwrap_or(*b))
                .collect(),
            _ => first_order,
        };
        // Against wrapping: the step from the centre z of X (a point: tight), and every other
        // start within e^{μh}·‖y − z‖∞ (+ the drift) of it, μ the logarithmic norm over E'
        // (module doc).
        if let (Ok(rem), Some(mu), Some(d)) = (&rem, mu, drift) {
            let z: Vec<Interval> = x.iter().map(|v| Interval::point(v.mid())).collect();
            let spread = x
                .iter()
                .zip(&z)
                .map(|(v, m)| {
                    super::interval::add_up(v.hi(), -m.lo())
                        .max(super::interval::add_up(m.lo(), -v.lo()))
                })
                .fold(0.0f64, f64::max);
            let growth = (Interval::point(mu) * hi).exp().hi();
            if let Ok(p) = taylor_polynomial(tape, &z, hi, order, &mut c, &mut ch) {
                let centre = step(p, rem, 0.0);
                let reach = Interval::point(spread) * growth;
                let reach = if d > 0.0 {
                    reach + Interval::point(d)
                } else {
                    reach
                };
                let r = Interval::symmetric(reach.hi());
                for i in 0..n {
                    if let Some(v) = next[i].intersect(centre[i] + r) {
                        next[i] = v;
                    }
                }
            }
        }
        x = next
            .iter()
            .zip(&e)
            .map(|(a, b)| a.intersect(*b).unwrap_or(*b))
            .collect();
        if !finite(&x) || x.iter().any(|v| v.width() > GROWTH_LIMIT * scale) {
            return Err((false, TubeFailure::Unbounded { at: x }));
        }
    }
    Ok(Tube {
        hull,
        end: x,
        speed: speed.iter().map(|&s| super::interval::next_up(s)).collect(),
        steps,
        excursion,
    })
}

/// The tube of ẋ = f(x) + w(t) (f compiled to `tape`; w measurable with values in the box
/// `w`, none without one) from every start in `start` over [0, τ]; `jacobian`, where given, the
/// interval Jacobian of f, for the logarithmic-norm bound that keeps the boxes from wrapping
/// and bounds the disturbance's drift (module doc).
pub fn enclose(
    tape: &Tape,
    jacobian: Option<JacobianFn<'_>>,
    w: Option<&[Interval]>,
    start: &[Interval],
    tau: f64,
    options: &TubeOptions,
) -> Result<Tube, TubeFailure> {
    let mut steps = options.first_steps.max(1).next_power_of_two();
    loop {
        match attempt(tape, jacobian, w, start, tau, steps, options.order) {
            Ok(t) => return Ok(t),
            Err((retry, why)) => {
                if !retry || steps >= options.max_steps {
                    return Err(why);
                }
                steps *= 2;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::taylor::TapeBuilder;

    fn iv(a: f64, b: f64) -> Interval {
        Interval::new(a, b).unwrap()
    }

    /// ẋ = −x: the exact tube from [a, b] over [0, τ] is [a·e^{−τ}, b] for 0 < a.
    #[test]
    fn decay_is_enclosed() {
        let mut b = TapeBuilder::new(1);
        let x = 0;
        let f = b.neg(x);
        let tape = b.finish(vec![f]);
        let t = enclose(
            &tape,
            None,
            None,
            &[iv(1.0, 1.1)],
            0.5,
            &TubeOptions::default(),
        )
        .unwrap();
        let (lo, hi) = (1.0 * (-0.5f64).exp(), 1.1);
        assert!(t.hull[0].lo() <= lo && t.hull[0].hi() >= hi);
        assert!(t.end[0].lo() <= lo && t.end[0].hi() >= 1.1 * (-0.5f64).exp());
        // The direct method's wrapping, measured: the end box's width grows as e^{+τ} where the
        // exact one shrinks as e^{−τ} (0.165 against 0.061); the tube's lower end is off by
        // about that and h·width per step (0.552 against 0.607). Bounded here so that a looser
        // enclosure fails.
        assert!(t.end[0].width() < 1.01 * 0.1 * 0.5f64.exp(), "{:?}", t.end);
        assert!(t.hull[0].lo() > 0.55, "{:?}", t.hull);
    }

    /// With the Jacobian the box shrinks as the exact one does (μ∞ = −1): the end box within a
    /// few percent of e^{−τ}·0.1, where the direct method alone gave e^{+τ}·0.1.
    #[test]
    fn the_log_norm_bound_undoes_the_wrapping() {
        let mut b = TapeBuilder::new(1);
        let f = b.neg(0);
        let tape = b.finish(vec![f]);
        let j = |_: &[Interval]| Some(IMatrix::from_fn(1, 1, |_, _| Interval::point(-1.0)));
        let t = enclose(
            &tape,
            Some(&j),
            None,
            &[iv(1.0, 1.1)],
            0.5,
            &TubeOptions::default(),
        )
        .unwrap();
        let exact = (1.0 * (-0.5f64).exp(), 1.1 * (-0.5f64).exp());
        assert!(
            t.end[0].lo() <= exact.0 && t.end[0].hi() >= exact.1,
            "{:?}",
            t.end
        );
        assert!(t.end[0].width() < 1.05 * (exact.1 - exact.0), "{:?}", t.end);
    }

    /// ẋ = −x + w(t), |w| ≤ a: the exact reachable set at τ from [1, 1.1] is
    /// [e^{−τ} − a(1 − e^{−τ}), 1.1e^{−τ} + a(1 − e^{−τ})] (w ≡ ∓a), and the farthest any
    /// trajectory moves within [0, τ] is (1.1 + a)(1 − e^{−τ}). Enclosed, and tight: the end box
    /// within 5 % of the exact width, the excursion within 5 % of the exact one; without the
    /// Jacobian (first-order steps only) still enclosed. A box W without 0 (a bias) too.
    #[test]
    fn a_disturbance_is_enclosed_and_tight() {
        let mut b = TapeBuilder::new(1);
        let f = b.neg(0);
        let tape = b.finish(vec![f]);
        let j = |_: &[Interval]| Some(IMatrix::from_fn(1, 1, |_, _| Interval::point(-1.0)));
        let (a, tau) = (0.1, 0.5f64);
        let w = [iv(-a, a)];
        let decay = (-tau).exp();
        let exact = (decay - a * (1.0 - decay), 1.1 * decay + a * (1.0 - decay));
        let moved = (1.1 + a) * (1.0 - decay);
        let t = enclose(
            &tape,
            Some(&j),
            Some(&w),
            &[iv(1.0, 1.1)],
            tau,
            &TubeOptions::default(),
        )
        .unwrap();
        assert!(
            t.end[0].lo() <= exact.0 && t.end[0].hi() >= exact.1,
            "{:?}",
            t.end
        );
        assert!(t.end[0].width() < 1.05 * (exact.1 - exact.0), "{:?}", t.end);
        assert!(
            t.excursion >= moved && t.excursion < 1.05 * moved,
            "{} against {moved}",
            t.excursion
        );
        let plain = enclose(
            &tape,
            None,
            Some(&w),
            &[iv(1.0, 1.1)],
            tau,
            &Default::default(),
        )
        .unwrap();
        assert!(plain.end[0].lo() <= exact.0 && plain.end[0].hi() >= exact.1);
        // A bias w ∈ [0.2, 0.3]: x(τ) ∈ [e^{−τ} + 0.2(1 − e^{−τ}), 1.1e^{−τ} + 0.3(1 − e^{−τ})].
        // Enclosed as it is (the drift bound takes sup|w| = 0.3: 1.6 times the exact width), and
        // tight with the box's centre moved into the field, ẋ = (−x + 0.25) + w̃, |w̃| ≤ 0.05:
        // what the callers do (`certify::nonlinear`).
        let exact = (
            decay + 0.2 * (1.0 - decay),
            1.1 * decay + 0.3 * (1.0 - decay),
        );
        let t = enclose(
            &tape,
            Some(&j),
            Some(&[iv(0.2, 0.3)]),
            &[iv(1.0, 1.1)],
            tau,
            &Default::default(),
        )
        .unwrap();
        assert!(
            t.end[0].lo() <= exact.0 && t.end[0].hi() >= exact.1,
            "{:?}",
            t.end
        );
        let mut b = TapeBuilder::new(1);
        let f = b.neg(0);
        let k = b.constant(0.25);
        let f = b.add(f, k);
        let shifted = b.finish(vec![f]);
        let t = enclose(
            &shifted,
            Some(&j),
            Some(&[iv(-0.05, 0.05)]),
            &[iv(1.0, 1.1)],
            tau,
            &Default::default(),
        )
        .unwrap();
        assert!(
            t.end[0].lo() <= exact.0 && t.end[0].hi() >= exact.1,
            "{:?}",
            t.end
        );
        assert!(t.end[0].width() < 1.05 * (exact.1 - exact.0), "{:?}", t.end);
    }

    /// Without a disturbance the excursion of ẋ = −x from [1, 1.1] over τ is 1.1(1 − e^{−τ}).
    #[test]
    fn the_excursion_is_the_integral_of_the_speed() {
        let mut b = TapeBuilder::new(1);
        let f = b.neg(0);
        let tape = b.finish(vec![f]);
        let t = enclose(&tape, None, None, &[iv(1.0, 1.1)], 0.5, &Default::default()).unwrap();
        let moved = 1.1 * (1.0 - (-0.5f64).exp());
        assert!(
            t.excursion >= moved && t.excursion < 1.05 * moved,
            "{} against {moved}",
            t.excursion
        );
    }

    /// ẋ = x²: from x₀ = 1 the solution 1/(1 − t) blows up at t = 1.
    #[test]
    fn blow_up_is_refused() {
        let mut b = TapeBuilder::new(1);
        let f = b.mul(0, 0);
        let tape = b.finish(vec![f]);
        assert!(matches!(
            enclose(
                &tape,
                None,
                None,
                &[iv(1.0, 1.0)],
                1.5,
                &TubeOptions::default()
            ),
            Err(TubeFailure::Unbounded { .. })
        ));
        // Before the blow-up it is enclosed: x(0.5) = 2.
        let t = enclose(
            &tape,
            None,
            None,
            &[iv(1.0, 1.0)],
            0.5,
            &TubeOptions::default(),
        )
        .unwrap();
        assert!(
            t.end[0].contains(2.0) && t.end[0].width() < 1e-3,
            "{:?}",
            t.end
        );
    }
}
