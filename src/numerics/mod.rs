//! The numerics every proof rests on, below the pipeline: they know numbers, vectors and
//! their own programs, never a spec, a theorem or a controller.
//!
//! - [`interval`]: interval arithmetic on `f64` with outward rounding (and interval matrices);
//! - [`flow`]: the exact flow of an affine mode over τs (matrix exponential) and its enclosure;
//! - [`taylor`]: the Taylor-mode tape of a nonlinear right-hand side, the integrator that gives
//!   the abstraction's posts, and the pieces of its proven error (remainder, rounding);
//! - [`ode`]: the adaptive Dormand–Prince reference integrator (an estimate, not a proof) that
//!   `verify` and `simulate` check the Taylor posts and move the plant with.
//!
//! The validated reach tube of issue 29 goes here too (`numerics::tube`).

pub mod flow;
pub mod interval;
pub mod ode;
pub mod taylor;
