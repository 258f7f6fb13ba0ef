//! The conditions of the theorems for nonlinear modes (issue 10): the region R the plant can
//! visit, the contraction rate κ_p proven on it, and the proven error e of the Taylor posts.
//!
//! - **R** is a box that holds every trajectory of every nonlinear mode from the domain
//!   inflated by ε (every plant state related to a lattice point of the domain is within ε of
//!   it), over one sampling period, and a margin for the numerical solution. Two proofs give
//!   such a box, and R is their intersection (the speed bound's alone where a tube fails): the
//!   hull of validated reach tubes from the boundary cells of a grid
//!   ([`crate::numerics::tube`]) plus the margin, and the speed bound — the domain ⊕ ε ⊕ r ⊕ margin with r a fixed point of
//!   r_i ≥ τs·sup_R |f_{p,i}| (strictly), found by iteration (docs/theory.md, "Nonlinear
//!   modes" and "The reach tube"). A disturbed mode's tubes take its box W ∪ {0} as an
//!   interval input and the speed bound sup_R |f_{p,i} + w_i|: R holds the disturbed and the
//!   undisturbed trajectories (issue 30).
//! - **δ between samples**: [`excursion`], the largest displacement the tubes from a grid of
//!   cells of a box of starts enclose.
//! - **κ_p**: [`super::region::prove_contraction`] on R with the mode's matrix M_p.
//! - **e**: S steps of the degree-K Taylor method; per step the Lagrange remainder and the
//!   rounding of the f64 step are bounded over R (on a grid of sub-boxes, [`crate::numerics::taylor`]),
//!   and the errors of the steps add up in the M_p-norm, in which exact trajectories in R do not
//!   move apart. S is the smallest power of two that makes e small against η.

use super::region::{self, RegionFailure, RegionOptions};
use crate::diag::{Error, Span};
use crate::model::expr::{DomainKind, Expr, span_at};
use crate::model::{Dynamics, System};
use crate::numerics::interval::{Interval, UNIT_ROUNDOFF};
use crate::numerics::taylor::TaylorFlow;
use crate::numerics::tube::{self, TubeOptions};
use crate::syntax::ast;
use nalgebra::DMatrix;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

/// The degree of the Taylor polynomial of every step.
pub const ORDER: usize = 6;
/// The most steps per sampling period the integrator may take.
pub const MAX_STEPS: usize = 4096;
/// e is driven below this fraction of η (the largest η the spec may get).
pub const TARGET: f64 = 1e-4;

/// What was proven for one nonlinear mode.
#[derive(Clone, Debug)]
pub struct NonlinearCertificate {
    pub rhs: Vec<Expr>,
    /// f compiled for evaluation at points: what the reference integrator of `verify` and
    /// `simulate` calls (the same values as `rhs`, bit for bit).
    pub program: crate::model::program::Program,
    pub flow: TaylorFlow,
    /// The contraction proof on R.
    pub proof: region::RegionProof,
    /// Per axis, sup_R |f_i|: a bound on |f_i| along every trajectory from the ε-inflated domain
    /// over one period (R holds them), and so the excursion between samples.
    pub speed: Vec<f64>,
    /// The proven bound on |computed post − exact post| over the lattice points of the domain
    /// (before the abstraction's own rounding, which `certify` adds for every mode).
    pub post_error: f64,
    /// Per step: the remainder and rounding bounds (Euclidean norms), for the report.
    pub remainder: f64,
    pub rounding: f64,
}

/// The region R and the D_ε it was built around.
#[derive(Clone, Debug)]
pub struct Region {
    /// R, one interval per state variable.
    pub region: Vec<Interval>,
    /// The ε-inflated domain.
    pub inner: Vec<Interval>,
    /// ε the region was built for.
    pub epsilon: f64,
    /// How far (Euclidean) a numerical trajectory may be from an exact one from the domain and
    /// stay in R: the flow error e must not exceed it.
    pub room: f64,
    /// The hull of the reach tubes of the nonlinear modes from the ε-inflated domain, where
    /// they were proven.
    pub tube: Option<Vec<Interval>>,
    /// The speed bound's box where R is its intersection with the tubes' (it contains R): κ is
    /// proven on both and the better proof kept, so that the bisection's stopping rule cannot
    /// make κ smaller than on the larger box.
    pub speed_box: Option<Vec<Interval>>,
    /// With η given: the rounds that settled ε (`certify::settle_epsilon`), the last one
    /// accepted; empty with ε given.
    pub settling: Vec<Settling>,
}

/// One round of settling ε (η given): R is built for a guess of ε, κ proven on it, and the ε
/// the theorem then needs computed; accepted when it is at most the guess.
#[derive(Clone, Debug, PartialEq)]
pub struct Settling {
    pub guess: f64,
    pub region: Vec<Interval>,
    pub kappa: f64,
    pub needed: f64,
}

