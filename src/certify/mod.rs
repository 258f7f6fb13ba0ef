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
pub mod quadratic;
/// The contraction certificate of nonlinear modes over a region.
pub mod region;
#[cfg(feature = "sdp")]
pub mod search;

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
    /// integrator's estimate of its error ([`crate::numerics::ode::integrate_estimated`]).
    pub fn integrate(&self, x: &[f64], t: f64, tol: f64) -> Option<(Vec<f64>, f64)> {
        let mut scratch = Vec::new();
        crate::numerics::ode::integrate_estimated(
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
}

/// The most symbolic states an abstraction may have where its indices are u32 (2³² − 1): the
/// stored tables, the dwell-time and target games. Only the implicit abstraction's safety game
/// of Thm 4.1 numbers points in 64 bits past it (`driver::check` enforces the limit, since only
/// it knows which abstraction applies).
pub const MAX_SYMBOLIC_STATES: u128 = (1 << 32) - 1;

/// Checks the theorem conditions and derives the abstraction's parameters.
pub fn check(system: System) -> Result<Certified, Vec<Error>> {
    let mut errors = Vec::new();

    // Affine data of every affine mode; nonlinear ones are certified on a region below.
    let affine: Vec<Option<(DMatrix<f64>, nalgebra::DVector<f64>)>> = system
        .modes
        .iter()
        .map(|mode| match &mode.dynamics {
            Dynamics::Affine { a, b } => Some((a.clone(), b.clone())),
            Dynamics::Nonlinear { .. } => None,
        })
        .collect();
    let nonlinear_modes = nonlinear::modes(&system);
    if let (Certificate::Auto { span, .. }, Some((p, _, _))) =
        (&system.certificate, nonlinear_modes.first())
    {
        errors.push(Error::AutoNonlinear {
            at: *span,
            mode_at: system.modes[*p].span,
            mode: system.modes[*p].name.clone(),
        });
        return Err(errors);
    }
    let mut found = None;
    let (matrices, common, claim, cert_span) = match &system.certificate {
        Certificate::Auto { span, common } => {
            let affine: Vec<_> = affine.iter().flatten().cloned().collect();
            let mut f = find_certificate(&affine, *common, *span, &system)?;
            // The solver's last digits are noise (and differ between BLAS builds): keep seven
            // significant digits of the largest entry. The checker below decides whether the
            // rounded matrices still certify, exactly as for a user's.
            for m in f.matrices.iter_mut() {
                *m = round_matrix(m, 7);
            }
            let matrices = f
                .matrices
                .iter()
                .map(|m| Matrix {
                    value: m.clone(),
                    span: *span,
                    entries: vec![*span; m.len()],
                })
                .collect();
            found = Some(f);
            (matrices, *common, None, *span)
        }
        Certificate::Given {
            matrices,
            common,
            kappa,
            span,
        } => (matrices.clone(), *common, *kappa, *span),
    };

    // (2.1): each M symmetric positive definite; α, ᾱ from its eigenvalues.
    let mut certs = Vec::new();
    for m in &matrices {
        match positive_definite(m) {
            Ok(c) => certs.push(c),
            Err(e) => errors.push(e),
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let m_of = |p: usize| &certs[if common { 0 } else { p }].m;

    let tau_s = system.sampling.value;
    // The matrix exponential (nalgebra's, and the enclosure's scaling) is meaningless, and
    // nalgebra's does not return, far beyond the double range of its scaling: refuse first.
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
    if !scale_errors.is_empty() {
        errors.extend(scale_errors);
        return Err(errors);
    }
    // (2.2): κ_p > 0 for every affine mode.
    let mut affine_kappas = vec![f64::NAN; system.modes.len()];
    for (p, ab) in affine.iter().enumerate() {
        if let Some((a, _)) = ab {
            match decreasing(a, m_of(p), &system, p, cert_span) {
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

    // Nonlinear modes: κ_p and e depend on the region R, which depends on ε. With ε given
    // (or no nonlinear mode) one pass; with only η given, ε is guessed, R built for it, and
    // the guess accepted once the ε the theorem then needs is at most the guess (R covers it).
    // The first guess with η given is η itself: ε = (η + e)/f ≥ η (f = (1 − e^{−κτs})·α/γ < 1
    // in eq. 4.1, and eq. 4.3 multiplies it by a factor ≤ 1), so nothing smaller
    // can settle, and a guess of 0 left R no room for the integrator's error (e ≤ ε + margin
    // failed at e = 2·10⁻⁶ for η = 0.022, reported as unproven).
    let mut epsilon_guess = system
        .precision
        .epsilon
        .or(system.precision.eta)
        .map_or(0.0, |e| e.value);
    let mut attempt = 0;
    let derived = loop {
        let d = derive(
            &system,
            &certs,
            common,
            claim,
            cert_span,
            &affine,
            &affine_kappas,
            &flows,
            &nonlinear_modes,
            epsilon_guess,
        )?;
        let settled =
            d.region.is_none() || system.precision.epsilon.is_some() || d.epsilon <= epsilon_guess;
        if settled {
            break d;
        }
        attempt += 1;
        if attempt >= 8 || !d.epsilon.is_finite() {
            return Err(vec![Error::EpsilonUnsettled {
                at: system.precision.span,
                epsilon: d.epsilon,
            }]);
        }
        epsilon_guess = d.epsilon * 1.25;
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
    } = derived;

    // The lattice and the sets on it.
    let lattice = Lattice::new(eta, &system.domain).ok_or_else(|| {
        vec![Error::LatticeTooLarge {
            at: system.precision.span,
            points: f64::INFINITY,
            spacing: 2.0 * eta / (system.dimension() as f64).sqrt(),
        }]
    })?;
    let (safe, avoid, reach) = sets_on_lattice(&system, &lattice)?;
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
        system,
    })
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
        Some(nonlinear::region(system, epsilon)?)
    };
    let mut kappas = affine_kappas.to_vec();
    let mut proofs = vec![None; system.modes.len()];
    if let Some(r) = &region {
        for &(p, rhs, source) in nonlinear_modes {
            match nonlinear::contraction(system, p, rhs, source, &cert_of(p).m, r, cert_span) {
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

    // α = min α_p, ᾱ = max ᾱ_p; (3.1) holds with γ_p = ᾱ_p by the triangle inequality of the
    // M_p-norm, so γ = ᾱ.
    // √ rounded down for α, up for ᾱ: α² ≤ λmin and ᾱ² ≥ λmax exactly.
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
    let gamma = alpha_upper;

    // (2.4): μ = max over pairs; a certificate whose matrices are all equal is a common one.
    let all_equal = certs.windows(2).all(|w| w[0].m == w[1].m);
    let mu = if common || all_equal {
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
    };

    // Time: τd = N τs, and τd > ln μ / κ (Thm 4.2), checked with the dwell N·τs that the
    // abstraction enforces, rounded down, against ln μ / κ rounded up.
    let tau_s = system.sampling.value;
    let bound = dwell_bound(mu, kappa);
    let smallest = smallest_dwell(bound, tau_s);
    let (theorem, tau_d, dwell_steps) = match system.dwell {
        None if mu > 1.0 => {
            return Err(vec![Error::DwellRequired {
                at: cert_span,
                mu,
                bound,
                smallest,
            }]);
        }
        None => (Theorem::CommonLyapunov, None, None),
        Some(d) => {
            let steps = dwell_multiple(d.value, tau_s, d.span)?;
            let enforced = enforced_dwell(steps, tau_s);
            if enforced.lo() <= bound {
                return Err(vec![Error::DwellTooShort {
                    at: d.span,
                    tau_d: enforced.lo(),
                    bound,
                    smallest,
                }]);
            }
            (Theorem::MultipleLyapunovDwell, Some(enforced), Some(steps))
        }
    };

    // Eq. (4.1) / (4.3): η + e ≤ f·ε, with f rounded down.
    let factor =
        theorem_factor_enclosure(kappa, tau_s, tau_d, mu, alpha_lower, alpha_upper, gamma).lo();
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
    let (eta, epsilon) = precision(system, theorem, factor, flow_error)?;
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
    })
}

/// Per axis, sup over the box of |f_i| (rounded up; the region proof has shown f defined there).
fn speeds(rhs: &[crate::model::Expr], b: &[Interval]) -> Vec<f64> {
    rhs.iter()
        .map(|f| f.eval_box(b).map_or(f64::INFINITY, |v| v.mag()))
        .collect()
}

/// `lyapunov … auto`: the SDP search (feature `sdp`), whose result is then checked like a
/// user-given certificate.
#[cfg(feature = "sdp")]
fn find_certificate(
    affine: &[(DMatrix<f64>, nalgebra::DVector<f64>)],
    common: bool,
    at: Span,
    system: &System,
) -> Result<Found, Vec<Error>> {
    let a = search::a_matrices(affine);
    let tau_s = system.sampling.value;
    // The dwell the product will enforce, N·τs (an ill-formed dwell is reported later).
    let dwell = system
        .dwell
        .and_then(|d| dwell_multiple(d.value, tau_s, d.span).ok())
        .map(|n| (tau_s, enforced_dwell(n, tau_s).lo()));
    let start = std::time::Instant::now();
    let result = if common {
        search::common(&a, tau_s)
    } else {
        search::multiple(&a, dwell)
    };
    let result = result.map(|f| Found {
        seconds: start.elapsed().as_secs_f64(),
        ..f
    });
    result.map_err(|f| {
        vec![match f {
            search::Failure::Unstable { mode, abscissa } => Error::NotDecreasing {
                at: system.modes[mode].span,
                certificate: at,
                mode: system.modes[mode].name.clone(),
                kappa: -abscissa,
            },
            search::Failure::NoCommon { dwell_bound } => Error::NoCommonCertificate {
                at,
                modes: system.modes.iter().map(|m| m.name.clone()).collect(),
                smallest_dwell: dwell_bound.map(|b| smallest_dwell(b, tau_s)),
            },
            search::Failure::NoMultiple => Error::NoCertificate { at },
            search::Failure::Solver(detail) => Error::SolverFailed { at, detail },
        }]
    })
}

#[cfg(not(feature = "sdp"))]
fn find_certificate(
    _affine: &[(DMatrix<f64>, nalgebra::DVector<f64>)],
    _common: bool,
    at: Span,
    _system: &System,
) -> Result<Found, Vec<Error>> {
    Err(vec![Error::AutoUnavailable { at }])
}

/// What the certificate search found, for the report (only the `sdp` feature builds one).
#[derive(Clone, Debug)]
pub struct Found {
    /// One matrix (common) or one per mode.
    pub matrices: Vec<DMatrix<f64>>,
    /// The κ the LMIs were solved for (the checker recomputes the true one).
    pub kappa_target: f64,
    /// μ² the LMIs were solved for (1 for common).
    pub mu_squared_target: f64,
    /// With `multiple auto`: whether a common certificate (μ = 1) was found infeasible.
    pub no_common: bool,
    /// Number of SDPs solved.
    pub solves: usize,
    /// What the search optimised, and the best value it found (the solver's, in floating
    /// point; the checker's numbers are the ones that count).
    pub objective: Objective,
    pub value: f64,
    /// `multiple … auto` with a dwell time: the common certificate was better and is used.
    pub common_chosen: bool,
    /// Wall time of the search, in seconds.
    pub seconds: f64,
}

/// The objective of the certificate search (docs/theory.md, "Certificate search").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Objective {
    /// Maximise the factor (1 − e^{−κτs})·α/γ of eq. (4.1): `common … auto`.
    Factor,
    /// Minimise the dwell bound ln μ/κ: `multiple … auto` without a dwell time.
    DwellBound,
    /// Maximise the factor of eq. (4.3) at the given dwell: `multiple … auto` with `dwell`.
    DwellFactor,
}

impl Objective {
    /// The name in `check --json` (docs/check-json.md).
    pub fn name(self) -> &'static str {
        match self {
            Objective::Factor => "factor_4_1",
            Objective::DwellBound => "dwell_bound",
            Objective::DwellFactor => "factor_4_3",
        }
    }
}

/// `m` with every entry rounded to a multiple of 10^(e − digits + 1), e the decimal exponent of
/// its largest entry.
fn round_matrix(m: &DMatrix<f64>, digits: i32) -> DMatrix<f64> {
    let top = m.abs().max();
    if !(top > 0.0 && top.is_finite()) {
        return m.clone();
    }
    let exp = top.log10().floor() as i32 - digits + 1;
    let quantum = 10f64.powi(exp);
    // Through the decimal string, so the value is the f64 nearest to k·10^exp and prints as
    // written (2.382096, not 2.3820959999999998; 0, not −0).
    m.map(|x| {
        let k = (x / quantum).round() as i64;
        format!("{k}e{exp}").parse::<f64>().unwrap_or(x) + 0.0
    })
}

/// Eq. (2.1): M symmetric positive definite, so α(s) = √λmin·s ≤ V ≤ √λmax·s = ᾱ(s).
fn positive_definite(m: &Matrix) -> Result<MatrixCertificate, Error> {
    let n = m.value.nrows();
    let scale = m.value.abs().max();
    // Beyond this the eigen-decomposition and xᵀMx overflow (or underflow) in f64 and λmin
    // comes back NaN; an all-zero M is left to the positive-definiteness check below.
    if scale > 0.0 && !(1e-150..=1e150).contains(&scale) {
        return Err(Error::CertificateOutOfRange {
            at: m.span,
            largest: scale,
        });
    }
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (m.value[(i, j)], m.value[(j, i)]);
            if (a - b).abs() > 1e-12 * scale {
                return Err(Error::NotSymmetric {
                    at: m.entries[i * n + j],
                    other: m.entries[j * n + i],
                    i: i + 1,
                    j: j + 1,
                    mij: a,
                    mji: b,
                });
            }
        }
    }
    // The certificate is this exactly symmetric float matrix: (a + b)/2 = (b + a)/2.
    let sym = (&m.value + m.value.transpose()) / 2.0;
    // Below this, a float estimate of λmin says nothing about its sign: the eigenvalues of the
    // rounded matrix are only known to within about n·u·‖M‖ (Weyl), so a smaller |λmin| is
    // reported as "could not be proven", with the conditioning as the reason.
    let resolution =
        4.0 * sym.nrows() as f64 * crate::numerics::interval::UNIT_ROUNDOFF * sym.norm();
    let spectrum = quadratic::spectrum(&sym).map_err(|lambda_min| Error::NotPositiveDefinite {
        at: m.span,
        lambda_min,
        resolution: (lambda_min.abs() <= resolution).then_some(resolution),
    })?;
    Ok(MatrixCertificate { m: sym, spectrum })
}

