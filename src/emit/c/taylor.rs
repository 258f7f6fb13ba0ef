//! Nonlinear modes in C: each mode's Taylor tape as data, and the C interpreter that runs it
//! operation for operation as `numerics::taylor` does in Rust.

use super::*;

/// The tapes of the nonlinear modes ([`crate::numerics::taylor::Tape`]), their step counts and the
/// integrator that runs them, operation for operation as `Tape::coefficients` and
/// `TaylorFlow::step` do for `f64` (so the posts, and the decisions, are the same bits).
pub(super) fn taylor_tables(w: &mut String, c: &Certified, names: &[String]) {
    let flows: Vec<Option<&crate::numerics::taylor::TaylorFlow>> = c
        .modes
        .iter()
        .map(|m| m.nonlinear().map(|nl| &nl.flow))
        .collect();
    let max = |f: &dyn Fn(&crate::numerics::taylor::TaylorFlow) -> usize| {
        flows
            .iter()
            .flatten()
            .map(|t| f(t))
            .max()
            .unwrap_or(1)
            .max(1)
    };
    let _ = writeln!(w, "#define SWC_TAYLOR_SLOTS {}", max(&|t| t.tape.slots()));
    let _ = writeln!(w, "#define SWC_TAYLOR_LEN {}", max(&|t| t.tape.len()));
    let _ = writeln!(w, "#define SWC_TAYLOR_ORDER {}", max(&|t| t.order));
    w.push_str(TAYLOR_OPS);
    for (p, f) in flows.iter().enumerate() {
        let Some(f) = f else { continue };
        let _ = writeln!(
            w,
            "static const struct swc_instr swc_tape_{p}[{}] = {{ /* {} */",
            f.tape.len().max(1),
            comment(&names[p])
        );
        for (name, out, a, b, k) in f.tape.instructions() {
            let _ = writeln!(
                w,
                "    {{SWC_OP_{}, {out}, {a}, {b}, {}}},",
                name.to_uppercase(),
                float(k)
            );
        }
        if f.tape.is_empty() {
            let _ = writeln!(w, "    {{SWC_OP_CONST, 0, 0, 0, 0.0}},");
        }
        let _ = writeln!(w, "}};");
    }
    let list = |f: &dyn Fn(usize, &crate::numerics::taylor::TaylorFlow) -> String, none: &str| {
        flows
            .iter()
            .enumerate()
            .map(|(p, t)| t.map_or(none.to_string(), |t| f(p, t)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        w,
        "static const struct swc_instr *const swc_tapes[SWC_MODES] = {{{}}};",
        list(&|p, _| format!("swc_tape_{p}"), "NULL")
    );
    let _ = writeln!(
        w,
        "static const int swc_tape_len[SWC_MODES] = {{{}}};",
        list(&|_, t| t.tape.len().to_string(), "0")
    );
    let _ = writeln!(
        w,
        "static const int swc_tape_slots[SWC_MODES] = {{{}}};",
        list(&|_, t| t.tape.slots().to_string(), "0")
    );
    let _ = writeln!(
        w,
        "static const int swc_order[SWC_MODES] = {{{}}};",
        list(&|_, t| t.order.to_string(), "0")
    );
    let _ = writeln!(
        w,
        "static const int swc_steps_per_period[SWC_MODES] = {{{}}};",
        list(&|_, t| t.steps.to_string(), "0")
    );
    let _ = writeln!(
        w,
        "static const double swc_hstep[SWC_MODES] = {{{}}};",
        list(&|_, t| float(t.h), "0.0")
    );
    let n = c.system.dimension();
    let rhs = flows
        .iter()
        .map(|t| match t {
            Some(t) => format!(
                "{{{}}}",
                t.tape
                    .rhs_slots()
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => format!("{{{}}}", vec!["0"; n].join(", ")),
        })
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        w,
        "static const int swc_rhs[SWC_MODES][SWC_DIM] = {{{rhs}}};\n"
    );
    w.push_str(TAYLOR_STEP);
}

/// How `swc_flow` starts; with nonlinear modes it first hands them to the Taylor integrator.
pub(super) const FLOW_ENTRY: &str =
    "static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])\n{\n    int i, j;\n";
pub(super) const FLOW_ENTRY_TAYLOR: &str = "static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])\n{\n    int i, j;\n    if (swc_tapes[p] != NULL) {\n        swc_taylor_flow(p, x, out);\n        return;\n    }\n";

pub(super) const TAYLOR_OPS: &str = r#"
/* Nonlinear modes: each right-hand side as a tape of operations on slots (the state in slots
   0..SWC_DIM-1), evaluated in Taylor-mode arithmetic as swc does (src/numerics/taylor.rs). */
enum {
    SWC_OP_CONST, SWC_OP_NEG, SWC_OP_ADD, SWC_OP_SUB, SWC_OP_MUL, SWC_OP_SCALE, SWC_OP_DIV,
    SWC_OP_DIVCONST, SWC_OP_EXP, SWC_OP_LOG, SWC_OP_SINCOS, SWC_OP_TAN, SWC_OP_TANH, SWC_OP_SQRT,
    SWC_OP_POWREAL, SWC_OP_ABS, SWC_OP_MIN, SWC_OP_MAX
};
/* out = op(a, b) with the constant c; for SINCOS, TAN and TANH, b is the second series (cos a,
   1 + tan^2 a, 1 - tanh^2 a). */
struct swc_instr {
    int op, out, a, b;
    double c;
};
"#;

pub(super) const TAYLOR_STEP: &str = r#"/* One step of the Taylor integrator of mode p from y, in place: the coefficients x_[0..K] of the
   solution through y (x_[k+1] = f(x)_[k] / (k+1), each operation by its recurrence), then
   sum_k x_[k] h^k by Horner. Every operation in the order swc performs it. */
static void swc_taylor_step(int p, double y[SWC_DIM])
{
    double c[SWC_TAYLOR_SLOTS * (SWC_TAYLOR_ORDER + 1)];
    unsigned char choice[SWC_TAYLOR_LEN];
    const struct swc_instr *tape = swc_tapes[p];
    int len = swc_tape_len[p], slots = swc_tape_slots[p], K = swc_order[p];
    int W = K + 1;
    int s, k, ix, i, j;
    for (s = 0; s < slots * W; s++) {
        c[s] = 0.0;
    }
    for (ix = 0; ix < len; ix++) {
        choice[ix] = 0;
    }
    for (i = 0; i < SWC_DIM; i++) {
        c[i * W] = y[i];
    }
    for (k = 0; k <= K; k++) {
        for (ix = 0; ix < len; ix++) {
            const struct swc_instr *in = &tape[ix];
            int o = in->out * W, a = in->a * W, b = in->b * W;
            double v = 0.0, acc = 0.0, t = 0.0, u = 0.0;
            switch (in->op) {
            case SWC_OP_CONST:
                v = k == 0 ? in->c : 0.0;
                break;
            case SWC_OP_NEG:
                v = -c[a + k];
                break;
            case SWC_OP_ADD:
                v = c[a + k] + c[b + k];
                break;
            case SWC_OP_SUB:
                v = c[a + k] - c[b + k];
                break;
            case SWC_OP_SCALE:
                v = c[a + k] * in->c;
                break;
            case SWC_OP_DIVCONST:
                v = c[a + k] / in->c;
                break;
            case SWC_OP_MUL:
                acc = c[a] * c[b + k];
                for (j = 1; j <= k; j++) {
                    t = c[a + j] * c[b + k - j];
                    acc = acc + t;
                }
                v = acc;
                break;
            case SWC_OP_DIV:
                acc = c[a + k];
                for (j = 0; j < k; j++) {
                    t = c[o + j] * c[b + k - j];
                    acc = acc - t;
                }
                v = acc / c[b];
                break;
            case SWC_OP_EXP:
                if (k == 0) {
                    v = exp(c[a]);
                    break;
                }
                for (j = 1; j <= k; j++) {
                    t = c[a + j] * c[o + k - j];
                    t = t * (double)j;
                    acc = acc + t;
                }
                v = acc / (double)k;
                break;
            case SWC_OP_LOG:
                if (k == 0) {
                    v = log(c[a]);
                    break;
                }
                for (j = 1; j < k; j++) {
                    t = c[o + j] * c[a + k - j];
                    t = t * (double)j;
                    acc = acc + t;
                }
                t = acc / (double)k;
                t = c[a + k] - t;
                v = t / c[a];
                break;
            case SWC_OP_SINCOS:
                if (k == 0) {
                    c[b] = cos(c[a]);
                    v = sin(c[a]);
                    break;
                }
                /* acc: the sin series, u: the cos series */
                for (j = 1; j <= k; j++) {
                    double ja = c[a + j] * (double)j;
                    t = ja * c[b + k - j];
                    acc = acc + t;
                    t = ja * c[o + k - j];
                    u = u + t;
                }
                t = u / (double)k;
                c[b + k] = -t;
                v = acc / (double)k;
                break;
            case SWC_OP_TAN:
            case SWC_OP_TANH:
                if (k == 0) {
                    t = in->op == SWC_OP_TANH ? tanh(c[a]) : tan(c[a]);
                } else {
                    for (j = 1; j <= k; j++) {
                        u = c[a + j] * (double)j;
                        u = u * c[b + k - j];
                        acc = acc + u;
                    }
                    t = acc / (double)k;
                }
                c[o + k] = t;
                acc = c[o] * c[o + k];
                for (j = 1; j <= k; j++) {
                    u = c[o + j] * c[o + k - j];
                    acc = acc + u;
                }
                if (k == 0) {
                    c[b] = in->op == SWC_OP_TANH ? 1.0 - acc : 1.0 + acc;
                } else {
                    c[b + k] = in->op == SWC_OP_TANH ? -acc : acc;
                }
                v = t;
                break;
            case SWC_OP_SQRT:
                if (k == 0) {
                    v = sqrt(c[a]);
                    break;
                }
                acc = c[a + k];
                for (j = 1; j < k; j++) {
                    t = c[o + j] * c[o + k - j];
                    acc = acc - t;
                }
                t = c[o] * 2.0;
                v = acc / t;
                break;
            case SWC_OP_POWREAL:
                if (k == 0) {
                    v = pow(c[a], in->c);
                    break;
                }
                for (j = 0; j < k; j++) {
                    double coef = in->c * (double)(k - j);
                    coef = coef - (double)j;
                    t = c[a + k - j] * c[o + j];
                    t = t * coef;
                    acc = acc + t;
                }
                t = c[a] * (double)k;
                v = acc / t;
                break;
            case SWC_OP_ABS:
                if (k == 0) {
                    choice[ix] = c[a] >= 0.0;
                }
                v = choice[ix] ? c[a + k] : -c[a + k];
                break;
            case SWC_OP_MIN:
            case SWC_OP_MAX:
                if (k == 0) {
                    t = c[a] - c[b];
                    choice[ix] = t >= 0.0; /* a >= b */
                }
                v = ((choice[ix] != 0) == (in->op == SWC_OP_MAX)) ? c[a + k] : c[b + k];
                break;
            default:
                break;
            }
            c[o + k] = v;
        }
        if (k < K) {
            for (i = 0; i < SWC_DIM; i++) {
                c[i * W + k + 1] = c[swc_rhs[p][i] * W + k] / (double)(k + 1);
            }
        }
    }
    for (i = 0; i < SWC_DIM; i++) {
        double acc = c[i * W + K];
        for (j = K - 1; j >= 0; j--) {
            double t = acc * swc_hstep[p];
            acc = t + c[i * W + j];
        }
        y[i] = acc;
    }
}

/* One sampling period of a nonlinear mode: swc_steps_per_period[p] Taylor steps. */
static void swc_taylor_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])
{
    int i, s;
    for (i = 0; i < SWC_DIM; i++) {
        out[i] = x[i];
    }
    for (s = 0; s < swc_steps_per_period[p]; s++) {
        swc_taylor_step(p, out);
    }
}

"#;