/// The boundary of the ε-inflated domain is covered by at most this many start boxes for the
/// reach tubes (fewer in fuzzing builds, where each input must be quick): the cells of the
/// finest grid whose boundary layer has at most this many.
const TUBE_CELLS: usize = if cfg!(fuzzing) { 16 } else { 256 };

/// The tubes' part of R's margin: ε/16 per axis on top of the speed bound's margin, room for a
/// flow error e ≤ 0.1·η < ε/16 whenever η < 0.625·ε (docs/theory.md, "The reach tube").
const TUBE_ROOM: f64 = 1.0 / 16.0;

/// The hull of every nonlinear mode's tubes from the start boxes on the boundary of `inner`
/// (docs/theory.md, "The reach tube": the flow maps the boundary of C_ε onto the boundary of its
/// image, so the hull from the boundary is the hull from all of C_ε); `None` where some tube
/// was not proven.
fn tubes(
    system: &System,
    inner: &[Interval],
    nl: &[(usize, &[Expr], &[ast::Expr])],
) -> Result<Vec<Interval>, TubeError> {
    let ws: Vec<_> = nl
        .iter()
        .map(|(p, _, _)| disturbance_hull(system, *p))
        .collect();
    tubes_over(
        system.sampling.value,
        inner,
        nl,
        &ws,
        TUBE_STEPS,
        TUBE_SPLITS,
    )
}

/// The most start cells of the tubes that bound a nonlinear mode's excursion over a box of
/// starts ([`excursion`]; fewer in fuzzing builds).
const EXCURSION_CELLS: usize = if cfg!(fuzzing) { 16 } else { 1024 };

/// An upper bound on ‖x(t) − x(0)‖₂ over t ∈ [0, τ], every start in the box `starts` and every
/// disturbance in the box `w` (none without one): the largest excursion of the reach tubes from
/// a grid of at most [`EXCURSION_CELLS`] cells over the box (`numerics::tube`, item 4), in
/// parallel and combined by the maximum (the same for any thread count); `None` where a tube
/// is not proven.
pub fn excursion(
    rhs: &[Expr],
    w: Option<&[Interval]>,
    tau: f64,
    starts: &[Interval],
) -> Option<f64> {
    let field = TubeField::new(rhs, w);
    let options = TubeOptions {
        max_steps: TUBE_STEPS,
        ..TubeOptions::default()
    };
    let each: Option<Vec<f64>> = cells(starts, EXCURSION_CELLS)
        .par_iter()
        .map(|b| field.enclose(b, tau, &options).ok().map(|t| t.excursion))
        .collect();
    each?
        .into_iter()
        .try_fold(0.0f64, |acc, e| e.is_finite().then(|| acc.max(e)))
}

/// A mode's field as the tubes take it: W's centre moved into f ([`centred`]), compiled to a
/// tape, with its interval Jacobian (for the logarithmic-norm bounds of `numerics::tube`).
struct TubeField {
    tape: crate::numerics::taylor::Tape,
    jacobian: crate::model::diff::Jacobian,
    w: Option<Vec<Interval>>,
}

impl TubeField {
    fn new(rhs: &[Expr], w: Option<&[Interval]>) -> TubeField {
        let (rhs, w) = centred(rhs, w);
        TubeField {
            tape: crate::model::tape::compile(&rhs),
            jacobian: crate::model::diff::Jacobian::of(&rhs),
            w,
        }
    }

    fn enclose(
        &self,
        b: &[Interval],
        tau: f64,
        options: &TubeOptions,
    ) -> Result<tube::Tube, tube::TubeFailure> {
        let jf = |x: &[Interval]| self.jacobian.eval_box(x).ok();
        tube::enclose(&self.tape, Some(&jf), self.w.as_deref(), b, tau, options)
    }
}

/// ẋ = f(x) + w, w ∈ W, written ẋ = (f(x) + c) + w̃ with c W's centre and w̃ ∈ W − c (rounded
/// outward): the tube bounds a disturbance's drift by sup |w̃| (`numerics::tube`), so a bias
/// costs only its spread. Without a disturbance, f as it is.
pub(super) fn centred(rhs: &[Expr], w: Option<&[Interval]>) -> (Vec<Expr>, Option<Vec<Interval>>) {
    let Some(w) = w else {
        return (rhs.to_vec(), None);
    };
    let c: Vec<f64> = w.iter().map(|v| v.mid()).collect();
    let rhs = rhs
        .iter()
        .zip(&c)
        .map(|(f, &c)| {
            if c == 0.0 {
                f.clone()
            } else {
                Expr::Binary(
                    crate::syntax::ast::BinOp::Add,
                    Box::new(f.clone()),
                    Box::new(Expr::Const(c)),
                )
            }
        })
        .collect();
    let spread = w
        .iter()
        .zip(&c)
        .map(|(v, &c)| *v - Interval::point(c))
        .collect();
    (rhs, Some(spread))
}

