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
        let _ = writeln!(w, "static const double swc_epsilon = {};", float(c.epsilon));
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
            w.push_str(match ctl.problem {
                Problem::ReachStay => SOURCE_PROGRESS_STAY,
                Problem::Recurrence => SOURCE_PROGRESS_RECUR,
                _ => SOURCE_PROGRESS_REACH,
            });
        } else {
            w.push_str(SOURCE_PROGRESS_SAFETY);
        }
        w.push_str(SOURCE_ARITHMETIC);
        w.push_str(if self.trees.is_some() {
            ALLOWED_TREE
        } else {
            ALLOWED_TABLE
        });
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

impl Gen<'_> {
    /// The bit-packed allowed-mode table.
    fn table_section(&self, w: &mut String) {
        let m = self.m;
        let numbering = match self.dwell {
            None => "the flat lattice index q = sum_j (k_j - lo_j) * prod_{l<j} shape_l".to_string(),
            Some(_) => "(p*SWC_DWELL + i)*SWC_POINTS + q for the mode p, the periods i since the last switch\n   and the flat lattice index q = sum_j (k_j - lo_j) * prod_{l<j} shape_l".to_string(),
        };
        let _ = writeln!(
            w,
            "/* The allowed-mode sets: {} bytes ({} symbolic states x {} bits). State s is numbered\n   {};\n   mode p is allowed at s iff bit b = s*SWC_MODES + p is set (bit b % 8 of byte b / 8). No bit\n   set: s is not winning. */",
            self.table.len(),
            self.states,
            m,
            numbering
        );
        // A C array may not be empty; one padding byte for a controller without states.
        let table: &[u8] = if self.table.is_empty() {
            &[0]
        } else {
            &self.table
        };
        let _ = writeln!(
            w,
            "static const uint8_t swc_table[{}] = {{",
            if self.table.is_empty() {
                "1"
            } else {
                "SWC_TABLE_BYTES"
            }
        );
        for chunk in table.chunks(16) {
            let line = chunk
                .iter()
                .map(|b| format!("0x{b:02x}"))
                .collect::<Vec<_>>()
                .join(",");
            let _ = writeln!(w, "    {line},");
        }
        let _ = writeln!(w, "}};\n");
    }

    /// The two trees as node arrays: a node tests `c[axis] <= value` (children `low`, `high`),
    /// or is a leaf (`axis` -1) whose `value` is its set (bit p: mode p; winning tree: 1 winning).
    fn tree_tables(&self, w: &mut String, t: &Trees) {
        let axes = crate::closed_loop::tree::axes(self.ctl);
        let _ = writeln!(
            w,
            "/* The decision trees (swc's src/closed_loop/tree.rs, docs/formats.md): the coordinates of a symbolic\n   state are its lattice indices k_0 .. k_{{SWC_DIM-1}}{}. */",
            if self.dwell.is_some() {
                ", then its mode p and its counter i"
            } else {
                ""
            }
        );
        let _ = writeln!(w, "#define SWC_AXES {axes}");
        // Breadth-first numbering: a split's children are `low` and `low + 1`. The values are
        // 32-bit where every threshold and leaf set fits.
        let (decision, winning) = (t.decision.renumbered(), t.winning.renumbered());
        let narrow = [&decision, &winning].iter().all(|tree| {
            tree.nodes.iter().all(|n| match *n {
                crate::closed_loop::tree::Node::Split { le, .. } => i32::try_from(le).is_ok(),
                crate::closed_loop::tree::Node::Leaf(set) => set <= i32::MAX as u64,
            })
        });
        let value = if narrow { "int32_t" } else { "int64_t" };
        let _ = writeln!(
            w,
            "struct swc_node {{\n    {value} value;  /* the threshold (c[axis] <= value: child low, else low + 1), or the leaf's set */\n    uint32_t low;   /* the first child */\n    int16_t axis;   /* -1: a leaf */\n}};\n"
        );
        for (name, tree, count) in [
            ("swc_decision", &decision, "SWC_TREE_NODES"),
            ("swc_winning_tree", &winning, "SWC_WINNING_NODES"),
        ] {
            let _ = writeln!(w, "static const struct swc_node {name}[{count}] = {{");
            for node in &tree.nodes {
                let _ = match *node {
                    crate::closed_loop::tree::Node::Split { axis, le, low, .. } => {
                        writeln!(w, "    {{{}, {low}, {axis}}},", int(le))
                    }
                    crate::closed_loop::tree::Node::Leaf(set) => {
                        writeln!(w, "    {{{}, 0, -1}},", int(set as i64))
                    }
                };
            }
            let _ = writeln!(w, "}};\n");
        }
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

const HEADER_INTRO: &str = r#" *
 * The closed loop of `swc simulate` (the tracking refinement, lazy policy) for an embedded
 * target: C99, no dynamic allocation, no global mutable state; the caller owns the state.
 *
 * Use: once, swc_init(&s, x0) with the measured initial state; then, at every sampling instant
 * t_k = k*SWC_TAU_S (k = 0, 1, ...), swc_step(&s, x_k, &mode) with the measured state x_k, and
 * apply `mode` during [t_k, t_k+1). The first swc_step after swc_init is at t_0 (pass x0 again).
 *
 * Decisions: the controller keeps a symbolic state (a lattice point q; with a dwell time also
 * the current mode p and the periods i since the last switch). At a call, (1) unless it is the
 * first call after swc_init, it moves the symbolic state to the winning successor of the
 * previous (q, p) nearest the measured x (the successors are the abstraction's: the lattice
 * points within eta of Phi_p q + psi_p); (2) it chooses the mode at the symbolic state: the
 * current one if the controller allows it there, else the allowed mode of smallest index;
 * (3) it remembers it and returns it. These are exactly the decisions of swc's closed loop
 * (src/closed_loop/simulate.rs, Policy::Lazy) fed the same measurements. With a dwell time the returned mode
 * is the one of the symbolic state (a switch takes effect one period after it is chosen), so a
 * mode is always kept for at least SWC_DWELL periods. A reach-avoid controller moves only to
 * successors closer to the target and returns SWC_REACHED once the symbolic state is in it.
 *
 * What is promised (Thm 4.1/4.2 of Girard, Pola, Tabuada): at every sampling instant the plant is
 * within SWC_EPSILON of the symbolic state, which is safe and not avoided. Between sampling
 * instants nothing is promised by the theorems; `swc check` reports a proven excursion bound.
 *
 * Compile as C99 or later with IEEE-754 double arithmetic evaluated in double (no x87 excess
 * precision: not FLT_EVAL_METHOD 1 or 2; e.g. -msse2 -mfpmath=sse on 32-bit x86) and without
 * -ffast-math; link with -lm. Only one generated controller per program (the names are fixed).
 */
"#;

const HEADER_ERRORS: &str = r#"
/* Return codes. Every function returns SWC_OK or a negative code, except swc_step, which returns
   the mode (>= 0) on success. On an error the state is left unchanged. */
#define SWC_OK 0
/* A NULL pointer argument. */
#define SWC_ERR_ARGUMENT (-1)
/* The state was not set up by a successful swc_init (or is corrupted). */
#define SWC_ERR_STATE (-2)
/* swc_init: x0 is not finite or its nearest lattice point is outside the controller's domain.
   swc_step: a coordinate of x is not finite or lies farther than SWC_EPSILON (plus a margin of
   1e-6 relative, for rounding) outside the lattice's box: the plant left the region where the
   controller's guarantee holds. */
#define SWC_ERR_OUTSIDE_DOMAIN (-3)
/* swc_init: the nearest lattice point of x0 is not winning (for any mode, or for the requested
   mode): the controller promises nothing from x0. */
#define SWC_ERR_NOT_WINNING (-4)
/* swc_init_mode: the mode does not exist. */
#define SWC_ERR_NO_SUCH_MODE (-5)
/* swc_step: no allowed mode, or no winning successor (for reach-avoid: none with fewer steps to
   the target): the embedded tables do not belong together (cannot happen for a generated
   controller). */
#define SWC_ERR_STUCK (-6)
/* swc_step: the measured x is farther than SWC_EPSILON from the (new) symbolic state (what
   swc's closed loop reports as a violation): the measurements do not follow the model. Compile
   with -DSWC_NO_TRACKING_CHECK to skip this check. */
#define SWC_ERR_TRACKING (-7)
/* Not an error. swc_step of a reach-avoid controller (SWC_REACH 1): the symbolic state is in
   the target: the objective is met at this sampling instant (the measured x is within
   SWC_EPSILON of a target lattice point, and every earlier sampled state was within SWC_EPSILON
   of a safe, non-avoided one). No mode is returned: the controller promises nothing after the
   target (hand over, e.g. to a safety controller). The state records the arrival (the symbolic
   state is the target point) and every later swc_step returns SWC_REACHED. It is returned at
   the latest at the call at t_B, B the steps-to-target of the start. */
#define SWC_REACHED (-8)
"#;

const HEADER_STATE: &str = r#"
/* The controller's state, owned by the caller (e.g. a static or an automatic variable); set it
   up with swc_init, do not modify it. */
struct swc_state {
    /* The symbolic state's lattice point: integer indices k (coordinates k*h). */
    int64_t k[SWC_DIM];
    /* Without dwell time: the current mode (the one returned by the last swc_step; after
       swc_init, the initial mode). With dwell time: the symbolic state's mode p, the one applied
       in the current period. */
    int mode;
    /* Periods since the last switch, saturating at SWC_DWELL-1 (always 0 without dwell time). */
    int counter;
    /* After a swc_step: the mode applied in the period that started at that call, and the
       discrete part (mode, counter) of the next symbolic state. */
    int applied;
    int next_mode;
    int next_counter;
    /* 0 until the first swc_step after swc_init. */
    int stepped;
    /* Reach-avoid: 1 once swc_step has returned SWC_REACHED, else 0. */
    int reached;
    /* Set by a successful swc_init (to a fixed nonzero magic value). */
    uint32_t initialized;
};
"#;

const HEADER_API: &str = r#"
/* Sets up *s for a closed loop starting at the measured state x0: the symbolic state is the
   lattice point nearest x0 (each index round(x0_j / h), halves away from zero), in the first mode
   whose initial symbolic state (counter 0) is winning.
   Returns SWC_OK, SWC_ERR_ARGUMENT, SWC_ERR_OUTSIDE_DOMAIN or SWC_ERR_NOT_WINNING. */
int swc_init(struct swc_state *s, const double x0[SWC_DIM]);

/* As swc_init, but starting in `mode` (its initial symbolic state must be winning).
   Returns SWC_OK, SWC_ERR_ARGUMENT, SWC_ERR_NO_SUCH_MODE, SWC_ERR_OUTSIDE_DOMAIN or
   SWC_ERR_NOT_WINNING. */
int swc_init_mode(struct swc_state *s, const double x0[SWC_DIM], int mode);

/* One sampling instant: given the measured state x, returns the mode (0 .. SWC_MODES-1) to apply
   during the period that starts now, and stores it in *mode_out if mode_out is not NULL.
   (1) Unless this is the first call after swc_init, the symbolic state advances to the winning
   successor of the previous symbolic state under the previously returned mode that is nearest x
   (x is only known now, so the advance of the previous period happens here). (2) The mode is
   chosen at the symbolic state: the current mode if allowed there, else the allowed mode of
   smallest index (with a dwell time, this chooses the next symbolic state's mode, and the mode
   returned is the symbolic state's). (3) It is remembered and returned.
   Reach-avoid (SWC_REACH 1): in (1) only successors with fewer steps to the target are
   candidates, and if the (new) symbolic state is in the target, swc_step returns SWC_REACHED
   instead of a mode (and keeps doing so); *mode_out is then unchanged.
   Reach-and-stay and recurrence (SWC_OBJECTIVE 2, 3): in (1) only successors with fewer steps
   to the goal are candidates, and at the goal (0 steps) only successors still in it
   (reach-and-stay: the target's invariant part) or any winning one (recurrence: the next
   visit then follows within that successor's steps + 1). The objective is never over: a mode
   is always returned.
   Returns the mode, SWC_REACHED, or SWC_ERR_ARGUMENT, SWC_ERR_STATE, SWC_ERR_OUTSIDE_DOMAIN,
   SWC_ERR_STUCK or SWC_ERR_TRACKING (then *s and *mode_out are unchanged). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out);
"#;

/// The tapes of the nonlinear modes ([`crate::numerics::taylor::Tape`]), their step counts and the
/// integrator that runs them, operation for operation as `Tape::coefficients` and
/// `TaylorFlow::step` do for `f64` (so the posts, and the decisions, are the same bits).
fn taylor_tables(w: &mut String, c: &Certified, names: &[String]) {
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
const FLOW_ENTRY: &str =
    "static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])\n{\n    int i, j;\n";
const FLOW_ENTRY_TAYLOR: &str = "static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])\n{\n    int i, j;\n    if (swc_tapes[p] != NULL) {\n        swc_taylor_flow(p, x, out);\n        return;\n    }\n";

const TAYLOR_OPS: &str = r#"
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

const TAYLOR_STEP: &str = r#"/* One step of the Taylor integrator of mode p from y, in place: the coefficients x_[0..K] of the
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

const SOURCE_PRELUDE: &str = r#"#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* The decisions compare doubles exactly as swc (Rust, IEEE-754 binary64) does; excess precision
   would change them. FLT_EVAL_METHOD 1 and 2 evaluate double in a wider type, as does N > 64
   (TS 18661-3: to the range and precision of _FloatN); 0, 16, 32, 64 keep double as double. */
#if defined(FLT_EVAL_METHOD) && (FLT_EVAL_METHOD == 1 || FLT_EVAL_METHOD == 2 || FLT_EVAL_METHOD > 64)
#error "swc controller: needs double arithmetic evaluated in double (e.g. FLT_EVAL_METHOD == 0)"
#endif

/* No fused multiply-add: a*b + c must round twice, as in swc. (Each product is also a statement
   of its own, which is enough under ISO C's rules; GCC contracts across statements in its GNU
   modes, hence its pragma.) */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(__GNUC__)
#pragma GCC optimize("fp-contract=off")
#endif

#define SWC_MAGIC UINT32_C(0x53574331)

"#;

/// What opens the common functions.
const SOURCE_ARITHMETIC: &str = r#"/* Note on arithmetic: every product is a statement of its own, so that no compiler contracts
   a*b + c into a fused multiply-add (ISO C permits contraction only within an expression; see
   also the pragmas above); the results are then bit-identical to swc's. */

"#;

/// The table's answers to "allowed?" and "winning?", before [`SOURCE_COMMON`]; with trees,
/// [`ALLOWED_TREE`] instead.
const ALLOWED_TABLE: &str = r#"/* Is the symbolic state s (< SWC_STATES) allowed mode p (< SWC_MODES)? */
static int swc_allowed(uint64_t s, int p)
{
    uint64_t b = s * (uint64_t)SWC_MODES + (uint64_t)p;
    return (swc_table[b >> 3] >> (unsigned)(b & 7u)) & 1u;
}

static int swc_winning(uint64_t s)
{
    int p;
    for (p = 0; p < SWC_MODES; p++) {
        if (swc_allowed(s, p)) {
            return 1;
        }
    }
    return 0;
}

"#;

const ALLOWED_TREE: &str = r#"/* The leaf set of the tree t (count nodes) at the coordinates c. A generated tree's children come
   after their parent, so the walk ends within count steps. */
static int64_t swc_tree_leaf(const struct swc_node *t, uint32_t count, const int64_t c[SWC_AXES])
{
    uint32_t n = 0, walked;
    for (walked = 0; walked < count && n < count; walked++) {
        if (t[n].axis < 0) {
            return (int64_t)t[n].value;
        }
        n = c[t[n].axis] <= (int64_t)t[n].value ? t[n].low : t[n].low + 1u;
    }
    return 0;
}

/* The coordinates of symbolic state s: its lattice indices, then (with dwell time) p and i. */
static void swc_coordinates(uint64_t s, int64_t c[SWC_AXES])
{
    uint64_t q = s % (uint64_t)SWC_POINTS;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        c[j] = swc_lo[j] + (int64_t)(q % swc_shape[j]);
        q /= swc_shape[j];
    }
#if SWC_DWELL > 0
    c[SWC_DIM] = (int64_t)(s / (uint64_t)SWC_POINTS / (uint64_t)SWC_DWELL);
    c[SWC_DIM + 1] = (int64_t)(s / (uint64_t)SWC_POINTS % (uint64_t)SWC_DWELL);
#endif
}

