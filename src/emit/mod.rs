//! Stage 6, emit: every artifact format; only emit writes artifacts (atomically).

pub mod bin;
pub mod c;
pub mod dot;
pub mod outputs;
pub mod plot;
pub mod scots;
pub mod table;
pub mod tree;

/// Writes `bytes` to `path`, never leaving a half-written file under the final name and never
/// replacing what is not a regular file:
///
/// - a symbolic link is followed: its target is what gets replaced (atomically), not the link;
/// - a device or FIFO (`/dev/null`, a pipe) is written through, as `cat > path` would, never
///   replaced by a regular file; a directory is an error;
/// - otherwise the bytes go to a temporary file in the target's directory, created exclusively
///   (`create_new`: an existing file or a planted symlink under that name is never opened) with
///   a name no other process can predict, flushed, renamed over the target, and the directory is
///   synced where the platform allows.
pub fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    write_atomic_with(path, &mut |w| w.write_all(bytes))
}

/// [`write_atomic`] of what `write` streams (through a buffer) instead of bytes in memory: the
/// text artifacts of large controllers are never held whole.
pub fn write_atomic_with(
    path: &std::path::Path,
    write: &mut dyn FnMut(&mut dyn std::io::Write) -> std::io::Result<()>,
) -> std::io::Result<()> {
    use std::io::Write;
    let target = resolve_links(path)?;
    if let Ok(meta) = std::fs::metadata(&target) {
        if meta.is_dir() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "is a directory",
            ));
        }
        if !meta.is_file() {
            let f = std::fs::OpenOptions::new().write(true).open(&target)?;
            let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
            write(&mut w)?;
            return w.flush();
        }
    }
    let name = target
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let mut attempt = 0;
    let (tmp, mut f) = loop {
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(
            ".{}.{:016x}.tmp",
            std::process::id(),
            unpredictable()
        ));
        let tmp = target.with_file_name(tmp_name);
        // The list is held across the creation: an interrupt's `remove_pending` runs before it
        // (no file yet) or after the file is listed (and removes it), never in between — which
        // left a temporary file once in CI (a signal between the open and the push).
        let mut list = pending();
        // And after an interrupt's `remove_pending` no temporary file is created at all (the
        // process is about to exit: a file created now would be left behind).
        if INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted",
            ));
        }
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => {
                list.push(tmp.clone());
                drop(list);
                break (tmp, f);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 16 => {
                attempt += 1;
            }
            Err(e) => return Err(e),
        }
    };
    let result = (|| {
        // A file replaced keeps its permissions, and its owner where the process may set it
        // (root may; others get ENOTSUP or EPERM, which leaves the owner as the process's).
        if let Ok(old) = std::fs::metadata(&target) {
            f.set_permissions(old.permissions())?;
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                let _ = std::os::unix::fs::fchown(&f, Some(old.uid()), Some(old.gid()));
            }
        }
        let mut w = std::io::BufWriter::with_capacity(1 << 16, &mut f);
        write(&mut w)?;
        w.flush()?;
        drop(w);
        f.sync_all()?;
        drop(f);
        // Inside a batch the rename waits for the batch's commit (the temporary file stays
        // pending until then).
        if let Some(staged) = staging().as_mut() {
            staged.push((tmp.clone(), target.clone()));
            return Ok(());
        }
        // Held across the rename, so that an interrupt's `remove_pending` runs before it (and
        // removes the temporary file) or after it (and finds it gone from the list).
        let mut list = pending();
        let renamed = std::fs::rename(&tmp, &target);
        list.retain(|p| p != &tmp);
        renamed
    })();
    match result {
        Ok(()) => {
            if staging().is_none() {
                sync_parent(&target);
            }
            Ok(())
        }
        Err(e) => {
            pending().retain(|p| p != &tmp);
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The temporary files [`write_atomic`] is writing now: removed by [`remove_pending`] when the
/// process is interrupted (the CLI's Ctrl-C handler), so that an interrupt leaves neither a
/// partial file under the final name (the rename is atomic) nor a temporary one.
static PENDING: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<std::path::PathBuf>> {
    PENDING.lock().unwrap_or_else(|e| e.into_inner())
}

/// The (temporary file, target) pairs written inside the [`all_or_none`] running now, renamed
/// when it ends well (`None`: no batch, each write renames its own file).
static STAGING: std::sync::Mutex<Option<Vec<(std::path::PathBuf, std::path::PathBuf)>>> =
    std::sync::Mutex::new(None);

fn staging() -> std::sync::MutexGuard<'static, Option<Vec<(std::path::PathBuf, std::path::PathBuf)>>>
{
    STAGING.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `write`, whose [`write_atomic`]s all land together or not at all (issue 27): each
/// writes its temporary file as usual, and only when `write` returns `Ok` are they renamed to
/// their targets, one after the other while the pending list is held, so that an interrupt
/// (the CLI's Ctrl-C handler, [`remove_pending`]) either removes every temporary file before
/// the first rename or comes after the last. On an error every temporary file is removed and
/// no target is touched. (A device or FIFO target is written through at once; it has no
/// temporary file.) Not reentrant: batches run one at a time.
pub fn all_or_none<T>(write: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    *staging() = Some(Vec::new());
    let result = write();
    let staged = staging().take().unwrap_or_default();
    let discard = |staged: &[(std::path::PathBuf, std::path::PathBuf)]| {
        let mut list = pending();
        for (tmp, _) in staged {
            let _ = std::fs::remove_file(tmp);
            list.retain(|p| p != tmp);
        }
    };
    let value = match result {
        Ok(v) => v,
        Err(e) => {
            discard(&staged);
            return Err(e);
        }
    };
    let mut list = pending();
    for (k, (tmp, target)) in staged.iter().enumerate() {
        if let Err(e) = std::fs::rename(tmp, target) {
            // The ones before are in place already (a rename cannot be undone as one step);
            // the rest are removed.
            for (tmp, _) in &staged[k..] {
                let _ = std::fs::remove_file(tmp);
            }
            list.retain(|p| !staged.iter().any(|(t, _)| t == p));
            return Err(format!("cannot write `{}`: {e}", target.display()));
        }
        list.retain(|p| p != tmp);
    }
    drop(list);
    for (_, target) in &staged {
        sync_parent(target);
    }
    Ok(value)
}

/// Removes every temporary file a [`write_atomic`] in progress has created (for a signal
/// handler about to exit; the writes themselves are abandoned). A file already renamed to its
/// final name is not among them.
pub fn remove_pending() {
    let mut list = pending();
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
    for tmp in list.drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
}

/// Set by [`remove_pending`] (under the list's lock): no temporary file is created after it.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// `path` with symbolic links followed (a dangling link resolves to where it points); `path`
/// itself when it is not a link or does not exist.
fn resolve_links(path: &std::path::Path) -> std::io::Result<std::path::PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(std::io::Error::other("too many levels of symbolic links"))
}

/// 64 bits no other process can guess in advance: the clock, the process, a counter and an
/// address, mixed (the name only has to be unpredictable; `create_new` makes it safe).
fn unpredictable() -> u64 {
    use std::hash::{BuildHasher, Hasher};
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u64(COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed));
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    h.write_usize(&COUNTER as *const _ as usize);
    h.finish()
}

/// Makes a rename durable where the platform allows it (best effort: the file under the final
/// name is complete either way).
fn sync_parent(path: &std::path::Path) {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => std::path::Path::new("."),
        };
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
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
    /// The decision trees as JSON (`ctrl.tree.json`).
    TreeJson,
    /// The decision trees as Graphviz (`ctrl.tree.dot`).
    TreeDot,
    /// The C controller with the decision trees instead of the table (`ctrl.tree.c`).
    TreeC,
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
            "tree.json" => Format::TreeJson,
            "tree.dot" | "tree.gv" => Format::TreeDot,
            "tree.c" | "tree.h" => Format::TreeC,
            _ => return None,
        })
    }

    /// The format of `path`: `forced` if given, else its extension.
    pub fn of(path: &std::path::Path, forced: Option<&str>) -> Result<Format, String> {
        let name = match forced {
            Some(f) => f.to_string(),
            None => {
                let ext = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .unwrap_or("")
                    .to_string();
                // `ctrl.tree.json`: the tree formats have a double extension.
                let inner = path
                    .file_stem()
                    .map(std::path::Path::new)
                    .and_then(|s| s.extension())
                    .and_then(|e| e.to_str());
                // (Only where that names a tree format: `x.tree.bin` is still a ctrl.bin.)
                match inner {
                    Some(t)
                        if t.eq_ignore_ascii_case("tree")
                            && Format::named(&format!("tree.{ext}")).is_some() =>
                    {
                        format!("tree.{ext}")
                    }
                    _ => ext,
                }
            }
        };
        Format::named(&name).ok_or_else(|| match forced {
            Some(f) => format!(
                "unknown format `{f}` (--format): use one of bin, json, csv, c, scots, dot, png, svg, tree.json, tree.dot, tree.c"
            ),
            None => format!(
                "cannot tell the format of `{}` (`{name}`): use one of the extensions bin, json, csv, c, scots, dot, png, svg, tree.json, tree.dot, tree.c, or --format",
                path.display()
            ),
        })
    }
}

