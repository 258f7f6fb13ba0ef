//! What `swc check` proves, re-checked in exact rational arithmetic on the f64 inputs
//! (BigRational): the interval module's enclosures (field operations, √, exp, expm1, ln), and
//! for random certificates — generic, stiff, lightly damped, ill-conditioned — that every
//! reported number holds exactly: −(AᵀM + MA) − 2κ_p·M ≻ 0, λmin(M) ≥ α², λmax(M) ≤ ᾱ²,
//! μ²M_p' − M_p ≻ 0, and f ≤ the exact factor of eq. (4.1)/(4.3) (exp bounded by rational Taylor
//! series). Positive definiteness is decided exactly by the pivots of LDLᵀ (Sylvester).

use nalgebra::{DMatrix, DVector};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;
use swc::certify::{Certified, quadratic};
use swc::diag::Error;
use swc::numerics::interval::Interval;

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

fn int(k: i64) -> Q {
    Q::from_integer(BigInt::from(k))
}

/// 2^-bits·⌊x·2^bits⌋ (or ⌈⌉): keeps the rational bounds of long products small.
fn round_dyadic(x: &Q, up: bool, bits: usize) -> Q {
    let scale = Q::from_integer(BigInt::one() << bits);
    let y = x * &scale;
    let k = if up { y.ceil() } else { y.floor() };
    k / scale
}

/// Rational bounds lo ≤ eˣ ≤ hi: Taylor series of e^{x/2^s} (|x/2^s| ≤ 1/2) with the remainder
/// bounded by twice the first omitted term, then squared s times.
fn exp_bounds(x: &Q) -> (Q, Q) {
    let half = Q::new(BigInt::from(1), BigInt::from(2));
    let mut y = x.clone();
    let mut s = 0;
    while y.abs() > half {
        y /= int(2);
        s += 1;
    }
    let mut sum = Q::zero();
    let mut term = Q::one();
    for k in 1..=24 {
        sum += &term;
        term = term * &y / int(k);
    }
    let rem = term.abs() * int(2);
    let (mut lo, mut hi) = (sum.clone() - &rem, sum + rem);
    for _ in 0..s {
        lo = round_dyadic(&(&lo * &lo), false, 400);
        hi = round_dyadic(&(&hi * &hi), true, 400);
    }
    (lo, hi)
}

/// Rational bounds of eˣ − 1, accurate for small x (series without its constant term).
fn exp_m1_bounds(x: &Q) -> (Q, Q) {
    if x.abs() > Q::new(BigInt::from(1), BigInt::from(2)) {
        let (lo, hi) = exp_bounds(x);
        return (lo - Q::one(), hi - Q::one());
    }
    let mut sum = Q::zero();
    let mut term = x.clone();
    for k in 2..=26 {
        sum += &term;
        term = term * x / int(k);
    }
    let rem = term.abs() * int(2);
    (sum.clone() - &rem, sum + rem)
}

/// Whether the symmetric rational matrix is positive definite: every LDLᵀ pivot > 0.
fn positive_definite(s: &[Vec<Q>]) -> bool {
    let n = s.len();
    let mut l = vec![vec![Q::zero(); n]; n];
    let mut d = vec![Q::zero(); n];
    for k in 0..n {
        let mut dk = s[k][k].clone();
        for j in 0..k {
            dk -= &l[k][j] * &l[k][j] * &d[j];
        }
        if !dk.is_positive() {
            return false;
        }
        for i in k + 1..n {
            let mut x = s[i][k].clone();
            for j in 0..k {
                x -= &l[i][j] * &l[k][j] * &d[j];
            }
            l[i][k] = x / &dk;
        }
        d[k] = dk;
    }
    true
}

fn rational(m: &DMatrix<f64>) -> Vec<Vec<Q>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| q(m[(i, j)])).collect())
        .collect()
}

/// −(AᵀM + MA) − 2κM, exactly.
fn decay_matrix(a: &DMatrix<f64>, m: &DMatrix<f64>, kappa: f64) -> Vec<Vec<Q>> {
    let (a, m, k) = (rational(a), rational(m), q(kappa));
    let n = a.len();
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let mut g = Q::zero();
                    for l in 0..n {
                        g += &a[l][i] * &m[l][j] + &m[i][l] * &a[l][j];
                    }
                    -g - int(2) * &k * &m[i][j]
                })
                .collect()
        })
        .collect()
}