/// Eq. (2.2): κ_p > 0, V decreases along mode p.
fn decreasing(
    a: &DMatrix<f64>,
    m: &DMatrix<f64>,
    system: &System,
    p: usize,
    cert_span: Span,
) -> Result<f64, Error> {
    let mode = &system.modes[p];
    // A κ > 0 is proven, or the mode is rejected with the float estimate of κ_p.
    quadratic::decay_rate(a, m).map_err(|estimate| Error::NotDecreasing {
        at: mode.span,
        certificate: cert_span,
        mode: mode.name.clone(),
        kappa: estimate,
    })
}

/// Sec. 4.2: τd = N·τs for an integer N ≥ 1.
fn dwell_multiple(tau_d: f64, tau_s: f64, at: Span) -> Result<u64, Vec<Error>> {
    let r = tau_d / tau_s;
    let n = r.round();
    if n < 1.0 || (r - n).abs() > 1e-9 * r.max(1.0) {
        return Err(vec![Error::DwellNotMultiple { at, tau_d, tau_s }]);
    }
    if n > u32::MAX as f64 {
        return Err(vec![Error::DwellTooLong { at, steps: n }]);
    }
    Ok(n as u64)
}

/// ln μ / κ, rounded up (κ > 0, μ ≥ 1).
fn dwell_bound(mu: f64, kappa: f64) -> f64 {
    Interval::point(mu)
        .ln()
        .map_or(f64::INFINITY, |l| (l / Interval::point(kappa)).hi())
}

