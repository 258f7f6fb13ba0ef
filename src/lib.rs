//! swc compiles a declarative description of a switched system into a switching controller that
//! is correct by construction (Girard, Pola, Tabuada, *Approximately bisimilar symbolic models
//! for incrementally stable switched systems*).
//!
//! The pipeline, one module per stage, data flowing one way:
//! - [`syntax`]: `parse(&str) -> ast::Spec` — the pest grammar `grammar/swc.pest`, spans kept;
//! - [`model`]: `lower(&ast::Spec) -> System` — names, constants, sizes, affine recognition;
//! - [`certify`]: `check(System) -> Certified` — the conditions of Thm 4.1 / 4.2, η from ε, the
//!   lattice and what the abstraction will hold;
//! - [`abstraction`]: `build(&Certified) -> Abstraction` — posts and successor lists (blocked
//!   compressed rows);
//! - [`synthesis`]: `solve(&Certified, &Abstraction, Semantics) -> Controller` — safety and
//!   reach-avoid, with the dwell-time product derived from the base graph;
//! - [`emit`]: artifacts, so far ctrl.bin ([`controller`] is what they hold);
//! - [`report`]: what `swc check` prints; [`diag`]: every error and its wording;
//! - [`driver`]: sequences the stages for the CLI and the tests.
//!
//! Shared vocabulary: [`lattice`] (the integer lattice and boxes on it), [`flow`] (exact affine
//! flows and their error bound), [`taylor`] (the Taylor integrator of nonlinear modes and the
//! pieces of its error bound), [`ode`] (an adaptive reference integrator for the plant), [`interval`] (outward-rounded interval arithmetic); [`memory`]
//! (large buffers that fault each page once).

pub mod abstraction;
pub mod certify;
pub mod controller;
pub mod diag;
pub mod driver;
pub mod emit;
pub mod excursion;
pub mod flow;
pub mod fuzzing;
pub mod guarantee;
pub mod interval;
pub mod lattice;
pub mod memory;
pub mod model;
pub mod modeset;
pub mod numfmt;
pub mod ode;
pub mod progress;
pub mod report;
pub mod simulate;
pub mod syntax;
pub mod synthesis;
pub mod taylor;
pub mod tree;
pub mod verify;
pub mod vocab;