/// A disturbed mode's box W ∪ {0} (its hull), `None` for a mode without a disturbance (or with
/// W = {0}): R holds the trajectories under every w in it, the undisturbed ones included
/// (docs/theory.md, "Disturbances and measurement errors", nonlinear modes).
pub(super) fn disturbance_hull(system: &System, p: usize) -> Option<Vec<Interval>> {
    let w = system.modes.get(p)?.disturbance.as_ref()?;
    if w.lo.iter().chain(&w.hi).all(|&v| v == 0.0) {
        return None;
    }
    w.lo.iter()
        .zip(&w.hi)
        .map(|(&l, &h)| Interval::new(l.min(0.0), h.max(0.0)))
        .collect()
}

/// The most steps per period of a tube (fewer in fuzzing builds: the same code to the same
/// refusal, quicker; an instrumented `check` ran ~140 inputs/s per job with the tubes, against
/// ~1 200 before them, fuzz/README.md).
const TUBE_STEPS: usize = if cfg!(fuzzing) { 64 } else { 1024 };

/// The most steps per period of the tubes of the bisection for a period at which they close
/// (`unbounded_with_period`): a tube that closes within them closes the same way with
/// [`TUBE_STEPS`] (the step counts are tried from 8 up, doubling), so the period found is one at
/// which R is built; one that fails costs 8 times less than with 1024.
const BISECTION_STEPS: usize = if cfg!(fuzzing) { 16 } else { 128 };

/// [`tubes`] over a period of `tau`, each mode of `nl` under its disturbance box in `ws`.
fn tubes_over(
    tau: f64,
    inner: &[Interval],
    nl: &[(usize, &[Expr], &[ast::Expr])],
    ws: &[Option<Vec<Interval>>],
    max_steps: usize,
    splits: usize,
) -> Result<Vec<Interval>, TubeError> {
    let starts = boundary_cells(inner, TUBE_CELLS);
    let hull = tubes_over_starts(tau, &starts, nl, ws, max_steps, splits)?;
    Ok(inner.iter().zip(hull).map(|(a, b)| a.hull(b)).collect())
}

/// The hull of the tubes over a period of `tau` from each of `starts` (and the starts), for
/// every mode of `nl` under its disturbance box in `ws` (aligned with `nl`).
fn tubes_over_starts(
    tau: f64,
    starts: &[Vec<Interval>],
    nl: &[(usize, &[Expr], &[ast::Expr])],
    ws: &[Option<Vec<Interval>>],
    max_steps: usize,
    splits: usize,
) -> Result<Vec<Interval>, TubeError> {
    let options = TubeOptions {
        max_steps,
        ..TubeOptions::default()
    };
    let Some(mut hull) = starts.first().cloned() else {
        return Ok(Vec::new());
    };
    for (k, (_, rhs, _)) in nl.iter().enumerate() {
        let field = TubeField::new(rhs, ws.get(k).and_then(|w| w.as_deref()));
        // In parallel over the start boxes, combined in their order (by hulls, and the first
        // failure in that order: the same result for any thread count). A failure ends the
        // work: a tube that fails costs the most (every step count up to the limit is tried),
        // and a region that failed used to compute all 256 of them (a fuzzed spec spent 17 s
        // natively). Boxes after the first failure seen so far are skipped; every box before
        // the first failure in order is still computed, so that failure is the one reported.
        let first_failure = AtomicUsize::new(usize::MAX);
        let found: Vec<Option<SplitTube>> = starts
            .par_iter()
            .enumerate()
            .map(|(i, b)| {
                if i > first_failure.load(AtomicOrdering::Relaxed) {
                    return None;
                }
                let t = enclose_split(&field, b, tau, &options, splits);
                if t.is_err() {
                    first_failure.fetch_min(i, AtomicOrdering::Relaxed);
                }
                Some(t)
            })
            .collect();
        for t in found {
            let Some(t) = t else {
                unreachable!("a box is skipped only after an earlier failure, which returned")
            };
            let t = t.map_err(|(failure, start)| TubeError {
                mode: k,
                start,
                failure,
            })?;
            for (h, t) in hull.iter_mut().zip(&t) {
                *h = h.hull(*t);
            }
        }
    }
    Ok(hull)
}

