//! `precision epsilon auto` without η (issue 29, item 6): ε searched for the fewest lattice
//! points.
//!
//! With affine modes only, η = f·ε − e grows with ε (f does not depend on it), so the lattice
//! only shrinks as ε grows and there is nothing to search: refused
//! (`swc::precision::epsilon_auto_affine`). With nonlinear modes a larger ε enlarges the region
//! R, which lowers κ and so f, and the lattice is not monotone in ε: it shrinks while ε grows,
//! then grows again or the proofs fail where R reaches states that do not contract. The search
//! checks ε on a grid of factors of 2 from the domain's largest width L down to L/4096 (in
//! parallel, kept in order), then refines around the best by golden section on ln ε; each ε is
//! the whole check with that ε given, and the one with the fewest lattice points (ties: the
//! smaller ε) is kept. Each ε tried has three significant digits, so the report prints it
//! exactly and it can be written back into the spec. Every ε tried is reported, with its lattice or the diagnostic that
//! refused it. docs/theory.md, "ε searched".

use super::Derived;
use crate::diag::{Error, Span};
use crate::lattice::Lattice;
use crate::model::System;
use rayon::prelude::*;

/// The grid's ε: L·2^{−k} for k = 0..GRID (fewer in fuzzing builds, where each input must be
/// quick: the same code, a coarser search).
const GRID: i32 = if cfg!(fuzzing) { 4 } else { 13 };
/// Golden-section steps around the grid's best.
const REFINE: usize = if cfg!(fuzzing) { 1 } else { 10 };

/// One ε the search checked.
#[derive(Clone, Debug, PartialEq)]
pub struct Tried {
    pub epsilon: f64,
    /// η and the lattice's points (`u128::MAX` past the lattice's index range), or the code of
    /// the first diagnostic that refused this ε.
    pub outcome: Result<(f64, u128), &'static str>,
}

/// What the search tried and kept.
#[derive(Clone, Debug, PartialEq)]
pub struct EpsilonSearch {
    /// In the order tried: the grid from the largest ε down, then the refinement.
    pub tried: Vec<Tried>,
    pub kept: f64,
    /// The ε kept is the largest tried (L): the lattice still shrank there, and a larger ε,
    /// if the proofs held, would give fewer points still.
    pub at_largest: bool,
}

/// The search, with `check_at(ε)` the whole derivation with ε given.
pub(super) fn search(
    system: &System,
    at: Span,
    check_at: &(dyn Fn(f64) -> Result<Derived, Vec<Error>> + Sync),
) -> Result<(Derived, EpsilonSearch), Vec<Error>> {
    let d = &system.domain;
    let width = (0..d.lo.len())
        .map(|i| d.hi[i] - d.lo[i])
        .fold(0.0f64, f64::max);
    if !(width.is_finite() && width > 0.0) {
        return Err(vec![Error::NoPrecision { at }]);
    }
    let points = |r: &Result<Derived, Vec<Error>>| -> Result<(f64, u128), &'static str> {
        match r {
            Ok(d) => Ok((
                d.eta,
                Lattice::new(d.eta, &system.domain).map_or(u128::MAX, |l| l.points()),
            )),
            Err(e) => Err(e.first().map_or("", |e| e.describe().code)),
        }
    };
    let grid: Vec<f64> = (0..GRID)
        .map(|k| three_digits(width * 2f64.powi(-k)))
        .collect();
    let results: Vec<Result<Derived, Vec<Error>>> = grid.par_iter().map(|&e| check_at(e)).collect();
    let mut tried: Vec<Tried> = grid
        .iter()
        .zip(&results)
        .map(|(&epsilon, r)| Tried {
            epsilon,
            outcome: points(r),
        })
        .collect();
    // Fewest points, then the smaller ε.
    let key = |t: &Tried| t.outcome.as_ref().ok().map(|&(_, p)| (p, t.epsilon));
    let best_at = (0..tried.len())
        .filter(|&i| key(&tried[i]).is_some())
        .min_by(|&a, &b| key(&tried[a]).partial_cmp(&key(&tried[b])).unwrap());
    let Some(best_at) = best_at else {
        // Nothing accepted: the search's account, then why the smallest ε that is not refused
        // for η ≤ 0 alone failed (the nearest to an accepted one, usually), else the smallest's.
        let chosen = (0..results.len())
            .rev()
            .find(|&i| {
                !matches!(
                    &results[i],
                    Err(e) if matches!(e.first(), Some(Error::EtaNotPositive { .. }))
                )
            })
            .unwrap_or(results.len() - 1);
        let mut all = vec![Error::EpsilonSearchFailed {
            at,
            tried: tried
                .iter()
                .map(|t| (t.epsilon, t.outcome.err().unwrap_or("")))
                .collect(),
            shown: grid[chosen],
        }];
        all.extend(
            results
                .into_iter()
                .nth(chosen)
                .and_then(Result::err)
                .unwrap_or_default(),
        );
        return Err(all);
    };
    let mut results: Vec<Option<Result<Derived, Vec<Error>>>> =
        results.into_iter().map(Some).collect();
    let Some(Ok(mut best)) = results[best_at].take() else {
        unreachable!("the best has a lattice")
    };
    let mut best_key = key(&tried[best_at]);
    // Golden section on ln ε between the neighbours of the grid's best.
    let (mut lo, mut hi) = (
        (grid[best_at] / 2.0).max(grid[GRID as usize - 1]).ln(),
        (grid[best_at] * 2.0).min(grid[0]).ln(),
    );
    let phi = (5f64.sqrt() - 1.0) / 2.0;
    let mut probe = |u: f64, tried: &mut Vec<Tried>| -> Option<(u128, f64)> {
        let epsilon = three_digits(u.exp());
        // Three digits make neighbouring probes meet: each ε is checked once.
        if let Some(t) = tried.iter().find(|t| t.epsilon == epsilon) {
            return key(t);
        }
        let r = check_at(epsilon);
        let t = Tried {
            epsilon,
            outcome: points(&r),
        };
        let k = key(&t);
        tried.push(t);
        if let (Some(k), Ok(d)) = (k, r) {
            if best_key.is_none_or(|b| k < b) {
                best_key = Some(k);
                best = d;
            }
        }
        k
    };
    let worst = (u128::MAX, f64::INFINITY);
    let (mut x1, mut x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
    let mut f1 = probe(x1, &mut tried).unwrap_or(worst);
    let mut f2 = probe(x2, &mut tried).unwrap_or(worst);
    for _ in 0..REFINE {
        if f1 <= f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - phi * (hi - lo);
            f1 = probe(x1, &mut tried).unwrap_or(worst);
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + phi * (hi - lo);
            f2 = probe(x2, &mut tried).unwrap_or(worst);
        }
    }
    let kept = best_key.map_or(grid[best_at], |k| k.1);
    Ok((
        best,
        EpsilonSearch {
            tried,
            kept,
            at_largest: kept == grid[0],
        },
    ))
}

/// x to three significant digits: the ε tried is a number the report prints exactly (and the
/// user can write back into the spec).
fn three_digits(x: f64) -> f64 {
    format!("{x:.2e}").parse().unwrap_or(x)
}
