//! Expressions after name resolution: constants folded, state variables replaced by their
//! index. Every right-hand side is kept in this form (nonlinear modes are evaluated from it);
//! affine ones are also recognised as `A x + b` while lowering. [`Expr::eval_box`] encloses
//! the values over a box in outward-rounded interval arithmetic and names the sub-expression
//! (by its [`Path`]) that may be undefined there; the Jacobian is `diff.rs`.

use crate::diag::{Error, Span};
use crate::numerics::interval::Interval;
use crate::syntax::ast::{self, BinOp};
use std::collections::HashMap;

/// The built-in functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    Sqrt,
    Exp,
    Log,
    Sin,
    Cos,
    Tan,
    Tanh,
    Abs,
    Min,
    Max,
}

impl Func {
    fn lookup(name: &str) -> Option<Func> {
        Some(match name {
            "sqrt" => Func::Sqrt,
            "exp" => Func::Exp,
            "log" => Func::Log,
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "tanh" => Func::Tanh,
            "abs" => Func::Abs,
            "min" => Func::Min,
            "max" => Func::Max,
            _ => return None,
        })
    }

    pub(crate) fn apply(self, args: &[f64]) -> f64 {
        let a = args[0];
        match self {
            Func::Sqrt => a.sqrt(),
            Func::Exp => a.exp(),
            Func::Log => a.ln(),
            Func::Sin => a.sin(),
            Func::Cos => a.cos(),
            Func::Tan => a.tan(),
            Func::Tanh => a.tanh(),
            Func::Abs => a.abs(),
            Func::Min => args.iter().copied().fold(f64::INFINITY, f64::min),
            Func::Max => args.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A resolved expression over the state vector.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Const(f64),
    /// The state variable with this index.
    State(usize),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
}

impl Expr {
    /// The value at state `x`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Expr::Const(c) => *c,
            Expr::State(i) => x[*i],
            Expr::Neg(a) => -a.eval(x),
            Expr::Binary(op, a, b) => binary(*op, a.eval(x), b.eval(x)),
            // One argument (every function but min/max) without allocating.
            Expr::Call(f, args) if args.len() == 1 => f.apply(&[args[0].eval(x)]),
            Expr::Call(f, args) => {
                let v: Vec<f64> = args.iter().map(|a| a.eval(x)).collect();
                f.apply(&v)
            }
        }
    }
}

fn binary(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow => a.powf(b),
    }
}

/// `Σ coef_i x_i + constant`.
#[derive(Clone, Debug, PartialEq)]
pub struct Affine {
    pub coef: Vec<f64>,
    pub constant: f64,
}

impl Affine {
    fn constant(n: usize, c: f64) -> Affine {
        Affine {
            coef: vec![0.0; n],
            constant: c,
        }
    }
    fn as_constant(&self) -> Option<f64> {
        self.coef.iter().all(|c| *c == 0.0).then_some(self.constant)
    }
    fn map(&self, f: impl Fn(f64) -> f64) -> Affine {
        Affine {
            coef: self.coef.iter().map(|c| f(*c)).collect(),
            constant: f(self.constant),
        }
    }
    fn zip(&self, o: &Affine, f: impl Fn(f64, f64) -> f64) -> Affine {
        Affine {
            coef: self
                .coef
                .iter()
                .zip(&o.coef)
                .map(|(a, b)| f(*a, *b))
                .collect(),
            constant: f(self.constant, o.constant),
        }
    }
    fn finite(&self) -> bool {
        self.constant.is_finite() && self.coef.iter().all(|c| c.is_finite())
    }
}

/// A lowered expression: its tree, and its affine form when it has one.
#[derive(Clone, Debug)]
pub struct Value {
    pub expr: Expr,
    pub affine: Option<Affine>,
    pub span: Span,
}

impl Value {
    /// The constant value, if the expression does not depend on the state.
    pub fn as_constant(&self) -> Option<f64> {
        self.affine.as_ref().and_then(Affine::as_constant)
    }
}

/// What names mean while lowering.
pub struct Scope<'a> {
    pub constants: &'a HashMap<String, f64>,
    /// State variable names and their indices; empty where states may not appear.
    pub states: &'a HashMap<String, usize>,
    pub dimension: usize,
}

