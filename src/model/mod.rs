//! Stage 2, model: `lower(&ast::Spec) -> System`.
//!
//! Constants are evaluated (in order: a constant may use those defined before it), names are
//! resolved, sizes are checked against the `state` declaration, affine modes are recognised as
//! `A x + b`. Every value keeps the span it came from so later stages can point into the spec.
//! This stage checks *form*; whether the numbers satisfy the theorems is `certify`'s job.
//! All independent errors are collected, not just the first — except after a duplicated name,
//! which makes everything that uses it ambiguous.

pub mod diff;
pub mod expr;
pub mod program;
pub mod tape;

use crate::diag::{Error, Span, plural};
use crate::syntax::ast::{self, Semantics, StatementKind};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

pub use expr::Expr;

/// A number from the spec and where it was written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    pub value: f64,
    pub span: Span,
}

/// A switched system with its certificate, parameters and specification, fully resolved.
#[derive(Clone, Debug)]
pub struct System {
    pub name: String,
    /// Where the spec declares its name (or starts); missing-statement errors point here.
    pub header: Span,
    pub states: Vec<StateVar>,
    pub modes: Vec<Mode>,
    pub certificate: Certificate,
    /// τs.
    pub sampling: Value,
    /// τd, if the spec asks for a dwell time.
    pub dwell: Option<Value>,
    pub precision: Precision,
    /// The domain C.
    pub domain: BoxSet,
    /// `safe` (defaults to the domain when absent).
    pub safe: Option<Vec<BoxSet>>,
    pub avoid: Vec<BoxSet>,
    /// The target of `reach`, `stay` or `recur` (which one: `problem`).
    pub reach: Option<Vec<BoxSet>>,
    /// The objective: safety without a target, else the target statement's.
    pub problem: Problem,
    pub semantics: Semantics,
    /// `measurement error [z_1, …]`: the controller sees x̂ with |x̂_i − x_i| ≤ z_i.
    pub measurement: Option<Measurement>,
    /// What the boxes mean (`guarantee`; the paper's lattice meaning by default).
    pub guarantee: crate::vocab::Guarantee,
    /// `precision cells = […]`: the cells of the abstraction without a certificate.
    pub cells: Option<Cells>,
    /// Where `semantics` and `guarantee` are written (the header where they are not).
    pub semantics_span: Span,
    pub guarantee_span: Span,
}

pub use crate::vocab::Problem;

/// `measurement error [z_1, …, z_n]`: per axis, the largest |x̂_i − x_i| between the state the
/// controller measures and the plant's (each z_i ≥ 0, finite).
#[derive(Clone, Debug)]
pub struct Measurement {
    pub z: Vec<f64>,
    pub span: Span,
}

impl System {
    pub fn dimension(&self) -> usize {
        self.states.len()
    }
}

#[derive(Clone, Debug)]
pub struct StateVar {
    pub name: String,
    pub span: Span,
    /// For people (axis titles in pictures): `state i_l "inductor current [p.u.]"`.
    pub label: Option<String>,
}

/// One mode p of the switched system.
#[derive(Clone, Debug)]
pub struct Mode {
    pub name: String,
    pub span: Span,
    pub dynamics: Dynamics,
    /// The box W of the additive disturbance, ẋ = f_p(x) + w(t) with w(t) ∈ W (measurable):
    /// the mode's own `disturbance`, else the spec's, else none.
    pub disturbance: Option<BoxSet>,
}

/// The right-hand side f_p.
#[derive(Clone, Debug)]
pub enum Dynamics {
    /// ẋ = A x + b.
    Affine { a: DMatrix<f64>, b: DVector<f64> },
    /// ẋ = f(x), one expression per state variable; `source` the right-hand sides as written
    /// (in state order, for diagnostics that point into them); `nonlinear` points at the first
    /// term that is not affine. A mode whose Jacobian is constant is lowered to `Affine`.
    Nonlinear {
        rhs: Vec<Expr>,
        source: Vec<ast::Expr>,
        nonlinear: Span,
    },
}

/// The δ-GAS Lyapunov certificate V(x,y) = √((x−y)ᵀM(x−y)).
#[derive(Clone, Debug)]
pub enum Certificate {
    /// The spec gives the matrices.
    Given {
        /// One matrix for a common certificate; one per mode (in mode order) for multiple ones.
        matrices: Vec<Matrix>,
        common: bool,
        /// A claimed lower bound on κ.
        kappa: Option<Value>,
        span: Span,
    },
    /// `auto`: the spec asks the compiler to find one.
    Auto { common: bool, span: Span },
    /// None (`lyapunov none`, or no `lyapunov` statement): the over-approximating abstraction
    /// on cells (`certify::cover`). `span`: the statement, or the spec's header.
    None { span: Span },
}

impl Certificate {
    /// Whether the spec gives no certificate (the abstraction on cells).
    pub fn is_none(&self) -> bool {
        matches!(self, Certificate::None { .. })
    }
}

/// A constant matrix with the span of every entry.
#[derive(Clone, Debug)]
pub struct Matrix {
    pub value: DMatrix<f64>,
    pub span: Span,
    /// Span of entry (i, j) at `entries[i * ncols + j]`.
    pub entries: Vec<Span>,
}