static int swc_winning(uint64_t s)
{
    int64_t c[SWC_AXES];
    swc_coordinates(s, c);
    return swc_tree_leaf(swc_winning_tree, SWC_WINNING_NODES, c) == 2;
}

/* Is the symbolic state s (< SWC_STATES) allowed mode p (< SWC_MODES)? The decision leaf's
   modes at a winning state; none at a losing one. */
static int swc_allowed(uint64_t s, int p)
{
    int64_t c[SWC_AXES];
    if (!swc_winning(s)) {
        return 0;
    }
    swc_coordinates(s, c);
    return (int)(((uint64_t)swc_tree_leaf(swc_decision, SWC_TREE_NODES, c) >> (unsigned)p) & 1u);
}

"#;

const SOURCE_COMMON: &str = r#"/* The lazy policy: `keep` if allowed at s, else the allowed mode of smallest index, else -1. */
static int swc_choose(uint64_t s, int keep)
{
    int p;
    if (swc_allowed(s, keep)) {
        return keep;
    }
    for (p = 0; p < SWC_MODES; p++) {
        if (swc_allowed(s, p)) {
            return p;
        }
    }
    return -1;
}

/* The flat index of lattice point k (each index within [lo, hi]): first axis fastest. */
static uint64_t swc_flat(const int64_t k[SWC_DIM])
{
    uint64_t flat = 0, stride = 1;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        uint64_t d = (uint64_t)(k[j] - swc_lo[j]);
        uint64_t term = d * stride;
        flat += term;
        stride *= swc_shape[j];
    }
    return flat;
}