/// `sign`·(M − t·I).
fn shifted(m: &DMatrix<f64>, t: &Q, sign: i64) -> Vec<Vec<Q>> {
    let mut s = rational(m);
    for (i, row) in s.iter_mut().enumerate() {
        row[i] -= t;
        for x in row.iter_mut() {
            *x *= int(sign);
        }
    }
    s
}

// ---- the interval module against exact values ---------------------------------------------------

/// Floats of every magnitude and sign, with exact small integers, halves and zero among them.
fn float() -> impl Strategy<Value = f64> {
    prop_oneof![
        (-1e6f64..1e6),
        (-2.0f64..2.0),
        (-60i32..60).prop_map(|k| k as f64 / 4.0),
        ((1u64 << 52)..(1u64 << 53), -1074i32..971, any::<bool>()).prop_map(|(m, e, neg)| {
            let x = m as f64 * 2f64.powi(e - 52);
            if neg { -x } else { x }
        }),
        Just(0.0),
    ]
}

fn encloses(i: Interval, exact: &Q) -> bool {
    let lo_ok = !i.lo().is_finite() || q(i.lo()) <= *exact;
    let hi_ok = !i.hi().is_finite() || q(i.hi()) >= *exact;
    lo_ok && hi_ok
}

/// At most one ulp wide when finite (the exact value is known to be on one side).
fn tight(i: Interval) -> bool {
    !i.is_finite() || i.hi() <= swc::numerics::interval::next_up(i.lo())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn field_operations_enclose_the_exact_result(x in float(), y in float()) {
        let (a, b) = (Interval::point(x), Interval::point(y));
        let (qx, qy) = (q(x), q(y));
        let sum = a + b;
        prop_assert!(encloses(sum, &(&qx + &qy)) && tight(sum), "{x:e} + {y:e} = {sum:?}");
        let diff = a - b;
        prop_assert!(encloses(diff, &(&qx - &qy)) && tight(diff), "{x:e} - {y:e} = {diff:?}");
        let prod = a * b;
        prop_assert!(encloses(prod, &(&qx * &qy)), "{x:e} * {y:e} = {prod:?}");
        prop_assert!(tight(prod) || (x * y).abs() < 1e-270, "{x:e} * {y:e} = {prod:?}");
        if y != 0.0 {
            let quot = a / b;
            prop_assert!(encloses(quot, &(&qx / &qy)), "{x:e} / {y:e} = {quot:?}");
            prop_assert!(tight(quot) || (x / y).abs() < 1e-270 || x.abs() < 1e-270 || y.abs() < 2.3e-308,
                "{x:e} / {y:e} = {quot:?}");
        }
        // Intervals with both ends: the product and quotient sets.
        let c = Interval::new(x.min(y), x.max(y)).unwrap();
        let sq = c.square();
        for v in [&qx, &qy] {
            prop_assert!(encloses(sq, &(v * v)));
            prop_assert!(encloses(c * c, &(v * v)));
        }
    }

    #[test]
    fn sqrt_encloses_the_exact_root(x in float()) {
        let x = x.abs();
        let r = Interval::point(x).sqrt().unwrap();
        prop_assert!(q(r.lo()) * q(r.lo()) <= q(x) && q(x) <= q(r.hi()) * q(r.hi()), "√{x:e} = {r:?}");
        prop_assert!(tight(r) || x < 1e-270);
    }
}

proptest! {
    // Rational Taylor bounds of long floats are slow: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn exp_and_ln_enclose_the_exact_values(x in -40.0f64..40.0) {
        let qx = q(x);
        let (lo, hi) = exp_bounds(&qx);
        let e = Interval::point(x).exp();
        prop_assert!(q(e.lo()) <= lo && hi <= q(e.hi()), "exp {x:e} = {e:?}");
        let (lo, hi) = exp_m1_bounds(&qx);
        let e = Interval::point(x).exp_m1();
        prop_assert!(q(e.lo()) <= lo && hi <= q(e.hi()), "expm1 {x:e} = {e:?}");
        // ln y ∈ [l, h] ⟺ e^l ≤ y ≤ e^h.
        let y = x.abs() + 1e-3;
        let l = Interval::point(y).ln().unwrap();
        prop_assert!(exp_bounds(&q(l.lo())).1 <= q(y) && q(y) <= exp_bounds(&q(l.hi())).0, "ln {y:e} = {l:?}");
    }
}

