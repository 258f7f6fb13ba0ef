//! The checks of a spec without a certificate (issue 31): the over-approximating abstraction on
//! cells, a feedback refinement relation (Reissig, Weber, Rungger, IEEE TAC 2017) instead of the
//! paper's approximate bisimulation. `check(System) -> Covered`.
//!
//! The domain is split into closed cells of the given widths; the controller acts on the cell
//! that holds the measured state. For every (cell c, mode p), every state the plant can reach at
//! τs from c (from anywhere within z + φ of it: the measurement error and the classification
//! fuzz of `CellGrid::cell_of`, `CellGrid::classification_fuzz`; under any measurable disturbance
//! w(t) ∈ W) lies in the box `post_p(centre of c) ± radius_p`, where `post_p` is computed in
//! floating point and `radius_p` is proven once per mode, for every cell at once (docs/theory.md,
//! "The abstraction on cells"); with h = w/2 + z + φ the half-widths and w̄ per axis the largest
//! |w_i| over W:
//!
//! - **affine modes**: radius = |Φ|·h + (∫₀^τ |e^{As}| ds)·w̄ + the post's rounding error, Φ
//!   enclosed in interval arithmetic (`numerics::flow`) and the integral bounded on 32 pieces
//!   through the Metzler majorant of A ([`disturbance_effect`]; |∫ e^{As} ds|·w̄ would hold only
//!   for a constant w);
//! - **nonlinear modes**: the growth bound. On a box R that holds every trajectory from the
//!   domain ⊕ (z + φ) over one period (a speed bound closed by iteration), L is an upper bound of
//!   the Jacobian with |·| off the diagonal (a Metzler matrix), and for two trajectories in R,
//!   |x(t) − y(t)| ≤ e^{Lt}|x(0) − y(0)| + ∫₀^t e^{Ls} w̄ ds (componentwise: the comparison
//!   lemma for quasi-monotone systems). The centre's post comes from a Taylor integrator whose
//!   error is bounded by propagating each step's proven local error (remainder and rounding over
//!   R) with e^{Lh}: radius = e^{Lτ}·h + ∫ e^{Ls}w̄ ds + E.
//!
//! The cells a transition leads to are those meeting that box grown by z (the controller will
//! measure the successor within z of it); a box that leaves the domain makes the action losing
//! there. Sets: a cell is safe (in the target) when it lies, grown by z, in a safe (target) box,
//! and avoided when, grown by z, it meets an avoid box (touching counts).

use crate::diag::{CellsProblem, Error, Span};
use crate::lattice::{CellGrid, IndexBox};
use crate::model::{Dynamics, System};
use crate::numerics::flow::{AffineFlow, affine_flow, enclose_augmented_exp, flow_error};
use crate::numerics::interval::{Interval, UNIT_ROUNDOFF};
use crate::numerics::taylor::{TaylorFlow, Workspace};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// The most cells (and symbolic states) the abstraction numbers: its indices are u32.
pub const MAX_CELLS: u128 = (1 << 32) - 1;

/// The numerical error of a centre's post is driven below this fraction of the cell width.
pub const POST_ERROR: f64 = 1e-4;

/// A spec without a certificate, checked: the cells, each mode's proven enclosure, the sets on
/// the cells and what the abstraction will cost.
#[derive(Clone, Debug)]
pub struct Covered {
    pub system: System,
    pub grid: CellGrid,
    pub modes: Vec<CoverMode>,
    /// `safe` (the domain when absent) and the targets: cells inside them (grown by z);
    /// `avoid`: cells meeting them (grown by z).
    pub safe: Vec<IndexBox>,
    pub avoid: Vec<IndexBox>,
    pub reach: Option<Vec<IndexBox>>,
    pub tau_s: f64,
    pub dwell_steps: Option<u64>,
    /// z per axis (zeros without a measurement error).
    pub measurement: Vec<f64>,
    pub cells: u128,
    pub symbolic_states: u128,
    /// An upper bound on the transitions (every row at its mode's largest size).
    pub transitions_bound: u128,
    pub memory_estimate: u128,
    /// Under `guarantee plant`: the check of every action's trajectories between samples
    /// against the boxes as written.
    pub between: Option<super::between::Between>,
}

/// How the post of a cell's centre is computed.
#[derive(Clone, Debug)]
pub enum CentrePost {
    Affine(AffineFlow),
    Taylor(TaylorFlow),
}

