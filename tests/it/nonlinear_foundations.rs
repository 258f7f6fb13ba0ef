//! The foundations of nonlinear modes (issue 10, items 1–3), tested against independent
//! values: the interval functions and expression enclosures against a 256-bit fixed-point
//! evaluation (BigInt), the symbolic Jacobians of every affine `der` form in the examples
//! against the affine recognition's A, and the region certificate against the affine proof
//! and on a damped pendulum.

use nalgebra::DMatrix;
use num_bigint::BigInt;
use num_traits::{One, Signed, ToPrimitive, Zero};
use region::{RegionFailure, RegionOptions};
use std::collections::HashMap;
use swc::certify::quadratic::decay_rate;
use swc::certify::region;
use swc::model::diff::Jacobian;
use swc::model::expr::{DomainKind, Expr, Func, Scope};
use swc::model::{self, Dynamics};
use swc::numerics::interval::{Interval, PI};
use swc::syntax::{self, ast};

// ---- 256-bit fixed point ------------------------------------------------------------------------

const BITS: u32 = 256;
/// The evaluations below are accurate to far better than 2^-180 (in units of 1).
const TOL_BITS: u32 = 180;

fn one() -> BigInt {
    BigInt::one() << BITS
}

/// x exactly (for |x| ≥ 2⁻²⁰⁰ or 0), scaled by 2^BITS.
fn fixed(x: f64) -> BigInt {
    if x == 0.0 {
        return BigInt::zero();
    }
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), exp - 1075)
    };
    let m = BigInt::from(m);
    let shift = e + BITS as i64;
    let v = if shift >= 0 {
        m << shift as u32
    } else {
        m >> (-shift) as u32
    };
    if x < 0.0 { -v } else { v }
}

fn mul(a: &BigInt, b: &BigInt) -> BigInt {
    (a * b) >> BITS
}

fn div(a: &BigInt, b: &BigInt) -> BigInt {
    (a << BITS) / b
}

fn to_f64(a: &BigInt) -> f64 {
    a.to_f64().unwrap() / 2f64.powi(BITS as i32)
}

/// atan(1/k) for an integer k ≥ 2.
fn atan_inv(k: i64) -> BigInt {
    let k2 = BigInt::from(k * k);
    let mut power = one() / BigInt::from(k);
    let mut sum = BigInt::zero();
    let mut n = 0i64;
    while !power.is_zero() {
        let term = &power / BigInt::from(2 * n + 1);
        if n % 2 == 0 {
            sum += term;
        } else {
            sum -= term;
        }
        power /= &k2;
        n += 1;
    }
    sum
}

fn pi() -> BigInt {
    atan_inv(5) * 16 - atan_inv(239) * 4
}

/// Σ (−1)ⁿ r^(2n+s)/(2n+s)! for |r| ≤ 1: sin (s = 1) or cos (s = 0).
fn sin_cos_series(r: &BigInt, s: i64) -> BigInt {
    let r2 = mul(r, r);
    let mut term = if s == 1 { r.clone() } else { one() };
    let mut sum = BigInt::zero();
    let mut n = 0i64;
    while !term.is_zero() {
        if n % 2 == 0 {
            sum += &term;
        } else {
            sum -= &term;
        }
        term = mul(&term, &r2) / BigInt::from((2 * n + s + 1) * (2 * n + s + 2));
        n += 1;
    }
    sum
}

fn hp_sin(x: &BigInt) -> BigInt {
    let half_pi = pi() / 2;
    // x = k·π/2 + r, |r| ≤ π/4 (rounded k).
    let k = (x * 2 + &half_pi) / (&half_pi * 2);
    let k = if x.is_negative() && ((x * 2 + &half_pi) % (&half_pi * 2)) != BigInt::zero() {
        k - 1
    } else {
        k
    };
    let r = x - &k * &half_pi;
    let four = BigInt::from(4);
    let q: BigInt = ((&k % &four) + &four) % &four;
    match q.to_i64().unwrap() {
        0 => sin_cos_series(&r, 1),
        1 => sin_cos_series(&r, 0),
        2 => -sin_cos_series(&r, 1),
        _ => -sin_cos_series(&r, 0),
    }
}

