//! Between samples on cells (`guarantee plant`, issue 31): a proven box around every
//! trajectory of mode p from a cell over the sampling period, so that an action whose
//! trajectories could leave the safe boxes or touch an avoid box as written at any time is
//! never allowed (its row is stored empty, `abstraction::cover`).
//!
//! The starts of (cell c, mode p) are B(c) = c ⊕ (z + φ) (the plant is within z of a
//! measurement classified into c; φ the classifier's fuzz, `CellGrid::classification_fuzz`). The
//! period [0, τ] is cut into [`PIECES`] pieces of length h. On a piece with starts X:
//!
//! - an a-priori box T: if X + [0, h]·(F(T) + W) lies in the interior of T, with F(T) an
//!   interval enclosure of the field on T and W the disturbance box, then every trajectory from X
//!   stays in T over the piece (while in T it is within X + [0, t]·(F(T) + W), strictly inside,
//!   so it is never on T's boundary: it cannot leave);
//! - then T' = (X + [0, h]·(F(T) + W)) ∩ T holds them too (their velocity is in F(T) + W while
//!   they are in T), and it is refined that way twice;
//! - the next piece's starts: (X + h·(F(T) + W)) ∩ T.
//!
//! Each piece's box must lie inside one safe box (the domain without `safe`) and be disjoint
//! from every avoid box (closed: touching counts as meeting), but for a tolerance of 2φ. Then at every t ∈ [0, τ] the plant
//! is inside a safe box and outside every avoid box as written. Interval arithmetic with
//! outward rounding throughout (`numerics::interval`); a box that does not close is a refusal of
//! the action (sound: fewer actions). A first, cheaper test uses one speed bound per mode over
//! the whole domain's one-period closure: B(c) ⊕ τ·(sup|f| + w̄) needs no evaluation per cell;
//! only cells where it fails get one piece for the whole period, then the pieces. The safe
//! boxes are grown and the avoid boxes shrunk by 2φ (about 2·10⁻⁹ of a cell): the tolerance the
//! boxes have at sampling instants too (docs/theory.md, "The abstraction on cells").

use crate::lattice::CellGrid;
use crate::model::{BoxSet, Dynamics, System};
use crate::numerics::interval::Interval;

/// Pieces of the sampling period.
pub const PIECES: usize = 4;

/// What the tube check of each action needs: per mode its field, its disturbance box and a
/// speed bound over the domain's closure, and the boxes as written.
#[derive(Clone, Debug)]
pub struct Between {
    grid: CellGrid,
    /// z + φ per axis, rounded up.
    pad: Vec<f64>,
    /// 2φ per axis: the boxes' tolerance, as at sampling instants.
    tolerance: Vec<f64>,
    tau: f64,
    modes: Vec<ModeField>,
    safe: Vec<BoxSet>,
    avoid: Vec<BoxSet>,
}

#[derive(Clone, Debug)]
struct ModeField {
    dynamics: Dynamics,
    w: Vec<Interval>,
    /// Per axis an upper bound of |f_i| + |w_i| on every one-period trajectory from the
    /// domain ⊕ pad, when that closure exists.
    speed: Option<Vec<f64>>,
}