static int swc_in_lattice(const int64_t k[SWC_DIM])
{
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        if (k[j] < swc_lo[j] || k[j] > swc_hi[j]) {
            return 0;
        }
    }
    return 1;
}

/* out = phi[p] x + psi[p], summed as swc does: psi_i, then + phi_ij x_j for j = 0, 1, ... */
static void swc_flow(int p, const double x[SWC_DIM], double out[SWC_DIM])
{
    int i, j;
    for (i = 0; i < SWC_DIM; i++) {
        double acc = swc_psi[p][i];
        for (j = 0; j < SWC_DIM; j++) {
            double t = swc_phi[p][i][j] * x[j];
            acc = acc + t;
        }
        out[i] = acc;
    }
}

/* Squared Euclidean distance between x and the lattice point k, summed from the first axis. */
static double swc_dist2(const double x[SWC_DIM], const int64_t k[SWC_DIM])
{
    double sum = 0.0;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        double c = (double)k[j] * swc_h;
        double d = x[j] - c;
        double sq = d * d;
        sum = sum + sq;
    }
    return sum;
}

/* Every coordinate finite and within epsilon (plus a rounding margin) of the lattice's box. */
static int swc_near_domain(const double x[SWC_DIM])
{
    double margin = swc_epsilon * (1.0 + 1e-6);
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        double lo = (double)swc_lo[j] * swc_h;
        double hi = (double)swc_hi[j] * swc_h;
        if (!isfinite(x[j]) || !(x[j] >= lo - margin) || !(x[j] <= hi + margin)) {
            return 0;
        }
    }
    return 1;
}

