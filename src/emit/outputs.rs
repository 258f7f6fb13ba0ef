//! The files a command will write, known and checked before any work (issue 27): every output
//! with its companions (`x.h` beside `x.c`, SCOTS's per-(mode, counter) files), none of which
//! may be an input of the command or another of its outputs — compared by device and inode
//! after following links, or, for a file that does not exist yet, by its directory's real path
//! and its name — and each in a directory that exists and takes a new file.

use super::Format;
use std::path::{Path, PathBuf};

/// The files that the output `path` of format `format` writes, in the order it writes them:
/// `modes` and `dwell` are the system's (SCOTS writes one file per mode and counter with a
/// dwell time).
pub fn files_of(path: &Path, format: Format, modes: &[String], dwell: Option<u64>) -> Vec<PathBuf> {
    match format {
        Format::C | Format::TreeC => vec![path.with_extension("h"), path.with_extension("c")],
        Format::Scots => match dwell {
            None => vec![path.to_path_buf()],
            Some(n) => modes
                .iter()
                .flat_map(|name| (0..n).map(move |i| format!("_mode{name}_i{i}")))
                .map(|suffix| super::with_suffix(path, &suffix))
                .collect(),
        },
        _ => vec![path.to_path_buf()],
    }
}

/// The C output's header name must be writable as `#include "name"` in the `.c` file: C leaves
/// `"`, `'`, `\`, `//` and `/*` in it undefined (C99 6.4.7), and a control character cannot be
/// in a source line. Refused before the work, with the name (it was silently changed to `_`
/// in the `#include`, so the `.c` named a header that did not exist).
pub fn c_include_ok(path: &Path) -> Result<(), String> {
    let header = path.with_extension("h");
    let name = header
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let bad = name
        .chars()
        .find(|c| matches!(c, '"' | '\'' | '\\') || c.is_control());
    let comment = name.contains("//") || name.contains("/*");
    if bad.is_some() || comment || name.contains('\u{fffd}') {
        let what = match bad {
            Some(c) if c.is_control() => format!("the control character U+{:04X}", c as u32),
            Some(c) => format!("`{c}`"),
            None if comment => "a comment delimiter".into(),
            None => "bytes that are not UTF-8".into(),
        };
        return Err(format!(
            "the C output's header name {:?} has {what}, which `#include \"…\"` cannot hold; name the output with letters, digits, `_`, `-` and `.`",
            name
        ));
    }
    Ok(())
}

/// What a path names, for telling two paths of the same file apart from two files.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Identity {
    /// An existing file (links followed): its device and inode.
    Inode(u64, u64),
    /// A file not there yet: the real path of its directory, and its name.
    New(PathBuf),
}

fn identity(path: &Path) -> Result<Identity, String> {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(path) {
        use std::os::unix::fs::MetadataExt;
        return Ok(Identity::Inode(m.dev(), m.ino()));
    }
    #[cfg(not(unix))]
    if let Ok(p) = std::fs::canonicalize(path) {
        return Ok(Identity::New(p));
    }
    // Not there (or a dangling link): where the write would create it.
    let target = super::resolve_links(path).map_err(|e| format!("`{}`: {e}", path.display()))?;
    let name = target
        .file_name()
        .ok_or_else(|| format!("`{}` is not a file name", path.display()))?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let real = std::fs::canonicalize(&dir).map_err(|e| {
        format!(
            "cannot write `{}`: its directory `{}`: {e}",
            path.display(),
            dir.display()
        )
    })?;
    Ok(Identity::New(real.join(name)))
}

