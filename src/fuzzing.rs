//! The bodies of the fuzz targets (`fuzz/`, libFuzzer through cargo-fuzz, nightly) and of their
//! regression tests (`tests/fuzz_regressions.rs`, on stable): one function per target, given the
//! raw input bytes, that drives the code a user's file reaches and asserts what must hold.
//! Nothing may panic; a panic is a defect, and its input becomes a file under `tests/fuzz/`.

use crate::{diag, driver, emit, model, report, syntax};

/// A target's body: the input bytes in, a panic if something that must hold does not.
pub type Body = fn(&[u8]);

/// The targets by name (the fuzz crate's binaries, the folders of `tests/fuzz/`).
pub const TARGETS: &[(&str, Body)] = &[
    ("lower", lower),
    ("check", check),
    ("ctrl_bin", ctrl_bin),
    ("scots", scots),
    ("trajectory_csv", trajectory_csv),
    ("tree_json", tree_json),
];

/// Spec bytes → decode → parse → lower (the syntax and model stages, without certification),
/// then the rendered diagnostics: the front end alone, fast.
pub fn lower(data: &[u8]) {
    // The CLI refuses more than 1 MiB before decoding; so does this.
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
}

/// Spec bytes → decode → check → the report (text and JSON) and the certificate snippet, or the
/// rendered diagnostics and their parts: what `swc check [--json]` does.
pub fn check(data: &[u8]) {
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
}

/// ctrl.bin bytes → the loader; a file it accepts encodes back to a file that decodes to the
/// same controller, and describes itself (`swc info`).
pub fn ctrl_bin(data: &[u8]) {
    if let Ok(c) = emit::bin::decode(data) {
        let again = emit::bin::encode(&c);
        assert_eq!(
            emit::bin::decode(&again).as_ref(),
            Ok(&c),
            "a decoded controller re-encodes"
        );
        let _ = report::info_text(&c, None, "fuzz.bin", data.len());
    }
}

/// SCOTS controller text → the reader.
pub fn scots(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = emit::scots::parse(text);
    }
}

/// Trajectory CSV text (`swc plot --trajectory`) → the reader, for a 2-D controller with modes
/// `1` and `2`.
pub fn trajectory_csv(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let states = ["i_l".to_string(), "v".to_string()];
        let modes = ["1".to_string(), "2".to_string()];
        let _ = crate::simulate::parse_csv(text, &states, &modes);
    }
}

/// Tree-file bytes (`ctrl.tree.json`) → the loader, with a 16 MiB budget; a file it accepts
/// writes back to a file that reads to the same trees and controller (with the budget that
/// file's own length needs: written pretty, it may be longer), and describes itself.
pub fn tree_json(data: &[u8]) {
    const BUDGET: u128 = 1 << 24;
    if let Ok((ctl, trees)) = emit::tree::decode(data, BUDGET) {
        let mut again = Vec::new();
        emit::tree::write_json(&ctl, &trees, &mut again).expect("writing to memory");
        let budget = BUDGET.max(again.len() as u128 * emit::tree::PARSED_PER_BYTE);
        let (ctl2, trees2) =
            emit::tree::decode(&again, budget).expect("a written tree file reads back");
        assert_eq!(trees2, trees);
        assert_eq!(ctl2, ctl);
        let _ = report::info_text(&ctl, Some(&trees), "fuzz.tree.json", data.len());
    }
}
