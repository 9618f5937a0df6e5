//! What the machine can give: the memory checks that refuse a job before it would fill the memory
//! and have the allocator abort the process (an embedding's interpreter with it).

/// `MemAvailable` of `/proc/meminfo` in bytes (what can be allocated without swapping), if the
/// system says.
pub(crate) fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib.saturating_mul(1024))
}