/// The largest ‖[A b]‖∞·τs for which the flow over one period is computed (nalgebra's
/// exponential was seen not to return at 10⁴⁰).
const MAX_FLOW_NORM: f64 = 1e30;

/// The dwell time the product enforces, N·τs, enclosed (a point when the product is a float).
fn enforced_dwell(steps: u64, tau_s: f64) -> Interval {
    Interval::point(steps as f64) * tau_s
}

/// The least multiple N·τs of τs whose enclosure lies strictly above `bound`.
pub fn smallest_dwell(bound: f64, tau_s: f64) -> f64 {
    let k = (bound / tau_s).floor() + 1.0;
    if !(k.is_finite() && k < 1e15) {
        return f64::INFINITY;
    }
    let mut k = k.max(1.0);
    while enforced_dwell(k as u64, tau_s).lo() <= bound {
        k += 1.0;
    }
    k * tau_s
}

/// The factor f of eq. (4.1) (Thm 4.1) or eq. (4.3) (Thm 4.2), rounded down: η ≤ f·ε is the
/// condition (see [`theorem_factor_enclosure`]).
pub fn theorem_factor(
    kappa: f64,
    tau_s: f64,
    tau_d: Option<f64>,
    mu: f64,
    alpha_lower: f64,
    alpha_upper: f64,
    gamma: f64,
) -> f64 {
    let tau_d = tau_d.map(Interval::point);
    theorem_factor_enclosure(kappa, tau_s, tau_d, mu, alpha_lower, alpha_upper, gamma).lo()
}

