//! Large working buffers, allocated so that the kernel maps each page once.
//!
//! `vec![0; n]` asks the allocator for zeroed memory, which for a large buffer is a fresh
//! mapping whose pages are not yet backed. When such a buffer is *read* before it is written
//! (a counter incremented, a flag tested, a mask or-ed into), each page is first mapped to the
//! shared zero page and then, on the first write, copied: a second fault, and in a
//! multithreaded process a TLB shootdown on every other core. Measured on `swc synth
//! specs/boost.sw`, that path was 9 % of the run. [`zeroed`] writes the zeros itself, so every
//! page takes one write fault and nothing else.
//!
//! The buffers that grow with the lattice (masks, tables, steps, bit sets) are allocated here,
//! and *fallibly*: where the allocator refuses one (an address-space limit such as `ulimit -v`,
//! strict overcommit, a request beyond RAM and swap), the work is abandoned with an
//! [`Exhausted`] payload that [`guard`] turns into an error, instead of the process aborting.
//! Unwinding is the way out because these buffers are allocated deep inside parallel stages
//! that have no error path; [`guard`] catches only this payload, and a real panic goes on.

/// A buffer of `bytes` bytes that the allocator refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Exhausted {
    /// The size of the refused request.
    pub bytes: u128,
}

/// Abandons the current work for want of `bytes` bytes (caught by [`guard`]).
fn exhausted(bytes: u128) -> ! {
    std::panic::panic_any(Exhausted { bytes })
}

/// An empty vector with room for `n` elements, or the work abandoned with [`Exhausted`].
pub fn with_capacity<T>(n: usize) -> Vec<T> {
    let mut v = Vec::new();
    if v.try_reserve_exact(n).is_err() {
        exhausted(n as u128 * std::mem::size_of::<T>().max(1) as u128);
    }
    v
}

/// A vector of `n` copies of `value`, every page written once before it is returned.
pub fn filled<T: Copy>(n: usize, value: T) -> Vec<T> {
    let mut v = with_capacity(n);
    v.resize(n, value);
    v
}

/// `vec![0; n]` (pages mapped lazily, at their first write), for a buffer that is written before
/// it is read; the request is first tried fallibly, so that a refusal is [`Exhausted`].
pub fn lazy_zeroed<T: Copy + Default>(n: usize) -> Vec<T> {
    drop(with_capacity::<T>(n));
    vec![T::default(); n]
}

/// Requests up to this size are not tried by [`available`]. glibc's malloc serves a request
/// above its mmap threshold (128 KiB at first) from a fresh mapping, and returning one of at most
/// 32 MiB raises the threshold to its size: afterwards every buffer up to that size comes from
/// the heap, where freed memory stays resident. A probe of the paper's dwell example (17 MB)
/// thus lifted its peak RSS from 15.5 to 16.8 MiB (measured with `MALLOC_MMAP_THRESHOLD_` fixed
/// and not). A refusal of a smaller request is still caught, by the buffers' own fallible
/// allocation, and such work is short.
const PROBED_FROM: u128 = 32 << 20;

/// Whether `bytes` bytes can be had at all right now: a request of that size, made and returned
/// untouched (so it costs no page). The driver asks it for the whole estimate before the long
/// work, so that a limit below the estimate is reported at once, not midway. Estimates of at
/// most [`PROBED_FROM`] bytes are not tried (they answer `Ok`).
pub fn available(bytes: u128) -> Result<(), Exhausted> {
    if bytes <= PROBED_FROM {
        return Ok(());
    }
    let mut v: Vec<u8> = Vec::new();
    match usize::try_from(bytes) {
        Ok(b) if v.try_reserve_exact(b).is_ok() => Ok(()),
        _ => Err(Exhausted { bytes }),
    }
}

/// Runs `f`; a buffer of this module that could not be allocated, on this thread or on a
/// rayon worker it waited for, is returned as `Err` (any other panic is resumed).
pub fn guard<T>(f: impl FnOnce() -> T) -> Result<T, Exhausted> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(v) => Ok(v),
        Err(payload) => match payload.downcast::<Exhausted>() {
            Ok(e) => Err(*e),
            Err(other) => std::panic::resume_unwind(other),
        },
    }
}