/// Bytes the requested artifacts need in memory beyond the controller while they are written
/// (an upper estimate, for the memory guard: `certify::memory_estimate` counts ctrl.bin).
///
/// - JSON, CSV and the tree JSON are streamed, and DOT is bounded by its own limit: next to
///   nothing.
/// - The C source and SCOTS files are built as text first: "0x00," per table byte and up to 11
///   characters of steps per state (C), a row of up to 11 + 4·m characters per state (SCOTS).
/// - The decision trees (built once for every tree artifact) are only known after synthesis, so
///   their worst case is counted: a tree has at most one leaf per index it labels (the symbolic
///   states; for a `keep` decision tree without dwell, states × modes: `leaves`), so at most
///   twice that in nodes, in a vector that may be twice full — for the decision, the winning and (with a
///   target) the steps tree; their check rebuilds the controller's table; a steps tree also
///   numbers each state's steps (4 bytes) and counts them in histograms of at most
///   `closed_loop::tree::HISTOGRAM_LIMIT`. The tree C source adds a renumbered copy of the trees
///   and at most 64 characters per node, the tree DOT at most 160 characters per node plus the
///   names in its labels (twice, escaped).
pub fn memory_estimate(
    c: &crate::certify::Certified,
    formats: &[Format],
    leaves: crate::closed_loop::tree::Leaves,
) -> u128 {
    artifacts_estimate(
        &c.system,
        c.symbolic_states,
        c.dwell_steps.is_some(),
        formats,
        leaves,
    )
}

