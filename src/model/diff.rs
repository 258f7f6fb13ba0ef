//! Exact Jacobians of the right-hand sides: symbolic differentiation of [`Expr`] trees with
//! respect to each state variable, for every operator and built-in function, and the interval
//! evaluation of the result over a box.
//!
//! - Smooth nodes follow the usual rules (product, quotient, chain rule); factors taken from f
//!   itself (cos u for sin u, √u for √u′, u/v for the quotient rule) are kept as sub-expressions
//!   ([`Deriv::Of`]) that remember their [`Path`] in f, so that an evaluation that fails points
//!   back into f.
//! - `abs`, `min`, `max` are differentiated by their generalized (Clarke) gradient: d|u| =
//!   sign(u)·du with sign = [−1, 1] where u may be 0, and d max(u₀, …) = the hull of the duᵢ
//!   over the arguments that may be the largest. The interval Jacobian on a box then contains,
//!   at every point z of the box and for every direction v, a matrix J with f′(z; v) = J v
//!   (docs/theory.md, "Nonlinear modes (in progress)").
//! - Constants are folded in interval arithmetic ([`Deriv::Const`] holds an enclosure), with
//!   0·x = 0, 1·x = x, x + 0 = x, so the Jacobian of an affine right-hand side is a constant
//!   matrix whose entries enclose the exact coefficients (points equal to the affine
//!   recognition's A wherever its float arithmetic was exact) — [`Jacobian::is_constant`].
//!
//! What it is not: not a general computer-algebra simplifier (x − x stays as it is, so a
//! Jacobian that is constant only after cancellation is reported as not constant), and not
//! wired into `certify::check` yet.

use super::expr::{DomainKind, EvalError, Expr, Func, Path};
use crate::numerics::interval::{IMatrix, Interval};
use crate::syntax::ast::BinOp;
use nalgebra::DMatrix;

/// ∂f/∂x_j as a tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Deriv {
    /// A constant, enclosed (folded in interval arithmetic: a point when the folding was
    /// exact, otherwise an enclosure an ulp or so wide).
    Const(Interval),
    /// The value of an expression built from f's node at the path (that node itself, or one
    /// with the same children, such as cos u for the sin u at the path).
    Of(Expr, Path),
    Neg(Box<Deriv>),
    Add(Box<Deriv>, Box<Deriv>),
    Sub(Box<Deriv>, Box<Deriv>),
    Mul(Box<Deriv>, Box<Deriv>),
    /// a / b; when b may be 0 the evaluation fails with this kind at this path (the node of f
    /// whose derivative divides).
    Div(Box<Deriv>, Box<Deriv>, DomainKind, Path),
    Square(Box<Deriv>),
    /// The Clarke derivative of |u| with respect to u: 1 where u > 0, −1 where u < 0, and
    /// [−1, 1] where u may be 0 (u is the expression at the path).
    Sign(Expr, Path),
    /// The generalized derivative of max (or min) of the arguments: the hull of the derivatives
    /// of the arguments that may be the largest (smallest) on the box. `paths[i]` is the path
    /// of `args[i]` in f.
    Select {
        max: bool,
        args: Vec<Expr>,
        paths: Vec<Path>,
        derivs: Vec<Deriv>,
    },
    /// u^q for the derivative c·u^(c−1) of u^c: q encloses c − 1; fails with `kind` at the
    /// path (of the power in f) where u^q is undefined.
    Power(Expr, Interval, DomainKind, Path),
    /// ln u for the derivative of u^v with v depending on the state: fails with
    /// [`DomainKind::PowDomain`] at the path (of the power) where u may be ≤ 0.
    LnBase(Expr, Path),
}

const ZERO: Deriv = Deriv::Const(Interval::ZERO);

fn constant(c: f64) -> Deriv {
    Deriv::Const(Interval::point(c))
}

impl Deriv {
    /// Whether the derivative is a constant (the tree folded to a leaf).
    pub fn is_constant(&self) -> bool {
        matches!(self, Deriv::Const(_))
    }

    fn is_zero(&self) -> bool {
        matches!(self, Deriv::Const(c) if *c == Interval::ZERO)
    }

    fn is_one(&self) -> bool {
        matches!(self, Deriv::Const(c) if *c == Interval::ONE)
    }

