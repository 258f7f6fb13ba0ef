//! Sec. 4.2: the dwell time τd = N·τs, the bound ln μ/κ it must exceed, and the least multiple
//! of τs above a bound.

use super::*;

/// Sec. 4.2: τd = N·τs for an integer N ≥ 1.
pub(super) fn dwell_multiple(tau_d: f64, tau_s: f64, at: Span) -> Result<u64, Vec<Error>> {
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
pub(super) fn dwell_bound(mu: f64, kappa: f64) -> f64 {
    Interval::point(mu)
        .ln()
        .map_or(f64::INFINITY, |l| (l / Interval::point(kappa)).hi())
}

/// The dwell time the product enforces, N·τs, enclosed (a point when the product is a float).
pub(super) fn enforced_dwell(steps: u64, tau_s: f64) -> Interval {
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

/// Thm 4.2's time condition: τd = N·τs and τd > ln μ / κ, checked with the dwell N·τs the
/// abstraction enforces, rounded down, against ln μ / κ rounded up; without a dwell time μ must
/// be 1 (Thm 4.1). The theorem, τd enclosed, N, and the bound ln μ / κ.
pub(super) type TimeCondition = (Theorem, Option<Interval>, Option<u64>, f64);

/// See [`TimeCondition`].
pub(super) fn dwell_condition(
    system: &System,
    mu: f64,
    kappa: f64,
    cert_span: Span,
) -> Result<TimeCondition, Vec<Error>> {
    let tau_s = system.sampling.value;
    let bound = dwell_bound(mu, kappa);
    let smallest = smallest_dwell(bound, tau_s);
    Ok(match system.dwell {
        None if mu > 1.0 => {
            return Err(vec![Error::DwellRequired {
                at: cert_span,
                mu,
                bound,
                smallest,
            }]);
        }
        None => (Theorem::CommonLyapunov, None, None, bound),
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
            (
                Theorem::MultipleLyapunovDwell,
                Some(enforced),
                Some(steps),
                bound,
            )
        }
    })
}