impl Scope<'_> {
    /// Lowers `e`. States are allowed only if the scope has them.
    pub fn lower(&self, e: &ast::Expr) -> Result<Value, Error> {
        let n = self.dimension;
        let value = match &e.kind {
            ast::ExprKind::Number(x) => {
                let x = *x;
                Value {
                    expr: Expr::Const(x),
                    affine: Some(Affine::constant(n, x)),
                    span: e.span,
                }
            }
            ast::ExprKind::Name(name) => {
                if let Some(c) = self.constants.get(name) {
                    Value {
                        expr: Expr::Const(*c),
                        affine: Some(Affine::constant(n, *c)),
                        span: e.span,
                    }
                } else if let Some(&i) = self.states.get(name) {
                    let mut coef = vec![0.0; n];
                    coef[i] = 1.0;
                    Value {
                        expr: Expr::State(i),
                        affine: Some(Affine {
                            coef,
                            constant: 0.0,
                        }),
                        span: e.span,
                    }
                } else if name == "pi" {
                    Value {
                        expr: Expr::Const(std::f64::consts::PI),
                        affine: Some(Affine::constant(n, std::f64::consts::PI)),
                        span: e.span,
                    }
                } else {
                    return Err(Error::UnknownName {
                        at: e.span,
                        name: name.clone(),
                        suggestion: self.suggest(name),
                    });
                }
            }
            ast::ExprKind::Neg(a) => {
                let a = self.lower(a)?;
                fold(
                    Expr::Neg(Box::new(a.expr)),
                    a.affine.map(|f| f.map(|c| -c)),
                    e.span,
                )
            }
            ast::ExprKind::Binary(op, a, b) => {
                let (a, b) = (self.lower(a)?, self.lower(b)?);
                let (ca, cb) = (a.as_constant(), b.as_constant());
                let affine = match (op, &a.affine, &b.affine) {
                    (BinOp::Add, Some(x), Some(y)) => Some(x.zip(y, |p, q| p + q)),
                    (BinOp::Sub, Some(x), Some(y)) => Some(x.zip(y, |p, q| p - q)),
                    (BinOp::Mul, Some(x), Some(_)) if cb.is_some() => {
                        let k = cb.unwrap_or(0.0);
                        Some(x.map(|c| c * k))
                    }
                    (BinOp::Mul, Some(_), Some(y)) if ca.is_some() => {
                        let k = ca.unwrap_or(0.0);
                        Some(y.map(|c| k * c))
                    }
                    (BinOp::Div, Some(x), Some(_)) if cb.is_some() => {
                        let k = cb.unwrap_or(0.0);
                        Some(x.map(|c| c / k))
                    }
                    (BinOp::Pow, Some(_), Some(_)) if ca.is_some() && cb.is_some() => Some(
                        Affine::constant(n, ca.unwrap_or(0.0).powf(cb.unwrap_or(0.0))),
                    ),
                    (BinOp::Pow, Some(x), Some(_)) if cb == Some(1.0) => Some(x.clone()),
                    _ => None,
                };
                // Division by a zero constant is an error even when the numerator is a state.
                // (The value shown: ±∞ for a nonzero constant, NaN for 0/0, ∞ over a state.)
                if *op == BinOp::Div && cb == Some(0.0) {
                    return Err(Error::NonFinite {
                        at: e.span,
                        value: ca.map_or(f64::INFINITY, |a| a / 0.0),
                    });
                }
                fold(
                    Expr::Binary(*op, Box::new(a.expr), Box::new(b.expr)),
                    affine,
                    e.span,
                )
            }
            ast::ExprKind::Call(f, args) => {
                // Functions of constants only (folded in f64 here, like a literal, as the
                // model's parameter): atan, asin, acos, e.g. a steering angle's α = atan(tan(δ)/2).
                if let Some(g) = constant_only(&f.name) {
                    if args.len() != 1 {
                        return Err(Error::Arity {
                            at: e.span,
                            name: f.name.clone(),
                            expected: "1 argument",
                            found: args.len(),
                        });
                    }
                    let a = self.lower(&args[0])?;
                    let Some(c) = a.as_constant() else {
                        return Err(Error::NotConstant {
                            at: first_state(&args[0], self.states).unwrap_or(args[0].span),
                            name: first_state_name(&args[0], self.states).unwrap_or_default(),
                        });
                    };
                    return Ok(fold(
                        Expr::Const(g(c)),
                        Some(Affine::constant(n, g(c))),
                        e.span,
                    ))
                    .and_then(|v: Value| {
                        if v.as_constant().is_some_and(f64::is_finite) {
                            Ok(v)
                        } else {
                            Err(Error::NonFinite {
                                at: e.span,
                                value: g(c),
                            })
                        }
                    });
                }
                let Some(func) = Func::lookup(&f.name) else {
                    return Err(Error::UnknownFunction {
                        at: f.span,
                        name: f.name.clone(),
                    });
                };
                let variadic = matches!(func, Func::Min | Func::Max);
                if (variadic && args.len() < 2) || (!variadic && args.len() != 1) {
                    return Err(Error::Arity {
                        at: e.span,
                        name: f.name.clone(),
                        expected: if variadic {
                            "2 or more arguments"
                        } else {
                            "1 argument"
                        },
                        found: args.len(),
                    });
                }
                let args = args
                    .iter()
                    .map(|a| self.lower(a))
                    .collect::<Result<Vec<_>, _>>()?;
                let constants: Option<Vec<f64>> = args.iter().map(Value::as_constant).collect();
                let affine = constants.map(|c| Affine::constant(n, func.apply(&c)));
                fold(
                    Expr::Call(func, args.into_iter().map(|a| a.expr).collect()),
                    affine,
                    e.span,
                )
            }
        };
        if let Some(a) = &value.affine {
            if !a.finite() {
                let bad = std::iter::once(a.constant)
                    .chain(a.coef.iter().copied())
                    .find(|c| !c.is_finite())
                    .unwrap_or(f64::NAN);
                return Err(Error::NonFinite {
                    at: e.span,
                    value: bad,
                });
            }
        }
        Ok(value)
    }

    /// Lowers `e`, which must not depend on the state.
    pub fn constant(&self, e: &ast::Expr) -> Result<f64, Error> {
        let v = self.lower(e)?;
        match v.as_constant() {
            Some(c) => Ok(c),
            None => Err(Error::NotConstant {
                at: first_state(e, self.states).unwrap_or(e.span),
                name: first_state_name(e, self.states).unwrap_or_default(),
            }),
        }
    }

    /// The known name closest to `name` (edit distance ≤ 2), for "did you mean".
    fn suggest(&self, name: &str) -> Option<String> {
        let mut best: Option<(usize, &str)> = None;
        for cand in self
            .constants
            .keys()
            .chain(self.states.keys())
            .map(String::as_str)
            .chain(["pi"])
        {
            let d = edit_distance(name, cand);
            if d <= 2 && d < name.len().max(1) && best.is_none_or(|(bd, bc)| (d, cand) < (bd, bc)) {
                best = Some((d, cand));
            }
        }
        best.map(|(_, c)| c.to_string())
    }
}

