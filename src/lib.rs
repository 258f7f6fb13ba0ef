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
//! - [`emit`]: every artifact (ctrl.bin, JSON, CSV, C, SCOTS, DOT, trees, plots);
//! - [`report`]: what the commands print; [`diag`]: every error and its wording;
//! - [`distributed`]: `mpirun -n K swc synth`: the lattice in slabs, one per rank, the safety game
//!   and ctrl.bin shared among them (the single-process path stays the reference);
//! - [`driver`]: sequences the stages for the CLI and the tests.
//!
//! Below the stages, [`numerics`]: interval arithmetic, the affine flow, the Taylor integrator
//! of nonlinear modes and its error analysis, the adaptive reference integrator. Beside them,
//! [`closed_loop`]: the controller as data (what synthesis produces and emit writes), its
//! allowed-mode sets and trees, its guarantees, the simulation and `verify`. Shared below
//! everything: [`lattice`] (the integer lattice and boxes on it), [`memory`] (budgets and large
//! buffers), [`numfmt`] (numbers for people), [`progress`], [`vocab`]. ARCHITECTURE.md has the
//! map; `tests/it/layers.rs` checks that every import runs down it.

pub mod abstraction;
pub mod certify;
pub mod closed_loop;
pub mod diag;
pub mod distributed;
pub mod driver;
pub mod emit;
pub mod fuzzing;
pub mod lattice;
pub mod memory;
pub mod model;
pub mod numerics;
pub mod numfmt;
pub mod progress;
pub mod report;
pub mod syntax;
pub mod synthesis;
pub mod vocab;
