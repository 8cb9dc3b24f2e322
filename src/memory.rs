//! The process's resident memory, for the long runs (`reflector soak`, `window --memory-every`).

/// Resident set size of this process in bytes, from /proc/self/statm (Linux); `None` elsewhere.
pub fn resident_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[cfg(test)]
mod tests {
    use super::resident_bytes;

    const MIB: u64 = 1 << 20;

    /// VmRSS of /proc/self/status, in bytes: the kernel's figure in kB, independent of statm's
    /// page counts and of the page size `resident_bytes` assumes.
    fn status_rss() -> u64 {
        let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
        let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
        let kb: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        kb * 1024
    }

    /// One try: the rise of `resident_bytes` over 64 MiB written page by page, and then the
    /// reading against VmRSS (with the 64 MiB resident, so a wrong unit shows). Returns
    /// (reading − VmRSS, the rise), in bytes.
    fn measure() -> (i64, u64) {
        let before = resident_bytes().expect("/proc/self/statm");
        // Above glibc's mmap threshold, so fresh pages; each one is written, so each is resident.
        let mut block = vec![0u8; 64 * MIB as usize];
        for page in block.chunks_mut(4096) {
            page[0] = 1;
        }
        std::hint::black_box(&block);
        let after = resident_bytes().expect("/proc/self/statm");
        let agreement = after as i64 - status_rss() as i64;
        drop(block);
        (agreement, after.saturating_sub(before))
    }

    /// The reading is the kernel's resident size and follows an allocation. Other tests of this
    /// process allocate and free meanwhile, so each figure may be off by what they did between
    /// two reads: 4 MiB of disagreement and 8 MiB of a 64 MiB rise are allowed, and one try of
    /// three that meets both passes.
    #[test]
    fn the_reading_is_the_kernels_and_rises_with_touched_memory() {
        let tries: Vec<(i64, u64)> = (0..3).map(|_| measure()).collect();
        let good = |&(agreement, rise): &(i64, u64)| {
            agreement.unsigned_abs() <= 4 * MIB && rise >= 56 * MIB
        };
        assert!(
            tries.iter().any(good),
            "(reading − VmRSS, rise over 64 MiB) in bytes, per try: {tries:?}"
        );
    }
}
