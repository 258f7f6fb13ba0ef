//! The matrices a nonlinear mode's Jacobian ranges over on the region R, for `lyapunov … auto`
//! (issue 29, item 3): the search of [`super::search`] asks for one decay LMI per matrix.
//!
//! - **Vertices** (first choice): R is cut into a grid of cells, the Jacobian enclosed on each
//!   cell as an interval matrix ([`crate::model::diff::Jacobian::eval_box`]), and the vertex
//!   matrices of every cell's interval matrix taken (each entry at its lower or upper end).
//!   AᵀM + MA ⪯ −2κM is convex in A, so an M that satisfies it at every vertex satisfies it on
//!   each cell's whole interval matrix, and so at every Jacobian on R: the search's κ is then a
//!   rate over all of R (up to the solver's float error). Cells keep the entries' correlation
//!   that one interval matrix over all of R loses (on two tanks, ∂f₁/∂h₁ and ∂f₂/∂h₁ are the
//!   same term with opposite signs).
//! - **Samples** (fallback): the point Jacobians at the centres of a grid over R, where the
//!   vertices are too many (more than the budget per cell), undefined on some cell (the Jacobian
//!   of √h at h = 0), or admit no certificate (a vertex need not be a Jacobian of the mode: the
//!   interval matrix over a cell is wider than the set of its Jacobians, and one unstable
//!   vertex makes the LMIs infeasible).
//!
//! Neither is trusted: the matrices found go through the checks of a user's, and κ_p is proven
//! on R by [`super::region::prove_contraction`] (docs/theory.md, "Certificates for nonlinear
//! modes").

use crate::model::diff::Jacobian;
use crate::model::expr::Expr;
use crate::numerics::interval::Interval;
use nalgebra::DMatrix;
use std::collections::HashSet;

/// The most matrices per mode (fewer in fuzzing builds, where each input must be quick). Each
/// is one LMI of the search's every SDP (a solve's time grows about linearly with them: 0.07 s
/// for 51 2×2 LMIs, 0.8 s for 516); on the pendulum 17 and 172 vertex matrices per mode gave the
/// same M to six digits.
pub const MOST: usize = if cfg!(fuzzing) { 16 } else { 64 };
/// The most matrices per mode for multiple certificates, whose search solves about 25 times
/// more SDPs than the common one (938 on specs/tanks.sw with a dwell time, 6 s with 64 per
/// mode).
pub const MOST_MULTIPLE: usize = if cfg!(fuzzing) { 4 } else { 16 };

/// How a mode's matrices were chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// The vertex matrices of the interval Jacobian on each cell of a grid over R.
    Vertices,
    /// The Jacobian at the centre of each cell of a grid over R.
    Samples,
}

impl Kind {
    /// The name in `check --json` (docs/check-json.md).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Vertices => "vertices",
            Kind::Samples => "samples",
        }
    }
}

/// A nonlinear mode's matrices over R.
#[derive(Clone, Debug)]
pub struct Polytope {
    pub kind: Kind,
    pub matrices: Vec<DMatrix<f64>>,
    /// For each matrix, the point of R it belongs to (a sample, or its cell's centre): where
    /// an unstable matrix is reported.
    pub points: Vec<Vec<f64>>,
    /// The cells of the grid over R.
    pub cells: usize,
}

/// The vertex matrices of the interval Jacobian of `rhs` on the cells of a grid over `r`, at
/// most `most` of them; `None` where one cell's interval matrix alone has more vertices or
/// the Jacobian may be undefined on a cell.
pub fn vertices(rhs: &[Expr], r: &[Interval], most: usize) -> Option<Polytope> {
    let jac = Jacobian::of(rhs);
    let whole = jac.eval_box(r).ok()?;
    let n = r.len();
    let wide = (0..n * n)
        .filter(|&k| !whole.get(k / n, k % n).is_point())
        .count();
    // Each cell has at most 2^wide vertices (an entry that is a point on R is one on a cell).
    let per_cell = 1usize.checked_shl(wide as u32).filter(|&v| v <= most)?;
    let cells = cells_along(&jac, r, most / per_cell);
    let mut seen = HashSet::new();
    let mut out = Polytope {
        kind: Kind::Vertices,
        matrices: Vec::new(),
        points: Vec::new(),
        cells: cells.len(),
    };
    for cell in &cells {
        let j = jac.eval_box(cell).ok()?;
        if (0..n * n).any(|k| !j.get(k / n, k % n).is_finite()) {
            return None;
        }
        let entries: Vec<usize> = (0..n * n)
            .filter(|&k| !j.get(k / n, k % n).is_point())
            .collect();
        let centre: Vec<f64> = cell.iter().map(|x| x.mid()).collect();
        for mask in 0..1usize << entries.len() {
            let mut v = DMatrix::from_fn(n, n, |a, b| j.get(a, b).lo());
            for (bit, &k) in entries.iter().enumerate() {
                if mask >> bit & 1 == 1 {
                    v[(k / n, k % n)] = j.get(k / n, k % n).hi();
                }
            }
            push_new(&mut out, &mut seen, v, &centre);
        }
    }
    Some(out)
}

