//! `swc verify SPEC CTRL`: an independent check that a controller file does what it claims for
//! its spec, without the abstraction or synthesis code.
//!
//! First every header field of the file (lattice, η, ε, τs, dwell, names, problem) must be the
//! spec's ([`header_mismatch`]; the CLI refuses the file otherwise, for `simulate` too). Then the
//! posts are recomputed from the spec with nalgebra's matrix–vector product (not the
//! abstraction's unrolled loops), successors are found by scanning a box of lattice points around
//! each post, and the claims are checked state by state:
//!
//! - safety: every winning state is in safe ∖ avoid, and each allowed mode keeps it winning —
//!   all its successors winning (`adversarial`) or one (`choice`);
//! - reach-avoid: every allowed mode of a non-target winning state decreases steps-to-target
//!   (all successors, or one), and winning states are exactly those with finite steps;
//! - reach-and-stay: the same outside the states with 0 steps (the goal); those are in the
//!   target, and each allowed mode there keeps the state in the goal (all successors, or one) —
//!   so from a winning state the target is reached within its steps and never left after;
//! - recurrence: 0 steps exactly at the winning target states, each allowed mode there leads
//!   to winning states, elsewhere it decreases the steps — so the target is visited again
//!   within 1 + the largest steps of a winning state, for ever;
//! - with dwell time, the product's successors (q', p', i') of Sec. 4.2.
//!
//! Nonlinear modes: every post the controller relies on (from a lattice point where a winning
//! state allows an action whose flow is that mode) is recomputed by an adaptive Dormand–Prince
//! integrator ([`crate::numerics::ode`]) and must agree with the abstraction's Taylor post
//! within e (plus 10⁻⁹ relative for the reference's own error); the successors are then found
//! around the Taylor post, the one e is proven for.
//!
//! The points are checked in parallel, in batches of 64 consecutive points, each point with all
//! its states (every current mode and counter with dwell) and each mode's post computed once;
//! the results are combined in point order, so the first failure reported is the same for any
//! thread count. The reference posts of a batch's points are integrated together (one shared
//! step sequence, the field evaluated for all at once: 26 % less time on the SCOTS pendulum),
//! each accepted by its own estimate as a lone one would be, else integrated again alone.
//!
//! Floating point: a lattice point whose distance to the post is within 10⁻⁹ of a cell of η is
//! *borderline* — the abstraction may have counted it either way, and either is sound (eq. 4.4
//! holds for every point within η + e of the exact post). Borderline points are not required:
//! "all winning" is checked on the points surely inside (distance ≤ η − 10⁻⁹·h). "Some winning"
//! (`choice`) may only use points that are related for sure: within η of this module's own post,
//! hence within η + e of the exact one (e bounds the error of any evaluation of Φq + ψ) — never
//! points out to η + 10⁻⁹·h, which the theorem's margin e does not cover.

use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use crate::vocab::Semantics;

/// The first claim that does not hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// The symbolic state (lattice indices, current mode, counter).
    pub indices: Vec<i64>,
    pub mode: usize,
    pub counter: usize,
    pub what: String,
}

/// What was checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Verified {
    pub winning_states: usize,
    pub actions_checked: usize,
    /// Successors within 10⁻⁹ of a cell of the η boundary: never required; used (`choice`) only
    /// when within η of this module's post.
    pub borderline: usize,
    /// Reach-avoid: the largest steps-to-target of a winning state, the bound on the periods to
    /// arrival that the checked progress property implies.
    pub steps_bound: Option<u32>,
    /// With nonlinear modes: the posts compared with the reference integration, and the
    /// largest difference (∞-norm) seen, against the certified e.
    pub posts_compared: usize,
    pub post_deviation: f64,
    /// With a disturbance: per mode, this module's own estimate of d_p (`robust_terms`).
    pub disturbance_estimates: Vec<Option<f64>>,
}

/// The slack allowed on top of e when a Taylor post is compared with the reference
/// integration ([`crate::numerics::ode`]): 10⁻⁹·(1 + ‖x‖∞), room for the reference's own error.
use rayon::prelude::*;

const REFERENCE_SLACK: f64 = 1e-9;
/// The reference's first local tolerance (relative), and the tightest it is taken to.
const REFERENCE_TOL: f64 = 1e-11;
const REFERENCE_TOL_MIN: f64 = 1e-15;

