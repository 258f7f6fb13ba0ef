//! A controller on cells (issue 31) in the loop and under an independent check: `simulate`
//! runs the static cell controller on the real dynamics (an adaptive Dormand–Prince plant,
//! optionally disturbed and measured with noise), checking at every sampling instant that the
//! plant is in the domain, in a winning cell, inside the safe boxes and outside the avoid boxes
//! as written, and with a target that it arrives within the start's steps; `verify` re-checks
//! the controller against the dynamics without the abstraction: for every winning cell and
//! allowed mode, sampled starts in the cell (its corners, its centre and random points, each
//! moved by up to z) integrated adaptively land in cells where the controller's promise
//! continues (winning, or with fewer steps to the goal).

use crate::certify::cover::Covered;
use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use crate::closed_loop::disturbed::SplitMix;
use crate::model::Dynamics;
use crate::numerics::ode;

/// The field of mode p with a constant disturbance `w`, for the reference integrator.
fn field<'a>(c: &'a Covered, p: usize, w: &'a [f64]) -> impl FnMut(&[f64], &mut [f64]) + 'a {
    let mut slots = Vec::new();
    let program = match &c.system.modes[p].dynamics {
        Dynamics::Nonlinear { rhs, .. } => Some(crate::model::program::Program::new(rhs)),
        Dynamics::Affine { .. } => None,
    };
    move |x: &[f64], out: &mut [f64]| {
        match (&c.system.modes[p].dynamics, &program) {
            (Dynamics::Affine { a, b }, _) => {
                for i in 0..x.len() {
                    let mut acc = b[i];
                    for j in 0..x.len() {
                        acc += a[(i, j)] * x[j];
                    }
                    out[i] = acc;
                }
            }
            (_, Some(prog)) => prog.eval_into(x, out, &mut slots),
            _ => unreachable!("a nonlinear mode has its program"),
        }
        for (o, wi) in out.iter_mut().zip(w) {
            *o += wi;
        }
    }
}

/// The integrator's tolerance (per step, relative to 1 + |x|).
const TOL: f64 = 1e-11;

/// One period of mode p from `x`, with w constant on each of `pieces` pieces (drawn by `draw`).
fn period(
    c: &Covered,
    p: usize,
    x: &[f64],
    pieces: usize,
    draw: &mut dyn FnMut(&[f64]) -> Vec<f64>,
) -> Option<Vec<f64>> {
    let mut y = x.to_vec();
    let h = c.tau_s / pieces as f64;
    for _ in 0..pieces {
        let w = draw(&y);
        y = ode::integrate(&mut field(c, p, &w), &y, h, TOL)?.0;
    }
    Some(y)
}

/// Whether `x` is in the closed box.
fn inside(b: &crate::model::BoxSet, x: &[f64]) -> bool {
    (0..x.len()).all(|i| b.lo[i] <= x[i] && x[i] <= b.hi[i])
}

/// What a closed loop on cells found wrong, at which sampling instant.
#[derive(Clone, Debug, PartialEq)]
pub enum CellViolation {
    /// The plant left the domain.
    LeftDomain { t: usize },
    /// The measured state's cell is not winning.
    Losing { t: usize },
    /// The plant is inside an avoid box as written.
    InAvoid { t: usize },
    /// The plant is outside every safe box as written.
    OutsideSafe { t: usize },
    /// The target was not reached within the start's steps.
    Late { steps: u32 },
    /// The plant's integration failed (a value that is not finite).
    Integration { t: usize },
}

/// A closed-loop run on cells.
#[derive(Clone, Debug)]
pub struct CellRun {
    /// The plant's state at each sampling instant, and the mode applied after it.
    pub samples: Vec<Vec<f64>>,
    pub modes: Vec<usize>,
    /// With a target: the period of arrival (in a cell whose steps are 0).
    pub arrived: Option<usize>,
    pub violation: Option<CellViolation>,
}

/// The disturbance of a closed loop on cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellDisturbance {
    /// None: the nominal plant.
    Zero,
    /// w uniform from each mode's box, constant over each of 16 pieces a period.
    Random,
    /// Bang-bang on each piece: per axis the end of the box that pushes the plant away from
    /// the centre of the cell it was measured in at the period's start (a heuristic worst case:
    /// on cells there is no certificate's norm to maximise).
    Worst,
}

/// How the disturbance and the measurement noise are drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturb {
    pub disturbance: CellDisturbance,
    /// x̂ uniform within z of x at every sample.
    pub noise: bool,
    pub seed: u64,
}

