//! Conditions (2.1) and (2.2) on the certificate matrices: M positive definite (α, ᾱ from its
//! proven eigenvalue bounds), κ_p > 0 for every affine mode, and the SDP search of
//! `lyapunov … auto` whose result goes through the same checks.

use super::*;

/// `lyapunov … auto`: the SDP search (feature `sdp`) over `sets`, the matrices of each mode in
/// order (an affine mode's A alone; a nonlinear mode's Jacobian polytope on R, whose points
/// `polytopes[p]` gives), whose result is then checked like a user-given certificate.
#[cfg(feature = "sdp")]
pub(super) fn find_certificate(
    sets: &[Vec<DMatrix<f64>>],
    polytopes: &[Option<&super::polytope::Polytope>],
    common: bool,
    at: Span,
    system: &System,
) -> Result<Found, Vec<Error>> {
    let tau_s = system.sampling.value;
    // The dwell the product will enforce, N·τs (an ill-formed dwell is reported later).
    let dwell = system
        .dwell
        .and_then(|d| dwell_multiple(d.value, tau_s, d.span).ok())
        .map(|n| (tau_s, enforced_dwell(n, tau_s).lo()));
    let start = std::time::Instant::now();
    let result = if common {
        search::common_over(sets, tau_s)
    } else {
        search::multiple_over(sets, dwell)
    };
    let result = result.map(|f| Found {
        seconds: start.elapsed().as_secs_f64(),
        ..f
    });
    result.map_err(|f| {
        vec![match f {
            search::Failure::Unstable {
                mode,
                matrix,
                abscissa,
            } => match polytopes.get(mode).copied().flatten() {
                // A Jacobian of the mode itself (a sample): no metric contracts there.
                Some(p) => {
                    let point = p.points[matrix].clone();
                    Error::NoContractingMetric {
                        at: system.modes[mode].span,
                        certificate: at,
                        mode: system.modes[mode].name.clone(),
                        in_domain: point
                            .iter()
                            .enumerate()
                            .all(|(i, &x)| system.domain.lo[i] <= x && x <= system.domain.hi[i]),
                        point,
                        abscissa,
                    }
                }
                None => Error::NotDecreasing {
                    at: system.modes[mode].span,
                    certificate: at,
                    mode: system.modes[mode].name.clone(),
                    kappa: -abscissa,
                },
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
pub(super) fn find_certificate(
    _sets: &[Vec<DMatrix<f64>>],
    _polytopes: &[Option<&super::polytope::Polytope>],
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
    /// With nonlinear modes: the Jacobian polytopes on R the LMIs were written for, and the
    /// rounds of search and check ([`super::auto`]).
    pub polytope: Option<PolytopeSearch>,
}

/// How `lyapunov … auto` searched with nonlinear modes (docs/theory.md, "Certificates for
/// nonlinear modes").
#[derive(Clone, Debug, PartialEq)]
pub struct PolytopeSearch {
    /// Per nonlinear mode: its index, how its matrices were chosen, how many, on how many cells.
    pub modes: Vec<(usize, super::polytope::Kind, usize, usize)>,
    /// The region R the matrices were taken on, and the ε it was built for.
    pub region: Vec<(f64, f64)>,
    pub epsilon: f64,
    /// The rounds run (each a search on an R, then the whole check) and the one kept (1-based).
    pub rounds: usize,
    pub kept: usize,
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
pub(super) fn round_matrix(m: &DMatrix<f64>, digits: i32) -> DMatrix<f64> {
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
pub(super) fn positive_definite(m: &Matrix) -> Result<MatrixCertificate, Error> {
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
pub(super) fn decreasing(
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