    /// Whether the value may depend on state variable `i`.
    pub fn depends_on(&self, i: usize) -> bool {
        match self {
            Deriv::Const(_) => false,
            Deriv::Of(e, _) | Deriv::Sign(e, _) | Deriv::Power(e, ..) | Deriv::LnBase(e, _) => {
                e.depends_on(i)
            }
            Deriv::Neg(a) | Deriv::Square(a) => a.depends_on(i),
            Deriv::Add(a, b) | Deriv::Sub(a, b) | Deriv::Mul(a, b) | Deriv::Div(a, b, ..) => {
                a.depends_on(i) || b.depends_on(i)
            }
            Deriv::Select { args, derivs, .. } => {
                args.iter().any(|a| a.depends_on(i)) || derivs.iter().any(|d| d.depends_on(i))
            }
        }
    }

    /// An enclosure over the box `x`, outward rounded; `Err` names the sub-expression of f
    /// (by its path) whose value or derivative may be undefined in the box.
    pub fn eval_box(&self, x: &[Interval]) -> Result<Interval, EvalError> {
        let of = |e: &Expr, path: &Path| {
            e.eval_box(x).map_err(|err| EvalError {
                kind: err.kind,
                path: path.iter().chain(&err.path).copied().collect(),
            })
        };
        let fail = |kind: DomainKind, path: &Path| {
            Err(EvalError {
                kind,
                path: path.clone(),
            })
        };
        Ok(match self {
            Deriv::Const(c) => *c,
            Deriv::Of(e, p) => of(e, p)?,
            Deriv::Neg(a) => -a.eval_box(x)?,
            Deriv::Add(a, b) => a.eval_box(x)? + b.eval_box(x)?,
            Deriv::Sub(a, b) => a.eval_box(x)? - b.eval_box(x)?,
            Deriv::Mul(a, b) => a.eval_box(x)? * b.eval_box(x)?,
            Deriv::Div(a, b, kind, p) => {
                let (u, v) = (a.eval_box(x)?, b.eval_box(x)?);
                match u.checked_div(v) {
                    Some(q) => q,
                    None => return fail(*kind, p),
                }
            }
            Deriv::Square(a) => a.eval_box(x)?.square(),
            Deriv::Sign(e, p) => {
                let u = of(e, p)?;
                if u.is_positive() {
                    Interval::ONE
                } else if u.is_negative() {
                    -Interval::ONE
                } else {
                    Interval::ONE.hull(-Interval::ONE)
                }
            }
            Deriv::Select {
                max,
                args,
                paths,
                derivs,
            } => {
                let mut values = Vec::with_capacity(args.len());
                for (a, p) in args.iter().zip(paths) {
                    values.push(of(a, p)?);
                }
                // Where argument i is the largest at a point z, u_i(z) ≥ u_k(z) ≥ lo_k for every
                // k, so hi_i ≥ max_k lo_k: the others are never active in the box.
                let active: Vec<bool> = if *max {
                    let floor = values
                        .iter()
                        .map(|v| v.lo())
                        .fold(f64::NEG_INFINITY, f64::max);
                    values.iter().map(|v| v.hi() >= floor).collect()
                } else {
                    let ceil = values.iter().map(|v| v.hi()).fold(f64::INFINITY, f64::min);
                    values.iter().map(|v| v.lo() <= ceil).collect()
                };
                let mut hull: Option<Interval> = None;
                for (d, _) in derivs.iter().zip(&active).filter(|(_, a)| **a) {
                    let v = d.eval_box(x)?;
                    hull = Some(hull.map_or(v, |h| h.hull(v)));
                }
                hull.unwrap_or(Interval::ENTIRE)
            }
            Deriv::Power(e, q, kind, p) => {
                let u = of(e, &p.iter().copied().chain([0]).collect())?;
                match u.pow(*q) {
                    Some(v) => v,
                    None => return fail(*kind, p),
                }
            }
            Deriv::LnBase(e, p) => {
                let u = of(e, &p.iter().copied().chain([0]).collect())?;
                match u.ln() {
                    Some(v) => v,
                    None => return fail(DomainKind::PowDomain, p),
                }
            }
        })
    }

