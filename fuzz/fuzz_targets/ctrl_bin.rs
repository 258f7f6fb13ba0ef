//! ctrl.bin bytes → the loader; a file it accepts must encode back to the same bytes and
//! describe itself (`swc info`). Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swc::emit::bin;

fuzz_target!(|data: &[u8]| {
    if let Ok(c) = bin::decode(data) {
        let again = bin::encode(&c);
        assert_eq!(bin::decode(&again).as_ref(), Ok(&c), "a decoded controller re-encodes");
        let _ = swc::report::info_text(&c, None, "fuzz.bin", data.len());
    }
});