/* ||x - k h|| <= epsilon, with swc's tolerance epsilon*(1 + 1e-9). */
static int swc_tracking(const double x[SWC_DIM], const int64_t k[SWC_DIM])
{
#ifdef SWC_NO_TRACKING_CHECK
    (void)x;
    (void)k;
    return 1;
#else
    double eps = swc_epsilon * (1.0 + 1e-9);
    return !(sqrt(swc_dist2(x, k)) > eps);
#endif
}

"#;

const SOURCE_PLAIN: &str = r#"/* Without dwell time a symbolic state is a lattice point. */
static uint64_t swc_state_index(uint64_t q, int p, int i)
{
    (void)p;
    (void)i;
    return q;
}

/* The state struct holds only values its functions can produce. */
static int swc_valid(const struct swc_state *s)
{
    return s->initialized == SWC_MAGIC && swc_in_lattice(s->k) && s->mode >= 0 &&
           s->mode < SWC_MODES && s->counter == 0 && s->applied >= 0 &&
           s->applied < SWC_MODES && s->next_mode >= 0 && s->next_mode < SWC_MODES &&
           s->next_counter == 0 && (s->stepped == 0 || s->stepped == 1) &&
           (s->reached == 0 || s->reached == 1);
}

"#;

const SOURCE_DWELL: &str = r#"/* With dwell time a symbolic state is (q, p, i), numbered (p*SWC_DWELL + i)*SWC_POINTS + q. */
static uint64_t swc_state_index(uint64_t q, int p, int i)
{
    uint64_t plane = (uint64_t)p * (uint64_t)SWC_DWELL + (uint64_t)i;
    return plane * (uint64_t)SWC_POINTS + q;
}