/// The factor f of eq. (4.1) / (4.3) evaluated in interval arithmetic: the exact value of the
/// formula at these (exact, float) arguments lies in the result, for every τd in the interval
/// `tau_d`. With linear class-K functions, γ⁻¹(c·α(ε)) = c·α/γ·ε and ᾱ⁻¹(α(ε)) = α/ᾱ·ε:
///
/// f = min{ (1/μ − e^{−κτd})/(1 − e^{−κτd}) · (1 − e^{−κτs}) · α/γ, α/ᾱ },
///
/// the first factor being 1 without a dwell time (Thm 4.1). Any valid κ (a lower bound of the
/// true rates), α (lower), ᾱ, γ, μ (upper) make the theorem's hypotheses hold, so the lower end
/// of this enclosure is an admissible factor.
pub fn theorem_factor_enclosure(
    kappa: f64,
    tau_s: f64,
    tau_d: Option<Interval>,
    mu: f64,
    alpha_lower: f64,
    alpha_upper: f64,
    gamma: f64,
) -> Interval {
    let k = Interval::point(kappa);
    // 1 − e^{−κτs} = −expm1(−κτs), accurate for small κτs.
    let contraction = -(-(k * tau_s)).exp_m1();
    let dwell = match tau_d {
        None => Interval::ONE,
        Some(td) => {
            let x = k * td;
            (Interval::ONE / mu - (-x).exp()) / -(-x).exp_m1()
        }
    };
    let alpha = Interval::point(alpha_lower);
    (dwell * contraction * alpha / gamma).min(alpha / alpha_upper)
}

