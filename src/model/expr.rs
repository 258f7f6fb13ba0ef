//! Expressions after name resolution: constants folded, state variables replaced by their
//! index. Every right-hand side is kept in this form (nonlinear modes are evaluated from it);
//! affine ones are also recognised as `A x + b` while lowering.

use crate::diag::{Error, Span};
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

    fn apply(self, args: &[f64]) -> f64 {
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
                if *op == BinOp::Div && cb == Some(0.0) {
                    return Err(Error::NonFinite {
                        at: e.span,
                        value: f64::INFINITY,
                    });
                }
                fold(
                    Expr::Binary(*op, Box::new(a.expr), Box::new(b.expr)),
                    affine,
                    e.span,
                )
            }
            ast::ExprKind::Call(f, args) => {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax;

    fn lower(src: &str) -> Result<Value, Error> {
        let spec = syntax::parse(&format!("const c = {src}")).unwrap();
        let ast::StatementKind::Const(_, e) = &spec.statements[0].kind else {
            unreachable!()
        };
        let constants = HashMap::from([("k".to_string(), 2.0)]);
        let states = HashMap::from([("x".to_string(), 0), ("y".to_string(), 1)]);
        Scope {
            constants: &constants,
            states: &states,
            dimension: 2,
        }
        .lower(e)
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
}