/// The hull of the tube from `b`, or where that fails, of the tubes from its two halves along
/// its widest axis, at most `splits` times deep (the adaptive part of the cover of issue 29,
/// item 1): the direct method's wrapping grows with the start box, so a box too large for one
/// enclosure may be small enough halved. The failure reported is the deepest one's, with its
/// start box: the smallest that fails.
fn enclose_split(
    field: &TubeField,
    b: &[Interval],
    tau: f64,
    options: &TubeOptions,
    splits: usize,
) -> SplitTube {
    match field.enclose(b, tau, options) {
        Ok(t) => Ok(t.hull),
        Err(e) => {
            let e = (e, b.to_vec());
            let Some(d) = (0..b.len())
                .filter(|&i| b[i].width() > 0.0)
                .max_by(|&i, &j| b[i].width().total_cmp(&b[j].width()))
            else {
                return Err(e);
            };
            if splits == 0 {
                return Err(e);
            }
            let mid = b[d].mid();
            let (mut lo, mut hi) = (b.to_vec(), b.to_vec());
            let (Some(l), Some(h)) = (Interval::new(b[d].lo(), mid), Interval::new(mid, b[d].hi()))
            else {
                return Err(e);
            };
            (lo[d], hi[d]) = (l, h);
            let a = enclose_split(field, &lo, tau, options, splits - 1)?;
            let c = enclose_split(field, &hi, tau, options, splits - 1)?;
            Ok(a.iter().zip(&c).map(|(x, y)| x.hull(*y)).collect())
        }
    }
}

/// The hull of a (split) tube, or the failure with the start box that failed.
type SplitTube = Result<Vec<Interval>, (tube::TubeFailure, Vec<Interval>)>;

/// How many times a start box whose tube fails is halved (`enclose_split`; once in fuzzing
/// builds, where each input must be quick).
const TUBE_SPLITS: usize = if cfg!(fuzzing) { 1 } else { 2 };

/// A tube that was not proven: the nonlinear mode (index into [`modes`]), the start box and why.
struct TubeError {
    mode: usize,
    start: Vec<Interval>,
    failure: tube::TubeFailure,
}

/// Where the speed bound and the tubes both fail, and a tube because f has no value on a box the
/// trajectories from a start box may reach: that, with the sub-expression and the start box
/// (which part of the domain leads there), instead of the speed bound's larger box.
fn undefined_from(
    system: &System,
    nl: &[(usize, &[Expr], &[ast::Expr])],
    e: &TubeError,
) -> Option<Error> {
    let tube::TubeFailure::Undefined { kind, at } = &e.failure else {
        return None;
    };
    let (p, rhs, source) = nl.get(e.mode)?;
    let mode = &system.modes[*p];
    // The sub-expression: the first right-hand side whose evaluation over the box fails (and
    // its own account of what fails; the tape's may be a derivative's).
    let found = rhs.iter().zip(source.iter()).find_map(|(f, src)| {
        f.eval_box(at)
            .err()
            .map(|err| (span_at(src, &err.path).unwrap_or(src.span), err.kind))
    });
    let (span, what) = found.unwrap_or((mode.span, *kind));
    Some(Error::UndefinedInRegion {
        at: span,
        mode: mode.name.clone(),
        what: what.describe(),
        region: bounds(at),
        // Undefined on the start box itself: part of the domain ⊕ ε, not reached from it.
        from: (at != &e.start).then(|| bounds(&e.start)),
    })
}

