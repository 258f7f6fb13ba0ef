//! Spec bytes → `swc check` (`swc::fuzzing::check`). The body is in the library, shared with
//! the regression tests (`tests/it/fuzz_regressions.rs`). Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| swc::fuzzing::check(data));
