//! `swc info`: the header and counts of a controller file.

use std::io::Write;
use std::process::ExitCode;
use swc::report;

/// `swc info CTRL` (ctrl.bin or a tree file).
pub fn info(path: &std::path::Path) -> ExitCode {
    match swc::emit::read_controller(path) {
        Ok(l) => {
            out_text!(
                "{}",
                report::info_text(
                    &l.controller,
                    l.trees.as_ref(),
                    &path.display().to_string(),
                    l.bytes
                )
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            err_line!("error: {e}");
            ExitCode::from(1)
        }
    }
}
