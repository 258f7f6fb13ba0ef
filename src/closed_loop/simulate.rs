//! The closed loop on the real dynamics: the symbolic controller refined for the plant by
//! *tracking* (DESIGN.md, "From the symbolic controller to the plant"; the paper cites Tabuada
//! 2008 for this step).
//!
//! The loop keeps a symbolic state next to the plant's. It starts at the lattice point nearest
//! x₀ (then ‖x₀ − q₀‖ ≤ η and V(x₀, q₀) ≤ ᾱ(η) ≤ α(ε)). Each period it applies a mode allowed at
//! the symbolic state, flows the plant exactly (x' = Φx + ψ), and moves the symbolic state to a
//! winning successor — every successor of (q, p) is related to x' (eq. 4.4), so the one nearest
//! x' is chosen. Re-quantizing x alone would not be sound for this abstraction.
//!
//! With a target "winning" is not enough: the symbolic state moves only to successors with
//! strictly fewer steps to the goal (nearest x' among those), so it arrives within the start's
//! steps (docs/theory.md, "Progress in the closed loop"). At the goal: reach-avoid stops, the
//! objective met; reach-and-stay moves only to successors still in the goal (the target's
//! invariant part), so the plant never leaves the target ⊕ ε again; recurrence moves to any
//! winning successor, and the next visit follows within that successor's steps + 1. Not
//! arriving by the bound, or a goal sample with the plant outside the target ⊕ ε, is a
//! [`Violation`].
//!
//! At every sampling instant the loop checks what the theorems promise: ‖x − q‖ ≤ ε, x in the
//! safe points' hull inflated by ε, x outside each avoid box deflated by ε, and (with dwell time)
//! no switch before N periods in a mode; at the dense points between instants (if asked for),
//! the same sets with ε + δ, δ the proven excursion bound ([`crate::closed_loop::excursion`]). A broken
//! promise is a [`Violation`], never silent.

use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
pub use crate::closed_loop::disturbed::{Disturbance, Perturbation};
use crate::closed_loop::disturbed::{DisturbedPlant, SplitMix};

/// How to pick among the allowed modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// Keep the current mode whenever it is allowed (the paper's Fig. 4); else the first allowed.
    Lazy,
    /// The allowed mode with the smallest index, every period.
    First,
}

/// One sampling instant of the closed loop.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    pub k: usize,
    /// The plant's state.
    pub x: Vec<f64>,
    /// The symbolic state's lattice point.
    pub q: Vec<f64>,
    /// The mode applied during the period that starts here.
    pub mode: usize,
    /// Periods since the last switch (saturating at N − 1 with dwell time).
    pub counter: usize,
    /// ‖x − q‖.
    pub distance: f64,
}

/// A broken guarantee (a bug, or a controller that does not belong to the spec).
#[derive(Clone, Debug, PartialEq)]
pub enum Violation {
    /// ‖x − q‖ > ε at sample k.
    Distance { k: usize, distance: f64 },
    /// The plant left the guaranteed safe set at sample k.
    LeftSafe { k: usize },
    /// The plant entered a guaranteed avoided box at sample k.
    EnteredAvoid { k: usize },
    /// Dense output only: between samples, at time t, the plant left the safe set inflated by
    /// ε + δ or entered an avoid box deflated by ε + δ (δ the proven excursion bound).
    Between { t: f64 },
    /// `guarantee plant`: at time t (a sampling instant or a dense point) the plant was outside
    /// the safe boxes or inside an avoid box as written.
    OutsideWritten { t: f64, at_sample: bool },
    /// A switch at sample k after fewer than N periods in the mode.
    Dwell { k: usize, periods: usize },
    /// No allowed mode, or no winning successor (for reach-avoid: none closer to the target),
    /// at sample k.
    Stuck { k: usize },
    /// The symbolic state was not at its goal by period `bound`, which the controller's
    /// steps promise (the start's steps; for recurrence, after a visit, the successor's + 1).
    NotReached { bound: usize },
    /// At sample k the symbolic state was at its goal but the plant was outside the target
    /// inflated by ε.
    OutsideTarget { k: usize },
}

