//! Stage 6, emit: every artifact format; only emit writes artifacts (atomically).

pub mod bin;
pub mod c;
pub mod dot;
pub mod plot;
pub mod scots;
pub mod table;

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, flushed, then
/// renamed over `path`, so a crash never leaves a half-written file under the final name.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// An artifact format, chosen by the output's extension or `--format`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Bin,
    Json,
    Csv,
    C,
    Scots,
    Dot,
    Png,
    Svg,
}

impl Format {
    /// The format named `name` (an extension or a `--format` value).
    pub fn named(name: &str) -> Option<Format> {
        Some(match name.to_ascii_lowercase().as_str() {
            "bin" => Format::Bin,
            "json" => Format::Json,
            "csv" => Format::Csv,
            "c" | "h" => Format::C,
            "scots" | "scs" => Format::Scots,
            "dot" | "gv" => Format::Dot,
            "png" => Format::Png,
            "svg" => Format::Svg,
            _ => return None,
        })
    }

    /// The format of `path`: `forced` if given, else its extension.
    pub fn of(path: &std::path::Path, forced: Option<&str>) -> Result<Format, String> {
        let name = match forced {
            Some(f) => f.to_string(),
            None => path
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_string(),
        };
        Format::named(&name).ok_or_else(|| {
            format!(
                "cannot tell the format of `{}` (`{name}`): use one of the extensions bin, json, csv, c, scots, dot, png, svg, or --format",
                path.display()
            )
        })
    }
}

/// Writes every requested artifact of a synthesis; returns the files written.
pub fn write_artifacts(
    s: &crate::driver::Synthesis,
    outputs: &[(std::path::PathBuf, Format)],
) -> Result<Vec<std::path::PathBuf>, String> {
    let ctl = &s.controller;
    let mut written = Vec::new();
    for (path, format) in outputs {
        let err = |e: std::io::Error| format!("cannot write `{}`: {e}", path.display());
        match format {
            Format::Bin => bin::write(ctl, path).map_err(err)?,
            Format::Json => {
                write_atomic(path, table::json(&s.certified, ctl).as_bytes()).map_err(err)?
            }
            Format::Csv => write_atomic(path, table::csv(ctl).as_bytes()).map_err(err)?,
            Format::Dot => {
                if s.certified.lattice_points > dot::MAX_POINTS as u128 {
                    return Err(format!(
                        "cannot write `{}`: the abstraction has {} lattice points; DOT output is limited to {} (use a coarser η, or a png/svg map)",
                        path.display(),
                        s.certified.lattice_points,
                        dot::MAX_POINTS
                    ));
                }
                let a = crate::abstraction::build(&s.certified);
                let text = dot::dot(&a, ctl)?;
                write_atomic(path, text.as_bytes()).map_err(err)?;
            }
            Format::Scots => {
                // One file per (current mode, counter) with dwell time: the suffix goes before
                // the extension (ctrl_mode1_i3.scs).
                for (suffix, text) in scots::files(ctl) {
                    let target = with_suffix(path, &suffix);
                    write_atomic(&target, text.as_bytes())
                        .map_err(|e| format!("cannot write `{}`: {e}", target.display()))?;
                    if !suffix.is_empty() {
                        written.push(target);
                    }
                }
                if ctl.dwell_steps.is_some() {
                    continue;
                }
            }
            Format::C => {
                // ctrl.c and ctrl.h side by side.
                let source = path.with_extension("c");
                let header = path.with_extension("h");
                let header_name = header
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "ctrl.h".into());
                let (h, c) = c::emit(&s.certified, ctl, &header_name);
                write_atomic(&header, h.as_bytes())
                    .map_err(|e| format!("cannot write `{}`: {e}", header.display()))?;
                write_atomic(&source, c.as_bytes())
                    .map_err(|e| format!("cannot write `{}`: {e}", source.display()))?;
                written.push(header);
                written.push(source);
                continue;
            }
            Format::Png | Format::Svg => {
                plot::controller_map(ctl, path, None)
                    .map_err(|e| format!("cannot draw `{}`: {e}", path.display()))?;
            }
        }
        written.push(path.clone());
    }
    Ok(written)
}

/// `dir/name.ext` → `dir/name{suffix}.ext`.
fn with_suffix(path: &std::path::Path, suffix: &str) -> std::path::PathBuf {
    if suffix.is_empty() {
        return path.to_path_buf();
    }
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match path.extension() {
        Some(e) => format!("{stem}{suffix}.{}", e.to_string_lossy()),
        None => format!("{stem}{suffix}"),
    };
    path.with_file_name(name)
}