/// Refuses, before any work, a set of files to write that would overwrite one of `inputs` or
/// write one file twice, or whose directory does not exist or does not take a new file (probed
/// by creating and removing an exclusive temporary file there, the way the write itself will
/// start). `files` are (file, the output it belongs to, as the user wrote it).
pub fn check(inputs: &[&Path], files: &[(PathBuf, PathBuf)]) -> Result<(), String> {
    let inputs: Vec<(Identity, &Path)> = inputs
        .iter()
        .filter_map(|p| identity(p).ok().map(|i| (i, *p)))
        .collect();
    let mut seen: Vec<(Identity, &Path, &Path)> = Vec::new();
    for (file, output) in files {
        let id = identity(file)?;
        let named = if file == output {
            format!("`{}`", file.display())
        } else {
            format!("`{}` (written for `{}`)", file.display(), output.display())
        };
        if let Some((_, input)) = inputs.iter().find(|(i, _)| *i == id) {
            return Err(format!(
                "refusing to write {named}: it is the input `{}`; choose another output name",
                input.display()
            ));
        }
        if let Some((_, other, other_output)) = seen.iter().find(|(i, _, _)| *i == id) {
            let other = if other == other_output {
                format!("`{}`", other.display())
            } else {
                format!("`{}` (for `{}`)", other.display(), other_output.display())
            };
            return Err(format!(
                "refusing to write {named}: it is the same file as {other}, which this command writes too; give each output its own name"
            ));
        }
        probe(file)?;
        seen.push((id, file, output));
    }
    Ok(())
}

/// Whether a new file can be created beside `path` (or `path` written through, for a device).
fn probe(path: &Path) -> Result<(), String> {
    let target = super::resolve_links(path).map_err(|e| format!("`{}`: {e}", path.display()))?;
    if let Ok(m) = std::fs::metadata(&target) {
        if m.is_dir() {
            return Err(format!(
                "cannot write `{}`: it is a directory",
                path.display()
            ));
        }
        if !m.is_file() {
            // A device or FIFO is written through: opening it for writing is the test, and a
            // FIFO would block here, so it is left to the write.
            return Ok(());
        }
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(format!(
            "cannot write `{}`: the directory `{}` does not exist",
            path.display(),
            dir.display()
        ));
    }
    let tmp = dir.join(format!(
        ".swc-probe.{}.{:016x}.tmp",
        std::process::id(),
        super::unpredictable()
    ));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
    {
        Ok(_) => {
            let _ = std::fs::remove_file(&tmp);
            Ok(())
        }
        Err(e) => Err(format!(
            "cannot write `{}`: the directory `{}` does not take a new file: {e}",
            path.display(),
            dir.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("swc-outputs-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn pair(p: &Path) -> (PathBuf, PathBuf) {
        (p.to_path_buf(), p.to_path_buf())
    }

    #[test]
    fn an_input_is_never_an_output() {
        let d = dir("input");
        let spec = d.join("s.sw");
        std::fs::write(&spec, "x").unwrap();
        // The same path, another spelling of it, and a link to it.
        let other = d.join(".").join("s.sw");
        let link = d.join("link.bin");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&spec, &link).unwrap();
        for out in [&spec, &other, &link] {
            let e = check(&[&spec], &[pair(out)]).unwrap_err();
            assert!(e.contains("it is the input"), "{e}");
        }
        assert!(check(&[&spec], &[pair(&d.join("c.bin"))]).is_ok());
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn companions_and_outputs_do_not_collide() {
        let d = dir("collide");
        // `spec.h` as the spec, `-o spec.c`: the header would overwrite it.
        let spec = d.join("spec.h");
        std::fs::write(&spec, "x").unwrap();
        let c = d.join("spec.c");
        let files: Vec<_> = files_of(&c, Format::C, &[], None)
            .into_iter()
            .map(|f| (f, c.clone()))
            .collect();
        let e = check(&[&spec], &files).unwrap_err();
        assert!(e.contains("written for") && e.contains("input"), "{e}");
        // Two outputs naming one new file.
        let a = d.join("a.json");
        let e = check(&[], &[pair(&a), pair(&d.join("./a.json"))]).unwrap_err();
        assert!(e.contains("same file"), "{e}");
        // SCOTS's per-mode files.
        let modes = vec!["1".to_string(), "2".to_string()];
        let files = files_of(&d.join("p.scs"), Format::Scots, &modes, Some(2));
        let names: Vec<_> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "p_mode1_i0.scs",
                "p_mode1_i1.scs",
                "p_mode2_i0.scs",
                "p_mode2_i1.scs"
            ]
        );
        std::fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_missing_directory_is_refused_before_the_work() {
        let e = check(&[], &[pair(Path::new("/nonexistent/d/x.bin"))]).unwrap_err();
        assert!(e.contains("/nonexistent/d"), "{e}");
        let d = dir("isdir");
        let e = check(&[], &[pair(&d)]).unwrap_err();
        assert!(e.contains("directory"), "{e}");
        std::fs::remove_dir_all(&d).ok();
    }
}