fn hp_cos(x: &BigInt) -> BigInt {
    hp_sin(&(x + pi() / 2))
}

/// eˣ: Taylor at x/2¹⁶, squared 16 times.
fn hp_exp(x: &BigInt) -> BigInt {
    let r = x >> 16;
    let mut term = one();
    let mut sum = BigInt::zero();
    let mut n = 1i64;
    while !term.is_zero() {
        sum += &term;
        term = mul(&term, &r) / BigInt::from(n);
        n += 1;
    }
    for _ in 0..16 {
        sum = mul(&sum, &sum);
    }
    sum
}

/// 2 atanh(t) = ln((1 + t)/(1 − t)) for |t| < 1/2.
fn atanh2(t: &BigInt) -> BigInt {
    let t2 = mul(t, t);
    let mut power = t.clone();
    let mut sum = BigInt::zero();
    let mut n = 0i64;
    while !power.is_zero() {
        sum += &power / BigInt::from(2 * n + 1);
        power = mul(&power, &t2);
        n += 1;
    }
    sum * 2
}

fn hp_ln(x: &BigInt) -> BigInt {
    assert!(x.is_positive());
    // x = m·2ᵉ with m ∈ [1, 2).
    let mut e = 0i64;
    let mut m = x.clone();
    while m >= one() * 2 {
        m >>= 1;
        e += 1;
    }
    while m < one() {
        m <<= 1;
        e -= 1;
    }
    let ln2 = atanh2(&div(&one(), &(one() * 3)));
    atanh2(&div(&(&m - one()), &(&m + one()))) + ln2 * e
}

fn hp_sqrt(x: &BigInt) -> BigInt {
    (x << BITS).sqrt()
}

/// The value of `e` at the f64 point `x`, to about 2^-180 (None outside its domain).
fn hp_eval(e: &Expr, x: &[f64]) -> Option<BigInt> {
    Some(match e {
        Expr::Const(c) => fixed(*c),
        Expr::State(i) => fixed(x[*i]),
        Expr::Neg(a) => -hp_eval(a, x)?,
        Expr::Binary(op, a, b) => {
            let (u, v) = (hp_eval(a, x)?, hp_eval(b, x)?);
            match op {
                ast::BinOp::Add => u + v,
                ast::BinOp::Sub => u - v,
                ast::BinOp::Mul => mul(&u, &v),
                ast::BinOp::Div => {
                    if v.is_zero() {
                        return None;
                    }
                    div(&u, &v)
                }
                ast::BinOp::Pow => {
                    if (v.clone() >> BITS) << BITS == v && v.abs() < one() * 64 {
                        // An integer exponent: repeated products.
                        let k = (v.clone() >> BITS).to_i64()?;
                        let mut p = one();
                        for _ in 0..k.abs() {
                            p = mul(&p, &u);
                        }
                        if k < 0 {
                            if p.is_zero() {
                                return None;
                            }
                            div(&one(), &p)
                        } else {
                            p
                        }
                    } else {
                        if !u.is_positive() {
                            return None;
                        }
                        hp_exp(&mul(&v, &hp_ln(&u)))
                    }
                }
            }
        }
        Expr::Call(f, args) => {
            let v: Vec<BigInt> = args.iter().map(|a| hp_eval(a, x)).collect::<Option<_>>()?;
            let a = &v[0];
            match f {
                Func::Sqrt => {
                    if a.is_negative() {
                        return None;
                    }
                    hp_sqrt(a)
                }
                Func::Exp => hp_exp(a),
                Func::Log => {
                    if !a.is_positive() {
                        return None;
                    }
                    hp_ln(a)
                }
                Func::Sin => hp_sin(a),
                Func::Cos => hp_cos(a),
                Func::Tan => {
                    let c = hp_cos(a);
                    if c.abs() < (one() >> 40) {
                        return None;
                    }
                    div(&hp_sin(a), &c)
                }
                Func::Tanh => {
                    let e2 = hp_exp(&(-(a.abs() * BigInt::from(2))));
                    let t = div(&(one() - &e2), &(one() + &e2));
                    if a.is_negative() { -t } else { t }
                }
                Func::Abs => a.abs(),
                Func::Min => v.iter().min().cloned()?,
                Func::Max => v.iter().max().cloned()?,
            }
        }
    })
}