/* The state struct holds only values its functions can produce. */
static int swc_valid(const struct swc_state *s)
{
    return s->initialized == SWC_MAGIC && swc_in_lattice(s->k) && s->mode >= 0 &&
           s->mode < SWC_MODES && s->counter >= 0 && s->counter < SWC_DWELL &&
           s->applied >= 0 && s->applied < SWC_MODES && s->next_mode >= 0 &&
           s->next_mode < SWC_MODES && s->next_counter >= 0 && s->next_counter < SWC_DWELL &&
           (s->stepped == 0 || s->stepped == 1) && (s->reached == 0 || s->reached == 1);
}

"#;

const SOURCE_SUCCESSOR: &str = r#"/* Step (1) of swc_step: the winning successor of (k, `flow`) with discrete part (`next`,
   `next_i`) nearest the measured x, as swc's closed loop picks it; for reach-avoid only the
   successors with fewer steps to the target than the current symbolic state `from`. The successors are the
   abstraction's: the lattice points c with ceil((y - eta)/h - 1e-9) <= c_j <= floor((y + eta)/h +
   1e-9) per axis (y = phi k h + psi) and ||y - c h||^2 <= eta^2. They are visited in odometer
   order (first axis fastest) and a later one replaces the best only if strictly nearer. The
   candidate box is clipped to the lattice, which only drops points swc rejects as well. */
