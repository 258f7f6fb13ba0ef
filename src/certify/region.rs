//! The contraction certificate of a nonlinear mode over a region (issue 10, item 3): a proof
//! that J(z)ᵀM + MJ(z) ⪯ −2κM for every z in a box R, J the (generalized) Jacobian of the
//! mode's right-hand side, and the proven κ rounded down.
//!
//! Method (docs/theory.md, "Nonlinear modes (in progress)"): R is bisected adaptively, always
//! splitting the box with the worst bound (ties by creation order, so the result is the same on
//! every machine and thread count: the search is sequential). On each box the interval
//! Jacobian J = J_c ± J_r gives S(J) = −(JᵀM + MJ) − 2κM = S₀ − Δ with S₀ formed from the float
//! midpoints J_c (enclosed to an ulp by exact dot products) and |Δ| ≤ R = J_rᵀ|M| + |M|J_r, so
//! λmin(S(J)) ≥ λmin(S₀) − ρ(R) ≥ λmin(S₀) − r for r ≥ min(‖R‖_∞, ‖R‖_F) rounded up; the
//! box is proven for κ when S₀ − rI ≻ 0 by the interval Cholesky test. The search stops when
//! every box is proven and the worst proven κ is within `tolerance` of the smallest float κ
//! seen at a box centre (an estimate of the true minimum over R from above), or fails: at a
//! centre where the float margin is ≤ 0 (not contracting there), where f or J is undefined at
//! a centre, or past the box budget.
//!
//! What it is not: not wired into `certify::check` yet (nonlinear modes are still refused by
//! the pipeline), not a search for M (M is given), and not the excursion or flow-error bounds
//! the region must also account for.

use super::quadratic::{pencil_estimate, prove_below};
use crate::model::diff::{Jacobian, JacobianError};
use crate::model::expr::{EvalError, Expr};
use crate::numerics::interval::{IMatrix, Interval, UNIT_ROUNDOFF};
use nalgebra::DMatrix;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// How far the search may go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegionOptions {
    /// At most this many boxes are evaluated (the region itself counts as one).
    pub max_boxes: usize,
    /// Stop when the proven κ ≥ (1 − tolerance)·(the smallest float κ at a box centre); 1 stops
    /// as soon as some κ > 0 is proven everywhere, 0 refines until the budget.
    pub tolerance: f64,
}

impl Default for RegionOptions {
    fn default() -> Self {
        RegionOptions {
            // Fuzzing builds (cargo fuzz sets `--cfg fuzzing`) give up 50 times sooner: the
            // same code to the same refusal, where an instrumented build spent 13 s per input
            // on 100 000 boxes (fuzz/README.md).
            max_boxes: if cfg!(fuzzing) { 2_000 } else { 100_000 },
            tolerance: 0.01,
        }
    }
}

/// A proven contraction rate over the region.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionProof {
    /// κ > 0 with J(z)ᵀM + MJ(z) ⪯ −2κM for every z in the region, proven (the worst box's
    /// bound).
    pub kappa: f64,
    /// The smallest float κ at a box centre: the true minimum over the region is at most about
    /// this (an estimate, not a bound).
    pub kappa_estimate: f64,
    /// The boxes of the final cover.
    pub boxes: usize,
    /// The boxes evaluated (the cover and every box split on the way).
    pub evaluated: usize,
    /// The box whose bound is `kappa`.
    pub worst: Vec<Interval>,
}

/// f_row or its Jacobian may be undefined somewhere in a box.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Undefined {
    /// The equation (state index) whose right-hand side fails; `error.path` is a path in it.
    pub row: usize,
    pub error: EvalError,
}

