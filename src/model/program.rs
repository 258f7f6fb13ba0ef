//! A right-hand side f compiled to a flat instruction list, for evaluating f at points many
//! times: the reference integrator of `swc verify` and `swc simulate` ([`crate::numerics::ode`]) calls f
//! about 150 times per post, and walking the expression tree ([`Expr::eval`]) cost two thirds of
//! `verify` on a 1 000-term sum (issue 27).
//!
//! The program performs exactly the operations of [`Expr::eval`], one instruction per node, in
//! an order where every operand comes before its use; each is the same IEEE operation or libm
//! call on the same operands, so the values are bit-identical to the tree's (a property test
//! below compares them on random expressions). There is deliberately no common-subexpression
//! elimination or reassociation: the reference stays the spec's expression as written, and it
//! shares no code with the abstraction's Taylor tape ([`crate::numerics::taylor::Tape`]), which it checks.

use super::expr::{Expr, Func};
use crate::syntax::ast::BinOp;

/// An operand: the value of an earlier instruction, a state variable or a constant (leaves
/// are operands, not instructions: a sum of 1 000 terms `c·sin(x + d)` runs 4 000 instructions,
/// not 7 000).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Arg {
    Slot(u32),
    State(u32),
    Const(f64),
}

/// One instruction; it writes the slot with its own index.
#[derive(Clone, Debug, PartialEq)]
enum Op {
    /// An output that is a leaf (`der x = y`, `der x = 2`).
    Copy(Arg),
    Neg(Arg),
    Add(Arg, Arg),
    Sub(Arg, Arg),
    Mul(Arg, Arg),
    Div(Arg, Arg),
    Pow(Arg, Arg),
    Call1(Func, Arg),
    /// A function of several arguments (min, max): its operands are `args[start..start + len]`.
    CallN(Func, u32, u32),
}

/// f: ℝⁿ → ℝᵐ as a flat program.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    ops: Vec<Op>,
    args: Vec<Arg>,
    /// The slot holding f_i.
    outputs: Vec<u32>,
    /// The number of state variables the program reads (the largest index + 1).
    reads: usize,
}

impl Program {
    /// Compiles f_i = `rhs[i]`.
    pub fn new(rhs: &[Expr]) -> Program {
        let mut p = Program {
            ops: Vec::new(),
            args: Vec::new(),
            outputs: Vec::with_capacity(rhs.len()),
            reads: 0,
        };
        for e in rhs {
            let slot = match p.emit(e) {
                Arg::Slot(i) => i,
                leaf => p.push(Op::Copy(leaf)),
            };
            p.outputs.push(slot);
        }
        p
    }

    fn push(&mut self, op: Op) -> u32 {
        self.ops.push(op);
        (self.ops.len() - 1) as u32
    }