/// The reference post of mode `m` from `x`: integrated at [`REFERENCE_TOL`], and again 100×
/// tighter while the integrator's own error estimate exceeds a tenth of `slack` — so that a
/// difference beyond e + slack is the Taylor post's, not the reference's. (On specs/pendulum.sw
/// the reference takes about ten steps per period at 10⁻¹¹, and its largest estimate over the
/// 1.2·10⁶ posts is 6.7 % of the slack, so none is redone; the fixed 10⁻¹³ used before cost 1.6×
/// the steps for no change a comparison could see: on a 1 000-term pendulum the largest
/// difference is 2.17306·10⁻⁹ against 2.17480·10⁻⁹ at 10⁻¹³, with e = 1.6·10⁻⁷.)
fn reference(
    m: &crate::certify::ModeCertificate,
    x: &[f64],
    tau: f64,
    slack: f64,
) -> Option<Vec<f64>> {
    reference_from(m, x, tau, slack, REFERENCE_TOL)
}

/// [`reference`] starting at the tolerance `tol`.
fn reference_from(
    m: &crate::certify::ModeCertificate,
    x: &[f64],
    tau: f64,
    slack: f64,
    mut tol: f64,
) -> Option<Vec<f64>> {
    loop {
        let (y, estimate) = m.integrate(x, tau, tol)?;
        if estimate <= slack / 10.0 || tol <= REFERENCE_TOL_MIN {
            return Some(y);
        }
        tol /= 100.0;
    }
}

/// The slack of a post's comparison: 10⁻⁹·(1 + the largest |coordinate| of x and the post).
fn slack_of(x: &[f64], taylor: &[f64]) -> f64 {
    REFERENCE_SLACK * (1.0 + x.iter().chain(taylor).fold(0.0f64, |a, v| a.max(v.abs())))
}

/// A nonlinear mode's Taylor post from a lattice point, and its reference post (`None`: the
/// reference integration failed).
type Checked = (Vec<f64>, Option<Vec<f64>>);

/// Points whose references are integrated together ([`references`]).
const BATCH: usize = 64;

/// The reference posts of mode `p` from the points `xs` (each with its Taylor post, for the
/// slack): integrated as one batch at [`REFERENCE_TOL`] with a shared step sequence, and each
/// point whose own estimate exceeds a tenth of its slack — the acceptance rule of [`reference`]
/// — integrated again alone at the next tolerances; every point alone if the batch fails.
fn references(
    c: &Certified,
    p: usize,
    xs: &[Vec<f64>],
    taylors: &[Vec<f64>],
) -> Vec<Option<Vec<f64>>> {
    let m = &c.modes[p];
    let n = xs.first().map_or(0, Vec::len);
    let slacks: Vec<f64> = xs
        .iter()
        .zip(taylors)
        .map(|(x, t)| slack_of(x, t))
        .collect();
    let flat: Vec<f64> = xs.iter().flatten().copied().collect();
    match m.integrate_batch(&flat, n, c.tau_s, REFERENCE_TOL) {
        Some((ys, estimates)) => (0..xs.len())
            .map(|b| {
                if estimates[b] <= slacks[b] / 10.0 {
                    Some(ys[b * n..(b + 1) * n].to_vec())
                } else {
                    reference_from(m, &xs[b], c.tau_s, slacks[b], REFERENCE_TOL / 100.0)
                }
            })
            .collect(),
        None => (0..xs.len())
            .map(|b| reference(m, &xs[b], c.tau_s, slacks[b]))
            .collect(),
    }
}

/// A nonlinear mode's Taylor post `taylor` from `x` against the adaptive reference integrator
/// (`reference`, computed here if not given): they must agree within e + 10⁻⁹·(1 + ‖x‖∞).
/// Returns the difference (∞-norm) or why not.
fn compare_post(
    c: &Certified,
    ctl: &Controller,
    p: usize,
    x: &[f64],
    taylor: &[f64],
    reference_post: Option<Option<Vec<f64>>>,
) -> Result<f64, String> {
    let slack = slack_of(x, taylor);
    let r = reference_post.unwrap_or_else(|| reference(&c.modes[p], x, c.tau_s, slack));
    let d = match r {
        Some(r) => r
            .iter()
            .zip(taylor)
            .map(|(a, b)| (a - b).abs())
            .fold(
                0.0f64,
                |a, v| if v.is_nan() { f64::INFINITY } else { a.max(v) },
            ),
        None => f64::INFINITY,
    };
    if d.is_nan() || d > c.flow_error + slack {
        return Err(format!(
            "the post of mode {} differs from an independent integration by {d:e}, more than e = {:e}",
            ctl.mode_names[p], c.flow_error
        ));
    }
    Ok(d)
}