#[test]
fn small_arguments_of_exp_m1_and_exact_dot_products() {
    for x in [1e-300, -1e-20, 1e-10, -0.007, 0.25] {
        let (lo, hi) = exp_m1_bounds(&q(x));
        let e = Interval::point(x).exp_m1();
        assert!(q(e.lo()) <= lo && hi <= q(e.hi()), "expm1 {x:e} = {e:?}");
    }
    let mut seed = Seed(7);
    for _ in 0..200 {
        let pairs: Vec<(f64, f64)> = (0..7)
            .map(|_| (seed.uniform() * 1e8, seed.uniform() * 1e-3))
            .collect();
        let exact = pairs
            .iter()
            .fold(Q::zero(), |acc, (x, y)| acc + q(*x) * q(*y));
        let d = Interval::dot(pairs.iter().copied());
        assert!(encloses(d, &exact) && tight(d), "{d:?}");
    }
}

// ---- certificates ---------------------------------------------------------------------------------

/// A xorshift generator (deterministic, no dependency).
struct Seed(u64);

impl Seed {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [−1, 1).
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// 10^u, u uniform in [lo, hi].
    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        10f64.powf(lo + (hi - lo) * (self.uniform() + 1.0) / 2.0)
    }

    fn orthogonal(&mut self, n: usize) -> DMatrix<f64> {
        let r = DMatrix::from_fn(n, n, |_, _| self.uniform());
        r.qr().q()
    }

    /// R·diag(eigenvalues)·Rᵀ, symmetrized exactly ((a + b)/2 = (b + a)/2).
    fn spd(&mut self, n: usize, lo: f64, hi: f64) -> DMatrix<f64> {
        let r = self.orthogonal(n);
        let d = DMatrix::from_diagonal(&DVector::from_fn(n, |_, _| self.log_uniform(lo, hi)));
        let m = &r * d * r.transpose();
        (&m + m.transpose()) / 2.0
    }
}

/// The kinds of modes tested: A = M⁻¹(−Q/2 + W) has AᵀM + MA ≈ −Q, so κ_p ≈ λmin(Q, M)/2.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Generic,
    /// Q tiny against a large rotation W: κ near the rounding of forming AᵀM + MA.
    LightlyDamped,
    /// Q with eigenvalues over seven decades.
    Stiff,
    /// M with condition number up to 1e8.
    IllConditioned,
}

fn random_case(seed: &mut Seed, n: usize, kind: Kind) -> (DMatrix<f64>, DMatrix<f64>) {
    let (m_lo, m_hi) = match kind {
        Kind::IllConditioned => (-4.0, 4.0),
        _ => (-1.0, 1.0),
    };
    let m = seed.spd(n, m_lo, m_hi);
    let (q_lo, q_hi, w) = match kind {
        Kind::Generic | Kind::IllConditioned => (-1.0, 0.3, 1.0),
        Kind::LightlyDamped => (-9.0, -6.0, 1e3),
        Kind::Stiff => (-3.0, 4.0, 10.0),
    };
    let qm = seed.spd(n, q_lo, q_hi);
    let mut wm = DMatrix::from_fn(n, n, |_, _| seed.uniform() * w);
    wm = &wm - wm.transpose();
    let a = m.clone().try_inverse().unwrap() * (-qm / 2.0 + wm);
    (a, m)
}

#[test]
fn reported_rates_and_bounds_hold_exactly() {
    let mut seed = Seed(0x9e37_79b9_7f4a_7c15);
    let mut proven = 0;
    let mut total = 0;
    for n in [2, 3, 4] {
        for kind in [
            Kind::Generic,
            Kind::LightlyDamped,
            Kind::Stiff,
            Kind::IllConditioned,
        ] {
            for _ in 0..6 {
                let (a, m) = random_case(&mut seed, n, kind);
                total += 1;
                let s = quadratic::spectrum(&m).expect("M is positive definite");
                // α, ᾱ as `certify` derives them, then the exact statements.
                let alpha = Interval::point(s.min).sqrt().unwrap().lo();
                let alpha_bar = Interval::point(s.max).sqrt().unwrap().hi();
                assert!(positive_definite(&shifted(&m, &(q(alpha) * q(alpha)), 1)));
                assert!(positive_definite(&shifted(
                    &m,
                    &(q(alpha_bar) * q(alpha_bar)),
                    -1
                )));
                if let Ok(kappa) = quadratic::decay_rate(&a, &m) {
                    proven += 1;
                    assert!(kappa > 0.0);
                    assert!(
                        positive_definite(&decay_matrix(&a, &m, kappa)),
                        "{kind:?} n={n}: κ = {kappa:e} is not exact"
                    );
                }
            }
        }
    }
    // Every generic, stiff and ill-conditioned mode decays, and most are proven; the lightly
    // damped ones (κ ~ 1e-8) too, as AᵀM + MA is enclosed to an ulp.
    assert!(proven * 10 >= total * 9, "{proven} of {total} proven");
}

