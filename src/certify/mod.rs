//! Stage 3, certify: `check(System) -> Certified`.
//!
//! Checks every condition of Thm 4.1 (common certificate) or Thm 4.2 (multiple certificates
//! with a dwell time), one function per numbered condition, and derives η from ε (eq. 4.1 /
//! 4.3), or the best ε for a given η. It also lays the lattice over the domain and counts what
//! the abstraction will hold, *before anything is built*. Nothing is assumed: a condition that
//! cannot be shown numerically (with the safe-side rounding of [`quadratic`]) is an error
//! pointing at the spec. docs/theory.md maps each function here to the paper's equation.

#[cfg(feature = "sdp")]
pub mod lmi;
pub mod nonlinear;
pub mod polytope;
pub mod quadratic;
/// The contraction certificate of nonlinear modes over a region.
pub mod region;
#[cfg(feature = "sdp")]
pub mod search;

mod auto;
pub mod between;
pub mod cover;
mod dwell;
pub mod epsilon;
mod estimate;
pub mod excursion;
mod matrices;
mod precision;
pub mod robust;
pub mod sets;
mod settle;

use dwell::*;
use matrices::*;
use precision::*;
use sets::*;

pub use dwell::smallest_dwell;
pub use estimate::*;
pub use matrices::{Found, Objective};
pub use precision::{Conditions, theorem_factor, theorem_factor_enclosure, theorem_factors};

use crate::diag::{Error, Span};
use crate::lattice::{self, IndexBox, Lattice};
use crate::model::{Certificate, Dynamics, Matrix, System};
use crate::numerics::flow::{self, AffineFlow};
use crate::numerics::interval::{Interval, UNIT_ROUNDOFF};
use nalgebra::DMatrix;

/// Which theorem establishes the ε-approximate bisimulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Theorem {
    /// Thm 4.1: a common δ-GAS Lyapunov function, no dwell time.
    CommonLyapunov,
    /// Thm 4.2: multiple δ-GAS Lyapunov functions (or a common one) with dwell time τd = N·τs.
    MultipleLyapunovDwell,
}

impl Theorem {
    pub fn number(self) -> &'static str {
        match self {
            Theorem::CommonLyapunov => "4.1",
            Theorem::MultipleLyapunovDwell => "4.2",
        }
    }
}

/// What `certify` found for one mode.
#[derive(Clone, Debug)]
pub struct ModeCertificate {
    /// κ_p, the decay rate of V_p along mode p (proven: a lower bound of the exact rate; for a
    /// nonlinear mode, on the region R).
    pub kappa: f64,
    pub dynamics: ModeDynamics,
}

/// A mode's dynamics and its flow over one sampling period.
#[derive(Clone, Debug)]
pub enum ModeDynamics {
    /// ẋ = A x + b and its exact flow.
    Affine {
        a: DMatrix<f64>,
        b: nalgebra::DVector<f64>,
        flow: AffineFlow,
    },
    /// ẋ = f(x): the Taylor integrator and what was proven on R.
    Nonlinear(Box<nonlinear::NonlinearCertificate>),
}

impl ModeCertificate {
    /// A, b and the flow, for an affine mode.
    pub fn affine(&self) -> Option<(&DMatrix<f64>, &nalgebra::DVector<f64>, &AffineFlow)> {
        match &self.dynamics {
            ModeDynamics::Affine { a, b, flow } => Some((a, b, flow)),
            ModeDynamics::Nonlinear(_) => None,
        }
    }

    pub fn nonlinear(&self) -> Option<&nonlinear::NonlinearCertificate> {
        match &self.dynamics {
            ModeDynamics::Nonlinear(n) => Some(n),
            ModeDynamics::Affine { .. } => None,
        }
    }

    /// The post x(τs) from x as the abstraction computes it (Φx + ψ, or the Taylor
    /// integrator), within the certified e of the exact one for lattice points of the domain.
    pub fn post(&self, x: &[f64]) -> Vec<f64> {
        match &self.dynamics {
            ModeDynamics::Affine { flow, .. } => flow.apply(x).iter().copied().collect(),
            ModeDynamics::Nonlinear(n) => n.flow.apply(x),
        }
    }

