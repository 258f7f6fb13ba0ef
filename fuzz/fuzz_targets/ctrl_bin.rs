//! ctrl.bin bytes → the loader (`swc::fuzzing::ctrl_bin`). The body is in the library, shared with
//! the regression tests (`tests/it/fuzz_regressions.rs`). Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| swc::fuzzing::ctrl_bin(data));