/// Per axis, a bound on |q_j| for every lattice point q of the domain, for any η ≤ `eta_max`:
/// an edge x snaps to an index k with |k| ≤ |x/h|(1 + u)(1 + 10⁻⁹) + 10⁻⁹ (`lattice::SNAP`),
/// and h ≤ 2η, so |k·h| ≤ |x|·(1 + 10⁻⁸) + 10⁻⁸·η.
fn lattice_reach(b: &crate::model::BoxSet, eta_max: f64) -> Vec<f64> {
    b.lo.iter()
        .zip(&b.hi)
        .map(|(l, h)| {
            let x = Interval::point(l.abs().max(h.abs()));
            (x * (1.0 + 1e-8) + Interval::point(1e-8) * eta_max).hi()
        })
        .collect()
}

/// The rounding the abstraction adds to the flow error (`abstraction::Geometry`), for η ≤
/// `eta_max` in dimension n: a lattice point's coordinate is fl(k·h), within u·|k·h| + 2⁻¹⁰⁷⁵
/// of k·h; and the test fl(Σ fl(fl(yᵢ − cᵢ)²)) ≤ fl(η·η) accepts only points with
/// ‖y − c‖ ≤ η·√((1 + u)/(1 − u)^{n+2}) + √((n + 1)·2⁻¹⁰⁷⁵/(1 − u)^{n+2}) (docs/theory.md,
/// "The flow error e"). The result is u‖reach‖ + √n·2⁻¹⁰⁷⁵ + the excess of that radius over
/// η, rounded up.
fn lattice_rounding(n: usize, eta_max: f64, reach: &[f64]) -> Interval {
    let u = Interval::point(UNIT_ROUNDOFF);
    let one_minus = Interval::point(1.0 - UNIT_ROUNDOFF); // exact
    let shrink = one_minus.powi(n as u32 + 2);
    let tiny = Interval::point(2f64.powi(-1074)) / 2.0;
    let stretch = ((Interval::ONE + u) / shrink)
        .sqrt()
        .unwrap_or(Interval::ENTIRE);
    let floor = (Interval::point((n + 1) as f64) * tiny / shrink)
        .sqrt()
        .unwrap_or(Interval::ENTIRE);
    let test = (stretch - 1.0) * eta_max + floor;
    let norm = reach
        .iter()
        .fold(Interval::ZERO, |acc, &r| acc + Interval::point(r).square())
        .sqrt()
        .unwrap_or(Interval::ENTIRE);
    let coords = u * norm + Interval::point((n as f64).sqrt()) * 1.0001 * tiny;
    Interval::point((test + coords).hi())
}