/// Why no κ > 0 was proven.
#[derive(Clone, Debug, PartialEq)]
pub enum RegionFailure {
    /// At `point` (the centre of `region_box`) the float margin — the largest κ for which the
    /// inequality holds at that point, −λmax(JᵀM + MJ, M)/2 — is ≤ 0: the mode does not
    /// contract there in the metric M (up to float error).
    NotContracting {
        region_box: Vec<Interval>,
        point: Vec<f64>,
        margin: f64,
    },
    /// f or its Jacobian is undefined (or not differentiable) at `point`, the centre of
    /// `region_box`.
    Undefined {
        region_box: Vec<Interval>,
        point: Vec<f64>,
        undefined: Undefined,
    },
    /// The budget ran out. The worst box left, its centre and the float margin there, and, if
    /// the box was not proven because f or J may be undefined in it, where.
    Budget {
        evaluated: usize,
        region_box: Vec<Interval>,
        point: Vec<f64>,
        margin: f64,
        undefined: Option<Undefined>,
        /// The best κ proven on that box, if any (then only the tolerance was not met).
        proven: Option<f64>,
    },
    /// The inputs do not fit: sizes differ, the region is not finite, or M is not symmetric
    /// positive definite (float check; `certify` proves M ≻ 0 on its own).
    Invalid(&'static str),
}

/// One box of the cover and what is known on it.
struct Cell {
    region_box: Vec<Interval>,
    centre: Vec<f64>,
    margin: f64,
    /// The proven κ on the box, if any (> 0).
    proven: Option<f64>,
    /// The float estimate of the best κ the test could prove on the box (ordering only).
    estimate: f64,
    undefined: Option<Undefined>,
    id: u64,
}

impl Cell {
    /// Worse first: unproven before proven, then by bound, then by age.
    fn key(&self) -> (bool, f64, u64) {
        match self.proven {
            Some(k) => (true, k, self.id),
            None if self.undefined.is_some() => (false, f64::NEG_INFINITY, self.id),
            None => (false, self.estimate, self.id),
        }
    }
}

impl PartialEq for Cell {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Cell {}

impl PartialOrd for Cell {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cell {
    /// Reversed, so that the max-heap pops the worst cell.
    fn cmp(&self, other: &Self) -> Ordering {
        let (a, b) = (self.key(), other.key());
        b.0.cmp(&a.0).then(b.1.total_cmp(&a.1)).then(b.2.cmp(&a.2))
    }
}

/// Proves J(z)ᵀM + MJ(z) ⪯ −2κM for every z in `region` (one interval per state variable), J
/// the Jacobian of `rhs` (ẋ_i = rhs[i]); returns the proven κ > 0 or where the proof fails.
/// Deterministic; never runs past `options.max_boxes` box evaluations.
pub fn prove_contraction(
    rhs: &[Expr],
    m: &DMatrix<f64>,
    region: &[Interval],
    options: &RegionOptions,
) -> Result<RegionProof, RegionFailure> {
    let n = rhs.len();
    if m.nrows() != n || m.ncols() != n || region.len() != n || n == 0 {
        return Err(RegionFailure::Invalid(
            "sizes of f, M and the region differ",
        ));
    }
    if !region.iter().all(|r| r.is_finite()) {
        return Err(RegionFailure::Invalid("the region is not bounded"));
    }
    if *m != m.transpose() || m.clone().cholesky().is_none() {
        return Err(RegionFailure::Invalid(
            "M is not symmetric positive definite",
        ));
    }
    let search = Search {
        rhs,
        jac: Jacobian::of(rhs),
        m,
        region,
    };
    let mut heap = BinaryHeap::new();
    let mut next_id = 0u64;
    let mut kappa_estimate = f64::INFINITY;
    let mut evaluated = 0usize;
    let mut push = |b: Vec<Interval>,
                    heap: &mut BinaryHeap<Cell>,
                    evaluated: &mut usize,
                    kappa_estimate: &mut f64|
     -> Result<(), RegionFailure> {
        let cell = search.assess(b, next_id)?;
        next_id += 1;
        *evaluated += 1;
        *kappa_estimate = kappa_estimate.min(cell.margin);
        heap.push(cell);
        Ok(())
    };
    push(
        region.to_vec(),
        &mut heap,
        &mut evaluated,
        &mut kappa_estimate,
    )?;
    loop {
        let Some(worst) = heap.peek() else {
            unreachable!("the cover is never empty")
        };
        if let Some(k) = worst.proven {
            // Every other box is proven with a bound ≥ k.
            if k >= (1.0 - options.tolerance) * kappa_estimate {
                return Ok(RegionProof {
                    kappa: k,
                    kappa_estimate,
                    boxes: heap.len(),
                    evaluated,
                    worst: worst.region_box.clone(),
                });
            }
        }
        if evaluated + 2 > options.max_boxes {
            return Err(RegionFailure::Budget {
                evaluated,
                region_box: worst.region_box.clone(),
                point: worst.centre.clone(),
                margin: worst.margin,
                undefined: worst.undefined.clone(),
                proven: worst.proven,
            });
        }
        let Some(worst) = heap.pop() else {
            unreachable!()
        };
        let d = search.split_dimension(&worst);
        let (a, b) = halves(&worst.region_box, d);
        push(a, &mut heap, &mut evaluated, &mut kappa_estimate)?;
        push(b, &mut heap, &mut evaluated, &mut kappa_estimate)?;
    }
}

/// The two halves of `b` along dimension `d` (they share the midpoint face).
fn halves(b: &[Interval], d: usize) -> (Vec<Interval>, Vec<Interval>) {
    let mid = b[d].mid();
    let (mut lo, mut hi) = (b.to_vec(), b.to_vec());
    lo[d] = Interval::new(b[d].lo(), mid).unwrap_or(b[d]);
    hi[d] = Interval::new(mid, b[d].hi()).unwrap_or(b[d]);
    (lo, hi)
}

struct Search<'a> {
    rhs: &'a [Expr],
    jac: Jacobian,
    m: &'a DMatrix<f64>,
    region: &'a [Interval],
}

impl Search<'_> {
    fn assess(&self, region_box: Vec<Interval>, id: u64) -> Result<Cell, RegionFailure> {
        let centre: Vec<f64> = region_box.iter().map(|r| r.mid()).collect();
        let at_centre: Vec<Interval> = centre.iter().map(|&c| Interval::point(c)).collect();
        // A failure at the centre is a real one (up to the enclosure of one point).
        if let Err(undefined) = self.evaluate(&at_centre) {
            return Err(RegionFailure::Undefined {
                region_box,
                point: centre,
                undefined,
            });
        }
        let margin = self.margin_at(&centre);
        if margin.is_nan() || margin <= 0.0 {
            return Err(RegionFailure::NotContracting {
                region_box,
                point: centre,
                margin,
            });
        }
        let (proven, estimate, undefined) = match self.evaluate(&region_box) {
            Ok(j) => {
                let (proven, estimate) = prove_box(&j, self.m);
                (proven, estimate, None)
            }
            Err(u) => (None, f64::NEG_INFINITY, Some(u)),
        };
        Ok(Cell {
            region_box,
            centre,
            margin,
            proven,
            estimate,
            undefined,
            id,
        })
    }