/// The first field of the controller file that differs from what the spec gives, as "field:
/// file value, spec value" — `None` if every one agrees. The spec hash says which spec the file
/// claims to be for; this says whether its contents are that spec's: the lattice (spacing,
/// corner, shape), η, ε, τs, the dwell time, the names, and the problem (a safety controller
/// carrying a reach-avoid spec's hash is not that spec's controller). Floats are compared bit
/// for bit: they were copied from the spec's check, not recomputed.
pub fn header_mismatch(c: &Certified, ctl: &Controller) -> Option<String> {
    let s = &c.system;
    let differ = |field: &str, file: String, spec: String| {
        Some(format!(
            "{field} is {file} in the file, {spec} for the spec"
        ))
    };
    let states: Vec<String> = s.states.iter().map(|v| v.name.clone()).collect();
    let modes: Vec<String> = s.modes.iter().map(|m| m.name.clone()).collect();
    let problem = s.problem;
    let floats = [
        ("the lattice spacing", ctl.spacing, c.lattice.spacing),
        ("η", ctl.eta, c.eta),
        ("ε", ctl.epsilon, c.epsilon),
        ("τs", ctl.tau_s, c.tau_s),
    ];
    if ctl.system != s.name {
        return differ("the system name", ctl.system.clone(), s.name.clone());
    }
    if ctl.state_names != states {
        return differ(
            "the state variables",
            ctl.state_names.join(", "),
            states.join(", "),
        );
    }
    if ctl.mode_names != modes {
        return differ("the modes", ctl.mode_names.join(", "), modes.join(", "));
    }
    for (field, file, spec) in floats {
        if file.to_bits() != spec.to_bits() {
            return differ(field, format!("{file:e}"), format!("{spec:e}"));
        }
    }
    if ctl.lo != c.lattice.lo || ctl.shape != c.lattice.shape() {
        return differ(
            "the lattice",
            format!("corner {:?}, shape {:?}", ctl.lo, ctl.shape),
            format!("corner {:?}, shape {:?}", c.lattice.lo, c.lattice.shape()),
        );
    }
    if ctl.dwell_steps.map(u64::from) != c.dwell_steps {
        let periods = |n: Option<u64>| match n {
            None => "none".to_string(),
            Some(n) => format!("{n} periods"),
        };
        return differ(
            "the dwell time N",
            periods(ctl.dwell_steps.map(u64::from)),
            periods(c.dwell_steps),
        );
    }
    if ctl.problem != problem || ctl.steps.is_some() != (problem != Problem::Safety) {
        return differ(
            "the problem",
            ctl.problem.name().into(),
            problem.name().into(),
        );
    }
    None
}

/// Checks `ctl` against the spec `c` it claims to be for (the caller checks the spec hash and
/// [`header_mismatch`]).
/// The semantics is the controller's own.
pub fn verify(c: &Certified, ctl: &Controller) -> Result<Verified, Failure> {
    verify_with(c, ctl, &crate::progress::Meter::default())
}

