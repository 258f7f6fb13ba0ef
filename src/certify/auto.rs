//! `lyapunov … auto` with nonlinear modes (issue 29, item 3): the certificate searched on the
//! Jacobian polytopes of the region R ([`super::polytope`]), then checked like a user's.
//!
//! R and M depend on each other: the search needs R (the matrices are the Jacobians on it),
//! and R is built for the ε that the check settles, which depends on M's κ. So the check runs
//! in rounds: the first searches on the R of the first guess of ε (the one
//! `settle::settle_epsilon` starts from: ε given, or η), and each next round on the R the
//! previous round's check settled on, while a round does better than the one before (fewer
//! symbolic states, then a larger factor f, i.e. a smaller ε/η), until R repeats or [`ROUNDS`]
//! have run; the best round is kept. Where the
//! first round's M fails on a larger R of the settling (`no_fixed_point`), the next round
//! searches on the R of the ε that failed. docs/theory.md, "Certificates for nonlinear modes".

use super::polytope::{self, Kind, Polytope};
use super::*;

/// The most rounds of search and check (one in fuzzing builds, where each input must be quick).
const ROUNDS: usize = if cfg!(fuzzing) { 1 } else { 3 };

/// [`super::check`] for `lyapunov … auto` (written at `span`) with nonlinear modes.
pub(super) fn check(
    system: &System,
    affine: &AffineData,
    nonlinear_modes: &NonlinearModes<'_>,
    span: Span,
    common: bool,
) -> Result<Certified, Vec<Error>> {
    if !cfg!(feature = "sdp") {
        return Err(vec![Error::AutoUnavailable { at: span }]);
    }
    let first = system
        .precision
        .epsilon
        .or(system.precision.eta)
        .map_or(0.0, |e| e.value);
    let r = nonlinear::region(system, first)?;
    let (mut region, mut epsilon) = (r.region, r.epsilon);
    let mut best: Option<(Certified, usize)> = None;
    let mut rounds = 0;
    loop {
        rounds += 1;
        let attempt = round(
            system,
            affine,
            nonlinear_modes,
            span,
            common,
            &region,
            epsilon,
        );
        match attempt {
            Ok(c) => {
                let next = c.region.as_ref().map(|r| (r.region.clone(), r.epsilon));
                let improved = best.as_ref().is_none_or(|(b, _)| better(&c, b));
                if !improved {
                    break;
                }
                best = Some((c, rounds));
                match next {
                    Some((r, e)) if rounds < ROUNDS && r != region => (region, epsilon) = (r, e),
                    _ => break,
                }
            }
            Err(errors) => {
                if best.is_some() {
                    break;
                }
                let failed_at = errors.iter().find_map(|e| match e {
                    Error::NoFixedPoint { failed_at, .. } => Some(*failed_at),
                    _ => None,
                });
                match failed_at {
                    Some(e) if rounds < ROUNDS => match nonlinear::region(system, e) {
                        Ok(r) => (region, epsilon) = (r.region, r.epsilon),
                        Err(_) => return Err(errors),
                    },
                    _ => return Err(errors),
                }
            }
        }
    }
    let Some((mut c, kept)) = best else {
        unreachable!("the loop ends with a round kept or returns its errors")
    };
    if let Some(p) = c.found.as_mut().and_then(|f| f.polytope.as_mut()) {
        p.rounds = rounds;
        p.kept = kept;
    }
    Ok(c)
}

/// Whether `a` makes the smaller abstraction: fewer lattice points, then a larger factor f
/// (with η given the lattice is fixed and ε = (η + e)/f).
fn better(a: &Certified, b: &Certified) -> bool {
    (a.symbolic_states, -a.factor) < (b.symbolic_states, -b.factor)
}

