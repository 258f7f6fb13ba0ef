//! Trajectory CSV text (`swc plot --trajectory`) → the reader, for a 2-D controller with modes
//! `1` and `2`. Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let states = ["i_l".to_string(), "v".to_string()];
        let modes = ["1".to_string(), "2".to_string()];
        let _ = swc::simulate::parse_csv(text, &states, &modes);
    }
});
