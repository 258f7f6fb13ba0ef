//! Taylor-series integration of nonlinear modes (issue 10, item 4): the flow x(τs, q, p) of
//! ẋ = f_p(x) from every lattice point, and the pieces of its proven error bound.
//!
//! A right-hand side is compiled once into a [`Tape`] (a straight-line program over slots, common
//! sub-expressions shared, `sin`/`cos` of one argument computed together). Evaluated in
//! *Taylor-mode arithmetic* it gives the Taylor coefficients x_[0..K] of the solution through a
//! point (x_[k+1] = f(x)_[k]/(k+1), f(x)_[k] by the standard recurrences for products,
//! quotients, exp, log, sin/cos, tan, tanh, √ and powers). The integrator takes S = 2^s steps
//! of h = τs/S (exact: a power of two) with the degree-K Taylor polynomial evaluated by Horner.
//!
//! The same code runs on three number types ([`Scalar`]):
//! - `f64`: the integrator itself;
//! - [`Interval`]: the coefficients over a box, so that the Lagrange remainder
//!   x_[K+1](ξ)·h^{K+1} of one step is bounded over the region R;
//! - [`Tracked`]: an enclosure of the exact value *and* a bound on the rounding error of the
//!   `f64` evaluation of the same operations, over a box of inputs (a running error analysis
//!   done once, a priori, for every input in the box).
//!
//! Because the three share one generic evaluation, the `f64` program whose rounding is bounded
//! is exactly the one the abstraction runs. How the pieces make e is docs/theory.md,
//! "Nonlinear modes".

use crate::numerics::interval::{DomainKind, Interval, UNIT_ROUNDOFF, next_up};
use std::collections::HashMap;

/// Why a Taylor evaluation has no value over a box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fail {
    pub kind: DomainKind,
}

fn fail<T>(kind: DomainKind) -> Result<T, Fail> {
    Err(Fail { kind })
}

/// The numbers Taylor-mode arithmetic runs on.
pub trait Scalar: Copy {
    fn cst(c: f64) -> Self;
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Result<Self, Fail>;
    fn neg(self) -> Self;
    fn sqrt(self) -> Result<Self, Fail>;
    fn exp(self) -> Self;
    fn ln(self) -> Result<Self, Fail>;
    fn sin_cos(self) -> (Self, Self);
    fn tan(self) -> Result<Self, Fail>;
    fn tanh(self) -> Self;
    /// x^p for a constant p that is not a small integer (x > 0 where p is not an integer).
    fn powf(self, p: f64) -> Result<Self, Fail>;
    /// p·a − b for a constant p and small integers a, b, computed as `p * a as f64 - b as f64`
    /// in f64 (the power recurrence's coefficient): its rounding is part of what is bounded.
    fn coefficient(p: f64, a: usize, b: usize) -> Self;
    /// Whether the value is ≥ 0 (`Some(true)`) or < 0 (`Some(false)`) for sure; `None` if the
    /// sign is not decided (for a point: always decided).
    fn sign(self) -> Option<bool>;
}