/// An interval enclosure of mode p's field on the box `x` (without the disturbance).
fn field(d: &Dynamics, x: &[Interval]) -> Option<Vec<Interval>> {
    let n = x.len();
    let out: Vec<Interval> = match d {
        Dynamics::Affine { a, b } => (0..n)
            .map(|i| {
                (0..n).fold(Interval::point(b[i]), |acc, j| {
                    acc + Interval::point(a[(i, j)]) * x[j]
                })
            })
            .collect(),
        Dynamics::Nonlinear { rhs, .. } => rhs
            .iter()
            .map(|f| f.eval_box(x).ok())
            .collect::<Option<Vec<_>>>()?,
    };
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// `x + [0, h]·v` per axis.
fn sweep(x: &[Interval], h: f64, v: &[Interval]) -> Vec<Interval> {
    let span = Interval::new(0.0, h).expect("h ≥ 0");
    x.iter().zip(v).map(|(x, v)| *x + span * *v).collect()
}

/// Whether `inner` lies in the interior of `outer` (strictly: the a-priori test's condition).
fn inside(inner: &[Interval], outer: &[Interval]) -> bool {
    inner
        .iter()
        .zip(outer)
        .all(|(a, b)| b.lo() < a.lo() && a.hi() < b.hi())
}

/// The boxes of one piece of length `h` from the starts `x`: (a box holding every trajectory
/// over the piece, a box holding their ends), or `None` if no a-priori box closes.
fn piece(
    d: &Dynamics,
    w: &[Interval],
    x: &[Interval],
    h: f64,
) -> Option<(Vec<Interval>, Vec<Interval>)> {
    let plus_w =
        |f: Vec<Interval>| -> Vec<Interval> { f.into_iter().zip(w).map(|(f, w)| f + *w).collect() };
    // The first guess: the sweep with the field at the starts, grown by a sixteenth.
    let mut t: Vec<Interval> = sweep(x, h, &plus_w(field(d, x)?))
        .into_iter()
        .map(|v| v + Interval::symmetric(v.width() / 16.0 + 1e-12 * (1.0 + v.mag())))
        .collect();
    let mut closed = false;
    for _ in 0..24 {
        let next = sweep(x, h, &plus_w(field(d, &t)?));
        if inside(&next, &t) {
            t = next;
            closed = true;
            break;
        }
        t = t
            .iter()
            .zip(&next)
            .map(|(a, b)| {
                let u = a.hull(*b);
                u + Interval::symmetric(u.width() / 8.0 + 1e-12 * (1.0 + u.mag()))
            })
            .collect();
        if t.iter().any(|v| !v.is_finite()) {
            return None;
        }
    }
    if !closed {
        return None;
    }
    for _ in 0..2 {
        let v = plus_w(field(d, &t)?);
        let next = sweep(x, h, &v);
        t = t
            .iter()
            .zip(&next)
            .map(|(a, b)| a.intersect(*b).unwrap_or(*a))
            .collect();
    }
    let v = plus_w(field(d, &t)?);
    let ends: Vec<Interval> = x
        .iter()
        .zip(&v)
        .zip(&t)
        .map(|((x, v), t)| (*x + *v * h).intersect(*t).unwrap_or(*t))
        .collect();
    Some((t, ends))
}

impl Between {
    /// The data of the tube check for `system` on `grid` with the measurement error `z`.
    pub fn new(system: &System, grid: &CellGrid, z: &[f64], tau: f64) -> Between {
        let n = grid.dimension();
        let fuzz = grid.classification_fuzz();
        let pad: Vec<f64> = (0..n)
            .map(|i| (Interval::point(z[i]) + fuzz[i]).hi())
            .collect();
        // Every cell's starts lie in it (the last cell may reach 10⁻⁹ of a width past the
        // domain).
        let domain = grid.starts_hull(&system.domain, &pad);
        let modes = system
            .modes
            .iter()
            .map(|m| {
                let w: Vec<Interval> = match &m.disturbance {
                    Some(b) => (0..n)
                        .map(|i| Interval::new(b.lo[i], b.hi[i]).unwrap_or(Interval::ENTIRE))
                        .collect(),
                    None => vec![Interval::ZERO; n],
                };
                // One piece of the whole period from the whole domain: its velocities bound
                // every action's.
                let speed = piece(&m.dynamics, &w, &domain, tau).and_then(|(t, _)| {
                    let f = field(&m.dynamics, &t)?;
                    Some(
                        f.iter()
                            .zip(&w)
                            .map(|(f, w)| (*f + *w).mag())
                            .collect::<Vec<f64>>(),
                    )
                });
                ModeField {
                    dynamics: m.dynamics.clone(),
                    w,
                    speed,
                }
            })
            .collect();
        let domain_box = BoxSet {
            lo: system.domain.lo.clone(),
            hi: system.domain.hi.clone(),
            span: system.domain.span,
        };
        Between {
            grid: grid.clone(),
            pad,
            tolerance: fuzz.iter().map(|f| 2.0 * f).collect(),
            tau,
            modes,
            safe: system.safe.clone().unwrap_or_else(|| vec![domain_box]),
            avoid: system.avoid.clone(),
        }
    }

    /// Whether the box `b` is inside one safe box and disjoint from every avoid box, but for
    /// the tolerance 2φ (safe boxes grown, avoid boxes shrunk by it: the tolerance of the
    /// guarantee at sampling instants, where a state within φ of a cell is classified into it).
    fn allowed_box(&self, b: &[Interval]) -> bool {
        let e = &self.tolerance;
        let within = |s: &BoxSet| {
            b.iter()
                .enumerate()
                .all(|(i, v)| s.lo[i] - e[i] <= v.lo() && v.hi() <= s.hi[i] + e[i])
        };
        let meets = |a: &BoxSet| {
            b.iter()
                .enumerate()
                .all(|(i, v)| v.hi() >= a.lo[i] + e[i] && v.lo() <= a.hi[i] - e[i])
        };
        self.safe.iter().any(within) && !self.avoid.iter().any(meets)
    }

    /// Whether every trajectory of mode `p` from the cell `k` (grown by z and φ) stays inside
    /// a safe box and outside every avoid box over the whole period.
    pub fn holds(&self, p: usize, k: &[i64]) -> bool {
        let g = &self.grid;
        let n = g.dimension();
        let starts: Vec<Interval> = (0..n)
            .map(|i| {
                let lo = Interval::point(g.origin[i])
                    + Interval::point(k[i] as f64) * Interval::point(g.widths[i]);
                let hi = lo + Interval::point(g.widths[i]);
                Interval::new(lo.lo(), hi.hi()).expect("ordered") + Interval::symmetric(self.pad[i])
            })
            .collect();
        let mode = &self.modes[p];
        if let Some(speed) = &mode.speed {
            let crude: Vec<Interval> = starts
                .iter()
                .zip(speed)
                .map(|(x, s)| *x + Interval::symmetric((Interval::point(*s) * self.tau).hi()))
                .collect();
            if self.allowed_box(&crude) {
                return true;
            }
        }
        // One piece for the whole period first (cheaper, and enough away from the boxes' faces).
        if let Some((t, _)) = piece(&mode.dynamics, &mode.w, &starts, self.tau) {
            if self.allowed_box(&t) {
                return true;
            }
        }
        let h = (Interval::point(self.tau) / PIECES as f64).hi();
        let mut x = starts;
        for _ in 0..PIECES {
            let Some((t, ends)) = piece(&mode.dynamics, &mode.w, &x, h) else {
                return false;
            };
            if !self.allowed_box(&t) {
                return false;
            }
            x = ends;
        }
        true
    }
}