/// Installs a panic hook that says nothing about [`Exhausted`] (the caller of [`guard`] reports
/// it as an error) and leaves every other panic to the previous hook.
pub fn quiet_when_exhausted() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if info.payload().downcast_ref::<Exhausted>().is_none() {
            previous(info)
        }
    }));
}

/// A vector of `n` zeros (`T::default()`), written, not lazily mapped: see the module docs.
pub fn zeroed<T: Copy + Default>(n: usize) -> Vec<T> {
    filled(n, T::default())
}

/// What this process may still allocate under its own limits, beside the machine's RAM: the
/// address-space limit (`ulimit -v`, RLIMIT_AS) less what is mapped already, and the cgroup's
/// memory limit (v2 `memory.max`, v1 `memory.limit_in_bytes`) less its usage; the smaller, and
/// which limit it is. `None` when neither is set (or on a system without /proc). A budget above
/// it would be refused by the allocator midway, or the process killed by the cgroup.
pub fn process_limit() -> Option<(u128, &'static str)> {
    let address_space = limits_field("Max address space").and_then(|limit| {
        let mapped = status_field("VmSize").unwrap_or(0);
        Some((
            limit.checked_sub(mapped)?,
            "the address-space limit (ulimit -v)",
        ))
    });
    let cgroup =
        cgroup_headroom(std::path::Path::new("/")).map(|b| (b, "the cgroup's memory limit"));
    match (address_space, cgroup) {
        (Some(a), Some(c)) => Some(if a.0 <= c.0 { a } else { c }),
        (a, c) => a.or(c),
    }
}

/// The soft limit of a row of /proc/self/limits, in bytes (`None` if unlimited).
fn limits_field(row: &str) -> Option<u128> {
    let text = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = text.lines().find(|l| l.starts_with(row))?;
    line[row.len()..].split_whitespace().next()?.parse().ok()
}