/// `precision`: ε, η, or both.
#[derive(Clone, Copy, Debug)]
pub struct Precision {
    pub epsilon: Option<Value>,
    pub eta: Option<Value>,
    /// `epsilon auto`, where written: without η, ε is searched for the fewest lattice points
    /// (`certify::epsilon`); with η, ε is the smallest the theorem allows, as without it.
    pub auto: Option<Span>,
    pub span: Span,
}

/// `precision cells = [w_1, …, w_n]`: per axis the width of a cell.
#[derive(Clone, Debug)]
pub struct Cells {
    pub widths: Vec<f64>,
    /// Each width's span.
    pub spans: Vec<Span>,
    pub span: Span,
}

/// A closed box ∏ [lo_i, hi_i].
#[derive(Clone, Debug)]
pub struct BoxSet {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub span: Span,
}

impl BoxSet {
    pub fn contains_box(&self, other: &BoxSet) -> bool {
        (0..self.lo.len()).all(|i| self.lo[i] <= other.lo[i] && other.hi[i] <= self.hi[i])
    }
    pub fn meets(&self, other: &BoxSet) -> bool {
        (0..self.lo.len()).all(|i| self.lo[i] <= other.hi[i] && other.lo[i] <= self.hi[i])
    }
}

/// Where a right-hand side must be defined for its constant Jacobian to be folded into `A x + b`:
/// every coordinate within ±10¹⁵⁰, far beyond any domain a spec can give a lattice for.
const FOLD_REACH: f64 = 1e150;

/// `A x + b` for right-hand sides whose Jacobian is constant (a mode is affine exactly then):
/// A the Jacobian, b = f(0), both only when their enclosures are single floats (exact), and f
/// defined everywhere within ±[`FOLD_REACH`] — proven by one interval evaluation over that
/// box, so that a term whose derivative folds to 0 but which is undefined somewhere (`0*sqrt(x)`,
/// `0*(1/(x - 0.3))`, `0*tan(10*x)`, issue 27) is not folded away; such a mode stays nonlinear,
/// and the region check reports where it is undefined. Otherwise `None`, and the mode stays
/// nonlinear.
fn constant_jacobian(rhs: &[Expr]) -> Option<(DMatrix<f64>, DVector<f64>)> {
    let n = rhs.len();
    let everywhere = vec![crate::numerics::interval::Interval::new(-FOLD_REACH, FOLD_REACH)?; n];
    if rhs.iter().any(|f| f.eval_box(&everywhere).is_err()) {
        return None;
    }
    let jac = diff::Jacobian::of(rhs);
    let a = jac.constant()?;
    let zero = vec![crate::numerics::interval::Interval::ZERO; n];
    let mut am = DMatrix::zeros(n, n);
    let mut b = DVector::zeros(n);
    for i in 0..n {
        for j in 0..n {
            let x = a.get(i, j);
            if !x.is_point() || !x.is_finite() {
                return None;
            }
            am[(i, j)] = x.lo() + 0.0;
        }
        let v = rhs[i].eval_box(&zero).ok()?;
        if !v.is_point() || !v.is_finite() {
            return None;
        }
        b[i] = v.lo() + 0.0;
    }
    Some((am, b))
}

/// Lowers a parsed spec. Returns every error found.
pub fn lower(spec: &ast::Spec) -> Result<System, Vec<Error>> {
    Lowering::default().run(spec)
}

