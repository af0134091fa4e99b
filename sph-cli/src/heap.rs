//! The C allocator's settings for a simulation run. A step allocates its
//! neighbour lists, pair data and solver vectors afresh and frees them at
//! its end; with glibc's defaults the freed memory goes back to the kernel
//! (heap trimming, and `munmap` of blocks above the adaptive mmap
//! threshold) and the next step faults every page of it in again, zeroed.
//! Measured with 2 threads (docs/benchmarks.md, session 4): Porous_Float,
//! 800 steps on a pool thread, 0.89-0.92 million page faults and 3.1-4.2 s
//! of system time in 12.6-16.8 s runs with glibc's defaults, 5,100 faults
//! and 1.1 s with the settings below, and a lower peak RSS (25 instead of
//! 28-29 MiB); the 1M-particle porosity scene, 10 steps, 3.2 million faults and
//! 17 s of system time with the session-3 binary, 0.7 million and 4.7 s
//! with these settings. Only the binary sets them: the libraries leave the
//! allocator to whoever links them. `sph --lean-memory` chooses the
//! opposite trade ([`Policy::ReturnFreedMemory`]).

/// What the allocator does with freed memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Policy {
    /// Keep freed memory in the process for the next step: one arena (the
    /// steps run on a pool thread, whose own arena glibc trims eagerly),
    /// every block from the heap (no `mmap`, whose blocks are unmapped when
    /// freed: the largest lists of a big scene are above any mmap
    /// threshold), no trimming of the heap's top. The fastest, but the
    /// heap keeps the peak of every step's pattern of blocks: at 1M
    /// particles its peak RSS is 38-45 % above the peak heap (1,313,860
    /// KB over 3 steps, 1,381,496 KB over 10, against 0.974 GB).
    KeepFreedMemory,
    /// Every block of 32 KiB or more from `mmap` (freed blocks go back to
    /// the system at once) and the heap's top trimmed as glibc does by
    /// default (128 KiB), one arena: the RSS follows live memory, and
    /// every step faults its big arrays in afresh. Measured on the
    /// porosity scene at 1M particles from 0.03 s (docs/benchmarks.md,
    /// session 9): peak RSS 1,313,860 → 999,360 KB, 5 % above the peak
    /// heap, for 1,762 → 2,310 ms per step. From 32 KiB on because the
    /// neighbour search's per-block lists (32-128 KiB) are what leaves
    /// the heap fragmented: with the threshold at 128 KiB the peak RSS
    /// was 1,165,476 KB.
    ReturnFreedMemory,
}

/// Blocks from this size on come from `mmap` under
/// [`Policy::ReturnFreedMemory`].
const RETURNED_FROM_BYTES: i32 = 32 << 10;

/// Set the allocator's parameters for `policy`. A setting given in the
/// environment (`MALLOC_ARENA_MAX`, `MALLOC_MMAP_MAX_`,
/// `MALLOC_MMAP_THRESHOLD_`, `MALLOC_TRIM_THRESHOLD_`) is left as it is.
/// Call before any other thread starts.
pub fn configure(policy: Policy) {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        let settings: &[(&str, i32, i32)] = match policy {
            Policy::KeepFreedMemory => &[
                ("MALLOC_ARENA_MAX", libc::M_ARENA_MAX, 1),
                ("MALLOC_MMAP_MAX_", libc::M_MMAP_MAX, 0),
                // -1: never trim (mallopt(3)).
                ("MALLOC_TRIM_THRESHOLD_", libc::M_TRIM_THRESHOLD, -1),
            ],
            Policy::ReturnFreedMemory => &[
                ("MALLOC_ARENA_MAX", libc::M_ARENA_MAX, 1),
                ("MALLOC_MMAP_MAX_", libc::M_MMAP_MAX, i32::MAX),
                (
                    "MALLOC_MMAP_THRESHOLD_",
                    libc::M_MMAP_THRESHOLD,
                    RETURNED_FROM_BYTES,
                ),
                ("MALLOC_TRIM_THRESHOLD_", libc::M_TRIM_THRESHOLD, 128 << 10),
            ],
        };
        for &(variable, parameter, value) in settings {
            if std::env::var_os(variable).is_none() {
                // SAFETY: mallopt only changes the allocator's parameters;
                // it is called before other threads exist. A rejected
                // value (return 0) leaves the default, which is correct too.
                unsafe {
                    libc::mallopt(parameter, value);
                }
            }
        }
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    let _ = policy;
}
