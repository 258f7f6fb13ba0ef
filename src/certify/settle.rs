//! η, ε and the region R settled together (issue 29): with nonlinear modes κ_p and e depend on
//! R, and R on ε, so with only η given ε is guessed, R built for the guess, and the guess
//! accepted once the ε the theorem then needs is within it; then refined at the need while it
//! shrinks. Every round is kept (`nonlinear::Region::settling`) for the report, and where a
//! round's larger R makes a proof fail, `swc::precision::no_fixed_point` lists them
//! (docs/theory.md, "ε and R").

use super::{
    AffineData, AffineFlow, Derived, MatrixCertificate, NonlinearModes, derive, nonlinear,
};
use crate::diag::{Error, Span};
use crate::model::System;

/// η, ε and, with nonlinear modes, the region R, settled together: κ_p and e of a nonlinear
/// mode depend on R, which depends on ε.
#[allow(clippy::too_many_arguments)]
pub(super) fn settle_epsilon(
    system: &System,
    certs: &[MatrixCertificate],
    common: bool,
    claim: Option<crate::model::Value>,
    cert_span: Span,
    affine: &AffineData,
    affine_kappas: &[f64],
    flows: &[Option<AffineFlow>],
    nonlinear_modes: &NonlinearModes<'_>,
) -> Result<Derived, Vec<Error>> {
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
    // Everything of the spec fixed, ε the one argument.
    let derive_at = |epsilon: f64| {
        derive(
            system,
            certs,
            common,
            claim,
            cert_span,
            affine,
            affine_kappas,
            flows,
            nonlinear_modes,
            epsilon,
        )
    };
    let mut rounds: Vec<nonlinear::Settling> = Vec::new();
    loop {
        let d = derive_at(epsilon_guess);
        // A proof that fails on the R of a later round: the rounds so far say why R grew.
        let mut d = match d {
            Ok(d) => d,
            Err(errors) if !rounds.is_empty() => {
                let mut all = vec![Error::NoFixedPoint {
                    at: system.precision.span,
                    rounds: rounds
                        .iter()
                        .map(|r| {
                            let b = r.region.iter().map(|i| (i.lo(), i.hi())).collect();
                            (r.guess, b, r.kappa, r.needed)
                        })
                        .collect(),
                    failed_at: epsilon_guess,
                }];
                all.extend(errors);
                return Err(all);
            }
            Err(errors) => return Err(errors),
        };
        let settled =
            d.region.is_none() || system.precision.epsilon.is_some() || d.epsilon <= epsilon_guess;
        if let (Some(r), true) = (&mut d.region, system.precision.epsilon.is_none()) {
            rounds.push(nonlinear::Settling {
                guess: epsilon_guess,
                region: r.region.clone(),
                kappa: d.kappa,
                needed: d.epsilon,
            });
            if settled {
                r.settling = rounds;
                // Settled above the ε it needs (the guess was 1.25 times a need): rounds at
                // the need itself, whose smaller R gives κ no smaller and so usually a smaller
                // ε, each kept only if it settles too; at most 3, while ε shrinks by 1 % or more.
                let mut best = d;
                // (One in fuzzing builds, where each input must be quick.)
                for _ in 0..if cfg!(fuzzing) { 1 } else { 3 } {
                    let need = best.epsilon;
                    let Some(r) = &best.region else { break };
                    if r.settling.len() < 2 || need >= r.settling.last().map_or(0.0, |s| s.guess) {
                        break;
                    }
                    let Ok(mut tighter) = derive_at(need) else {
                        break;
                    };
                    if tighter.epsilon > need {
                        break;
                    }
                    let shrank = tighter.epsilon < 0.99 * need;
                    if let (Some(t), Some(r)) = (&mut tighter.region, &mut best.region) {
                        let mut all = std::mem::take(&mut r.settling);
                        all.push(nonlinear::Settling {
                            guess: need,
                            region: t.region.clone(),
                            kappa: tighter.kappa,
                            needed: tighter.epsilon,
                        });
                        t.settling = all;
                    }
                    best = tighter;
                    if !shrank {
                        break;
                    }
                }
                return Ok(best);
            }
        }
        if settled {
            return Ok(d);
        }
        if rounds.len() >= 8 || !d.epsilon.is_finite() {
            return Err(vec![Error::EpsilonUnsettled {
                at: system.precision.span,
                epsilon: d.epsilon,
            }]);
        }
        epsilon_guess = d.epsilon * 1.25;
    }
}
