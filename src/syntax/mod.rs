//! Stage 1, syntax: `parse(&str) -> ast::Spec`.
//!
//! The grammar is `grammar/swc.pest`. *Invariant*: pest never leaves this folder; later stages
//! see only [`ast`]. Parse errors are turned into [`Error::Syntax`] with words a user knows
//! ("a name", "`mode`") instead of rule names.

pub mod ast;

use crate::diag::{Error, Span};
use ast::*;
use pest::Parser;
use pest::iterators::Pair;
use pest::pratt_parser::{Assoc, Op, PrattParser};
use std::sync::OnceLock;

#[derive(pest_derive::Parser)]
#[grammar = "../grammar/swc.pest"]
struct SwcParser;

/// Largest accepted spec, in bytes. Specs are small; the bound keeps every recursive stage's
/// depth bounded.
pub const MAX_SOURCE: usize = 1 << 20;
/// Deepest accepted nesting of brackets, and of operators in one expression tree.
pub const MAX_DEPTH: usize = 128;
/// Longest name of a system, state variable or mode, in bytes: the names go into every artifact
/// (C strings, whose portable limit is 4095 characters, CSV headers, file names of SCOTS's
/// per-mode files), and no engineer writes a longer one.
pub const MAX_NAME_BYTES: usize = 255;

/// Parses a spec. Never panics; every failure is an [`Error`] with a span.
pub fn parse(src: &str) -> Result<Spec, Error> {
    if src.len() > MAX_SOURCE {
        return Err(Error::Syntax {
            at: Span::new(MAX_SOURCE, MAX_SOURCE),
            expected: vec!["a spec of at most 1 MiB".into()],
            found: format!("{} bytes", src.len()),
            hint: None,
        });
    }
    check_nesting(src)?;
    let mut pairs = SwcParser::parse(Rule::spec, src).map_err(|e| syntax_error(src, e))?;
    let spec = pairs.next().expect("the spec rule always yields one pair");
    let mut statements = Vec::new();
    for p in spec.into_inner() {
        if p.as_rule() == Rule::EOI {
            break;
        }
        statements.push(statement(p)?);
    }
    Ok(Spec { statements })
}

