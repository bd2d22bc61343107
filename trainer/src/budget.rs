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

/// Parses a size — the one grammar of every size flag (`--memory`,
/// `inspect --flash`): a number of bytes, whole or decimal, optionally
/// followed (spaces allowed) by a binary unit `B`, `K`/`KiB`/`KB`,
/// `M`/`MiB`/`MB`, `G`/`GiB`/`GB`, `T`/`TiB`/`TB`, `P`/`PiB`/`PB` or
/// `E`/`EiB`/`EB` (powers of 1024, case ignored), e.g. `65536`, `64KiB`,
/// `1.5MiB`, `8G`. It must come to a whole number of bytes from 1 to
/// 16 EiB (16 EiB itself is taken as 2⁶⁴ − 1 bytes, the most a count can
/// be).
///
/// # Errors
///
/// A message naming the value and the grammar.
pub fn parse_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (num, unit) = t.split_at(split);
    let (int, frac) = num.split_once('.').unwrap_or((num, ""));
    let not_size = || format!("`{s}` is not a size (e.g. 65536, 64KiB, 1.5MiB, 8GiB)");
    if int.is_empty() && frac.is_empty()
        || !frac.bytes().all(|c| c.is_ascii_digit())
        || int.len() > 30
        || frac.len() > 30
    {
        return Err(not_size());
    }
    let shift = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 0,
        "k" | "kib" | "kb" => 10,
        "m" | "mib" | "mb" => 20,
        "g" | "gib" | "gb" => 30,
        "t" | "tib" | "tb" => 40,
        "p" | "pib" | "pb" => 50,
        "e" | "eib" | "eb" => 60,
        _ => {
            return Err(format!(
                "`{s}`: unknown unit (use B, KiB, MiB, GiB, TiB, PiB or EiB)"
            ));
        }
    };
    // Exactly, in u128: int·2^shift + frac·2^shift / 10^len(frac).
    let whole: u128 = if int.is_empty() {
        0
    } else {
        int.parse().map_err(|_| not_size())?
    };
    let f: u128 = if frac.is_empty() {
        0
    } else {
        frac.parse().map_err(|_| not_size())?
    };
    let scale = 10u128.pow(frac.len() as u32);
    let max = 16u128 << 60;
    let bytes = whole
        .checked_shl(shift)
        .filter(|b| *b <= max)
        .ok_or_else(|| format!("`{s}` is more than 16 EiB"))?;
    let part = f << shift;
    if !part.is_multiple_of(scale) {
        return Err(format!("`{s}` is not a whole number of bytes"));
    }
    let bytes = bytes + part / scale;
    match bytes {
        0 => Err(format!("`{s}` is not a size from 1 byte to 16 EiB")),
        b if b > max => Err(format!("`{s}` is more than 16 EiB")),
        b => Ok(u64::try_from(b).unwrap_or(u64::MAX)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_by_one_grammar() {
        for (text, bytes) in [
            ("512MiB", 512 << 20),
            ("1.5G", 3 << 29),
            ("1.5MiB", 3 << 19),
            ("100", 100),
            ("65536", 65536),
            ("64KiB", 65536),
            ("64K", 65536),
            ("64 kb", 65536),
            ("1MiB", 1 << 20),
            ("0.5KiB", 512),
            (".5K", 512),
            ("2PiB", 2 << 50),
            ("15EiB", 15 << 60),
            ("16EiB", u64::MAX),
        ] {
            assert_eq!(parse_size(text), Ok(bytes), "{text}");
        }
        for (text, needle) in [
            ("0", "from 1 byte"),
            ("0.0MiB", "from 1 byte"),
            ("lots", "not a size"),
            ("", "not a size"),
            ("KiB", "not a size"),
            (".", "not a size"),
            ("1.2.3K", "not a size"),
            ("5 parsecs", "unknown unit"),
            ("64XB", "unknown unit"),
            ("99999999999T", "more than 16 EiB"),
            ("17EiB", "more than 16 EiB"),
            ("16.5EiB", "more than 16 EiB"),
            ("1.5", "whole number of bytes"),
            ("0.1KiB", "whole number of bytes"),
            ("-1K", "not a size"),
        ] {
            let e = parse_size(text).unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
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