    /// The value at the point `x` in f64 arithmetic (not rounded outward): one element of the
    /// generalized derivative (sign 0 at 0, the first largest argument of a max).
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Deriv::Const(c) => c.mid(),
            Deriv::Of(e, _) => e.eval(x),
            Deriv::Neg(a) => -a.eval(x),
            Deriv::Add(a, b) => a.eval(x) + b.eval(x),
            Deriv::Sub(a, b) => a.eval(x) - b.eval(x),
            Deriv::Mul(a, b) => a.eval(x) * b.eval(x),
            Deriv::Div(a, b, ..) => a.eval(x) / b.eval(x),
            Deriv::Square(a) => a.eval(x).powi(2),
            Deriv::Sign(e, _) => {
                let u = e.eval(x);
                if u > 0.0 {
                    1.0
                } else if u < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
            Deriv::Select {
                max, args, derivs, ..
            } => {
                let mut best = 0;
                for (i, a) in args.iter().enumerate() {
                    let (v, b) = (a.eval(x), args[best].eval(x));
                    if (*max && v > b) || (!*max && v < b) {
                        best = i;
                    }
                }
                derivs[best].eval(x)
            }
            Deriv::Power(e, q, ..) => e.eval(x).powf(q.mid()),
            Deriv::LnBase(e, _) => e.eval(x).ln(),
        }
    }
}

// ---- construction with folding ----------------------------------------------------------------

fn neg(a: Deriv) -> Deriv {
    match a {
        Deriv::Const(c) => Deriv::Const(-c),
        Deriv::Neg(b) => *b,
        a => Deriv::Neg(Box::new(a)),
    }
}

fn add(a: Deriv, b: Deriv) -> Deriv {
    match (a, b) {
        (Deriv::Const(x), Deriv::Const(y)) => Deriv::Const(x + y),
        (a, b) if b.is_zero() => a,
        (a, b) if a.is_zero() => b,
        (a, b) => Deriv::Add(Box::new(a), Box::new(b)),
    }
}

fn sub(a: Deriv, b: Deriv) -> Deriv {
    match (a, b) {
        (Deriv::Const(x), Deriv::Const(y)) => Deriv::Const(x - y),
        (a, b) if b.is_zero() => a,
        (a, b) if a.is_zero() => neg(b),
        (a, b) => Deriv::Sub(Box::new(a), Box::new(b)),
    }
}

fn mul(a: Deriv, b: Deriv) -> Deriv {
    match (a, b) {
        // 0·x = 0: x is finite wherever f is defined (the region proof evaluates f too).
        (a, b) if a.is_zero() || b.is_zero() => ZERO,
        (Deriv::Const(x), Deriv::Const(y)) => Deriv::Const(x * y),
        (a, b) if a.is_one() => b,
        (a, b) if b.is_one() => a,
        (Deriv::Const(x), b) if x == -Interval::ONE => neg(b),
        (a, Deriv::Const(y)) if y == -Interval::ONE => neg(a),
        (a, b) => Deriv::Mul(Box::new(a), Box::new(b)),
    }
}

fn div(a: Deriv, b: Deriv, kind: DomainKind, path: &Path) -> Deriv {
    match (a, b) {
        (a, _) if a.is_zero() => ZERO,
        (a, b) if b.is_one() => a,
        (Deriv::Const(x), Deriv::Const(y)) if !y.contains(0.0) => {
            Deriv::Const(x.checked_div(y).unwrap_or(Interval::ENTIRE))
        }
        (a, b) => Deriv::Div(Box::new(a), Box::new(b), kind, path.clone()),
    }
}

fn square(a: Deriv) -> Deriv {
    match a {
        Deriv::Const(c) => Deriv::Const(c.square()),
        a => Deriv::Square(Box::new(a)),
    }
}

/// The sub-expression `e` (at `path` in f) as a factor; a constant one is folded.
fn of(e: &Expr, path: &Path) -> Deriv {
    match e {
        Expr::Const(c) => constant(*c),
        _ if e.is_constant() => match e.eval_box(&[]) {
            Ok(v) => Deriv::Const(v),
            Err(_) => Deriv::Of(e.clone(), path.clone()),
        },
        _ => Deriv::Of(e.clone(), path.clone()),
    }
}

fn child(path: &Path, i: usize) -> Path {
    let mut p = path.clone();
    p.push(i);
    p
}