/// η and ε from what the spec gives: max(η + e, ρ) ≤ f·ε must hold, proven with η + e rounded
/// up and f·ε rounded down, where ρ is the lattice's covering radius h·√n/2 (rounded up) with
/// the float spacing h = 2η/√n: every point of the plane is within ρ of a lattice point, which
/// the initial relation ᾱ(ρ) ≤ α(ε) needs (α/ᾱ ≥ f).
fn precision(
    system: &System,
    theorem: Theorem,
    factor: f64,
    e: f64,
) -> Result<(f64, f64), Vec<Error>> {
    let p = &system.precision;
    let n = system.dimension();
    let admissible = |eta: f64, eps: f64| {
        let lhs = (Interval::point(eta) + e).hi().max(covering_radius(eta, n));
        lhs <= (Interval::point(factor) * eps).lo()
    };
    // The largest admissible η for ε: f·ε − e rounded down, then a few ulps lower if the
    // covering radius needs it.
    let max_eta = |eps: f64| {
        let mut eta = (Interval::point(factor) * eps - e).lo();
        for _ in 0..8 {
            if admissible(eta, eps) || eta <= 0.0 {
                break;
            }
            eta = crate::numerics::interval::next_down(eta);
        }
        eta
    };
    // The smallest admissible ε for η: (η + e)/f rounded up, then a few ulps higher if needed.
    let min_epsilon = |eta: f64| {
        let mut eps = ((Interval::point(eta) + e) / factor).hi();
        for _ in 0..8 {
            if admissible(eta, eps) || !eps.is_finite() {
                break;
            }
            eps = crate::numerics::interval::next_up(eps);
        }
        eps
    };
    match (p.epsilon, p.eta) {
        (Some(eps), Some(eta)) => {
            if !admissible(eta.value, eps.value) {
                return Err(vec![Error::EtaTooLarge {
                    at: eta.span,
                    epsilon_at: eps.span,
                    theorem: theorem.number(),
                    eta: eta.value,
                    max_eta: max_eta(eps.value),
                    min_epsilon: min_epsilon(eta.value),
                }]);
            }
            Ok((eta.value, eps.value))
        }
        (Some(eps), None) => {
            let eta = max_eta(eps.value);
            if !(eta > 0.0 && admissible(eta, eps.value)) {
                let d = &system.domain;
                return Err(vec![Error::EtaNotPositive {
                    at: eps.span,
                    factor_epsilon: (Interval::point(factor) * eps.value).lo(),
                    flow_error: e,
                    offset: d.lo.iter().chain(&d.hi).fold(0.0, |a, v| a.max(v.abs())),
                    width: (0..d.lo.len())
                        .map(|i| d.hi[i] - d.lo[i])
                        .fold(0.0, f64::max),
                }]);
            }
            Ok((eta, eps.value))
        }
        (None, Some(eta)) => {
            let eps = min_epsilon(eta.value);
            if !eps.is_finite() {
                return Err(vec![Error::EpsilonInfinite {
                    at: eta.span,
                    eta: eta.value,
                }]);
            }
            if !admissible(eta.value, eps) {
                return Err(vec![Error::NotPositive {
                    at: eta.span,
                    what: "the theorem's factor f",
                    value: factor,
                }]);
            }
            Ok((eta.value, eps))
        }
        (None, None) => Err(vec![Error::NoPrecision { at: p.span }]),
    }
}

/// The covering radius h·√n/2 of the lattice of parameter η, with h = 2η/√n as
/// `Lattice::new` computes it in floating point, rounded up.
fn covering_radius(eta: f64, n: usize) -> f64 {
    let h = 2.0 * eta / (n as f64).sqrt();
    let root = Interval::point(n as f64).sqrt().unwrap_or(Interval::ENTIRE);
    (Interval::point(h) * root / 2.0).hi()
}

/// `safe`, `avoid`, `reach` on the lattice; the domain, safe and target sets must hold a point.
type LatticeSets = (Vec<IndexBox>, Vec<IndexBox>, Option<Vec<IndexBox>>);

fn sets_on_lattice(system: &System, lattice: &Lattice) -> Result<LatticeSets, Vec<Error>> {
    let h = lattice.spacing;
    let bounds = lattice.bounds();
    let mut errors = Vec::new();
    if bounds.is_empty() {
        errors.push(Error::NoLatticePoint {
            at: system.domain.span,
            what: "domain",
            spacing: h,
        });
        return Err(errors);
    }
    let points = bounds.count();
    if points > 1u128 << 40 {
        return Err(vec![Error::LatticeTooLarge {
            at: system.precision.span,
            points: points as f64,
            spacing: h,
        }]);
    }
    let mut on_lattice = |what: &'static str, boxes: &[crate::model::BoxSet], must_hold: bool| {
        let mut out = Vec::new();
        for b in boxes {
            match lattice::index_box(b, h) {
                Some(ib) => {
                    let ib = ib.intersect(&bounds);
                    if must_hold && ib.is_empty() {
                        errors.push(Error::NoLatticePoint {
                            at: b.span,
                            what,
                            spacing: h,
                        });
                    }
                    out.push(ib);
                }
                None => errors.push(Error::LatticeTooLarge {
                    at: b.span,
                    points: f64::INFINITY,
                    spacing: h,
                }),
            }
        }
        out
    };
    let safe = match &system.safe {
        Some(s) => on_lattice("safe set", s, true),
        None => vec![bounds.clone()],
    };
    let avoid = on_lattice("avoid set", &system.avoid, false);
    let reach = system
        .reach
        .as_ref()
        .map(|r| on_lattice("target set", r, true));
    // A target with no lattice point in safe ∖ avoid can never be reached: said here, not by an
    // empty winning set after synthesis. Decided exactly on the boxes (skipped, never guessed,
    // past 10⁶ cells).
    if let (Some(targets), true) = (&reach, errors.is_empty()) {
        let reachable = targets.iter().any(|t| {
            safe.iter().any(|sb| {
                t.intersect(sb)
                    .has_point_outside(&avoid, 1_000_000)
                    .unwrap_or(true)
            })
        });
        if !reachable {
            if let Some(boxes) = &system.reach {
                errors.push(Error::TargetUnsafe {
                    at: boxes[0].span,
                    spacing: h,
                });
            }
        }
    }
    if errors.is_empty() {
        Ok((safe, avoid, reach))
    } else {
        Err(errors)
    }
}

