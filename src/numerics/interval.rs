//! Interval arithmetic on `f64` with outward rounding: every operation returns an interval that
//! contains the exact real result for every choice of reals in its operands (inclusion
//! isotonicity, the "fundamental theorem" of interval arithmetic). It is what `certify` uses to
//! *prove* its numbers (docs/theory.md, "Tolerances") and what an interval evaluation of
//! expression trees and Jacobians can be built on.
//!
//! How the rounding is made safe, without changing the FPU's rounding mode:
//!
//! - `+ − × ÷ √` are correctly rounded in IEEE 754 (round to nearest), so the exact result lies
//!   between the computed one and its neighbour on one side. Which side is known exactly from an
//!   error-free transformation — TwoSum for `+ −`, the fused multiply-add for the error of `×`,
//!   the remainder of `÷` and of `√` — so an exact result stays a point and an inexact one is
//!   widened by one ulp on the one side where the exact value lies. Where an error-free
//!   transformation is not exact (products or quotients near underflow, sums near overflow) the
//!   result is widened by one ulp on both sides, which is always valid.
//! - `exp`, `exp_m1`, `ln` come from the platform's libm, which is not correctly rounded.
//!   glibc documents at most 1 ulp of error for them on x86_64 (its manual, "Errors in Math
//!   Functions"; the current implementations claim < 0.52 ulp); we widen every result by
//!   [`LIBM_ULPS`] = 4 ulps on each side, and use their monotonicity for interval arguments.
//!   Exact special values are kept: exp 0 = 1, exp_m1 0 = 0, ln 1 = 0.
//!
//! Invariants of an [`Interval`]: `lo ≤ hi`, neither is NaN, `lo < +∞` and `hi > −∞`. Infinite
//! ends stand for "unbounded" (an overflow, or a division by an interval containing 0, which
//! gives [`Interval::ENTIRE`]); no operation produces NaN from valid intervals (0·∞ at an end is
//! taken as 0, the value of the product set). Functions outside their domain return `None`
//! (`sqrt` of an interval reaching below 0, `ln` of one reaching 0 or below), so a proof that
//! relies on them cannot pass silently. There is no empty interval: an empty intersection is
//! `None`.
//!
//! `sin`, `cos`, `tan`, `tanh` are libm's results widened likewise, with the extrema (and the
//! poles of tan, which make it refuse) located by an enclosure of π; real powers are
//! exp(p ln x) on the monotone pieces, integer ones repeated products.
//!
//! What it is not: not IEEE 1788 (no decorations, no empty set, no inverse trigonometric functions),
//! not arbitrary precision, and not fast (no SIMD, no rounding-mode switches). [`IMatrix`] is a
//! small dense interval matrix with the products and the interval Cholesky test the
//! certificate proofs need.

use nalgebra::DMatrix;
use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Ulps by which libm results are widened on each side (glibc documents ≤ 1).
pub const LIBM_ULPS: u32 = 4;

/// The unit roundoff of `f64` round-to-nearest, u = 2⁻⁵³.
pub const UNIT_ROUNDOFF: f64 = f64::EPSILON / 2.0;

/// Below this magnitude a product's or quotient's rounding error may not be representable
/// (gradual underflow): the result is then widened on both sides.
const TINY: f64 = 1.0e-270; // > 2⁻⁸⁹⁶
/// Above this magnitude TwoSum's intermediate values could overflow.
const HUGE: f64 = 1.0e306; // < 2¹⁰¹⁷
/// Factors with magnitudes in [SPLIT_MIN, SPLIT_MAX] have an error-free product by Dekker's
/// algorithm ([`two_prod_err`]).
const SPLIT_MIN: f64 = f64::from_bits((1023 - 450) << 52); // 2⁻⁴⁵⁰
const SPLIT_MAX: f64 = f64::from_bits((1023 + 450) << 52); // 2⁴⁵⁰

/// A closed interval [lo, hi] of reals (see the module header for its invariants).
#[derive(Clone, Copy, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

impl fmt::Debug for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:e}, {:e}]", self.lo, self.hi)
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]", self.lo, self.hi)
    }
}

// ---- directed rounding of single operations ------------------------------------------------

/// The rounding error of `s = a + b`: a + b = s + err exactly (TwoSum), for |a|, |b| < HUGE.
fn two_sum_err(a: f64, b: f64, s: f64) -> f64 {
    let bb = s - a;
    (a - (s - bb)) + (b - bb)
}

/// The rounding error of `p = fl(a·b)` (finite, |p| ≥ TINY): a·b = p + err exactly.
///
/// A fused multiply-add computes it exactly. The baseline x86-64 target has no FMA instruction,
/// and there libm's software `fma` was most of the cost of an interval product (8 calls each),
/// so factors with magnitudes in [2⁻⁴⁵⁰, 2⁴⁵⁰] use Dekker's TwoProduct instead: Veltkamp's split
/// a = ah + al into halves of at most 26 bits (exact, and 134 217 729·a cannot overflow), then
/// four exact partial products summed in Dekker's order, each sum exact under round-to-nearest
/// when no intermediate underflows — guaranteed because the factors' exponents sum to at least
/// −900 ≥ −1022 + 52 (Dekker 1971; Boldo, "Pitfalls of a full floating-point proof", 2006). Both
/// paths give the same value; `tests::dekker_product_error_is_the_fma_one` compares them.
#[inline]
fn two_prod_err(a: f64, b: f64, p: f64) -> f64 {
    let in_range = |x: f64| (SPLIT_MIN..=SPLIT_MAX).contains(&x.abs());
    if !cfg!(target_feature = "fma") && in_range(a) && in_range(b) {
        let (ah, al) = veltkamp_split(a);
        let (bh, bl) = veltkamp_split(b);
        ((ah * bh - p) + ah * bl + al * bh) + al * bl
    } else {
        a.mul_add(b, -p)
    }
}

