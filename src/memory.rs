//! The process's resident memory, for the long runs (`reflector soak`, `window --memory-every`).

/// Resident set size of this process in bytes, from /proc/self/statm (Linux); `None` elsewhere.
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_running_process_has_resident_memory() {
        let bytes = super::resident_bytes().expect("/proc/self/statm");
        assert!(bytes > 1 << 20, "{bytes}");
    }
}