impl CentrePost {
    /// The post of `x` into `out` (NaN where a nonlinear evaluation failed).
    pub fn apply_into(&self, x: &[f64], out: &mut [f64], ws: &mut Workspace<f64>) {
        match self {
            CentrePost::Affine(f) => {
                let y = f.apply(x);
                out.copy_from_slice(y.as_slice());
            }
            CentrePost::Taylor(f) => f.apply_into(x, out, ws),
        }
    }
}

/// One mode's proven enclosure of one period from any cell.
#[derive(Clone, Debug)]
pub struct CoverMode {
    pub post: CentrePost,
    /// Per axis: every state reached at τs from the cell (⊕ z, under any w ∈ W) is within this
    /// of the computed post of its centre.
    pub radius: Vec<f64>,
    /// The per-axis bound on the computed centre post's error (inside `radius`).
    pub post_error: Vec<f64>,
    /// Nonlinear modes: the box R the growth bound holds on, and the Taylor steps.
    pub region: Option<Vec<Interval>>,
    pub steps: Option<usize>,
    /// The most cells a transition of this mode can lead to.
    pub successors: u128,
}

/// Checks a spec without a certificate.
pub fn check(system: System) -> Result<Covered, Vec<Error>> {
    let n = system.dimension();
    let precision = system.precision;
    let at = precision.span;
    let err = |at: Span, problem| vec![Error::Cells { at, problem }];
    if precision.epsilon.is_some() || precision.eta.is_some() || precision.auto.is_some() {
        return Err(err(at, CellsProblem::LatticeParameter));
    }
    let Some(cells) = system.cells.clone() else {
        return Err(err(at, CellsProblem::Missing));
    };
    if system.semantics == crate::vocab::Semantics::Choice {
        return Err(err(system.semantics_span, CellsProblem::Choice));
    }
    // Under `guarantee plant` a reach-and-stay target would have to hold between samples
    // after the arrival too, which the stay game on cells does not check.
    if system.guarantee == crate::vocab::Guarantee::Plant
        && system.problem == crate::vocab::Problem::ReachStay
    {
        return Err(err(system.guarantee_span, CellsProblem::Plant));
    }
    // The grid: each width divides its axis's extent (within 10⁻⁹ of a cell).
    let d = &system.domain;
    let mut counts = Vec::with_capacity(n);
    let mut errors = Vec::new();
    for i in 0..n {
        let (w, span) = (cells.widths[i], cells.spans[i]);
        let axis = system.states[i].name.clone();
        if !(w > 0.0 && w.is_finite()) {
            errors.push(Error::Cells {
                at: span,
                problem: CellsProblem::NonPositive { axis, width: w },
            });
            continue;
        }
        let extent = d.hi[i] - d.lo[i];
        let c = (extent / w).round();
        if c < 1.0 || (c * w - extent).abs() > 1e-9 * w || c > 1e15 {
            let count = c.clamp(1.0, 1e15) as u64;
            errors.push(Error::Cells {
                at: span,
                problem: CellsProblem::NotDividing {
                    axis,
                    width: w,
                    extent,
                    nearest: extent / count as f64,
                    count,
                },
            });
            continue;
        }
        counts.push(c as u64);
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let grid = CellGrid {
        origin: d.lo.clone(),
        widths: cells.widths.clone(),
        counts,
    };
    let total = grid.cells();
    let tau_s = system.sampling.value;
    let dwell_steps = match system.dwell {
        None => None,
        Some(v) => Some(super::dwell_multiple(v.value, tau_s, v.span)?),
    };
    let m = system.modes.len() as u128;
    let symbolic_states = match dwell_steps {
        None => total,
        Some(k) => total.saturating_mul(m).saturating_mul(k as u128),
    };
    if total > MAX_CELLS || symbolic_states > MAX_CELLS {
        return Err(err(
            cells.span,
            CellsProblem::TooMany {
                cells: symbolic_states.max(total),
                limit: MAX_CELLS,
            },
        ));
    }
    let z = system
        .measurement
        .as_ref()
        .map_or(vec![0.0; n], |m| m.z.clone());
    // The sets on the cells.
    let domain_box = [d.clone()];
    let safe_boxes = system.safe.as_deref().unwrap_or(&domain_box);
    // A box is clipped to the grid (one cell beyond it) first: an avoid box may reach far
    // outside the domain, where indices would overflow.
    let clip = |x: f64, i: usize| {
        let w = grid.widths[i];
        x.clamp(
            grid.origin[i] - w,
            grid.origin[i] + (grid.counts[i] as f64 + 1.0) * w,
        )
    };
    let to_cells = |b: &crate::model::BoxSet, inside: bool| -> Result<IndexBox, Vec<Error>> {
        let lo: Vec<f64> = (0..n).map(|i| clip(b.lo[i], i)).collect();
        let hi: Vec<f64> = (0..n).map(|i| clip(b.hi[i], i)).collect();
        let r = if inside {
            grid.inside(&lo, &hi, &z)
        } else {
            grid.meeting(&lo, &hi, &z)
        };
        r.ok_or_else(|| {
            err(
                b.span,
                CellsProblem::TooMany {
                    cells: u128::MAX,
                    limit: MAX_CELLS,
                },
            )
        })
    };
    let safe = safe_boxes
        .iter()
        .map(|b| to_cells(b, true))
        .collect::<Result<Vec<_>, _>>()?;
    let avoid = system
        .avoid
        .iter()
        .map(|b| to_cells(b, false))
        .collect::<Result<Vec<_>, _>>()?;
    let reach = match &system.reach {
        None => None,
        Some(bs) => Some(
            bs.iter()
                .map(|b| to_cells(b, true))
                .collect::<Result<Vec<_>, _>>()?,
        ),
    };
    // Each mode's enclosure (independent: in parallel, collected in mode order).
    let modes: Vec<Result<CoverMode, Error>> = (0..system.modes.len())
        .into_par_iter()
        .map(|p| enclosure(&system, &grid, &z, p))
        .collect();
    let mut out = Vec::with_capacity(modes.len());
    let mut errors = Vec::new();
    for r in modes {
        match r {
            Ok(c) => out.push(c),
            Err(e) => errors.push(e),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    // The compact tables: at most 16 axes, a row's extent along an axis in 16 bits.
    if n > 16 {
        return Err(err(
            cells.span,
            CellsProblem::Storage {
                why: format!("{n} state variables, at most 16"),
            },
        ));
    }
    for (p, c) in out.iter().enumerate() {
        if let Some(i) =
            (0..n).find(|&i| (2.0 * (c.radius[i] + z[i]) / grid.widths[i]).floor() + 2.0 > 65536.0)
        {
            return Err(err(
                system.modes[p].span,
                CellsProblem::Storage {
                    why: format!(
                        "mode `{}`'s reach set spans more than 65 536 cells along `{}`",
                        system.modes[p].name, system.states[i].name
                    ),
                },
            ));
        }
    }
    // The stored tables index one mode's transitions in 32 bits.
    for (p, c) in out.iter().enumerate() {
        let bound = c.successors.saturating_mul(total);
        if bound > u32::MAX as u128 {
            return Err(err(
                system.modes[p].span,
                CellsProblem::Transitions {
                    mode: system.modes[p].name.clone(),
                    bound,
                },
            ));
        }
    }
    let transitions_bound = out
        .iter()
        .map(|c| c.successors.saturating_mul(total))
        .fold(0u128, u128::saturating_add);
    let memory_estimate = memory_estimate(
        total,
        m,
        transitions_bound,
        dwell_steps,
        symbolic_states,
        system.problem,
        n as u128,
    );
    let between = (system.guarantee == crate::vocab::Guarantee::Plant)
        .then(|| super::between::Between::new(&system, &grid, &z, tau_s));
    Ok(Covered {
        grid,
        modes: out,
        safe,
        avoid,
        reach,
        tau_s,
        dwell_steps,
        measurement: z,
        cells: total,
        symbolic_states,
        transitions_bound,
        memory_estimate,
        between,
        system,
    })
}

/// Bytes `synth` needs (an upper estimate): the compact tables (`abstraction::cover::
/// CoverTables`: 2n + 4 bytes per row, a 4-byte offset per (cell, mode) and about 2 bytes per
/// transition of the coded predecessor lists, counted at `transitions`, every row at its mode's
/// largest size), the 8 bytes per cell of each mode's predecessor build (two modes at a time), the game's counters (a byte per (state, mode), N + m per (cell, mode) with a dwell
/// time), 4 to 10 bytes per state for the target games' steps and queues, and the controller's
/// sets. (The lists of `build_cover` would need 8 bytes per transition.)
pub fn memory_estimate(
    cells: u128,
    m: u128,
    transitions: u128,
    dwell: Option<u64>,
    states: u128,
    problem: crate::model::Problem,
    n: u128,
) -> u128 {
    use crate::model::Problem;
    let mul = |a: u128, b: u128| a.saturating_mul(b);
    let rows = mul(cells, m);
    let tables = mul(rows, 2 * n + 8).saturating_add(mul(2, transitions));
    let build = mul(16, cells);
    let game = mul(rows, dwell.map_or(1, |k| k as u128).saturating_add(m))
        .saturating_add(mul(4, states))
        .saturating_add(match problem {
            Problem::Safety => 0,
            Problem::ReachAvoid => mul(5, states),
            Problem::ReachStay => mul(5 + m.div_ceil(8), states),
            Problem::Recurrence => mul(10, states),
        });
    tables
        .saturating_add(build)
        .saturating_add(game)
        .saturating_add(mul(states, m.div_ceil(8)))
}

/// Per axis the largest |w_i| over the mode's disturbance box (zeros without one).
fn disturbance_bound(system: &System, p: usize) -> Vec<f64> {
    let n = system.dimension();
    match &system.modes[p].disturbance {
        None => vec![0.0; n],
        Some(b) => (0..n).map(|i| b.lo[i].abs().max(b.hi[i].abs())).collect(),
    }
}

/// Upper bounds of e^{Lt} (n × n) and of ∫₀^t e^{Ls} w ds for a Metzler L and w ≥ 0, from the
/// interval enclosure of the augmented exponential (entries of e^{Lt} are ≥ 0 for a Metzler L,
/// so the upper ends bound their magnitudes).
fn growth(l: &DMatrix<f64>, w: &[f64], t: f64) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let n = l.nrows();
    let e = enclose_augmented_exp(l, &DVector::from_row_slice(w), t);
    let g = DMatrix::from_fn(n, n, |i, j| e.get(i, j).mag());
    let gw: Vec<f64> = (0..n).map(|i| e.get(i, n).mag()).collect();
    (g.iter().all(|x| x.is_finite()) && gw.iter().all(|x| x.is_finite())).then_some((g, gw))
}

/// Pieces of the affine disturbance bound.
const PIECES: usize = 32;

/// Per axis an upper bound on sup over measurable w(s) ∈ [−w̄, w̄] of |∫₀^τ e^{A(τ−s)} w(s) ds|:
/// (∫₀^τ |e^{As}| ds)·w̄, bounded on [`PIECES`] pieces (see the caller).
fn disturbance_effect(a: &DMatrix<f64>, wbar: &[f64], tau: f64) -> Option<Vec<f64>> {
    let n = a.nrows();
    let h = tau / PIECES as f64;
    // The pieces start at fl(k·h), which may leave gaps of an ulp between them: each one covers
    // [fl(k·h), fl(k·h) + h⁺] with h⁺ a little above h, so together they cover [0, τ].
    let h_up = (Interval::point(h) * (1.0 + 16.0 * UNIT_ROUNDOFF)).hi();
    let metzler = DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { a[(i, j)] } else { a[(i, j)].abs() },
    );
    // D = ∫₀^h e^{Mσ} dσ column by column (the ψ of ẋ = Mx + e_j over h); e^{Mσ} ≥ 0.
    let mut d = DMatrix::zeros(n, n);
    for j in 0..n {
        let mut ej = vec![0.0; n];
        ej[j] = 1.0;
        let (_, col) = growth(&metzler, &ej, h_up)?;
        for i in 0..n {
            d[(i, j)] = col[i];
        }
    }
    let zero = DVector::zeros(n);
    let mut total = vec![0.0f64; n];
    for k in 0..PIECES {
        // |e^{A s_k}|, s_k = k·h (an enclosure: the upper ends of the magnitudes).
        let e = enclose_augmented_exp(a, &zero, k as f64 * h);
        let abs_e = DMatrix::from_fn(n, n, |i, j| e.get(i, j).mag());
        let dw = times_up(&d, wbar, &vec![0.0; n]);
        let piece = times_up(&abs_e, &dw, &vec![0.0; n]);
        for i in 0..n {
            total[i] = (Interval::point(total[i]) + piece[i]).hi();
        }
    }
    total.iter().all(|x| x.is_finite()).then_some(total)
}

/// g·v + extra, rounded up (g, v, extra ≥ 0).
fn times_up(g: &DMatrix<f64>, v: &[f64], extra: &[f64]) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let mut acc = Interval::point(extra[i]);
            for j in 0..n {
                acc = acc + Interval::point(g[(i, j)]) * v[j];
            }
            acc.hi()
        })
        .collect()
}