/// a = h + l exactly, h with at most 26 significant bits and |l| ≤ ulp(a)·2²⁶.
#[inline]
fn veltkamp_split(a: f64) -> (f64, f64) {
    let c = 134_217_729.0 * a; // 2²⁷ + 1
    let h = c - (c - a);
    (h, a - h)
}

/// Where the exact value of an operation lies relative to its rounded result `r`.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Side {
    /// r is exact.
    Exact,
    /// exact > r.
    Above,
    /// exact < r.
    Below,
    /// unknown: either side, within one ulp.
    Either,
}

fn side_of(err: f64) -> Side {
    if err > 0.0 {
        Side::Above
    } else if err < 0.0 {
        Side::Below
    } else {
        Side::Exact
    }
}

/// A lower bound of the exact value, given its rounded result `r` (finite or an overflow) and
/// the side. `finite_operands` tells whether an infinite `r` is an overflow (exact is finite).
fn down(r: f64, side: Side, finite_operands: bool) -> f64 {
    if r == f64::INFINITY && finite_operands {
        return f64::MAX;
    }
    match side {
        Side::Exact | Side::Above => r,
        Side::Below | Side::Either => next_down(r),
    }
}

fn up(r: f64, side: Side, finite_operands: bool) -> f64 {
    if r == f64::NEG_INFINITY && finite_operands {
        return f64::MIN;
    }
    match side {
        Side::Exact | Side::Below => r,
        Side::Above | Side::Either => next_up(r),
    }
}

fn add_side(a: f64, b: f64, s: f64) -> Side {
    if !s.is_finite() {
        // An overflow (finite operands) or an infinite operand: handled by `down`/`up`.
        Side::Exact
    } else if a.abs() < HUGE && b.abs() < HUGE {
        side_of(two_sum_err(a, b, s))
    } else {
        Side::Either
    }
}

/// a + b rounded down: exact when the f64 sum is (error-free transformation), else one step.
pub fn add_down(a: f64, b: f64) -> f64 {
    let s = a + b;
    down(s, add_side(a, b, s), a.is_finite() && b.is_finite())
}

/// a + b rounded up: exact when the f64 sum is, else one step.
pub fn add_up(a: f64, b: f64) -> f64 {
    let s = a + b;
    up(s, add_side(a, b, s), a.is_finite() && b.is_finite())
}

/// The side of the rounded product `p = a·b` (finite operands).
fn mul_side(a: f64, b: f64, p: f64) -> Side {
    if a == 0.0 || b == 0.0 || !p.is_finite() {
        Side::Exact
    } else if p.abs() >= TINY {
        // The error of a product is representable when its exponent is far from underflow,
        // and then computed exactly.
        side_of(two_prod_err(a, b, p))
    } else if p == 0.0 {
        // Underflow to zero: the sign of the exact product tells the side.
        if (a > 0.0) == (b > 0.0) {
            Side::Above
        } else {
            Side::Below
        }
    } else {
        Side::Either
    }
}

/// An end of a product, with 0·∞ = 0.
fn mul_end(a: f64, b: f64, lower: bool) -> f64 {
    if a == 0.0 || b == 0.0 {
        return 0.0;
    }
    let p = a * b;
    let finite = a.is_finite() && b.is_finite();
    let side = mul_side(a, b, p);
    if lower {
        down(p, side, finite)
    } else {
        up(p, side, finite)
    }
}

/// Both ends of a product, as [`mul_end`] gives them, from one rounded product and its side.
fn mul_ends(a: f64, b: f64) -> (f64, f64) {
    if a == 0.0 || b == 0.0 {
        return (0.0, 0.0);
    }
    let p = a * b;
    let finite = a.is_finite() && b.is_finite();
    let side = mul_side(a, b, p);
    (down(p, side, finite), up(p, side, finite))
}

/// An end of a quotient a / b, b ≠ 0 (the caller's case analysis never divides ∞ by ∞).
fn div_end(a: f64, b: f64, lower: bool) -> f64 {
    let q = a / b;
    let finite = a.is_finite() && b.is_finite();
    let side = if !q.is_finite() || !finite || a == 0.0 {
        Side::Exact
    } else if a.abs() >= TINY && b.abs() >= f64::MIN_POSITIVE && q.abs() >= TINY {
        // The remainder a − q·b is representable away from underflow and the fused
        // multiply-add computes it exactly; a/b − q = (a − q·b)/b.
        let r = (-q).mul_add(b, a);
        side_of(if b > 0.0 { r } else { -r })
    } else if q == 0.0 {
        if (a > 0.0) == (b > 0.0) {
            Side::Above
        } else {
            Side::Below
        }
    } else {
        Side::Either
    };
    if lower {
        down(q, side, finite)
    } else {
        up(q, side, finite)
    }
}

/// An end of √x, x ≥ 0.
fn sqrt_end(x: f64, lower: bool) -> f64 {
    let s = x.sqrt();
    let side = if x == 0.0 || !x.is_finite() {
        Side::Exact
    } else if x >= TINY {
        // s² − x is representable and computed exactly; √x < s iff s² > x.
        side_of(-s.mul_add(s, -x))
    } else {
        Side::Either
    };
    if lower {
        down(s, side, true).max(0.0)
    } else {
        up(s, side, true)
    }
}

/// The least float above x (`f64::next_up`, which needs Rust 1.86; the crate supports 1.85).
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The greatest float below x.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

fn widen_down(mut x: f64, ulps: u32) -> f64 {
    for _ in 0..ulps {
        x = next_down(x);
    }
    x
}

