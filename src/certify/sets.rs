//! The spec's boxes on the lattice: safe, avoid and target as integer index boxes; with
//! `guarantee plant`, first shrunk and inflated by what the plant needs (docs/theory.md,
//! "Boxes that mean what the plant does").

use super::*;
use crate::model::BoxSet;
use crate::numerics::interval::{add_down, add_up};
use crate::vocab::Problem;

/// `guarantee plant`: the boxes synthesis runs on, so that the plant respects the boxes as
/// written at every time. The plant is within ε of its symbolic state at every instant and
/// within ε + δ at every time (δ the excursion bound over the states it can have at an
/// instant), so a symbolic state in a safe box shrunk by ε + δ keeps the plant in the box, and
/// one outside an avoid box inflated by ε + δ keeps it out. A reach or recurrence target is a
/// promise at the instant of arrival: shrunk by ε; a reach-and-stay target holds at every time
/// after: shrunk by ε + δ.
#[derive(Clone, Debug)]
pub struct Margins {
    /// δ over every safe box (the domain without one) inflated by ε, the disturbance included.
    pub delta: f64,
    /// ε + δ, rounded up.
    pub margin: f64,
    /// What the targets are shrunk by.
    pub target_margin: f64,
    pub safe: Vec<BoxSet>,
    pub avoid: Vec<BoxSet>,
    pub reach: Option<Vec<BoxSet>>,
}

/// The boxes of `guarantee plant` (see [`Margins`]); δ from [`super::excursion::per_period`].
pub(super) fn plant_margins(
    system: &System,
    modes: &[ModeCertificate],
    certs: &[MatrixCertificate],
    robust: Option<&robust::Robust>,
    epsilon: f64,
) -> Result<Margins, Vec<Error>> {
    let written_safe: Vec<BoxSet> = system
        .safe
        .clone()
        .unwrap_or_else(|| vec![system.domain.clone()]);
    let mut delta: f64 = 0.0;
    for b in &written_safe {
        let lo: Vec<f64> = b.lo.iter().map(|x| add_down(*x, -epsilon)).collect();
        let hi: Vec<f64> = b.hi.iter().map(|x| add_up(*x, epsilon)).collect();
        delta = delta.max(super::excursion::per_period(
            modes,
            certs,
            system.sampling.value,
            robust,
            &lo,
            &hi,
        ));
    }
    if !delta.is_finite() {
        return Err(vec![Error::PlantMargin {
            at: written_safe[0].span,
            what: "the plant's excursion within a period could not be bounded",
            margin: f64::INFINITY,
        }]);
    }
    let margin = add_up(epsilon, delta);
    let target_margin = match system.problem {
        Problem::ReachStay => margin,
        _ => epsilon,
    };
    let mut errors = Vec::new();
    let mut shrink = |b: &BoxSet, r: f64, what: &'static str| -> BoxSet {
        let lo: Vec<f64> = b.lo.iter().map(|x| add_up(*x, r)).collect();
        let hi: Vec<f64> = b.hi.iter().map(|x| add_down(*x, -r)).collect();
        if lo.iter().zip(&hi).any(|(l, h)| l > h) {
            errors.push(Error::PlantMargin {
                at: b.span,
                what,
                margin: r,
            });
        }
        BoxSet {
            lo,
            hi,
            span: b.span,
        }
    };
    let safe_what = if system.safe.is_some() {
        "the safe box"
    } else {
        "the domain (the safe set: no `safe` is written)"
    };
    let safe: Vec<BoxSet> = written_safe
        .iter()
        .map(|b| shrink(b, margin, safe_what))
        .collect();
    let reach = system.reach.as_ref().map(|r| {
        r.iter()
            .map(|b| shrink(b, target_margin, "the target box"))
            .collect()
    });
    let avoid = system
        .avoid
        .iter()
        .map(|b| BoxSet {
            lo: b.lo.iter().map(|x| add_down(*x, -margin)).collect(),
            hi: b.hi.iter().map(|x| add_up(*x, margin)).collect(),
            span: b.span,
        })
        .collect();
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(Margins {
        delta,
        margin,
        target_margin,
        safe,
        avoid,
        reach,
    })
}

/// `safe`, `avoid`, `reach` on the lattice; the domain, safe and target sets must hold a point.
pub(super) type LatticeSets = (Vec<IndexBox>, Vec<IndexBox>, Option<Vec<IndexBox>>);

pub(super) fn sets_on_lattice(
    system: &System,
    lattice: &Lattice,
    margins: Option<&Margins>,
) -> Result<LatticeSets, Vec<Error>> {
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
    let (safe, avoid, reach) = match margins {
        None => (
            match &system.safe {
                Some(s) => on_lattice("safe set", s, true),
                None => vec![bounds.clone()],
            },
            on_lattice("avoid set", &system.avoid, false),
            system
                .reach
                .as_ref()
                .map(|r| on_lattice("target set", r, true)),
        ),
        Some(m) => (
            on_lattice("safe set (shrunk by ε + δ)", &m.safe, true),
            on_lattice("avoid set", &m.avoid, false),
            m.reach
                .as_ref()
                .map(|r| on_lattice("target set (shrunk)", r, true)),
        ),
    };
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
