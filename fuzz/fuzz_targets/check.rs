//! Spec bytes → decode → check → the report (text and JSON), or the rendered diagnostics and
//! their JSON: what `swc check [--json]` does. Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swc::{diag, driver, report};

fuzz_target!(|data: &[u8]| {
    // The CLI refuses more than 1 MiB before decoding; so does this.
    if data.len() > 1 << 20 {
        return;
    }
    let (src, errors) = match driver::decode("fuzz.sw", data) {
        Ok(src) => match driver::check(&src.text) {
            Ok(c) => {
                let _ = report::text(&c);
                let _ = report::json(&c).to_string();
                let _ = report::certificate_snippet(&c);
                return;
            }
            Err(errors) => (src, errors),
        },
        Err((src, errors)) => (src, errors),
    };
    let _ = diag::render(&errors, &src.name, &src.text, false, 100);
    for e in &errors {
        let d = e.describe();
        let _ = driver::line_col(&src.text, e.span().start);
        let _ = (d.code, d.message, d.help);
    }
});