/// [`memory_estimate`] for a controller of `system` with `states` symbolic states (on the
/// lattice or on cells).
pub fn artifacts_estimate(
    system: &crate::model::System,
    states: u128,
    dwell: bool,
    formats: &[Format],
    leaves: crate::closed_loop::tree::Leaves,
) -> u128 {
    let m = system.modes.len() as u128;
    let table = states.saturating_mul(m).div_ceil(8);
    let steps = if system.problem == crate::vocab::Problem::Safety {
        0
    } else {
        states.saturating_mul(11)
    };
    let target = system.problem != crate::vocab::Problem::Safety;
    // Labelled indices of the trees: decision (with `keep`, up to states × modes), winning,
    // steps.
    let decision = if leaves == crate::closed_loop::tree::Leaves::Keep && !dwell {
        states.saturating_mul(m)
    } else {
        states
    };
    let labelled = decision.saturating_add(states.saturating_mul(1 + u128::from(target)));
    let nodes = labelled.saturating_mul(2);
    let node = std::mem::size_of::<crate::closed_loop::tree::Node>() as u128;
    let names: u128 = system
        .states
        .iter()
        .map(|v| v.name.len() as u128)
        .sum::<u128>()
        + system
            .modes
            .iter()
            .map(|p| p.name.len() as u128 + 2)
            .sum::<u128>();
    let mut total = 0u128;
    if formats
        .iter()
        .any(|f| matches!(f, Format::TreeJson | Format::TreeDot | Format::TreeC))
    {
        let bytes = states.saturating_mul(m.div_ceil(8));
        let steps_tree = if target {
            states
                .saturating_mul(4)
                .saturating_add(crate::closed_loop::tree::HISTOGRAM_LIMIT)
        } else {
            0
        };
        total = nodes
            .saturating_mul(2 * node)
            .saturating_add(bytes)
            .saturating_add(steps_tree);
    }
    for format in formats {
        let text = match format {
            Format::C => table.saturating_mul(6).saturating_add(steps),
            Format::Scots => states.saturating_mul(11 + 4 * m),
            Format::TreeC => nodes.saturating_mul(node + 64),
            Format::TreeDot => nodes.saturating_mul(160 + 4 * names),
            _ => 0,
        };
        total = total.saturating_add(text);
    }
    total
}