impl std::fmt::Display for Violation {
    /// What broke, in words (the periods are sampling instants k·τs).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Violation::Distance { k, distance } => write!(
                f,
                "at period {k} the plant was {} from the symbolic state, more than ε",
                crate::numfmt::num(*distance)
            ),
            Violation::LeftSafe { k } => {
                write!(f, "at period {k} the plant left the guaranteed safe set")
            }
            Violation::EnteredAvoid { k } => {
                write!(
                    f,
                    "at period {k} the plant entered a guaranteed avoided box"
                )
            }
            Violation::Between { t } => write!(
                f,
                "at time {} (between two samples) the plant left what holds at every time",
                crate::numfmt::num(*t)
            ),
            Violation::OutsideWritten { t, at_sample } => write!(
                f,
                "at time {} ({}) the plant was outside the safe boxes or inside an avoid box as written, which `guarantee plant` promises at every time",
                crate::numfmt::num(*t),
                if *at_sample {
                    "a sampling instant"
                } else {
                    "between two samples"
                }
            ),
            Violation::Dwell { k, periods } => write!(
                f,
                "at period {k} the mode switched after {periods} periods, before the dwell time"
            ),
            Violation::Stuck { k } => write!(
                f,
                "at period {k} the controller had no allowed mode with a winning successor"
            ),
            Violation::NotReached { bound } => write!(
                f,
                "the target was not reached by period {bound}, the bound the controller promises"
            ),
            Violation::OutsideTarget { k } => write!(
                f,
                "at period {k} the symbolic state was in the target but the plant was not within ε of it"
            ),
        }
    }
}

/// Why a simulation could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum StartError {
    /// x₀ has the wrong number of coordinates.
    Dimension { expected: usize, found: usize },
    /// x₀'s nearest lattice point is outside the controller's domain.
    OutsideDomain,
    /// x₀'s nearest lattice point is not winning (for the requested mode).
    NotWinning,
    /// The requested mode does not exist.
    NoSuchMode(usize),
}

/// The winning start nearest to `x0` (Euclidean distance to the lattice point): its coordinates
/// (rounded to 10 decimals, which name the same lattice point) and mode — of `mode0` if given,
/// else the first winning one there. What `swc simulate` suggests when a start is refused.
/// `None` if nothing is winning.
pub fn nearest_winning_start(
    ctl: &Controller,
    x0: &[f64],
    mode0: Option<usize>,
) -> Option<(Vec<f64>, usize)> {
    let h = ctl.spacing;
    let modes: Vec<usize> = match mode0 {
        Some(p) if p < ctl.modes() => vec![p],
        Some(_) => return None,
        None => (0..ctl.modes()).collect(),
    };
    let mut best: Option<(f64, usize, usize)> = None;
    for q in 0..ctl.points() {
        let Some(&p) = modes
            .iter()
            .find(|&&p| ctl.is_winning(ctl.state_index(q, p, 0)))
        else {
            continue;
        };
        let d: f64 = ctl
            .indices(q)
            .iter()
            .zip(x0)
            .map(|(&k, &x)| (k as f64 * h - x).powi(2))
            .sum();
        if best.is_none_or(|(b, _, _)| d < b) {
            best = Some((d, q, p));
        }
    }
    best.map(|(_, q, p)| {
        let x = ctl
            .indices(q)
            .iter()
            .map(|&k| ((k as f64 * h) * 1e10).round() / 1e10)
            .collect();
        (x, p)
    })
}

/// The result: every sample, and the first violation if any.
#[derive(Clone, Debug)]
pub struct Trajectory {
    pub samples: Vec<Sample>,
    /// Dense output between the samples (for plots): (time, plant state, mode), exact affine
    /// flow over τs / substeps; empty unless asked for.
    pub dense: Vec<(f64, Vec<f64>, usize)>,
    pub violation: Option<Violation>,
    /// With a target: the first sample at which the symbolic state was at its goal (0 steps:
    /// the target; for reach-and-stay its invariant part). Reach-avoid stops there.
    pub reached: Option<usize>,
    /// With a target: the start's steps, the promised bound on the period of arrival.
    pub bound: Option<usize>,
    /// The samples at the goal (reach-and-stay: every one from `reached` on; recurrence: the
    /// visits).
    pub visits: Vec<usize>,
    /// Recurrence: the largest number of periods between two visits that the controller
    /// promises (1 + its largest steps).
    pub gap_bound: Option<usize>,
    /// Samples and dense points at which the plant was outside the safe boxes as written or
    /// inside an avoid box as written, and the first such time: under the paper's meaning of
    /// the boxes (`guarantee lattice`) not promised, so a warning; with `guarantee plant` a
    /// [`Violation`] instead.
    pub outside_written: usize,
    pub first_outside_written: Option<f64>,
}