/// A `kB` field of /proc/self/status, in bytes.
fn status_field(field: &str) -> Option<u128> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    let kb: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// The cgroup memory limit less the usage, for this process's cgroup and its ancestors (the
/// smallest), v2 or v1; `None` when no limit is set. `fs` is the file system's root (`/`; a
/// test points it at a fake tree of /proc/self/cgroup and /sys/fs/cgroup).
fn cgroup_headroom(fs: &std::path::Path) -> Option<u128> {
    let groups = std::fs::read_to_string(fs.join("proc/self/cgroup")).ok()?;
    let read = |p: &std::path::Path| -> Option<u128> {
        std::fs::read_to_string(p).ok()?.trim().parse::<u128>().ok()
    };
    let mut best: Option<u128> = None;
    for line in groups.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next()?, parts.next()?, parts.next()?);
        let (mount, limit_file, usage_file) = match controllers {
            "" => ("sys/fs/cgroup", "memory.max", "memory.current"),
            c if c.split(',').any(|c| c == "memory") => (
                "sys/fs/cgroup/memory",
                "memory.limit_in_bytes",
                "memory.usage_in_bytes",
            ),
            _ => continue,
        };
        let root = fs.join(mount);
        let root = root.as_os_str();
        // The process's own group, then each ancestor up to the mount's root.
        let mut dir = std::path::PathBuf::from(root).join(path.trim_start_matches('/'));
        loop {
            if let Some(limit) = read(&dir.join(limit_file)) {
                // v1 writes "no limit" as a number near 2^63.
                if limit < 1 << 60 {
                    let used = read(&dir.join(usage_file)).unwrap_or(0);
                    let room = limit.saturating_sub(used);
                    best = Some(best.map_or(room, |b| b.min(room)));
                }
            }
            if dir.as_os_str().len() <= root.len() || !dir.pop() {
                break;
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    /// A fake file system root holding `files` (relative path, contents).
    fn fake_root(name: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
        let root = std::env::temp_dir().join(format!("swc-cgroup-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        for (path, text) in files {
            let p = root.join(path);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, text).unwrap();
        }
        root
    }

    #[test]
    fn the_cgroup_headroom_is_the_tightest_limit_less_usage() {
        const GIB: u128 = 1 << 30;
        // v2: the process's group is unlimited ("max"), its parent allows 4 GiB of which
        // 1 GiB is used, the grandparent 8 GiB: 3 GiB of room.
        let v2 = fake_root(
            "v2",
            &[
                ("proc/self/cgroup", "0::/a/b/c\n"),
                ("sys/fs/cgroup/a/b/c/memory.max", "max\n"),
                ("sys/fs/cgroup/a/b/c/memory.current", "12345\n"),
                ("sys/fs/cgroup/a/b/memory.max", &format!("{}\n", 4 * GIB)),
                ("sys/fs/cgroup/a/b/memory.current", &format!("{}\n", GIB)),
                ("sys/fs/cgroup/a/memory.max", &format!("{}\n", 8 * GIB)),
                ("sys/fs/cgroup/a/memory.current", "0\n"),
            ],
        );
        assert_eq!(super::cgroup_headroom(&v2), Some(3 * GIB));
        // v1: the memory controller's line among others; v1's "no limit" (near 2^63) is none.
        let v1 = fake_root(
            "v1",
            &[
                (
                    "proc/self/cgroup",
                    "12:cpu,cpuacct:/x\n4:memory:/docker/id\n1:name=systemd:/x\n",
                ),
                (
                    "sys/fs/cgroup/memory/docker/id/memory.limit_in_bytes",
                    &format!("{}\n", 2 * GIB),
                ),
                (
                    "sys/fs/cgroup/memory/docker/id/memory.usage_in_bytes",
                    &format!("{}\n", GIB / 2),
                ),
                (
                    "sys/fs/cgroup/memory/docker/memory.limit_in_bytes",
                    "9223372036854771712\n",
                ),
            ],
        );
        assert_eq!(super::cgroup_headroom(&v1), Some(3 * GIB / 2));
        // Usage past the limit leaves no room (not an underflow).
        let full = fake_root(
            "full",
            &[
                ("proc/self/cgroup", "0::/g\n"),
                ("sys/fs/cgroup/g/memory.max", "1000\n"),
                ("sys/fs/cgroup/g/memory.current", "5000\n"),
            ],
        );
        assert_eq!(super::cgroup_headroom(&full), Some(0));
        // No limit anywhere, or no /proc at all: none.
        let none = fake_root(
            "none",
            &[
                ("proc/self/cgroup", "0::/\n"),
                ("sys/fs/cgroup/memory.current", "5000\n"),
            ],
        );
        assert_eq!(super::cgroup_headroom(&none), None);
        assert_eq!(super::cgroup_headroom(&none.join("nowhere")), None);
        for root in [v2, v1, full, none] {
            let _ = std::fs::remove_dir_all(root);
        }
    }

    #[test]
    fn filled_and_zeroed_have_the_values() {
        assert_eq!(super::zeroed::<u32>(5), vec![0; 5]);
        assert_eq!(super::filled(3, 7u8), vec![7, 7, 7]);
        assert!(super::zeroed::<bool>(0).is_empty());
    }

    #[test]
    fn a_refused_buffer_is_an_error_not_an_abort() {
        super::quiet_when_exhausted();
        // 2⁶² bytes: more than any machine's address space, refused by the allocator.
        let huge = 1usize << 62;
        let e = super::guard(|| super::zeroed::<u8>(huge).len()).unwrap_err();
        assert_eq!(e.bytes, huge as u128);
        // Inside a rayon stage too: the payload crosses the worker boundary.
        use rayon::prelude::*;
        let e = super::guard(|| {
            (0..4usize)
                .into_par_iter()
                .map(|i| super::lazy_zeroed::<u64>(if i == 3 { huge } else { 1 }).len())
                .sum::<usize>()
        })
        .unwrap_err();
        assert_eq!(e.bytes, huge as u128 * 8);
        assert!(super::available(huge as u128).is_err());
        assert!(super::available(1 << 20).is_ok());
        assert_eq!(super::guard(|| super::filled(3, 1u8)), Ok(vec![1, 1, 1]));
    }

    #[test]
    #[should_panic(expected = "a real bug")]
    fn other_panics_go_on() {
        let _ = super::guard(|| panic!("a real bug"));
    }
}