/// Bytes `swc synth` is estimated to need at its peak, computed before building; an upper
/// estimate (measured peaks are 55–75 % of it on the examples), so the memory guard errs on the
/// safe side:
///
/// - the successor tables and the predecessor tables of the games: per (point, mode) a 4-byte
///   row offset, and per transition 4 bytes, twice; the expected number of transitions per
///   (point, mode) is the volume of the η-ball in lattice cells, V_n(√n/2), rounded up;
/// - the game: per (point, mode) N + m bytes of counters (thresholds and flags, or action
///   slots), per symbolic state 4 bytes of worklist at worst; with a target 4 bytes of steps
///   and 1 of counter, for reach-and-stay also the target's safety controller (its allowed
///   sets), for recurrence the steps of two rounds and a membership byte (10 bytes in all);
/// - the output: the allowed-mode sets (packed in place into the controller's, and the file
///   streamed from them); the other
///   artifacts `swc synth` is asked for add `emit::memory_estimate` (`driver::synthesize_with`).
pub fn memory_estimate(
    points: u128,
    modes: usize,
    n: usize,
    dwell_steps: u128,
    symbolic_states: u128,
    problem: crate::model::Problem,
) -> u128 {
    use crate::model::Problem;
    // Saturating throughout: a huge estimate must stay huge, never wrap to a small one.
    let m = modes as u128;
    // A post has at most as many successors as there are lattice points (in 50-D the η-ball
    // holds ~10¹⁰ cells, but a 1-point lattice has 1).
    let per_post = (ball_cells(n).ceil() as u128).min(points).max(1);
    let mul = |a: u128, b: u128| a.saturating_mul(b);
    let transitions = mul(mul(points, m), per_post);
    let graphs = mul(
        2,
        mul(4, mul(points, m)).saturating_add(mul(4, transitions)),
    );
    let game = mul(mul(points, m), dwell_steps.saturating_add(m))
        .saturating_add(mul(4, symbolic_states))
        .saturating_add(match problem {
            Problem::Safety => 0,
            Problem::ReachAvoid => mul(5, symbolic_states),
            Problem::ReachStay => mul(5 + modes.div_ceil(8) as u128, symbolic_states),
            Problem::Recurrence => mul(10, symbolic_states),
        });
    let output = mul(symbolic_states, modes.div_ceil(8) as u128);
    graphs.saturating_add(game).saturating_add(output)
}

/// The most transitions the implicit sweep (`synthesis::implicit`) lists at once per thread.
pub const SWEEP_LIST: usize = 1 << 14;