impl Trajectory {
    /// The largest number of periods between two consecutive visits.
    pub fn largest_gap(&self) -> Option<usize> {
        self.visits.windows(2).map(|w| w[1] - w[0]).max()
    }
}

/// The plant over one sampling period: the state after τs in mode `p` from `x`.
pub type Plant<'a> = &'a dyn Fn(usize, &[f64]) -> Vec<f64>;

/// The plant's state after time `t` in mode `p` from `x`: the exact affine flow (matrix
/// exponential), or for a nonlinear mode the adaptive reference integrator ([`crate::numerics::ode`],
/// local error 10⁻¹² relative), independent of the abstraction's Taylor posts. NaN if it fails.
pub fn plant_flow(c: &Certified, p: usize, x: &[f64], t: f64) -> Vec<f64> {
    let m = &c.modes[p];
    match m.affine() {
        Some(_) if t == c.tau_s => m.post(x),
        Some((a, b, _)) => crate::numerics::flow::affine_flow(a, b, t)
            .apply(x)
            .iter()
            .copied()
            .collect(),
        None => m
            .integrate(x, t, 1e-12)
            .map(|(y, _)| y)
            .unwrap_or_else(|| vec![f64::NAN; x.len()]),
    }
}

/// Runs the closed loop for `steps` periods from `x0`, starting in `mode0` (or the first mode
/// whose initial symbolic state wins).
pub fn simulate(
    c: &Certified,
    ctl: &Controller,
    x0: &[f64],
    mode0: Option<usize>,
    steps: usize,
    policy: Policy,
) -> Result<Trajectory, StartError> {
    simulate_dense(c, ctl, x0, mode0, steps, policy, 1)
}

/// [`simulate`] with `substeps − 1` points of dense output inside every period (the plant's
/// exact flow over τs/substeps; the samples and decisions are the same).
pub fn simulate_dense(
    c: &Certified,
    ctl: &Controller,
    x0: &[f64],
    mode0: Option<usize>,
    steps: usize,
    policy: Policy,
    substeps: usize,
) -> Result<Trajectory, StartError> {
    simulate_perturbed(
        c,
        ctl,
        x0,
        mode0,
        steps,
        policy,
        substeps,
        Perturbation::default(),
    )
}

/// [`simulate_dense`] under a disturbance and measurement noise (issue 30): the plant of a mode
/// with a `disturbance` box flows with w from `perturbation`, and the controller sees the
/// measured state (x plus noise in the `measurement error` box) where it reads the plant: the
/// nearest lattice point at the start and the successor nearest the measurement. Every
/// guarantee is checked on the true plant state.
#[allow(clippy::too_many_arguments)]
pub fn simulate_perturbed(
    c: &Certified,
    ctl: &Controller,
    x0: &[f64],
    mode0: Option<usize>,
    steps: usize,
    policy: Policy,
    substeps: usize,
    perturbation: Perturbation,
) -> Result<Trajectory, StartError> {
    let exact = |p: usize, x: &[f64]| -> Vec<f64> { plant_flow(c, p, x, c.tau_s) };
    closed_loop(
        c,
        ctl,
        x0,
        (mode0, steps, policy, substeps),
        perturbation,
        &exact,
    )
}

/// [`simulate`] with the plant integrated by `plant` (e.g. an integrator independent of the
/// abstraction's flow, in tests); the symbolic side is unchanged.
pub fn simulate_plant(
    c: &Certified,
    ctl: &Controller,
    x0: &[f64],
    mode0: Option<usize>,
    steps: usize,
    policy: Policy,
    plant: Plant,
) -> Result<Trajectory, StartError> {
    closed_loop(
        c,
        ctl,
        x0,
        (mode0, steps, policy, 1),
        Perturbation::default(),
        plant,
    )
}

