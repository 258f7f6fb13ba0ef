//! A self-contained C99 controller: [`emit`] writes a header and a source file that embed the
//! synthesized controller as a bit-packed table, the lattice and every mode's one-period flow
//! Φ_p, ψ_p, and implement the closed loop of [`crate::closed_loop::simulate`] (the tracking refinement with
//! [`Policy::Lazy`](crate::closed_loop::simulate::Policy::Lazy)) on the embedded side, decision for decision.
//!
//! # What the C code holds
//!
//! - `swc_table`: the allowed-mode sets, m bits per symbolic state with no padding between
//!   states, in the numbering of [`Controller`] (the flat lattice index q without dwell time,
//!   `(p·N + i)·P + q` with it); the bit of (state s, mode p) is bit b = s·m + p of the stream,
//!   bit b % 8 of byte b / 8 — the same stream as ctrl.bin's `allowed` (`emit::bin`). Its size is
//!   `SWC_TABLE_BYTES`, also stated in a comment.
//! - the lattice (lowest and highest index per axis, spacing h, η, ε) and Φ_p, ψ_p, printed with
//!   Rust's shortest round-trip formatting, so the C doubles are bit-identical to the Rust ones.
//! - for a nonlinear mode, instead of Φ_p, ψ_p (zeros there), its Taylor tape
//!   ([`crate::numerics::taylor::Tape::instructions`]) with the degree, steps and step size, and
//!   `swc_taylor_step`, which runs the recurrences of `Tape::coefficients` and the Horner sum of
//!   `TaylorFlow::step` operation for operation (each product its own statement, libm's exp, log,
//!   sin, cos, tan, tanh, pow, sqrt as in Rust), so the posts are the same bits.
//!
//! # The loop, and why the C code decides exactly as `simulate` does
//!
//! `simulate` moves the symbolic state, after applying mode p at (q, …), to the winning successor
//! of (q, p) nearest the plant's *next* state x'. A controller only knows x' at its next call, so
//! `swc_step(x)` is (1) unless it is the first call after `swc_init`, advance the symbolic state
//! to the winning successor of the previous (q, p) nearest the measurement x; (2) choose the
//! mode lazily at the (new) symbolic state; (3) remember it and return it. Step (1) repeats
//! `simulate`'s arithmetic operation by operation: post = Φq + ψ summed as
//! [`AffineFlow::apply`](crate::numerics::flow::AffineFlow::apply) does (ψ_i, then + Φ_ij·q_j in j order),
//! the candidate box `ceil((y − η)/h − 1e-9) ..= floor((y + η)/h + 1e-9)` (clipped to the
//! lattice, which only drops candidates `simulate` rejects), the odometer order (first axis
//! fastest), squared distances summed from the first axis, `≤ η²`, and the strict `<` that keeps
//! the first of equally near candidates. Every product is a statement of its own, so a C compiler
//! may not contract it into a fused multiply-add (ISO C allows contraction only within one
//! expression), and pragmas turn contraction off for clang and GCC (whose GNU modes contract
//! across statements); the source also refuses (`#error`) a target evaluating doubles in excess
//! precision (`FLT_EVAL_METHOD` 1, 2 or above 64), where the decisions could differ. The lattice
//! point nearest x₀ is `round(x₀ⱼ / h)` per axis (halves away from zero, as Rust's `f64::round`).
//!
//! With a target the source also holds `swc_steps`, the steps to the goal of every symbolic
//! state (the smallest unsigned type that fits; its maximum marks a losing state): step (1) then
//! moves only to successors with strictly fewer steps, as `simulate` does. Reach-avoid: once
//! the symbolic state is in the target (0 steps) `swc_step` returns `SWC_REACHED`: the
//! objective is met, and no further mode is given. Reach-and-stay: at 0 steps (the target's
//! invariant part) only successors with 0 steps are candidates, and it goes on for ever;
//! recurrence: at 0 steps (a visit) every winning successor is.
//!
//! Errors are negative `SWC_ERR_…` codes (documented in the header); on an error the state is
//! left unchanged. Nothing is allocated, and every table index is checked (the state struct is
//! validated on entry, so even a corrupted one cannot make the code read out of bounds).

use std::fmt::Write as _;

use crate::certify::Certified;
use crate::closed_loop::controller::{Controller, Problem, UNREACHABLE};
use crate::closed_loop::tree::Trees;