#[test]
fn reported_reset_factors_hold_exactly() {
    let mut seed = Seed(42);
    for n in [2, 3, 4] {
        for _ in 0..8 {
            let (mp, mq) = (seed.spd(n, -2.0, 2.0), seed.spd(n, -2.0, 2.0));
            let mu = quadratic::reset_factor(&mp, &mq).unwrap();
            let mut s = rational(&mq);
            let mp = rational(&mp);
            for i in 0..n {
                for j in 0..n {
                    s[i][j] = q(mu) * q(mu) * &s[i][j] - &mp[i][j];
                }
            }
            assert!(positive_definite(&s), "μ = {mu} is not exact");
        }
    }
}

/// A lower bound of the exact factor f(κ, τs, τd, μ, α, ᾱ, γ) of eq. (4.1)/(4.3): the exponentials
/// by rational bounds, each taken on the side that makes f smaller (f decreases in e^{−κτ}).
fn exact_factor_lower(
    kappa: f64,
    tau_s: f64,
    tau_d: Option<Q>,
    mu: f64,
    alpha: f64,
    alpha_bar: f64,
    gamma: f64,
) -> Q {
    let contraction = -exp_m1_bounds(&(-q(kappa) * q(tau_s))).1;
    let dwell = match tau_d {
        None => Q::one(),
        Some(td) => {
            let x = -q(kappa) * td;
            let decay = exp_bounds(&x).1;
            let one_minus = -exp_m1_bounds(&x).0;
            (Q::one() / q(mu) - decay) / one_minus
        }
    };
    let first = dwell * contraction * q(alpha) / q(gamma);
    let second = q(alpha) / q(alpha_bar);
    first.min(second)
}

fn assert_certified_exactly(c: &Certified) {
    for (p, mode) in c.modes.iter().enumerate() {
        let m = &c.matrices[if c.matrices.len() == 1 { 0 } else { p }].m;
        assert!(
            positive_definite(&decay_matrix(mode.affine().unwrap().0, m, mode.kappa)),
            "κ_{p}"
        );
    }
    for mc in &c.matrices {
        let (a, b) = (q(c.alpha_lower), q(c.alpha_upper));
        assert!(positive_definite(&shifted(&mc.m, &(&a * &a), 1)), "α");
        assert!(positive_definite(&shifted(&mc.m, &(&b * &b), -1)), "ᾱ");
    }
    for mp in &c.matrices {
        for mq in &c.matrices {
            if mp.m != mq.m {
                let mut s = rational(&mq.m);
                let mpr = rational(&mp.m);
                for (i, row) in s.iter_mut().enumerate() {
                    for (j, x) in row.iter_mut().enumerate() {
                        *x = q(c.mu) * q(c.mu) * &*x - &mpr[i][j];
                    }
                }
                assert!(positive_definite(&s), "μ");
            }
        }
    }
    let tau_d = c.dwell_steps.map(|n| int(n as i64) * q(c.tau_s));
    if let (Some(td), Some(bound)) = (&tau_d, c.dwell_bound) {
        // τd > ln μ / κ, exactly: κ·N·τs > ln μ ⟺ e^{κNτs} > μ.
        assert!(q(c.tau_d.unwrap()) <= *td);
        assert!(*td > q(bound));
        assert!(exp_bounds(&(q(c.kappa) * td)).0 > q(c.mu));
    }
    let exact = exact_factor_lower(
        c.kappa,
        c.tau_s,
        tau_d,
        c.mu,
        c.alpha_lower,
        c.alpha_upper,
        c.gamma,
    );
    assert!(
        q(c.factor) <= exact,
        "f = {} is above the exact factor",
        c.factor
    );
    // η + e ≤ f·ε exactly.
    assert!(q(c.eta) + q(c.flow_error) <= q(c.factor) * q(c.epsilon));
}

