//! The integration tests, one binary (issue 28): each file of `tests/` used to be a binary of
//! its own, linked against the whole library, and a fresh `cargo test` spent most of its time
//! linking 22 of them. A module per topic; `common` holds what they share (running the CLI, the
//! seeded generator, the example specs). Run one topic with `cargo test --test it MODULE::`,
//! e.g. `cargo test --test it golden::`.

mod common;

mod artifacts;
mod c_code;
mod cells;
mod certificates;
mod closed_loop;
mod distributed;
mod disturbances;
mod docs;
mod exact;
mod fuzz_regressions;
mod golden;
mod hostile;
mod implicit;
mod layers;
mod nonlinear;
mod nonlinear_foundations;
mod objectives;
mod paper;
mod plot;
mod reach_loop;
mod robustness;
mod scots;
mod synth;
mod trees;
mod verify;