static int swc_successor(const int64_t k[SWC_DIM], int flow, int next, int next_i, uint64_t from,
                         const double x[SWC_DIM], int64_t k_out[SWC_DIM])
{
    double qx[SWC_DIM], post[SWC_DIM];
    int64_t first[SWC_DIM], last[SWC_DIM], cand[SWC_DIM];
    double eta2 = swc_eta * swc_eta;
    double best = 0.0;
    int found = 0;
    int j;
    for (j = 0; j < SWC_DIM; j++) {
        qx[j] = (double)k[j] * swc_h;
    }
    swc_flow(flow, qx, post);
    for (j = 0; j < SWC_DIM; j++) {
        double a = ceil((post[j] - swc_eta) / swc_h - 1e-9);
        double b = floor((post[j] + swc_eta) / swc_h + 1e-9);
        double lo = (double)swc_lo[j];
        double hi = (double)swc_hi[j];
        if (!(a <= hi) || !(b >= lo)) {
            return SWC_ERR_STUCK;
        }
        if (a < lo) {
            a = lo;
        }
        if (b > hi) {
            b = hi;
        }
        if (!(a <= b)) {
            return SWC_ERR_STUCK;
        }
        first[j] = (int64_t)a;
        last[j] = (int64_t)b;
        cand[j] = first[j];
    }
    for (;;) {
        if (swc_dist2(post, cand) <= eta2) {
            uint64_t t = swc_state_index(swc_flat(cand), next, next_i);
            if (swc_progress(t, from) && swc_winning(t)) {
                double dx = swc_dist2(x, cand);
                if (!found || dx < best) {
                    found = 1;
                    best = dx;
                    for (j = 0; j < SWC_DIM; j++) {
                        k_out[j] = cand[j];
                    }
                }
            }
        }
        for (j = 0; j < SWC_DIM; j++) {
            if (cand[j] < last[j]) {
                cand[j]++;
                break;
            }
            cand[j] = first[j];
        }
        if (j == SWC_DIM) {
            break;
        }
    }
    return found ? SWC_OK : SWC_ERR_STUCK;
}

"#;