/// The functions a spec may apply to constants only (not to the state): their f64 value.
fn constant_only(name: &str) -> Option<fn(f64) -> f64> {
    Some(match name {
        "atan" => f64::atan,
        "asin" => f64::asin,
        "acos" => f64::acos,
        _ => return None,
    })
}

/// A node whose affine form is constant becomes a constant leaf.
fn fold(expr: Expr, affine: Option<Affine>, span: Span) -> Value {
    let expr = match affine.as_ref().and_then(Affine::as_constant) {
        Some(c) => Expr::Const(c),
        None => expr,
    };
    Value { expr, affine, span }
}

fn first_state(e: &ast::Expr, states: &HashMap<String, usize>) -> Option<Span> {
    walk(e, &mut |x| match &x.kind {
        ast::ExprKind::Name(n) if states.contains_key(n) => Some(x.span),
        _ => None,
    })
}

fn first_state_name(e: &ast::Expr, states: &HashMap<String, usize>) -> Option<String> {
    walk(e, &mut |x| match &x.kind {
        ast::ExprKind::Name(n) if states.contains_key(n) => Some(n.clone()),
        _ => None,
    })
}

fn walk<T>(e: &ast::Expr, f: &mut impl FnMut(&ast::Expr) -> Option<T>) -> Option<T> {
    if let Some(t) = f(e) {
        return Some(t);
    }
    match &e.kind {
        ast::ExprKind::Number(_) | ast::ExprKind::Name(_) => None,
        ast::ExprKind::Neg(a) => walk(a, f),
        ast::ExprKind::Binary(_, a, b) => walk(a, f).or_else(|| walk(b, f)),
        ast::ExprKind::Call(_, args) => args.iter().find_map(|a| walk(a, f)),
    }
}