fn spec(name: &str) -> String {
    std::fs::read_to_string(format!("{}/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn the_examples_hold_exactly() {
    for name in [
        "specs/boost.sw",
        "specs/boost_coarse.sw",
        "specs/dwell.sw",
        "tests/cases/ok/common_with_dwell.sw",
        "tests/cases/ok/three_dimensional.sw",
        "tests/cases/ok/epsilon_only.sw",
    ] {
        let c = swc::driver::check(&spec(name)).unwrap();
        assert_certified_exactly(&c);
    }
    // The dwell the product enforces is N·τs = 4·0.5 = 2, exactly.
    let c = swc::driver::check(&spec("specs/dwell.sw")).unwrap();
    assert_eq!(c.tau_d, Some(2.0));
}

/// Random specs through the whole check: whatever swc reports holds exactly.
#[test]
fn random_specs_hold_exactly() {
    let mut seed = Seed(2024);
    let mut accepted = 0;
    for case in 0..16 {
        let n = 2 + case % 2;
        let kind = [Kind::Generic, Kind::Stiff, Kind::IllConditioned][case % 3];
        let (a1, m) = random_case(&mut seed, n, kind);
        let a2 = m.clone().try_inverse().unwrap() * (-seed.spd(n, -1.0, 0.0) / 2.0);
        let fmt_m = |x: &DMatrix<f64>| {
            let rows: Vec<String> = (0..n)
                .map(|i| {
                    let r: Vec<String> = (0..n).map(|j| format!("{:?}", x[(i, j)])).collect();
                    format!("[{}]", r.join(", "))
                })
                .collect();
            format!("[{}]", rows.join(", "))
        };
        let states: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
        let b: Vec<String> = (0..n).map(|_| format!("{:?}", seed.uniform())).collect();
        let zero: Vec<&str> = (0..n).map(|_| "0").collect();
        let domain: Vec<&str> = (0..n).map(|_| "[-2, 2]").collect();
        let text = format!(
            "system r\nstate {}\nmode 1 {{ A = {}; b = [{}] }}\nmode 2 {{ A = {}; b = [{}] }}\n\
             lyapunov common quadratic {{ M = {} }}\nsampling 0.5\nprecision epsilon = 1\n\
             domain {}\n",
            states.join(", "),
            fmt_m(&a1),
            b.join(", "),
            fmt_m(&a2),
            zero.join(", "),
            fmt_m(&m),
            domain.join(" x ")
        );
        match swc::driver::check(&text) {
            Ok(c) => {
                accepted += 1;
                assert_certified_exactly(&c);
            }
            Err(e) => assert!(
                e.iter().all(|e| matches!(
                    e,
                    Error::NotDecreasing { .. }
                        | Error::NotPositive { .. }
                        | Error::LatticeTooLarge { .. }
                        | Error::TooManyStates { .. }
                        | Error::EtaNotPositive { .. }
                )),
                "{text}\n{e:?}"
            ),
        }
    }
    assert!(accepted >= 10, "{accepted} of 16 accepted");
}

// ---- the cases ------------------------------------------------------------------------

#[test]
fn a_rate_at_the_level_of_rounding_is_rejected_and_a_margin_accepted() {
    let bad = spec("tests/cases/certificate/kappa_rounding.sw");
    let errors = swc::driver::check(&bad).unwrap_err();
    assert!(
        matches!(errors[..], [Error::NotDecreasing { kappa, .. }] if kappa < 0.0),
        "{errors:?}"
    );
    // The same mode shifted by −I: κ ≈ 1, proven.
    let good = bad
        .replace("61541.14732504293,", "61540.14732504293,")
        .replace("-61541.14732504295]", "-61542.14732504295]");
    let c = swc::driver::check(&good).unwrap();
    assert!((c.kappa - 1.0).abs() < 1e-9, "{}", c.kappa);
    assert_certified_exactly(&c);
}

#[test]
fn the_dwell_is_checked_with_the_enforced_multiple() {
    let errors = swc::driver::check(&spec("tests/cases/time/dwell_enforced.sw")).unwrap_err();
    assert!(
        matches!(errors[..], [Error::DwellTooShort { tau_d, bound, .. }] if tau_d == 2.0 && bound > 2.0),
        "{errors:?}"
    );
    // Written exactly as 2 it is rejected too; 2.5 (N = 5) is accepted.
    let text = spec("tests/cases/time/dwell_enforced.sw");
    assert!(swc::driver::check(&text.replace("dwell 2.0000000018", "dwell 2")).is_err());
    let c = swc::driver::check(&text.replace("dwell 2.0000000018", "dwell 2.5")).unwrap();
    assert_eq!((c.tau_d, c.dwell_steps), (Some(2.5), Some(5)));
    assert_certified_exactly(&c);
}