impl Scalar for f64 {
    fn cst(c: f64) -> Self {
        c
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn mul(self, o: Self) -> Self {
        self * o
    }
    fn div(self, o: Self) -> Result<Self, Fail> {
        Ok(self / o)
    }
    fn neg(self) -> Self {
        -self
    }
    fn sqrt(self) -> Result<Self, Fail> {
        Ok(f64::sqrt(self))
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Result<Self, Fail> {
        Ok(f64::ln(self))
    }
    fn sin_cos(self) -> (Self, Self) {
        (f64::sin(self), f64::cos(self))
    }
    fn tan(self) -> Result<Self, Fail> {
        Ok(f64::tan(self))
    }
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    fn powf(self, p: f64) -> Result<Self, Fail> {
        Ok(f64::powf(self, p))
    }
    fn coefficient(p: f64, a: usize, b: usize) -> Self {
        p * a as f64 - b as f64
    }
    fn sign(self) -> Option<bool> {
        Some(self >= 0.0)
    }
}

impl Scalar for Interval {
    fn cst(c: f64) -> Self {
        Interval::point(c)
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn mul(self, o: Self) -> Self {
        self * o
    }
    fn div(self, o: Self) -> Result<Self, Fail> {
        self.checked_div(o)
            .map_or_else(|| fail(DomainKind::DivisionByZero), Ok)
    }
    fn neg(self) -> Self {
        -self
    }
    fn sqrt(self) -> Result<Self, Fail> {
        if !self.is_positive() {
            return fail(DomainKind::NotDifferentiable);
        }
        Interval::sqrt(self).map_or_else(|| fail(DomainKind::SqrtOfNegative), Ok)
    }
    fn exp(self) -> Self {
        Interval::exp(self)
    }
    fn ln(self) -> Result<Self, Fail> {
        Interval::ln(self).map_or_else(|| fail(DomainKind::LogOfNonPositive), Ok)
    }
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    fn tan(self) -> Result<Self, Fail> {
        Interval::tan(self).map_or_else(|| fail(DomainKind::TanPole), Ok)
    }
    fn tanh(self) -> Self {
        Interval::tanh(self)
    }
    fn powf(self, p: f64) -> Result<Self, Fail> {
        if !(self.is_positive() || (p == p.trunc() && (self.is_negative()))) {
            return fail(DomainKind::PowDomain);
        }
        self.pow_real(p)
            .map_or_else(|| fail(DomainKind::PowDomain), Ok)
    }
    fn coefficient(p: f64, a: usize, b: usize) -> Self {
        // The exact p·a − b (a, b small integers, exact in f64).
        Interval::point(p) * a as f64 - Interval::point(b as f64)
    }
    fn sign(self) -> Option<bool> {
        if self.is_positive() {
            Some(true)
        } else if self.is_negative() {
            Some(false)
        } else {
            None
        }
    }
}

/// A value computed in `f64` from inputs in a box, seen two ways: `v` encloses the exact (real)
/// result of the same operations for every input in the box, and `e` bounds |computed − exact|
/// for every such input. Each operation adds its own rounding (u·|result|, plus 2⁻¹⁰⁷⁴ for an
/// underflow; libm results [`crate::numerics::interval::LIBM_ULPS`] ulps) to the propagated error of its
/// arguments (first-order terms and their product, bounded by the enclosures): a running error
/// analysis evaluated over the whole box at once, every bound rounded up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tracked {
    pub v: Interval,
    pub e: f64,
}

const TINY: f64 = f64::from_bits(1); // 2⁻¹⁰⁷⁴, the smallest subnormal

fn up(x: Interval) -> f64 {
    if x.hi().is_nan() {
        f64::INFINITY
    } else {
        x.hi()
    }
}

impl Tracked {
    /// An exact input from the box `v`.
    pub fn input(v: Interval) -> Tracked {
        Tracked { v, e: 0.0 }
    }

    /// The enclosure widened by the error: every computed value lies in it.
    pub fn computed(self) -> Interval {
        self.v + Interval::symmetric(self.e)
    }

    /// Result `v` of an exact operation whose arguments carried `propagated` error, rounded
    /// once more with relative error `rel`.
    fn rounded(v: Interval, propagated: Interval, rel: f64) -> Tracked {
        // An unbounded enclosure (or error) bounds nothing: 0·∞ is 0 in interval arithmetic but
        // NaN in f64.
        if !v.is_finite() || !propagated.is_finite() {
            return Tracked {
                v,
                e: f64::INFINITY,
            };
        }
        let size = Interval::point(v.mag()) + propagated;
        Tracked {
            v,
            e: up(propagated + size * rel + TINY),
        }
    }

    /// A libm function g of `self`: |g(x̂) − g(x)| ≤ sup|g'|·e over the widened argument, and
    /// libm's own error, relative to |g(x̂)| ≤ sup |g| over the widened argument.
    fn unary(self, v: Interval, slope: f64, range: Interval, rel: f64) -> Tracked {
        if !v.is_finite() || !range.is_finite() || !slope.is_finite() || !self.e.is_finite() {
            return Tracked {
                v,
                e: f64::INFINITY,
            };
        }
        let prop = Interval::point(slope) * self.e;
        // In the subnormal range an ulp is 2⁻¹⁰⁷⁴ absolute: LIBM_ULPS of them.
        let floor = Interval::point(TINY) * crate::numerics::interval::LIBM_ULPS as f64;
        Tracked {
            v,
            e: up(prop + Interval::point(range.mag()) * rel + floor),
        }
    }
}

/// libm's relative error: LIBM_ULPS ulps, an ulp being at most 2u relative.
const LIBM_REL: f64 = 2.0 * crate::numerics::interval::LIBM_ULPS as f64 * UNIT_ROUNDOFF;

impl Scalar for Tracked {
    fn cst(c: f64) -> Self {
        Tracked::input(Interval::point(c))
    }
    fn add(self, o: Self) -> Self {
        Tracked::rounded(self.v + o.v, Interval::point(self.e) + o.e, UNIT_ROUNDOFF)
    }
    fn sub(self, o: Self) -> Self {
        Tracked::rounded(self.v - o.v, Interval::point(self.e) + o.e, UNIT_ROUNDOFF)
    }
    fn mul(self, o: Self) -> Self {
        if !self.computed().is_finite() || !o.computed().is_finite() {
            // 0·(a value that may be ∞) is NaN in f64.
            return Tracked {
                v: self.v * o.v,
                e: f64::INFINITY,
            };
        }
        let prop = Interval::point(self.v.mag()) * o.e
            + Interval::point(o.v.mag()) * self.e
            + Interval::point(self.e) * o.e;
        Tracked::rounded(self.v * o.v, prop, UNIT_ROUNDOFF)
    }
    fn div(self, o: Self) -> Result<Self, Fail> {
        let wide = o.computed();
        if !(wide.is_positive() || wide.is_negative()) {
            return fail(DomainKind::DivisionByZero);
        }
        let v = Scalar::div(self.v, o.v)?;
        let num = Interval::point(o.v.mag()) * self.e + Interval::point(self.v.mag()) * o.e;
        let prop = num / (Interval::point(o.v.mig()) * wide.mig());
        Ok(Tracked::rounded(v, prop, UNIT_ROUNDOFF))
    }
    fn neg(self) -> Self {
        Tracked {
            v: -self.v,
            e: self.e,
        }
    }
    fn sqrt(self) -> Result<Self, Fail> {
        let wide = self.computed();
        let v = Scalar::sqrt(self.v)?;
        let range = Scalar::sqrt(wide)?;
        let slope = up(Interval::point(0.5) / range);
        // √ is correctly rounded.
        Ok(self.unary(v, slope, range, UNIT_ROUNDOFF))
    }
    fn exp(self) -> Self {
        let range = self.computed().exp();
        self.unary(self.v.exp(), range.hi(), range, LIBM_REL)
    }
    fn ln(self) -> Result<Self, Fail> {
        let wide = self.computed();
        let range = Scalar::ln(wide)?;
        let slope = up(Interval::ONE / wide.mig());
        Ok(self.unary(Scalar::ln(self.v)?, slope, range, LIBM_REL))
    }
    fn sin_cos(self) -> (Self, Self) {
        let wide = self.computed();
        (
            self.unary(self.v.sin(), 1.0, wide.sin(), LIBM_REL),
            self.unary(self.v.cos(), 1.0, wide.cos(), LIBM_REL),
        )
    }
    fn tan(self) -> Result<Self, Fail> {
        let range = Scalar::tan(self.computed())?;
        let slope = up(Interval::ONE + range.square());
        Ok(self.unary(Scalar::tan(self.v)?, slope, range, LIBM_REL))
    }
    fn tanh(self) -> Self {
        let wide = self.computed();
        self.unary(self.v.tanh(), 1.0, wide.tanh(), LIBM_REL)
    }
    fn powf(self, p: f64) -> Result<Self, Fail> {
        let wide = self.computed();
        let range = Scalar::powf(wide, p)?;
        // x^q is monotone in q for fixed x > 0: the exact p − 1 lies between the ends of its
        // enclosure, and so does sup x^(p−1) between the sups at those ends.
        let q = Interval::point(p) - 1.0;
        let at = |e: f64| Scalar::powf(wide, e).map(|v| v.mag());
        let top = at(q.lo())?.max(at(q.hi())?);
        let slope = up(Interval::point(p.abs()) * top);
        Ok(self.unary(Scalar::powf(self.v, p)?, slope, range, LIBM_REL))
    }
    fn coefficient(p: f64, a: usize, b: usize) -> Self {
        // Two roundings: fl(p·a) within u·|p·a|, then the subtraction within u·|result|.
        let v = <Interval as Scalar>::coefficient(p, a, b);
        let pa = Interval::point(p) * a as f64;
        let first = Interval::point(pa.mag()) * UNIT_ROUNDOFF;
        let second = (Interval::point(v.mag()) + first) * UNIT_ROUNDOFF;
        Tracked {
            v,
            e: up(first + second + TINY),
        }
    }
    fn sign(self) -> Option<bool> {
        Scalar::sign(self.computed())
    }
}

/// One operation of a [`Tape`]; operands are slots.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    Neg(usize),
    Add(usize, usize),
    Sub(usize, usize),
    Mul(usize, usize),
    /// a·c for a constant c.
    Scale(usize, f64),
    Div(usize, usize),
    /// a / c for a constant c.
    DivConst(usize, f64),
    Exp(usize),
    Log(usize),
    /// sin a into the output slot, cos a into the second one.
    SinCos(usize, usize),
    /// tan a, with 1 + tan² a in the second slot.
    Tan(usize, usize),
    /// tanh a, with 1 − tanh² a in the second slot.
    Tanh(usize, usize),
    Sqrt(usize),
    PowReal(usize, f64),
    Abs(usize),
    Min(usize, usize),
    Max(usize, usize),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Instr {
    out: usize,
    op: Op,
}

/// A right-hand side f compiled for Taylor-mode evaluation. Slots 0..n hold the state.
#[derive(Clone, Debug, PartialEq)]
pub struct Tape {
    n: usize,
    slots: usize,
    instrs: Vec<Instr>,
    /// The slot of f_i.
    rhs: Vec<usize>,
}

#[derive(Clone, Debug, PartialEq, Eq, Hash)]
enum Key {
    Const(u64),
    Op(&'static str, usize, usize, u64),
}

/// Builds a [`Tape`] one operation at a time (the model compiles a right-hand side through it,
/// `model::tape`): each method returns the slot of its result, and an operation asked for twice
/// on the same operands is emitted once (common sub-expressions shared). Slots 0..n are the
/// state variables.
pub struct TapeBuilder {
    tape: Tape,
    seen: HashMap<Key, usize>,
}

impl TapeBuilder {
    /// A builder for a right-hand side of `n` components over `n` state variables.
    pub fn new(n: usize) -> TapeBuilder {
        TapeBuilder {
            tape: Tape {
                n,
                slots: n,
                instrs: Vec::new(),
                rhs: Vec::new(),
            },
            seen: HashMap::new(),
        }
    }

    /// The tape with f_i in slot `rhs[i]`.
    pub fn finish(mut self, rhs: Vec<usize>) -> Tape {
        self.tape.rhs = rhs;
        self.tape
    }

    /// The slot of state variable `i`.
    pub fn state(&self, i: usize) -> usize {
        i
    }

    pub fn neg(&mut self, a: usize) -> usize {
        self.op("neg", a, 0, 0.0, Op::Neg(a))
    }
    pub fn add(&mut self, a: usize, b: usize) -> usize {
        self.op("add", a, b, 0.0, Op::Add(a, b))
    }
    pub fn sub(&mut self, a: usize, b: usize) -> usize {
        self.op("sub", a, b, 0.0, Op::Sub(a, b))
    }
    pub fn mul(&mut self, a: usize, b: usize) -> usize {
        self.op("mul", a, b, 0.0, Op::Mul(a, b))
    }
    /// a·c for a constant c.
    pub fn scale(&mut self, a: usize, c: f64) -> usize {
        self.op("scale", a, 0, c, Op::Scale(a, c))
    }
    pub fn div(&mut self, a: usize, b: usize) -> usize {
        self.op("div", a, b, 0.0, Op::Div(a, b))
    }
    /// a / c for a constant c.
    pub fn div_const(&mut self, a: usize, c: f64) -> usize {
        self.op("divc", a, 0, c, Op::DivConst(a, c))
    }
    /// a^c for a constant c that is not a small integer.
    pub fn pow_real(&mut self, a: usize, c: f64) -> usize {
        self.op("powr", a, 0, c, Op::PowReal(a, c))
    }
    /// a^b = exp(b·ln a) for an exponent that depends on the state (a > 0 is required).
    pub fn pow(&mut self, a: usize, b: usize) -> usize {
        let l = self.log(a);
        let m = self.mul(b, l);
        self.exp(m)
    }
    pub fn sqrt(&mut self, a: usize) -> usize {
        self.op("sqrt", a, 0, 0.0, Op::Sqrt(a))
    }
    pub fn exp(&mut self, a: usize) -> usize {
        self.op("exp", a, 0, 0.0, Op::Exp(a))
    }
    pub fn log(&mut self, a: usize) -> usize {
        self.op("log", a, 0, 0.0, Op::Log(a))
    }
    pub fn sin(&mut self, a: usize) -> usize {
        self.sin_cos(a, false)
    }
    pub fn cos(&mut self, a: usize) -> usize {
        self.sin_cos(a, true)
    }
    pub fn tan(&mut self, a: usize) -> usize {
        self.with_aux("tan", a, Op::Tan)
    }
    pub fn tanh(&mut self, a: usize) -> usize {
        self.with_aux("tanh", a, Op::Tanh)
    }
    pub fn abs(&mut self, a: usize) -> usize {
        self.op("abs", a, 0, 0.0, Op::Abs(a))
    }
    pub fn min(&mut self, a: usize, b: usize) -> usize {
        self.op("min", a, b, 0.0, Op::Min(a, b))
    }
    pub fn max(&mut self, a: usize, b: usize) -> usize {
        self.op("max", a, b, 0.0, Op::Max(a, b))
    }

    fn emit(&mut self, key: Key, op: impl FnOnce(usize, &mut usize) -> Op) -> usize {
        if let Some(&s) = self.seen.get(&key) {
            return s;
        }
        let out = self.tape.slots;
        self.tape.slots += 1;
        let op = op(out, &mut self.tape.slots);
        self.tape.instrs.push(Instr { out, op });
        self.seen.insert(key, out);
        out
    }

    fn op(&mut self, name: &'static str, a: usize, b: usize, c: f64, op: Op) -> usize {
        self.emit(Key::Op(name, a, b, c.to_bits()), |_, _| op)
    }

    pub fn constant(&mut self, c: f64) -> usize {
        self.emit(Key::Const(c.to_bits()), |_, _| Op::Const(c))
    }

    /// sin a (`second` false) or cos a, sharing one SinCos.
    fn sin_cos(&mut self, a: usize, second: bool) -> usize {
        let key = Key::Op("sincos", a, 0, 0);
        let s = self.emit(key, |_, slots| {
            let c = *slots;
            *slots += 1;
            Op::SinCos(a, c)
        });
        if !second {
            return s;
        }
        match self.tape.instrs.iter().find(|i| i.out == s).map(|i| i.op) {
            Some(Op::SinCos(_, c)) => c,
            _ => unreachable!("a sincos slot holds a SinCos"),
        }
    }

    fn with_aux(&mut self, name: &'static str, a: usize, make: fn(usize, usize) -> Op) -> usize {
        self.emit(Key::Op(name, a, 0, 0), |_, slots| {
            let w = *slots;
            *slots += 1;
            make(a, w)
        })
    }

    /// a^k for a small integer k, by squaring.
    pub fn power_int(&mut self, a: usize, k: u32) -> usize {
        match k {
            0 => self.constant(1.0),
            1 => a,
            _ if k % 2 == 0 => {
                let h = self.power_int(a, k / 2);
                self.op("mul", h, h, 0.0, Op::Mul(h, h))
            }
            _ => {
                let h = self.power_int(a, k - 1);
                self.op("mul", a, h, 0.0, Op::Mul(a, h))
            }
        }
    }
}

impl Tape {
    pub fn dimension(&self) -> usize {
        self.n
    }

    /// Operations per Taylor coefficient (the tape's length).
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }

    /// Slots (state first, then one per operation output and auxiliary series).
    pub fn slots(&self) -> usize {
        self.slots
    }

    /// The slot of each f_i.
    pub fn rhs_slots(&self) -> &[usize] {
        &self.rhs
    }

    /// The operations in evaluation order, for code generators (`emit::c` runs the same
    /// recurrences): (name, output slot, first operand, second operand or auxiliary slot,
    /// constant), unused fields 0. The names are those of [`Op`] in lower case.
    pub fn instructions(&self) -> Vec<(&'static str, usize, usize, usize, f64)> {
        self.instrs
            .iter()
            .map(|ins| {
                let o = ins.out;
                match ins.op {
                    Op::Const(c) => ("const", o, 0, 0, c),
                    Op::Neg(a) => ("neg", o, a, 0, 0.0),
                    Op::Add(a, b) => ("add", o, a, b, 0.0),
                    Op::Sub(a, b) => ("sub", o, a, b, 0.0),
                    Op::Mul(a, b) => ("mul", o, a, b, 0.0),
                    Op::Scale(a, c) => ("scale", o, a, 0, c),
                    Op::Div(a, b) => ("div", o, a, b, 0.0),
                    Op::DivConst(a, c) => ("divconst", o, a, 0, c),
                    Op::Exp(a) => ("exp", o, a, 0, 0.0),
                    Op::Log(a) => ("log", o, a, 0, 0.0),
                    Op::SinCos(a, w) => ("sincos", o, a, w, 0.0),
                    Op::Tan(a, w) => ("tan", o, a, w, 0.0),
                    Op::Tanh(a, w) => ("tanh", o, a, w, 0.0),
                    Op::Sqrt(a) => ("sqrt", o, a, 0, 0.0),
                    Op::PowReal(a, p) => ("powreal", o, a, 0, p),
                    Op::Abs(a) => ("abs", o, a, 0, 0.0),
                    Op::Min(a, b) => ("min", o, a, b, 0.0),
                    Op::Max(a, b) => ("max", o, a, b, 0.0),
                }
            })
            .collect()
    }

    /// The Taylor coefficients x_[0..=order] of the solution through `y`, into `c`
    /// (`c[slot·(order + 1) + k]`, the state's slots first), using `choice` for the branch of
    /// each `abs`/`min`/`max` (decided at order 0).
    pub fn coefficients<T: Scalar>(
        &self,
        y: &[T],
        order: usize,
        c: &mut Vec<T>,
        choice: &mut Vec<bool>,
    ) -> Result<(), Fail> {
        let w = order + 1;
        c.clear();
        c.resize(self.slots * w, T::cst(0.0));
        choice.clear();
        choice.resize(self.instrs.len(), false);
        for (i, &v) in y.iter().enumerate() {
            c[i * w] = v;
        }
        let zero = T::cst(0.0);
        for k in 0..=order {
            for (ix, ins) in self.instrs.iter().enumerate() {
                let o = ins.out * w;
                let at = |s: usize, j: usize| s * w + j;
                let v = match ins.op {
                    Op::Const(x) => {
                        if k == 0 {
                            T::cst(x)
                        } else {
                            zero
                        }
                    }
                    Op::Neg(a) => c[at(a, k)].neg(),
                    Op::Add(a, b) => c[at(a, k)].add(c[at(b, k)]),
                    Op::Sub(a, b) => c[at(a, k)].sub(c[at(b, k)]),
                    Op::Scale(a, s) => c[at(a, k)].mul(T::cst(s)),
                    Op::DivConst(a, s) => c[at(a, k)].div(T::cst(s))?,
                    Op::Mul(a, b) => {
                        let mut acc = c[at(a, 0)].mul(c[at(b, k)]);
                        for j in 1..=k {
                            acc = acc.add(c[at(a, j)].mul(c[at(b, k - j)]));
                        }
                        acc
                    }
                    Op::Div(a, b) => {
                        let mut acc = c[at(a, k)];
                        for j in 0..k {
                            acc = acc.sub(c[o + j].mul(c[at(b, k - j)]));
                        }
                        acc.div(c[at(b, 0)])?
                    }
                    Op::Exp(a) => {
                        if k == 0 {
                            c[at(a, 0)].exp()
                        } else {
                            let mut acc = zero;
                            for j in 1..=k {
                                acc = acc.add(c[at(a, j)].mul(c[o + k - j]).mul(T::cst(j as f64)));
                            }
                            acc.div(T::cst(k as f64))?
                        }
                    }
                    Op::Log(a) => {
                        if k == 0 {
                            c[at(a, 0)].ln()?
                        } else {
                            let mut acc = zero;
                            for j in 1..k {
                                acc = acc.add(c[o + j].mul(c[at(a, k - j)]).mul(T::cst(j as f64)));
                            }
                            c[at(a, k)]
                                .sub(acc.div(T::cst(k as f64))?)
                                .div(c[at(a, 0)])?
                        }
                    }
                    Op::SinCos(a, cs) => {
                        let q = cs * w;
                        if k == 0 {
                            let (s, co) = c[at(a, 0)].sin_cos();
                            c[q] = co;
                            s
                        } else {
                            let (mut s, mut co) = (zero, zero);
                            for j in 1..=k {
                                let ja = c[at(a, j)].mul(T::cst(j as f64));
                                s = s.add(ja.mul(c[q + k - j]));
                                co = co.add(ja.mul(c[o + k - j]));
                            }
                            let kk = T::cst(k as f64);
                            c[q + k] = co.div(kk)?.neg();
                            s.div(kk)?
                        }
                    }
                    Op::Tan(a, aux) | Op::Tanh(a, aux) => {
                        let tanh = matches!(ins.op, Op::Tanh(..));
                        let q = aux * w;
                        let t = if k == 0 {
                            if tanh {
                                c[at(a, 0)].tanh()
                            } else {
                                c[at(a, 0)].tan()?
                            }
                        } else {
                            let mut acc = zero;
                            for j in 1..=k {
                                acc = acc.add(c[at(a, j)].mul(T::cst(j as f64)).mul(c[q + k - j]));
                            }
                            acc.div(T::cst(k as f64))?
                        };
                        c[o + k] = t;
                        // w = 1 ± t², coefficient k.
                        let mut sq = c[o].mul(c[o + k]);
                        for j in 1..=k {
                            sq = sq.add(c[o + j].mul(c[o + k - j]));
                        }
                        c[q + k] = match (k, tanh) {
                            (0, false) => T::cst(1.0).add(sq),
                            (0, true) => T::cst(1.0).sub(sq),
                            (_, false) => sq,
                            (_, true) => sq.neg(),
                        };
                        t
                    }
                    Op::Sqrt(a) => {
                        if k == 0 {
                            c[at(a, 0)].sqrt()?
                        } else {
                            let mut acc = c[at(a, k)];
                            for j in 1..k {
                                acc = acc.sub(c[o + j].mul(c[o + k - j]));
                            }
                            acc.div(c[o].mul(T::cst(2.0)))?
                        }
                    }
                    Op::PowReal(a, p) => {
                        if k == 0 {
                            c[at(a, 0)].powf(p)?
                        } else {
                            let mut acc = zero;
                            for j in 0..k {
                                let coef = T::coefficient(p, k - j, j);
                                acc = acc.add(c[at(a, k - j)].mul(c[o + j]).mul(coef));
                            }
                            acc.div(c[at(a, 0)].mul(T::cst(k as f64)))?
                        }
                    }
                    Op::Abs(a) => {
                        if k == 0 {
                            match c[at(a, 0)].sign() {
                                Some(s) => choice[ix] = s,
                                None => return fail(DomainKind::Kink),
                            }
                        }
                        if choice[ix] {
                            c[at(a, k)]
                        } else {
                            c[at(a, k)].neg()
                        }
                    }
                    Op::Min(a, b) | Op::Max(a, b) => {
                        if k == 0 {
                            // true: a ≥ b.
                            match c[at(a, 0)].sub(c[at(b, 0)]).sign() {
                                Some(s) => choice[ix] = s,
                                None => return fail(DomainKind::Kink),
                            }
                        }
                        let first = choice[ix] == matches!(ins.op, Op::Max(..));
                        c[at(if first { a } else { b }, k)]
                    }
                };
                c[o + k] = v;
            }
            if k < order {
                let kk = T::cst((k + 1) as f64);
                for i in 0..self.n {
                    c[i * w + k + 1] = c[self.rhs[i] * w + k].div(kk)?;
                }
            }
        }
        Ok(())
    }

    /// f(y) at a point.
    pub fn eval(&self, y: &[f64]) -> Vec<f64> {
        let (mut c, mut ch) = (Vec::new(), Vec::new());
        match self.coefficients(y, 1, &mut c, &mut ch) {
            Ok(()) => (0..self.n).map(|i| c[i * 2 + 1]).collect(),
            Err(_) => vec![f64::NAN; self.n],
        }
    }
}

/// Scratch space of one integrator (one per thread).
pub struct Workspace<T> {
    c: Vec<T>,
    choice: Vec<bool>,
    y: Vec<T>,
}

impl<T> Default for Workspace<T> {
    fn default() -> Self {
        Workspace {
            c: Vec::new(),
            choice: Vec::new(),
            y: Vec::new(),
        }
    }
}

/// The Taylor integrator of one mode over one sampling period: `steps` steps of `h`, degree
/// `order`.
#[derive(Clone, Debug, PartialEq)]
pub struct TaylorFlow {
    pub tape: Tape,
    pub order: usize,
    pub steps: usize,
    pub h: f64,
}

impl TaylorFlow {
    /// The integrator of ẋ = f(x) for the compiled f (`model::tape::compile`): `steps` steps of
    /// τ/steps, degree `order`.
    pub fn new(tape: Tape, tau: f64, order: usize, steps: usize) -> TaylorFlow {
        TaylorFlow {
            tape,
            order,
            steps,
            h: tau / steps as f64,
        }
    }

    /// One step from `y`, in place: Σ_j x_[j] h^j by Horner.
    pub fn step<T: Scalar>(&self, y: &mut [T], ws: &mut Workspace<T>) -> Result<(), Fail> {
        let w = self.order + 1;
        self.tape
            .coefficients(y, self.order, &mut ws.c, &mut ws.choice)?;
        let h = T::cst(self.h);
        for (i, yi) in y.iter_mut().enumerate() {
            let mut acc = ws.c[i * w + self.order];
            for j in (0..self.order).rev() {
                acc = acc.mul(h).add(ws.c[i * w + j]);
            }
            *yi = acc;
        }
        Ok(())
    }

    /// The post x(τs) from `x`, into `out` (NaN where the evaluation failed, which the proof of
    /// e excludes on the region).
    pub fn apply_into(&self, x: &[f64], out: &mut [f64], ws: &mut Workspace<f64>) {
        ws.y.clear();
        ws.y.extend_from_slice(x);
        let mut y = std::mem::take(&mut ws.y);
        for _ in 0..self.steps {
            if self.step(&mut y, ws).is_err() {
                y.iter_mut().for_each(|v| *v = f64::NAN);
                break;
            }
        }
        out.copy_from_slice(&y);
        ws.y = y;
    }

    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        self.apply_into(x, &mut out, &mut Workspace::default());
        out
    }

    /// Per component, a bound on the Lagrange remainder of one step from any point of `region`:
    /// sup |x_[K+1]|·h^{K+1}, x_[K+1] enclosed over the box.
    pub fn remainder(&self, region: &[Interval]) -> Result<Vec<f64>, Fail> {
        let k1 = self.order + 1;
        let (mut c, mut ch) = (Vec::new(), Vec::new());
        self.tape.coefficients(region, k1, &mut c, &mut ch)?;
        let hk = Interval::point(self.h).powi(k1 as u32);
        Ok((0..self.tape.n)
            .map(|i| up(Interval::point(c[i * (k1 + 1) + k1].mag()) * hk))
            .collect())
    }

    /// Per component, a bound on the rounding error of one `f64` step from any point of
    /// `region` (against the exact Taylor polynomial at that point).
    pub fn rounding(&self, region: &[Interval]) -> Result<Vec<f64>, Fail> {
        let mut y: Vec<Tracked> = region.iter().map(|&r| Tracked::input(r)).collect();
        self.step(&mut y, &mut Workspace::default())?;
        Ok(y.iter().map(|t| next_up(t.e)).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::expr::{Expr, lower_text};
    use crate::model::tape::compile;

    fn rhs(eqs: &[&str]) -> Vec<Expr> {
        eqs.iter()
            .map(|s| lower_text(s, &["x", "y"], &[]).unwrap().expr)
            .collect()
    }

    #[test]
    fn taylor_coefficients_of_known_solutions() {
        // ẋ = x: x(t) = e^t, coefficients 1/k!.
        let t = compile(&rhs(&["x", "0"]));
        let (mut c, mut ch) = (Vec::new(), Vec::new());
        t.coefficients(&[1.0, 0.0], 6, &mut c, &mut ch).unwrap();
        let mut f = 1.0;
        for k in 0..=6 {
            if k > 0 {
                f *= k as f64;
            }
            assert!((c[k] - 1.0 / f).abs() < 1e-15, "{k}: {}", c[k]);
        }
        // ẋ = y, ẏ = −x from (0, 1): sin and cos.
        let t = compile(&rhs(&["y", "-x"]));
        let fl = TaylorFlow::new(compile(&rhs(&["y", "-x"])), 1.0, 12, 8);
        let p = fl.apply(&[0.0, 1.0]);
        assert!((p[0] - 1f64.sin()).abs() < 1e-14 && (p[1] - 1f64.cos()).abs() < 1e-14);
        assert_eq!(t.len(), 1);
    }

    #[test]
    fn every_function_matches_a_fine_reference() {
        // Each right-hand side integrated by the Taylor method against RK4 with tiny steps.
        let cases = [
            "-sin(x) - 0.5*y + cos(y)",
            "-sqrt(x + 2) + exp(-y)",
            "-log(x + 3) * tanh(y) - x",
            "-tan(0.3*x) - y^3 + abs(y - 5)",
            "-(x + 2)^1.5 + max(y, -10) / (x + 4)",
            "min(x, 7) - 2*y + (x + 2)^y",
        ];
        for f in cases {
            let r = rhs(&[f, "x - y"]);
            let fl = TaylorFlow::new(compile(&r), 0.5, 8, 32);
            let p = fl.apply(&[0.3, -0.2]);
            let tape = compile(&r);
            let mut x = [0.3, -0.2];
            let n = 20000;
            let h = 0.5 / n as f64;
            for _ in 0..n {
                let k1 = tape.eval(&x);
                let a: Vec<f64> = (0..2).map(|i| x[i] + h / 2.0 * k1[i]).collect();
                let k2 = tape.eval(&a);
                let b: Vec<f64> = (0..2).map(|i| x[i] + h / 2.0 * k2[i]).collect();
                let k3 = tape.eval(&b);
                let c: Vec<f64> = (0..2).map(|i| x[i] + h * k3[i]).collect();
                let k4 = tape.eval(&c);
                for i in 0..2 {
                    x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
                }
            }
            // f at the point agrees with the expression's own evaluation.
            let direct: Vec<f64> = r.iter().map(|e| e.eval(&[0.3, -0.2])).collect();
            let taped = tape.eval(&[0.3, -0.2]);
            for i in 0..2 {
                assert!((direct[i] - taped[i]).abs() < 1e-14, "{f}: f differs");
                assert!((p[i] - x[i]).abs() < 1e-11, "{f}: {} vs {}", p[i], x[i]);
            }
        }
    }

    #[test]
    fn tracked_values_cover_their_roundings() {
        // The power recurrence's coefficient p·a − b, inexact for p = 0.1: the computed value
        // lies within e of the enclosure of the exact one, and e > 0.
        let t = <Tracked as Scalar>::coefficient(0.1, 3, 1);
        let computed = <f64 as Scalar>::coefficient(0.1, 3, 1);
        assert!(t.e > 0.0);
        assert!(t.computed().contains(computed), "{t:?} vs {computed}");
        // An unbounded factor makes the error unbounded (0·∞ is NaN in f64), not ~0.
        let zero = Tracked::input(Interval::ZERO);
        let wild = Tracked::input(Interval::ENTIRE);
        assert_eq!(zero.mul(wild).e, f64::INFINITY);
    }

    #[test]
    fn bounds_contain_the_truth() {
        // The rounding bound of a step covers the difference between the f64 step and the same
        // step in a wider evaluation (an interval step at the point encloses the exact one).
        let r = rhs(&["-sin(x) - 0.5*y", "x - y*y*0.1"]);
        let fl = TaylorFlow::new(compile(&r), 0.5, 6, 4);
        let region = [
            Interval::new(-1.0, 1.0).unwrap(),
            Interval::new(-1.0, 1.0).unwrap(),
        ];
        let rho = fl.rounding(&region).unwrap();
        let tail = fl.remainder(&region).unwrap();
        assert!(rho.iter().all(|&r| r > 0.0 && r < 1e-13), "{rho:?}");
        assert!(tail.iter().all(|&r| r > 0.0 && r < 1e-3), "{tail:?}");
        for k in 0..20 {
            let x = [-1.0 + 0.1 * k as f64, 0.7 - 0.07 * k as f64];
            let mut y = x.to_vec();
            fl.step(&mut y, &mut Workspace::default()).unwrap();
            let mut yi: Vec<Interval> = x.iter().map(|&v| Interval::point(v)).collect();
            fl.step(&mut yi, &mut Workspace::default()).unwrap();
            for i in 0..2 {
                assert!(yi[i].width() < 1e-13);
                let gap = (y[i] - yi[i].mid()).abs() - yi[i].width();
                assert!(gap <= rho[i], "{gap} > {}", rho[i]);
            }
        }
        // A kink inside the box is refused; outside it is not.
        let k = TaylorFlow::new(compile(&rhs(&["-abs(x)", "-y"])), 0.5, 4, 2);
        assert_eq!(k.remainder(&region).unwrap_err().kind, DomainKind::Kink);
        let off = [Interval::new(0.5, 1.0).unwrap(), region[1]];
        assert!(k.remainder(&off).is_ok() && k.rounding(&off).is_ok());
    }
}
