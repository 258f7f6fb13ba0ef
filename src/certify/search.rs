//! Certificates found, not only checked: `lyapunov … auto` by semidefinite programming.
//!
//! The search picks the certificate that makes the abstraction smallest, not just any feasible
//! one (docs/theory.md, "Certificate search"):
//!
//! - common: the lattice for a given ε is coarsest when f = (1 − e^{−κτs})·α/γ is largest, with
//!   α/γ = √(λmin/λmax) of M. For each κ, minimise the condition number of M (I ⪯ M ⪯ t·I,
//!   minimise t) subject to A_pᵀM + MA_p ⪯ −2κM for every mode; search κ over (0, κmax) by a
//!   grid then golden section, κmax the smallest decay rate of the modes' eigenvalues.
//! - multiple, no dwell time given: minimise the dwell bound ln μ/κ (the shortest dwell that
//!   Thm 4.2 admits). For each κ, bisect the smallest μ² = s with M_p ⪯ s·M_q for all p ≠ q (an
//!   LMI once s is fixed), then search κ as above.
//! - multiple, dwell τd = N·τs given: any certificate with ln μ/κ < τd is admissible, and what
//!   the user pays for is the lattice, so maximise the factor of eq. (4.3),
//!   f = c·(1 − e^{−κτs})·α/γ, c = (1/μ − e^{−κτd})/(1 − e^{−κτd}): an outer search over κ and,
//!   for each κ, an inner one over ln s ∈ [0, 2κτd) (c > 0 needs μ < e^{κτd}), each point an SDP
//!   minimising the condition number t. s = 1 forces one common matrix, so the common
//!   certificate is a candidate of the same search; the common search is also run and the
//!   better of the two kept.
//!
//! Nothing found here is trusted: the matrices go through the same checks as user-given ones
//! (`certify::check`), so the κ, μ and f reported are the checker's, not the solver's.

use super::lmi::{self, Lmi, Outcome};
use nalgebra::{DMatrix, DVector};

pub use super::{Found, Objective};

/// Why the search failed.
#[derive(Clone, Debug, PartialEq)]
pub enum Failure {
    /// Matrix `matrix` of mode p's set (its A for an affine mode) has an eigenvalue with
    /// nonnegative real part: no quadratic certificate for the whole set.
    Unstable {
        mode: usize,
        matrix: usize,
        abscissa: f64,
    },
    /// No common certificate for any κ > 0; with multiple certificates, this dwell bound
    /// (ln μ/κ) would do, if they exist.
    NoCommon { dwell_bound: Option<f64> },
    /// No multiple certificates with μ² ≤ 10⁴ for any κ > 0.
    NoMultiple,
    /// The solver failed (not infeasibility).
    Solver(String),
}

struct Search {
    /// Per mode, the matrices the decay LMI must hold for: an affine mode's A, or a nonlinear
    /// mode's Jacobian polytope ([`super::polytope`]).
    a: Vec<Vec<DMatrix<f64>>>,
    n: usize,
    basis: Vec<DMatrix<f64>>,
    solves: usize,
}