/// [`memory_estimate`] for the implicit abstraction's games (`synthesis::implicit`, and the
/// dwell-time threshold game `synthesis::dwell` with `dwell_steps`). Nothing grows with the
/// transitions. The peak is the largest of the phases, on top of the process itself (`BASE`:
/// the binary, its libraries, the thread stacks in use), plus a slack for what the allocator
/// keeps around the large buffers:
/// - Thm 4.1, the game: per point the mask byte(s) and a bit of safe ∖ avoid, and two worklist
///   levels, each a list of at most points/64 states (4 bytes): points · (mask + 1/8 + 1/8).
///   A level past the list spills into a bit per point, which is *not* counted: two spilled
///   levels at once would add 2 bits per point (docs/theory.md, "Sizes");
/// - with N, the rounds of the threshold game: the thresholds k (m bytes per point), three bits
///   per row (pending, left_zero, and the rows of a scanned round), two lists of rows/32 4-byte
///   entries, a watched bit per point and the safe bits; then the sets, computed straight into
///   their packed form (m bits per state) while k and the safe bits are alive;
/// - writing ctrl.bin: the controller's sets (the game's masks packed in place, or the threshold
///   game's packed sets) and the steps; the file is streamed from them;
/// - the sweep's lists: each thread holds the successors of at most
///   [`SWEEP_LIST`] transitions, or of one post where a post may have more
///   (`most_successors`, from `Lattice::most_successors`): in a 150-D lattice of 2¹² points
///   every point is within η of every other. The excess over `LIST` is counted (4 bytes each,
///   twice for the vector's growth, for up to 64 threads); the rest is in `BASE`.
///
/// Measured (`bench/scale.py --big`, 2026-12-22): 1.12 times the peak RSS of heater3 at
/// η = 0.005 and 0.0025 (and at 0.0015, 5.2·10⁹ points: 6.13 GiB against 5.46 GiB), 1.08 times
/// that of the paper's second example at η/10, and 1.02–1.17 times it for the small lattices
/// where `BASE` dominates. A sweep that loses every safe point (a drift spec of 32 M points)
/// spills its first level: 0.85 times.
pub fn implicit_memory_estimate(
    points: u128,
    modes: usize,
    dwell_steps: Option<u128>,
    most_successors: u128,
    problem: crate::model::Problem,
) -> u128 {
    use crate::model::Problem;
    const BASE: u128 = 7 << 20;
    let m = modes as u128;
    let mul = |a: u128, b: u128| a.saturating_mul(b);
    let states = mul(points, dwell_steps.map_or(1, |n| mul(m, n)));
    let mask = mul(states, modes.div_ceil(8) as u128);
    let bits = points.div_ceil(8);
    // Thm 4.1: the masks, the safe bits, two worklist levels of up to points/64 listed states.
    let safety = mask.saturating_add(mul(bits, 2));
    // The target games (Thm 4.1): per point the safe and target flags, a counter per mode, the
    // steps, a queue entry and the masks, beside the two bit sets; reach-and-stay and
    // recurrence also keep their invariant's masks (computed first, by the safety game), and
    // recurrence its current Z (a flag per point).
    let target = mul(points, 2 + m + 8)
        .saturating_add(mask)
        .saturating_add(mul(bits, 2));
    let game = match (problem, dwell_steps) {
        (Problem::ReachAvoid, None) => target,
        (Problem::ReachStay, None) => safety.max(target.saturating_add(mask)),
        (Problem::Recurrence, None) => {
            safety.max(target.saturating_add(mask).saturating_add(points))
        }
        (_, None) => safety,
        (problem, Some(n)) => {
            // The threshold game (safety, and the invariants of reach-and-stay and recurrence):
            // k, three bits per row (pending, left_zero, and the rows of a scanned round), two
            // lists of rows/32 entries of 4 bytes, a watched bit per point; then k and the
            // packed sets. The safe bits throughout.
            let k = mul(points, m);
            let events = k
                .saturating_add(mul(3, k.div_ceil(8)))
                .saturating_add(k.div_ceil(4))
                .saturating_add(bits);
            let masks = k.saturating_add(mul(states, m).div_ceil(8));
            let threshold = events.max(masks).saturating_add(bits);
            // The target games on the dwell-time product (`synthesis::arena::DwellArena`): a
            // counter per action slot (m (N − 1) + m² per point, at most m (N + m)), a queue
            // entry and the steps per state, a flag per state for recurrence, beside the
            // invariant's masks and the safe and target flags.
            let product = mul(k, n.saturating_add(m))
                .saturating_add(mul(states, 4 + 4))
                .saturating_add(mul(points, 2))
                .saturating_add(mul(bits, 2));
            match problem {
                Problem::Safety => threshold,
                Problem::ReachAvoid => product.saturating_add(mask),
                Problem::ReachStay => threshold.max(product.saturating_add(mul(mask, 2))),
                Problem::Recurrence => {
                    threshold.max(product.saturating_add(mul(mask, 2)).saturating_add(states))
                }
            }
        }
    };
    // The masks, packed in place into the controller's sets, and with a target the steps; the
    // file is streamed from them.
    let steps = match problem {
        Problem::Safety => 0,
        _ => mul(states, 4),
    };
    // (The threshold game computes the packed sets directly.)
    let sets = match (problem, dwell_steps) {
        (Problem::Safety, Some(_)) => mul(states, m).div_ceil(8),
        _ => mask,
    };
    let write = sets.saturating_add(steps);
    // What the allocator keeps around the large buffers: measured below 1/64 of the points for
    // Thm 4.1 and near 1/40 of the symbolic states with a dwell time.
    let slack = match dwell_steps {
        None => points / 64,
        Some(_) => states / 24,
    };
    let lists = most_successors
        .saturating_sub(SWEEP_LIST as u128)
        .saturating_mul(8 * 64);
    BASE.saturating_add(game.max(write))
        .saturating_add(slack)
        .saturating_add(lists)
}

/// The volume of the n-ball of radius √n/2 (η in units of the lattice spacing): the mean
/// number of lattice points within η of a post.
fn ball_cells(n: usize) -> f64 {
    let r: f64 = (n as f64).sqrt() / 2.0;
    // V_n(r) = π^{n/2} rⁿ / Γ(n/2 + 1), with Γ by its recurrence from Γ(1) or Γ(1/2).
    let half = n as f64 / 2.0 + 1.0;
    let mut gamma = if n % 2 == 0 {
        1.0
    } else {
        std::f64::consts::PI.sqrt()
    };
    let mut x = if n % 2 == 0 { 1.0 } else { 0.5 };
    while x < half - 0.25 {
        gamma *= x;
        x += 1.0;
    }
    std::f64::consts::PI.powf(n as f64 / 2.0) * r.powi(n as i32) / gamma
}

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