fn widen_up(mut x: f64, ulps: u32) -> f64 {
    for _ in 0..ulps {
        x = next_up(x);
    }
    x
}

// ---- the interval type -----------------------------------------------------------------------

impl Interval {
    /// The real line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };

    /// [lo, hi], or `None` if that is not a valid interval (NaN, lo > hi, lo = +∞ or hi = −∞).
    pub fn new(lo: f64, hi: f64) -> Option<Interval> {
        (lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY).then_some(Interval { lo, hi })
    }

    /// The exact value x. A non-finite x is not a real number: it gives [`Interval::ENTIRE`],
    /// which encloses anything (callers that need finite data check it before).
    pub fn point(x: f64) -> Interval {
        if x.is_finite() {
            Interval { lo: x, hi: x }
        } else {
            Interval::ENTIRE
        }
    }

    /// [−r, r] for r ≥ 0 (|r| is used).
    pub fn symmetric(r: f64) -> Interval {
        let r = r.abs();
        if r.is_nan() {
            Interval::ENTIRE
        } else {
            Interval { lo: -r, hi: r }
        }
    }

    pub fn lo(self) -> f64 {
        self.lo
    }

    pub fn hi(self) -> f64 {
        self.hi
    }

    pub fn is_point(self) -> bool {
        self.lo == self.hi
    }

    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Every element is > 0.
    pub fn is_positive(self) -> bool {
        self.lo > 0.0
    }

    /// Every element is < 0.
    pub fn is_negative(self) -> bool {
        self.hi < 0.0
    }

    /// hi − lo, rounded up.
    pub fn width(self) -> f64 {
        add_up(self.hi, -self.lo)
    }