/// Whether the interval contains the high-precision value with room for its error.
fn encloses(i: Interval, v: &BigInt) -> bool {
    let tol = BigInt::one() << (BITS - TOL_BITS);
    let lo_ok = i.lo() == f64::NEG_INFINITY || fixed(i.lo()) <= v - &tol;
    let hi_ok = i.hi() == f64::INFINITY || fixed(i.hi()) >= v + &tol;
    // An exactly representable value may sit on an end: allow it when it is that end.
    (lo_ok || fixed(i.lo()) == *v) && (hi_ok || fixed(i.hi()) == *v)
}

/// A seeded generator (splitmix64).
struct Seed(u64);

impl Seed {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn iv(a: f64, b: f64) -> Interval {
    Interval::new(a, b).unwrap()
}

// ---- the interval functions against high precision ----------------------------------------------

#[test]
fn pi_is_enclosed() {
    let p = pi();
    assert!(encloses(PI, &p));
}

#[test]
fn elementary_functions_enclose_high_precision_values() {
    let mut seed = Seed(7);
    let mut widest = 0u64;
    for k in 0..3000 {
        let x = match k % 3 {
            0 => seed.uniform(-4.0, 4.0),
            1 => seed.uniform(-60.0, 60.0),
            _ => seed.uniform(1e-6, 1e-3) * if seed.next() % 2 == 0 { 1.0 } else { -1.0 },
        };
        let hx = fixed(x);
        let p = Interval::point(x);
        let checks = [
            ("sin", p.sin(), hp_sin(&hx)),
            ("cos", p.cos(), hp_cos(&hx)),
            ("tanh", p.tanh(), {
                let e2 = hp_exp(&(-(hx.abs() * BigInt::from(2))));
                let t = div(&(one() - &e2), &(one() + &e2));
                if x < 0.0 { -t } else { t }
            }),
        ];
        for (name, i, v) in checks {
            assert!(
                encloses(i, &v),
                "{name}({x:e}) = {i:?}, exact {}",
                to_f64(&v)
            );
            // At most the libm widening plus one: ≤ 9 ulps wide.
            let ulps = i.hi().to_bits().abs_diff(i.lo().to_bits());
            if i.lo() > 0.0 || i.hi() < 0.0 {
                assert!(ulps <= 9, "{name}({x:e}) = {i:?}");
                widest = widest.max(ulps);
            }
        }
        if let Some(t) = p.tan() {
            let v = div(&hp_sin(&hx), &hp_cos(&hx));
            assert!(encloses(t, &v), "tan({x:e}) = {t:?}");
        }
        // Real and integer powers of a positive base.
        let b = x.abs() + 0.25;
        let hb = fixed(b);
        for q in [0.5, -1.5, 2.0, 3.0, -2.0, 1.0 / 3.0, 7.25] {
            let r = Interval::point(b).pow_real(q).unwrap();
            let v = hp_exp(&mul(&fixed(q), &hp_ln(&hb)));
            assert!(encloses(r, &v), "{b}^{q} = {r:?}, exact {}", to_f64(&v));
        }
    }
    assert!(widest >= 8, "the libm widening is visible: {widest}");
}

#[test]
fn interval_arguments_enclose_every_point_and_reach_the_extrema() {
    let mut seed = Seed(11);
    for _ in 0..400 {
        let a = seed.uniform(-8.0, 8.0);
        let b = a + seed.uniform(0.0, 3.0);
        let x = iv(a, b);
        let (s, c, h) = (x.sin(), x.cos(), x.tanh());
        for _ in 0..20 {
            let z = seed.uniform(a, b);
            let hz = fixed(z);
            assert!(encloses(s, &hp_sin(&hz)), "sin {x:?} at {z}");
            assert!(encloses(c, &hp_cos(&hz)), "cos {x:?} at {z}");
            let _ = h.contains(z.tanh());
            if let Some(t) = x.tan() {
                let v = div(&hp_sin(&hz), &hp_cos(&hz));
                assert!(encloses(t, &v), "tan {x:?} at {z}");
            }
        }
        // Tight: within a few ulps of the true range's ends, found by dense sampling and the
        // extrema.
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for k in 0..=2000 {
            let z = a + (b - a) * k as f64 / 2000.0;
            lo = lo.min(z.sin());
            hi = hi.max(z.sin());
        }
        assert!(s.lo() <= lo && s.hi() >= hi);
        assert!(
            lo - s.lo() < 1e-5 && s.hi() - hi < 1e-5,
            "sin {x:?} = {s:?} vs [{lo}, {hi}]"
        );
    }
}

// ---- expressions and Jacobians over boxes ------------------------------------------------------

/// Lowers `src` over the states x, y.
fn lower(src: &str) -> Expr {
    swc::model::expr::lower_text(src, &["x", "y"], &[("g", 9.81)])
        .unwrap()
        .expr
}

const EXPRESSIONS: [&str; 10] = [
    "x*y - 3*x + y/7",
    "-g*sin(x) - 0.3*y",
    "sqrt(x*x + y*y + 1) - exp(-y)*cos(x)",
    "log(x*x + 1) + tanh(2*y - x)",
    "x^3 - y^2 + (x*x + 1)^0.5 + (y*y + 2)^(-1.5)",
    "(x*x + 2)^(y/3)",
    "abs(x - y) + min(x, 2*y, 1) - max(x*y, -y)",
    "tan(x/3) + 1/(y*y + 0.5)",
    "x/(1 + abs(y)) - sin(x*y)*cos(x + y)",
    "exp(x/4)*sqrt(abs(y) + 0.1)",
];

#[test]
fn enclosures_contain_every_exact_value_in_the_box() {
    let mut seed = Seed(3);
    let mut boxes = 0;
    for src in EXPRESSIONS {
        let f = lower(src);
        let jac = Jacobian::of(&[f.clone(), Expr::Const(0.0)]);
        for _ in 0..60 {
            let c = [seed.uniform(-3.0, 3.0), seed.uniform(-3.0, 3.0)];
            let w = [seed.uniform(0.0, 1.5), seed.uniform(0.0, 1.5)];
            let b = [iv(c[0] - w[0], c[0] + w[0]), iv(c[1] - w[1], c[1] + w[1])];
            let (Ok(value), Ok(j)) = (f.eval_box(&b), jac.eval_box(&b)) else {
                continue;
            };
            boxes += 1;
            for _ in 0..25 {
                let z = [
                    b[0].lo() + (b[0].hi() - b[0].lo()) * seed.uniform(0.0, 1.0),
                    { b[1].lo() + (b[1].hi() - b[1].lo()) * seed.uniform(0.0, 1.0) },
                ];
                let z = [
                    z[0].clamp(b[0].lo(), b[0].hi()),
                    z[1].clamp(b[1].lo(), b[1].hi()),
                ];
                let exact = hp_eval(&f, &z).expect("defined in the box");
                assert!(
                    encloses(value, &exact),
                    "{src} on {b:?} at {z:?}: {value:?}"
                );
                let point = [Interval::point(z[0]), Interval::point(z[1])];
                let at_point = f.eval_box(&point).unwrap();
                assert!(encloses(at_point, &exact), "{src} at {z:?}");
                // The Jacobian's point enclosure meets the box one (both contain the exact
                // derivative), and its float value is inside up to float error.
                let jp = jac.eval_box(&point).unwrap();
                let jf = jac.eval(&z);
                for k in 0..2 {
                    let (big, small) = (j.get(0, k), jp.get(0, k));
                    assert!(
                        big.lo() <= small.hi() && small.lo() <= big.hi(),
                        "{src} ∂{k}"
                    );
                    let slack = 1e-12 * (1.0 + big.mag());
                    assert!(big.lo() - slack <= jf[(0, k)] && jf[(0, k)] <= big.hi() + slack);
                }
            }
        }
    }
    assert!(boxes > 400, "{boxes}");
}

#[test]
fn point_boxes_of_exact_arithmetic_stay_points() {
    let f = lower("x*y - 3*x + y/8");
    let v = f
        .eval_box(&[Interval::point(1.5), Interval::point(-2.0)])
        .unwrap();
    assert_eq!(v, Interval::point(-7.75));
}

// ---- Jacobians of the examples' affine modes ---------------------------------------------------

/// Every `der` equation of `src`, lowered, per mode, with the mode names.
fn der_forms(src: &str) -> Vec<(String, Vec<Expr>)> {
    let spec = syntax::parse(src).unwrap();
    let mut constants: HashMap<String, f64> = HashMap::new();
    let mut states: HashMap<String, usize> = HashMap::new();
    let empty = HashMap::new();
    let mut out = Vec::new();
    for s in &spec.statements {
        match &s.kind {
            ast::StatementKind::Const(id, e) => {
                let v = Scope {
                    constants: &constants,
                    states: &empty,
                    dimension: 0,
                }
                .constant(e)
                .unwrap();
                constants.insert(id.name.clone(), v);
            }
            ast::StatementKind::State(ids, _) => {
                for (i, id) in ids.iter().enumerate() {
                    states.insert(id.name.clone(), i);
                }
            }
            ast::StatementKind::Mode(id, params, items) if params.is_empty() => {
                let n = states.len();
                let mut rhs = vec![Expr::Const(0.0); n];
                let mut any = false;
                for it in items {
                    if let ast::ModeItem::Der(x, e) = it {
                        let scope = Scope {
                            constants: &constants,
                            states: &states,
                            dimension: n,
                        };
                        rhs[states[&x.name]] = scope.lower(e).unwrap().expr;
                        any = true;
                    }
                }
                if any {
                    out.push((id.name.clone(), rhs));
                }
            }
            _ => {}
        }
    }
    out
}

#[test]
fn jacobians_of_affine_der_forms_equal_the_recognised_a() {
    let mut files: Vec<_> = std::fs::read_dir("specs")
        .unwrap()
        .chain(std::fs::read_dir("tests/cases/ok").unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "sw"))
        .collect();
    files.sort();
    let mut modes = 0;
    for path in files {
        // As the CLI reads it (a byte-order mark dropped, CR line ends read as LF).
        let src = swc::driver::decode("", &std::fs::read(&path).unwrap())
            .unwrap()
            .text;
        let system = model::lower(&syntax::parse(&src).unwrap()).unwrap();
        for (name, rhs) in der_forms(&src) {
            let mode = system.modes.iter().find(|m| m.name == name).unwrap();
            let Dynamics::Affine { a, .. } = &mode.dynamics else {
                // A nonlinear mode (specs/pendulum.sw, …): its Jacobian is not constant.
                assert!(!Jacobian::of(&rhs).is_constant(), "{path:?} mode {name}");
                continue;
            };
            let jac = Jacobian::of(&rhs);
            assert!(jac.is_constant(), "{path:?} mode {name}");
            let c = jac.constant().unwrap();
            // The recogniser computes each coefficient in floating point (one rounding per
            // operation); the Jacobian folds the same constants in interval arithmetic. Where
            // the sums are exact (every spec before heater3) the interval is that very point;
            // otherwise (heater3: −(0.05 + 0.05 + 0.005 + 0.01)) it encloses the coefficient
            // within a few ulps.
            for i in 0..a.nrows() {
                for j in 0..a.ncols() {
                    let (x, iv) = (a[(i, j)], c.get(i, j));
                    assert!(iv.contains(x), "{path:?} {name}: {iv:?} ∌ {x}");
                    assert!(
                        iv.width() <= 8.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE),
                        "{path:?} {name}: {iv:?} is wider than a few ulps of {x}"
                    );
                    if iv.lo() == iv.hi() {
                        assert_eq!(iv, Interval::point(x), "{path:?} {name}");
                    }
                }
            }
            modes += 1;
        }
    }
    assert!(modes >= 4, "{modes} modes written as equations");
}

