//! Spec bytes → decode → parse → lower (the syntax and model stages, without certification),
//! then the rendered diagnostics: a fast target for the front end. Nothing may panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swc::{diag, driver, model, syntax};

fuzz_target!(|data: &[u8]| {
    if data.len() > 1 << 20 {
        return;
    }
    let (src, errors) = match driver::decode("fuzz.sw", data) {
        Ok(src) => {
            let errors = match syntax::parse(&src.text) {
                Ok(spec) => match model::lower(&spec) {
                    Ok(_) => return,
                    Err(errors) => errors,
                },
                Err(e) => vec![e],
            };
            (src, errors)
        }
        Err((src, errors)) => (src, errors),
    };
    let _ = diag::render(&errors, &src.name, &src.text, false, 100);
});