/// Per axis the cell's half-width plus z plus the classification fuzz: how far a plant state
/// whose measurement the controller assigns to a cell can be from the cell's centre.
fn half_widths(grid: &CellGrid, z: &[f64]) -> Vec<f64> {
    let fuzz = grid.classification_fuzz();
    (0..grid.dimension())
        .map(|i| (Interval::point(grid.widths[i]) * 0.5 + z[i] + fuzz[i]).hi())
        .collect()
}

/// Per axis a bound on |computed centre − exact centre| (o + (k + ½)·w: two roundings).
fn centre_rounding(grid: &CellGrid) -> Vec<f64> {
    (0..grid.dimension())
        .map(|i| {
            let reach = grid.origin[i].abs() + grid.counts[i] as f64 * grid.widths[i] * 1.0001;
            (Interval::point(4.0 * UNIT_ROUNDOFF) * reach).hi()
        })
        .collect()
}

/// Mode p's enclosure.
fn enclosure(system: &System, grid: &CellGrid, z: &[f64], p: usize) -> Result<CoverMode, Error> {
    let n = system.dimension();
    let tau = system.sampling.value;
    let mode = &system.modes[p];
    let fail = |why: String| Error::Cells {
        at: mode.span,
        problem: CellsProblem::Enclosure {
            mode: mode.name.clone(),
            why,
        },
    };
    let wbar = disturbance_bound(system, p);
    let half = half_widths(grid, z);
    let centre_error = centre_rounding(grid);
    let mut c = match &mode.dynamics {
        Dynamics::Affine { a, b } => {
            let flow = affine_flow(a, b, tau);
            let e = enclose_augmented_exp(a, b, tau);
            let abs_phi = DMatrix::from_fn(n, n, |i, j| e.get(i, j).mag());
            // The f64 post Φ̃c̃ + ψ̃ against Φc + ψ: the flow and evaluation (`flow_error`, for
            // coordinates within reach) and the centre's own rounding through |Φ|.
            let reach: Vec<f64> = (0..n)
                .map(|i| grid.origin[i].abs() + grid.counts[i] as f64 * grid.widths[i] * 1.0001)
                .collect();
            let fe = flow_error(&flow, a, b, tau, &reach);
            let post_error = times_up(&abs_phi, &centre_error, &vec![fe; n]);
            // A measurable w(t) moves the state by ∫₀^τ e^{A(τ−s)} w(s) ds, at most
            // (∫₀^τ |e^{As}| ds)·w̄ per axis: on K pieces [s_k, s_k + h], |e^{As}| ≤
            // |e^{A s_k}|·e^{M(s − s_k)} with M the Metzler majorant of A, so the integral is at
            // most Σ_k |e^{A s_k}|·∫₀^h e^{Mσ} dσ (only when disturbed).
            let mut dist = vec![0.0; n];
            if wbar.iter().any(|&w| w > 0.0) {
                dist = disturbance_effect(a, &wbar, tau)
                    .ok_or_else(|| fail("the disturbance's effect is unbounded".into()))?;
            }
            let extra: Vec<f64> = (0..n)
                .map(|i| (Interval::point(post_error[i]) + dist[i]).hi())
                .collect();
            let radius = times_up(&abs_phi, &half, &extra);
            if radius.iter().any(|r| !r.is_finite()) {
                return Err(fail("the flow's enclosure is unbounded".into()));
            }
            CoverMode {
                post: CentrePost::Affine(flow),
                radius,
                post_error,
                region: None,
                steps: None,
                successors: 0,
            }
        }
        Dynamics::Nonlinear { rhs, .. } => {
            // The starts: the domain and the cells, grown by z and the classification fuzz.
            let fuzz = grid.classification_fuzz();
            let pad: Vec<f64> = (0..n)
                .map(|i| (Interval::point(z[i]) + fuzz[i]).hi())
                .collect();
            let domain = grid.starts_hull(&system.domain, &pad);
            // T₀ holds every trajectory from the domain over one period (any w ∈ W), R every
            // one-period trajectory from T₀ ⊕ the error budget (where the integrator's points
            // lie): the local errors and L are bounded over R.
            let budget: Vec<f64> = grid.widths.iter().map(|w| w * POST_ERROR).collect();
            let t0 = closure(&domain, tau, rhs, &wbar)
                .ok_or_else(|| fail("its trajectories leave every bounded box within one sampling period (a speed bound did not close)".into()))?;
            let grown: Vec<Interval> = t0
                .iter()
                .zip(&budget)
                .map(|(x, b)| *x + Interval::symmetric(*b))
                .collect();
            let r = closure(&grown, tau, rhs, &wbar)
                .ok_or_else(|| fail("its trajectories leave every bounded box within one sampling period (a speed bound did not close)".into()))?;
            let jac = crate::model::diff::Jacobian::of(rhs)
                .eval_box(&r)
                .map_err(|_| {
                    fail(format!(
                        "its Jacobian is undefined somewhere on {}",
                        boxed(&r)
                    ))
                })?;
            let l = DMatrix::from_fn(n, n, |i, j| {
                let x = jac.get(i, j);
                if i == j { x.hi() } else { x.mag() }
            });
            if l.iter().any(|x| !x.is_finite()) {
                return Err(fail(format!("its Jacobian is unbounded on {}", boxed(&r))));
            }
            let (g_tau, g_w) = growth(&l, &wbar, tau)
                .ok_or_else(|| fail("its growth bound e^{Lτ} is unbounded".into()))?;
            let (flow, steps, post_error) = taylor(rhs, &r, &l, tau, &centre_error, &budget)
                .ok_or_else(|| {
                    fail(format!(
                        "the Taylor integrator's error could not be proven below {} of a cell in {} steps",
                        crate::numfmt::num(POST_ERROR),
                        crate::certify::nonlinear::MAX_STEPS
                    ))
                })?;
            let extra: Vec<f64> = (0..n)
                .map(|i| (Interval::point(post_error[i]) + g_w[i]).hi())
                .collect();
            let radius = times_up(&g_tau, &half, &extra);
            if radius.iter().any(|r| !r.is_finite()) {
                return Err(fail("the enclosure is unbounded".into()));
            }
            CoverMode {
                post: CentrePost::Taylor(flow),
                radius,
                post_error,
                region: Some(r),
                steps: Some(steps),
                successors: 0,
            }
        }
    };
    // A box of width 2r (grown by z, and the rounding slack of the index computation) meets at
    // most ⌊2(r + z)/w⌋ + 2 closed cells per axis.
    c.successors = (0..n)
        .map(|i| {
            let per = ((2.0 * (c.radius[i] + z[i])) / grid.widths[i] * (1.0 + 1e-9)).floor() + 2.0;
            (per.min(grid.counts[i] as f64)) as u128
        })
        .fold(1u128, u128::saturating_mul);
    Ok(c)
}

