//! A mode's right-hand side compiled to the Taylor tape of [`crate::numerics::taylor`]: the
//! model's expressions walked once, each node handed to the tape's builder. The numerics know
//! only their own operations; this is where the spec's operators meet them (constant factors
//! and divisors become `scale`/`div_const`, small integer powers repeated squaring, a^b with a
//! state-dependent exponent exp(b·ln a), `sin` and `cos` of one argument one `SinCos`).

use super::expr::{Expr, Func};
use crate::numerics::taylor::{Tape, TapeBuilder};
use crate::syntax::ast::BinOp;

/// The tape of ẋ_i = `rhs[i]`.
pub fn compile(rhs: &[Expr]) -> Tape {
    let mut b = TapeBuilder::new(rhs.len());
    let slots: Vec<usize> = rhs.iter().map(|e| node(&mut b, e)).collect();
    b.finish(slots)
}

/// The slot of `e`'s value, its operands emitted first (left to right).
fn node(t: &mut TapeBuilder, e: &Expr) -> usize {
    match e {
        Expr::Const(c) => t.constant(*c),
        Expr::State(i) => t.state(*i),
        Expr::Neg(a) => {
            let a = node(t, a);
            t.neg(a)
        }
        Expr::Binary(op, a, b) => {
            if let (BinOp::Mul, Expr::Const(c), _) = (op, &**a, &**b) {
                let b = node(t, b);
                return t.scale(b, *c);
            }
            if let (BinOp::Mul | BinOp::Div | BinOp::Pow, _, Expr::Const(c)) = (op, &**a, &**b) {
                let a = node(t, a);
                return match op {
                    BinOp::Mul => t.scale(a, *c),
                    BinOp::Div => t.div_const(a, *c),
                    _ if *c == c.trunc() && c.abs() <= 16.0 => {
                        let pos = t.power_int(a, c.abs() as u32);
                        if *c >= 0.0 {
                            pos
                        } else {
                            let one = t.constant(1.0);
                            t.div(one, pos)
                        }
                    }
                    _ => t.pow_real(a, *c),
                };
            }
            let (a, b) = (node(t, a), node(t, b));
            match op {
                BinOp::Add => t.add(a, b),
                BinOp::Sub => t.sub(a, b),
                BinOp::Mul => t.mul(a, b),
                BinOp::Div => t.div(a, b),
                // a^b = exp(b·ln a) (a > 0 is required where b depends on the state).
                BinOp::Pow => t.pow(a, b),
            }
        }
        Expr::Call(f, args) => {
            let v: Vec<usize> = args.iter().map(|a| node(t, a)).collect();
            let a = v[0];
            match f {
                Func::Sqrt => t.sqrt(a),
                Func::Exp => t.exp(a),
                Func::Log => t.log(a),
                Func::Sin => t.sin(a),
                Func::Cos => t.cos(a),
                Func::Tan => t.tan(a),
                Func::Tanh => t.tanh(a),
                Func::Abs => t.abs(a),
                Func::Min => v[1..].iter().fold(a, |m, &b| t.min(m, b)),
                Func::Max => v[1..].iter().fold(a, |m, &b| t.max(m, b)),
            }
        }
    }
}