/// The initial mode, periods, policy and dense points per period of a run.
type RunShape = (Option<usize>, usize, Policy, usize);

fn closed_loop(
    c: &Certified,
    ctl: &Controller,
    x0: &[f64],
    (mode0, steps, policy, substeps): RunShape,
    perturbation: Perturbation,
    plant: Plant,
) -> Result<Trajectory, StartError> {
    let substeps = substeps.max(1);
    let plant_meaning = c.system.guarantee == crate::vocab::Guarantee::Plant;
    // The boxes as written (the domain when there is no `safe`), read in place.
    let written_safe = c
        .system
        .safe
        .as_deref()
        .unwrap_or(std::slice::from_ref(&c.system.domain));
    let in_box = |x: &[f64], b: &crate::model::BoxSet| {
        (0..x.len()).all(|i| b.lo[i] <= x[i] && x[i] <= b.hi[i])
    };
    let breaks_written = |x: &[f64]| {
        !written_safe.iter().any(|b| in_box(x, b)) || c.system.avoid.iter().any(|b| in_box(x, b))
    };
    let mut outside_written = 0usize;
    let mut first_outside_written = None;
    // Two streams from the seed: the disturbance's and the noise's, so that one does not shift
    // the other when the dense points change.
    let mut rng = SplitMix(perturbation.seed);
    let mut noise_rng = SplitMix(perturbation.seed ^ 0x6A09_E667_F3BC_C908);
    let disturbed = DisturbedPlant::new(c, perturbation.disturbance, substeps);
    let noise = c
        .system
        .measurement
        .as_ref()
        .filter(|_| perturbation.noise)
        .map(|z| z.z.clone());
    // What the controller reads: the plant's state plus measurement noise.
    let mut measure = |x: &[f64]| -> Vec<f64> {
        match &noise {
            None => x.to_vec(),
            Some(z) => x
                .iter()
                .zip(z)
                .map(|(&v, &zi)| v + noise_rng.uniform(-zi, zi))
                .collect(),
        }
    };
    let sub_tau = c.tau_s / substeps as f64;
    let mut dense = Vec::new();
    let n = ctl.dimension();
    if x0.len() != n {
        return Err(StartError::Dimension {
            expected: n,
            found: x0.len(),
        });
    }
    let h = ctl.spacing;
    let index_of = |k: &[i64]| ctl.flat_index(k);
    let coords = |k: &[i64]| -> Vec<f64> { k.iter().map(|&k| k as f64 * h).collect() };
    let dwell = ctl.dwell_steps.map(|d| d as usize);
    let last = dwell.map_or(0, |d| d - 1);
    let state = |q: usize, p: usize, i: usize| ctl.state_index(q, p, i);

    // Start: the lattice point nearest the measured state, in a winning initial state.
    let k0: Vec<i64> = measure(x0).iter().map(|x| (x / h).round() as i64).collect();
    let q0 = index_of(&k0).ok_or(StartError::OutsideDomain)?;
    let mode0 = match mode0 {
        Some(p) if p >= ctl.modes() => return Err(StartError::NoSuchMode(p)),
        Some(p) => {
            if !ctl.is_winning(state(q0, p, 0)) {
                return Err(StartError::NotWinning);
            }
            p
        }
        None => (0..ctl.modes())
            .find(|&p| ctl.is_winning(state(q0, p, 0)))
            .ok_or(StartError::NotWinning)?,
    };

    let guarantees = crate::closed_loop::guarantee::guarantees(c);
    let eps = c.epsilon * (1.0 + 1e-9);
    let inside =
        |x: &[f64], (lo, hi): &(Vec<f64>, Vec<f64>)| (0..n).all(|i| lo[i] <= x[i] && x[i] <= hi[i]);
    // Reach-avoid: steps-to-target per symbolic state; the loop moves only to successors with
    // fewer steps, so it arrives within the start's steps (docs/theory.md, "Progress in the
    // closed loop").
    let to_target = ctl.steps.as_deref();
    let bound = to_target.map(|st| st[state(q0, mode0, 0)] as usize);
    let gap_bound = match (ctl.problem, to_target) {
        (Problem::Recurrence, Some(st)) => st
            .iter()
            .filter(|&&k| k != UNREACHABLE)
            .max()
            .map(|&k| k as usize + 1),
        _ => None,
    };
    // The period by which the symbolic state must be at its goal next.
    let mut deadline = bound;
    let mut visits = Vec::new();

    let mut x = x0.to_vec();
    let mut k = k0;
    let mut q = q0;
    let mut p = mode0;
    let mut i = 0usize;
    let mut periods_in_mode = 0usize;
    // Grown as the run goes (a run that stops early, or a huge `steps`, reserves nothing).
    let mut samples = Vec::with_capacity(steps.saturating_add(1).min(1 << 16));
    let mut violation = None;
    let mut reached = None;
    // Without dwell time the action is the mode of this period; with it, the mode of the next
    // period (the flow uses the current one), as in Sec. 4.2.
    let mut current = p;
    for step in 0..=steps {
        let qx = coords(&k);
        let distance = x
            .iter()
            .zip(&qx)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let s = state(q, p, i);
        let at_goal = to_target.is_some_and(|st| st[s] == 0);
        // Reach-avoid is over at the goal; the other objectives go on.
        let arrived = at_goal && ctl.problem == Problem::ReachAvoid;
        // The mode for this period and the successor's discrete part.
        let choose = |allowed: &dyn Fn(usize) -> bool, keep: usize| -> Option<usize> {
            match policy {
                Policy::Lazy if allowed(keep) => Some(keep),
                _ => (0..ctl.modes()).find(|&m| allowed(m)),
            }
        };
        let (flow_mode, next_mode) = match dwell {
            // At the target the objective is met: no further mode is chosen (the sample records
            // the mode of the last period).
            _ if arrived => (p, p),
            None => match choose(&|m| ctl.is_allowed(s, m), current) {
                Some(m) => (m, m),
                None => {
                    violation.get_or_insert(Violation::Stuck { k: step });
                    break;
                }
            },
            Some(_) => match choose(&|m| ctl.is_allowed(s, m), p) {
                Some(m) => (p, m),
                None => {
                    violation.get_or_insert(Violation::Stuck { k: step });
                    break;
                }
            },
        };
        samples.push(Sample {
            k: step,
            x: x.clone(),
            q: qx.clone(),
            mode: flow_mode,
            counter: i,
            distance,
        });
        if distance > eps {
            violation = Some(Violation::Distance { k: step, distance });
            break;
        }
        if breaks_written(&x) {
            outside_written += 1;
            first_outside_written.get_or_insert(step as f64 * c.tau_s);
            if plant_meaning {
                violation = Some(Violation::OutsideWritten {
                    t: step as f64 * c.tau_s,
                    at_sample: true,
                });
                break;
            }
        }
        if !guarantees.stays_in.iter().any(|b| inside(&x, b)) {
            violation = Some(Violation::LeftSafe { k: step });
            break;
        }
        if guarantees.avoids.iter().flatten().any(|b| inside(&x, b)) {
            violation = Some(Violation::EnteredAvoid { k: step });
            break;
        }
        if at_goal {
            reached.get_or_insert(step);
            visits.push(step);
            if !guarantees.reaches.iter().flatten().any(|b| inside(&x, b)) {
                violation = Some(Violation::OutsideTarget { k: step });
                break;
            }
            deadline = None;
        } else if let Some(d) = deadline {
            if step >= d {
                violation = Some(Violation::NotReached { bound: d });
                break;
            }
        }
        if arrived {
            break;
        }
        if step == steps {
            break;
        }
        // Dwell time on the applied signal: a switch needs N periods in the mode.
        if flow_mode != current {
            if let Some(d) = dwell {
                if periods_in_mode < d {
                    violation = Some(Violation::Dwell {
                        k: step,
                        periods: periods_in_mode,
                    });
                    break;
                }
            }
            periods_in_mode = 0;
        }
        current = flow_mode;
        periods_in_mode += 1;

        // The plant, exactly (disturbed, where the mode has a disturbance and the run asks for
        // one); the symbolic state, to the winning successor nearest the measured plant.
        let b = &guarantees.between;
        // Outside what holds at every time, or (with `guarantee plant`, where it is promised)
        // outside the boxes as written; the latter is counted either way.
        let mut outside_between = |y: &[f64], t: f64| -> Option<Violation> {
            let written = breaks_written(y);
            if written {
                outside_written += 1;
                first_outside_written.get_or_insert(t);
            }
            if plant_meaning && written {
                Some(Violation::OutsideWritten {
                    t,
                    at_sample: false,
                })
            } else if b.excursion.is_finite()
                && (!b.stays_in.iter().any(|bx| inside(y, bx))
                    || b.avoids.iter().flatten().any(|bx| inside(y, bx)))
            {
                Some(Violation::Between { t })
            } else {
                None
            }
        };
        let disturbed_period = disturbed
            .as_ref()
            .and_then(|d| d.period(c, flow_mode, &x, &qx, substeps, &mut rng));
        let x2 = if let Some((x2, points)) = disturbed_period {
            for (j, y) in points.into_iter().enumerate() {
                let t = (step as f64 + (j + 1) as f64 / substeps as f64) * c.tau_s;
                if let Some(v) = outside_between(&y, t) {
                    violation.get_or_insert(v);
                }
                dense.push((t, y, flow_mode));
            }
            x2
        } else {
            plant(flow_mode, &x)
        };
        if substeps > 1 && disturbed_period_none(&disturbed, flow_mode) {
            let mut y = x.clone();
            for j in 1..substeps {
                y = plant_flow(c, flow_mode, &y, sub_tau);
                let t = (step as f64 + j as f64 / substeps as f64) * c.tau_s;
                if let Some(v) = outside_between(&y, t) {
                    violation.get_or_insert(v);
                }
                dense.push((t, y.clone(), flow_mode));
            }
        }
        let measured = measure(&x2);
        let post: Vec<f64> = c.modes[flow_mode].post(&qx);
        let i2 = match dwell {
            None => 0,
            Some(_) if next_mode == p => (i + 1).min(last),
            Some(_) => 0,
        };
        let mut best: Option<(f64, Vec<i64>, usize)> = None;
        let ranges: Vec<(i64, i64)> = post
            .iter()
            // The abstraction's candidate box (widened as there), so the successors are exactly
            // the abstraction's.
            .map(|y| {
                (
                    ((y - c.eta) / h - 1e-9).ceil() as i64,
                    ((y + c.eta) / h + 1e-9).floor() as i64,
                )
            })
            .collect();
        // The candidates within η of the post, pruned per axis (in 16-D a box scan is 4¹⁶), in
        // the box's odometer order, so the nearest is the one the box scan found.
        let within = Some((ctl.lo.as_slice(), ctl.shape.as_slice()));
        crate::lattice::for_each_candidate_in(&post, h, c.eta, within, |cand| {
            if (0..n).any(|j| cand[j] < ranges[j].0 || cand[j] > ranges[j].1) {
                return;
            }
            let d2: f64 = (0..n).map(|j| (post[j] - cand[j] as f64 * h).powi(2)).sum();
            if d2 <= c.eta * c.eta {
                if let Some(q2) = index_of(cand) {
                    let t = state(q2, next_mode, i2);
                    // Closer to the goal; at it, still in it (reach-and-stay) or anywhere winning.
                    let progress = to_target.is_none_or(|st| match (st[s], ctl.problem) {
                        (0, Problem::ReachStay) => st[t] == 0,
                        (0, _) => true,
                        (k, _) => st[t] < k,
                    });
                    if progress && ctl.is_winning(t) {
                        let dx: f64 = (0..n)
                            .map(|j| (measured[j] - cand[j] as f64 * h).powi(2))
                            .sum();
                        if best.as_ref().is_none_or(|b| dx < b.0) {
                            best = Some((dx, cand.to_vec(), q2));
                        }
                    }
                }
            }
        });
        let Some((_, k2, q2)) = best else {
            violation = Some(Violation::Stuck { k: step + 1 });
            break;
        };
        if let (true, Some(st)) = (at_goal, to_target) {
            // After a visit the next one is due within the successor's steps + 1.
            deadline = Some(step + 1 + st[state(q2, next_mode, i2)] as usize);
        }
        x = x2;
        k = k2;
        q = q2;
        p = next_mode;
        i = i2;
    }
    // (A run of at least `deadline` periods that did not arrive was caught in the loop: the
    // steps decrease every period, so arrival by the deadline is part of the guarantee.)
    Ok(Trajectory {
        samples,
        dense,
        violation,
        reached,
        bound,
        visits,
        gap_bound,
        outside_written,
        first_outside_written,
    })
}