/// The first subexpression of `e` that is not affine in the state (for pointing at it).
pub fn first_nonlinear(e: &ast::Expr, scope: &Scope) -> Option<Span> {
    let v = scope.lower(e).ok()?;
    if v.affine.is_some() {
        return None;
    }
    let deeper = match &e.kind {
        ast::ExprKind::Neg(a) => first_nonlinear(a, scope),
        ast::ExprKind::Binary(_, a, b) => {
            first_nonlinear(a, scope).or_else(|| first_nonlinear(b, scope))
        }
        _ => None,
    };
    Some(deeper.unwrap_or(e.span))
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

// ---- interval evaluation ------------------------------------------------------------------------

/// Where in an expression tree: the child indices from the root (the operands of a binary
/// operator are 0 and 1, the operand of `-` is 0, the arguments of a call 0, 1, …). Lowering
/// keeps the shape of the spec's expression except that constant subtrees become leaves and
/// names become leaves, so a path to a node that depends on the state is also a path in the
/// `ast::Expr` it was lowered from, and [`span_at`] turns it into a span.
pub type Path = Vec<usize>;

/// Why an expression has no value somewhere in a box: the numerics' word for it.
pub use crate::numerics::interval::DomainKind;

/// A sub-expression whose value may be undefined in the box: what and where (a path in the
/// expression that was evaluated; for a Jacobian entry, a path in the right-hand side).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EvalError {
    pub kind: DomainKind,
    pub path: Path,
}

/// An error with its path built from the failing node upwards (reversed once at the top).
pub(crate) type Reversed = (DomainKind, Vec<usize>);

fn at_child<T>(r: Result<T, Reversed>, i: usize) -> Result<T, Reversed> {
    r.map_err(|(k, mut p)| {
        p.push(i);
        (k, p)
    })
}

impl Expr {
    /// Whether the value does not depend on the state.
    pub fn is_constant(&self) -> bool {
        !self.any_state(&mut |_| true)
    }

    /// Whether the value may depend on state variable `i` (it appears in the tree).
    pub fn depends_on(&self, i: usize) -> bool {
        self.any_state(&mut |j| j == i)
    }

    fn any_state(&self, f: &mut impl FnMut(usize) -> bool) -> bool {
        match self {
            Expr::Const(_) => false,
            Expr::State(j) => f(*j),
            Expr::Neg(a) => a.any_state(f),
            Expr::Binary(_, a, b) => a.any_state(f) || b.any_state(f),
            Expr::Call(_, args) => args.iter().any(|a| a.any_state(f)),
        }
    }

    /// The sub-expression at `path`, if there is one.
    pub fn at(&self, path: &[usize]) -> Option<&Expr> {
        let Some((&i, rest)) = path.split_first() else {
            return Some(self);
        };
        let child = match self {
            Expr::Neg(a) if i == 0 => a,
            Expr::Binary(_, a, _) if i == 0 => a,
            Expr::Binary(_, _, b) if i == 1 => b,
            Expr::Call(_, args) => args.get(i)?,
            _ => return None,
        };
        child.at(rest)
    }

    /// An enclosure of the values over the box `x` (one interval per state variable), with
    /// outward rounding: every value f(z), z ∈ x, lies in it. `Err` names the first
    /// sub-expression (in evaluation order) whose value may be undefined somewhere in the box;
    /// a NaN is never produced. The enclosure may be wider than the range (each occurrence of
    /// a variable is treated independently).
    pub fn eval_box(&self, x: &[Interval]) -> Result<Interval, EvalError> {
        self.enclose(x).map_err(|(kind, mut path)| {
            path.reverse();
            EvalError { kind, path }
        })
    }

