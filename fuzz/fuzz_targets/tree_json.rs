//! Tree-file bytes (`ctrl.tree.json`) → the loader, with a small memory budget; a file it
//! accepts must write back to a file that reads to the same trees and controller, and describe
//! itself (`swc info`). Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swc::emit::tree;

fuzz_target!(|data: &[u8]| {
    if let Ok((ctl, trees)) = tree::decode(data, 1 << 24) {
        let mut again = Vec::new();
        tree::write_json(&ctl, &trees, &mut again).expect("writing to memory");
        let (ctl2, trees2) = tree::decode(&again, 1 << 24).expect("a written tree file reads back");
        assert_eq!(trees2, trees);
        assert_eq!(ctl2, ctl);
        let _ = swc::report::info_text(&ctl, Some(&trees), "fuzz.tree.json", data.len());
    }
});