/// Rejects deep bracket nesting before pest recurses into it.
fn check_nesting(src: &str) -> Result<(), Error> {
    let mut depth = 0usize;
    let mut in_comment = false;
    let bytes = src.as_bytes();
    for (i, &c) in bytes.iter().enumerate() {
        if in_comment {
            in_comment = c != b'\n';
            continue;
        }
        match c {
            b'/' if bytes.get(i + 1) == Some(&b'/') => in_comment = true,
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(Error::TooDeep {
                        at: Span::new(i, i + 1),
                        limit: MAX_DEPTH,
                    });
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

fn span_of(p: &Pair<Rule>) -> Span {
    let s = p.as_span();
    Span::new(s.start(), s.end())
}

/// What a rule is called in an error message.
fn describe_rule(r: Rule) -> Option<&'static str> {
    use Rule::*;
    Some(match r {
        kw_system => "`system`",
        kw_const => "`const`",
        kw_state => "`state`",
        kw_mode => "`mode`",
        kw_der => "`der`",
        kw_a => "`A`",
        kw_b => "`b`",
        kw_lyapunov => "`lyapunov`",
        kw_common => "`common`",
        kw_multiple => "`multiple`",
        kw_quadratic => "`quadratic`",
        kw_auto => "`auto`",
        kw_m => "`M`",
        kw_kappa => "`kappa`",
        kw_sampling => "`sampling`",
        kw_dwell => "`dwell`",
        kw_precision => "`precision`",
        kw_epsilon => "`epsilon`",
        kw_eta => "`eta`",
        kw_domain => "`domain`",
        kw_safe => "`safe`",
        kw_avoid => "`avoid`",
        kw_reach => "`reach`",
        kw_stay => "`stay`",
        kw_recur => "`recur`",
        kw_semantics => "`semantics`",
        kw_adversarial => "`adversarial`",
        kw_choice => "`choice`",
        kw_x => "`x`",
        kw_disturbance => "`disturbance`",
        kw_measurement => "`measurement`",
        kw_error => "`error`",
        kw_guarantee => "`guarantee`",
        kw_plant => "`plant`",
        kw_lattice => "`lattice`",
        kw_none => "`none`",
        kw_cells => "`cells`",
        kw_input => "`input`",
        kw_in => "`in`",
        kw_step => "`step`",
        mode_params => "`(`",
        input_decl => "an input `input v in [lo, hi] step s`",
        ident => "a name",
        state_var => "a state variable",
        // Not offered after every state variable ("expected a statement, … or a label" would
        // mislead more than help); an unterminated label is reported at its end.
        label | label_text => return None,
        mode_name => "a mode name",
        system_name => "a system name",
        number => "a number",
        expr | primary | neg | call => "an expression",
        add | sub | mul | div | pow => "an operator",
        interval => "an interval `[lo, hi]`",
        box_expr | box_union => "a box `[lo, hi] x …`",
        matrix => "a matrix `[[…], …]`",
        vector => "a vector `[…]`",
        precision_item => "`epsilon = …`, `eta = …`, `epsilon auto` or `cells = […]`",
        cert_body => "`{`",
        mode_body => "a `der`, `A`, `b` or `disturbance` line",
        EOI => "end of file",
        _ => return None,
    })
}

const STATEMENT_KEYWORDS: &[Rule] = &[
    Rule::kw_system,
    Rule::kw_const,
    Rule::kw_state,
    Rule::kw_mode,
    Rule::kw_lyapunov,
    Rule::kw_sampling,
    Rule::kw_dwell,
    Rule::kw_precision,
    Rule::kw_domain,
    Rule::kw_safe,
    Rule::kw_avoid,
    Rule::kw_reach,
    Rule::kw_stay,
    Rule::kw_recur,
    Rule::kw_semantics,
    Rule::kw_disturbance,
    Rule::kw_measurement,
    Rule::kw_guarantee,
    Rule::kw_input,
];

fn syntax_error(src: &str, e: pest::error::Error<Rule>) -> Error {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        let statements = positives
            .iter()
            .filter(|r| STATEMENT_KEYWORDS.contains(r))
            .count();
        if statements >= 4 {
            expected
                .push("a statement (`const`, `state`, `mode`, `lyapunov`, `sampling`, …)".into());
        }
        for r in positives {
            if statements >= 4 && STATEMENT_KEYWORDS.contains(r) {
                continue;
            }
            if let Some(w) = describe_rule(*r) {
                if !expected.iter().any(|x| x == w) {
                    expected.push(w.into());
                }
            }
        }
    }
    let rest = &src[pos.min(src.len())..];
    let token: String = if rest.is_empty() {
        String::new()
    } else {
        let first = rest.chars().next().unwrap_or(' ');
        if first.is_alphanumeric() || first == '_' || first == '.' {
            rest.chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == '.')
                .collect()
        } else {
            first.to_string()
        }
    };
    // A `"` the grammar did not take is a state variable's label left open (or a label where
    // none may be): say so rather than list statements.
    if token == "\"" {
        expected = vec!["a label closed by `\"` on the same line, after a state variable".into()];
    }
    let found = if token.is_empty() {
        "end of file".to_string()
    } else if token.trim().is_empty() {
        "white space".to_string()
    } else {
        format!("`{token}`")
    };
    // `x**2`: the power operator of other languages.
    if token == "*" && pos > 0 && src.as_bytes()[pos - 1] == b'*' {
        return Error::Syntax {
            at: Span::new(pos - 1, pos + 1),
            expected,
            found: "`**`".into(),
            hint: Some("the power operator is `^`: write `x^2`, not `x**2`"),
        };
    }
    Error::Syntax {
        at: Span::new(
            pos,
            pos + token.len().max(if rest.is_empty() { 0 } else { 1 }),
        ),
        expected,
        found,
        hint: None,
    }
}

fn ident(p: Pair<Rule>) -> Ident {
    Ident {
        name: p.as_str().to_string(),
        span: span_of(&p),
    }
}

/// A declared name (system, state variable, mode): at most [`MAX_NAME_BYTES`].
fn declared(p: Pair<Rule>) -> Result<Ident, Error> {
    let id = ident(p);
    if id.name.len() > MAX_NAME_BYTES {
        return Err(Error::NameTooLong {
            at: id.span,
            bytes: id.name.len(),
            limit: MAX_NAME_BYTES,
        });
    }
    Ok(id)
}