/// ∂e/∂x_j, e being the node at `path` in f.
fn diff(e: &Expr, j: usize, path: &Path) -> Deriv {
    match e {
        Expr::Const(_) => ZERO,
        Expr::State(i) => {
            if *i == j {
                constant(1.0)
            } else {
                ZERO
            }
        }
        Expr::Neg(a) => neg(diff(a, j, &child(path, 0))),
        Expr::Binary(op, a, b) => {
            let (pa, pb) = (child(path, 0), child(path, 1));
            let (da, db) = (diff(a, j, &pa), diff(b, j, &pb));
            match op {
                BinOp::Add => add(da, db),
                BinOp::Sub => sub(da, db),
                BinOp::Mul => add(mul(da, of(b, &pb)), mul(of(a, &pa), db)),
                BinOp::Div => {
                    if db.is_zero() {
                        // (a/k)′ = a′/k, as the affine recognition computes it.
                        div(da, of(b, &pb), DomainKind::DivisionByZero, path)
                    } else {
                        // (a/b)′ = (a′ − (a/b)·b′)/b.
                        let num = sub(da, mul(of(e, path), db));
                        div(num, of(b, &pb), DomainKind::DivisionByZero, path)
                    }
                }
                BinOp::Pow => match &**b {
                    Expr::Const(c) => power_rule(a, *c, da, path),
                    _ => {
                        // u^v = exp(v ln u): (u^v)′ = u^v·(v′ ln u + v·u′/u), for u > 0.
                        let by_v = mul(db, Deriv::LnBase((**a).clone(), path.clone()));
                        let by_u =
                            mul(of(b, &pb), div(da, of(a, &pa), DomainKind::PowDomain, path));
                        mul(of(e, path), add(by_v, by_u))
                    }
                },
            }
        }
        Expr::Call(f, args) => {
            let pu = child(path, 0);
            let u = &args[0];
            let du = || diff(u, j, &pu);
            // A node with the children of this call and another function.
            let same_children = |g: Func| of(&Expr::Call(g, args.clone()), path);
            match f {
                Func::Sqrt => div(
                    du(),
                    mul(constant(2.0), of(e, path)),
                    DomainKind::NotDifferentiable,
                    path,
                ),
                Func::Exp => mul(of(e, path), du()),
                Func::Log => div(du(), of(u, &pu), DomainKind::LogOfNonPositive, path),
                Func::Sin => mul(same_children(Func::Cos), du()),
                Func::Cos => neg(mul(same_children(Func::Sin), du())),
                Func::Tan => mul(add(constant(1.0), square(of(e, path))), du()),
                Func::Tanh => mul(sub(constant(1.0), square(of(e, path))), du()),
                Func::Abs => {
                    let du = du();
                    if du.is_zero() {
                        ZERO
                    } else {
                        mul(Deriv::Sign(u.clone(), pu), du)
                    }
                }
                Func::Min | Func::Max => {
                    let paths: Vec<Path> = (0..args.len()).map(|i| child(path, i)).collect();
                    let derivs: Vec<Deriv> = args
                        .iter()
                        .zip(&paths)
                        .map(|(a, p)| diff(a, j, p))
                        .collect();
                    if derivs.iter().all(|d| *d == derivs[0]) {
                        // Every selection has the same derivative.
                        derivs[0].clone()
                    } else {
                        Deriv::Select {
                            max: *f == Func::Max,
                            args: args.clone(),
                            paths,
                            derivs,
                        }
                    }
                }
            }
        }
    }
}

/// (u^c)′ = c·u^(c−1)·u′ for a constant c.
fn power_rule(u: &Expr, c: f64, du: Deriv, path: &Path) -> Deriv {
    if du.is_zero() || c == 0.0 {
        return ZERO;
    }
    if c == 1.0 {
        return du;
    }
    let factor = if c == 2.0 {
        mul(constant(2.0), of(u, &child(path, 0)))
    } else {
        // 0 < c < 1: u^c is defined at u = 0 but its derivative is not bounded there.
        let kind = if c > 0.0 && c < 1.0 {
            DomainKind::NotDifferentiable
        } else {
            DomainKind::PowDomain
        };
        let q = Interval::point(c) - Interval::ONE;
        mul(constant(c), Deriv::Power(u.clone(), q, kind, path.clone()))
    };
    mul(factor, du)
}

// ---- the Jacobian -----------------------------------------------------------------------------

/// Where a Jacobian evaluation failed: the entry ∂f_row/∂x_col, and the sub-expression of
/// f_row (its [`EvalError::path`] is a path in `rhs[row]`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct JacobianError {
    pub row: usize,
    pub col: usize,
    pub error: EvalError,
}

/// J(x) = ∂f/∂x of a right-hand side f = (f_0, …, f_{n−1}), symbolically.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian {
    n: usize,
    /// Row-major: entry (i, j) = ∂f_i/∂x_j.
    entries: Vec<Deriv>,
}

