//! A small linear-matrix-inequality helper over clarabel's PSD cone: minimise cᵀx subject to
//! F_k(x) = F_k0 + Σᵢ xᵢ F_ki ⪰ 0 for each block k (symmetric matrices).
//!
//! clarabel solves min ½xᵀPx + qᵀx s.t. b − Ax ∈ K. A PSD block of size n is the vector of its
//! upper triangle, column by column, with off-diagonal entries scaled by √2 (so the vector's
//! inner product is the trace inner product). So each block contributes b = svec(F_k0) and
//! A = −[svec(F_k1) … svec(F_kv)]. The solver's answer is only a candidate: callers re-verify
//! every matrix they build from it with the checker's own eigenvalue bounds.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

/// One block F(x) = f0 + Σ xᵢ Fᵢ ⪰ 0 (the Fᵢ given sparsely by variable index).
#[derive(Clone, Debug)]
struct Block {
    f0: DMatrix<f64>,
    terms: Vec<(usize, DMatrix<f64>)>,
}

/// A problem: variables, blocks, objective.
#[derive(Clone, Debug)]
pub struct Lmi {
    vars: usize,
    blocks: Vec<Block>,
    objective: Vec<f64>,
}

/// What the solver said when it did not solve.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The LMIs have no solution (clarabel's primal-infeasibility certificate).
    Infeasible,
    /// Anything else: iteration limit, numerical trouble.
    Failed(String),
}

/// svec: the upper triangle column by column, off-diagonals × √2.
pub fn svec(m: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut v = Vec::with_capacity(n * (n + 1) / 2);
    for j in 0..n {
        for i in 0..=j {
            let x = (m[(i, j)] + m[(j, i)]) / 2.0;
            v.push(if i == j {
                x
            } else {
                x * std::f64::consts::SQRT_2
            });
        }
    }
    v
}

impl Lmi {
    pub fn new(vars: usize) -> Lmi {
        Lmi {
            vars,
            blocks: Vec::new(),
            objective: vec![0.0; vars],
        }
    }

    /// Adds the constraint f0 + Σ x_i F_i ⪰ 0.
    pub fn psd(&mut self, f0: DMatrix<f64>, terms: Vec<(usize, DMatrix<f64>)>) {
        debug_assert!(
            terms
                .iter()
                .all(|(i, f)| *i < self.vars && f.shape() == f0.shape())
        );
        self.blocks.push(Block { f0, terms });
    }

    /// Minimise Σ cᵢ xᵢ.
    pub fn minimize(&mut self, c: Vec<f64>) {
        assert_eq!(c.len(), self.vars);
        self.objective = c;
    }

    /// Solves; the optimal x, or why not.
    pub fn solve(&self) -> Result<Vec<f64>, Outcome> {
        let mut rows_i = Vec::new();
        let mut cols_j = Vec::new();
        let mut vals = Vec::new();
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut row = 0;
        for block in &self.blocks {
            let n = block.f0.nrows();
            let len = n * (n + 1) / 2;
            b.extend(svec(&block.f0));
            for (var, f) in &block.terms {
                for (k, v) in svec(f).into_iter().enumerate() {
                    if v != 0.0 {
                        rows_i.push(row + k);
                        cols_j.push(*var);
                        vals.push(-v);
                    }
                }
            }
            cones.push(SupportedConeT::PSDTriangleConeT(n));
            row += len;
        }
        let a = CscMatrix::new_from_triplets(row, self.vars, rows_i, cols_j, vals);
        let p = CscMatrix::zeros((self.vars, self.vars));
        let settings = DefaultSettings {
            verbose: false,
            max_iter: 200,
            ..DefaultSettings::default()
        };
        let mut solver = DefaultSolver::new(&p, &self.objective, &a, &b, &cones, settings)
            .map_err(|e| Outcome::Failed(format!("{e:?}")))?;
        solver.solve();
        match solver.solution.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(solver.solution.x.clone()),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(Outcome::Infeasible)
            }
            other => Err(Outcome::Failed(format!("{other:?}"))),
        }
    }
}

/// The symmetric basis of n×n matrices, in svec order: E_ii = eᵢeᵢᵀ, E_ij = eᵢeⱼᵀ + eⱼeᵢᵀ.
pub fn symmetric_basis(n: usize) -> Vec<DMatrix<f64>> {
    let mut out = Vec::with_capacity(n * (n + 1) / 2);
    for j in 0..n {
        for i in 0..=j {
            let mut e = DMatrix::zeros(n, n);
            e[(i, j)] = 1.0;
            e[(j, i)] = 1.0;
            out.push(e);
        }
    }
    out
}

/// The symmetric matrix Σ xᵢ Eᵢ from its coordinates in [`symmetric_basis`].
pub fn from_basis(n: usize, x: &[f64]) -> DMatrix<f64> {
    let basis = symmetric_basis(n);
    let mut m = DMatrix::zeros(n, n);
    for (e, &xi) in basis.iter().zip(x) {
        m += e * xi;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svec_preserves_the_trace_inner_product() {
        let a = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0]);
        let b = DMatrix::from_row_slice(3, 3, &[0.5, -1.0, 0.0, -1.0, 2.0, 1.0, 0.0, 1.0, -3.0]);
        let dot: f64 = svec(&a).iter().zip(svec(&b)).map(|(x, y)| x * y).sum();
        assert!((dot - (&a * &b).trace()).abs() < 1e-12);
        assert_eq!(svec(&a)[..3], [1.0, 2.0 * std::f64::consts::SQRT_2, 4.0]);
    }

    #[test]
    fn smallest_eigenvalue_bound_by_sdp() {
        // max s s.t. A − s I ⪰ 0 is λmin(A).
        let a = DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 3.0]);
        let mut lmi = Lmi::new(1);
        lmi.psd(a.clone(), vec![(0, -DMatrix::identity(2, 2))]);
        lmi.minimize(vec![-1.0]);
        let x = lmi.solve().unwrap();
        let lmin = a.symmetric_eigenvalues().min();
        assert!((x[0] - lmin).abs() < 1e-6, "{} vs {lmin}", x[0]);
    }

    #[test]
    fn infeasibility_is_reported() {
        // x·I ⪰ I and −x·I ⪰ 0 together are infeasible.
        let mut lmi = Lmi::new(1);
        lmi.psd(-DMatrix::identity(2, 2), vec![(0, DMatrix::identity(2, 2))]);
        lmi.psd(DMatrix::zeros(2, 2), vec![(0, -DMatrix::identity(2, 2))]);
        assert_eq!(lmi.solve(), Err(Outcome::Infeasible));
    }

    #[test]
    fn lyapunov_matrix_for_a_stable_system() {
        // Find M ⪰ I with AᵀM + MA ⪯ −I for a stable A, and check it with eigenvalues.
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, 3.0, 0.0, -2.0]);
        let basis = symmetric_basis(2);
        let mut lmi = Lmi::new(basis.len());
        lmi.psd(
            -DMatrix::identity(2, 2),
            basis.iter().cloned().enumerate().collect(),
        );
        lmi.psd(
            -DMatrix::identity(2, 2),
            basis
                .iter()
                .enumerate()
                .map(|(i, e)| (i, -(a.transpose() * e + e * &a)))
                .collect(),
        );
        let x = lmi.solve().unwrap();
        let m = from_basis(2, &x);
        let g = a.transpose() * &m + &m * &a;
        assert!(g.symmetric_eigenvalues().max() < 0.0);
        assert!(m.symmetric_eigenvalues().min() > 0.0);
    }
}
