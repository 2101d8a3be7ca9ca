//! Ctrl-C (SIGINT) and SIGTERM during `run`, `replay`, `sweep` and `calibrate`: the handler
//! only raises a flag; runs read it every control period (`RunOptions::stop`) and end as
//! `Interrupted`, the commands read it between runs (a calibration between evaluations).
//! Nothing cut short is written, everything finished stays, and the command says so in one
//! line and exits with 128 + the signal's number (130, 143).
//! A second signal of the same kind is not caught: it ends the process at once, as without
//! the handler (a way out should a stop ever hang; a `.partial` file may then stay behind).

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

/// Raised by the handler; handed to the runs as their stop flag.
pub static STOP: AtomicBool = AtomicBool::new(false);
/// The signal that raised [`STOP`].
static SIGNAL: AtomicI32 = AtomicI32::new(0);

#[cfg(unix)]
extern "C" fn on_signal(signal: libc::c_int) {
    // Stores to lock-free atomics only: nothing else is async-signal-safe to do here.
    SIGNAL.store(signal, Ordering::SeqCst);
    STOP.store(true, Ordering::SeqCst);
}

/// Catches SIGINT and SIGTERM from now on, except a signal the process was started with
/// ignored (`nohup`, a background job of a script): that one stays ignored.
pub fn install() {
    #[cfg(unix)]
    for signal in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: sigaction with a zeroed, filled-in struct; the handler only stores atomics.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(signal, std::ptr::null(), &mut old) != 0
                || old.sa_sigaction == libc::SIG_IGN
            {
                continue;
            }
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            // Restart interrupted system calls (the handler changes nothing they depend on);
            // reset to the default after one delivery, so a second signal ends the process.
            action.sa_flags = libc::SA_RESTART | libc::SA_RESETHAND;
            libc::sigemptyset(&mut action.sa_mask);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    STOP.load(Ordering::SeqCst)
}

/// The failure a stopped command ends with: `message` (what was kept), exit 128 + signal.
pub fn failure(message: String) -> crate::Failure {
    let signal = SIGNAL.load(Ordering::SeqCst);
    let code = u8::try_from(signal)
        .ok()
        .filter(|&s| (1..128).contains(&s))
        .map_or(130, |s| 128 + s);
    crate::Failure {
        code,
        message: format!("interrupted: {message}"),
    }
}