/// [`verify`], counting the lattice points checked on `meter` (phase "points", for the CLI's
/// progress bar on a terminal).
pub fn verify_with(
    c: &Certified,
    ctl: &Controller,
    meter: &crate::progress::Meter,
) -> Result<Verified, Failure> {
    let disturbance_estimates = robust_terms(c)?;
    let semantics = ctl.semantics;
    let n = ctl.dimension();
    let h = ctl.spacing;
    let points = ctl.points();
    let m = ctl.modes();
    let dwell = ctl.dwell_steps.map(|d| d as usize);
    let layers = dwell.unwrap_or(1);
    let tol = 1e-9 * h;
    let indices = |q: usize| ctl.indices(q);
    let flat = |k: &[i64]| ctl.flat_index(k);
    let in_safe =
        |k: &[i64]| c.safe.iter().any(|b| b.contains(k)) && !c.avoid.iter().any(|b| b.contains(k));
    let in_target = |k: &[i64]| {
        c.reach
            .as_ref()
            .is_some_and(|r| r.iter().any(|b| b.contains(k)))
    };
    let state = |q: usize, p: usize, i: usize| ctl.state_index(q, p, i);
    let steps = ctl.steps.as_ref();

    let nonlinear: Vec<bool> = c.modes.iter().map(|m| m.affine().is_none()).collect();
    // One lattice point: every state there (each current mode and counter with dwell), every
    // allowed action. The post of each mode that flows is computed once per point and, for a
    // nonlinear mode, compared with the reference integration where some winning state uses it
    // (the controller relies on no other post).
    let empty = || Verified {
        winning_states: 0,
        actions_checked: 0,
        borderline: 0,
        steps_bound: steps.map(|_| 0),
        posts_compared: 0,
        post_deviation: 0.0,
        disturbance_estimates: Vec::new(),
    };
    meter.start("points", points as u64);
    // The nonlinear modes whose posts from point q the controller relies on: the modes that
    // flow under an allowed action of a winning state there (the action itself, or with dwell
    // the current mode).
    let nonlinear_set = nonlinear
        .iter()
        .enumerate()
        .fold(0u64, |a, (p, &nl)| if nl { a | 1 << p } else { a });
    let relied_on = |q: usize| -> u64 {
        let mut set = 0u64;
        for p in 0..(if dwell.is_some() { m } else { 1 }) {
            for i in 0..layers {
                let w = ctl.allowed.word(state(q, p, i));
                set |= match dwell {
                    None => w,
                    Some(_) if w != 0 => 1 << p,
                    Some(_) => 0,
                };
            }
        }
        set & nonlinear_set
    };
    // Per point of a batch and mode: the Taylor post and its reference, computed for the
    // batch's points together (`references`).
    type Posts = Vec<Vec<Option<Checked>>>;
    let batch_posts = |lo: usize, hi: usize| -> Posts {
        let mut out: Posts = vec![vec![None; m]; hi - lo];
        if !nonlinear.iter().any(|&nl| nl) {
            return out;
        }
        let needed: Vec<u64> = (lo..hi).map(relied_on).collect();
        for p in (0..m).filter(|&p| nonlinear[p]) {
            let qs: Vec<usize> = (lo..hi).filter(|&q| needed[q - lo] >> p & 1 == 1).collect();
            if qs.is_empty() {
                continue;
            }
            let xs: Vec<Vec<f64>> = qs
                .iter()
                .map(|&q| indices(q).iter().map(|&k| k as f64 * h).collect())
                .collect();
            let taylors: Vec<Vec<f64>> = xs.iter().map(|x| c.modes[p].post(x)).collect();
            let refs = references(c, p, &xs, &taylors);
            for ((q, t), r) in qs.into_iter().zip(taylors).zip(refs) {
                out[q - lo][p] = Some((t, r));
            }
        }
        out
    };
    let check_point = |q: usize, pre: &mut [Option<Checked>]| -> Result<Verified, Failure> {
        // Counted in blocks (one atomic add per 1 024 points, not per point).
        if q % 1024 == 1023 {
            meter.add(1024);
        }
        let mut report = empty();
        // Most points of a large lattice hold no winning state: nothing is allocated for them
        // (the indices and the point are made at the first winning state).
        let mut point: Option<(Vec<i64>, Vec<f64>)> = None;
        let mut posts: Vec<Option<Vec<f64>>> = Vec::new();
        for p in 0..(if dwell.is_some() { m } else { 1 }) {
            for i in 0..layers {
                let s = state(q, p, i);
                if !ctl.is_winning(s) {
                    if let Some(st) = steps {
                        if st[s] != UNREACHABLE {
                            return Err(failure(
                                indices(q),
                                p,
                                i,
                                "steps-to-target given for a losing state",
                            ));
                        }
                    }
                    continue;
                }
                report.winning_states += 1;
                let (k, x) = point.get_or_insert_with(|| {
                    let k = indices(q);
                    let x = k.iter().map(|&k| k as f64 * h).collect();
                    (k, x)
                });
                let (k, x) = (&*k, &*x);
                if !in_safe(k) {
                    return Err(failure(
                        k.clone(),
                        p,
                        i,
                        "a winning state outside safe ∖ avoid",
                    ));
                }
                let my_steps = steps.map(|st| st[s]);
                if my_steps == Some(UNREACHABLE) {
                    return Err(failure(
                        k.clone(),
                        p,
                        i,
                        "a winning state without steps-to-target",
                    ));
                }
                if let (Some(b), Some(k)) = (report.steps_bound.as_mut(), my_steps) {
                    *b = (*b).max(k);
                }
                let target = in_target(k);
                let at_goal = my_steps == Some(0);
                match ctl.problem {
                    Problem::ReachAvoid | Problem::Recurrence if at_goal != target => {
                        return Err(failure(
                            k.clone(),
                            p,
                            i,
                            "steps-to-target 0 exactly on the target",
                        ));
                    }
                    Problem::ReachStay if at_goal && !target => {
                        return Err(failure(
                            k.clone(),
                            p,
                            i,
                            "a state with 0 steps outside the target",
                        ));
                    }
                    _ => {}
                }
                for a in 0..m {
                    if !ctl.is_allowed(s, a) {
                        continue;
                    }
                    // The mode that flows, and the successor's discrete part (Sec. 4.2).
                    let (flow_mode, next_mode, next_i) = match dwell {
                        None => (a, 0, 0),
                        Some(d) => {
                            if i < d - 1 && a != p {
                                return Err(failure(
                                    k.clone(),
                                    p,
                                    i,
                                    "a switch before the dwell time",
                                ));
                            }
                            let i2 = if a == p { (i + 1).min(d - 1) } else { 0 };
                            (p, a, i2)
                        }
                    };
                    report.actions_checked += 1;
                    if posts.is_empty() {
                        posts.resize(m, None);
                    }
                    if posts[flow_mode].is_none() {
                        // A nonlinear mode's post and reference come from the batch (computed
                        // here alone if the batch did not see this point's need).
                        let (post, reference) = match pre[flow_mode].take() {
                            Some((t, r)) => (t, Some(r)),
                            None => (c.modes[flow_mode].post(x), None),
                        };
                        if nonlinear[flow_mode] {
                            let d = compare_post(c, ctl, flow_mode, x, &post, reference)
                                .map_err(|why| failure(k.clone(), flow_mode, 0, &why))?;
                            report.posts_compared += 1;
                            report.post_deviation = report.post_deviation.max(d);
                        }
                        posts[flow_mode] = Some(post);
                    }
                    let Some(post) = &posts[flow_mode] else {
                        unreachable!("the post was computed above")
                    };
                    // The lattice points within η + tol of the post (pruned per axis: as many
                    // candidates as the ball holds, not a box around it; only those of the
                    // lattice, the others are not states).
                    let (mut any, mut all, mut any_inside) = (false, true, false);
                    let within = Some((ctl.lo.as_slice(), ctl.shape.as_slice()));
                    crate::lattice::for_each_candidate_in(post, h, c.eta + tol, within, |cand| {
                        let d = (0..n)
                            .map(|j| (post[j] - cand[j] as f64 * h).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        if d <= c.eta + tol {
                            // Related for sure: within η of this post (hence η + e of the exact).
                            let related = d <= c.eta;
                            if let Some(q2) = flat(cand) {
                                let t = state(q2, next_mode, next_i);
                                // What the successor must be: closer to the goal; at the goal,
                                // still in it (reach-and-stay) or winning (recurrence).
                                let good = match (ctl.problem, steps, my_steps) {
                                    (_, Some(st), Some(k)) if k > 0 => st[t] < k,
                                    (Problem::ReachStay, Some(st), _) => st[t] == 0,
                                    _ => ctl.is_winning(t),
                                };
                                let sure = d <= c.eta - tol;
                                if sure {
                                    any_inside = true;
                                    all &= good;
                                } else {
                                    report.borderline += 1;
                                }
                                any |= good && related;
                            }
                        }
                    });
                    if at_goal && ctl.problem == Problem::ReachAvoid {
                        continue; // at the target every admissible action is allowed
                    }
                    let ok = match semantics {
                        Semantics::Adversarial => all && (any_inside || any),
                        Semantics::Choice => any,
                    };
                    if !ok {
                        return Err(failure(
                            k.clone(),
                            p,
                            i,
                            &format!(
                                "mode {} is allowed, but {}",
                                ctl.mode_names[a],
                                match (semantics, ctl.problem, at_goal) {
                                    (Semantics::Adversarial, Problem::ReachStay, true) =>
                                        "one of its successors leaves the target's invariant part",
                                    (Semantics::Choice, Problem::ReachStay, true) =>
                                        "none of its successors stays in the target's invariant part",
                                    (Semantics::Adversarial, Problem::Safety, _)
                                    | (Semantics::Adversarial, Problem::Recurrence, true) =>
                                        "one of its successors is not winning",
                                    (Semantics::Choice, Problem::Safety, _)
                                    | (Semantics::Choice, Problem::Recurrence, true) =>
                                        "none of its successors is winning",
                                    (Semantics::Adversarial, Problem::ReachAvoid, _) =>
                                        "one of its successors is not closer to the target",
                                    (Semantics::Choice, Problem::ReachAvoid, _) =>
                                        "none of its successors is closer to the target",
                                    (Semantics::Adversarial, _, _) =>
                                        "one of its successors is not closer to its goal",
                                    (Semantics::Choice, _, _) =>
                                        "none of its successors is closer to its goal",
                                }
                            ),
                        ));
                    }
                }
            }
        }
        Ok(report)
    };
    // Combined in the order of the points (rayon's reduce keeps it, and each batch folds its
    // points in order; the combination is associative): the first failure in that order is the
    // one reported, for any thread count.
    let combine = |a: Result<Verified, Failure>, b: Result<Verified, Failure>| {
        let (a, b) = (a?, b?);
        Ok(Verified {
            winning_states: a.winning_states + b.winning_states,
            actions_checked: a.actions_checked + b.actions_checked,
            borderline: a.borderline + b.borderline,
            steps_bound: match (a.steps_bound, b.steps_bound) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, _) => x,
            },
            posts_compared: a.posts_compared + b.posts_compared,
            post_deviation: a.post_deviation.max(b.post_deviation),
            disturbance_estimates: Vec::new(),
        })
    };
    (0..points.div_ceil(BATCH))
        .into_par_iter()
        .map(|b| {
            let (lo, hi) = (b * BATCH, ((b + 1) * BATCH).min(points));
            let mut pre = batch_posts(lo, hi);
            let mut acc = Ok(empty());
            for q in lo..hi {
                acc = combine(acc, check_point(q, &mut pre[q - lo]));
                if acc.is_err() {
                    break;
                }
            }
            acc
        })
        .reduce(|| Ok(empty()), combine)
        .map(|v| Verified {
            disturbance_estimates,
            ..v
        })
}