/// Whether mode `p` flows undisturbed in this run (its dense points then come from the exact
/// flow, not from the disturbed pieces).
fn disturbed_period_none(d: &Option<DisturbedPlant>, p: usize) -> bool {
    d.as_ref().is_none_or(|d| !d.disturbs(p))
}

/// The trajectory as CSV: a header, then one row per sample.
pub fn csv(t: &Trajectory, state_names: &[String], mode_names: &[String], tau_s: f64) -> String {
    let mut o = String::from("t");
    for s in state_names {
        o.push_str(&format!(",{s}"));
    }
    for s in state_names {
        o.push_str(&format!(",q_{s}"));
    }
    o.push_str(",mode,counter,distance,sample\n");
    let mut dense = t.dense.iter().peekable();
    for s in &t.samples {
        let time = s.k as f64 * tau_s;
        o.push_str(&format!("{time}"));
        for v in s.x.iter().chain(&s.q) {
            o.push_str(&format!(",{v:?}"));
        }
        o.push_str(&format!(
            ",{},{},{:?},1\n",
            crate::numfmt::csv_field(&mode_names[s.mode]),
            s.counter,
            s.distance
        ));
        // Dense points of the period that starts here: no symbolic state, empty columns.
        while let Some((td, x, m)) = dense.next_if(|d| d.0 < time + tau_s * (1.0 - 1e-9)) {
            o.push_str(&format!("{td}"));
            for v in x {
                o.push_str(&format!(",{v:?}"));
            }
            o.push_str(&",".repeat(state_names.len()));
            o.push_str(&format!(
                ",{},,,0\n",
                crate::numfmt::csv_field(&mode_names[*m])
            ));
        }
    }
    o
}