    /// Appends the instructions of `e` (operands first) and returns its value as an operand.
    /// Iterative, with an explicit stack: a spec may nest deeply (the front end bounds the
    /// depth, but this must not be where a deep expression overflows the thread's stack).
    fn emit(&mut self, e: &Expr) -> Arg {
        enum Task<'a> {
            Visit(&'a Expr),
            Finish(&'a Expr),
        }
        let mut tasks = vec![Task::Visit(e)];
        let mut values: Vec<Arg> = Vec::new();
        while let Some(task) = tasks.pop() {
            match task {
                Task::Visit(e) => {
                    tasks.push(Task::Finish(e));
                    // Children pushed in reverse, so that they are finished left to right.
                    match e {
                        Expr::Const(_) | Expr::State(_) => {}
                        Expr::Neg(a) => tasks.push(Task::Visit(a)),
                        Expr::Binary(_, a, b) => {
                            tasks.push(Task::Visit(b));
                            tasks.push(Task::Visit(a));
                        }
                        Expr::Call(_, args) => {
                            tasks.extend(args.iter().rev().map(Task::Visit));
                        }
                    }
                }
                Task::Finish(e) => {
                    let op = match e {
                        Expr::Const(c) => {
                            values.push(Arg::Const(*c));
                            continue;
                        }
                        Expr::State(i) => {
                            self.reads = self.reads.max(i + 1);
                            values.push(Arg::State(*i as u32));
                            continue;
                        }
                        Expr::Neg(_) => Op::Neg(pop(&mut values)),
                        Expr::Binary(op, _, _) => {
                            let b = pop(&mut values);
                            let a = pop(&mut values);
                            match op {
                                BinOp::Add => Op::Add(a, b),
                                BinOp::Sub => Op::Sub(a, b),
                                BinOp::Mul => Op::Mul(a, b),
                                BinOp::Div => Op::Div(a, b),
                                BinOp::Pow => Op::Pow(a, b),
                            }
                        }
                        Expr::Call(f, args) if args.len() == 1 => Op::Call1(*f, pop(&mut values)),
                        Expr::Call(f, args) => {
                            let start = values.len() - args.len();
                            let at = self.args.len() as u32;
                            self.args.extend(values.drain(start..));
                            Op::CallN(*f, at, args.len() as u32)
                        }
                    };
                    let slot = self.push(op);
                    values.push(Arg::Slot(slot));
                }
            }
        }
        pop(&mut values)
    }

    /// f(x) into `out`, with `slots` as scratch (resized as needed; keep it between calls to
    /// avoid allocating). `x` must hold every state variable the expressions read.
    pub fn eval_into(&self, x: &[f64], out: &mut [f64], slots: &mut Vec<f64>) {
        assert!(x.len() >= self.reads && out.len() == self.outputs.len());
        slots.clear();
        slots.reserve(self.ops.len());
        let mut several: Vec<f64> = Vec::new();
        for op in &self.ops {
            let s = |a: &Arg| match *a {
                Arg::Slot(i) => slots[i as usize],
                Arg::State(i) => x[i as usize],
                Arg::Const(c) => c,
            };
            let v = match op {
                Op::Copy(a) => s(a),
                Op::Neg(a) => -s(a),
                Op::Add(a, b) => s(a) + s(b),
                Op::Sub(a, b) => s(a) - s(b),
                Op::Mul(a, b) => s(a) * s(b),
                Op::Div(a, b) => s(a) / s(b),
                Op::Pow(a, b) => s(a).powf(s(b)),
                Op::Call1(f, a) => f.apply(&[s(a)]),
                Op::CallN(f, at, len) => {
                    several.clear();
                    let (at, len) = (*at as usize, *len as usize);
                    several.extend(self.args[at..at + len].iter().map(s));
                    f.apply(&several)
                }
            };
            slots.push(v);
        }
        for (o, &slot) in out.iter_mut().zip(&self.outputs) {
            *o = slots[slot as usize];
        }
    }

    /// f at `count` points at once: point b is `xs[b·width .. (b+1)·width]` (width ≥ the state
    /// variables read), its f into `out[b·m .. (b+1)·m]` (m outputs). Each point gets exactly
    /// the operations of [`Program::eval_into`] (bit-identical values); one instruction is done
    /// for every point before the next, so its dispatch is paid once per batch, not per point.
    pub fn eval_batch(
        &self,
        xs: &[f64],
        width: usize,
        count: usize,
        out: &mut [f64],
        slots: &mut Vec<f64>,
    ) {
        let m = self.outputs.len();
        assert!(width >= self.reads && xs.len() >= width * count && out.len() >= m * count);
        slots.clear();
        slots.resize(self.ops.len() * count, 0.0);
        let mut several: Vec<f64> = Vec::new();
        for (i, op) in self.ops.iter().enumerate() {
            let (done, rest) = slots.split_at_mut(i * count);
            let dst = &mut rest[..count];
            let s = |a: &Arg, b: usize| match *a {
                Arg::Slot(j) => done[j as usize * count + b],
                Arg::State(j) => xs[b * width + j as usize],
                Arg::Const(c) => c,
            };
            match op {
                Op::Copy(a) => (0..count).for_each(|b| dst[b] = s(a, b)),
                Op::Neg(a) => (0..count).for_each(|b| dst[b] = -s(a, b)),
                Op::Add(a, c) => (0..count).for_each(|b| dst[b] = s(a, b) + s(c, b)),
                Op::Sub(a, c) => (0..count).for_each(|b| dst[b] = s(a, b) - s(c, b)),
                Op::Mul(a, c) => (0..count).for_each(|b| dst[b] = s(a, b) * s(c, b)),
                Op::Div(a, c) => (0..count).for_each(|b| dst[b] = s(a, b) / s(c, b)),
                Op::Pow(a, c) => (0..count).for_each(|b| dst[b] = s(a, b).powf(s(c, b))),
                Op::Call1(f, a) => (0..count).for_each(|b| dst[b] = f.apply(&[s(a, b)])),
                Op::CallN(f, at, len) => {
                    let (at, len) = (*at as usize, *len as usize);
                    for (b, d) in dst.iter_mut().enumerate() {
                        several.clear();
                        several.extend(self.args[at..at + len].iter().map(|a| s(a, b)));
                        *d = f.apply(&several);
                    }
                }
            }
        }
        for b in 0..count {
            for (o, &slot) in self.outputs.iter().enumerate() {
                out[b * m + o] = slots[slot as usize * count + b];
            }
        }
    }

    /// f(x), allocating (for tests and one-off calls).
    pub fn eval(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.outputs.len()];
        self.eval_into(x, &mut out, &mut Vec::new());
        out
    }
}