    pub(crate) fn enclose(&self, x: &[Interval]) -> Result<Interval, Reversed> {
        let fail = |k: DomainKind| Err((k, Vec::new()));
        Ok(match self {
            Expr::Const(c) => Interval::point(*c),
            Expr::State(i) => x[*i],
            Expr::Neg(a) => -at_child(a.enclose(x), 0)?,
            Expr::Binary(op, a, b) => {
                let u = at_child(a.enclose(x), 0)?;
                match (op, &**b) {
                    (BinOp::Pow, Expr::Const(p)) => match u.pow_real(*p) {
                        Some(v) => v,
                        None => return fail(DomainKind::PowDomain),
                    },
                    _ => {
                        let v = at_child(b.enclose(x), 1)?;
                        match op {
                            BinOp::Add => u + v,
                            BinOp::Sub => u - v,
                            BinOp::Mul => u * v,
                            BinOp::Div => match u.checked_div(v) {
                                Some(q) => q,
                                None => return fail(DomainKind::DivisionByZero),
                            },
                            BinOp::Pow => match u.pow(v) {
                                Some(p) => p,
                                None => return fail(DomainKind::PowDomain),
                            },
                        }
                    }
                }
            }
            Expr::Call(f, args) => {
                let mut v = Vec::with_capacity(args.len());
                for (i, a) in args.iter().enumerate() {
                    v.push(at_child(a.enclose(x), i)?);
                }
                let a = v[0];
                let checked = |r: Option<Interval>, k| r.ok_or((k, Vec::new()));
                match f {
                    Func::Sqrt => checked(a.sqrt(), DomainKind::SqrtOfNegative)?,
                    Func::Exp => a.exp(),
                    Func::Log => checked(a.ln(), DomainKind::LogOfNonPositive)?,
                    Func::Sin => a.sin(),
                    Func::Cos => a.cos(),
                    Func::Tan => checked(a.tan(), DomainKind::TanPole)?,
                    Func::Tanh => a.tanh(),
                    Func::Abs => a.abs(),
                    Func::Min => v[1..].iter().fold(a, |m, &b| m.min(b)),
                    Func::Max => v[1..].iter().fold(a, |m, &b| m.max(b)),
                }
            }
        })
    }
}

/// The span of the node at `path` in the spec's expression `e` (the tree an [`Expr`] was
/// lowered from; see [`Path`]).
pub fn span_at(e: &ast::Expr, path: &[usize]) -> Option<Span> {
    let Some((&i, rest)) = path.split_first() else {
        return Some(e.span);
    };
    let child = match &e.kind {
        ast::ExprKind::Neg(a) if i == 0 => a,
        ast::ExprKind::Binary(_, a, _) if i == 0 => a,
        ast::ExprKind::Binary(_, _, b) if i == 1 => b,
        ast::ExprKind::Call(_, args) => args.get(i)?,
        _ => return None,
    };
    span_at(child, rest)
}