impl Jacobian {
    /// The Jacobian of `rhs` (one expression per state variable, ẋ_i = rhs[i]).
    pub fn of(rhs: &[Expr]) -> Jacobian {
        let n = rhs.len();
        let entries = rhs
            .iter()
            .flat_map(|f| (0..n).map(move |j| diff(f, j, &Vec::new())))
            .collect();
        Jacobian { n, entries }
    }

    pub fn dimension(&self) -> usize {
        self.n
    }

    /// ∂f_i/∂x_j.
    pub fn get(&self, i: usize, j: usize) -> &Deriv {
        &self.entries[i * self.n + j]
    }

    /// Whether every entry is constant: then f is affine, f(x) = J x + f(0).
    pub fn is_constant(&self) -> bool {
        self.entries.iter().all(Deriv::is_constant)
    }

    /// The constant Jacobian (enclosures of its exact entries), if it is constant.
    pub fn constant(&self) -> Option<IMatrix> {
        self.is_constant()
            .then(|| self.eval_box(&vec![Interval::ZERO; self.n]).ok())
            .flatten()
    }

    /// Whether some entry may depend on state variable `j`.
    pub fn depends_on(&self, j: usize) -> bool {
        self.entries.iter().any(|d| d.depends_on(j))
    }

    /// An interval matrix containing, for every z in the box `x` and every direction v, a
    /// matrix J with f′(z; v) = J v (the Jacobian where f is differentiable), outward rounded.
    pub fn eval_box(&self, x: &[Interval]) -> Result<IMatrix, JacobianError> {
        let mut m = IMatrix::from_fn(self.n, self.n, |_, _| Interval::ZERO);
        for i in 0..self.n {
            for j in 0..self.n {
                let v = self.get(i, j).eval_box(x).map_err(|error| JacobianError {
                    row: i,
                    col: j,
                    error,
                })?;
                m.set(i, j, v);
            }
        }
        Ok(m)
    }