/// The closed loop from `x0` for `periods` periods (a reach-avoid run stops at the target).
/// `lazy`: keep the current mode while it is allowed, else the first allowed mode. For a
/// controller without a dwell time (its states are the cells; the CLI refuses one with).
pub fn simulate(
    c: &Covered,
    ctl: &Controller,
    x0: &[f64],
    periods: usize,
    lazy: bool,
    perturb: Perturb,
) -> CellRun {
    let g = ctl.cells.as_ref().expect("a controller on cells");
    let n = x0.len();
    let mut rng = SplitMix(perturb.seed);
    let mut x = x0.to_vec();
    let mut run = CellRun {
        samples: Vec::new(),
        modes: Vec::new(),
        arrived: None,
        violation: None,
    };
    let domain_box = [c.system.domain.clone()];
    let safe = c.system.safe.as_deref().unwrap_or(&domain_box);
    let mut current: Option<usize> = None;
    let mut bound: Option<u32> = None;
    for t in 0..=periods {
        run.samples.push(x.clone());
        let fail = |v| Some(v);
        if !inside(&c.system.domain, &x) {
            run.violation = fail(CellViolation::LeftDomain { t });
            break;
        }
        if c.system.avoid.iter().any(|b| inside(b, &x)) {
            run.violation = fail(CellViolation::InAvoid { t });
            break;
        }
        if !safe.iter().any(|b| inside(b, &x)) {
            run.violation = fail(CellViolation::OutsideSafe { t });
            break;
        }
        let measured: Vec<f64> = (0..n)
            .map(|i| {
                let z = c.measurement[i];
                if perturb.noise && z > 0.0 {
                    x[i] + rng.uniform(-z, z)
                } else {
                    x[i]
                }
            })
            .collect();
        let Some(q) = g.cell_of(&measured).and_then(|k| ctl.flat_index(&k)) else {
            run.violation = fail(CellViolation::Losing { t });
            break;
        };
        if !ctl.is_winning(q) {
            run.violation = fail(CellViolation::Losing { t });
            break;
        }
        if let Some(steps) = &ctl.steps {
            if t == 0 {
                bound = Some(steps[q]);
            }
            if steps[q] == 0 && run.arrived.is_none() {
                run.arrived = Some(t);
                if ctl.problem == Problem::ReachAvoid {
                    break;
                }
            }
        }
        if t == periods {
            break;
        }
        let p = match current {
            Some(p) if lazy && ctl.is_allowed(q, p) => p,
            _ => (0..ctl.modes())
                .find(|&p| ctl.is_allowed(q, p))
                .expect("a winning cell allows a mode"),
        };
        current = Some(p);
        run.modes.push(p);
        let wbox = c.system.modes[p].disturbance.clone();
        let k = ctl.indices(q);
        let centre: Vec<f64> = (0..n).map(|i| g.centre(i, k[i])).collect();
        let mut draw = |y: &[f64]| -> Vec<f64> {
            match (&wbox, perturb.disturbance) {
                (Some(b), CellDisturbance::Random) => {
                    (0..n).map(|i| rng.uniform(b.lo[i], b.hi[i])).collect()
                }
                (Some(b), CellDisturbance::Worst) => (0..n)
                    .map(|i| if y[i] >= centre[i] { b.hi[i] } else { b.lo[i] })
                    .collect(),
                _ => vec![0.0; n],
            }
        };
        match period(c, p, &x, 16, &mut draw) {
            Some(y) => x = y,
            None => {
                run.violation = fail(CellViolation::Integration { t });
                break;
            }
        }
    }
    if run.violation.is_none() {
        if let (Some(b), Problem::ReachAvoid) = (bound, ctl.problem) {
            // Late: arrived after B periods, or not arrived in a run that reached period B
            // (samples at t = 0, …, B).
            let late = match run.arrived {
                Some(t) => t as u32 > b,
                None => run.samples.len() as u32 > b,
            };
            if late && b != UNREACHABLE {
                run.violation = Some(CellViolation::Late { steps: b });
            }
        }
    }
    run
}

/// What `verify` checked on a controller on cells.
#[derive(Clone, Debug, PartialEq)]
pub struct CellVerified {
    pub winning: usize,
    pub actions: usize,
    pub posts: usize,
}

/// The first sampled post `verify` found where the controller's promise does not continue.
#[derive(Clone, Debug, PartialEq)]
pub struct CellFailure {
    pub cell: Vec<i64>,
    pub mode: usize,
    pub start: Vec<f64>,
    pub post: Vec<f64>,
    pub why: &'static str,
}