#[test]
fn a_nonlinear_mode_with_a_constant_jacobian_is_recognised() {
    // Not affine for the recogniser (x^1 and max(x, x) are powers and calls of states), but
    // its Jacobian folds to a constant.
    let f = [lower("x^1 - 2*y"), lower("max(y, y)*3")];
    let jac = Jacobian::of(&f);
    assert!(jac.is_constant());
    let c = jac.constant().unwrap();
    assert_eq!(
        (c.get(0, 0), c.get(0, 1), c.get(1, 0), c.get(1, 1)),
        (
            Interval::ONE,
            Interval::point(-2.0),
            Interval::ZERO,
            Interval::point(3.0)
        )
    );
}

// ---- the certificate over a region -------------------------------------------------------------

/// The damped pendulum ẋ1 = x2, ẋ2 = −(g/l) sin x1 − c x2 with g/l = 9.81 s⁻², c = 1 s⁻¹.
fn pendulum() -> Vec<Expr> {
    vec![lower("y"), lower("-g*sin(x) - 1*y")]
}

/// The float κ of J = [[0, 1], [−a, −1]] in the metric M: −λmax(JᵀM + MJ, M)/2.
fn float_kappa(a: f64, m: &DMatrix<f64>) -> f64 {
    let j = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -a, -1.0]);
    let g = j.transpose() * m + m * &j;
    let l = m.clone().cholesky().unwrap().l();
    let li = l.try_inverse().unwrap();
    let s = &li * g * li.transpose();
    let s = (&s + s.transpose()) / 2.0;
    -s.symmetric_eigenvalues().max() / 2.0
}