    /// f and J enclosed on the box: f is evaluated too, because the Jacobian's folding
    /// (0·x = 0) can drop a sub-expression that is undefined.
    fn evaluate(&self, b: &[Interval]) -> Result<IMatrix, Undefined> {
        for (row, f) in self.rhs.iter().enumerate() {
            f.eval_box(b).map_err(|error| Undefined { row, error })?;
        }
        self.jac
            .eval_box(b)
            .map_err(|JacobianError { row, error, .. }| Undefined { row, error })
    }

    /// The float κ at a point: −λmax(JᵀM + MJ, M)/2 (−∞ if it cannot be formed).
    fn margin_at(&self, z: &[f64]) -> f64 {
        let j = self.jac.eval(z);
        let g = j.transpose() * self.m + self.m * &j;
        match pencil_estimate(&g, self.m) {
            Some((_, top)) if top.is_finite() => -top / 2.0,
            _ => f64::NEG_INFINITY,
        }
    }

    /// The dimension to split: where halving reduces the radius bound r the most (measured by
    /// collapsing each dimension to its midpoint); the widest relative to the region when that
    /// says nothing (a box where f or J may be undefined, or no dimension helps).
    fn split_dimension(&self, cell: &Cell) -> usize {
        let n = cell.region_box.len();
        let relative = |d: usize| {
            let w = self.region[d].width();
            if w > 0.0 {
                cell.region_box[d].width() / w
            } else {
                0.0
            }
        };
        let widest = (0..n)
            .max_by(|&a, &b| relative(a).total_cmp(&relative(b)).then(b.cmp(&a)))
            .unwrap_or(0);
        if cell.undefined.is_some() {
            return widest;
        }
        let Ok(full) = self.jac.eval_box(&cell.region_box) else {
            return widest;
        };
        let r_full = radius_bound(&full, self.m);
        let mut best = (0.0, widest);
        for d in 0..n {
            if relative(d) == 0.0 {
                continue;
            }
            let mut b = cell.region_box.clone();
            b[d] = Interval::point(b[d].mid());
            if let Ok(j) = self.jac.eval_box(&b) {
                let gain = r_full - radius_bound(&j, self.m);
                if gain > best.0 {
                    best = (gain, d);
                }
            }
        }
        best.1
    }
}

/// The midpoint and radius matrices of J: J ⊆ J_c ± J_r entrywise (J_r rounded up).
fn centre_radius(j: &IMatrix) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = j.rows();
    (
        DMatrix::from_fn(n, n, |a, b| j.get(a, b).mid()),
        DMatrix::from_fn(n, n, |a, b| j.get(a, b).rad()),
    )
}