/// The pair's children, without the keyword tokens.
fn children(p: Pair<'_, Rule>) -> impl Iterator<Item = Pair<'_, Rule>> {
    p.into_inner()
        .filter(|c| !format!("{:?}", c.as_rule()).starts_with("kw_"))
}

fn statement(p: Pair<Rule>) -> Result<Statement, Error> {
    let span = span_of(&p);
    let keyword = p
        .clone()
        .into_inner()
        .next()
        .map(|k| span_of(&k))
        .unwrap_or(span);
    let rule = p.as_rule();
    let kind = match rule {
        Rule::system_decl => StatementKind::System(declared(children(p).next().unwrap())?),
        Rule::const_decl => {
            let mut c = children(p);
            let name = ident(c.next().unwrap());
            StatementKind::Const(name, expr(c.next().unwrap())?)
        }
        Rule::state_decl => {
            let (mut ids, mut labels) = (Vec::new(), Vec::new());
            for var in children(p) {
                let mut parts = var.into_inner();
                ids.push(declared(parts.next().unwrap())?);
                labels.push(parts.next().map(|l| {
                    l.into_inner()
                        .next()
                        .map_or(String::new(), |t| t.as_str().to_string())
                }));
            }
            StatementKind::State(ids, labels)
        }
        Rule::mode_decl => {
            let mut c = children(p).peekable();
            let name = declared(c.next().unwrap())?;
            let mut params = Vec::new();
            if c.peek().map(|x| x.as_rule()) == Some(Rule::mode_params) {
                for id in c.next().unwrap().into_inner() {
                    params.push(ident(id));
                }
            }
            let body = c.next().unwrap();
            let mut items = Vec::new();
            for it in body.into_inner() {
                items.push(match it.as_rule() {
                    Rule::der_eq => {
                        let mut c = children(it);
                        let x = ident(c.next().unwrap());
                        ModeItem::Der(x, expr(c.next().unwrap())?)
                    }
                    Rule::a_matrix => ModeItem::A(matrix(children(it).next().unwrap())?),
                    Rule::mode_disturbance => {
                        ModeItem::Disturbance(box_expr(children(it).next().unwrap())?)
                    }
                    _ => ModeItem::B(vector(children(it).next().unwrap())?),
                });
            }
            StatementKind::Mode(name, params, items)
        }
        Rule::lyapunov_decl => {
            let mut inner = p.into_inner();
            inner.next(); // `lyapunov`
            let kind = inner.next().unwrap();
            if kind.as_rule() == Rule::kw_none {
                return Ok(Statement {
                    kind: StatementKind::NoCertificate,
                    span,
                    keyword,
                });
            }
            let common = kind.into_inner().next().unwrap().as_rule() == Rule::kw_common;
            inner.next(); // `quadratic`
            let last = inner.next().unwrap();
            let body = if last.as_rule() == Rule::kw_auto {
                Err(span_of(&last))
            } else {
                let mut items = Vec::new();
                for it in last.into_inner() {
                    let it_span = span_of(&it);
                    match it.as_rule() {
                        Rule::cert_matrix => {
                            let mut mode = None;
                            let mut m = None;
                            for c in children(it) {
                                match c.as_rule() {
                                    Rule::mode_name => mode = Some(ident(c)),
                                    _ => m = Some(matrix(c)?),
                                }
                            }
                            items.push(CertItem::M {
                                mode,
                                matrix: m.unwrap(),
                                span: it_span,
                            });
                        }
                        _ => items.push(CertItem::Kappa(expr(children(it).next().unwrap())?)),
                    }
                }
                Ok(items)
            };
            StatementKind::Lyapunov(Lyapunov { common, body })
        }
        Rule::sampling_decl => StatementKind::Sampling(expr(children(p).next().unwrap())?),
        Rule::dwell_decl => StatementKind::Dwell(expr(children(p).next().unwrap())?),
        Rule::precision_decl => {
            let mut items = Vec::new();
            for it in children(p) {
                let it_span = span_of(&it);
                let mut c = it.into_inner();
                let first = c.next().unwrap().as_rule();
                let epsilon = first == Rule::kw_epsilon;
                let value = c.next().unwrap();
                if first == Rule::kw_cells {
                    items.push(PrecisionItem {
                        cells: Some(vector(value)?),
                        epsilon: false,
                        value: None,
                        span: it_span,
                    });
                    continue;
                }
                items.push(PrecisionItem {
                    cells: None,
                    epsilon,
                    value: match value.as_rule() {
                        Rule::kw_auto => None,
                        _ => Some(expr(value)?),
                    },
                    span: it_span,
                });
            }
            StatementKind::Precision(items)
        }
        Rule::domain_decl => StatementKind::Domain(box_expr(children(p).next().unwrap())?),
        Rule::disturbance_decl => {
            StatementKind::Disturbance(box_expr(children(p).next().unwrap())?)
        }
        Rule::input_decl => {
            let mut c = children(p);
            let name = ident(c.next().unwrap());
            let range = c.next().unwrap();
            let range_span = span_of(&range);
            let mut ends = range.into_inner();
            let lo = expr(ends.next().unwrap())?;
            let hi = expr(ends.next().unwrap())?;
            let step = expr(c.next().unwrap())?;
            StatementKind::Input(Input {
                name,
                lo,
                hi,
                range: range_span,
                step,
            })
        }
        Rule::measurement_decl => StatementKind::Measurement(vector(children(p).next().unwrap())?),
        Rule::safe_decl
        | Rule::avoid_decl
        | Rule::reach_decl
        | Rule::stay_decl
        | Rule::recur_decl => {
            let union = children(p).next().unwrap();
            let boxes = union
                .into_inner()
                .map(box_expr)
                .collect::<Result<Vec<_>, _>>()?;
            match rule {
                Rule::safe_decl => StatementKind::Safe(boxes),
                Rule::avoid_decl => StatementKind::Avoid(boxes),
                Rule::stay_decl => StatementKind::Stay(boxes),
                Rule::recur_decl => StatementKind::Recur(boxes),
                _ => StatementKind::Reach(boxes),
            }
        }
        Rule::guarantee_decl => {
            let mut inner = p.into_inner();
            inner.next();
            let which = inner.next().unwrap().as_rule();
            StatementKind::Guarantee(if which == Rule::kw_plant {
                crate::vocab::Guarantee::Plant
            } else {
                crate::vocab::Guarantee::Lattice
            })
        }
        Rule::semantics_decl => {
            let mut inner = p.into_inner();
            inner.next();
            let which = inner.next().unwrap().as_rule();
            StatementKind::Semantics(if which == Rule::kw_choice {
                Semantics::Choice
            } else {
                Semantics::Adversarial
            })
        }
        other => unreachable!("statement rule {other:?}"),
    };
    Ok(Statement {
        kind,
        span,
        keyword,
    })
}

fn box_expr(p: Pair<Rule>) -> Result<BoxExpr, Error> {
    let span = span_of(&p);
    let mut intervals = Vec::new();
    for iv in children(p) {
        let s = span_of(&iv);
        let mut c = iv.into_inner();
        let lo = expr(c.next().unwrap())?;
        let hi = expr(c.next().unwrap())?;
        intervals.push((lo, hi, s));
    }
    Ok(BoxExpr { intervals, span })
}

fn matrix(p: Pair<Rule>) -> Result<Matrix, Error> {
    let span = span_of(&p);
    let rows = p.into_inner().map(vector).collect::<Result<Vec<_>, _>>()?;
    Ok(Matrix { rows, span })
}

fn vector(p: Pair<Rule>) -> Result<Vector, Error> {
    let span = span_of(&p);
    let entries = p.into_inner().map(expr).collect::<Result<Vec<_>, _>>()?;
    Ok(Vector { entries, span })
}

fn pratt() -> &'static PrattParser<Rule> {
    static P: OnceLock<PrattParser<Rule>> = OnceLock::new();
    P.get_or_init(|| {
        PrattParser::new()
            .op(Op::infix(Rule::add, Assoc::Left) | Op::infix(Rule::sub, Assoc::Left))
            .op(Op::infix(Rule::mul, Assoc::Left) | Op::infix(Rule::div, Assoc::Left))
            .op(Op::prefix(Rule::neg))
            .op(Op::infix(Rule::pow, Assoc::Right))
    })
}