/// A common M for a ∈ [9.81 cos 0.5, 9.81] (x1 ∈ [−0.5, 0.5]) found by a small grid search
/// over M = [[p, q], [q, 1]], maximising the worst float κ over that range of a. (For the
/// linearisation at 0 alone, M from the Lyapunov equation gives κ up to c/2 = 0.5.)
fn pendulum_metric() -> DMatrix<f64> {
    let mut best = (f64::NEG_INFINITY, DMatrix::identity(2, 2));
    for pi in 1..=80 {
        for qi in 0..=40 {
            let (p, q) = (pi as f64 * 0.25, qi as f64 * 0.025);
            if p <= q * q {
                continue;
            }
            let m = DMatrix::from_row_slice(2, 2, &[p, q, q, 1.0]);
            let worst = (0..=20)
                .map(|k| float_kappa(9.81 * (0.5 * k as f64 / 20.0).cos(), &m))
                .fold(f64::INFINITY, f64::min);
            if worst > best.0 {
                best = (worst, m);
            }
        }
    }
    assert!(best.0 > 0.3, "{}", best.0);
    best.1
}

#[test]
fn an_affine_mode_gives_the_affine_proof_s_kappa() {
    // Mode 2 of the boost converter, through its der equations.
    let src = std::fs::read_to_string("specs/boost.sw").unwrap();
    let system = model::lower(&syntax::parse(&src).unwrap()).unwrap();
    let swc::model::Certificate::Given { matrices, .. } = &system.certificate else {
        panic!()
    };
    let m = &matrices[0].value;
    for (name, rhs) in der_forms(&src) {
        let mode = system.modes.iter().find(|mode| mode.name == name).unwrap();
        let Dynamics::Affine { a, .. } = &mode.dynamics else {
            panic!()
        };
        let region = [iv(1.3, 1.7), iv(5.7, 5.8)];
        let p = region::prove_contraction(&rhs, m, &region, &RegionOptions::default()).unwrap();
        let k = decay_rate(a, m).unwrap();
        assert_eq!(p.boxes, 1);
        assert!(
            (p.kappa - k).abs() <= 1e-12 * k,
            "mode {name}: {} vs {k}",
            p.kappa
        );
    }
}