/// The header (`.h`) and the source (`.c`) of a C99 controller for `ctl`, whose dynamics and
/// lattice come from `c`. The source includes the header as `#include "header_name"`
/// (characters that cannot appear there — `"`, `\`, control characters — become `_`).
pub fn emit(c: &Certified, ctl: &Controller, header_name: &str) -> (String, String) {
    emit_with(c, ctl, None, header_name)
}

/// [`emit`], with the decision trees of `ctl` (`crate::closed_loop::tree`) in place of the table when given:
/// the same interface and the same closed loop, with `swc_allowed` and `swc_winning` answered
/// by walking the trees (the controller [`Trees::controller`] defines).
pub fn emit_with(
    c: &Certified,
    ctl: &Controller,
    trees: Option<&Trees>,
    header_name: &str,
) -> (String, String) {
    let g = Gen::new(c, ctl, trees, header_name);
    (g.header(), g.source())
}

/// Everything both files need, computed once.
struct Gen<'a> {
    c: &'a Certified,
    ctl: &'a Controller,
    include: String,
    guard: String,
    n: usize,
    m: usize,
    /// N with dwell time, else `None`.
    dwell: Option<u64>,
    points: u64,
    states: u64,
    table: Vec<u8>,
    /// The decision trees, in place of the table.
    trees: Option<&'a Trees>,
    /// Reach-avoid: the C type of `swc_steps` and its value for a losing state.
    steps_type: Option<(&'static str, u64)>,
}