fn expr(p: Pair<Rule>) -> Result<Expr, Error> {
    let e = pratt()
        .map_primary(primary)
        .map_prefix(|op, rhs| {
            let rhs = rhs?;
            let span = span_of(&op).to(rhs.span);
            Ok(Expr {
                kind: ExprKind::Neg(Box::new(rhs)),
                span,
            })
        })
        .map_infix(|lhs, op, rhs| {
            let (lhs, rhs) = (lhs?, rhs?);
            let bop = match op.as_rule() {
                Rule::add => BinOp::Add,
                Rule::sub => BinOp::Sub,
                Rule::mul => BinOp::Mul,
                Rule::div => BinOp::Div,
                _ => BinOp::Pow,
            };
            let span = lhs.span.to(rhs.span);
            Ok(Expr {
                kind: ExprKind::Binary(bop, Box::new(lhs), Box::new(rhs)),
                span,
            })
        })
        .parse(p.into_inner())?;
    // Brackets are at most MAX_DEPTH deep here (`check_nesting`), so a deeper tree is a chain
    // of operators, which is named as such.
    let (levels, calls) = deepest(&e);
    if levels > MAX_DEPTH {
        return Err(Error::TooLongChain {
            at: e.span,
            limit: MAX_DEPTH,
            calls,
        });
    }
    Ok(e)
}