/// The Jacobian of `rhs` at the centres of the cells of a grid over `r` (at most `most`),
/// where it is finite.
pub fn samples(rhs: &[Expr], r: &[Interval], most: usize) -> Polytope {
    let jac = Jacobian::of(rhs);
    let cells = cells_along(&jac, r, most);
    let mut seen = HashSet::new();
    let mut out = Polytope {
        kind: Kind::Samples,
        matrices: Vec::new(),
        points: Vec::new(),
        cells: cells.len(),
    };
    for cell in &cells {
        let centre: Vec<f64> = cell.iter().map(|x| x.mid()).collect();
        let j = jac.eval(&centre);
        if j.iter().all(|x| x.is_finite()) {
            push_new(&mut out, &mut seen, j, &centre);
        }
    }
    out
}

/// The cells of a grid over `r` (at most `most`) that is cut only along the axes the Jacobian
/// depends on: along the others every cell has the same matrices (the pendulum's depend on θ
/// alone, so all the cells go to θ).
fn cells_along(jac: &Jacobian, r: &[Interval], most: usize) -> Vec<Vec<Interval>> {
    let axes: Vec<usize> = (0..r.len()).filter(|&j| jac.depends_on(j)).collect();
    if axes.is_empty() {
        return vec![r.to_vec()];
    }
    let sub: Vec<Interval> = axes.iter().map(|&j| r[j]).collect();
    super::nonlinear::cells(&sub, most)
        .into_iter()
        .map(|c| {
            let mut cell = r.to_vec();
            for (k, &j) in axes.iter().enumerate() {
                cell[j] = c[k];
            }
            cell
        })
        .collect()
}

/// Appends `m` (with its point) unless the same matrix is there already.
fn push_new(out: &mut Polytope, seen: &mut HashSet<Vec<u64>>, m: DMatrix<f64>, at: &[f64]) {
    // +0.0 so that −0 and 0 are one matrix.
    if seen.insert(m.iter().map(|x| (x + 0.0).to_bits()).collect()) {
        out.matrices.push(m);
        out.points.push(at.to_vec());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::expr::{Expr, lower_text};

    /// θ' = ω, ω' = −sin θ − ω: J = [[0, 1], [−cos θ, −1]].
    fn pendulum() -> Vec<Expr> {
        ["omega", "-sin(theta) - omega"]
            .iter()
            .map(|s| lower_text(s, &["theta", "omega"], &[]).unwrap().expr)
            .collect()
    }

    fn region() -> Vec<Interval> {
        vec![
            Interval::new(-1.3, 1.3).unwrap(),
            Interval::new(-1.0, 1.0).unwrap(),
        ]
    }

    /// Every point Jacobian of the pendulum on R is a convex combination of two vertices of
    /// some cell: −cos θ lies between the cell's ends.
    #[test]
    fn the_vertices_contain_every_jacobian_of_the_region() {
        let p = vertices(&pendulum(), &region(), MOST).unwrap();
        assert_eq!(p.kind, Kind::Vertices);
        assert!(p.matrices.len() <= MOST && p.cells > 1);
        let jac = Jacobian::of(&pendulum());
        for k in 0..=100 {
            let theta = -1.3 + 2.6 * k as f64 / 100.0;
            let j = jac.eval(&[theta, 0.3]);
            // Entry (1, 0) of some vertex below and of another above, the rest equal.
            let same = |v: &DMatrix<f64>| {
                v[(0, 0)] == j[(0, 0)] && v[(0, 1)] == j[(0, 1)] && v[(1, 1)] == j[(1, 1)]
            };
            let below = p
                .matrices
                .iter()
                .any(|v| same(v) && v[(1, 0)] <= j[(1, 0)] && v[(1, 0)] > j[(1, 0)] - 0.1);
            let above = p
                .matrices
                .iter()
                .any(|v| same(v) && v[(1, 0)] >= j[(1, 0)] && v[(1, 0)] < j[(1, 0)] + 0.1);
            assert!(below && above, "θ = {theta}: {j}");
        }
    }

    #[test]
    fn samples_are_the_jacobians_at_the_cell_centres() {
        let p = samples(&pendulum(), &region(), MOST);
        assert_eq!(p.kind, Kind::Samples);
        assert_eq!(p.matrices.len(), p.points.len());
        let jac = Jacobian::of(&pendulum());
        for (m, x) in p.matrices.iter().zip(&p.points) {
            assert_eq!(m, &jac.eval(x));
            assert!(region().iter().zip(x).all(|(r, &v)| r.contains(v)));
        }
        // J depends on θ alone: the grid is cut along θ only; cos θ is even and the cells
        // symmetric about 0, so the centres ±θ give one matrix (where their floats agree).
        assert_eq!(p.cells, MOST);
        assert!(p.matrices.len() >= MOST / 2 && p.matrices.len() < MOST);
        assert!(p.points.iter().all(|x| x[1] == 0.0));
    }
}