fn boxed(r: &[Interval]) -> String {
    r.iter()
        .map(|x| {
            format!(
                "[{}, {}]",
                crate::numfmt::num(x.lo()),
                crate::numfmt::num(x.hi())
            )
        })
        .collect::<Vec<_>>()
        .join(" × ")
}

/// A box that holds every trajectory of ẋ = f(x) + w (|w_i| ≤ w̄_i) from `inner` over [0, τ]:
/// inner ⊕ r with r_i > τ·(sup |f_i| + w̄_i) over inner ⊕ r, found by iteration (a trajectory
/// moves less than r_i along axis i while it is inside, so it cannot reach the boundary in τ).
fn closure(
    inner: &[Interval],
    tau: f64,
    rhs: &[crate::model::Expr],
    wbar: &[f64],
) -> Option<Vec<Interval>> {
    let n = inner.len();
    let tau = Interval::point(tau);
    let scale: f64 = inner.iter().map(|x| x.width()).fold(1.0, f64::max);
    let mut r = vec![0.0f64; n];
    for _ in 0..60 {
        let big: Vec<Interval> = inner
            .iter()
            .zip(&r)
            .map(|(x, r)| *x + Interval::symmetric(*r))
            .collect();
        let mut need = vec![0.0f64; n];
        for (i, f) in rhs.iter().enumerate() {
            let v = f.eval_box(&big).ok()?;
            need[i] = (tau * (Interval::point(v.mag()) + wbar[i]) * (1.0 + 1.0 / 1048576.0)
                + 1e-300)
                .hi();
        }
        if need.iter().zip(&r).all(|(a, b)| a < b) {
            return Some(big);
        }
        if need.iter().any(|x| !x.is_finite() || *x > 1e6 * scale) {
            return None;
        }
        for i in 0..n {
            r[i] = r[i].max(need[i] * 1.0625);
        }
    }
    None
}