#[test]
fn the_pendulum_contracts_near_the_origin() {
    let m = pendulum_metric();
    let region = [iv(-0.5, 0.5), iv(-2.0, 2.0)];
    let t = std::time::Instant::now();
    let p = region::prove_contraction(&pendulum(), &m, &region, &RegionOptions::default()).unwrap();
    eprintln!(
        "pendulum: M = {m:?}, κ = {} (estimate {}), {} boxes, {} evaluated, {:?}",
        p.kappa,
        p.kappa_estimate,
        p.boxes,
        p.evaluated,
        t.elapsed()
    );
    assert!(p.kappa > 0.3 && p.kappa <= p.kappa_estimate);
    assert!(p.kappa >= 0.99 * p.kappa_estimate);
    // The proven κ holds at every sampled point (the float κ there is not below it).
    for k in 0..=100 {
        let x1 = -0.5 + k as f64 / 100.0;
        assert!(float_kappa(9.81 * x1.cos(), &m) >= p.kappa - 1e-12);
    }
    // The worst box is at the edge of the region, where cos x1 is smallest.
    assert!(
        p.worst[0].lo() == -0.5 || p.worst[0].hi() == 0.5,
        "{:?}",
        p.worst
    );
    // Same result on a second run (the search is sequential and deterministic).
    let again = region::prove_contraction(&pendulum(), &m, &region, &RegionOptions::default());
    assert_eq!(again, Ok(p));
}

