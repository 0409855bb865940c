//! Keeping transparent huge pages out of the planner's process.
//!
//! The allocator asks the kernel for huge pages where it may (mimalloc advises them for its
//! arenas). The first touch of a 2 MiB page then zeroes all of it, and when the kernel has
//! no free huge page it compacts memory first, while the planner waits. On the two-core
//! machine that was a stall of 5–6 ms in about one loop decision in twelve (9 of 112 in
//! 16 solves of the 15-occluder shelf, none of 112 with huge pages off), and up to 20 ms
//! more in the first decision of each process. Latency-bound servers turn huge pages off for
//! the same reason. A decision's working set is a few MiB, and the decision bench's steady
//! state did not get slower without them.

/// Turns transparent huge pages off for the rest of this process's life (Linux; elsewhere
/// nothing to do). Returns whether they are off: false only when the kernel refused.
///
/// Call it first thing in `main`: it applies to every page touched afterwards, including
/// in memory the allocator reserved already.
pub fn avoid_transparent_huge_pages() -> bool {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: PR_SET_THP_DISABLE takes one integer argument and changes only the
        // process's page-fault policy; the remaining arguments must be zero.
        unsafe { libc::prctl(libc::PR_SET_THP_DISABLE, 1, 0, 0, 0) == 0 }
    }
    #[cfg(not(target_os = "linux"))]
    {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(target_os = "linux")]
    #[test]
    fn the_process_reports_huge_pages_off_afterwards() {
        assert!(avoid_transparent_huge_pages());
        // SAFETY: PR_GET_THP_DISABLE takes no arguments beyond the zeros.
        let state = unsafe { libc::prctl(libc::PR_GET_THP_DISABLE, 0, 0, 0, 0) };
        assert_eq!(state, 1);
    }
}
