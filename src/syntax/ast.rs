//! The abstract syntax tree of a spec: what was written, with byte spans, before any name is
//! resolved or any value computed. Nothing here knows pest.

use crate::diag::Span;

/// A name as written, with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A whole spec: its statements in source order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Spec {
    pub statements: Vec<Statement>,
}

/// One statement; `span` covers it from its keyword on.
#[derive(Clone, Debug, PartialEq)]
pub struct Statement {
    pub kind: StatementKind,
    pub span: Span,
    /// The span of the leading keyword (for "given twice" diagnostics).
    pub keyword: Span,
}

pub use crate::vocab::Semantics;

#[derive(Clone, Debug, PartialEq)]
pub enum StatementKind {
    System(Ident),
    Const(Ident, Expr),
    /// The state variables, each with its optional label (`state i_l "inductor current"`).
    State(Vec<Ident>, Vec<Option<String>>),
    /// `mode name(v, …) { … }`: the name, the inputs it ranges over (none for a plain mode),
    /// its body.
    Mode(Ident, Vec<Ident>, Vec<ModeItem>),
    Lyapunov(Lyapunov),
    /// `lyapunov none`: no certificate (the over-approximating abstraction on cells).
    NoCertificate,
    Sampling(Expr),
    Dwell(Expr),
    Precision(Vec<PrecisionItem>),
    Domain(BoxExpr),
    Safe(Vec<BoxExpr>),
    Avoid(Vec<BoxExpr>),
    Reach(Vec<BoxExpr>),
    /// `stay T`: reach T and stay in it for ever (reach-and-stay).
    Stay(Vec<BoxExpr>),
    /// `recur T`: visit T again and again (recurrence, Büchi).
    Recur(Vec<BoxExpr>),
    Semantics(Semantics),
    /// `disturbance [..] x …`: ẋ = f_p(x) + w(t), w(t) in the box, for every mode without a
    /// disturbance of its own.
    Disturbance(BoxExpr),
    /// `measurement error [z_1, …]`: the controller sees x̂ with |x̂_i − x_i| ≤ z_i.
    Measurement(Vector),
    /// `guarantee plant|lattice`: what the boxes mean.
    Guarantee(crate::vocab::Guarantee),
    /// `input v in [lo, hi] step s`: a control input on the grid lo, lo + s, … ≤ hi.
    Input(Input),
}

/// `input v in [lo, hi] step s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Input {
    pub name: Ident,
    pub lo: Expr,
    pub hi: Expr,
    /// The interval `[lo, hi]`.
    pub range: Span,
    pub step: Expr,
}

/// One line of a mode's body.
#[derive(Clone, Debug, PartialEq)]
pub enum ModeItem {
    /// `der x = expr`
    Der(Ident, Expr),
    /// `A = [[…]]`
    A(Matrix),
    /// `b = […]`
    B(Vector),
    /// `disturbance [..] x …`: this mode's disturbance box.
    Disturbance(BoxExpr),
}

/// `lyapunov common|multiple quadratic { … }` or `… auto`.
#[derive(Clone, Debug, PartialEq)]
pub struct Lyapunov {
    pub common: bool,
    /// `None` for `auto`: the span of the `auto` keyword.
    pub body: Result<Vec<CertItem>, Span>,
}

#[derive(Clone, Debug, PartialEq)]
pub enum CertItem {
    /// `M = …` (`mode: None`) or `M[p] = …`.
    M {
        mode: Option<Ident>,
        matrix: Matrix,
        span: Span,
    },
    /// `kappa = expr`: a claimed lower bound on κ.
    Kappa(Expr),
}

#[derive(Clone, Debug, PartialEq)]
pub struct PrecisionItem {
    /// `cells = [w_1, …]`: the widths of the cells of the over-approximating abstraction (then
    /// `epsilon` is false and `value` is `None`).
    pub cells: Option<Vector>,
    pub epsilon: bool,
    /// `None`: `epsilon auto` (ε searched for the fewest lattice points).
    pub value: Option<Expr>,
    pub span: Span,
}

/// A closed box `[a, b] x [c, d] …`.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxExpr {
    pub intervals: Vec<(Expr, Expr, Span)>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Matrix {
    pub rows: Vec<Vector>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Vector {
    pub entries: Vec<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    /// A literal, already converted (may be infinite for `1e999`; the model rejects that).
    Number(f64),
    Name(String),
    Neg(Box<Expr>),
    Binary(BinOp, Box<Expr>, Box<Expr>),
    Call(Ident, Vec<Expr>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}
