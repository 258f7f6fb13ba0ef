//! η and ε (Sec. 4, eqs. 4.1 and 4.3): the theorem's factor f in interval arithmetic, the
//! rounding the lattice adds to the flow error, and the relation max(η + e, ρ) ≤ f·ε.

use super::*;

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
    let (contraction, initial) =
        theorem_factors(kappa, tau_s, tau_d, mu, alpha_lower, alpha_upper, gamma);
    contraction.min(initial)
}

/// The two terms of eq. (4.1) / (4.3) apart, enclosed: f₁ = (1/μ − e^{−κτd})/(1 − e^{−κτd}) ·
/// (1 − e^{−κτs})·α/γ, from the relation's step (eq. 4.4), and f₂ = α/ᾱ, from the initial
/// relation. A disturbance adds to the first condition and a measurement error to the second
/// (docs/theory.md, "Disturbances and measurement errors"), so they are kept apart there.
pub fn theorem_factors(
    kappa: f64,
    tau_s: f64,
    tau_d: Option<Interval>,
    mu: f64,
    alpha_lower: f64,
    alpha_upper: f64,
    gamma: f64,
) -> (Interval, Interval) {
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
    (dwell * contraction * alpha / gamma, alpha / alpha_upper)
}

/// The conditions η and ε must meet, as two inequalities over the same left-hand side
/// L = max(η + e, ρ) (ρ the covering radius): L + `shifts.0` ≤ f₁·ε and L + `shifts.1` ≤ f₂·ε,
/// with f₁, f₂ the lower ends of [`theorem_factors`], `shifts.0` = d/γ (a disturbance's effect
/// over a period) and `shifts.1` = ‖z‖ (a measurement error), both rounded up. Without either
/// (shifts 0) this is exactly max(η + e, ρ) ≤ min(f₁, f₂)·ε, the paper's condition with e.
#[derive(Clone, Copy, Debug)]
pub struct Conditions {
    pub factors: (f64, f64),
    pub shifts: (f64, f64),
}

impl Conditions {
    /// min(f₁, f₂): the factor of the paper's condition η + e ≤ f·ε.
    pub fn factor(&self) -> f64 {
        self.factors.0.min(self.factors.1)
    }
    fn admissible(&self, eta: f64, eps: f64, e: f64, n: usize) -> bool {
        let lhs = Interval::point((Interval::point(eta) + e).hi().max(covering_radius(eta, n)));
        (lhs + self.shifts.0).hi() <= (Interval::point(self.factors.0) * eps).lo()
            && (lhs + self.shifts.1).hi() <= (Interval::point(self.factors.1) * eps).lo()
    }
    /// The largest η for ε, before the covering radius: min_i(f_i·ε − shift_i) − e, rounded down.
    pub fn eta_for(&self, eps: f64, e: f64) -> f64 {
        let one = (Interval::point(self.factors.0) * eps - self.shifts.0 - e).lo();
        let two = (Interval::point(self.factors.1) * eps - self.shifts.1 - e).lo();
        one.min(two)
    }
    /// The smallest ε for η: max_i (η + e + shift_i)/f_i, rounded up.
    pub fn epsilon_for(&self, eta: f64, e: f64) -> f64 {
        let base = Interval::point(eta) + e;
        let one = ((base + self.shifts.0) / self.factors.0).hi();
        let two = ((base + self.shifts.1) / self.factors.1).hi();
        one.max(two)
    }
}

/// Per axis, a bound on |q_j| for every lattice point q of the domain, for any η ≤ `eta_max`:
/// an edge x snaps to an index k with |k| ≤ |x/h|(1 + u)(1 + 10⁻⁹) + 10⁻⁹ (`lattice::SNAP`),
/// and h ≤ 2η, so |k·h| ≤ |x|·(1 + 10⁻⁸) + 10⁻⁸·η.
pub(super) fn lattice_reach(b: &crate::model::BoxSet, eta_max: f64) -> Vec<f64> {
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
pub(super) fn lattice_rounding(n: usize, eta_max: f64, reach: &[f64]) -> Interval {
    let u = Interval::point(UNIT_ROUNDOFF);
    let one_minus = Interval::point(1.0 - UNIT_ROUNDOFF); // exact
    let shrink = one_minus.powi(n as u32 + 2);
    // 2⁻¹⁰⁷⁵ (rounded outward), from 2⁻¹⁰⁷⁴'s bits: `2f64.powi(-1074)` is 0 unoptimised
    // (`numerics::flow`).
    let tiny = Interval::point(f64::from_bits(1)) / 2.0;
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
pub(super) fn precision(
    system: &System,
    theorem: Theorem,
    conditions: &Conditions,
    e: f64,
) -> Result<(f64, f64), Vec<Error>> {
    let p = &system.precision;
    let n = system.dimension();
    let factor = conditions.factor();
    let admissible = |eta: f64, eps: f64| conditions.admissible(eta, eps, e, n);
    // The largest admissible η for ε: f·ε − e rounded down (with a disturbance or a
    // measurement error, each condition's), then a few ulps lower if the covering radius needs
    // it.
    let max_eta = |eps: f64| {
        let mut eta = conditions.eta_for(eps, e);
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
        let mut eps = conditions.epsilon_for(eta, e);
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
pub(super) fn covering_radius(eta: f64, n: usize) -> f64 {
    let h = 2.0 * eta / (n as f64).sqrt();
    let root = Interval::point(n as f64).sqrt().unwrap_or(Interval::ENTIRE);
    (Interval::point(h) * root / 2.0).hi()
}