/// An expression written as spec text, lowered over the named state variables (index = position)
/// and constants: for tests and tools that need one expression without a whole spec. Syntax
/// errors come back as the parser's error.
pub fn lower_text(src: &str, states: &[&str], constants: &[(&str, f64)]) -> Result<Value, Error> {
    let spec = crate::syntax::parse(&format!("const c = {src}"))?;
    // The text starts with `const c =`, so a successful parse begins with that statement.
    let Some(ast::StatementKind::Const(_, e)) = spec.statements.first().map(|s| &s.kind) else {
        unreachable!("a parsed `const` statement")
    };
    let constants: HashMap<String, f64> =
        constants.iter().map(|(n, v)| (n.to_string(), *v)).collect();
    let names: HashMap<String, usize> = states
        .iter()
        .enumerate()
        .map(|(i, n)| (n.to_string(), i))
        .collect();
    Scope {
        constants: &constants,
        states: &names,
        dimension: states.len(),
    }
    .lower(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax;

    fn lower(src: &str) -> Result<Value, Error> {
        lower_text(src, &["x", "y"], &[("k", 2.0)])
    }

    #[test]
    fn affine_forms_are_recognised() {
        let v = lower("-k*x + y/4 - 3*(x - 1)").unwrap();
        let a = v.affine.unwrap();
        assert_eq!(a.coef, vec![-5.0, 0.25]);
        assert_eq!(a.constant, 3.0);
        assert!(lower("x*y").unwrap().affine.is_none());
        assert!(lower("sin(x)").unwrap().affine.is_none());
        assert_eq!(
            lower("sqrt(k)^2").unwrap().as_constant(),
            Some(2.0000000000000004)
        );
    }

    #[test]
    fn nonlinear_values_evaluate() {
        let v = lower("x*y + sin(x) + max(x, y, 3)").unwrap();
        let expected = 2.0 * 3.0 + 2f64.sin() + 3.0;
        assert_eq!(v.expr.eval(&[2.0, 3.0]), expected);
    }

    #[test]
    fn non_finite_values_are_errors_at_the_smallest_span() {
        let e = lower("1 + 1/0").unwrap_err();
        assert!(matches!(e, Error::NonFinite { at, .. } if at.start == 14 && at.end == 17));
        assert!(matches!(lower("log(0 - 1)"), Err(Error::NonFinite { .. })));
        assert!(matches!(lower("1e999"), Err(Error::NonFinite { .. })));
        assert!(matches!(lower("x / 0"), Err(Error::NonFinite { .. })));
    }

    #[test]
    fn unknown_names_get_suggestions() {
        match lower("kk + 1") {
            Err(Error::UnknownName { suggestion, .. }) => {
                assert_eq!(suggestion.as_deref(), Some("k"))
            }
            other => panic!("{other:?}"),
        }
    }

    fn ast_of(src: &str) -> ast::Expr {
        let spec = syntax::parse(&format!("const c = {src}")).unwrap();
        let ast::StatementKind::Const(_, e) = &spec.statements[0].kind else {
            unreachable!()
        };
        e.clone()
    }

    #[test]
    fn box_evaluation_is_exact_where_floats_are() {
        let v = lower("x*y + 3*x - y/4 + max(x, y) + abs(x)").unwrap().expr;
        let b = [
            Interval::new(1.0, 2.0).unwrap(),
            Interval::new(-1.0, 4.0).unwrap(),
        ];
        let r = v.eval_box(&b).unwrap();
        // x·y ∈ [−2, 8], 3x ∈ [3, 6], −y/4 ∈ [−1, 0.25], max ∈ [1, 4], |x| ∈ [1, 2].
        assert_eq!((r.lo(), r.hi()), (2.0, 20.25));
        assert!(!v.is_constant() && v.depends_on(0) && v.depends_on(1));
        assert!(Expr::Const(1.0).is_constant());
        let p = lower("x^2 - 2*x^3").unwrap().expr;
        let r = p.eval_box(&[Interval::point(3.0), Interval::ZERO]).unwrap();
        assert_eq!(r, Interval::point(-45.0));
    }

    #[test]
    fn undefined_sub_expressions_are_named_by_path_and_span() {
        let src = "y + 2*log(x - 1) + sqrt(y)";
        let spec_expr = ast_of(src);
        let v = lower(src).unwrap().expr;
        let ok = [
            Interval::new(2.0, 3.0).unwrap(),
            Interval::new(0.0, 1.0).unwrap(),
        ];
        assert!(v.eval_box(&ok).is_ok());
        let bad = [
            Interval::new(0.5, 3.0).unwrap(),
            Interval::new(0.0, 1.0).unwrap(),
        ];
        let e = v.eval_box(&bad).unwrap_err();
        assert_eq!(e.kind, DomainKind::LogOfNonPositive);
        let span = span_at(&spec_expr, &e.path).unwrap();
        // Offsets into "const c = …".
        assert_eq!(
            &format!("const c = {src}")[span.start as usize..span.end as usize],
            "log(x - 1)"
        );
        assert!(matches!(v.at(&e.path), Some(Expr::Call(Func::Log, _))));
        let neg = [
            Interval::new(2.0, 3.0).unwrap(),
            Interval::new(-1.0, 1.0).unwrap(),
        ];
        let e = v.eval_box(&neg).unwrap_err();
        assert_eq!(e.kind, DomainKind::SqrtOfNegative);
        let span = span_at(&spec_expr, &e.path).unwrap();
        assert_eq!(
            &format!("const c = {src}")[span.start as usize..span.end as usize],
            "sqrt(y)"
        );
        let d = lower("1/(x - y) + tan(x) + (x - 3)^0.5").unwrap().expr;
        let kinds = |b: [(f64, f64); 2]| {
            let b = b.map(|(lo, hi)| Interval::new(lo, hi).unwrap());
            d.eval_box(&b).map_err(|e| e.kind)
        };
        assert_eq!(
            kinds([(1.0, 2.0), (1.5, 1.6)]),
            Err(DomainKind::DivisionByZero)
        );
        assert_eq!(kinds([(1.0, 2.0), (5.0, 6.0)]), Err(DomainKind::TanPole));
        assert_eq!(kinds([(0.0, 1.0), (5.0, 6.0)]), Err(DomainKind::PowDomain));
    }
}