    /// The vector field at x into `out` (for the plant's integrators), with `scratch` for a
    /// nonlinear mode's program (keep it between calls).
    pub fn field_into(&self, x: &[f64], out: &mut [f64], scratch: &mut Vec<f64>) {
        match &self.dynamics {
            ModeDynamics::Affine { a, b, .. } => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = (0..x.len()).fold(b[i], |acc, j| acc + a[(i, j)] * x[j]);
                }
            }
            ModeDynamics::Nonlinear(n) => n.program.eval_into(x, out, scratch),
        }
    }

    /// The vector field at x, allocating (tests and one-off calls).
    pub fn field(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        self.field_into(x, &mut out, &mut Vec::new());
        out
    }

    /// The state after time `t` from `x` by the adaptive reference integrator ([`crate::numerics::ode`],
    /// local error `tol` relative), independent of the abstraction's posts, with the
    /// integrator's estimate of its error ([`crate::numerics::ode::integrate`]).
    /// [`crate::numerics::ode::integrate_batch`] of this mode's field from the points `xs` (n
    /// values each): one shared step sequence, the field evaluated for all points at once.
    pub fn integrate_batch(
        &self,
        xs: &[f64],
        n: usize,
        t: f64,
        tol: f64,
    ) -> Option<(Vec<f64>, Vec<f64>)> {
        let mut scratch = Vec::new();
        let count = xs.len() / n.max(1);
        crate::numerics::ode::integrate_batch(
            &mut |ys, out| match &self.dynamics {
                ModeDynamics::Nonlinear(nl) => {
                    nl.program.eval_batch(ys, n, count, out, &mut scratch)
                }
                ModeDynamics::Affine { .. } => {
                    for (y, o) in ys.chunks(n).zip(out.chunks_mut(n)) {
                        self.field_into(y, o, &mut scratch);
                    }
                }
            },
            xs,
            n,
            t,
            tol,
        )
    }

    pub fn integrate(&self, x: &[f64], t: f64, tol: f64) -> Option<(Vec<f64>, f64)> {
        let mut scratch = Vec::new();
        crate::numerics::ode::integrate(
            &mut |y, out| self.field_into(y, out, &mut scratch),
            x,
            t,
            tol,
        )
    }
}

/// What `certify` found for one certificate matrix.
#[derive(Clone, Debug)]
pub struct MatrixCertificate {
    pub m: DMatrix<f64>,
    /// Proven bounds: λmin ≥ spectrum.min > 0 and λmax ≤ spectrum.max.
    pub spectrum: quadratic::Spectrum,
}