    /// A point inside (the midpoint up to rounding; 0 for the entire line).
    pub fn mid(self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => {
                let m = self.lo / 2.0 + self.hi / 2.0;
                m.clamp(self.lo, self.hi)
            }
            (false, false) => 0.0,
            (true, false) => self.lo.max(0.0).max(self.lo),
            (false, true) => self.hi.min(0.0),
        }
    }

    /// sup |x|: the magnitude.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// inf |x|: the mignitude.
    pub fn mig(self) -> f64 {
        if self.lo > 0.0 {
            self.lo
        } else if self.hi < 0.0 {
            -self.hi
        } else {
            0.0
        }
    }

    pub fn abs(self) -> Interval {
        Interval {
            lo: self.mig(),
            hi: self.mag(),
        }
    }

    /// x², tighter than x·x when the interval contains 0.
    pub fn square(self) -> Interval {
        let (a, b) = (self.mig(), self.mag());
        Interval {
            lo: mul_end(a, a, true),
            hi: mul_end(b, b, false),
        }
    }

    /// xᵏ by repeated squaring.
    pub fn powi(self, k: u32) -> Interval {
        match k {
            0 => Interval::ONE,
            1 => self,
            _ if k % 2 == 0 => self.square().powi(k / 2),
            _ => self * self.powi(k - 1),
        }
    }

    /// √x, or `None` if the interval reaches below 0.
    pub fn sqrt(self) -> Option<Interval> {
        (self.lo >= 0.0).then(|| Interval {
            lo: sqrt_end(self.lo, true),
            hi: sqrt_end(self.hi, false),
        })
    }

    /// eˣ.
    pub fn exp(self) -> Interval {
        let f = |x: f64, lower: bool| {
            if x == 0.0 {
                1.0
            } else if lower {
                widen_down(x.exp(), LIBM_ULPS).max(0.0)
            } else {
                widen_up(x.exp(), LIBM_ULPS)
            }
        };
        Interval {
            lo: f(self.lo, true),
            hi: f(self.hi, false),
        }
    }

    /// eˣ − 1, accurate for small x.
    pub fn exp_m1(self) -> Interval {
        let f = |x: f64, lower: bool| {
            if x == 0.0 {
                0.0
            } else if lower {
                widen_down(x.exp_m1(), LIBM_ULPS).max(-1.0)
            } else {
                widen_up(x.exp_m1(), LIBM_ULPS)
            }
        };
        Interval {
            lo: f(self.lo, true),
            hi: f(self.hi, false),
        }
    }

    /// ln x, or `None` if the interval reaches 0 or below.
    pub fn ln(self) -> Option<Interval> {
        let f = |x: f64, lower: bool| {
            if x == 1.0 {
                0.0
            } else if lower {
                widen_down(x.ln(), LIBM_ULPS)
            } else {
                widen_up(x.ln(), LIBM_ULPS)
            }
        };
        (self.lo > 0.0).then(|| Interval {
            lo: f(self.lo, true),
            hi: f(self.hi, false),
        })
    }

    /// The elementwise minimum {min(x, y)}.
    pub fn min(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    /// The elementwise maximum {max(x, y)}.
    pub fn max(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The smallest interval containing both.
    pub fn hull(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The common part, or `None` if they are disjoint.
    pub fn intersect(self, other: Interval) -> Option<Interval> {
        Interval::new(self.lo.max(other.lo), self.hi.min(other.hi))
    }

    /// a / b, or `None` if b contains 0 (the operator `/` gives [`Interval::ENTIRE`] then).
    pub fn checked_div(self, b: Interval) -> Option<Interval> {
        if b.lo > 0.0 {
            // Smallest: lo over the largest divisor if lo ≥ 0, else over the smallest; largest
            // likewise. No ∞/∞ arises: a lower end is < +∞, an upper end > −∞.
            let lo = if self.lo >= 0.0 {
                div_end(self.lo, b.hi, true)
            } else {
                div_end(self.lo, b.lo, true)
            };
            let hi = if self.hi >= 0.0 {
                div_end(self.hi, b.lo, false)
            } else {
                div_end(self.hi, b.hi, false)
            };
            Some(Interval { lo, hi })
        } else if b.hi < 0.0 {
            (-self).checked_div(-b)
        } else {
            None
        }
    }

    /// The exact dot product Σ xᵢyᵢ of floats, enclosed to about one ulp of the result however
    /// much the terms cancel: each product is split exactly into p + e (fused multiply-add),
    /// the parts are summed exactly into non-overlapping partials (Shewchuk's expansion
    /// sums, as in Python's `math.fsum`), and the partials are added in interval arithmetic.
    /// Products near underflow or overflow are added as intervals instead.
    pub fn dot(pairs: impl IntoIterator<Item = (f64, f64)>) -> Interval {
        let mut partials: Vec<f64> = Vec::new();
        let mut rest = Interval::ZERO;
        for (x, y) in pairs {
            let p = x * y;
            if x == 0.0 || y == 0.0 {
                if !(x.is_finite() && y.is_finite()) {
                    return Interval::ENTIRE;
                }
                continue;
            }
            if p.is_finite() && p.abs() >= TINY && p.abs() < HUGE {
                let e = two_prod_err(x, y, p);
                grow(&mut partials, p);
                grow(&mut partials, e);
            } else {
                rest = rest + Interval::point(x) * Interval::point(y);
            }
        }
        if partials.iter().any(|p| !p.is_finite()) {
            return Interval::ENTIRE;
        }
        // Smallest first: the partials are non-overlapping and increasing in magnitude.
        partials
            .iter()
            .fold(rest, |acc, &p| acc + Interval::point(p))
    }
}

/// Adds x to the expansion `partials` exactly (Shewchuk's Grow-Expansion with zero
/// elimination); the partials stay non-overlapping and increasing in magnitude. Exact barring
/// overflow, which the caller excludes.
fn grow(partials: &mut Vec<f64>, mut x: f64) {
    let mut i = 0;
    for j in 0..partials.len() {
        let mut y = partials[j];
        if x.abs() < y.abs() {
            std::mem::swap(&mut x, &mut y);
        }
        let hi = x + y;
        let lo = y - (hi - x);
        if lo != 0.0 {
            partials[i] = lo;
            i += 1;
        }
        x = hi;
    }
    partials.truncate(i);
    partials.push(x);
}

impl From<f64> for Interval {
    fn from(x: f64) -> Interval {
        Interval::point(x)
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, b: Interval) -> Interval {
        Interval {
            lo: add_down(self.lo, b.lo),
            hi: add_up(self.hi, b.hi),
        }
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, b: Interval) -> Interval {
        self + (-b)
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, b: Interval) -> Interval {
        let (a0, a1, b0, b1) = (self.lo, self.hi, b.lo, b.hi);
        // Fast paths with the same result as the four products below (each end is the floor
        // or ceiling of an exact product, monotone in it): both non-negative, where the ends
        // are a0·b0 and a1·b1; and a point factor, where two of the four products repeat.
        if a0 >= 0.0 && b0 >= 0.0 {
            return Interval {
                lo: mul_end(a0, b0, true),
                hi: mul_end(a1, b1, false),
            };
        }
        if b0 == b1 || a0 == a1 {
            let (x0, x1, y) = if b0 == b1 { (a0, a1, b0) } else { (b0, b1, a0) };
            let (l0, h0) = mul_ends(x0, y);
            let (l1, h1) = mul_ends(x1, y);
            return Interval {
                lo: l0.min(l1),
                hi: h0.max(h1),
            };
        }
        let (l00, h00) = mul_ends(a0, b0);
        let (l01, h01) = mul_ends(a0, b1);
        let (l10, h10) = mul_ends(a1, b0);
        let (l11, h11) = mul_ends(a1, b1);
        Interval {
            lo: l00.min(l01).min(l10).min(l11),
            hi: h00.max(h01).max(h10).max(h11),
        }
    }
}

impl Div for Interval {
    type Output = Interval;
    /// Division; by an interval containing 0 it is the whole line.
    fn div(self, b: Interval) -> Interval {
        self.checked_div(b).unwrap_or(Interval::ENTIRE)
    }
}

impl Add<f64> for Interval {
    type Output = Interval;
    fn add(self, b: f64) -> Interval {
        self + Interval::point(b)
    }
}

impl Sub<f64> for Interval {
    type Output = Interval;
    fn sub(self, b: f64) -> Interval {
        self - Interval::point(b)
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    fn mul(self, b: f64) -> Interval {
        self * Interval::point(b)
    }
}

impl Div<f64> for Interval {
    type Output = Interval;
    fn div(self, b: f64) -> Interval {
        self / Interval::point(b)
    }
}

// ---- powers and the trigonometric and hyperbolic functions ------------------------------------
//
// sin, cos, tan and tanh come from libm like exp and ln, widened by [`LIBM_ULPS`] on each side
// (glibc's table of known errors lists at most 2 ulps for them on x86_64, and it reduces large
// arguments exactly, so the error is relative to the result). For an interval argument the
// extrema inside it are located with π enclosed ([`PI`]): a maximum or minimum (or a pole of
// tan) is assumed to lie in the interval unless the enclosure proves it does not, so an
// uncertain case only widens the result (to ±1), or makes tan refuse.

/// π enclosed: fl(π) < π < next_up(fl(π)).
pub const PI: Interval = Interval {
    lo: std::f64::consts::PI,
    hi: f64::from_bits(0x4009_21FB_5444_2D19),
};

/// Whether `x` may contain a point (c + period·k)·π for an integer k. If it contains one, k lies
/// in (x − cπ)/(period·π) evaluated with π enclosed (inclusion isotonicity), so `false` is
/// proven; `true` may be a false alarm near such a point.
fn may_contain_phase(x: Interval, c: f64, period: f64) -> bool {
    if !x.is_finite() {
        return true;
    }
    let t = (x - PI * c) / (PI * period);
    !t.is_finite() || t.lo.ceil() <= t.hi
}

/// f at the end `x` of an interval, from libm, widened by [`LIBM_ULPS`] and clamped into
/// [floor, ceil] (the function's range); exact at 0 where f(0) = `at_zero`.
fn libm_end(f: fn(f64) -> f64, x: f64, lower: bool, at_zero: f64, floor: f64, ceil: f64) -> f64 {
    if x == 0.0 {
        return at_zero;
    }
    let y = f(x);
    if lower {
        widen_down(y, LIBM_ULPS).max(floor)
    } else {
        widen_up(y, LIBM_ULPS).min(ceil)
    }
}

impl Interval {
    /// sin x.
    pub fn sin(self) -> Interval {
        self.periodic(f64::sin, 0.0, 0.5)
    }

    /// cos x.
    pub fn cos(self) -> Interval {
        self.periodic(f64::cos, 1.0, 0.0)
    }

    /// sin or cos, whose maxima are at (c + 2k)π and minima at (c + 1 + 2k)π: between extrema
    /// the function is monotone, so the range is spanned by the ends and by ±1 where an extremum
    /// may lie inside.
    fn periodic(self, f: fn(f64) -> f64, at_zero: f64, c: f64) -> Interval {
        if !self.is_finite() || self.width() >= 6.3 {
            return Interval { lo: -1.0, hi: 1.0 };
        }
        let end = |x: f64, lower: bool| libm_end(f, x, lower, at_zero, -1.0, 1.0);
        let hi = if may_contain_phase(self, c, 2.0) {
            1.0
        } else {
            end(self.lo, false).max(end(self.hi, false))
        };
        let lo = if may_contain_phase(self, c + 1.0, 2.0) {
            -1.0
        } else {
            end(self.lo, true).min(end(self.hi, true))
        };
        Interval { lo, hi }
    }

    /// tan x, or `None` if the interval may contain a pole (π/2 + kπ). Between poles tan is
    /// increasing.
    pub fn tan(self) -> Option<Interval> {
        if !self.is_finite() || self.width() >= 3.2 || may_contain_phase(self, 0.5, 1.0) {
            return None;
        }
        let end = |x: f64, lower: bool| {
            libm_end(f64::tan, x, lower, 0.0, f64::NEG_INFINITY, f64::INFINITY)
        };
        Some(Interval {
            lo: end(self.lo, true),
            hi: end(self.hi, false),
        })
    }

    /// tanh x (increasing, with range (−1, 1)).
    pub fn tanh(self) -> Interval {
        let end = |x: f64, lower: bool| libm_end(f64::tanh, x, lower, 0.0, -1.0, 1.0);
        Interval {
            lo: end(self.lo, true),
            hi: end(self.hi, false),
        }
    }

    /// xᵏ for an integer k, tight: odd powers are increasing, even ones are powers of |x|;
    /// negative powers are 1/x^|k|. `None` if k < 0 and the interval contains 0.
    pub fn pow_int(self, k: i32) -> Option<Interval> {
        let m = k.unsigned_abs();
        let positive = if m == 0 {
            Interval::ONE
        } else if m % 2 == 1 {
            Interval {
                lo: Interval::point(self.lo).powi(m).lo,
                hi: Interval::point(self.hi).powi(m).hi,
            }
        } else {
            Interval {
                lo: Interval::point(self.mig()).powi(m).lo,
                hi: Interval::point(self.mag()).powi(m).hi,
            }
        };
        if k >= 0 {
            Some(positive)
        } else {
            Interval::ONE.checked_div(positive)
        }
    }

    /// xᵖ for a real constant p (the f64 p exactly). Integer p (|p| ≤ 2³⁰) is [`Self::pow_int`];
    /// otherwise x must be ≥ 0 (> 0 if p < 0), and xᵖ = exp(p ln x) is monotone in x, so its
    /// ends are those of the interval evaluation of exp(p ln x) at the ends of x (0ᵖ = 0 for
    /// p > 0). `None` outside that domain, including integers beyond 2³⁰ of a base that reaches
    /// below 0 (not proven, rather than handled).
    pub fn pow_real(self, p: f64) -> Option<Interval> {
        if !p.is_finite() {
            return None;
        }
        if p == p.trunc() && p.abs() <= 1073741824.0 {
            return self.pow_int(p as i32);
        }
        if self.lo < 0.0 || (p < 0.0 && self.lo == 0.0) {
            return None;
        }
        // x^p at one end, enclosed; x = 0 only when p > 0.
        let at = |x: f64| -> Option<Interval> {
            if x == 0.0 {
                Some(Interval::ZERO)
            } else if x == f64::INFINITY {
                Interval::new(0.0, f64::INFINITY)
            } else {
                Some((Interval::point(x).ln()? * p).exp())
            }
        };
        let (a, b) = (at(self.lo)?, at(self.hi)?);
        Some(if p > 0.0 {
            Interval { lo: a.lo, hi: b.hi }
        } else {
            Interval { lo: b.lo, hi: a.hi }
        })
    }

    /// xᵉ for an interval exponent: a point exponent is [`Self::pow_real`]; otherwise
    /// xᵉ = exp(e ln x) needs x > 0, or x ≥ 0 with e > 0 (then 0 ≤ xᵉ ≤ (sup x)ᵉ). `None`
    /// outside that domain.
    pub fn pow(self, e: Interval) -> Option<Interval> {
        if e.is_point() {
            return self.pow_real(e.lo);
        }
        if self.lo > 0.0 {
            return Some((self.ln()? * e).exp());
        }
        if self.lo == 0.0 && e.lo > 0.0 {
            let top = if self.hi == 0.0 {
                0.0
            } else {
                (Interval::point(self.hi).ln()? * e).exp().hi
            };
            return Some(Interval { lo: 0.0, hi: top });
        }
        None
    }

    /// The radius about [`Self::mid`], rounded up: [mid − rad, mid + rad] ⊇ self.
    pub fn rad(self) -> f64 {
        let m = self.mid();
        add_up(self.hi, -m).max(add_up(m, -self.lo))
    }
}

// ---- interval matrices -----------------------------------------------------------------------

/// A dense interval matrix, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct IMatrix {
    rows: usize,
    cols: usize,
    data: Vec<Interval>,
}

impl IMatrix {
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Interval) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(f(i, j));
            }
        }
        IMatrix { rows, cols, data }
    }

    /// The exact float matrix as point intervals.
    pub fn from_matrix(m: &DMatrix<f64>) -> Self {
        IMatrix::from_fn(m.nrows(), m.ncols(), |i, j| Interval::point(m[(i, j)]))
    }

    pub fn identity(n: usize) -> Self {
        IMatrix::from_fn(n, n, |i, j| {
            if i == j {
                Interval::ONE
            } else {
                Interval::ZERO
            }
        })
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn get(&self, i: usize, j: usize) -> Interval {
        self.data[i * self.cols + j]
    }

    pub fn set(&mut self, i: usize, j: usize, x: Interval) {
        self.data[i * self.cols + j] = x;
    }

    /// Every entry mapped.
    pub fn map(&self, f: impl Fn(Interval) -> Interval) -> Self {
        IMatrix {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|&x| f(x)).collect(),
        }
    }

    pub fn transpose(&self) -> Self {
        IMatrix::from_fn(self.cols, self.rows, |i, j| self.get(j, i))
    }

    /// The product, each entry summed in interval arithmetic.
    pub fn mul(&self, b: &IMatrix) -> IMatrix {
        assert_eq!(self.cols, b.rows, "matrix product shapes");
        // A term with an exact zero factor is the point 0 (whatever the other factor, even
        // unbounded: `mul_end` makes 0·∞ = 0), and adding the point 0 changes no end. So the
        // terms of self's zero entries are skipped, with the others summed in the same order:
        // the same ends (a −0 end may stay −0 where the dense sum made it +0: the same value),
        // at the cost of the non-zeros (a 150-D diagonal mode's exponential took seconds).
        let nonzero: Vec<Vec<usize>> = (0..self.rows)
            .map(|i| {
                (0..self.cols)
                    .filter(|&k| self.get(i, k) != Interval::ZERO)
                    .collect()
            })
            .collect();
        IMatrix::from_fn(self.rows, b.cols, |i, j| {
            nonzero[i]
                .iter()
                .fold(Interval::ZERO, |acc, &k| acc + self.get(i, k) * b.get(k, j))
        })
    }

    pub fn add(&self, b: &IMatrix) -> IMatrix {
        assert_eq!(
            (self.rows, self.cols),
            (b.rows, b.cols),
            "matrix sum shapes"
        );
        IMatrix::from_fn(self.rows, self.cols, |i, j| self.get(i, j) + b.get(i, j))
    }

    pub fn sub(&self, b: &IMatrix) -> IMatrix {
        assert_eq!(
            (self.rows, self.cols),
            (b.rows, b.cols),
            "matrix difference shapes"
        );
        IMatrix::from_fn(self.rows, self.cols, |i, j| self.get(i, j) - b.get(i, j))
    }

    pub fn scale(&self, s: Interval) -> IMatrix {
        self.map(|x| x * s)
    }

    /// An upper bound of ‖X‖_∞ = max row sum of |x_ij| over every X in the interval matrix.
    pub fn norm_inf(&self) -> f64 {
        (0..self.rows)
            .map(|i| {
                (0..self.cols)
                    .fold(Interval::ZERO, |acc, j| {
                        acc + Interval::point(self.get(i, j).mag())
                    })
                    .hi()
            })
            .fold(0.0, f64::max)
    }

    /// Whether *every* symmetric matrix S with s_ij ∈ self_ij (i ≥ j; the lower triangle is
    /// read) is positive definite, proven by the interval Cholesky factorization: run in
    /// interval arithmetic, each quantity of the real factorization of such an S lies in its
    /// interval (inclusion isotonicity), so if every pivot interval is > 0, every real pivot
    /// is > 0 and S = LLᵀ with L nonsingular. `false` means "not proven", not "indefinite".
    pub fn is_positive_definite(&self) -> bool {
        let n = self.rows;
        if self.cols != n {
            return false;
        }
        let mut l = IMatrix::from_fn(n, n, |_, _| Interval::ZERO);
        for j in 0..n {
            let d = (0..j).fold(self.get(j, j), |acc, k| acc - l.get(j, k).square());
            if !d.is_positive() {
                return false;
            }
            let Some(ljj) = d.sqrt() else { return false };
            l.set(j, j, ljj);
            for i in j + 1..n {
                let s = (0..j).fold(self.get(i, j), |acc, k| acc - l.get(i, k) * l.get(j, k));
                l.set(i, j, s / ljj);
            }
        }
        true
    }
}