/// Pieces of [0, τs] for the independent estimate of d_p.
const DISTURBANCE_NODES: usize = 256;

/// The disturbance and measurement terms, recomputed apart from `certify::robust`: per mode
/// with a disturbance box, d̂_p ≈ ∫₀^τs max over W's vertices of ‖e^{Aσ}w‖_{M_p} dσ by the
/// midpoint rule on 256 pieces, in floats (nalgebra's exponential, the M-norm through its
/// Cholesky factor); certify's proven d_p must not be below it (10⁻⁶ relative for the
/// quadrature), and the robust conditions must hold with the estimates:
/// γ(η + e) + max d̂_p ≤ c·α(ε) (c the factor of eq. 4.1 or 4.3 without α/γ) and
/// ᾱ(max(η + e, h√n/2) + ‖z‖) ≤ α(ε), each to 10⁻⁹ relative.
fn robust_terms(c: &Certified) -> Result<Vec<Option<f64>>, Failure> {
    let Some(r) = &c.robust else {
        return Ok(vec![None; c.modes.len()]);
    };
    let fail = |mode: usize, what: String| Failure {
        indices: Vec::new(),
        mode,
        counter: 0,
        what,
    };
    let tau = c.tau_s;
    let mut estimates = Vec::with_capacity(c.modes.len());
    let mut largest: f64 = 0.0;
    for (p, (mode, spec)) in c.modes.iter().zip(&c.system.modes).enumerate() {
        let Some(w) = &spec.disturbance else {
            estimates.push(None);
            continue;
        };
        let m = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }].m;
        let Some(chol) = nalgebra::Cholesky::new(m.clone()) else {
            return Err(fail(
                p,
                "the certificate matrix is not positive definite".into(),
            ));
        };
        let lt = chol.l().transpose();
        let n = w.lo.len();
        let wide: Vec<usize> = (0..n).filter(|&j| w.lo[j] < w.hi[j]).collect();
        // max over W's vertices of ‖E w‖_M (up to 12 wide axes, as certify); beyond, the
        // triangle inequality from the centre, as certify too (an upper estimate then).
        let sup = |e: &nalgebra::DMatrix<f64>| -> f64 {
            if wide.len() > 12 {
                let centre = nalgebra::DVector::from_fn(n, |j, _| (w.lo[j] + w.hi[j]) / 2.0);
                let mut total = (&lt * (e * centre)).norm();
                for &j in &wide {
                    total += (w.hi[j] - w.lo[j]) / 2.0 * (&lt * e.column(j)).norm();
                }
                return total;
            }
            let mut best: f64 = 0.0;
            for corner in 0u64..(1u64 << wide.len()) {
                let mut v = nalgebra::DVector::from_column_slice(&w.lo);
                for (bit, &j) in wide.iter().enumerate() {
                    if corner >> bit & 1 == 1 {
                        v[j] = w.hi[j];
                    }
                }
                best = best.max((&lt * (e * v)).norm());
            }
            best
        };
        let total = match mode.affine() {
            Some((a, _, _)) => {
                let zero = nalgebra::DVector::zeros(n);
                let piece = tau / DISTURBANCE_NODES as f64;
                (0..DISTURBANCE_NODES)
                    .map(|k| {
                        let e =
                            crate::numerics::flow::affine_flow(a, &zero, piece * (k as f64 + 0.5))
                                .phi;
                        sup(&e) * piece
                    })
                    .sum::<f64>()
            }
            // A nonlinear mode: the δ-GAS bound (1 − e^{−κ_p τs})/κ_p · sup ‖w‖_M, in floats.
            None => {
                let k = mode.kappa;
                -(-k * tau).exp_m1() / k * sup(&nalgebra::DMatrix::identity(n, n))
            }
        };
        let certified = r.effect[p].unwrap_or(f64::INFINITY);
        if total > certified * (1.0 + 1e-6) {
            return Err(fail(
                p,
                format!(
                    "the disturbance's effect over a period is about {total:e} here, above the {certified:e} certified"
                ),
            ));
        }
        largest = largest.max(total);
        estimates.push(Some(total));
    }
    // The conditions, in floats with these estimates.
    let k = c.kappa;
    let mut factor = -(-k * tau).exp_m1();
    if let Some(td) = c.tau_d {
        factor *= (1.0 / c.mu - (-k * td).exp()) / -(-k * td).exp_m1();
    }
    let tol = 1.0 + 1e-9;
    let step = c.gamma * (c.eta + c.flow_error) + largest;
    let room = factor * c.alpha_lower * c.epsilon * tol;
    if step > room {
        return Err(fail(
            r.effect_mode,
            format!("the robust condition fails: γ(η + e) + d = {step:e} > {room:e}"),
        ));
    }
    let n = c.system.dimension() as f64;
    let z = c
        .system
        .measurement
        .as_ref()
        .map_or(0.0, |z| z.z.iter().map(|v| v * v).sum::<f64>().sqrt());
    let start =
        c.alpha_upper * ((c.eta + c.flow_error).max(c.lattice.spacing * n.sqrt() / 2.0) + z);
    if start > c.alpha_lower * c.epsilon * tol {
        return Err(fail(
            0,
            format!(
                "the initial relation fails with the measurement error: ᾱ(η + e + ‖z‖) = {start:e} > α(ε) = {:e}",
                c.alpha_lower * c.epsilon
            ),
        ));
    }
    Ok(estimates)
}

fn failure(indices: Vec<i64>, mode: usize, counter: usize, what: &str) -> Failure {
    Failure {
        indices,
        mode,
        counter,
        what: what.to_string(),
    }
}