/// Up to 16 boxes covering `r` (the widest axis halved each time): the Taylor bounds over
/// smaller boxes are tighter.
fn split(r: &[Interval]) -> Vec<Vec<Interval>> {
    let mut boxes = vec![r.to_vec()];
    while boxes.len() < 16 {
        let mut next = Vec::with_capacity(2 * boxes.len());
        for b in boxes {
            let (i, _) = b
                .iter()
                .enumerate()
                .map(|(i, x)| (i, x.width()))
                .fold((0, -1.0), |a, c| if c.1 > a.1 { c } else { a });
            let mid = 0.5 * (b[i].lo() + b[i].hi());
            let (Some(lo), Some(hi)) =
                (Interval::new(b[i].lo(), mid), Interval::new(mid, b[i].hi()))
            else {
                return vec![r.to_vec()];
            };
            let mut a = b.clone();
            a[i] = lo;
            let mut c = b;
            c[i] = hi;
            next.push(a);
            next.push(c);
        }
        boxes = next;
    }
    boxes
}

/// The Taylor integrator for a nonlinear mode and its proven per-axis post error: for each
/// degree K in [`ORDERS`], the smallest power-of-two number of steps S whose error stays within
/// `budget` at every step, with E₀ = the centre's rounding, E_{j+1} = e^{Lh}E_j + ℓ (ℓ the local
/// remainder and rounding bounds over R); of those, the cheapest per post (S·(K + 4)², the
/// work of S steps of the degree-K recurrences, measured: the pendulum of
/// specs/pendulum_cells.sw builds in 1.9 s at K = 12, S = 4 against 3.5 s at K = 6, S = 16).
/// `None` if no degree reaches the budget within `MAX_STEPS` steps.
fn taylor(
    rhs: &[crate::model::Expr],
    r: &[Interval],
    l: &DMatrix<f64>,
    tau: f64,
    e0: &[f64],
    budget: &[f64],
) -> Option<Integrator> {
    let boxes = split(r);
    let mut best: Option<(usize, Integrator)> = None;
    for &order in ORDERS {
        let Some(found) = taylor_of_order(rhs, &boxes, l, tau, e0, budget, order) else {
            continue;
        };
        let cost = found.1 * (order + 4) * (order + 4);
        if best.as_ref().is_none_or(|(c, _)| cost < *c) {
            best = Some((cost, found));
        }
    }
    best.map(|(_, f)| f)
}

