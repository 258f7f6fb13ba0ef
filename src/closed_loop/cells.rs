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

/// One period of mode p from `x`, with w constant on each of `pieces` pieces (drawn by `draw`);
/// `visit` sees the state at the end of each piece.
fn period(
    c: &Covered,
    p: usize,
    x: &[f64],
    pieces: usize,
    draw: &mut dyn FnMut(&[f64]) -> Vec<f64>,
    visit: &mut dyn FnMut(&[f64]),
) -> Option<Vec<f64>> {
    let mut y = x.to_vec();
    let h = c.tau_s / pieces as f64;
    for _ in 0..pieces {
        let w = draw(&y);
        y = ode::integrate(&mut field(c, p, &w), &y, h, TOL)?.0;
        visit(&y);
    }
    Some(y)
}

/// Whether `x` is inside a safe box (the domain without `safe`) and outside every avoid box,
/// as written, but for the tolerance `e` per axis (safe boxes grown, avoid boxes shrunk by it:
/// what `guarantee plant` promises between samples, `certify::between`).
fn in_boxes(c: &Covered, x: &[f64], e: &[f64]) -> bool {
    let within = |b: &crate::model::BoxSet, grow: f64| {
        (0..x.len()).all(|i| b.lo[i] - grow * e[i] <= x[i] && x[i] <= b.hi[i] + grow * e[i])
    };
    let in_safe = match &c.system.safe {
        Some(s) => s.iter().any(|b| within(b, 1.0)),
        None => within(&c.system.domain, 1.0),
    };
    // Inside an avoid box shrunk by e: strictly past the tolerance.
    in_safe && !c.system.avoid.iter().any(|b| within(b, -1.0))
}

/// The tolerance of the boxes between samples: 2φ per axis.
fn between_tolerance(c: &Covered) -> Vec<f64> {
    c.grid
        .classification_fuzz()
        .iter()
        .map(|f| 2.0 * f)
        .collect()
}

/// Under `guarantee plant` the boxes hold between samples too.
fn plant_guarantee(c: &Covered) -> bool {
    c.system.guarantee == crate::vocab::Guarantee::Plant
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
    /// The mode switched at sample `t` after fewer periods than the dwell time.
    Dwell { t: usize, periods: usize },
    /// Under `guarantee plant`: between samples t and t + 1 (at the end of one of the period's
    /// 16 pieces) the plant was outside the safe boxes or inside an avoid box as written.
    BetweenSamples { t: usize },
}

