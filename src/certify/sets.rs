//! The spec's boxes on the lattice: safe, avoid and target as integer index boxes.

use super::*;

/// `safe`, `avoid`, `reach` on the lattice; the domain, safe and target sets must hold a point.
pub(super) type LatticeSets = (Vec<IndexBox>, Vec<IndexBox>, Option<Vec<IndexBox>>);

pub(super) fn sets_on_lattice(
    system: &System,
    lattice: &Lattice,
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