const SOURCE_INIT: &str = r#"/* What every swc_step checks first: the arguments, the state, the domain (0: all hold). */
static int swc_step_checks(const struct swc_state *s, const double x[SWC_DIM])
{
    if (s == NULL || x == NULL) {
        return SWC_ERR_ARGUMENT;
    }
    if (!swc_valid(s)) {
        return SWC_ERR_STATE;
    }
    if (!swc_near_domain(x)) {
        return SWC_ERR_OUTSIDE_DOMAIN;
    }
    return 0;
}

/* The nearest lattice point (round halves away from zero, as swc), and the first mode whose
   initial symbolic state wins (or `mode` if >= 0). */
static int swc_start(struct swc_state *s, const double x0[SWC_DIM], int mode)
{
    int64_t k[SWC_DIM];
    uint64_t q;
    int j, p;
    if (s == NULL || x0 == NULL) {
        return SWC_ERR_ARGUMENT;
    }
    if (mode >= SWC_MODES) {
        return SWC_ERR_NO_SUCH_MODE;
    }
    for (j = 0; j < SWC_DIM; j++) {
        double r;
        if (!isfinite(x0[j])) {
            return SWC_ERR_OUTSIDE_DOMAIN;
        }
        r = round(x0[j] / swc_h);
        if (!(r >= (double)swc_lo[j]) || !(r <= (double)swc_hi[j])) {
            return SWC_ERR_OUTSIDE_DOMAIN;
        }
        k[j] = (int64_t)r;
    }
    q = swc_flat(k);
    if (mode >= 0) {
        if (!swc_winning(swc_state_index(q, mode, 0))) {
            return SWC_ERR_NOT_WINNING;
        }
        p = mode;
    } else {
        for (p = 0; p < SWC_MODES; p++) {
            if (swc_winning(swc_state_index(q, p, 0))) {
                break;
            }
        }
        if (p == SWC_MODES) {
            return SWC_ERR_NOT_WINNING;
        }
    }
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = p;
    s->counter = 0;
    s->applied = p;
    s->next_mode = p;
    s->next_counter = 0;
    s->stepped = 0;
    s->reached = 0;
    s->initialized = SWC_MAGIC;
    return SWC_OK;
}

int swc_init(struct swc_state *s, const double x0[SWC_DIM])
{
    return swc_start(s, x0, -1);
}

int swc_init_mode(struct swc_state *s, const double x0[SWC_DIM], int mode)
{
    if (mode < 0) {
        return SWC_ERR_NO_SUCH_MODE;
    }
    return swc_start(s, x0, mode);
}

"#;

const SOURCE_STEP_PLAIN: &str = r#"/* Without dwell time (swc's closed loop with `dwell` = None): the mode m chosen at q is applied
   during the period, and the next symbolic state is the winning successor of (q, m). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out)
{
    int64_t k[SWC_DIM];
    int j, m;
    int err = swc_step_checks(s, x);
    if (err != 0) {
        return err;
    }
    for (j = 0; j < SWC_DIM; j++) {
        k[j] = s->k[j];
    }
    if (s->reached) {
        return SWC_REACHED;
    }
    /* (1) Advance the symbolic state of the previous period, now that x is known. */
    if (s->stepped) {
        uint64_t from = swc_state_index(swc_flat(s->k), 0, 0);
        int r = swc_successor(s->k, s->applied, s->next_mode, 0, from, x, k);
        if (r != SWC_OK) {
            return r;
        }
    }
    /* At the target the objective is met. */
    if (swc_at_target(swc_state_index(swc_flat(k), 0, 0))) {
        if (!swc_tracking(x, k)) {
            return SWC_ERR_TRACKING;
        }
        for (j = 0; j < SWC_DIM; j++) {
            s->k[j] = k[j];
        }
        s->stepped = 1;
        s->reached = 1;
        return SWC_REACHED;
    }
    /* (2) The lazy choice at the symbolic state: keep the current mode if allowed. */
    m = swc_choose(swc_state_index(swc_flat(k), 0, 0), s->mode);
    if (m < 0) {
        return SWC_ERR_STUCK;
    }
    if (!swc_tracking(x, k)) {
        return SWC_ERR_TRACKING;
    }
    /* (3) Remember and return it. */
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = m;
    s->applied = m;
    s->next_mode = m;
    s->next_counter = 0;
    s->stepped = 1;
    if (mode_out != NULL) {
        *mode_out = m;
    }
    return m;
}
"#;