fn pop(values: &mut Vec<Arg>) -> Arg {
    values
        .pop()
        .expect("every operand was emitted before the operation that uses it")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Random expressions over 3 state variables, every node kind, with values that reach
    /// NaN, ±∞, signed zeros and subnormals.
    fn expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            prop_oneof![
                Just(0.0),
                Just(-0.0),
                Just(1e-310),
                Just(f64::INFINITY),
                Just(f64::NAN),
                -1e3..1e3f64
            ]
            .prop_map(Expr::Const),
            (0usize..3).prop_map(Expr::State),
        ];
        leaf.prop_recursive(6, 64, 4, |inner| {
            let funcs = [
                Func::Sqrt,
                Func::Exp,
                Func::Log,
                Func::Sin,
                Func::Cos,
                Func::Tan,
                Func::Tanh,
                Func::Abs,
            ];
            let ops = [BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div, BinOp::Pow];
            prop_oneof![
                inner.clone().prop_map(|a| Expr::Neg(Box::new(a))),
                (0..ops.len(), inner.clone(), inner.clone())
                    .prop_map(move |(o, a, b)| Expr::Binary(ops[o], Box::new(a), Box::new(b))),
                (0..funcs.len(), inner.clone())
                    .prop_map(move |(f, a)| Expr::Call(funcs[f], vec![a])),
                (any::<bool>(), prop::collection::vec(inner, 2..4)).prop_map(|(min, args)| {
                    Expr::Call(if min { Func::Min } else { Func::Max }, args)
                }),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]
        /// A batch of points gets each point's values of `eval_into`, bit for bit.
        #[test]
        fn batch_is_one_point_at_a_time_bit_for_bit(
            rhs in prop::collection::vec(expr(), 1..4),
            xs in prop::collection::vec(-10.0..10.0f64, 3..16),
        ) {
            let program = Program::new(&rhs);
            let count = xs.len() / 3;
            let mut out = vec![0.0; rhs.len() * count];
            program.eval_batch(&xs, 3, count, &mut out, &mut Vec::new());
            for b in 0..count {
                let one = program.eval(&xs[3 * b..3 * b + 3]);
                for (o, v) in one.iter().enumerate() {
                    prop_assert_eq!(out[b * rhs.len() + o].to_bits(), v.to_bits());
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]
        /// The program's values are the tree's, bit for bit (NaN as NaN).
        #[test]
        fn program_is_the_tree_bit_for_bit(
            rhs in prop::collection::vec(expr(), 1..4),
            x in prop::collection::vec(-10.0..10.0f64, 3),
        ) {
            let program = Program::new(&rhs);
            let got = program.eval(&x);
            prop_assert_eq!(got.len(), rhs.len());
            for (g, e) in got.iter().zip(&rhs) {
                let want = e.eval(&x);
                prop_assert!(
                    g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan()),
                    "{g:e} against {want:e} for {e:?}"
                );
            }
        }
    }

    #[test]
    fn a_deep_chain_compiles_without_recursion() {
        // 200 000 nested negations: the tree's own recursive drop would be the problem, not
        // the compiler, so the chain is taken apart by hand afterwards.
        let mut e = Expr::State(0);
        for _ in 0..200_000 {
            e = Expr::Neg(Box::new(e));
        }
        let p = Program::new(std::slice::from_ref(&e));
        assert_eq!(p.eval(&[1.5]), vec![1.5]);
        while let Expr::Neg(inner) = e {
            e = *inner;
        }
    }
}