/// A mode's Taylor integrator, its steps and its proven per-axis post error.
type Integrator = (TaylorFlow, usize, Vec<f64>);

/// The degrees of the Taylor method tried for the posts of cells.
const ORDERS: &[usize] = &[6, 8, 12, 16];

/// [`taylor`] at one degree.
fn taylor_of_order(
    rhs: &[crate::model::Expr],
    boxes: &[Vec<Interval>],
    l: &DMatrix<f64>,
    tau: f64,
    e0: &[f64],
    budget: &[f64],
    order: usize,
) -> Option<Integrator> {
    use crate::certify::nonlinear::MAX_STEPS;
    let n = rhs.len();
    let zero = vec![0.0; n];
    let mut steps = 1;
    while steps <= MAX_STEPS {
        let fl = TaylorFlow::new(crate::model::tape::compile(rhs), tau, order, steps);
        let mut local = vec![0.0f64; n];
        for b in boxes {
            let (t, q) = (fl.remainder(b).ok()?, fl.rounding(b).ok()?);
            for i in 0..n {
                local[i] = local[i].max((Interval::point(t[i]) + q[i]).hi());
            }
        }
        let (g_h, _) = growth(l, &zero, fl.h)?;
        let mut e = e0.to_vec();
        let mut ok = e.iter().zip(budget).all(|(a, b)| a <= b);
        for _ in 0..steps {
            e = times_up(&g_h, &e, &local);
            ok &= e.iter().zip(budget).all(|(a, b)| a <= b);
        }
        if ok {
            return Some((fl, steps, e));
        }
        steps *= 2;
    }
    None
}
