//! The memory budget: what the trainer may allocate, in all, for data that
//! grows with its input (kernel caches and kernel matrices, records
//! preallocated from `--trials`, files read into memory).
//!
//! The budget is one number for the whole process ([`set`], from
//! `--memory`; by default [`svrl_io::memory::default_budget`]: half of the
//! machine's memory, at most what is available at start). Structures that
//! grow with the data hold a [`Reservation`], grown *before* the memory is
//! allocated: the reservations of all threads together (the runs of an
//! experiment) never pass the budget, and the one that would gets a
//! [`BudgetError`] saying how much was asked, how much is left, and how
//! large the input may be.

use std::sync::atomic::{AtomicU64, Ordering};

static BUDGET: AtomicU64 = AtomicU64::new(0);
static IN_USE: AtomicU64 = AtomicU64::new(0);

/// Sets the budget in bytes (`--memory`).
pub fn set(bytes: u64) {
    BUDGET.store(bytes.max(1), Ordering::Relaxed);
}

/// The budget in bytes (the default if [`set`] was not called).
#[must_use]
pub fn get() -> u64 {
    match BUDGET.load(Ordering::Relaxed) {
        0 => {
            let d = svrl_io::memory::default_budget().max(1);
            // Another thread may have set it meanwhile; keep theirs.
            let _ = BUDGET.compare_exchange(0, d, Ordering::Relaxed, Ordering::Relaxed);
            BUDGET.load(Ordering::Relaxed)
        }
        b => b,
    }
}

/// What is reserved now, over all threads.
#[must_use]
pub fn in_use() -> u64 {
    IN_USE.load(Ordering::Relaxed)
}

/// A reservation or a check would pass the memory budget.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "{what}: {} needed, more than the {} left of the memory budget of {} (--memory){}",
    svrl_io::memory::human(*need),
    svrl_io::memory::human(*left),
    svrl_io::memory::human(*budget),
    hint.as_ref().map_or(String::new(), |h| format!(": {h}"))
)]
pub struct BudgetError {
    /// What needs the memory.
    pub what: String,
    /// Bytes it needs in all.
    pub need: u64,
    /// Bytes it may have: what is left of the budget (with what it
    /// already holds).
    pub left: u64,
    /// The budget.
    pub budget: u64,
    /// How large the input may be, when known.
    pub hint: Option<String>,
}

/// Checks that `need` bytes fit in what is left of the budget, without
/// reserving them (for a one-off allocation at an entry point).
///
/// # Errors
///
/// A [`BudgetError`] with `what` and `hint` (`hint` gets the bytes left).
pub fn check(
    what: impl FnOnce() -> String,
    need: u64,
    hint: impl FnOnce(u64) -> Option<String>,
) -> Result<(), BudgetError> {
    let budget = get();
    let left = budget.saturating_sub(in_use());
    if need <= left {
        Ok(())
    } else {
        Err(BudgetError {
            what: what(),
            need,
            left,
            budget,
            hint: hint(left),
        })
    }
}

/// Bytes reserved by one structure; released when dropped.
#[derive(Debug, Default)]
pub struct Reservation {
    bytes: u64,
}

impl Reservation {
    /// Nothing reserved.
    #[must_use]
    pub fn new() -> Self {
        Self { bytes: 0 }
    }

    /// Bytes held.
    #[must_use]
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// Makes the reservation `bytes` in all (growing it only if the budget
    /// allows; shrinking always succeeds).
    ///
    /// # Errors
    ///
    /// A [`BudgetError`] (`what`, and `hint` given the bytes this
    /// reservation could reach); the reservation is left as it was.
    pub fn resize(
        &mut self,
        bytes: u64,
        what: impl FnOnce() -> String,
        hint: impl FnOnce(u64) -> Option<String>,
    ) -> Result<(), BudgetError> {
        if bytes <= self.bytes {
            IN_USE.fetch_sub(self.bytes - bytes, Ordering::Relaxed);
            self.bytes = bytes;
            return Ok(());
        }
        let budget = get();
        let delta = bytes - self.bytes;
        let r = IN_USE.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |used| {
            used.checked_add(delta).filter(|&u| u <= budget)
        });
        match r {
            Ok(_) => {
                self.bytes = bytes;
                Ok(())
            }
            Err(used) => {
                // What this reservation could reach: what it holds and
                // what is left.
                let reach = self.bytes + budget.saturating_sub(used);
                Err(BudgetError {
                    what: what(),
                    need: bytes,
                    left: reach,
                    budget,
                    hint: hint(reach),
                })
            }
        }
    }
}

impl Clone for Reservation {
    /// A clone holds as much again (counted even past the budget: a clone
    /// of data that exists is not refused).
    fn clone(&self) -> Self {
        IN_USE.fetch_add(self.bytes, Ordering::Relaxed);
        Self { bytes: self.bytes }
    }
}

impl Drop for Reservation {
    fn drop(&mut self) {
        IN_USE.fetch_sub(self.bytes, Ordering::Relaxed);
    }
}

/// Parses a size: a number of bytes, or with a unit `K`/`KiB`, `M`/`MiB`,
/// `G`/`GiB`, `T`/`TiB` (powers of 1024), e.g. `512MiB`, `8G`.
///
/// # Errors
///
/// A message naming the value.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let n: f64 = num
        .parse()
        .map_err(|_| format!("`{s}` is not a size (e.g. 512MiB, 8GiB)"))?;
    let mult: u64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1,
        "k" | "kib" | "kb" => 1 << 10,
        "m" | "mib" | "mb" => 1 << 20,
        "g" | "gib" | "gb" => 1 << 30,
        "t" | "tib" | "tb" => 1 << 40,
        _ => return Err(format!("`{s}`: unknown unit (use KiB, MiB, GiB or TiB)")),
    };
    let bytes = n * mult as f64;
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("`{s}` is not a size from 1 byte to 16 EiB"));
    }
    Ok(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse() {
        assert_eq!(parse_size("512MiB"), Ok(512 << 20));
        assert_eq!(parse_size("1.5G"), Ok(3 << 29));
        assert_eq!(parse_size("100"), Ok(100));
        assert!(parse_size("0").is_err());
        assert!(parse_size("lots").is_err());
        assert!(parse_size("5 parsecs").is_err());
        assert!(parse_size("99999999999T").is_err());
    }

    #[test]
    fn reservations_count_against_the_budget_and_are_released() {
        // Alone in this test binary's process-wide state would be racy with
        // other tests that reserve; only differences are checked.
        let before = in_use();
        let mut r = Reservation::new();
        r.resize(1000, || "x".into(), |_| None).unwrap();
        assert!(in_use() >= before + 1000);
        let e = r
            .resize(
                u64::MAX / 2,
                || "the kernel caches".into(),
                |_| Some("hint".into()),
            )
            .unwrap_err();
        assert_eq!(r.bytes(), 1000, "a refused resize keeps the reservation");
        let msg = e.to_string();
        assert!(msg.starts_with("the kernel caches: "), "{msg}");
        assert!(msg.contains("(--memory): hint"), "{msg}");
        drop(r);
    }
}