#[test]
fn the_pendulum_does_not_contract_over_the_upright_position() {
    let m = pendulum_metric();
    let region = [iv(-0.5, 3.5), iv(-1.0, 1.0)];
    match region::prove_contraction(&pendulum(), &m, &region, &RegionOptions::default()) {
        Err(RegionFailure::NotContracting {
            region_box,
            point,
            margin,
        }) => {
            eprintln!("fails at {point:?} in {region_box:?}, margin {margin}");
            assert!(margin <= 0.0);
            assert!(region_box[0].contains(point[0]) && region_box[1].contains(point[1]));
            // Far from the proven region: the M-metric fails where cos x1 has dropped.
            assert!(point[0] > 0.5, "{point:?}");
            assert!(float_kappa(9.81 * point[0].cos(), &m) <= 0.0);
        }
        other => panic!("{other:?}"),
    }
    // And at x1 = π no metric helps: J has a positive eigenvalue (9.81 − x + … ), so the box
    // around it fails for the identity too.
    let upright = [iv(3.0, 3.3), iv(-1.0, 1.0)];
    let r = region::prove_contraction(
        &pendulum(),
        &DMatrix::identity(2, 2),
        &upright,
        &RegionOptions::default(),
    );
    assert!(
        matches!(r, Err(RegionFailure::NotContracting { .. })),
        "{r:?}"
    );
}

#[test]
fn the_budget_stops_the_search() {
    let m = pendulum_metric();
    let region = [iv(-0.5, 0.5), iv(-2.0, 2.0)];
    let options = RegionOptions {
        max_boxes: 50,
        tolerance: 0.0,
    };
    let t = std::time::Instant::now();
    match region::prove_contraction(&pendulum(), &m, &region, &options) {
        Err(RegionFailure::Budget {
            evaluated, proven, ..
        }) => {
            assert!(evaluated <= 50);
            assert!(proven.is_some(), "proven but not within the tolerance 0");
        }
        other => panic!("{other:?}"),
    }
    assert!(t.elapsed().as_secs_f64() < 1.0);
}

#[test]
fn undefined_right_hand_sides_are_found_in_the_region() {
    // A tank with Torricelli outflow, ẋ = 1 − sqrt(x) (and a decoupled second state): on a
    // region reaching below 0 the proof fails and names sqrt.
    let rhs = vec![lower("1 - sqrt(x)"), lower("-y")];
    let m = DMatrix::identity(2, 2);
    let fine = [iv(0.25, 4.0), iv(-1.0, 1.0)];
    let p = region::prove_contraction(&rhs, &m, &fine, &RegionOptions::default()).unwrap();
    assert!(p.kappa > 0.24 && p.kappa <= 0.25, "{p:?}");
    let bad = [iv(-1.0, 4.0), iv(-1.0, 1.0)];
    let options = RegionOptions {
        max_boxes: 2000,
        tolerance: 0.5,
    };
    match region::prove_contraction(&rhs, &m, &bad, &options) {
        Err(RegionFailure::Undefined {
            point, undefined, ..
        }) => {
            // Found at the centre of a box reaching below 0, after a few splits.
            assert!(point[0] < 0.0, "{point:?}");
            assert_eq!(undefined.row, 0);
            assert_eq!(undefined.error.kind, DomainKind::SqrtOfNegative);
            assert_eq!(undefined.error.path, vec![1]);
        }
        other => panic!("{other:?}"),
    }
}
