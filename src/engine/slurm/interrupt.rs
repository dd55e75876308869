//! Ctrl-C (SIGINT) and SIGTERM while a Slurm run waits: the handler only raises a flag, the
//! wait loop sees it at its next poll and cancels what this run submitted.

use std::os::raw::c_int;
use std::sync::atomic::{AtomicBool, Ordering};

const SIGINT: c_int = 2;
const SIGTERM: c_int = 15;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

extern "C" {
    // libc's `signal`; std links libc on every Unix target gaitlab builds for.
    fn signal(signum: c_int, handler: usize) -> usize;
}

extern "C" fn raise_flag(_signum: c_int) {
    // Only an atomic store: anything else is not async-signal-safe.
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Catches SIGINT and SIGTERM while alive; the previous handlers come back on drop.
pub struct InterruptGuard {
    previous: [(c_int, usize); 2],
}

impl InterruptGuard {
    /// Installs the handler and clears the flag.
    pub fn install() -> Self {
        INTERRUPTED.store(false, Ordering::SeqCst);
        let handler = raise_flag as extern "C" fn(c_int) as usize;
        // SAFETY: `raise_flag` is async-signal-safe (one atomic store) and lives for the whole
        // program; `signal` with a valid signal number and handler has no other precondition.
        let previous = unsafe {
            [
                (SIGINT, signal(SIGINT, handler)),
                (SIGTERM, signal(SIGTERM, handler)),
            ]
        };
        Self { previous }
    }

    /// True once SIGINT or SIGTERM arrived.
    pub fn interrupted(&self) -> bool {
        INTERRUPTED.load(Ordering::SeqCst)
    }
}

impl Drop for InterruptGuard {
    fn drop(&mut self) {
        for (sig, old) in self.previous {
            // SAFETY: restores the handler `signal` returned for the same signal.
            unsafe {
                signal(sig, old);
            }
        }
    }
}
