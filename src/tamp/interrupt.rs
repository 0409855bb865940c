//! Asking a running solve to stop: a signal handler (or anything else) calls [`request`],
//! and the engine's loop ends at its next check — between iterations and between planning
//! rounds — as if its time limit had passed, so the caller still finishes its records and
//! run log.

use std::sync::atomic::{AtomicI32, Ordering};

/// The signal number that asked to stop; 0 while none did.
static REQUESTED: AtomicI32 = AtomicI32::new(0);

/// Asks the running solve to stop, for `signal` (a number the caller reports, such as
/// SIGINT's 2). Only an atomic store: safe to call from a signal handler.
pub fn request(signal: i32) {
    REQUESTED.store(signal.max(1), Ordering::SeqCst);
}

/// Withdraws a request, for a library user who runs another solve after an interrupted
/// one in the same process (the request otherwise stays for the process's life).
pub fn clear() {
    REQUESTED.store(0, Ordering::SeqCst);
}

/// The signal that asked to stop, if one did.
pub fn requested() -> Option<i32> {
    match REQUESTED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}