/// A system whose theorem conditions hold, with every derived parameter. Only a `Certified` can
/// reach the abstraction.
#[derive(Clone, Debug)]
pub struct Certified {
    pub system: System,
    pub theorem: Theorem,
    pub modes: Vec<ModeCertificate>,
    /// One matrix (common) or one per mode (multiple).
    pub matrices: Vec<MatrixCertificate>,
    /// κ used in the theorem: the claimed one if the spec claims one, else min κ_p.
    pub kappa: f64,
    /// min κ_p as computed, and the mode attaining it.
    pub kappa_computed: f64,
    pub kappa_mode: usize,
    /// Slopes of the class-K∞ functions: α(s) = alpha_lower·s, ᾱ(s) = alpha_upper·s, γ(s) = gamma·s.
    pub alpha_lower: f64,
    pub alpha_upper: f64,
    pub gamma: f64,
    /// μ of eq. (2.4); 1 for a common certificate.
    pub mu: f64,
    pub tau_s: f64,
    /// The dwell time the abstraction enforces, N·τs (rounded down if not a float), which the
    /// conditions of Thm 4.2 are checked with (not the written τd, which may differ from N·τs
    /// within the tolerance of `dwell_multiple`).
    pub tau_d: Option<f64>,
    /// N = τd / τs.
    pub dwell_steps: Option<u64>,
    /// ln μ / κ (Thm 4.2), rounded up; present with a dwell time.
    pub dwell_bound: Option<f64>,
    /// The theorem's factor f, rounded down: the conditions hold if η + e ≤ f·ε.
    pub factor: f64,
    pub eta: f64,
    pub epsilon: f64,
    pub eta_given: bool,
    pub epsilon_given: bool,
    /// e: a bound on the floating-point error of the posts and of the abstraction's distance
    /// test (every accepted successor is within η + e of the exact post), added to η in the
    /// theorem.
    pub flow_error: f64,
    pub lattice: Lattice,
    /// `safe` (the domain when absent), `avoid`, `reach`, as lattice index boxes clipped to the
    /// domain.
    pub safe: Vec<IndexBox>,
    pub avoid: Vec<IndexBox>,
    pub reach: Option<Vec<IndexBox>>,
    pub lattice_points: u128,
    pub symbolic_states: u128,
    pub memory_estimate: u128,
    /// With `auto`: what the certificate search found (the numbers above are the checker's).
    pub found: Option<Found>,
    /// With nonlinear modes: the region R on which they are certified.
    pub region: Option<nonlinear::Region>,
    /// With `precision epsilon auto` (no η): what the search for ε tried and kept.
    pub epsilon_search: Option<epsilon::EpsilonSearch>,
    /// With a disturbance or a measurement error: their terms in the conditions.
    pub robust: Option<robust::Robust>,
    /// With `guarantee plant`: the margins and the boxes synthesis ran on.
    pub margins: Option<sets::Margins>,
    /// Per safe box, the proven excursion bound δ within one period
    /// (`closed_loop::excursion::per_period`), computed on first use by
    /// `closed_loop::guarantee::guarantees`: with nonlinear modes it takes reach tubes (seconds),
    /// and `simulate` asks for it on every run. It depends only on the fields above, which
    /// nothing changes after [`check`].
    pub excursions: std::sync::OnceLock<Vec<f64>>,
}

/// The most symbolic states an abstraction may have where its indices are u32 (2³² − 1): the
/// stored tables, the dwell-time and target games. Only the implicit abstraction's safety game
/// of Thm 4.1 numbers points in 64 bits past it (`driver::check` enforces the limit, since only
/// it knows which abstraction applies).
pub const MAX_SYMBOLIC_STATES: u128 = (1 << 32) - 1;

/// The matrices of the certificate (the user's, or the search's rounded to seven digits), before
/// any condition is checked.
struct Matrices {
    matrices: Vec<Matrix>,
    common: bool,
    /// A claimed lower bound on κ.
    claim: Option<crate::model::Value>,
    /// Where the certificate is written.
    span: Span,
    /// What the search found, for the report.
    found: Option<Found>,
}

/// The nonlinear modes: index, right-hand sides, and the spec's expressions they came from
/// ([`nonlinear::modes`]).
type NonlinearModes<'a> = [(
    usize,
    &'a [crate::model::Expr],
    &'a [crate::syntax::ast::Expr],
)];

/// An affine mode's A and b, for every mode (`None` for a nonlinear one).
type AffineData = Vec<Option<(DMatrix<f64>, nalgebra::DVector<f64>)>>;

/// Checks the theorem conditions and derives the abstraction's parameters, in steps: the
/// certificate's matrices, (2.1) for each, the affine modes' scale, (2.2) for each affine mode,
/// then η, ε and the nonlinear modes' region (settled together), and the lattice with the sets
/// on it. Each step reports every failure of its kind, and a failed step ends the check.
pub fn check(system: System) -> Result<Certified, Vec<Error>> {
    // `precision cells` is the abstraction on cells (`cover`); without a certificate, only it.
    match (&system.certificate, &system.cells) {
        (Certificate::None { .. }, _) => {
            return Err(vec![Error::Cells {
                at: system.precision.span,
                problem: crate::diag::CellsProblem::NoCertificate,
            }]);
        }
        (Certificate::Given { span, .. } | Certificate::Auto { span, .. }, Some(cells)) => {
            return Err(vec![Error::Cells {
                at: cells.span,
                problem: crate::diag::CellsProblem::WithCertificate { certificate: *span },
            }]);
        }
        _ => {}
    }
    // Affine data of every affine mode; nonlinear ones are certified on a region below.
    let affine: AffineData = system
        .modes
        .iter()
        .map(|mode| match &mode.dynamics {
            Dynamics::Affine { a, b } => Some((a.clone(), b.clone())),
            Dynamics::Nonlinear { .. } => None,
        })
        .collect();
    let nonlinear_modes = nonlinear::modes(&system);
    if let (Certificate::Auto { span, common }, false) =
        (&system.certificate, nonlinear_modes.is_empty())
    {
        // The search needs R, and R's final ε needs M: rounds (auto.rs).
        return auto::check(&system, &affine, &nonlinear_modes, *span, *common);
    }
    let matrices = certificate_matrices(&system, &affine)?;
    check_with(&system, &affine, &nonlinear_modes, matrices)
}