/// Reads a trajectory written by [`csv`] back (for `swc plot --trajectory`).
pub fn parse_csv(
    text: &str,
    state_names: &[String],
    mode_names: &[String],
) -> Result<Vec<Sample>, String> {
    let n = state_names.len();
    let mut lines = text.lines();
    let header = lines.next().ok_or("the trajectory file is empty")?;
    let cols: Vec<&str> = header.split(',').collect();
    if cols.len() != 2 * n + 5
        || cols[0] != "t"
        || cols[1..=n] != state_names.iter().map(String::as_str).collect::<Vec<_>>()[..]
    {
        return Err(format!(
            "the trajectory's header `{}` does not match this controller's states ({})",
            crate::diag::excerpt(header),
            state_names.join(", ")
        ));
    }
    let mut out = Vec::new();
    for (k, line) in lines.enumerate() {
        let f = crate::numfmt::csv_split(line);
        let f: Vec<&str> = f.iter().map(String::as_str).collect();
        if f.len() != 2 * n + 5 {
            return Err(format!("line {}: expected {} columns", k + 2, 2 * n + 5));
        }
        let is_sample = f[2 * n + 4].trim() == "1";
        let num = |s: &str| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    format!(
                        "line {}: `{}` is not a finite number",
                        k + 2,
                        crate::diag::excerpt(s)
                    )
                })
        };
        let x = (1..=n).map(|i| num(f[i])).collect::<Result<Vec<_>, _>>()?;
        let q = if is_sample {
            (n + 1..=2 * n)
                .map(|i| num(f[i]))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            x.clone()
        };
        let mode = mode_names
            .iter()
            .position(|m| m == f[2 * n + 1])
            .ok_or_else(|| {
                format!(
                    "line {}: unknown mode `{}`",
                    k + 2,
                    crate::diag::excerpt(f[2 * n + 1])
                )
            })?;
        out.push(Sample {
            k,
            x,
            q,
            mode,
            counter: f[2 * n + 2].trim().parse().unwrap_or(0),
            distance: if is_sample { num(f[2 * n + 3])? } else { 0.0 },
        });
    }
    Ok(out)
}