/// One round: two candidates, each searched and then checked as a whole, the better kept —
/// M from the vertex matrices of every nonlinear mode's interval Jacobians on `region` (built
/// for `epsilon`), and M from its Jacobians at sample points. Neither wins everywhere: on
/// specs/pendulum.sw the vertices' M gave ε/η 48.3 and the samples' 48.8, on
/// specs/three_tanks.sw the vertices' 1 331 000 lattice points (one interval matrix over all of
/// R with five wide entries, their correlation lost) and the samples' 216 000.
fn round(
    system: &System,
    affine: &AffineData,
    nonlinear_modes: &NonlinearModes<'_>,
    span: Span,
    common: bool,
    region: &[crate::numerics::interval::Interval],
    epsilon: f64,
) -> Result<Certified, Vec<Error>> {
    let most = if common {
        polytope::MOST
    } else {
        polytope::MOST_MULTIPLE
    };
    let polytopes = |kind: Kind| -> Vec<Option<Polytope>> {
        (0..system.modes.len())
            .map(|p| {
                let (_, rhs, _) = nonlinear_modes.iter().find(|(q, _, _)| *q == p)?;
                Some(match kind {
                    Kind::Vertices => polytope::vertices(rhs, region, most)
                        .unwrap_or_else(|| polytope::samples(rhs, region, most)),
                    Kind::Samples => polytope::samples(rhs, region, most),
                })
            })
            .collect()
    };
    let vertices = polytopes(Kind::Vertices);
    let mut candidates = vec![polytopes(Kind::Samples)];
    // Where every mode fell back to samples, the vertices' candidate is the same one.
    if vertices.iter().flatten().any(|p| p.kind == Kind::Vertices) {
        candidates.insert(0, vertices);
    }
    let mut best: Option<Certified> = None;
    let mut failures: Vec<Vec<Error>> = Vec::new();
    for used in candidates {
        match candidate(
            system,
            affine,
            nonlinear_modes,
            span,
            common,
            used,
            region,
            epsilon,
        ) {
            Ok(c) => {
                if best.as_ref().is_none_or(|b| better(&c, b)) {
                    best = Some(c);
                }
            }
            Err(e) => failures.push(e),
        }
    }
    best.ok_or_else(|| {
        // A Jacobian of the mode that is unstable says most; else the samples' failure (the
        // last candidate): the vertices' matrices are not Jacobians of the mode, and an
        // unstable vertex says nothing a user can act on.
        let unstable = failures.iter().position(|e| {
            e.iter()
                .any(|e| matches!(e, Error::NoContractingMetric { .. }))
        });
        let last = failures.len() - 1;
        failures.swap_remove(unstable.unwrap_or(last))
    })
}

/// The search on one choice of matrices, then the whole check with the M it found.
#[allow(clippy::too_many_arguments)]
fn candidate(
    system: &System,
    affine: &AffineData,
    nonlinear_modes: &NonlinearModes<'_>,
    span: Span,
    common: bool,
    used: Vec<Option<Polytope>>,
    region: &[crate::numerics::interval::Interval],
    epsilon: f64,
) -> Result<Certified, Vec<Error>> {
    let sets: Vec<Vec<DMatrix<f64>>> = used
        .iter()
        .zip(affine)
        .map(|(poly, ab)| match (poly, ab) {
            (Some(poly), _) => poly.matrices.clone(),
            (None, Some((a, _))) => vec![a.clone()],
            (None, None) => Vec::new(),
        })
        .collect();
    if sets.iter().all(Vec::is_empty) {
        return Err(vec![Error::NoCertificate { at: span }]);
    }
    // Only samples are Jacobians of the mode: an unstable vertex says nothing about it.
    let points: Vec<Option<&Polytope>> = used
        .iter()
        .map(|p| p.as_ref().filter(|p| p.kind == Kind::Samples))
        .collect();
    let found = find_certificate(&sets, &points, common, span, system)?;
    let found = Found {
        polytope: Some(PolytopeSearch {
            modes: used
                .iter()
                .enumerate()
                .filter_map(|(p, poly)| {
                    poly.as_ref()
                        .map(|poly| (p, poly.kind, poly.matrices.len(), poly.cells))
                })
                .collect(),
            region: region.iter().map(|i| (i.lo(), i.hi())).collect(),
            epsilon,
            rounds: 0,
            kept: 0,
        }),
        ..found
    };
    check_with(
        system,
        affine,
        nonlinear_modes,
        found_matrices(found, common, span),
    )
}
