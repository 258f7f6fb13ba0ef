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
//! - [`tube`]: the validated enclosure of every trajectory from a box over one period (interval
//!   Taylor steps on a Picard–Lindelöf a-priori enclosure), what the region R is built from.

pub mod flow;
pub mod interval;
pub mod ode;
pub mod taylor;
pub mod tube;