/// The depth of the expression tree, and the function calls on its deepest path (which say
/// whether it is deep by a chain of operators or by nested calls: the advice differs).
fn deepest(e: &Expr) -> (usize, usize) {
    let (d, c) = match &e.kind {
        ExprKind::Number(_) | ExprKind::Name(_) => (0, 0),
        ExprKind::Neg(a) => deepest(a),
        ExprKind::Binary(_, a, b) => deepest(a).max(deepest(b)),
        ExprKind::Call(_, args) => {
            let (d, c) = args.iter().map(deepest).max().unwrap_or((0, 0));
            (d, c + 1)
        }
    };
    (d + 1, c)
}

fn primary(p: Pair<Rule>) -> Result<Expr, Error> {
    let span = span_of(&p);
    let kind = match p.as_rule() {
        Rule::number => ExprKind::Number(p.as_str().parse::<f64>().unwrap_or(f64::NAN)),
        Rule::ident => ExprKind::Name(p.as_str().to_string()),
        Rule::call => {
            let mut c = p.into_inner();
            let f = ident(c.next().unwrap());
            let args = c.map(expr).collect::<Result<Vec<_>, _>>()?;
            ExprKind::Call(f, args)
        }
        Rule::expr => return expr(p),
        other => unreachable!("primary rule {other:?}"),
    };
    Ok(Expr { kind, span })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(src: &str) -> String {
        let spec = parse(&format!("const c = {src}")).unwrap();
        match &spec.statements[0].kind {
            StatementKind::Const(_, e) => show(e),
            _ => unreachable!(),
        }
    }

    fn show(e: &Expr) -> String {
        match &e.kind {
            ExprKind::Number(x) => format!("{x}"),
            ExprKind::Name(n) => n.clone(),
            ExprKind::Neg(a) => format!("(-{})", show(a)),
            ExprKind::Binary(op, a, b) => format!("({} {:?} {})", show(a), op, show(b)),
            ExprKind::Call(f, args) => format!(
                "{}({})",
                f.name,
                args.iter().map(show).collect::<Vec<_>>().join(",")
            ),
        }
    }

    #[test]
    fn precedence() {
        assert_eq!(value("1 + 2 * 3"), "(1 Add (2 Mul 3))");
        assert_eq!(value("-2^2"), "(-(2 Pow 2))");
        assert_eq!(value("2^3^2"), "(2 Pow (3 Pow 2))");
        assert_eq!(value("2^-1"), "(2 Pow (-1))");
        assert_eq!(value("1 - 2 - 3"), "((1 Sub 2) Sub 3)");
        assert_eq!(value("a / b / c"), "((a Div b) Div c)");
        assert_eq!(value("max(1, sqrt(2))"), "max(1,sqrt(2))");
        assert_eq!(value("1.5e-3"), "0.0015");
    }

    #[test]
    fn keywords_are_whole_words() {
        // `modes` is a name, `x` is a name outside boxes.
        assert!(parse("const modes = 1").is_ok());
        assert!(parse("state x, y\ndomain [0, 1] x [0, 1]").is_ok());
        assert!(parse("const mode = 1").is_err());
    }

    #[test]
    fn errors_have_spans() {
        let e = parse("state x\nmode 1 { der x = 1 + }").unwrap_err();
        let Error::Syntax { at, .. } = e else {
            panic!("{e:?}")
        };
        assert_eq!(at.start, 29); // the `}` after the dangling `+`
    }

    #[test]
    fn deep_nesting_is_an_error() {
        let src = format!("const a = {}1{}", "(".repeat(200), ")".repeat(200));
        assert!(matches!(parse(&src), Err(Error::TooDeep { .. })));
        let src = format!("const a = 1{}", "^1".repeat(300));
        assert!(matches!(parse(&src), Err(Error::TooLongChain { .. })));
        // A flat sum of 129 terms is a chain, not brackets: named as such (it was "nested").
        let src = format!("const a = 1{}", " + 1".repeat(128));
        assert!(matches!(parse(&src), Err(Error::TooLongChain { .. })));
        let src = format!("const a = 1{}", " + 1".repeat(127));
        assert!(parse(&src).is_ok());
        // 70 nested `sqrt(1 + …)`: 70 brackets, 140 levels, deep by its calls, named so (the
        // innermost part past the limit is reported: 64 calls, 128 levels and one more).
        let src = format!("const a = {}1{}", "sqrt(1 + ".repeat(70), ")".repeat(70));
        assert!(matches!(
            parse(&src),
            Err(Error::TooLongChain { calls: 64, .. })
        ));
    }
}