/// r ≥ ρ(R) for R = J_rᵀ|M| + |M|J_r (symmetric, ≥ 0): min(‖R‖_∞, ‖R‖_F), every sum rounded
/// up (the lower triangle is computed and mirrored: R_ij = R_ji in exact arithmetic).
fn radius_bound(j: &IMatrix, m: &DMatrix<f64>) -> f64 {
    let n = j.rows();
    let (_, jr) = centre_radius(j);
    let mut r = DMatrix::zeros(n, n);
    for a in 0..n {
        for b in 0..=a {
            let s = (0..n).fold(Interval::ZERO, |acc, k| {
                acc + Interval::point(jr[(k, a)]) * Interval::point(m[(k, b)].abs())
                    + Interval::point(m[(a, k)].abs()) * Interval::point(jr[(k, b)])
            });
            r[(a, b)] = s.hi();
            r[(b, a)] = s.hi();
        }
    }
    let inf = (0..n)
        .map(|a| {
            (0..n)
                .fold(Interval::ZERO, |acc, b| acc + Interval::point(r[(a, b)]))
                .hi()
        })
        .fold(0.0, f64::max);
    let frobenius = r
        .iter()
        .fold(Interval::ZERO, |acc, &x| acc + Interval::point(x).square())
        .sqrt()
        .map_or(f64::INFINITY, Interval::hi);
    if inf.is_nan() || frobenius.is_nan() {
        f64::INFINITY
    } else {
        inf.min(frobenius)
    }
}

/// The entries of S₀(κ) − rI = −(J_cᵀM + MJ_c) − 2κM − rI, each enclosed by an exact dot
/// product of the f64 entries (as `quadratic::decay_rate` forms its matrix) minus r.
fn shifted_decay_matrix(jc: &DMatrix<f64>, m: &DMatrix<f64>, kappa: f64, r: f64) -> IMatrix {
    let n = jc.nrows();
    let two_kappa = 2.0 * kappa; // exact
    IMatrix::from_fn(n, n, |i, j| {
        let s = Interval::dot(
            (0..n)
                .flat_map(|k| [(-jc[(k, i)], m[(k, j)]), (-m[(i, k)], jc[(k, j)])])
                .chain(std::iter::once((-two_kappa, m[(i, j)]))),
        );
        if i == j { s - Interval::point(r) } else { s }
    })
}

