//! The controller's life beside the pipeline: what synthesis produces and everything that
//! reads it — the controller as data, its allowed-mode sets, its decision trees, what it
//! guarantees, the closed loop on the real dynamics, and the independent check.
//!
//! - [`modeset`]: the allowed-mode sets of the symbolic states, bit-packed;
//! - [`controller`]: the synthesised controller (lattice, modes, winning set, steps);
//! - [`tree`]: decision-tree controllers (axis-aligned trees exact on the controller);
//! - [`excursion`]: a proven bound on the motion between sampling instants;
//! - [`guarantee`]: what is guaranteed for the user's boxes, at the samples and between them;
//! - [`disturbed`]: the disturbed plant and noisy measurements of the closed loop (issue 30);
//! - [`simulate`]: the closed loop on the real dynamics (the refinement of the symbolic
//!   controller, the plant by its exact or reference flow);
//! - [`verify`]: `swc verify`, the check of a controller file against its spec, independent of
//!   the abstraction and synthesis;
//! - [`cells`]: a controller on cells (issue 31) in the loop, and its independent check.
//!
//! Disturbances (issue 30): their terms are proven in `certify::robust`; here the closed loop
//! that tests them.

pub mod cells;
pub mod controller;
pub mod disturbed;
pub mod excursion;
pub mod guarantee;
pub mod modeset;
pub mod query;
pub mod simulate;
pub mod tree;
pub mod verify;