/// Checks `ctl` against the dynamics of `c`, `random` random starts per (winning cell, allowed
/// mode) besides the centre and the corners (2ⁿ, up to n = 4), each moved by up to z, under
/// the zero disturbance and random constant ones from the box. For a controller without a
/// dwell time (the CLI refuses one with).
///
/// In parallel over fixed blocks of states, each with its own generator (seeded by `seed` and
/// the block), the first failure in state order reported: the same result for any thread count.
pub fn verify(
    c: &Covered,
    ctl: &Controller,
    random: usize,
    seed: u64,
    meter: &crate::progress::Meter,
) -> Result<CellVerified, CellFailure> {
    use rayon::prelude::*;
    const BLOCK: usize = 4096;
    let states = ctl.states();
    meter.start("cells", states as u64);
    let blocks: Vec<Result<CellVerified, CellFailure>> = (0..states.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let range = b * BLOCK..((b + 1) * BLOCK).min(states);
            let len = range.len() as u64;
            let r = verify_block(
                c,
                ctl,
                random,
                seed ^ (b as u64).wrapping_mul(0x9E37_79B9),
                range,
            );
            meter.add(len);
            r
        })
        .collect();
    let mut out = CellVerified {
        winning: 0,
        actions: 0,
        posts: 0,
    };
    for r in blocks {
        let v = r?;
        out.winning += v.winning;
        out.actions += v.actions;
        out.posts += v.posts;
    }
    Ok(out)
}

/// [`verify`] on the states of `range`.
fn verify_block(
    c: &Covered,
    ctl: &Controller,
    random: usize,
    seed: u64,
    range: std::ops::Range<usize>,
) -> Result<CellVerified, CellFailure> {
    let g = ctl.cells.as_ref().expect("a controller on cells");
    let n = g.dimension();
    let mut rng = SplitMix(seed);
    let mut out = CellVerified {
        winning: 0,
        actions: 0,
        posts: 0,
    };
    let corners = if n <= 4 { 1usize << n } else { 0 };
    for q in range {
        if !ctl.is_winning(q) {
            continue;
        }
        out.winning += 1;
        // A reach-avoid run ends at the target: nothing to check from there.
        if ctl.problem == Problem::ReachAvoid && ctl.steps.as_ref().is_some_and(|st| st[q] == 0) {
            continue;
        }
        let k = ctl.indices(q);
        let lo: Vec<f64> = (0..n)
            .map(|i| g.origin[i] + k[i] as f64 * g.widths[i])
            .collect();
        for p in (0..ctl.modes()).filter(|&p| ctl.is_allowed(q, p)) {
            out.actions += 1;
            let wbox = c.system.modes[p].disturbance.clone();
            for s in 0..1 + corners + random {
                let mut x: Vec<f64> = (0..n)
                    .map(|i| {
                        let u = match s {
                            0 => 0.5,
                            s if s <= corners => ((s - 1) >> i & 1) as f64,
                            _ => rng.uniform(0.0, 1.0),
                        };
                        lo[i] + u * g.widths[i]
                    })
                    .collect();
                for (i, xi) in x.iter_mut().enumerate() {
                    let z = c.measurement[i];
                    if z > 0.0 {
                        *xi += rng.uniform(-z, z);
                    }
                }
                let w: Vec<f64> = match &wbox {
                    Some(b) if s % 2 == 1 => {
                        (0..n).map(|i| rng.uniform(b.lo[i], b.hi[i])).collect()
                    }
                    _ => vec![0.0; n],
                };
                let fail = |post: Vec<f64>, why| CellFailure {
                    cell: k.clone(),
                    mode: p,
                    start: x.clone(),
                    post,
                    why,
                };
                let Some(y) = period(c, p, &x, 1, &mut |_| w.clone()) else {
                    return Err(fail(vec![], "the integration failed"));
                };
                out.posts += 1;
                // The successor the controller will see: any cell within z of the post.
                let z = &c.measurement;
                let within = (0..n).all(|i| {
                    let end = g.origin[i] + g.counts[i] as f64 * g.widths[i];
                    y[i] - z[i] >= g.origin[i] && y[i] + z[i] <= end
                });
                if !within {
                    return Err(fail(y, "the post leaves the domain"));
                }
                let Some(cells) = g.meeting(&y, &y, z) else {
                    return Err(fail(y, "the post leaves the domain"));
                };
                let a = ctl.steps.as_ref().map(|st| st[q]);
                let mut t = cells.lo.clone();
                loop {
                    let Some(r) = ctl.flat_index(&t) else {
                        return Err(fail(y, "the post leaves the domain"));
                    };
                    let good = match (a, &ctl.steps) {
                        (Some(a), Some(st)) => match ctl.problem {
                            _ if a > 0 => st[r] < a,
                            Problem::ReachStay => st[r] == 0,
                            _ => ctl.is_winning(r),
                        },
                        _ => ctl.is_winning(r),
                    };
                    if !good {
                        let why = if ctl.steps.is_some() {
                            "a cell the post may be measured in does not bring the plant closer to its goal"
                        } else {
                            "a cell the post may be measured in is not winning"
                        };
                        return Err(fail(y, why));
                    }
                    // Next cell of the box (first axis fastest).
                    let mut i = 0;
                    while i < n {
                        if t[i] < cells.hi[i] {
                            t[i] += 1;
                            break;
                        }
                        t[i] = cells.lo[i];
                        i += 1;
                    }
                    if i == n {
                        break;
                    }
                }
            }
        }
    }
    Ok(out)
}