/// The decay rate bound: κ_p ≤ −max Re λ(A_p) for every certificate.
fn abscissa(a: &DMatrix<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

impl Search {
    fn new(a: &[Vec<DMatrix<f64>>]) -> Result<Search, Failure> {
        // The most unstable matrix is the one reported (NaN first: its mode is broken).
        let mut worst: Option<Failure> = None;
        for (p, set) in a.iter().enumerate() {
            for (i, ap) in set.iter().enumerate() {
                let s = abscissa(ap);
                let worse = match &worst {
                    None => s >= 0.0 || s.is_nan(),
                    Some(Failure::Unstable { abscissa, .. }) => {
                        // NaN (s) replaces a number; nothing replaces a NaN.
                        !abscissa.is_nan() && (s.is_nan() || s > *abscissa)
                    }
                    Some(_) => false,
                };
                if worse {
                    worst = Some(Failure::Unstable {
                        mode: p,
                        matrix: i,
                        abscissa: s,
                    });
                }
            }
        }
        if let Some(f) = worst {
            return Err(f);
        }
        let n = a.iter().flatten().next().map_or(0, |m| m.nrows());
        Ok(Search {
            a: a.to_vec(),
            n,
            basis: lmi::symmetric_basis(n),
            solves: 0,
        })
    }

    fn kappa_max(&self) -> f64 {
        self.a
            .iter()
            .flatten()
            .map(|a| -abscissa(a))
            .fold(f64::INFINITY, f64::min)
    }

    /// Matrices M_0..M_{k−1} (k = 1 common, else one per mode) with I ⪯ M_j ⪯ tI,
    /// A_pᵀM + MA_p ⪯ −2κM, and (multiple, `s` given) M_p ⪯ s·M_q; minimising t.
    fn solve(&mut self, kappa: f64, s: Option<f64>) -> Result<(Vec<DMatrix<f64>>, f64), Outcome> {
        let b = self.basis.len();
        let k = if s.is_some() { self.a.len() } else { 1 };
        let vars = k * b + 1;
        let t = k * b;
        let eye = DMatrix::<f64>::identity(self.n, self.n);
        let mut lmi = Lmi::new(vars);
        for j in 0..k {
            let var = |i: usize| j * b + i;
            lmi.psd(
                -eye.clone(),
                self.basis
                    .iter()
                    .enumerate()
                    .map(|(i, e)| (var(i), e.clone()))
                    .collect(),
            );
            let mut upper: Vec<(usize, DMatrix<f64>)> = self
                .basis
                .iter()
                .enumerate()
                .map(|(i, e)| (var(i), -e))
                .collect();
            upper.push((t, eye.clone()));
            lmi.psd(DMatrix::zeros(self.n, self.n), upper);
        }
        for (p, set) in self.a.iter().enumerate() {
            let j = if k == 1 { 0 } else { p };
            for a in set {
                lmi.psd(
                    DMatrix::zeros(self.n, self.n),
                    self.basis
                        .iter()
                        .enumerate()
                        .map(|(i, e)| (j * b + i, -(a.transpose() * e + e * a + e * (2.0 * kappa))))
                        .collect(),
                );
            }
        }
        if let Some(s) = s {
            for p in 0..k {
                for q in 0..k {
                    if p != q {
                        let mut terms: Vec<(usize, DMatrix<f64>)> = Vec::new();
                        for (i, e) in self.basis.iter().enumerate() {
                            terms.push((q * b + i, e * s));
                            terms.push((p * b + i, -e));
                        }
                        lmi.psd(DMatrix::zeros(self.n, self.n), terms);
                    }
                }
            }
        }
        let mut c = vec![0.0; vars];
        c[t] = 1.0;
        lmi.minimize(c);
        self.solves += 1;
        let x = lmi.solve()?;
        let ms = (0..k)
            .map(|j| lmi::from_basis(self.n, &x[j * b..(j + 1) * b]))
            .collect();
        Ok((ms, x[t]))
    }

    /// Maximises g over (0, hi) by a grid of 12 points and a golden-section refinement around the
    /// best; g returns None where infeasible.
    fn maximise(
        &mut self,
        hi: f64,
        g: impl FnMut(&mut Self, f64) -> Option<f64>,
    ) -> Option<(f64, f64)> {
        self.maximise_on(0.0, hi, 12, 24, g)
    }

    /// Maximises g over the open interval (lo, hi): `grid` equally spaced points, then
    /// `iterations` golden-section steps around the best of them (deterministic).
    fn maximise_on(
        &mut self,
        lo: f64,
        hi: f64,
        grid: usize,
        iterations: usize,
        mut g: impl FnMut(&mut Self, f64) -> Option<f64>,
    ) -> Option<(f64, f64)> {
        let width = hi - lo;
        let mut best: Option<(usize, f64, f64)> = None;
        let points: Vec<f64> = (1..=grid)
            .map(|i| lo + width * i as f64 / (grid + 1) as f64)
            .collect();
        for (i, &x) in points.iter().enumerate() {
            if let Some(v) = g(self, x) {
                if best.is_none_or(|b| v > b.2) {
                    best = Some((i, x, v));
                }
            }
        }
        let (i, mut bx, mut bv) = best?;
        let step = width / (grid + 1) as f64;
        let (mut lo, mut up) = (points[i] - step, (points[i] + step).min(hi - width * 1e-6));
        let phi = (5f64.sqrt() - 1.0) / 2.0;
        let mut x1 = up - phi * (up - lo);
        let mut x2 = lo + phi * (up - lo);
        let mut f1 = g(self, x1).unwrap_or(f64::NEG_INFINITY);
        let mut f2 = g(self, x2).unwrap_or(f64::NEG_INFINITY);
        for _ in 0..iterations {
            if f1 >= f2 {
                up = x2;
                x2 = x1;
                f2 = f1;
                x1 = up - phi * (up - lo);
                f1 = g(self, x1).unwrap_or(f64::NEG_INFINITY);
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + phi * (up - lo);
                f2 = g(self, x2).unwrap_or(f64::NEG_INFINITY);
            }
        }
        for (x, v) in [(x1, f1), (x2, f2)] {
            if v > bv {
                bx = x;
                bv = v;
            }
        }
        Some((bx, bv))
    }

    /// The smallest s = μ² ∈ [1, 10⁴] for which the multiple LMIs are feasible at κ.
    fn smallest_s(&mut self, kappa: f64) -> Option<f64> {
        if self.solve(kappa, Some(1.0)).is_ok() {
            return Some(1.0);
        }
        let (mut lo, mut hi) = (0.0f64, 4.0 * 10f64.ln()); // ln s
        self.solve(kappa, Some(hi.exp())).ok()?;
        for _ in 0..30 {
            let mid = (lo + hi) / 2.0;
            if self.solve(kappa, Some(mid.exp())).is_ok() {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi.exp())
    }
}

/// f(κ) = (1 − e^{−κτs})·√(λmin/λmax) of the matrices found at κ.
fn factor(ms: &[DMatrix<f64>], kappa: f64, tau_s: f64) -> f64 {
    let (lo, hi) = ms.iter().fold((f64::INFINITY, 0f64), |(lo, hi), m| {
        let e = m.symmetric_eigenvalues();
        (lo.min(e.min()), hi.max(e.max()))
    });
    -(-kappa * tau_s).exp_m1() * (lo / hi).sqrt()
}

/// μ = max_{p≠q} √λmax(M_q⁻¹M_p) of the matrices found (float; the checker proves its own).
fn reset_factor(ms: &[DMatrix<f64>]) -> f64 {
    let mut mu2: f64 = 1.0;
    for (q, mq) in ms.iter().enumerate() {
        let Some(chol) = mq.clone().cholesky() else {
            return f64::INFINITY;
        };
        let Some(linv) = chol.l().try_inverse() else {
            return f64::INFINITY;
        };
        for (p, mp) in ms.iter().enumerate() {
            if p != q {
                let s = &linv * mp * linv.transpose();
                let s = (&s + s.transpose()) / 2.0;
                mu2 = mu2.max(s.symmetric_eigenvalues().max());
            }
        }
    }
    mu2.sqrt()
}

/// The factor of eq. (4.3) for matrices `ms` decaying at κ with dwell τd (None if c ≤ 0).
fn dwell_factor(ms: &[DMatrix<f64>], kappa: f64, tau_s: f64, tau_d: f64) -> Option<f64> {
    let mu = reset_factor(ms);
    let c = (1.0 / mu - (-kappa * tau_d).exp()) / -(-kappa * tau_d).exp_m1();
    (c > 0.0).then(|| c * factor(ms, kappa, tau_s))
}

/// Each affine mode's A as a set of one.
fn singletons(a: &[DMatrix<f64>]) -> Vec<Vec<DMatrix<f64>>> {
    a.iter().map(|m| vec![m.clone()]).collect()
}

/// The best common certificate for the modes `a` (A matrices) at sampling period τs.
pub fn common(a: &[DMatrix<f64>], tau_s: f64) -> Result<Found, Failure> {
    common_over(&singletons(a), tau_s)
}

/// [`common`] for modes given as sets of matrices (a nonlinear mode's Jacobian polytope): one
/// M with AᵀM + MA ⪯ −2κM for every matrix of every set.
pub fn common_over(a: &[Vec<DMatrix<f64>>], tau_s: f64) -> Result<Found, Failure> {
    let mut s = Search::new(a)?;
    // One M for all: a matrix that two modes share (modes that differ by a constant input
    // have the same Jacobians) is one LMI, not two.
    let mut seen = std::collections::HashSet::new();
    for set in s.a.iter_mut() {
        set.retain(|m| seen.insert(m.iter().map(|x| (x + 0.0).to_bits()).collect::<Vec<_>>()));
    }
    let hi = s.kappa_max();
    let best = s.maximise(hi, |s, kappa| {
        s.solve(kappa, None)
            .ok()
            .map(|(ms, _)| factor(&ms, kappa, tau_s))
    });
    let Some((kappa, _)) = best else {
        let dwell_bound = multiple_search(a)
            .ok()
            .map(|(_, kappa, mu2, _)| mu2.ln() / (2.0 * kappa));
        return Err(Failure::NoCommon { dwell_bound });
    };
    // Solve once more at a slightly smaller κ, for a strictly feasible margin.
    let (ms, _) = s
        .solve(kappa * (1.0 - 1e-6), None)
        .map_err(|o| Failure::Solver(format!("{o:?}")))?;
    let value = factor(&ms, kappa, tau_s);
    Ok(Found {
        matrices: ms,
        kappa_target: kappa,
        mu_squared_target: 1.0,
        no_common: false,
        solves: s.solves,
        objective: Objective::Factor,
        value,
        common_chosen: false,
        seconds: 0.0,
        polytope: None,
    })
}

/// Multiple certificates with the κ and μ² they were solved for, and the number of SDPs.
type Multiple = (Vec<DMatrix<f64>>, f64, f64, usize);

/// (matrices, κ, μ², solves) minimising the dwell bound ln μ/κ.
fn multiple_search(a: &[Vec<DMatrix<f64>>]) -> Result<Multiple, Failure> {
    let mut s = Search::new(a)?;
    let hi = s.kappa_max();
    let best = s.maximise(hi, |s, kappa| {
        s.smallest_s(kappa).map(|mu2| -mu2.ln() / (2.0 * kappa))
    });
    let Some((kappa, _)) = best else {
        return Err(Failure::NoMultiple);
    };
    let kappa = kappa * (1.0 - 1e-6);
    let mu2 = s.smallest_s(kappa).ok_or(Failure::NoMultiple)?;
    // A little room above the smallest μ² so the matrices are strictly feasible.
    let mu2 = if mu2 == 1.0 { 1.0 } else { mu2 * (1.0 + 1e-6) };
    let (ms, _) = s
        .solve(kappa, Some(mu2))
        .map_err(|o| Failure::Solver(format!("{o:?}")))?;
    Ok((ms, kappa, mu2, s.solves))
}

/// The best multiple certificates (one M per mode). Without a dwell time they minimise the
/// dwell bound ln μ/κ; with a dwell τd (`dwell` = (τs, τd)) they maximise the factor of eq. (4.3),
/// and the better of them and the best common certificate is returned.
pub fn multiple(a: &[DMatrix<f64>], dwell: Option<(f64, f64)>) -> Result<Found, Failure> {
    multiple_over(&singletons(a), dwell)
}

/// [`multiple`] for modes given as sets of matrices: M_p with AᵀM_p + M_pA ⪯ −2κM_p for every
/// matrix A of mode p's set.
pub fn multiple_over(a: &[Vec<DMatrix<f64>>], dwell: Option<(f64, f64)>) -> Result<Found, Failure> {
    let mut probe = Search::new(a)?;
    let hi = probe.kappa_max();
    // Is there a common certificate at all (μ = 1, for some small κ)?
    let no_common = (1..=4).all(|k| probe.solve(hi * 1e-3 * k as f64, None).is_err());
    let Some((tau_s, tau_d)) = dwell else {
        let (ms, kappa, mu2, solves) = multiple_search(a)?;
        let value = mu2.ln() / (2.0 * kappa);
        return Ok(Found {
            matrices: ms,
            kappa_target: kappa,
            mu_squared_target: mu2,
            no_common,
            solves: solves + probe.solves,
            objective: Objective::DwellBound,
            value,
            common_chosen: false,
            seconds: 0.0,
            polytope: None,
        });
    };
    let found = dwell_search(a, tau_s, tau_d);
    let mut solves = probe.solves + found.as_ref().map_or(0, |f| f.solves);
    let common = if no_common {
        None
    } else {
        let c = common_over(a, tau_s).ok();
        solves += c.as_ref().map_or(0, |c| c.solves);
        c
    };
    let mut best = match (found, common) {
        (Ok(m), Some(c)) if c.value > m.value => Found {
            common_chosen: true,
            objective: Objective::DwellFactor,
            ..c
        },
        (Ok(m), _) => m,
        (Err(_), Some(c)) => Found {
            common_chosen: true,
            objective: Objective::DwellFactor,
            ..c
        },
        (Err(e), None) => return Err(e),
    };
    best.no_common = no_common;
    best.solves = solves;
    // The common certificate chosen: one M per mode all the same, as the multiple
    // certificate's checks expect one matrix per mode.
    if best.matrices.len() == 1 && a.len() > 1 {
        best.matrices = vec![best.matrices[0].clone(); a.len()];
    }
    Ok(best)
}

/// The factor of eq. (4.3) maximised over κ and μ² (with dwell τd = N·τs).
fn dwell_search(a: &[Vec<DMatrix<f64>>], tau_s: f64, tau_d: f64) -> Result<Found, Failure> {
    let mut s = Search::new(a)?;
    let hi = s.kappa_max();
    // For each κ, the best ln s in [0, 2κτd); s = 1 (one common matrix) tried first.
    let inner = |s: &mut Search, kappa: f64| -> Option<(f64, f64)> {
        let at = |s: &mut Search, u: f64| {
            s.solve(kappa, Some(u.exp()))
                .ok()
                .and_then(|(ms, _)| dwell_factor(&ms, kappa, tau_s, tau_d))
        };
        let one = at(s, 0.0).map(|v| (0.0, v));
        let rest = s.maximise_on(0.0, 2.0 * kappa * tau_d, 8, 12, at);
        match (one, rest) {
            (Some(a), Some(b)) => Some(if a.1 >= b.1 { a } else { b }),
            (a, b) => a.or(b),
        }
    };
    let best = s.maximise(hi, |s, kappa| inner(s, kappa).map(|(_, v)| v));
    let Some((kappa, _)) = best else {
        return Err(Failure::NoMultiple);
    };
    let (u, _) = inner(&mut s, kappa).ok_or(Failure::NoMultiple)?;
    // Strictly feasible: a slightly smaller κ and a slightly larger μ².
    let (kappa, mu2) = (kappa * (1.0 - 1e-6), u.exp() * (1.0 + 1e-6));
    let (ms, _) = s
        .solve(kappa, Some(mu2))
        .map_err(|o| Failure::Solver(format!("{o:?}")))?;
    let value = dwell_factor(&ms, kappa, tau_s, tau_d).ok_or(Failure::NoMultiple)?;
    Ok(Found {
        matrices: ms,
        kappa_target: kappa,
        mu_squared_target: mu2,
        no_common: false,
        solves: s.solves,
        objective: Objective::DwellFactor,
        value,
        common_chosen: false,
        seconds: 0.0,
        polytope: None,
    })
}

/// The modes' A matrices (the search needs only those: b cancels in V(x, y)).
pub fn a_matrices(modes: &[(DMatrix<f64>, DVector<f64>)]) -> Vec<DMatrix<f64>> {
    modes.iter().map(|(a, _)| a.clone()).collect()
}