/// The best κ > 0 proven on a box with interval Jacobian `j` (None if none), and the float
/// estimate it started from: the largest κ with S₀(0) − rI − 2κM ≻ 0, i.e. half the smallest
/// eigenvalue of the pencil (S₀(0) − rI, M).
fn prove_box(j: &IMatrix, m: &DMatrix<f64>) -> (Option<f64>, f64) {
    let n = j.rows();
    let (jc, _) = centre_radius(j);
    if !jc.iter().all(|x| x.is_finite()) {
        return (None, f64::NEG_INFINITY);
    }
    let r = radius_bound(j, m);
    if !r.is_finite() {
        return (None, f64::NEG_INFINITY);
    }
    let s0 = shifted_decay_matrix(&jc, m, 0.0, r);
    let s0 = DMatrix::from_fn(n, n, |a, b| s0.get(a, b).mid());
    let s0 = (&s0 + s0.transpose()) / 2.0;
    let estimate = match pencil_estimate(&s0, m) {
        Some((bottom, _)) => bottom / 2.0,
        None => return (None, f64::NEG_INFINITY),
    };
    if estimate.is_nan() || estimate <= 0.0 {
        return (None, estimate);
    }
    let (lmin, _) = super::quadratic::estimate(m);
    let scale = (s0.norm() + 2.0 * estimate * m.norm()) / lmin.max(f64::MIN_POSITIVE);
    let proven = prove_below(estimate, UNIT_ROUNDOFF * scale, 0.0, |k| {
        shifted_decay_matrix(&jc, m, k, r).is_positive_definite()
    });
    (proven, estimate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::certify::quadratic::decay_rate;
    use crate::syntax::ast::BinOp;

    fn iv(a: f64, b: f64) -> Interval {
        Interval::new(a, b).unwrap()
    }

    /// ẋ = A x + b written as expression trees.
    fn affine(a: &DMatrix<f64>, b: &[f64]) -> Vec<Expr> {
        let n = a.nrows();
        (0..n)
            .map(|i| {
                (0..n).fold(Expr::Const(b[i]), |acc, j| {
                    Expr::Binary(
                        BinOp::Add,
                        Box::new(acc),
                        Box::new(Expr::Binary(
                            BinOp::Mul,
                            Box::new(Expr::Const(a[(i, j)])),
                            Box::new(Expr::State(j)),
                        )),
                    )
                })
            })
            .collect()
    }

    #[test]
    fn an_affine_mode_needs_one_box_and_matches_the_affine_proof() {
        let a = DMatrix::from_row_slice(2, 2, &[-0.25, 1.0, -2.0, -0.25]);
        let m = DMatrix::from_row_slice(2, 2, &[2.0, 0.0, 0.0, 1.0]);
        let region = [iv(-6.0, 6.0), iv(-4.0, 4.0)];
        let p = prove_contraction(
            &affine(&a, &[-0.25, -2.0]),
            &m,
            &region,
            &Default::default(),
        )
        .unwrap();
        let k = decay_rate(&a, &m).unwrap();
        assert_eq!(p.boxes, 1);
        assert!((p.kappa - k).abs() <= 1e-12 * k, "{} vs {k}", p.kappa);
    }

    #[test]
    fn invalid_inputs_are_refused() {
        let rhs = vec![Expr::State(0)];
        let m = DMatrix::from_row_slice(1, 1, &[-1.0]);
        let r = prove_contraction(&rhs, &m, &[iv(0.0, 1.0)], &Default::default());
        assert!(matches!(r, Err(RegionFailure::Invalid(_))));
        let m = DMatrix::from_row_slice(1, 1, &[1.0]);
        let r = prove_contraction(&rhs, &m, &[Interval::ENTIRE], &Default::default());
        assert!(matches!(r, Err(RegionFailure::Invalid(_))));
    }

    #[test]
    fn radius_bound_is_zero_for_point_jacobians() {
        let j = IMatrix::from_matrix(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]));
        let m = DMatrix::identity(2, 2);
        assert_eq!(radius_bound(&j, &m), 0.0);
        let mut w = j.clone();
        w.set(0, 1, iv(1.0, 3.0));
        // J_r has one entry 1: R = J_rᵀ + J_r = [[0, 1], [1, 0]], ‖R‖_∞ = 1, ‖R‖_F = √2.
        assert_eq!(radius_bound(&w, &m), 1.0);
    }
}
