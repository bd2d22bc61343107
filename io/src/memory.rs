//! The default memory budget: what a command may allocate for data that
//! grows with its input, when `--memory` is not given.
//!
//! It is half of the machine's memory (`MemTotal` in `/proc/meminfo`), but
//! no more than the memory available when the command starts
//! (`MemAvailable`), so a run on a busy machine is refused rather than
//! meeting the OOM killer. Without `/proc/meminfo` it is
//! [`FALLBACK_BUDGET`]. Limits on the process lower it further: half of
//! the address-space and data limits (`ulimit -v`, `ulimit -d`) and of the
//! cgroup's `memory.max`, so a refusal comes before a failed allocation.

/// The budget when `/proc/meminfo` cannot be read: 4 GiB.
pub const FALLBACK_BUDGET: u64 = 4 << 30;

/// The value in bytes of `key` (e.g. `MemTotal`) in a `/proc/meminfo` text.
fn meminfo_bytes(text: &str, key: &str) -> Option<u64> {
    text.lines().find_map(|l| {
        let rest = l.strip_prefix(key)?.strip_prefix(':')?;
        let kb: u64 = rest.trim().strip_suffix("kB")?.trim().parse().ok()?;
        kb.checked_mul(1024)
    })
}

/// The budget from a `/proc/meminfo` text (see the module doc).
#[must_use]
pub fn budget_from_meminfo(text: &str) -> Option<u64> {
    let total = meminfo_bytes(text, "MemTotal")?;
    let half = total / 2;
    Some(meminfo_bytes(text, "MemAvailable").map_or(half, |a| half.min(a)))
}

fn rlimit(resource: libc::__rlimit_resource_t) -> Option<u64> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: `r` is a valid rlimit to write into.
    if unsafe { libc::getrlimit(resource, &raw mut r) } != 0 || r.rlim_cur == libc::RLIM_INFINITY {
        return None;
    }
    Some(r.rlim_cur)
}

fn cgroup_max() -> Option<u64> {
    std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// The default budget of this process, now (see the module doc).
#[must_use]
pub fn default_budget() -> u64 {
    let machine = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| budget_from_meminfo(&t))
        .unwrap_or(FALLBACK_BUDGET);
    [
        rlimit(libc::RLIMIT_AS),
        rlimit(libc::RLIMIT_DATA),
        cgroup_max(),
    ]
    .into_iter()
    .flatten()
    .map(|limit| limit / 2)
    .fold(machine, u64::min)
    .max(1)
}

/// `bytes` for a message: `1.5 GiB`, `320 MiB`, `12 KiB`, `100 bytes`.
#[must_use]
pub fn human(bytes: u64) -> String {
    const UNITS: [(&str, u64); 4] = [
        ("TiB", 1 << 40),
        ("GiB", 1 << 30),
        ("MiB", 1 << 20),
        ("KiB", 1 << 10),
    ];
    for (name, size) in UNITS {
        if bytes >= size {
            return format!("{:.1} {name}", bytes as f64 / size as f64);
        }
    }
    format!("{bytes} bytes")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budget_is_half_the_memory_or_what_is_available() {
        let t = "MemTotal:       24000000 kB\nMemFree: 1 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(budget_from_meminfo(t), Some(12_000_000 * 1024));
        let busy = "MemTotal: 24000000 kB\nMemAvailable: 3000000 kB\n";
        assert_eq!(budget_from_meminfo(busy), Some(3_000_000 * 1024));
        assert_eq!(budget_from_meminfo("MemTotal: 8 kB\n"), Some(4096));
        assert_eq!(budget_from_meminfo("nothing"), None);
        assert!(default_budget() > 0);
        assert_eq!(human(3 << 29), "1.5 GiB");
        assert_eq!(human(100), "100 bytes");
    }
}