/// The checks after the certificate's matrices are known (the user's, or the search's).
fn check_with(
    system: &System,
    affine: &AffineData,
    nonlinear_modes: &NonlinearModes<'_>,
    matrices: Matrices,
) -> Result<Certified, Vec<Error>> {
    let Matrices {
        matrices,
        common,
        claim,
        span: cert_span,
        found,
    } = matrices;
    // (2.1): each M symmetric positive definite; α, ᾱ from its eigenvalues.
    let certs = positive_definite_all(&matrices)?;
    let m_of = |p: usize| &certs[if common { 0 } else { p }].m;

    let tau_s = system.sampling.value;
    flows_in_range(system, affine, tau_s)?;
    // (2.2): κ_p > 0 for every affine mode.
    let mut errors = Vec::new();
    let mut affine_kappas = vec![f64::NAN; system.modes.len()];
    for (p, ab) in affine.iter().enumerate() {
        if let Some((a, _)) = ab {
            match decreasing(a, m_of(p), system, p, cert_span) {
                Ok(k) => affine_kappas[p] = k,
                Err(e) => errors.push(e),
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let flows: Vec<Option<AffineFlow>> = affine
        .iter()
        .map(|ab| ab.as_ref().map(|(a, b)| flow::affine_flow(a, b, tau_s)))
        .collect();

    let settle_at = |s: &System| {
        settle::settle_epsilon(
            s,
            &certs,
            common,
            claim,
            cert_span,
            affine,
            &affine_kappas,
            &flows,
            nonlinear_modes,
        )
    };
    let (derived, epsilon_search) = match system.precision.auto {
        // `epsilon auto` without η: ε searched for the fewest lattice points.
        Some(at) if system.precision.eta.is_none() && system.precision.epsilon.is_none() => {
            if nonlinear_modes.is_empty() {
                return Err(vec![Error::EpsilonAutoAffine { at }]);
            }
            let check_at = |e: f64| {
                let mut s = system.clone();
                s.precision.epsilon = Some(crate::model::Value { value: e, span: at });
                settle_at(&s)
            };
            let (d, search) = epsilon::search(system, at, &check_at)?;
            (d, Some(search))
        }
        _ => (settle_at(system)?, None),
    };
    let Derived {
        theorem,
        modes,
        kappa,
        kappa_computed,
        kappa_mode,
        alpha_lower,
        alpha_upper,
        gamma,
        mu,
        tau_d,
        dwell_steps,
        bound,
        factor,
        flow_error,
        eta,
        epsilon,
        region,
        robust,
    } = derived;

    // The lattice and the sets on it.
    let lattice = Lattice::new(eta, &system.domain).ok_or_else(|| {
        vec![Error::LatticeTooLarge {
            at: system.precision.span,
            points: f64::INFINITY,
            spacing: 2.0 * eta / (system.dimension() as f64).sqrt(),
        }]
    })?;
    // `guarantee plant`: the boxes synthesis runs on, shrunk and inflated by ε + δ.
    let margins = match system.guarantee {
        crate::vocab::Guarantee::Lattice => None,
        crate::vocab::Guarantee::Plant => Some(sets::plant_margins(
            system,
            &modes,
            &certs,
            robust.as_ref(),
            epsilon,
        )?),
    };
    let (safe, avoid, reach) = sets_on_lattice(system, &lattice, margins.as_ref())?;
    let lattice_points = lattice.points();
    let symbolic_states = match dwell_steps {
        None => lattice_points,
        Some(n) => lattice_points * system.modes.len() as u128 * n as u128,
    };
    let memory_estimate = memory_estimate(
        lattice_points,
        system.modes.len(),
        system.dimension(),
        dwell_steps.unwrap_or(1) as u128,
        symbolic_states,
        system.problem,
    );

    Ok(Certified {
        theorem,
        modes,
        matrices: certs,
        kappa,
        kappa_computed,
        kappa_mode,
        alpha_lower,
        alpha_upper,
        gamma,
        mu,
        tau_s,
        tau_d,
        dwell_steps,
        dwell_bound: tau_d.map(|_| bound),
        factor,
        eta,
        epsilon,
        eta_given: system.precision.eta.is_some(),
        epsilon_given: system.precision.epsilon.is_some(),
        flow_error,
        lattice,
        safe,
        avoid,
        reach,
        lattice_points,
        symbolic_states,
        memory_estimate,
        found,
        region,
        epsilon_search,
        robust,
        margins,
        system: system.clone(),
        excursions: std::sync::OnceLock::new(),
    })
}

/// The certificate's matrices: the spec's, or found by the search (`lyapunov … auto` with
/// affine modes only; with nonlinear ones, [`auto::check`]).
fn certificate_matrices(system: &System, affine: &AffineData) -> Result<Matrices, Vec<Error>> {
    Ok(match &system.certificate {
        Certificate::Auto { span, common } => {
            let sets: Vec<_> = affine
                .iter()
                .flatten()
                .map(|(a, _)| vec![a.clone()])
                .collect();
            let found = find_certificate(&sets, &[], *common, *span, system)?;
            found_matrices(found, *common, *span)
        }
        Certificate::None { .. } => unreachable!("`check` refuses a spec without a certificate"),
        Certificate::Given {
            matrices,
            common,
            kappa,
            span,
        } => Matrices {
            matrices: matrices.clone(),
            common: *common,
            claim: *kappa,
            span: *span,
            found: None,
        },
    })
}

/// The search's matrices as the certificate, rounded: the solver's last digits are noise (and
/// differ between BLAS builds), so seven significant digits of the largest entry are kept. The
/// checker decides whether the rounded matrices still certify, exactly as for a user's.
fn found_matrices(mut f: Found, common: bool, span: Span) -> Matrices {
    for m in f.matrices.iter_mut() {
        *m = round_matrix(m, 7);
    }
    let matrices = f
        .matrices
        .iter()
        .map(|m| Matrix {
            value: m.clone(),
            span,
            entries: vec![span; m.len()],
        })
        .collect();
    Matrices {
        matrices,
        common,
        claim: None,
        span,
        found: Some(f),
    }
}

/// (2.1) for every matrix: each failure reported.
fn positive_definite_all(matrices: &[Matrix]) -> Result<Vec<MatrixCertificate>, Vec<Error>> {
    let mut certs = Vec::new();
    let mut errors = Vec::new();
    for m in matrices {
        match positive_definite(m) {
            Ok(c) => certs.push(c),
            Err(e) => errors.push(e),
        }
    }
    if errors.is_empty() {
        Ok(certs)
    } else {
        Err(errors)
    }
}

/// The affine modes' numbers within the range the flow is computed in: the matrix exponential
/// (nalgebra's, and the enclosure's scaling) is meaningless, and nalgebra's does not return, far
/// beyond the double range of its scaling, so such modes are refused first, by name.
fn flows_in_range(system: &System, affine: &AffineData, tau_s: f64) -> Result<(), Vec<Error>> {
    let scale_errors: Vec<Error> = affine
        .iter()
        .enumerate()
        .filter_map(|(p, ab)| {
            let (a, b) = ab.as_ref()?;
            // Entries past 10¹⁵⁰ overflow the products of (2.2)'s AᵀM + MA and of the flow's
            // enclosure whatever τs is (κ came out NaN): a scale, refused by name.
            let largest = a.iter().chain(b.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
            if largest > 1e150 {
                return Some(Error::ModeOutOfRange {
                    at: system.modes[p].span,
                    mode: system.modes[p].name.clone(),
                    largest,
                });
            }
            let norm = (0..a.nrows())
                .map(|i| (0..a.ncols()).map(|j| a[(i, j)].abs()).sum::<f64>() + b[i].abs())
                .fold(0.0, f64::max)
                * tau_s;
            (norm.is_nan() || norm > MAX_FLOW_NORM).then(|| Error::FlowOutOfRange {
                at: system.modes[p].span,
                sampling: system.sampling.span,
                mode: system.modes[p].name.clone(),
                norm,
            })
        })
        .collect();
    if scale_errors.is_empty() {
        Ok(())
    } else {
        Err(scale_errors)
    }
}

/// What depends on the region R (with nonlinear modes) and so on ε.
struct Derived {
    theorem: Theorem,
    modes: Vec<ModeCertificate>,
    kappa: f64,
    kappa_computed: f64,
    kappa_mode: usize,
    alpha_lower: f64,
    alpha_upper: f64,
    gamma: f64,
    mu: f64,
    tau_d: Option<f64>,
    dwell_steps: Option<u64>,
    bound: f64,
    factor: f64,
    flow_error: f64,
    eta: f64,
    epsilon: f64,
    region: Option<nonlinear::Region>,
    robust: Option<robust::Robust>,
}

/// (2.2) for nonlinear modes on R(ε), then κ, α, ᾱ, γ, μ, the dwell conditions, the factor f,
/// the flow error e and η, ε.
#[allow(clippy::too_many_arguments)]
fn derive(
    system: &System,
    certs: &[MatrixCertificate],
    common: bool,
    claim: Option<crate::model::Value>,
    cert_span: Span,
    affine: &[Option<(DMatrix<f64>, nalgebra::DVector<f64>)>],
    affine_kappas: &[f64],
    flows: &[Option<AffineFlow>],
    nonlinear_modes: &[(usize, &[crate::model::Expr], &[crate::syntax::ast::Expr])],
    epsilon: f64,
) -> Result<Derived, Vec<Error>> {
    let mut errors = Vec::new();
    let cert_of = |p: usize| &certs[if common { 0 } else { p }];
    let region = if nonlinear_modes.is_empty() {
        None
    } else {
        // With a disturbance on a nonlinear mode, R holds its disturbed trajectories: the tubes
        // and the speed bound take W (docs/theory.md, "Disturbances and measurement errors").
        Some(nonlinear::region(system, epsilon)?)
    };
    let mut kappas = affine_kappas.to_vec();
    let mut proofs = vec![None; system.modes.len()];
    if let Some(r) = &region {
        // One proof per mode, in parallel (each is sequential, so the result is the same for
        // any thread count), taken in the modes' order.
        use rayon::prelude::*;
        let found: Vec<_> = nonlinear_modes
            .par_iter()
            .map(|&(p, rhs, source)| {
                let proof =
                    nonlinear::contraction(system, p, rhs, source, &cert_of(p).m, r, cert_span);
                (p, proof)
            })
            .collect();
        for (p, proof) in found {
            match proof {
                Ok(proof) => {
                    kappas[p] = proof.kappa;
                    proofs[p] = Some(proof);
                }
                Err(e) => errors.push(e),
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let (kappa_mode, kappa_computed) =
        kappas
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (p, k)| if k < acc.1 { (p, k) } else { acc },
            );

    // A claimed κ must not exceed what every mode achieves.
    let kappa = match claim {
        Some(c) if c.value > kappa_computed => {
            return Err(vec![Error::KappaOverclaimed {
                at: c.span,
                mode: system.modes[kappa_mode].name.clone(),
                claimed: c.value,
                actual: kappa_computed,
            }]);
        }
        Some(c) => c.value,
        None => kappa_computed,
    };

    let (alpha_lower, alpha_upper) = class_k_slopes(certs);
    // (3.1) holds with γ_p = ᾱ_p by the triangle inequality of the M_p-norm, so γ = ᾱ.
    let gamma = alpha_upper;
    let mu = largest_reset_factor(certs, common);
    let tau_s = system.sampling.value;
    let (theorem, tau_d, dwell_steps, bound) = dwell_condition(system, mu, kappa, cert_span)?;
    // Eq. (4.1) / (4.3): η + e ≤ f·ε, with f rounded down; with a disturbance or a
    // measurement error, each of its two conditions with its own term.
    let (f1, f2) = theorem_factors(kappa, tau_s, tau_d, mu, alpha_lower, alpha_upper, gamma);
    let robust = robust::terms(system, certs, common, affine, &kappas, gamma);
    let conditions = Conditions {
        factors: (f1.lo(), f2.lo()),
        shifts: robust.as_ref().map_or((0.0, 0.0), |r| r.shifts),
    };
    let factor = conditions.factor();
    let tau_d = tau_d.map(Interval::lo);
    let n = system.dimension();
    // e is computed for the largest η the spec can end up with (η given, or at most f·ε).
    let eta_max = match (system.precision.eta, system.precision.epsilon) {
        (Some(eta), _) => eta.value,
        (None, Some(eps)) => (Interval::point(factor) * eps.value).hi().max(0.0),
        (None, None) => 0.0,
    };
    let reach = lattice_reach(&system.domain, eta_max);
    let mut post_error: f64 = 0.0;
    let mut modes = Vec::with_capacity(system.modes.len());
    for (p, ab) in affine.iter().enumerate() {
        let dynamics = match (ab, &flows[p]) {
            (Some((a, b)), Some(f)) => {
                post_error = post_error.max(flow::flow_error(f, a, b, tau_s, &reach));
                ModeDynamics::Affine {
                    a: a.clone(),
                    b: b.clone(),
                    flow: f.clone(),
                }
            }
            _ => {
                let (Some(r), Some(proof)) = (&region, proofs[p].take()) else {
                    unreachable!("every nonlinear mode has a region proof here")
                };
                let Some(&(_, rhs, source)) = nonlinear_modes.iter().find(|m| m.0 == p) else {
                    unreachable!("a mode without affine data is nonlinear")
                };
                let sp = &cert_of(p).spectrum;
                match nonlinear::flow(system, p, rhs, source, r, (sp.min, sp.max), &reach, eta_max)
                {
                    Ok((flow, e, remainder, rounding)) => {
                        post_error = post_error.max(e);
                        let speed = speeds(rhs, &r.region);
                        ModeDynamics::Nonlinear(Box::new(nonlinear::NonlinearCertificate {
                            rhs: rhs.to_vec(),
                            program: crate::model::program::Program::new(rhs),
                            flow,
                            proof,
                            speed,
                            post_error: e,
                            remainder,
                            rounding,
                        }))
                    }
                    Err(e) => {
                        errors.push(e);
                        continue;
                    }
                }
            }
        };
        modes.push(ModeCertificate {
            kappa: kappas[p],
            dynamics,
        });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let flow_error = (Interval::point(post_error) + lattice_rounding(n, eta_max, &reach)).hi();
    let (eta, epsilon) = precision(system, theorem, &conditions, flow_error).map_err(|errors| {
        robust::explain(errors, system, robust.as_ref(), &conditions, flow_error)
    })?;
    let eta_given = system.precision.eta.map(|_| {
        let lhs = (Interval::point(eta) + flow_error)
            .hi()
            .max(precision::covering_radius(eta, n));
        (eta, lhs)
    });
    let robust = robust.map(|r| r.at(&conditions, flow_error, epsilon, eta_given));
    Ok(Derived {
        theorem,
        modes,
        kappa,
        kappa_computed,
        kappa_mode,
        alpha_lower,
        alpha_upper,
        gamma,
        mu,
        tau_d,
        dwell_steps,
        bound,
        factor,
        flow_error,
        eta,
        epsilon,
        region,
        robust,
    })
}

/// α = min α_p and ᾱ = max ᾱ_p of (2.1), from the proven eigenvalue bounds: √ rounded down for
/// α, up for ᾱ, so α² ≤ λmin and ᾱ² ≥ λmax exactly.
fn class_k_slopes(certs: &[MatrixCertificate]) -> (f64, f64) {
    let alpha_lower = certs
        .iter()
        .map(|c| {
            Interval::point(c.spectrum.min)
                .sqrt()
                .map_or(0.0, Interval::lo)
        })
        .fold(f64::INFINITY, f64::min);
    let alpha_upper = certs
        .iter()
        .map(|c| {
            Interval::point(c.spectrum.max)
                .sqrt()
                .map_or(f64::INFINITY, Interval::hi)
        })
        .fold(0.0, f64::max);
    (alpha_lower, alpha_upper)
}

/// (2.4): μ, the largest factor between two modes' certificates (1 for a common certificate,
/// or when all matrices are equal).
fn largest_reset_factor(certs: &[MatrixCertificate], common: bool) -> f64 {
    let all_equal = certs.windows(2).all(|w| w[0].m == w[1].m);
    if common || all_equal {
        1.0
    } else {
        let mut mu: f64 = 1.0;
        for (i, ci) in certs.iter().enumerate() {
            for (j, cj) in certs.iter().enumerate() {
                if i != j {
                    mu = mu.max(quadratic::reset_factor(&ci.m, &cj.m).unwrap_or(f64::INFINITY));
                }
            }
        }
        mu
    }
}

/// Per axis, sup over the box of |f_i| (rounded up; the region proof has shown f defined there).
fn speeds(rhs: &[crate::model::Expr], b: &[Interval]) -> Vec<f64> {
    rhs.iter()
        .map(|f| f.eval_box(b).map_or(f64::INFINITY, |v| v.mag()))
        .collect()
}

/// The largest ‖[A b]‖∞·τs for which the flow over one period is computed (nalgebra's
/// exponential was seen not to return at 10⁴⁰).
const MAX_FLOW_NORM: f64 = 1e30;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Problem;

    #[test]
    fn ball_volumes() {
        assert!((ball_cells(1) - 1.0).abs() < 1e-12);
        assert!((ball_cells(2) - std::f64::consts::PI / 2.0).abs() < 1e-12);
        let r3: f64 = 3f64.sqrt() / 2.0;
        assert!((ball_cells(3) - 4.0 / 3.0 * std::f64::consts::PI * r3.powi(3)).abs() < 1e-12);
    }

    #[test]
    fn memory_estimates_do_not_wrap() {
        // 150 state variables: the η-ball's cell count is astronomically large; the estimate
        // must saturate, not wrap to something small.
        let e = memory_estimate(1 << 40, 2, 150, 1, 1 << 40, Problem::Safety);
        assert!(e > 1 << 80, "{e}");
        let e = memory_estimate(
            u128::MAX / 2,
            200,
            150,
            u32::MAX as u128,
            u128::MAX / 2,
            Problem::Recurrence,
        );
        assert_eq!(e, u128::MAX);
        // A 1-point lattice in 50-D: one successor at most, a few bytes.
        let e = memory_estimate(1, 2, 50, 1, 1, Problem::Safety);
        assert!(e < 1000, "{e}");
    }

    #[test]
    fn paper_factors() {
        // Boost: f ≈ 1/145 (Sec. 5.1).
        let f = theorem_factor(0.014001, 0.5, None, 1.0, 0.99998, 1.01269, 1.01269);
        assert!((1.0 / f - 145.17).abs() < 0.01, "{}", 1.0 / f);
        // Dwell example: f ≈ 1/48 (Sec. 5.2), 1/47.08 exactly.
        let s2 = 2f64.sqrt();
        let f = theorem_factor(0.25, 0.5, Some(2.0), s2, 1.0, s2, s2);
        assert!((1.0 / f - 47.08).abs() < 0.005, "{}", 1.0 / f);
        // With μ = 1 and a dwell time, eq. (4.3) reduces to eq. (4.1).
        let a = theorem_factor(0.1, 0.5, Some(2.0), 1.0, 1.0, 2.0, 2.0);
        let b = theorem_factor(0.1, 0.5, None, 1.0, 1.0, 2.0, 2.0);
        assert!((a - b).abs() < 1e-15);
    }
}