/// ctrl.c and ctrl.h side by side (ctrl.tree.c and ctrl.tree.h) from `emit(header name)`;
/// the files written.
fn write_c_pair(
    path: &std::path::Path,
    emit: impl FnOnce(&str) -> (String, String),
) -> Result<Vec<std::path::PathBuf>, String> {
    let source = path.with_extension("c");
    let header = path.with_extension("h");
    let header_name = header
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "ctrl.h".into());
    let (h, c) = emit(&header_name);
    write_atomic(&header, h.as_bytes())
        .map_err(|e| format!("cannot write `{}`: {e}", header.display()))?;
    write_atomic(&source, c.as_bytes())
        .map_err(|e| format!("cannot write `{}`: {e}", source.display()))?;
    Ok(vec![header, source])
}

/// Writes the artifacts of a controller on cells (issue 31): ctrl.bin, the CSV (cell
/// centres), the C controller, SCOTS files, maps and the decision trees (JSON, DOT, C; their
/// leaves hold `leaves`); the JSON table and the transitions' DOT are refused before the work
/// (`cells_format`).
pub fn write_cover_artifacts(
    ctl: &crate::closed_loop::controller::Controller,
    system: &crate::model::System,
    outputs: &[(std::path::PathBuf, Format)],
    leaves: crate::closed_loop::tree::Leaves,
) -> Result<Vec<std::path::PathBuf>, String> {
    write_each(ctl, system, None, outputs, leaves)
}

/// Why `format` cannot hold a controller on cells (`None`: it can; see
/// `write_cover_artifacts`).
pub fn cells_format(format: Format) -> Option<String> {
    match format {
        Format::Json | Format::Dot => Some(format!(
            "the {} output does not take controllers on cells (specs without a \
             certificate): write ctrl.bin, a .csv, C, SCOTS, a picture or the decision trees \
             (.tree.json, .tree.dot, .tree.c)",
            match format {
                Format::Json => "JSON table (it lists lattice points and transitions)",
                _ => "DOT graph (it draws the lattice's transitions)",
            }
        )),
        _ => None,
    }
}

/// Writes every requested artifact of a synthesis; returns the files written.
/// `leaves` is what the leaves of the decision trees hold (tree formats only).
pub fn write_artifacts(
    s: &crate::driver::Synthesis,
    outputs: &[(std::path::PathBuf, Format)],
    leaves: crate::closed_loop::tree::Leaves,
) -> Result<Vec<std::path::PathBuf>, String> {
    write_each(
        &s.controller,
        &s.certified.system,
        Some(&s.certified),
        outputs,
        leaves,
    )
}

