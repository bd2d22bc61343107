//! The host's decision clock: a [`Clock`] over [`std::time::Instant`] that
//! counts nanoseconds, standing in for the firmware's hardware counter.

use std::time::Instant;

use svrl_core::control::Clock;

/// Nanoseconds since the clock was created (monotonic).
#[derive(Debug, Clone, Copy)]
pub struct InstantClock {
    origin: Instant,
}

impl InstantClock {
    /// A clock reading 0 now.
    pub fn new() -> Self {
        Self {
            origin: Instant::now(),
        }
    }
}

impl Default for InstantClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for InstantClock {
    fn now(&mut self) -> u64 {
        // Saturates after ~584 years.
        u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_monotonic() {
        let mut c = InstantClock::new();
        let a = c.now();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let b = c.now();
        assert!(b >= a + 1_000_000, "{a} {b}");
    }
}