#[derive(Default)]
struct Lowering {
    errors: Vec<Error>,
    constants: HashMap<String, f64>,
    /// Where each name was defined, for duplicate diagnostics.
    defined: HashMap<String, (Span, &'static str)>,
    states: HashMap<String, usize>,
    /// Constants whose definition failed: uses of them are not reported again.
    poisoned: std::collections::HashSet<String>,
    /// Every name declared in `state`, wherever the declaration is.
    declared_states: std::collections::HashSet<String>,
    /// The singular statements seen so far (`system`, `state`, `sampling`, …) and where.
    seen: HashMap<&'static str, Span>,
    /// The input grids (`input v in [lo, hi] step s`): their values and where declared.
    inputs: HashMap<String, (Vec<f64>, Span)>,
    /// `precision cells = […]`, where given.
    cells: Option<Cells>,
}

impl Lowering {
    fn scope<'a>(
        &'a self,
        with_states: bool,
        empty: &'a HashMap<String, usize>,
    ) -> expr::Scope<'a> {
        expr::Scope {
            constants: &self.constants,
            states: if with_states { &self.states } else { empty },
            dimension: self.states.len(),
        }
    }

    /// A constant expression (states not allowed), or `None` after recording the error.
    fn constant(&mut self, e: &ast::Expr) -> Option<Value> {
        let r = self.scope(false, &HashMap::new()).constant(e);
        match r {
            Ok(v) => Some(Value {
                value: v,
                span: e.span,
            }),
            Err(Error::UnknownName { name, at, .. }) if self.declared_states.contains(&name) => {
                self.errors.push(Error::NotConstant { at, name });
                None
            }
            Err(err) => {
                self.errors.push(err);
                None
            }
        }
    }

    fn positive(&mut self, e: &ast::Expr, what: &'static str) -> Option<Value> {
        let v = self.constant(e)?;
        if v.value > 0.0 {
            Some(v)
        } else {
            self.errors.push(Error::NotPositive {
                at: e.span,
                what,
                value: v.value,
            });
            None
        }
    }

    fn matrix(&mut self, m: &ast::Matrix, what: &str, rows: usize, cols: usize) -> Option<Matrix> {
        let found_cols = m.rows.first().map_or(0, |r| r.entries.len());
        for (i, r) in m.rows.iter().enumerate() {
            if r.entries.len() != found_cols {
                self.errors.push(Error::RaggedMatrix {
                    at: r.span,
                    row: i + 1,
                    expected: found_cols,
                    found: r.entries.len(),
                });
                return None;
            }
        }
        if m.rows.len() != rows || found_cols != cols {
            self.errors.push(Error::DimensionMismatch {
                at: m.span,
                what: what.to_string(),
                expected: format!("{rows}×{cols}"),
                found: format!("{}×{}", m.rows.len(), found_cols),
            });
            return None;
        }
        let mut value = DMatrix::zeros(rows, cols);
        let mut entries = Vec::with_capacity(rows * cols);
        let mut ok = true;
        for (i, r) in m.rows.iter().enumerate() {
            for (j, e) in r.entries.iter().enumerate() {
                entries.push(e.span);
                match self.constant(e) {
                    Some(v) => value[(i, j)] = v.value,
                    None => ok = false,
                }
            }
        }
        ok.then_some(Matrix {
            value,
            span: m.span,
            entries,
        })
    }

    fn vector(&mut self, v: &ast::Vector, what: &str, n: usize) -> Option<DVector<f64>> {
        if v.entries.len() != n {
            self.errors.push(Error::DimensionMismatch {
                at: v.span,
                what: what.to_string(),
                expected: plural(n, "entry", "entries"),
                found: plural(v.entries.len(), "entry", "entries"),
            });
            return None;
        }
        let mut out = DVector::zeros(n);
        let mut ok = true;
        for (i, e) in v.entries.iter().enumerate() {
            match self.constant(e) {
                Some(x) => out[i] = x.value,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    fn box_set(&mut self, b: &ast::BoxExpr, what: &str) -> Option<BoxSet> {
        let n = self.states.len();
        if b.intervals.len() != n {
            self.errors.push(Error::DimensionMismatch {
                at: b.span,
                what: format!("the {what} box"),
                expected: format!(
                    "{} (one per state variable)",
                    plural(n, "interval", "intervals")
                ),
                found: plural(b.intervals.len(), "interval", "intervals"),
            });
            return None;
        }
        let (mut lo, mut hi) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut ok = true;
        for (l, h, span) in &b.intervals {
            match (self.constant(l), self.constant(h)) {
                (Some(l), Some(h)) => {
                    if l.value > h.value {
                        self.errors.push(Error::InvertedInterval {
                            at: *span,
                            lo: l.value,
                            hi: h.value,
                        });
                        ok = false;
                    }
                    lo.push(l.value);
                    hi.push(h.value);
                }
                _ => ok = false,
            }
        }
        ok.then_some(BoxSet {
            lo,
            hi,
            span: b.span,
        })
    }

    fn define(&mut self, id: &ast::Ident, what: &'static str) -> bool {
        if id.name == "pi" {
            self.errors.push(Error::Duplicate {
                at: id.span,
                first: id.span,
                what,
                name: "pi (a built-in constant)".into(),
            });
            return false;
        }
        if let Some(&(first, first_what)) = self.defined.get(&id.name) {
            self.errors.push(Error::Duplicate {
                at: id.span,
                first,
                what: if first_what == what { what } else { "name" },
                name: id.name.clone(),
            });
            return false;
        }
        self.defined.insert(id.name.clone(), (id.span, what));
        true
    }

    /// Singular statements: the first one counts; a second is an error (and `false`).
    fn once(&mut self, key: &'static str, s: &ast::Statement) -> bool {
        if let Some(first) = self.seen.get(key) {
            self.errors.push(Error::Duplicate {
                at: s.keyword,
                first: *first,
                what: "statement",
                name: key.to_string(),
            });
            false
        } else {
            self.seen.insert(key, s.keyword);
            true
        }
    }

    /// The spec in three passes (names and sizes first, then modes, then the rest), the sets
    /// against the domain, and the `System` — or every independent error found.
    fn run(mut self, spec: &ast::Spec) -> Result<System, Vec<Error>> {
        // Pass 1, in source order: the system name, the states (sizes depend on them) and the
        // constants (each may use the constants before it). State names are collected first
        // so that a state used in a constant is reported as such, wherever it is declared.
        let mut name = None;
        let mut header = spec
            .statements
            .first()
            .map(|s| s.keyword)
            .unwrap_or_default();
        let mut state_list: Vec<StateVar> = Vec::new();
        for s in &spec.statements {
            if let StatementKind::State(ids, _) = &s.kind {
                self.declared_states
                    .extend(ids.iter().map(|id| id.name.clone()));
            }
        }
        for s in &spec.statements {
            match &s.kind {
                StatementKind::System(id) if self.once("system", s) => {
                    name = Some(id.name.clone());
                    header = id.span;
                }
                StatementKind::State(ids, labels) if self.once("state", s) => {
                    for (id, label) in ids.iter().zip(labels) {
                        if self.define(id, "state variable") {
                            self.states.insert(id.name.clone(), state_list.len());
                            state_list.push(StateVar {
                                name: id.name.clone(),
                                span: id.span,
                                label: label.clone(),
                            });
                        }
                    }
                }
                StatementKind::Input(input) => self.input(input),
                StatementKind::Const(id, e) => match self.constant(e) {
                    Some(v) => {
                        if self.define(id, "constant") {
                            self.constants.insert(id.name.clone(), v.value);
                        }
                    }
                    None => {
                        self.poisoned.insert(id.name.clone());
                    }
                },
                _ => {}
            }
        }
        // A name defined twice makes everything after it ambiguous: stop here.
        if self
            .errors
            .iter()
            .any(|e| matches!(e, Error::Duplicate { what, .. } if *what != "statement"))
        {
            return Err(self.errors);
        }
        let n = state_list.len();
        if n == 0 {
            self.errors.push(Error::Missing {
                at: header,
                what: "`state` declaration",
                example: "state x1, x2",
            });
            return Err(self.errors);
        }

        // Pass 2: modes (their names are needed by the certificate).
        let (modes, mode_index, mode_spans) = self.modes(spec, header);

        // Pass 3: everything else.
        let mut certificate = None;
        let mut sampling = None;
        let mut dwell = None;
        let mut precision = None;
        let mut domain = None;
        let (mut safe, mut avoid, mut reach) = (None, Vec::new(), None);
        let mut objective: Option<(Problem, Span)> = None;
        let mut semantics = Semantics::default();
        let mut measurement = None;
        let mut guarantee = crate::vocab::Guarantee::default();
        // Where `semantics` and `guarantee` are written, if they are.
        let mut statement_spans: (Option<Span>, Option<Span>) = (None, None);
        for s in &spec.statements {
            match &s.kind {
                StatementKind::Lyapunov(l) if self.once("lyapunov", s) => {
                    certificate = self.certificate(l, s.span, &modes, &mode_index, &mode_spans);
                }
                StatementKind::NoCertificate if self.once("lyapunov", s) => {
                    certificate = Some(Certificate::None { span: s.span });
                }
                StatementKind::Sampling(e) if self.once("sampling", s) => {
                    sampling = self.positive(e, "the sampling period τs");
                }
                StatementKind::Dwell(e) if self.once("dwell", s) => {
                    dwell = self.positive(e, "the dwell time τd");
                }
                StatementKind::Precision(items) if self.once("precision", s) => {
                    precision = self.precision(items, s.span);
                }
                StatementKind::Domain(b) if self.once("domain", s) => {
                    domain = self.box_set(b, "domain");
                }
                StatementKind::Safe(bs) if self.once("safe", s) => {
                    safe = bs.iter().map(|b| self.box_set(b, "safe")).collect();
                }
                StatementKind::Avoid(bs) if self.once("avoid", s) => {
                    avoid = bs.iter().filter_map(|b| self.box_set(b, "avoid")).collect();
                }
                StatementKind::Reach(bs) | StatementKind::Stay(bs) | StatementKind::Recur(bs) => {
                    let (kind, key) = match s.kind {
                        StatementKind::Reach(_) => (Problem::ReachAvoid, "reach"),
                        StatementKind::Stay(_) => (Problem::ReachStay, "stay"),
                        _ => (Problem::Recurrence, "recur"),
                    };
                    if !self.once(key, s) {
                        continue;
                    }
                    // One objective per spec: a second target statement of another kind.
                    if let Some((first, at)) = objective {
                        self.errors.push(Error::TwoObjectives {
                            at: s.keyword,
                            first: at,
                            kinds: (Problem::keyword(first), key),
                        });
                        continue;
                    }
                    objective = Some((kind, s.keyword));
                    reach = bs.iter().map(|b| self.box_set(b, key)).collect();
                }
                StatementKind::Semantics(k) if self.once("semantics", s) => {
                    semantics = *k;
                    statement_spans.0 = Some(s.span);
                }
                StatementKind::Measurement(v) if self.once("measurement error", s) => {
                    measurement = self.measurement(v);
                }
                StatementKind::Guarantee(g) if self.once("guarantee", s) => {
                    guarantee = *g;
                    statement_spans.1 = Some(s.span);
                }
                _ => {}
            }
        }
        let missing = |this: &mut Self, what, example| {
            this.errors.push(Error::Missing {
                at: header,
                what,
                example,
            })
        };
        // No certificate: the abstraction on cells (issue 31).
        if !self.seen.contains_key("lyapunov") {
            certificate = Some(Certificate::None { span: header });
        }
        if !self.seen.contains_key("sampling") {
            missing(&mut self, "sampling period", "sampling 0.5");
        }
        if !self.seen.contains_key("precision") {
            match certificate {
                Some(Certificate::None { .. }) => {
                    missing(&mut self, "precision", "precision cells = [0.1, 0.1]")
                }
                _ => missing(&mut self, "precision", "precision epsilon = 0.1"),
            }
        }
        if !self.seen.contains_key("domain") {
            missing(&mut self, "domain", "domain [0, 1] x [0, 1]");
        }

        // Sets against the domain.
        if let Some(d) = &domain {
            self.sets_in_domain(d, safe.as_deref(), reach.as_deref(), &avoid, objective);
        }

        // Uses of a constant whose definition failed were already explained by that failure.
        let poisoned = std::mem::take(&mut self.poisoned);
        self.errors
            .retain(|e| !matches!(e, Error::UnknownName { name, .. } if poisoned.contains(name)));
        if !self.errors.is_empty() {
            return Err(self.errors);
        }
        match (certificate, sampling, precision, domain) {
            (Some(certificate), Some(sampling), Some(precision), Some(domain)) => Ok(System {
                name: name.unwrap_or_else(|| "unnamed".into()),
                header,
                states: state_list,
                modes,
                certificate,
                sampling,
                dwell,
                precision,
                domain,
                safe,
                avoid,
                reach,
                problem: objective.map_or(Problem::Safety, |(p, _)| p),
                semantics,
                measurement,
                guarantee,
                cells: self.cells.take(),
                semantics_span: statement_spans.0.unwrap_or(header),
                guarantee_span: statement_spans.1.unwrap_or(header),
            }),
            // Each missing part has produced an error above; this is only reached without one if
            // a part failed silently, which would be a bug.
            _ => Err(vec![Error::Missing {
                at: header,
                what: "complete specification",
                example: "see docs/language.md",
            }]),
        }
    }

    /// Every mode, in source order, with its index by name and where each name was declared.
    #[allow(clippy::type_complexity)]
    fn modes(
        &mut self,
        spec: &ast::Spec,
        header: Span,
    ) -> (Vec<Mode>, HashMap<String, usize>, HashMap<String, Span>) {
        let mut modes: Vec<Mode> = Vec::new();
        let mut mode_index: HashMap<String, usize> = HashMap::new();
        let mut mode_spans: HashMap<String, Span> = HashMap::new();
        // The spec's disturbance, for every mode without one of its own.
        let mut global = None;
        for s in &spec.statements {
            if let StatementKind::Disturbance(b) = &s.kind
                && self.once("disturbance", s)
            {
                global = self.box_set(b, "disturbance");
            }
        }
        for s in &spec.statements {
            let StatementKind::Mode(id, params, items) = &s.kind else {
                continue;
            };
            if let Some(first) = mode_spans.get(&id.name) {
                self.errors.push(Error::Duplicate {
                    at: id.span,
                    first: *first,
                    what: "mode",
                    name: id.name.clone(),
                });
                continue;
            }
            mode_spans.insert(id.name.clone(), id.span);
            let own = self.mode_disturbance(items);
            // One mode per point of the inputs' grids (none: one mode), the inputs constants
            // within it; named `u[v=0.3,w=-0.6]`.
            let Some(points) = self.grid_points(params) else {
                continue;
            };
            for point in points {
                let name = if params.is_empty() {
                    id.name.clone()
                } else {
                    let values: Vec<String> = params
                        .iter()
                        .zip(&point)
                        .map(|(v, x)| format!("{}={}", v.name, crate::numfmt::num(*x)))
                        .collect();
                    format!("{}[{}]", id.name, values.join(","))
                };
                for (v, x) in params.iter().zip(&point) {
                    self.constants.insert(v.name.clone(), *x);
                }
                let dynamics = self.mode(id, items, s.span);
                for v in params {
                    self.constants.remove(&v.name);
                }
                let Some(dynamics) = dynamics else {
                    break; // the errors are the same for every point
                };
                mode_index.insert(name.clone(), modes.len());
                modes.push(Mode {
                    name,
                    span: id.span,
                    dynamics,
                    disturbance: own.clone().or_else(|| global.clone()),
                });
            }
        }
        if modes.len() > 255 {
            self.errors.push(Error::TooManyModes {
                at: modes[255].span,
                count: modes.len(),
            });
        }
        if mode_spans.is_empty() {
            self.errors.push(Error::Missing {
                at: header,
                what: "mode",
                example: "mode 1 { der x = -x + 1 }",
            });
        }
        (modes, mode_index, mode_spans)
    }

    /// `input v in [lo, hi] step s`: the grid lo + k·s (k = 0, 1, …) up to hi, where an end
    /// within 10⁻⁹ of a step of hi counts as reaching it (`[-1, 1] step 0.3` has 7 values, the
    /// last 0.8; `[0, 1] step 0.25` 5, the last 1).
    fn input(&mut self, input: &ast::Input) {
        let (lo, hi, step) = match (
            self.constant(&input.lo),
            self.constant(&input.hi),
            self.constant(&input.step),
        ) {
            (Some(a), Some(b), Some(c)) => (a.value, b.value, c.value),
            _ => {
                self.poisoned.insert(input.name.name.clone());
                return;
            }
        };
        let bad = |this: &mut Self, at, problem| {
            this.errors.push(Error::Input { at, problem });
            this.poisoned.insert(input.name.name.clone());
        };
        if !(step > 0.0 && step.is_finite()) {
            return bad(
                self,
                input.step.span,
                crate::diag::InputProblem::Step { step },
            );
        }
        if !(lo <= hi && lo.is_finite() && hi.is_finite()) {
            return bad(
                self,
                input.range,
                crate::diag::InputProblem::Range { lo, hi },
            );
        }
        let steps = ((hi - lo) / step * (1.0 + 1e-12) + 1e-9).floor();
        if steps + 1.0 > 255.0 {
            return bad(
                self,
                input.range,
                crate::diag::InputProblem::TooMany {
                    values: steps + 1.0,
                },
            );
        }
        let values: Vec<f64> = (0..=steps as u64)
            .map(|k| lo + k as f64 * step)
            .map(|x| if x.abs() < step * 1e-9 { 0.0 } else { x })
            .collect();
        let mut printed: Vec<String> = values.iter().map(|x| crate::numfmt::num(*x)).collect();
        printed.sort();
        printed.dedup();
        if printed.len() != values.len() {
            return bad(
                self,
                input.step.span,
                crate::diag::InputProblem::Names {
                    name: input.name.name.clone(),
                },
            );
        }
        if self.define(&input.name, "input") {
            self.inputs
                .insert(input.name.name.clone(), (values, input.name.span));
        }
    }

    /// The points of the grids of `params` (first parameter slowest), or `None` after an
    /// error (an unknown input, or one named twice).
    fn grid_points(&mut self, params: &[ast::Ident]) -> Option<Vec<Vec<f64>>> {
        let mut out = vec![Vec::new()];
        let mut seen = std::collections::HashSet::new();
        for v in params {
            if !seen.insert(v.name.clone()) {
                self.errors.push(Error::Input {
                    at: v.span,
                    problem: crate::diag::InputProblem::Twice {
                        name: v.name.clone(),
                    },
                });
                return None;
            }
            let Some((values, _)) = self.inputs.get(&v.name) else {
                if !self.poisoned.contains(&v.name) {
                    self.errors.push(Error::Input {
                        at: v.span,
                        problem: crate::diag::InputProblem::Unknown {
                            name: v.name.clone(),
                        },
                    });
                }
                return None;
            };
            out = out
                .iter()
                .flat_map(|p| {
                    values.iter().map(move |x| {
                        let mut q = p.clone();
                        q.push(*x);
                        q
                    })
                })
                .collect();
            if out.len() > 256 {
                break; // `TooManyModes` says so
            }
        }
        Some(out)
    }

    /// Safe and target boxes must lie in the domain, avoid boxes meet it.
    fn sets_in_domain(
        &mut self,
        d: &BoxSet,
        safe: Option<&[BoxSet]>,
        reach: Option<&[BoxSet]>,
        avoid: &[BoxSet],
        objective: Option<(Problem, Span)>,
    ) {
        let target = objective.map_or("reach", |(p, _)| p.keyword());
        for (what, boxes) in [("safe", safe), (target, reach)] {
            for b in boxes.unwrap_or_default() {
                if !d.contains_box(b) {
                    self.errors.push(Error::OutsideDomain {
                        at: b.span,
                        domain: d.span,
                        what,
                        disjoint: false,
                    });
                }
            }
        }
        for b in avoid {
            if !d.meets(b) {
                self.errors.push(Error::OutsideDomain {
                    at: b.span,
                    domain: d.span,
                    what: "avoid",
                    disjoint: true,
                });
            }
        }
    }

    /// `precision epsilon = …` and/or `eta = …`: each given at most once, each positive; `None`
    /// after an error (already reported).
    fn precision(&mut self, items: &[ast::PrecisionItem], span: Span) -> Option<Precision> {
        let mut p = Precision {
            epsilon: None,
            eta: None,
            auto: None,
            span,
        };
        for it in items {
            if let Some(v) = &it.cells {
                if let Some(first) = self.cells.as_ref().map(|c| c.span) {
                    self.errors.push(Error::Duplicate {
                        at: it.span,
                        first,
                        what: "precision parameter",
                        name: "cells".into(),
                    });
                    continue;
                }
                let widths = self.vector(v, "the cell widths", self.states.len())?;
                self.cells = Some(Cells {
                    widths: widths.iter().copied().collect(),
                    spans: v.entries.iter().map(|e| e.span).collect(),
                    span: it.span,
                });
                continue;
            }
            let Some(value) = &it.value else {
                // `epsilon auto`: once, and not beside `epsilon = …`.
                if let Some(first) = p.epsilon.map(|v| v.span).or(p.auto) {
                    self.errors.push(Error::Duplicate {
                        at: it.span,
                        first,
                        what: "precision parameter",
                        name: "epsilon".into(),
                    });
                } else {
                    p.auto = Some(it.span);
                }
                continue;
            };
            let slot = if it.epsilon {
                &mut p.epsilon
            } else {
                &mut p.eta
            };
            let earlier = match (slot.as_ref(), it.epsilon) {
                (Some(prev), _) => Some(prev.span),
                (None, true) => p.auto,
                (None, false) => None,
            };
            if let Some(first) = earlier {
                self.errors.push(Error::Duplicate {
                    at: it.span,
                    first,
                    what: "precision parameter",
                    name: if it.epsilon { "epsilon" } else { "eta" }.into(),
                });
                continue;
            }
            let what = if it.epsilon {
                "the precision ε"
            } else {
                "the lattice parameter η"
            };
            let v = self.positive(value, what);
            let slot = if it.epsilon {
                &mut p.epsilon
            } else {
                &mut p.eta
            };
            *slot = v.or(Some(Value {
                value: f64::NAN,
                span: value.span,
            }));
        }
        if p.epsilon.is_some_and(|v| v.value.is_nan()) || p.eta.is_some_and(|v| v.value.is_nan()) {
            return None; // already reported
        }
        Some(p)
    }

    /// A mode's own `disturbance` box (at most one per mode).
    fn mode_disturbance(&mut self, items: &[ast::ModeItem]) -> Option<BoxSet> {
        let mut first: Option<Span> = None;
        let mut found = None;
        for it in items {
            let ast::ModeItem::Disturbance(b) = it else {
                continue;
            };
            if let Some(first) = first {
                self.errors.push(Error::Duplicate {
                    at: b.span,
                    first,
                    what: "statement",
                    name: "disturbance".into(),
                });
                continue;
            }
            first = Some(b.span);
            found = self.box_set(b, "disturbance");
        }
        found
    }

    /// `measurement error [z_1, …]`: n finite bounds, none negative.
    fn measurement(&mut self, v: &ast::Vector) -> Option<Measurement> {
        let n = self.states.len();
        let z = self.vector(v, "the measurement error", n)?;
        let mut ok = true;
        for (i, e) in v.entries.iter().enumerate() {
            if z[i].is_nan() || z[i] < 0.0 {
                self.errors.push(Error::NegativeBound {
                    at: e.span,
                    what: "a measurement error bound",
                    value: z[i],
                });
                ok = false;
            }
        }
        ok.then(|| Measurement {
            z: z.iter().copied().collect(),
            span: v.span,
        })
    }

    fn mode(&mut self, id: &ast::Ident, items: &[ast::ModeItem], span: Span) -> Option<Dynamics> {
        let n = self.states.len();
        let mut ders: Vec<Option<&ast::Expr>> = vec![None; n];
        let mut der_spans: Vec<Span> = vec![Span::default(); n];
        let (mut a, mut b) = (None, None);
        let mut ok = true;
        for it in items {
            match it {
                ast::ModeItem::Der(x, e) => {
                    let Some(&i) = self.states.get(&x.name) else {
                        self.errors.push(Error::NotAState {
                            at: x.span,
                            name: x.name.clone(),
                        });
                        ok = false;
                        continue;
                    };
                    if ders[i].is_some() {
                        self.errors.push(Error::Duplicate {
                            at: x.span,
                            first: der_spans[i],
                            what: "equation for",
                            name: x.name.clone(),
                        });
                        ok = false;
                        continue;
                    }
                    ders[i] = Some(e);
                    der_spans[i] = x.span;
                }
                ast::ModeItem::A(m) => {
                    if let Some(first) = a {
                        let first: &ast::Matrix = first;
                        self.errors.push(Error::Duplicate {
                            at: m.span,
                            first: first.span,
                            what: "matrix",
                            name: "A".into(),
                        });
                        ok = false;
                    }
                    a = Some(m);
                }
                ast::ModeItem::B(v) => {
                    if let Some(first) = b {
                        let first: &ast::Vector = first;
                        self.errors.push(Error::Duplicate {
                            at: v.span,
                            first: first.span,
                            what: "vector",
                            name: "b".into(),
                        });
                        ok = false;
                    }
                    b = Some(v);
                }
                // Lowered by `mode_disturbance`.
                ast::ModeItem::Disturbance(_) => {}
            }
        }
        if !ok {
            return None;
        }
        let any_der = ders.iter().any(Option::is_some);
        if any_der && (a.is_some() || b.is_some()) || (a.is_none() && b.is_some()) {
            self.errors.push(Error::MixedDynamics {
                at: id.span,
                mode: id.name.clone(),
            });
            return None;
        }
        if let Some(m) = a {
            let a = self.matrix(m, &format!("A of mode `{}`", id.name), n, n);
            let b = match b {
                Some(v) => self.vector(v, &format!("b of mode `{}`", id.name), n),
                None => Some(DVector::zeros(n)),
            };
            return Some(Dynamics::Affine { a: a?.value, b: b? });
        }
        if !any_der {
            self.errors.push(Error::EmptyMode {
                at: span,
                mode: id.name.clone(),
            });
            return None;
        }
        let mut amat = DMatrix::zeros(n, n);
        let mut bvec = DVector::zeros(n);
        let mut rhs = Vec::with_capacity(n);
        let mut source = Vec::with_capacity(n);
        let mut nonlinear: Option<Span> = None;
        let empty = HashMap::new();
        for i in 0..n {
            let Some(e) = ders[i] else {
                let state = self
                    .states
                    .iter()
                    .find(|(_, j)| **j == i)
                    .map(|(k, _)| k.clone());
                self.errors.push(Error::MissingEquation {
                    at: id.span,
                    mode: id.name.clone(),
                    state: state.unwrap_or_default(),
                });
                ok = false;
                continue;
            };
            let scope = self.scope(true, &empty);
            match scope.lower(e) {
                Ok(v) => {
                    match &v.affine {
                        Some(f) => {
                            for j in 0..n {
                                amat[(i, j)] = f.coef[j];
                            }
                            bvec[i] = f.constant;
                        }
                        None => {
                            if nonlinear.is_none() {
                                nonlinear =
                                    Some(expr::first_nonlinear(e, &scope).unwrap_or(e.span));
                            }
                        }
                    }
                    rhs.push(v.expr);
                    source.push(e.clone());
                }
                Err(err) => {
                    self.errors.push(err);
                    ok = false;
                }
            }
        }
        if !ok {
            return None;
        }
        Some(match nonlinear {
            Some(at) => match constant_jacobian(&rhs) {
                Some((a, b)) => Dynamics::Affine { a, b },
                None => Dynamics::Nonlinear {
                    rhs,
                    source,
                    nonlinear: at,
                },
            },
            None => Dynamics::Affine { a: amat, b: bvec },
        })
    }

    fn certificate(
        &mut self,
        l: &ast::Lyapunov,
        span: Span,
        modes: &[Mode],
        mode_index: &HashMap<String, usize>,
        mode_spans: &HashMap<String, Span>,
    ) -> Option<Certificate> {
        let n = self.states.len();
        let items = match &l.body {
            Err(auto) => {
                return Some(Certificate::Auto {
                    common: l.common,
                    span: *auto,
                });
            }
            Ok(items) => items,
        };
        let mut kappa = None;
        let mut kappa_span: Option<Span> = None;
        let mut common_m: Option<Matrix> = None;
        let mut per_mode: Vec<Option<Matrix>> = vec![None; modes.len()];
        let mut per_mode_spans: HashMap<String, Span> = HashMap::new();
        let mut ok = true;
        for it in items {
            match it {
                ast::CertItem::Kappa(e) => {
                    if let Some(first) = kappa_span {
                        self.errors.push(Error::Duplicate {
                            at: e.span,
                            first,
                            what: "claim",
                            name: "kappa".into(),
                        });
                        ok = false;
                    }
                    kappa_span = Some(e.span);
                    kappa = self.positive(e, "the claimed κ");
                    ok &= kappa.is_some();
                }
                ast::CertItem::M { mode, matrix, span } => {
                    if mode.is_some() == l.common {
                        self.errors.push(Error::CertificateShape {
                            at: *span,
                            common: l.common,
                            modes: modes.len(),
                        });
                        ok = false;
                        continue;
                    }
                    match mode {
                        None => {
                            if common_m.is_some() {
                                self.errors.push(Error::Duplicate {
                                    at: *span,
                                    first: common_m.as_ref().map_or(*span, |m| m.span),
                                    what: "matrix",
                                    name: "M".into(),
                                });
                                ok = false;
                                continue;
                            }
                            common_m = self.matrix(matrix, "M", n, n);
                            ok &= common_m.is_some();
                        }
                        Some(p) => {
                            if let Some(first) = per_mode_spans.get(&p.name) {
                                self.errors.push(Error::Duplicate {
                                    at: p.span,
                                    first: *first,
                                    what: "certificate for mode",
                                    name: p.name.clone(),
                                });
                                ok = false;
                                continue;
                            }
                            per_mode_spans.insert(p.name.clone(), p.span);
                            let Some(&k) = mode_index.get(&p.name) else {
                                if !mode_spans.contains_key(&p.name) {
                                    self.errors.push(Error::UnknownMode {
                                        at: p.span,
                                        name: p.name.clone(),
                                    });
                                }
                                ok = false;
                                continue;
                            };
                            per_mode[k] = self.matrix(matrix, &format!("M[{}]", p.name), n, n);
                            ok &= per_mode[k].is_some();
                        }
                    }
                }
            }
        }
        if !ok {
            return None;
        }
        let matrices = if l.common {
            match common_m {
                Some(m) => vec![m],
                None => {
                    self.errors.push(Error::Missing {
                        at: span,
                        what: "matrix `M` in the certificate",
                        example: "M = [[…]]",
                    });
                    return None;
                }
            }
        } else {
            let mut out = Vec::with_capacity(modes.len());
            for (k, m) in per_mode.into_iter().enumerate() {
                match m {
                    Some(m) => out.push(m),
                    None => {
                        self.errors.push(Error::MissingModeCertificate {
                            at: span,
                            mode: modes[k].name.clone(),
                        });
                        ok = false;
                    }
                }
            }
            if !ok || out.is_empty() {
                return None;
            }
            out
        };
        Some(Certificate::Given {
            matrices,
            common: l.common,
            kappa,
            span,
        })
    }
}