impl<'a> Gen<'a> {
    fn new(
        c: &'a Certified,
        ctl: &'a Controller,
        trees: Option<&'a Trees>,
        header_name: &str,
    ) -> Gen<'a> {
        let include: String = header_name
            .chars()
            .map(|ch| {
                if ch == '"' || ch == '\\' || ch.is_control() {
                    '_'
                } else {
                    ch
                }
            })
            .collect();
        let mut guard = String::from("SWC_");
        for ch in include.chars() {
            guard.push(if ch.is_ascii_alphanumeric() {
                ch.to_ascii_uppercase()
            } else {
                '_'
            });
        }
        guard.push_str("_INCLUDED");
        let m = ctl.modes();
        let states = ctl.states();
        let bits = if trees.is_some() {
            0
        } else {
            states as u64 * m as u64
        };
        let mut table = vec![0u8; bits.div_ceil(8) as usize];
        for s in (0..states).take_while(|_| trees.is_none()) {
            for p in 0..m {
                if ctl.is_allowed(s, p) {
                    let b = s as u64 * m as u64 + p as u64;
                    table[(b / 8) as usize] |= 1 << (b % 8);
                }
            }
        }
        Gen {
            c,
            ctl,
            include,
            guard,
            n: ctl.dimension(),
            m,
            dwell: ctl.dwell_steps.map(u64::from),
            points: ctl.points() as u64,
            states: states as u64,
            table,
            trees,
            steps_type: ctl.steps.as_ref().map(|st| {
                let max = st
                    .iter()
                    .filter(|&&k| k != UNREACHABLE)
                    .max()
                    .copied()
                    .unwrap_or(0) as u64;
                if max < u8::MAX as u64 {
                    ("uint8_t", u8::MAX as u64)
                } else if max < u16::MAX as u64 {
                    ("uint16_t", u16::MAX as u64)
                } else {
                    ("uint32_t", u32::MAX as u64)
                }
            }),
        }
    }

    fn header(&self) -> String {
        let ctl = self.ctl;
        let mut o = String::new();
        let w = &mut o;
        let _ = writeln!(
            w,
            "/* {}: the symbolic controller of system {}, generated by swc {}.",
            comment(&self.include),
            comment(&ctl.system),
            env!("CARGO_PKG_VERSION")
        );
        w.push_str(HEADER_INTRO);
        let _ = write!(
            w,
            "\n#ifndef {g}\n#define {g}\n\n#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n",
            g = self.guard
        );
        let _ = writeln!(w, "/* Dimension n of the state x. */");
        let _ = writeln!(w, "#define SWC_DIM {}", self.n);
        let _ = writeln!(
            w,
            "/* Number of modes; modes are 0 .. SWC_MODES-1, in spec order. */"
        );
        let _ = writeln!(w, "#define SWC_MODES {}", self.m);
        let _ = writeln!(
            w,
            "/* Dwell time in sampling periods (0: none); with one, a switch needs SWC_DWELL periods\n   in the mode. */"
        );
        let _ = writeln!(w, "#define SWC_DWELL {}", self.dwell.unwrap_or(0));
        let _ = writeln!(
            w,
            "/* Lattice points P and symbolic states (P, or P*SWC_MODES*SWC_DWELL). */"
        );
        let _ = writeln!(w, "#define SWC_POINTS {}", self.points);
        let _ = writeln!(w, "#define SWC_STATES {}", self.states);
        let _ = writeln!(
            w,
            "/* 1 for a reach-avoid controller (swc_step returns SWC_REACHED at the target), else 0. */"
        );
        let _ = writeln!(
            w,
            "#define SWC_REACH {}",
            (ctl.problem == Problem::ReachAvoid) as u8
        );
        let _ = writeln!(
            w,
            "/* The objective: 0 safety, 1 reach-avoid, 2 reach-and-stay (reach the target, then stay\n   in it), 3 recurrence (visit the target again and again). */"
        );
        let _ = writeln!(
            w,
            "#define SWC_OBJECTIVE {}",
            match ctl.problem {
                Problem::Safety => 0,
                Problem::ReachAvoid => 1,
                Problem::ReachStay => 2,
                Problem::Recurrence => 3,
            }
        );
        let _ = writeln!(
            w,
            "/* Bytes of the embedded allowed-mode table (SWC_MODES bits per symbolic state). */"
        );
        let _ = writeln!(w, "#define SWC_TABLE_BYTES {}", self.table.len());
        if let Some(t) = self.trees {
            let _ = writeln!(
                w,
                "/* The decision trees replace the table: nodes of the decision tree (which mode) and of the\n   winning tree (which symbolic states are winning). */"
            );
            let _ = writeln!(w, "#define SWC_TREE_NODES {}", t.decision.nodes.len());
            let _ = writeln!(w, "#define SWC_WINNING_NODES {}", t.winning.nodes.len());
            if let Some(st) = &t.steps {
                let _ = writeln!(
                    w,
                    "/* Nodes of the steps tree (the steps to the goal of each winning symbolic state). */"
                );
                let _ = writeln!(w, "#define SWC_STEPS_NODES {}", st.nodes.len());
            }
        }
        let _ = writeln!(
            w,
            "/* Sampling period in seconds: call swc_step once per period. */"
        );
        let _ = writeln!(w, "#define SWC_TAU_S {}", float(ctl.tau_s));
        let _ = writeln!(
            w,
            "/* The precision: at every sampling instant t_k the plant is within SWC_EPSILON (Euclidean) of\n   the symbolic state (Thm 4.1/4.2). Between sampling instants the theorems promise nothing;\n   `swc check` reports a proven bound on the excursion in one period. */"
        );
        let _ = writeln!(w, "#define SWC_EPSILON {}", float(self.c.epsilon));
        let _ = writeln!(
            w,
            "/* FNV-1a hash of the spec text the controller was synthesized from. */"
        );
        let _ = writeln!(
            w,
            "#define SWC_SPEC_HASH UINT64_C(0x{:016x})",
            ctl.spec_hash
        );
        w.push_str(HEADER_ERRORS);
        w.push_str(HEADER_STATE);
        let _ = writeln!(w);
        let _ = writeln!(
            w,
            "/* The modes' and the state variables' names (in spec order): {}; {}. */",
            ctl.mode_names
                .iter()
                .map(|s| comment(s))
                .collect::<Vec<_>>()
                .join(", "),
            ctl.state_names
                .iter()
                .map(|s| comment(s))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(w, "extern const char *const swc_mode_names[SWC_MODES];");
        let _ = writeln!(w, "extern const char *const swc_state_names[SWC_DIM];");
        w.push_str(HEADER_API);
        let _ = write!(
            w,
            "\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {} */\n",
            self.guard
        );
        o
    }

    fn source(&self) -> String {
        let (c, ctl, n) = (self.c, self.ctl, self.n);
        let mut o = String::new();
        let w = &mut o;
        let _ = writeln!(
            w,
            "/* The symbolic controller of system {}, generated by swc {}: tables and the closed loop.\n * The API is documented in {}. */",
            comment(&ctl.system),
            env!("CARGO_PKG_VERSION"),
            comment(&self.include)
        );
        let _ = writeln!(w, "#include \"{}\"\n", self.include);
        w.push_str(SOURCE_PRELUDE);

        // Names.
        let names = |v: &[String]| v.iter().map(|s| cstring(s)).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            w,
            "const char *const swc_mode_names[SWC_MODES] = {{{}}};",
            names(&ctl.mode_names)
        );
        let _ = writeln!(
            w,
            "const char *const swc_state_names[SWC_DIM] = {{{}}};\n",
            names(&ctl.state_names)
        );

        // Lattice.
        let _ = writeln!(
            w,
            "/* The lattice: point k (integer indices, lo <= k <= hi per axis) has coordinates k*h.\n   h = 2*eta/sqrt(n). */"
        );
        let _ = writeln!(w, "static const double swc_h = {};", float(ctl.spacing));
        let _ = writeln!(w, "static const double swc_eta = {};", float(c.eta));
        // What swc_step accepts between the measured state and the symbolic state: ε, plus the
        // spec's measurement error ‖z‖ (the plant is within ε, the measurement within ‖z‖ of it).
        let radius = c.robust.as_ref().map_or(c.epsilon, |r| {
            (crate::numerics::interval::Interval::point(c.epsilon) + r.measurement).hi()
        });
        let _ = writeln!(
            w,
            "static const double swc_measured_radius = {};",
            float(radius)
        );
        let lo = ctl.lo.iter().map(|&v| int(v)).collect::<Vec<_>>();
        let hi = ctl
            .lo
            .iter()
            .zip(&ctl.shape)
            .map(|(&l, &s)| int(l + s as i64 - 1))
            .collect::<Vec<_>>();
        let _ = writeln!(
            w,
            "static const int64_t swc_lo[SWC_DIM] = {{{}}};",
            lo.join(", ")
        );
        let _ = writeln!(
            w,
            "static const int64_t swc_hi[SWC_DIM] = {{{}}};",
            hi.join(", ")
        );
        let _ = writeln!(
            w,
            "static const uint64_t swc_shape[SWC_DIM] = {{{}}};\n",
            ctl.shape
                .iter()
                .map(|s| format!("UINT64_C({s})"))
                .collect::<Vec<_>>()
                .join(", ")
        );

        // Flows.
        let _ = writeln!(
            w,
            "/* One sampling period of mode p: x' = phi[p] x + psi[p] (row-major). */"
        );
        let _ = writeln!(
            w,
            "static const double swc_phi[SWC_MODES][SWC_DIM][SWC_DIM] = {{"
        );
        for (p, mc) in c.modes.iter().enumerate() {
            let _ = writeln!(w, "    {{ /* {} */", comment(&ctl.mode_names[p]));
            // A nonlinear mode has no Φ, ψ: zeros, never read (its flow is the Taylor tape).
            let Some((_, _, flow)) = mc.affine() else {
                for _ in 0..n {
                    let _ = writeln!(w, "        {{{}}},", vec!["0.0"; n].join(", "));
                }
                let _ = writeln!(w, "    }}, /* nonlinear: see swc_tapes */");
                continue;
            };
            for i in 0..n {
                let row = (0..n).map(|j| float(flow.phi[(i, j)])).collect::<Vec<_>>();
                let _ = writeln!(w, "        {{{}}},", row.join(", "));
            }
            let _ = writeln!(w, "    }},");
        }
        let _ = writeln!(w, "}};");
        let _ = writeln!(w, "static const double swc_psi[SWC_MODES][SWC_DIM] = {{");
        for (p, mc) in c.modes.iter().enumerate() {
            let Some((_, _, flow)) = mc.affine() else {
                let _ = writeln!(
                    w,
                    "    {{{}}}, /* {}: nonlinear */",
                    vec!["0.0"; n].join(", "),
                    comment(&ctl.mode_names[p])
                );
                continue;
            };
            let row = (0..n).map(|i| float(flow.psi[i])).collect::<Vec<_>>();
            let _ = writeln!(
                w,
                "    {{{}}}, /* {} */",
                row.join(", "),
                comment(&ctl.mode_names[p])
            );
        }
        let _ = writeln!(w, "}};\n");
        if c.modes.iter().any(|m| m.affine().is_none()) {
            taylor_tables(w, c, &ctl.mode_names);
        }

        if let Some(t) = self.trees {
            self.tree_tables(w, t);
        } else {
            self.table_section(w);
        }
        if let (Some((ty, losing)), Some(st)) = (self.steps_type, ctl.steps.as_ref()) {
            let _ = writeln!(
                w,
                "/* {}: steps to {} per symbolic state (same numbering; {losing}: not winning). From\n   a state with k > 0 steps the allowed modes have a successor with fewer steps (all of them\n   under adversarial semantics); step (1) moves only to such a successor. */",
                match ctl.problem {
                    Problem::ReachStay => "Reach-and-stay",
                    Problem::Recurrence => "Recurrence",
                    _ => "Reach-avoid",
                },
                ctl.problem.goal()
            );
            let progress = match ctl.problem {
                Problem::ReachStay => SOURCE_PROGRESS_STAY,
                Problem::Recurrence => SOURCE_PROGRESS_RECUR,
                _ => SOURCE_PROGRESS_REACH,
            };
            if self.trees.is_some() {
                // The steps tree answers, through a function defined after the trees' walk.
                let _ = writeln!(
                    w,
                    "/* The steps tree gives them: swc_steps_at(s), defined after the walk of the trees. */\nstatic {ty} swc_steps_at(uint64_t s);\n"
                );
                let mut text = progress.to_string();
                for x in ["t", "from", "s"] {
                    text = text.replace(&format!("swc_steps[{x}]"), &format!("swc_steps_at({x})"));
                }
                w.push_str(&text);
            } else {
                let _ = writeln!(w, "static const {ty} swc_steps[SWC_STATES] = {{");
                for chunk in st.chunks(16) {
                    let line = chunk
                        .iter()
                        .map(|&k| {
                            if k == UNREACHABLE {
                                losing.to_string()
                            } else {
                                k.to_string()
                            }
                        })
                        .collect::<Vec<_>>()
                        .join(",");
                    let _ = writeln!(w, "    {line},");
                }
                let _ = writeln!(w, "}};\n");
                w.push_str(progress);
            }
        } else {
            w.push_str(SOURCE_PROGRESS_SAFETY);
        }
        w.push_str(SOURCE_ARITHMETIC);
        w.push_str(if self.trees.is_some() {
            ALLOWED_TREE
        } else {
            ALLOWED_TABLE
        });
        if let (Some(Trees { steps: Some(_), .. }), Some((ty, losing))) =
            (self.trees, self.steps_type)
        {
            let _ = writeln!(
                w,
                "/* The steps to the goal of symbolic state s: the steps tree's leaf at a winning state,\n   {losing} at a losing one. */\nstatic {ty} swc_steps_at(uint64_t s)\n{{\n    int64_t c[SWC_AXES];\n    if (!swc_winning(s)) {{\n        return {losing};\n    }}\n    swc_coordinates(s, c);\n    return ({ty})swc_tree_leaf(swc_steps_tree, SWC_STEPS_NODES, c);\n}}\n"
            );
        }
        if c.modes.iter().any(|m| m.affine().is_none()) {
            // The flow of a nonlinear mode is its Taylor integrator.
            w.push_str(&SOURCE_COMMON.replace(FLOW_ENTRY, FLOW_ENTRY_TAYLOR));
        } else {
            w.push_str(SOURCE_COMMON);
        }
        w.push_str(match self.dwell {
            None => SOURCE_PLAIN,
            Some(_) => SOURCE_DWELL,
        });
        w.push_str(SOURCE_SUCCESSOR);
        w.push_str(SOURCE_INIT);
        w.push_str(match self.dwell {
            None => SOURCE_STEP_PLAIN,
            Some(_) => SOURCE_STEP_DWELL,
        });
        o
    }
}

/// A double as a C literal that reads back to the same bits (Rust's shortest round trip).
fn float(v: f64) -> String {
    if v.is_nan() {
        "NAN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "HUGE_VAL" } else { "(-HUGE_VAL)" }.into()
    } else {
        format!("{v:e}")
    }
}

/// An i64 as a C constant.
fn int(v: i64) -> String {
    if v == i64::MIN {
        "INT64_MIN".into()
    } else {
        format!("INT64_C({v})")
    }
}

/// `s` as the body of a C string literal or a comment: printable ASCII kept, except `"`, `\`,
/// `?` (trigraphs), `*` and `/` (comment delimiters), which, like every other byte, become
/// three-digit octal escapes.
fn escaped(s: &str) -> String {
    let mut o = String::new();
    for b in s.bytes() {
        if (0x20..0x7f).contains(&b) && !b"\"\\?*/".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "\\{b:03o}");
        }
    }
    o
}

fn cstring(s: &str) -> String {
    format!("\"{}\"", escaped(s))
}

fn comment(s: &str) -> String {
    format!("`{}`", escaped(s))
}

mod cells;
mod tables;
mod taylor;

pub use cells::emit_cells;
mod text;

use taylor::*;
use text::*;