const SOURCE_STEP_DWELL: &str = r#"/* With dwell time (swc's closed loop with `dwell` = N): at the symbolic state (q, p, i) the mode
   p is applied during the period, the lazy choice m (keep p if allowed) is the next symbolic
   state's mode, its counter is min(i + 1, N - 1) if m == p and 0 otherwise, and the next
   symbolic state is the winning (q', m, i') with q' a successor of (q, p). */
int swc_step(struct swc_state *s, const double x[SWC_DIM], int *mode_out)
{
    int64_t k[SWC_DIM];
    int j, p, i, m, next_i;
    int err = swc_step_checks(s, x);
    if (err != 0) {
        return err;
    }
    for (j = 0; j < SWC_DIM; j++) {
        k[j] = s->k[j];
    }
    p = s->mode;
    i = s->counter;
    if (s->reached) {
        return SWC_REACHED;
    }
    /* (1) Advance the symbolic state of the previous period, now that x is known. */
    if (s->stepped) {
        uint64_t from = swc_state_index(swc_flat(s->k), s->mode, s->counter);
        int r = swc_successor(s->k, s->applied, s->next_mode, s->next_counter, from, x, k);
        if (r != SWC_OK) {
            return r;
        }
        p = s->next_mode;
        i = s->next_counter;
    }
    /* At the target the objective is met. */
    if (swc_at_target(swc_state_index(swc_flat(k), p, i))) {
        if (!swc_tracking(x, k)) {
            return SWC_ERR_TRACKING;
        }
        for (j = 0; j < SWC_DIM; j++) {
            s->k[j] = k[j];
        }
        s->mode = p;
        s->counter = i;
        s->stepped = 1;
        s->reached = 1;
        return SWC_REACHED;
    }
    /* (2) The lazy choice at (q, p, i): the next symbolic state's mode. */
    m = swc_choose(swc_state_index(swc_flat(k), p, i), p);
    if (m < 0) {
        return SWC_ERR_STUCK;
    }
    if (!swc_tracking(x, k)) {
        return SWC_ERR_TRACKING;
    }
    if (m == p) {
        next_i = i + 1 < SWC_DWELL - 1 ? i + 1 : SWC_DWELL - 1;
    } else {
        next_i = 0;
    }
    /* (3) Remember it; the mode applied now is the symbolic state's. */
    for (j = 0; j < SWC_DIM; j++) {
        s->k[j] = k[j];
    }
    s->mode = p;
    s->counter = i;
    s->applied = p;
    s->next_mode = m;
    s->next_counter = next_i;
    s->stepped = 1;
    if (mode_out != NULL) {
        *mode_out = p;
    }
    return p;
}
"#;

const SOURCE_PROGRESS_SAFETY: &str = r#"/* A safety controller: every winning successor will do, and there is no target. */
static int swc_progress(uint64_t t, uint64_t from)
{
    (void)t;
    (void)from;
    return 1;
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;

const SOURCE_PROGRESS_REACH: &str = r#"/* Reach-avoid: a successor t of the symbolic state `from` makes progress iff it has fewer steps
   to the target (a losing t has the largest value of the type and never does). */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    return swc_steps[s] == 0;
}

"#;

const SOURCE_PROGRESS_STAY: &str = r#"/* Reach-and-stay: a successor t of `from` makes progress iff it has fewer steps to the target's
   invariant part, or, once there (0 steps), stays in it (a losing t has the largest value of the
   type and never does). The objective is never over: swc_step never returns SWC_REACHED. */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[from] == 0 ? swc_steps[t] == 0 : swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;

const SOURCE_PROGRESS_RECUR: &str = r#"/* Recurrence: a successor t of `from` makes progress iff it has fewer steps to the next visit
   of the target, or, at a visit (0 steps), is winning (checked beside this). The objective is
   never over: swc_step never returns SWC_REACHED. */
static int swc_progress(uint64_t t, uint64_t from)
{
    return swc_steps[from] == 0 || swc_steps[t] < swc_steps[from];
}

static int swc_at_target(uint64_t s)
{
    (void)s;
    return 0;
}

"#;