/// A closed-loop run on cells.
#[derive(Clone, Debug)]
pub struct CellRun {
    /// The plant's state at each sampling instant, and the mode applied after it.
    pub samples: Vec<Vec<f64>>,
    pub modes: Vec<usize>,
    /// The cell each measured sample fell in (flat index; a run that fails before measuring
    /// its last sample has one fewer), and with a dwell time the counter of each period's
    /// state (0 without one).
    pub cells: Vec<usize>,
    pub counters: Vec<usize>,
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
/// `lazy`: keep the current mode while it is allowed, else the first allowed mode. Without a
/// dwell time the states are the cells, and the mode chosen at a sample is applied at once;
/// with a dwell time N the controller carries (p, i), the mode of the coming period and its
/// counter (docs/theory.md, "Dwell time"): at the state (cell, p, i) p is applied and the
/// choice m is the next period's mode, with counter min(i + 1, N − 1) if m = p, else 0. The
/// start is (cell, p, 0) for the first p that makes it winning. Every switch is checked to
/// come at least N periods after the last one.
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
        cells: Vec::new(),
        counters: Vec::new(),
        arrived: None,
        violation: None,
    };
    let domain_box = [c.system.domain.clone()];
    let safe = c.system.safe.as_deref().unwrap_or(&domain_box);
    let mut current: Option<usize> = None;
    let mut bound: Option<u32> = None;
    let dwell = ctl.dwell_steps.map(|d| d as usize);
    // With a dwell time: the discrete part (mode, counter) of the coming period's state.
    let mut discrete: Option<(usize, usize)> = None;
    // The mode of the last period and how many periods it has run.
    let mut run_length = 0usize;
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
        let Some(cell) = g.cell_of(&measured).and_then(|k| ctl.flat_index(&k)) else {
            run.violation = fail(CellViolation::Losing { t });
            break;
        };
        run.cells.push(cell);
        let (q, p_now, i_now) = match (dwell, discrete) {
            (None, _) => (cell, 0, 0),
            (Some(_), Some((p, i))) => (ctl.state_index(cell, p, i), p, i),
            (Some(_), None) => {
                match (0..ctl.modes()).find(|&p| ctl.is_winning(ctl.state_index(cell, p, 0))) {
                    Some(p) => (ctl.state_index(cell, p, 0), p, 0),
                    None => {
                        run.violation = fail(CellViolation::Losing { t });
                        break;
                    }
                }
            }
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
        let keep = match dwell {
            None => current,
            Some(_) => Some(p_now),
        };
        let chosen = match keep {
            Some(p) if lazy && ctl.is_allowed(q, p) => p,
            _ => (0..ctl.modes())
                .find(|&p| ctl.is_allowed(q, p))
                .expect("a winning cell allows a mode"),
        };
        // The mode applied over this period.
        let p = match dwell {
            None => chosen,
            Some(n) => {
                let i2 = if chosen == p_now {
                    (i_now + 1).min(n - 1)
                } else {
                    0
                };
                discrete = Some((chosen, i2));
                p_now
            }
        };
        if current.is_some_and(|last| last != p) {
            if dwell.is_some_and(|n| run_length < n) {
                run.violation = fail(CellViolation::Dwell {
                    t,
                    periods: run_length,
                });
                break;
            }
            run_length = 0;
        }
        run_length += 1;
        current = Some(p);
        run.modes.push(p);
        run.counters.push(i_now);
        let wbox = c.system.modes[p].disturbance.clone();
        let k = ctl.indices(cell);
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
        let mut left = false;
        let plant = plant_guarantee(c);
        let tolerance = between_tolerance(c);
        let mut visit = |y: &[f64]| left |= plant && !in_boxes(c, y, &tolerance);
        match period(c, p, &x, 16, &mut draw, &mut visit) {
            Some(y) => x = y,
            None => {
                run.violation = fail(CellViolation::Integration { t });
                break;
            }
        }
        if left {
            run.violation = fail(CellViolation::BetweenSamples { t });
            break;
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

/// The run as CSV, in the columns of the lattice's trajectories (`closed_loop::simulate::csv`,
/// which `swc plot --trajectory` reads): t, the plant's state, the centre of the cell it was
/// measured in (`q_…`), the mode applied over the period that starts there (at the last
/// sample, the last period's), the counter (with a dwell time), the distance from the plant's
/// state to that centre, and 1 (a sample). A sample whose measurement failed has no centre:
/// its `q_…`, counter and distance are empty and its last column 0.
pub fn csv(run: &CellRun, ctl: &Controller, tau_s: f64) -> String {
    let g = ctl.cells.as_ref().expect("a controller on cells");
    let n = g.dimension();
    let mut o = String::from("t");
    for s in &ctl.state_names {
        o.push_str(&format!(",{s}"));
    }
    for s in &ctl.state_names {
        o.push_str(&format!(",q_{s}"));
    }
    o.push_str(",mode,counter,distance,sample\n");
    for (t, x) in run.samples.iter().enumerate() {
        // The mode of the period from here, else the last one's (a run of 0 periods: the first
        // mode, as nothing was applied).
        let mode = run
            .modes
            .get(t)
            .or(run.modes.last())
            .map_or(ctl.mode_names[0].as_str(), |&p| ctl.mode_names[p].as_str());
        let mode = crate::numfmt::csv_field(mode);
        o.push_str(&format!("{}", t as f64 * tau_s));
        for v in x {
            o.push_str(&format!(",{v:?}"));
        }
        match run.cells.get(t) {
            Some(&cell) => {
                let k = ctl.indices(cell);
                let centre: Vec<f64> = (0..n).map(|i| g.centre(i, k[i])).collect();
                for v in &centre {
                    o.push_str(&format!(",{v:?}"));
                }
                let distance = x
                    .iter()
                    .zip(&centre)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
                let counter = run.counters.get(t).or(run.counters.last()).copied();
                o.push_str(&format!(
                    ",{mode},{},{distance:?},1\n",
                    counter.unwrap_or(0)
                ));
            }
            None => {
                o.push_str(&",".repeat(n));
                o.push_str(&format!(",{mode},,,0\n"));
            }
        }
    }
    o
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
/// the zero disturbance and random constant ones from the box. With a dwell time the posts of
/// (cell, p) are checked for every winning state (cell, p, i) and every mode p' allowed there:
/// each cell the post may be measured in must make (cell', p', i') winning (or nearer its
/// goal), i' = min(i + 1, N − 1) if p' = p, else 0.
///
/// In parallel over fixed blocks of (cell, mode) pairs, each with its own generator (seeded by
/// `seed` and the block), the first failure in cell order reported: the same result for any
/// thread count.
pub fn verify(
    c: &Covered,
    ctl: &Controller,
    random: usize,
    seed: u64,
    meter: &crate::progress::Meter,
) -> Result<CellVerified, CellFailure> {
    use rayon::prelude::*;
    const BLOCK: usize = 4096;
    let pairs = ctl.points() * ctl.modes();
    meter.start("cells", ctl.points() as u64);
    let blocks: Vec<Result<CellVerified, CellFailure>> = (0..pairs.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let range = b * BLOCK..((b + 1) * BLOCK).min(pairs);
            let r = verify_block(
                c,
                ctl,
                random,
                seed ^ (b as u64).wrapping_mul(0x9E37_79B9),
                range.clone(),
            );
            meter.add((range.end / ctl.modes() - range.start / ctl.modes()) as u64);
            r
        })
        .collect();
    let mut out = CellVerified {
        winning: ctl.winning_states(),
        actions: 0,
        posts: 0,
    };
    for r in blocks {
        let v = r?;
        out.actions += v.actions;
        out.posts += v.posts;
    }
    Ok(out)
}

/// [`verify`] on the (cell, mode) pairs of `range` (pair u = cell·m + p).
fn verify_block(
    c: &Covered,
    ctl: &Controller,
    random: usize,
    seed: u64,
    range: std::ops::Range<usize>,
) -> Result<CellVerified, CellFailure> {
    let g = ctl.cells.as_ref().expect("a controller on cells");
    let n = g.dimension();
    let m = ctl.modes();
    let mut rng = SplitMix(seed);
    let mut out = CellVerified {
        winning: 0,
        actions: 0,
        posts: 0,
    };
    let corners = if n <= 4 { 1usize << n } else { 0 };
    let goal = |s: usize| {
        ctl.problem == Problem::ReachAvoid && ctl.steps.as_ref().is_some_and(|st| st[s] == 0)
    };
    for u in range {
        let (q, p) = (u / m, u % m);
        // The actions that flow with p from this cell: (state, next mode, next counter). A
        // reach-avoid run ends at the target: nothing to check from there.
        let actions: Vec<(usize, usize, usize)> = match ctl.dwell_steps {
            None => {
                if ctl.is_allowed(q, p) && !goal(q) {
                    vec![(q, p, 0)]
                } else {
                    vec![]
                }
            }
            Some(d) => {
                let d = d as usize;
                let mut v = Vec::new();
                for i in 0..d {
                    let s = ctl.state_index(q, p, i);
                    if goal(s) {
                        continue;
                    }
                    for p2 in (0..m).filter(|&p2| ctl.is_allowed(s, p2)) {
                        if p2 != p && i + 1 < d {
                            return Err(CellFailure {
                                cell: ctl.indices(q),
                                mode: p,
                                start: vec![],
                                post: vec![],
                                why: "a switch before the dwell time is allowed",
                            });
                        }
                        let i2 = if p2 == p { (i + 1).min(d - 1) } else { 0 };
                        v.push((s, p2, i2));
                    }
                }
                v
            }
        };
        if actions.is_empty() {
            continue;
        }
        out.actions += actions.len();
        let k = ctl.indices(q);
        let lo: Vec<f64> = (0..n)
            .map(|i| g.origin[i] + k[i] as f64 * g.widths[i])
            .collect();
        let wbox = c.system.modes[p].disturbance.clone();
        for sample in 0..1 + corners + random {
            let mut x: Vec<f64> = (0..n)
                .map(|i| {
                    let u = match sample {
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
                Some(b) if sample % 2 == 1 => {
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
            // Under `guarantee plant` the trajectory is looked at 8 times a period.
            let plant = plant_guarantee(c);
            let mut left: Option<Vec<f64>> = None;
            let tolerance = between_tolerance(c);
            let mut visit = |y: &[f64]| {
                if plant && left.is_none() && !in_boxes(c, y, &tolerance) {
                    left = Some(y.to_vec());
                }
            };
            let pieces = if plant { 8 } else { 1 };
            let Some(y) = period(c, p, &x, pieces, &mut |_| w.clone(), &mut visit) else {
                return Err(fail(vec![], "the integration failed"));
            };
            out.posts += 1;
            if let Some(at) = left {
                return Err(fail(
                    at,
                    "between samples the trajectory leaves the safe boxes or enters an avoid box as written",
                ));
            }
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
            let mut t = cells.lo.clone();
            loop {
                let Some(r) = ctl.flat_index(&t) else {
                    return Err(fail(y, "the post leaves the domain"));
                };
                for &(s, p2, i2) in &actions {
                    let next = ctl.state_index(r, p2, i2);
                    let good = match &ctl.steps {
                        Some(st) => match ctl.problem {
                            _ if st[s] > 0 => st[next] < st[s],
                            Problem::ReachStay => st[next] == 0,
                            _ => ctl.is_winning(next),
                        },
                        None => ctl.is_winning(next),
                    };
                    if !good {
                        let why = if ctl.steps.is_some() {
                            "a cell the post may be measured in does not bring the plant closer to its goal"
                        } else {
                            "a cell the post may be measured in is not winning"
                        };
                        return Err(fail(y, why));
                    }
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
    Ok(out)
}
