//! What a command reads: the spec (decoded, with the diagnostics rendered against it) and
//! controller files (ctrl.bin or a tree file, checked against the spec by hash).

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use swc::certify::Certified;
use swc::closed_loop::controller::Controller;
use swc::{diag, driver};

/// The spec a command was given: where it was read from, its text, and whether to colour the
/// diagnostics rendered against it.
pub struct Input {
    pub path: PathBuf,
    pub src: driver::Source,
    pub colour: bool,
}

impl Input {
    /// Renders `errors` against the spec (and with `json`, prints them as JSON too): exit 1.
    pub fn fail(&self, errors: &[diag::Error], json: bool) -> ExitCode {
        fail(&self.src, errors, json, self.colour)
    }

    /// For simulate and verify: the certified spec and the controller synthesized from it.
    pub fn checked_with_controller(
        &self,
        controller: &std::path::Path,
    ) -> Result<(Certified, Controller), ExitCode> {
        let src = &self.src;
        let c = driver::check(&src.text).map_err(|errors| self.fail(&errors, false))?;
        let ctl = controller_for(controller, src)?;
        // Every header field must be the spec's (verify and simulate use the spec's values).
        if let Some(why) = swc::closed_loop::verify::header_mismatch(&c, &ctl) {
            err_line!(
                "error: `{}` is not this spec's controller: {why}; run `swc synth` again",
                controller.display()
            );
            return Err(ExitCode::from(1));
        }
        Ok((c, ctl))
    }
}

/// Renders `errors` against `src` on stderr (and with `json`, as JSON on stdout): exit 1.
pub fn fail(src: &driver::Source, errors: &[diag::Error], json: bool, colour: bool) -> ExitCode {
    err_text!(
        "{}",
        diag::render(errors, &src.name, &src.text, colour, 100)
    );
    if json {
        let list: Vec<_> = errors
            .iter()
            .map(|e| {
                let d = e.describe();
                let (line, column) = driver::line_col(&src.text, e.span().start);
                serde_json::json!({"code": d.code, "message": d.message, "help": d.help,
                                   "line": line, "column": column})
            })
            .collect();
        out_line!("{}", serde_json::json!({"ok": false, "errors": list}));
    }
    ExitCode::from(1)
}

/// At most `limit` bytes of the file at `path` (an endless one, like `/dev/zero`, included).
pub fn read_limited(path: &std::path::Path, limit: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(limit)
        .read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Reads a controller file: ctrl.bin, or a tree file (the controller its trees define).
pub fn load(path: &std::path::Path) -> Result<swc::closed_loop::controller::Controller, ExitCode> {
    let ctl = if swc::emit::is_tree_file(path) {
        swc::emit::read_tree_file(path)
            .map(|l| l.controller)
            .map_err(|e| {
                err_line!("error: {e}");
                ExitCode::from(1)
            })?
    } else {
        swc::emit::bin::read(path).map_err(|e| {
            err_line!("error: cannot use `{}`: {e}", path.display());
            ExitCode::from(1)
        })?
    };
    // Its names are printed (headers, mismatches, maps): never a control character.
    if let Some(why) = swc::emit::unprintable_name(&ctl) {
        err_line!(
            "error: `{}` is not a valid swc controller: {why}",
            path.display()
        );
        return Err(ExitCode::from(1));
    }
    Ok(ctl)
}

/// Reads a controller file and checks that it was synthesized from this spec (by hash).
pub fn controller_for(
    path: &std::path::Path,
    src: &driver::Source,
) -> Result<swc::closed_loop::controller::Controller, ExitCode> {
    let ctl = load(path)?;
    let hash = swc::closed_loop::controller::spec_hash(&src.text);
    if ctl.spec_hash != hash {
        err_line!(
            "error: `{}` was synthesized from another spec (hash {:016x}, `{}` has {hash:016x}); run `swc synth` again",
            path.display(),
            ctl.spec_hash,
            src.name,
        );
        return Err(ExitCode::from(1));
    }
    Ok(ctl)
}
