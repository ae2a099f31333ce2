//! The memory one run may plan to hold: half the memory the operating system
//! reports as available (`MemAvailable` in `/proc/meminfo`), or
//! [`FALLBACK_MEMORY_BYTES`] where that cannot be read. Sizes (replay buffers,
//! search trees, batches) are checked against it before any allocation, so that a
//! run does not run out of memory halfway (the allocator aborts, exit code 134, no
//! clean checkpoint).

/// The memory assumed available when the system does not say: 4 GiB.
pub const FALLBACK_MEMORY_BYTES: u64 = 4 << 30;

/// Bytes of memory available to the process, as the system reports it.
pub fn available_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<u64>().ok())
        })
        .map_or(FALLBACK_MEMORY_BYTES, |kb| kb.saturating_mul(1024))
}

/// The most one run may plan to hold: half of [`available_memory`].
pub fn memory_budget() -> u64 {
    available_memory() / 2
}

/// `bytes` in the largest unit that keeps it readable.
pub fn human_bytes(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KB", "MB", "GB", "TB", "PB"];
    let mut v = bytes;
    let mut unit = 0;
    while v >= 1000.0 && unit + 1 < UNITS.len() {
        v /= 1000.0;
        unit += 1;
    }
    format!("{v:.1} {}", UNITS[unit])
}

/// An error unless `bytes` fits the budget; the message names `field` and `value`.
pub fn check_memory(field: &str, value: &str, bytes: f64, budget: u64) -> Result<(), String> {
    if bytes > budget as f64 {
        return Err(format!(
            "{field}: {value} needs about {} of memory, more than this machine can give one \
             run ({}, half the memory available)",
            human_bytes(bytes),
            human_bytes(budget as f64)
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budget_and_messages() {
        assert!(available_memory() > 0);
        assert_eq!(memory_budget(), available_memory() / 2);
        assert_eq!(human_bytes(40e9), "40.0 GB");
        assert_eq!(human_bytes(999.0), "999.0 B");
        assert!(check_memory("x", "1", 5.0, 5).is_ok());
        let err = check_memory("buffer", "10", 10.0, 5).unwrap_err();
        assert!(err.starts_with("buffer: 10 needs about 10.0 B"), "{err}");
    }
}