/// Where neither the speed bound nor a tube closes a period: the speed bound's
/// `region_unbounded` told with the mode whose tube failed and the longest sampling period for
/// which every tube closes (bisection on a log scale, 12 halvings between τs/4096 and τs).
fn unbounded_with_period(
    system: &System,
    inner: &[Interval],
    nl: &[(usize, &[Expr], &[ast::Expr])],
    e: &TubeError,
    errors: Vec<Error>,
) -> Vec<Error> {
    if !matches!(e.failure, tube::TubeFailure::Unbounded { .. })
        || !errors
            .iter()
            .all(|x| matches!(x, Error::RegionUnbounded { .. }))
    {
        return errors;
    }
    let tau = system.sampling.value;
    let (mut good, mut bad) = (tau / 4096.0, tau);
    let Some((p, _, _)) = nl.get(e.mode) else {
        return errors;
    };
    // Bisection (log scale) on the tube that failed alone, then every tube at the period found;
    // where another fails there, on that one from there down (at most 4 times): a tube costs
    // the most where it fails, and 13 rounds of all 256 took 17 s on a fuzzed spec.
    let ws: Vec<_> = nl
        .iter()
        .map(|(p, _, _)| disturbance_hull(system, *p))
        .collect();
    let mut failing = (e.mode, e.start.clone());
    for _ in 0..4 {
        let (mode, start) = &failing;
        let Some((_, rhs, _)) = nl.get(*mode) else {
            return errors;
        };
        let one = [(0, *rhs, &[][..])];
        let one_w = [ws[*mode].clone()];
        let close = |tau: f64| {
            tubes_over_starts(
                tau,
                std::slice::from_ref(start),
                &one,
                &one_w,
                BISECTION_STEPS,
                0,
            )
            .is_ok()
        };
        if !close(good) {
            return errors;
        }
        for _ in 0..12 {
            let mid = (good * bad).sqrt();
            if close(mid) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        // Not split: the bisection asks where the tubes close as they are, and splitting would
        // multiply the cost of every probe that fails.
        match tubes_over(good, inner, nl, &ws, BISECTION_STEPS, 0) {
            Ok(_) => {
                return vec![Error::RegionUnbounded {
                    at: system.modes[*p].span,
                    sampling: system.sampling.span,
                    mode: system.modes[*p].name.clone(),
                    closes: Some(good),
                }];
            }
            Err(other) => {
                bad = good;
                good = tau / 4096.0;
                failing = (other.mode, other.start);
            }
        }
    }
    errors
}

/// The cells of a grid over `r` that touch its boundary, for the finest grid (the same number
/// of cells per axis) with at most `most` of them.
fn boundary_cells(r: &[Interval], most: usize) -> Vec<Vec<Interval>> {
    let n = r.len() as u32;
    // Cells in the boundary layer of an mⁿ grid: mⁿ − (m − 2)ⁿ (all of them for m ≤ 2).
    let layer = |m: usize| -> Option<usize> {
        let all = m.checked_pow(n)?;
        Some(all - m.saturating_sub(2).pow(n))
    };
    // In 1-D the layer is the two end cells at every m: at most 4 096 cells per axis (and
    // 2²⁴ in all) keeps the grid, which is enumerated, finite.
    let mut per = 1usize;
    while per < 4096
        && (per + 1).checked_pow(n).is_some_and(|t| t <= 1 << 24)
        && layer(per + 1).is_some_and(|c| c <= most)
    {
        per += 1;
    }
    grid(r, per)
        .into_iter()
        .filter(|(index, _)| index.iter().any(|&j| j == 0 || j + 1 == per))
        .map(|(_, cell)| cell)
        .collect()
}

/// The nonlinear modes of the system: (mode index, right-hand sides, their source expressions).
pub fn modes(system: &System) -> Vec<(usize, &[Expr], &[ast::Expr])> {
    system
        .modes
        .iter()
        .enumerate()
        .filter_map(|(p, m)| match &m.dynamics {
            Dynamics::Nonlinear { rhs, source, .. } => Some((p, &rhs[..], &source[..])),
            Dynamics::Affine { .. } => None,
        })
        .collect()
}

fn bounds(r: &[Interval]) -> Vec<(f64, f64)> {
    r.iter().map(|i| (i.lo(), i.hi())).collect()
}

fn grow(b: &[Interval], by: &[f64]) -> Vec<Interval> {
    b.iter()
        .zip(by)
        .map(|(x, &r)| *x + Interval::symmetric(r))
        .collect()
}

/// R for ε: the intersection of the tubes' hull ⊕ margin and the speed bound's box (module
/// doc); the speed bound's error where neither is proven.
pub fn region(system: &System, epsilon: f64) -> Result<Region, Vec<Error>> {
    let speed = speed_region(system, epsilon);
    let inner = inner_domain(system, epsilon);
    let nl = modes(system);
    let hull = match tubes(system, &inner, &nl) {
        Ok(h) => h,
        Err(e) => {
            // The speed bound's region where it closes; where both fail, the tube's own
            // account of an undefined term (with the part of the domain it comes from).
            return match (speed, undefined_from(system, &nl, &e)) {
                (Ok(r), _) => Ok(r),
                (Err(_), Some(u)) => Err(vec![u]),
                (Err(errors), None) => Err(unbounded_with_period(system, &inner, &nl, &e, errors)),
            };
        }
    };
    let base = margin_of(&inner);
    let margin: Vec<f64> = base
        .iter()
        .map(|&m| (Interval::point(m) + Interval::point(epsilon) * TUBE_ROOM).hi())
        .collect();
    let room = margin.iter().copied().fold(f64::INFINITY, f64::min);
    let around = grow(&hull, &margin);
    Ok(match speed {
        Ok(r) => Region {
            region: r
                .region
                .iter()
                .zip(&around)
                .map(|(a, b)| a.intersect(*b).unwrap_or(*b))
                .collect(),
            room: room.min(r.room),
            tube: Some(hull),
            speed_box: Some(r.region.clone()),
            settling: Vec::new(),
            ..r
        },
        Err(_) => Region {
            region: around,
            inner,
            epsilon,
            room,
            tube: Some(hull),
            speed_box: None,
            settling: Vec::new(),
        },
    })
}

/// The domain ⊕ ε: where the plant states related to lattice points of the domain lie.
fn inner_domain(system: &System, epsilon: f64) -> Vec<Interval> {
    let d = &system.domain;
    (0..system.dimension())
        .map(|i| {
            Interval::new(d.lo[i], d.hi[i]).unwrap_or(Interval::ENTIRE)
                + Interval::symmetric(epsilon)
        })
        .collect()
}

/// The margin for the numerical solution: 10⁻⁶ of the width per axis.
fn margin_of(inner: &[Interval]) -> Vec<f64> {
    inner
        .iter()
        .map(|x| (x.width().max(1e-3) * 1e-6).max(1e-300))
        .collect()
}

/// The speed bound's R: the domain ⊕ ε ⊕ r ⊕ margin, r closed under one period of every
/// nonlinear mode.
fn speed_region(system: &System, epsilon: f64) -> Result<Region, Vec<Error>> {
    let n = system.dimension();
    let inner = inner_domain(system, epsilon);
    // The margin for the numerical solution, checked against e later.
    let margin = margin_of(&inner);
    let tau = Interval::point(system.sampling.value);
    let nl = modes(system);
    let mut r = vec![0.0; n];
    for _ in 0..60 {
        let with_margin: Vec<f64> = r.iter().zip(&margin).map(|(a, b)| a + b).collect();
        let big = grow(&inner, &with_margin);
        let mut need = vec![0.0f64; n];
        for (p, rhs, source) in &nl {
            let w = disturbance_hull(system, *p);
            for (i, f) in rhs.iter().enumerate() {
                let v = f.eval_box(&big).map_err(|e| {
                    vec![Error::UndefinedInRegion {
                        at: span_at(&source[i], &e.path).unwrap_or(source[i].span),
                        mode: system.modes[*p].name.clone(),
                        what: e.kind.describe(),
                        region: bounds(&big),
                        from: None,
                    }]
                })?;
                // Strictly above τs·sup|f_i + w_i| (w in W ∪ {0}).
                let v = w.as_ref().map_or(v, |w| v + w[i]);
                let s = (tau * v.mag() * (1.0 + 1.0 / 1048576.0) + 1e-300).hi();
                need[i] = need[i].max(s);
            }
        }
        if need.iter().zip(&r).all(|(a, b)| a <= b) {
            let room = (Interval::point(epsilon)
                + margin.iter().copied().fold(f64::INFINITY, f64::min))
            .lo();
            return Ok(Region {
                region: big,
                inner,
                epsilon,
                room,
                tube: None,
                speed_box: None,
                settling: Vec::new(),
            });
        }
        let scale: f64 = inner.iter().map(|x| x.width()).fold(1.0, f64::max);
        if need.iter().any(|x| !x.is_finite() || *x > 1e6 * scale) {
            break;
        }
        for i in 0..n {
            r[i] = r[i].max(need[i] * 1.0625);
        }
    }
    Err(nl
        .iter()
        .take(1)
        .map(|(p, _, _)| Error::RegionUnbounded {
            at: system.modes[*p].span,
            sampling: system.sampling.span,
            mode: system.modes[*p].name.clone(),
            closes: None,
        })
        .collect())
}

/// κ_p on R for nonlinear mode p (index `p`, right-hand sides `rhs`, source `source`), with
/// its certificate matrix `m`.
pub fn contraction(
    system: &System,
    p: usize,
    rhs: &[Expr],
    source: &[ast::Expr],
    m: &DMatrix<f64>,
    r: &Region,
    certificate: Span,
) -> Result<region::RegionProof, Error> {
    let mode = &system.modes[p];
    let options = RegionOptions::default();
    let at_row = |row: usize, path: &[usize]| span_at(&source[row], path).unwrap_or(mode.span);
    let proof = region::prove_contraction(rhs, m, &r.region, &options);
    // On the speed bound's box (which contains R) too, where R is smaller: the better κ. Its
    // budget is 4 times the boxes R's proof took, at least 5 000 (a larger box that does not
    // contract would otherwise spend the whole budget for nothing).
    let proof = match (proof, &r.speed_box) {
        (Ok(a), Some(b)) if b != &r.region => {
            let second = RegionOptions {
                max_boxes: options.max_boxes.min((4 * a.evaluated).max(5_000)),
                ..options
            };
            match region::prove_contraction(rhs, m, b, &second) {
                Ok(o) if o.kappa > a.kappa => Ok(o),
                _ => Ok(a),
            }
        }
        (p, _) => p,
    };
    proof.map_err(|f| match f {
        RegionFailure::NotContracting {
            region_box, point, ..
        } => {
            let in_domain = point
                .iter()
                .enumerate()
                .all(|(i, &x)| system.domain.lo[i] <= x && x <= system.domain.hi[i]);
            let unstable = unstable_at(rhs, &point);
            Error::NotContractingRegion {
                at: mode.span,
                certificate,
                mode: mode.name.clone(),
                region_box: bounds(&region_box),
                hint: Box::new(crate::diag::ContractionHint {
                    edge: unstable
                        .is_none()
                        .then(|| contracting_edge(system, rhs, m, &point))
                        .flatten(),
                    from: (!in_domain && unstable.is_none())
                        .then(|| {
                            reached_from(
                                rhs,
                                disturbance_hull(system, p).as_deref(),
                                &r.inner,
                                system.sampling.value,
                                &region_box,
                            )
                        })
                        .flatten()
                        .map(|b| bounds(&b)),
                }),
                unstable,
                in_domain,
                point: point.clone(),
                margin: margin_at(rhs, m, &point),
            }
        }
        RegionFailure::Undefined {
            undefined, point, ..
        } => Error::UndefinedInRegion {
            at: at_row(undefined.row, &undefined.error.path),
            mode: mode.name.clone(),
            what: undefined.error.kind.describe(),
            region: point.iter().map(|&x| (x, x)).collect(),
            from: None,
        },
        RegionFailure::Budget {
            evaluated,
            region_box,
            point,
            margin,
            undefined,
            ..
        } => match undefined {
            Some(u) => Error::UndefinedInRegion {
                at: at_row(u.row, &u.error.path),
                mode: mode.name.clone(),
                what: u.error.kind.describe(),
                region: bounds(&region_box),
                from: None,
            },
            None => Error::RegionBudget {
                at: mode.span,
                mode: mode.name.clone(),
                evaluated,
                region_box: bounds(&region_box),
                point,
                margin,
                region: bounds(&r.region),
            },
        },
        RegionFailure::Invalid(why) => Error::RegionBudget {
            at: mode.span,
            mode: why.into(),
            evaluated: 0,
            region_box: bounds(&r.region),
            point: Vec::new(),
            margin: f64::NAN,
            region: bounds(&r.region),
        },
    })
}

/// Where the float rate −λmax(JᵀM + MJ, M)/2 falls to 0 on the segment from the domain's centre
/// to `x` (bisection; for a diagnostic), if it is positive at the centre.
fn contracting_edge(
    system: &System,
    rhs: &[Expr],
    m: &DMatrix<f64>,
    x: &[f64],
) -> Option<Vec<f64>> {
    let d = &system.domain;
    let c: Vec<f64> = (0..x.len())
        .map(|i| d.lo[i] / 2.0 + d.hi[i] / 2.0)
        .collect();
    let at = |t: f64| -> Vec<f64> { c.iter().zip(x).map(|(a, b)| a + t * (b - a)).collect() };
    // (A NaN rate at the centre is no start either.)
    let at_centre = margin_at(rhs, m, &c);
    if at_centre.is_nan() || at_centre <= 0.0 {
        return None;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..40 {
        let mid = (lo + hi) / 2.0;
        if margin_at(rhs, m, &at(mid)) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(at(lo))
}

/// The first start box of the tubes (the boundary cells of `inner`, the domain ⊕ ε) whose tube
/// over one period meets the box `x`, where one does (for a diagnostic: which part of the
/// domain leads there).
fn reached_from(
    rhs: &[Expr],
    w: Option<&[Interval]>,
    inner: &[Interval],
    tau: f64,
    x: &[Interval],
) -> Option<Vec<Interval>> {
    let starts = boundary_cells(inner, TUBE_CELLS);
    let field = TubeField::new(rhs, w);
    let options = TubeOptions {
        max_steps: TUBE_STEPS,
        ..TubeOptions::default()
    };
    let holds: Vec<bool> = starts
        .par_iter()
        .map(|b| {
            field
                .enclose(b, tau, &options)
                .is_ok_and(|t| t.hull.iter().zip(x).all(|(a, b)| a.intersect(*b).is_some()))
        })
        .collect();
    starts
        .into_iter()
        .zip(holds)
        .find(|(_, h)| *h)
        .map(|(b, _)| b)
}

/// The largest real part of the eigenvalues of J at a point where it is ≥ 0 (float, for a
/// diagnostic): there no metric contracts (JᵀM + MJ ⪯ −2κM with κ > 0 makes every eigenvalue's
/// real part ≤ −κ).
fn unstable_at(rhs: &[Expr], z: &[f64]) -> Option<f64> {
    let j = crate::model::diff::Jacobian::of(rhs).eval(z);
    let top = j
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    (top >= 0.0).then_some(top)
}

/// The float margin −λmax(JᵀM + MJ, M)/2 at a point, for a diagnostic.
fn margin_at(rhs: &[Expr], m: &DMatrix<f64>, z: &[f64]) -> f64 {
    let j = crate::model::diff::Jacobian::of(rhs).eval(z);
    let g = j.transpose() * m + m * &j;
    super::quadratic::pencil_estimate(&g, m).map_or(f64::NAN, |(_, top)| -top / 2.0)
}

/// A box cut into a grid of at most `most` cells: the sub-boxes of R the step bounds are taken
/// over.
pub(super) fn cells(r: &[Interval], most: usize) -> Vec<Vec<Interval>> {
    let n = r.len();
    // The largest m with mⁿ ≤ most (integers: no rounding of most^(1/n)).
    let mut per = 1usize;
    while (per + 1).checked_pow(n as u32).is_some_and(|t| t <= most) {
        per += 1;
    }
    grid(r, per).into_iter().map(|(_, cell)| cell).collect()
}

/// The `per`ⁿ cells of a grid over `r`, each with its index per axis.
fn grid(r: &[Interval], per: usize) -> Vec<(Vec<usize>, Vec<Interval>)> {
    let n = r.len();
    let total = per.pow(n as u32);
    (0..total)
        .map(|mut k| {
            let mut index = Vec::with_capacity(n);
            let cell = (0..n)
                .map(|i| {
                    let j = k % per;
                    k /= per;
                    index.push(j);
                    let (lo, w) = (r[i].lo(), r[i].width());
                    let a = if j == 0 {
                        lo
                    } else {
                        lo + w * j as f64 / per as f64
                    };
                    let b = if j + 1 == per {
                        r[i].hi()
                    } else {
                        lo + w * (j + 1) as f64 / per as f64
                    };
                    // Neighbouring cells overlap by rounding, never leave a gap: the ends are
                    // the same floats.
                    Interval::new(a.min(b), b.max(a)).unwrap_or(r[i])
                })
                .collect();
            (index, cell)
        })
        .collect()
}

/// ‖v‖₂ rounded up.
fn norm(v: &[f64]) -> f64 {
    v.iter()
        .fold(Interval::ZERO, |acc, &x| acc + Interval::point(x).square())
        .sqrt()
        .map_or(f64::INFINITY, |s| s.hi())
}

/// The integrator of one mode and its proven post error, for posts from lattice points whose
/// coordinates are within `reach` (per axis) of 0. `spectrum` is (λmin, λmax) of M_p, proven.
/// The error of S steps in the M_p-norm is at most E₀ + S·√λmax·‖ℓ‖, ℓ the per-step bound
/// (remainder + rounding), E₀ = √λmax·u·‖reach‖ the rounding of the lattice coordinates; in
/// the Euclidean norm divide by √λmin.
#[allow(clippy::too_many_arguments)]
pub fn flow(
    system: &System,
    p: usize,
    rhs: &[Expr],
    source: &[ast::Expr],
    r: &Region,
    spectrum: (f64, f64),
    reach: &[f64],
    eta_scale: f64,
) -> Result<(TaylorFlow, f64, f64, f64), Error> {
    let tau = system.sampling.value;
    let (lmin, lmax) = (Interval::point(spectrum.0), Interval::point(spectrum.1));
    let (Some(smin), Some(smax)) = (lmin.sqrt(), lmax.sqrt()) else {
        return Err(flow_error(
            system,
            p,
            source,
            None,
            f64::INFINITY,
            eta_scale,
        ));
    };
    let e0 = smax * (Interval::point(UNIT_ROUNDOFF) * norm(reach));
    let grid = cells(&r.region, 64);
    let target = TARGET * eta_scale;
    // The trajectory from a computed point y_k stays within e of the exact one from the
    // lattice point q ∈ C, which stays in C ⊕ r (and in the tubes' hull); R holds both
    // widened by `room`, so e ≤ room keeps it in R (docs/theory.md, "S steps").
    let allowed = r.room;
    let mut best: Option<(TaylorFlow, f64, f64, f64)> = None;
    let mut steps = 1;
    while steps <= MAX_STEPS {
        let fl = TaylorFlow::new(crate::model::tape::compile(rhs), tau, ORDER, steps);
        let (mut tail, mut rho) = (vec![0.0f64; rhs.len()], vec![0.0f64; rhs.len()]);
        for cell in &grid {
            let t = fl.remainder(cell);
            let q = fl.rounding(cell);
            match (t, q) {
                (Ok(t), Ok(q)) => {
                    for i in 0..rhs.len() {
                        tail[i] = tail[i].max(t[i]);
                        rho[i] = rho[i].max(q[i]);
                    }
                }
                (Err(f), _) | (_, Err(f)) => {
                    return Err(flow_error(
                        system,
                        p,
                        source,
                        Some(f.kind),
                        f64::NAN,
                        eta_scale,
                    ));
                }
            }
        }
        let per_step: Vec<f64> = tail
            .iter()
            .zip(&rho)
            .map(|(a, b)| (Interval::point(*a) + *b).hi())
            .collect();
        let total = (e0 + smax * (Interval::point(steps as f64) * norm(&per_step))) / smin;
        let e = total.hi();
        let found = (fl, e, norm(&tail), norm(&rho));
        let better = best.as_ref().is_none_or(|b| e < b.1);
        if better {
            best = Some(found);
        }
        if e <= target {
            break;
        }
        steps *= 2;
    }
    match best {
        Some(b) if b.1.is_finite() && b.1 <= 0.1 * eta_scale.max(0.0) && b.1 <= allowed => Ok(b),
        Some(b) => Err(flow_error(system, p, source, None, b.1, eta_scale)),
        None => Err(flow_error(
            system,
            p,
            source,
            None,
            f64::INFINITY,
            eta_scale,
        )),
    }
}

fn flow_error(
    system: &System,
    p: usize,
    _source: &[ast::Expr],
    kind: Option<DomainKind>,
    bound: f64,
    eta_scale: f64,
) -> Error {
    let mode = &system.modes[p];
    Error::FlowErrorUnproven {
        at: mode.span,
        mode: mode.name.clone(),
        what: kind.map(DomainKind::describe),
        bound,
        eta: eta_scale,
    }
}