/// The artifacts of `ctl`, a controller of `system`: on the lattice with its `certified` spec
/// (the JSON table, the transitions' DOT and the C output read its flows), on cells without.
fn write_each(
    ctl: &crate::closed_loop::controller::Controller,
    system: &crate::model::System,
    certified: Option<&crate::certify::Certified>,
    outputs: &[(std::path::PathBuf, Format)],
    leaves: crate::closed_loop::tree::Leaves,
) -> Result<Vec<std::path::PathBuf>, String> {
    let mut written = Vec::new();
    // The trees, built once for every tree artifact.
    let mut trees: Option<crate::closed_loop::tree::Trees> = None;
    for (path, format) in outputs {
        if matches!(format, Format::TreeJson | Format::TreeDot | Format::TreeC) && trees.is_none() {
            trees = Some(crate::closed_loop::tree::build(ctl, leaves).map_err(|e| e.to_string())?);
        }
        let err = |e: std::io::Error| format!("cannot write `{}`: {e}", path.display());
        match (format, certified) {
            (Format::Bin, _) => bin::write(ctl, path).map_err(err)?,
            (Format::Json, Some(c)) => {
                write_atomic_with(path, &mut |w| table::write_json(c, ctl, w)).map_err(err)?
            }
            (Format::Csv, _) => {
                write_atomic_with(path, &mut |w| table::write_csv(ctl, w)).map_err(err)?
            }
            (Format::Dot, Some(c)) => {
                dot::fits(c, path)?;
                let a = crate::abstraction::build(c);
                let text = dot::dot(&a, ctl)?;
                write_atomic(path, text.as_bytes()).map_err(err)?;
            }
            (Format::Scots, _) => {
                written.extend(scots::write_files(ctl, path)?);
                continue;
            }
            (Format::TreeJson, _) => {
                let t = trees.as_ref().expect("built above");
                write_atomic_with(path, &mut |w| tree::write_json(ctl, t, w)).map_err(err)?
            }
            (Format::TreeDot, _) => {
                let text = tree::dot(ctl, trees.as_ref().expect("built above"));
                write_atomic(path, text.as_bytes()).map_err(err)?;
            }
            (Format::C | Format::TreeC, _) => {
                let tree = if *format == Format::TreeC {
                    trees.as_ref()
                } else {
                    None
                };
                written.extend(write_c_pair(path, |header| match certified {
                    Some(c) => c::emit_with(c, ctl, tree, header),
                    None => c::emit_cells(ctl, tree, header),
                })?);
                continue;
            }
            (Format::Png | Format::Svg, _) => {
                let (map, overlay) = plot::view(ctl, Some(system), (0, 1), &[])
                    .map_err(|e| format!("cannot draw `{}`: {e}", path.display()))?;
                plot::controller_map(&map, path, None, &overlay)
                    .map_err(|e| format!("cannot draw `{}`: {e}", path.display()))?;
            }
            // The lattice-only formats (`cells_format` refuses them before the work).
            (other @ (Format::Json | Format::Dot), None) => {
                return Err(cells_format(*other).unwrap_or_default());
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

/// Whether the file at `path` starts like a tree file (JSON), not like ctrl.bin.
pub fn is_tree_file(path: &std::path::Path) -> bool {
    use std::io::Read as _;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(64).read_to_end(&mut head))
        .is_ok()
        && tree::is_tree(&head)
}

/// Reads a tree file (`ctrl.tree.json`, at most [`tree::LIMIT`] bytes): the controller its
/// trees define, and the trees.
pub fn read_tree_file(path: &std::path::Path) -> Result<Loaded, String> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(tree::LIMIT + 1).read_to_end(&mut bytes))
        .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
    if bytes.len() as u64 > tree::LIMIT {
        return Err(format!(
            "`{}` is larger than a tree file can be (1 GiB)",
            path.display()
        ));
    }
    let budget = crate::driver::default_memory_budget();
    let (controller, trees) = tree::decode(&bytes, budget)
        .map_err(|e| format!("`{}` is not a valid swc tree file: {e}", path.display()))?;
    Ok(Loaded {
        controller,
        trees: Some(trees),
        bytes: bytes.len(),
    })
}

/// A controller file read back: ctrl.bin, or a tree file (`ctrl.tree.json`) with the
/// controller its trees define. `bytes` is the file's length.
pub struct Loaded {
    pub controller: crate::closed_loop::controller::Controller,
    pub trees: Option<crate::closed_loop::tree::Trees>,
    pub bytes: usize,
}

/// Reads a controller file of either kind, told apart by its first bytes (ctrl.bin's magic,
/// or JSON's `{`); reads no more than a ctrl.bin header declares or [`tree::LIMIT`].
pub fn read_controller(path: &std::path::Path) -> Result<Loaded, String> {
    let loaded = if is_tree_file(path) {
        read_tree_file(path)?
    } else {
        let bytes = bin::read_declared(path)
            .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
        let controller = bin::decode(&bytes)
            .map_err(|e| format!("`{}` is not a valid swc controller: {e}", path.display()))?;
        Loaded {
            controller,
            trees: None,
            bytes: bytes.len(),
        }
    };
    if let Some(why) = unprintable_name(&loaded.controller) {
        return Err(format!(
            "`{}` is not a valid swc controller: {why}",
            path.display()
        ));
    }
    Ok(loaded)
}

/// A name that swc never writes and a terminal must not be sent: with a control character
/// (ESC sequences, NUL, newlines), or longer than any spec can declare. Every name of a file
/// swc wrote is an identifier of the spec (docs/language.md), so such a file was edited.
pub fn unprintable_name(c: &crate::closed_loop::controller::Controller) -> Option<String> {
    let names = std::iter::once(("system name", &c.system))
        .chain(c.state_names.iter().map(|n| ("state name", n)))
        .chain(c.mode_names.iter().map(|n| ("mode name", n)));
    for (what, name) in names {
        if let Some(ch) = name.chars().find(|ch| ch.is_control()) {
            return Some(format!(
                "a {what} contains the control character U+{:04X}",
                ch as u32
            ));
        }
        if name.len() > crate::syntax::MAX_NAME_BYTES {
            return Some(format!(
                "a {what} is {} bytes long, more than a spec can declare ({})",
                name.len(),
                crate::syntax::MAX_NAME_BYTES
            ));
        }
    }
    None
}
