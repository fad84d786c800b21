//! SIGINT and SIGTERM. What a signal does depends on what the process is
//! doing when it arrives:
//!
//! - **polling** (a run's step loop and the lockstep waits inside it, a
//!   sweep's cases, the viewer's event loop): the first signal sets the flag
//!   those loops check; the loop stops at its next boundary and the command
//!   writes what it computed and exits with status 130. A second signal ends
//!   the process at once unless the loop stops within a second of it.
//! - **finishing** (the loop has stopped and the outputs are being written):
//!   signals wait until the files are complete; a finish still going 10 s
//!   after a signal (a stuck encoder) is ended.
//! - **anything else** (reading a scene or a state file, which can block on a
//!   FIFO; checking; set-up): nothing polls the flag, so the first signal
//!   ends the process at once.
//!
//! Ending at once removes the temporary files of the outputs not yet finished
//! ([`crate::output::remove_unfinished`]): nothing is left half-written, and
//! files already finished are untouched. The status is 130 either way.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::time::{Duration, Instant};

/// The exit status of an interrupted command (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

const IDLE: u8 = 0;
const POLLING: u8 = 1;
const FINISHING: u8 = 2;

static PHASE: AtomicU8 = AtomicU8::new(IDLE);

/// Installs the handler; returns the flag the polling loops check. Call once.
pub fn install() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = Arc::clone(&flag);
    // the handler runs on ctrlc's own thread, not in signal context
    if let Err(e) = ctrlc::set_handler(move || on_signal(&f)) {
        tracing::warn!("no Ctrl-C handler: {e}");
    }
    flag
}

fn on_signal(flag: &AtomicBool) {
    let first = !flag.swap(true, Ordering::SeqCst);
    match PHASE.load(Ordering::SeqCst) {
        // the outputs are being completed: the process ends by itself; only
        // a finish that hangs (a stuck encoder) is ended, after 10 s
        FINISHING => {
            std::thread::sleep(Duration::from_secs(10));
            end_now();
        }
        POLLING if first => {}
        POLLING => {
            // a second signal: give the loop a moment to reach its boundary
            // (two Ctrl-C in a row), then end a loop that does not stop
            let from = Instant::now();
            while from.elapsed() < Duration::from_secs(1) {
                if PHASE.load(Ordering::SeqCst) != POLLING {
                    return;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            end_now();
        }
        _ => end_now(),
    }
}

fn end_now() -> ! {
    crate::output::remove_unfinished();
    eprintln!("interrupted");
    std::process::exit(i32::from(EXIT_INTERRUPTED));
}

/// While it lives, the process is in a loop that checks the flag; dropped,
/// the process is finishing its outputs (and stays so until it exits).
#[must_use = "the phase ends when the guard is dropped"]
pub struct Polling(());

/// Marks the start of a loop that checks the interrupt flag.
pub fn polling() -> Polling {
    PHASE.store(POLLING, Ordering::SeqCst);
    Polling(())
}

impl Drop for Polling {
    fn drop(&mut self) {
        PHASE.store(FINISHING, Ordering::SeqCst);
    }
}