/// Why an expression has no value (or no bounded derivative) somewhere in a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DomainKind {
    /// `sqrt` of an argument that may be < 0.
    SqrtOfNegative,
    /// `log` of an argument that may be ≤ 0.
    LogOfNonPositive,
    /// A divisor that may be 0.
    DivisionByZero,
    /// `tan` of an argument that may reach a pole π/2 + kπ.
    TanPole,
    /// A power outside its domain: a base that may be < 0 under a non-integer exponent, that
    /// may be 0 under a negative one, or that may be ≤ 0 under an exponent that depends on the
    /// state.
    PowDomain,
    /// Defined but with an unbounded derivative: `sqrt(u)`, or `u^p` with p < 1, where u may
    /// be 0 (found when evaluating a Jacobian).
    NotDifferentiable,
    /// `abs`, `min` or `max` whose argument may change sign (or whose arguments may change
    /// order) in the box: not smooth there (found by the Taylor bounds of the flow error).
    Kink,
}

impl DomainKind {
    /// What goes wrong, for diagnostics.
    pub fn describe(self) -> &'static str {
        match self {
            DomainKind::SqrtOfNegative => "`sqrt` of an argument that may be negative",
            DomainKind::LogOfNonPositive => "`log` of an argument that may be ≤ 0",
            DomainKind::DivisionByZero => "a division by a value that may be 0",
            DomainKind::TanPole => "`tan` of an argument that may reach a pole",
            DomainKind::PowDomain => "a power outside its domain",
            DomainKind::NotDifferentiable => {
                "a term whose derivative is unbounded (`sqrt` or a power below 1 of a value that may be 0)"
            }
            DomainKind::Kink => "`abs`, `min` or `max` that may switch branch (not smooth)",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_up(0.0), f64::from_bits(1));
        assert_eq!(next_up(-0.0), f64::from_bits(1));
        assert_eq!(next_down(0.0), -f64::from_bits(1));
        assert_eq!(next_up(-f64::from_bits(1)), 0.0);
        assert_eq!(next_up(f64::MAX), f64::INFINITY);
        assert_eq!(next_up(f64::NEG_INFINITY), f64::MIN);
        assert_eq!(next_down(f64::MIN), f64::NEG_INFINITY);
        assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
        assert_eq!(next_up(-1.0), -1.0 + f64::EPSILON / 2.0);
    }

    /// Dekker's product error against the fused multiply-add's, bit for bit, on factors across
    /// the whole split range (random exponents and significands, with the extreme significands
    /// and the range's ends among them).
    #[test]
    fn dekker_product_error_is_the_fma_one() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            // splitmix64
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        // A factor from two random words: significand, exponent in [−450, 449] (or 2⁴⁵⁰), sign.
        let factor = |r: u64, e: u64| -> f64 {
            let mantissa = match r % 8 {
                0 => 0,
                1 => (1 << 52) - 1,
                2 => ((1 << 26) - 1) << 26,
                _ => r >> 12,
            };
            let exponent = match r % 16 {
                3 => -450,
                4 => 449,
                _ => (e % 900) as i64 - 450,
            };
            if r % 64 == 5 {
                return SPLIT_MAX;
            }
            let sign = if (r >> 11) & 1 == 1 { 1u64 << 63 } else { 0 };
            f64::from_bits(sign | (((exponent + 1023) as u64) << 52) | mantissa)
        };
        let mut compared = 0;
        for _ in 0..200_000 {
            let (a, b) = (factor(next(), next()), factor(next(), next()));
            assert!(
                (SPLIT_MIN..=SPLIT_MAX).contains(&a.abs())
                    && (SPLIT_MIN..=SPLIT_MAX).contains(&b.abs())
            );
            let p = a * b;
            if p.is_finite() && p.abs() >= TINY {
                let (h, l) = veltkamp_split(a);
                assert_eq!(h + l, a);
                let e = two_prod_err(a, b, p);
                assert_eq!(e.to_bits(), a.mul_add(b, -p).to_bits(), "{a:e} · {b:e}");
                compared += 1;
            }
        }
        assert!(compared > 150_000, "{compared}");
    }

    #[test]
    fn exact_results_stay_points() {
        let a = Interval::point(3.0);
        let b = Interval::point(0.5);
        assert_eq!(a + b, Interval::point(3.5));
        assert_eq!(a * b, Interval::point(1.5));
        assert_eq!(a / b, Interval::point(6.0));
        assert_eq!(Interval::point(2.25).sqrt(), Some(Interval::point(1.5)));
        assert_eq!(Interval::ZERO.exp(), Interval::ONE);
        assert_eq!(Interval::ONE.ln(), Some(Interval::ZERO));
    }

    #[test]
    fn inexact_results_are_one_ulp_wide() {
        let third = Interval::ONE / Interval::point(3.0);
        assert_eq!(third.hi(), next_up(third.lo()));
        assert!(third.contains(1.0 / 3.0));
        let s = Interval::point(0.1) + Interval::point(0.2);
        assert_eq!(s.hi(), next_up(s.lo()));
        let r = Interval::point(2.0).sqrt().unwrap();
        assert_eq!(r.hi(), next_up(r.lo()));
    }

    #[test]
    fn infinities_and_zero_divisors() {
        let big = Interval::point(f64::MAX);
        let s = big + big;
        assert_eq!(s.lo(), f64::MAX);
        assert_eq!(s.hi(), f64::INFINITY);
        assert_eq!(
            Interval::ONE / Interval::new(-1.0, 1.0).unwrap(),
            Interval::ENTIRE
        );
        assert_eq!(Interval::ONE.checked_div(Interval::ZERO), None);
        let unbounded = Interval::new(0.0, f64::INFINITY).unwrap();
        assert_eq!(Interval::ZERO * unbounded, Interval::ZERO);
        let q = unbounded / unbounded.max(Interval::ONE);
        assert_eq!((q.lo(), q.hi()), (0.0, f64::INFINITY));
        assert_eq!(Interval::new(-1.0, 4.0).unwrap().sqrt(), None);
        assert_eq!(Interval::new(0.0, 4.0).unwrap().ln(), None);
        assert_eq!(Interval::new(f64::NAN, 1.0), None);
        assert_eq!(Interval::point(f64::NAN), Interval::ENTIRE);
        let tiny = Interval::point(f64::MIN_POSITIVE) * Interval::point(1e-300);
        assert!(tiny.lo() == 0.0 && tiny.hi() > 0.0);
        assert_eq!(Interval::point(-1000.0).exp().lo(), 0.0);
    }

    #[test]
    fn dot_survives_cancellation() {
        // (1e16 + 1) − 1e16 − 1 + 0.5: plain summation gives garbage, the expansion is exact.
        let d = Interval::dot([
            (1e16, 1.0),
            (1.0, 1.0),
            (-1e16, 1.0),
            (-1.0, 1.0),
            (0.5, 1.0),
        ]);
        assert_eq!(d, Interval::point(0.5));
        let d = Interval::dot([(0.1, 0.1), (-0.1, 0.1)]);
        assert_eq!(d, Interval::ZERO);
    }

    #[test]
    fn cholesky_proves_and_refuses() {
        let m = IMatrix::from_matrix(&DMatrix::from_row_slice(2, 2, &[2.0, 1.0, 1.0, 2.0]));
        assert!(m.is_positive_definite());
        let m = IMatrix::from_matrix(&DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]));
        assert!(!m.is_positive_definite());
        let m = IMatrix::from_matrix(&DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]));
        assert!(!m.is_positive_definite());
    }

    #[test]
    fn trigonometric_ranges_reach_their_extrema() {
        let iv = |a: f64, b: f64| Interval::new(a, b).unwrap();
        assert_eq!(Interval::ZERO.sin(), Interval::ZERO);
        assert_eq!(Interval::ZERO.cos(), Interval::ONE);
        assert_eq!(Interval::ZERO.tan(), Some(Interval::ZERO));
        assert_eq!(Interval::ZERO.tanh(), Interval::ZERO);
        // [0, 3] contains π/2 (the maximum of sin) but not 3π/2.
        let s = iv(0.0, 3.0).sin();
        assert_eq!(s.hi(), 1.0);
        assert!(s.lo() <= 0.0 && s.lo() > -1e-300);
        // cos on [−0.1, 0.1] reaches 1 at 0; on [1, 2] it is decreasing.
        assert_eq!(iv(-0.1, 0.1).cos().hi(), 1.0);
        let c = iv(1.0, 2.0).cos();
        assert!(c.contains(2f64.cos()) && c.contains(1f64.cos()) && c.hi() < 0.55);
        assert_eq!(iv(0.0, 7.0).sin(), iv(-1.0, 1.0));
        assert_eq!(Interval::ENTIRE.cos(), iv(-1.0, 1.0));
        // tan refuses across π/2, even when the interval ends at fl(π/2) < π/2 the enclosure
        // cannot exclude the pole; it is fine just below.
        assert_eq!(iv(1.0, 2.0).tan(), None);
        assert_eq!(iv(1.0, std::f64::consts::FRAC_PI_2).tan(), None);
        let t = iv(-1.5, 1.5).tan().unwrap();
        assert!(t.contains(1.5f64.tan()) && t.contains(-(1.5f64.tan())));
        let h = iv(-30.0, 30.0).tanh();
        assert!(h.lo() >= -1.0 && h.hi() <= 1.0 && h.hi() > 0.999);
    }

    #[test]
    fn powers_are_tight_and_refuse_outside_their_domain() {
        let iv = |a: f64, b: f64| Interval::new(a, b).unwrap();
        assert_eq!(iv(-1.0, 2.0).pow_int(3), Some(iv(-1.0, 8.0)));
        assert_eq!(iv(-3.0, 2.0).pow_int(2), Some(iv(0.0, 9.0)));
        assert_eq!(iv(2.0, 4.0).pow_int(-1), Some(iv(0.25, 0.5)));
        assert_eq!(iv(-1.0, 1.0).pow_int(-2), None);
        assert_eq!(iv(-1.0, 1.0).pow_int(0), Some(Interval::ONE));
        let r = iv(4.0, 9.0).pow_real(0.5).unwrap();
        assert!(r.contains(2.0) && r.contains(3.0) && r.width() < 1e-14 + 1.0);
        assert!(r.lo() > 2.0 - 1e-14 && r.hi() < 3.0 + 1e-14);
        assert_eq!(iv(0.0, 1.0).pow_real(1.5).unwrap().lo(), 0.0);
        assert_eq!(iv(-1.0, 1.0).pow_real(1.5), None);
        assert_eq!(iv(0.0, 1.0).pow_real(-0.5), None);
        assert_eq!(iv(-2.0, -1.0).pow_real(2.0), Some(iv(1.0, 4.0)));
        let e = iv(1.0, 2.0).pow(iv(1.0, 2.0)).unwrap();
        assert!(e.contains(1.0) && e.contains(4.0) && e.hi() < 4.0 + 1e-13);
        assert_eq!(iv(0.0, 2.0).pow(iv(0.5, 1.0)).unwrap().lo(), 0.0);
        assert_eq!(iv(0.0, 2.0).pow(iv(-0.5, 1.0)), None);
        assert_eq!(iv(-1.0, 2.0).pow(iv(1.0, 2.0)), None);
    }

    #[test]
    fn pi_is_enclosed_and_radius_covers() {
        assert!(PI.lo() < PI.hi() && PI.hi() == next_up(PI.lo()));
        // fl(π) = 3.141592653589793115997… < π (checked against π's digits in
        // tests/it/nonlinear_foundations.rs).
        assert_eq!(PI.lo(), std::f64::consts::PI);
        let x = Interval::new(0.1, 0.7).unwrap();
        let (m, r) = (x.mid(), x.rad());
        assert!(m - r <= 0.1 && m + r >= 0.7);
    }
}