    /// The Jacobian at the point `x` in f64 arithmetic (an estimate, not a bound).
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| self.get(i, j).eval(x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Lowers `src` over the states x, y (and the constant k = 2).
    fn lower(src: &str) -> Expr {
        crate::model::expr::lower_text(src, &["x", "y"], &[("k", 2.0)])
            .unwrap()
            .expr
    }

    fn jac(srcs: &[&str]) -> Jacobian {
        let mut rhs: Vec<Expr> = srcs.iter().map(|s| lower(s)).collect();
        rhs.resize(2, Expr::Const(0.0));
        Jacobian::of(&rhs)
    }

    fn iv(a: f64, b: f64) -> Interval {
        Interval::new(a, b).unwrap()
    }

    #[test]
    fn affine_jacobians_are_constant_and_exact() {
        let j = jac(&["-k*x + y/4 - 3*(x - 1)", "x - y*5"]);
        assert!(j.is_constant());
        let c = j.constant().unwrap();
        assert_eq!(c.get(0, 0), Interval::point(-5.0));
        assert_eq!(c.get(0, 1), Interval::point(0.25));
        assert_eq!(c.get(1, 0), Interval::ONE);
        assert_eq!(c.get(1, 1), Interval::point(-5.0));
        // 0.1·(0.3·x): the coefficient 0.1·0.3 of the f64s is not a float; it is enclosed.
        let j = jac(&["0.1*(0.3*x)"]);
        let Deriv::Const(c) = j.get(0, 0) else {
            panic!("{:?}", j.get(0, 0))
        };
        assert!(c.contains(0.1 * 0.3) && !c.is_point());
        assert!(!jac(&["x*y"]).is_constant());
        assert!(!jac(&["sin(x)"]).is_constant());
        // x^1, x^0 and max(x, x) have constant derivatives.
        assert!(jac(&["x^1 + y^0 + max(x, x)"]).is_constant());
    }

    #[test]
    fn derivatives_agree_with_central_differences() {
        let cases = [
            "x*y + x/y",
            "x^3 - 2*y^2 + x^0.5 + y^(-2)",
            "x^y",
            "sqrt(x*y) + exp(-x) * log(y)",
            "sin(x)*cos(y) + tan(x/3) - tanh(x - y)",
            "abs(x - 2*y) + min(x, y, 1) + max(x*x, y)",
            "(x + 1)/(y*y + 1)",
        ];
        let points = [[0.7, 1.3], [1.9, 0.4], [0.35, 2.2]];
        for src in cases {
            let f = lower(src);
            let j = Jacobian::of(&[f.clone(), Expr::Const(0.0)]);
            for p in points {
                for (k, h) in [(0, [1e-6, 0.0]), (1, [0.0, 1e-6])] {
                    let up = f.eval(&[p[0] + h[0], p[1] + h[1]]);
                    let down = f.eval(&[p[0] - h[0], p[1] - h[1]]);
                    let fd = (up - down) / 2e-6;
                    let exact = j.get(0, k).eval(&p);
                    assert!(
                        (fd - exact).abs() < 1e-6 * (1.0 + exact.abs()),
                        "{src} ∂/∂x{k} at {p:?}: {exact} vs {fd}"
                    );
                    // The interval value at the point encloses the float one.
                    let point = [Interval::point(p[0]), Interval::point(p[1])];
                    let e = j.get(0, k).eval_box(&point).unwrap();
                    assert!(e.lo() - 1e-12 * e.mag() <= exact && exact <= e.hi() + 1e-12 * e.mag());
                }
            }
        }
    }

    #[test]
    fn clarke_gradients_are_hulls_where_the_selection_is_not_fixed() {
        let j = jac(&["abs(x)", "max(x, y)"]);
        let across = [iv(-1.0, 1.0), iv(5.0, 6.0)];
        let m = j.eval_box(&across).unwrap();
        assert_eq!(m.get(0, 0), iv(-1.0, 1.0));
        assert_eq!(m.get(0, 1), Interval::ZERO);
        // y ≥ 5 > x: only y is ever the largest.
        assert_eq!(m.get(1, 0), Interval::ZERO);
        assert_eq!(m.get(1, 1), Interval::ONE);
        let right = [iv(0.5, 1.0), iv(0.0, 0.75)];
        let m = j.eval_box(&right).unwrap();
        assert_eq!(m.get(0, 0), Interval::ONE);
        assert_eq!(m.get(1, 0), iv(0.0, 1.0));
        assert_eq!(m.get(1, 1), iv(0.0, 1.0));
        let m = jac(&["min(x, y)", "abs(-x)"])
            .eval_box(&[iv(-2.0, -1.0), iv(0.0, 1.0)])
            .unwrap();
        assert_eq!((m.get(0, 0), m.get(0, 1)), (Interval::ONE, Interval::ZERO));
        assert_eq!(m.get(1, 0), -Interval::ONE);
    }

    #[test]
    fn failures_point_into_the_right_hand_side() {
        let j = jac(&["y + sqrt(x)", "1/(x - y)"]);
        let e = j.eval_box(&[iv(0.0, 1.0), iv(2.0, 3.0)]).unwrap_err();
        assert_eq!((e.row, e.col), (0, 0));
        assert_eq!(e.error.kind, DomainKind::NotDifferentiable);
        assert_eq!(e.error.path, vec![1]);
        let e = j.eval_box(&[iv(-1.0, 1.0), iv(2.0, 3.0)]).unwrap_err();
        assert_eq!(e.error.kind, DomainKind::SqrtOfNegative);
        let e = j.eval_box(&[iv(1.0, 2.0), iv(1.5, 3.0)]).unwrap_err();
        assert_eq!((e.row, e.error.kind), (1, DomainKind::DivisionByZero));
        assert_eq!(e.error.path, Vec::<usize>::new());
        let e = jac(&["x*tan(y)"])
            .eval_box(&[iv(0.0, 1.0), iv(1.0, 2.0)])
            .unwrap_err();
        assert_eq!((e.error.kind, e.error.path), (DomainKind::TanPole, vec![1]));
        let e = jac(&["x^0.5"])
            .eval_box(&[iv(0.0, 1.0), iv(0.0, 1.0)])
            .unwrap_err();
        assert_eq!(e.error.kind, DomainKind::NotDifferentiable);
        let e = jac(&["log(x)^y"])
            .eval_box(&[iv(0.5, 2.0), iv(0.0, 1.0)])
            .unwrap_err();
        assert_eq!(
            (e.error.kind, e.error.path),
            (DomainKind::PowDomain, vec![])
        );
        let e = jac(&["y*log(x - 1)"])
            .eval_box(&[iv(0.5, 2.0), iv(0.0, 1.0)])
            .unwrap_err();
        assert_eq!(
            (e.error.kind, e.error.path),
            (DomainKind::LogOfNonPositive, vec![1])
        );
    }
}
