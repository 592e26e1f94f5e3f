//! The signals a run handles ([`Signals`]): SIGINT (Ctrl-C), SIGTERM (what `kill`, `timeout`,
//! systemd and Slurm send) and SIGHUP (a closed terminal) end the run after the current cycle,
//! its file closed with its summary, with exit code 130, 143 or 129. A second of them while
//! the first is being handled ends the process at once with the same code. SIGHUP is left
//! alone when the process started with it ignored (`nohup`).

use super::outcome::ExitKind;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

/// The handlers of one run: a cancel flag for the executive and the signal that set it.
pub struct Signals {
    cancel: Arc<AtomicBool>,
    received: Arc<AtomicUsize>,
}

/// SIGINT, SIGTERM and SIGHUP, with the exit kind each gives.
#[cfg(unix)]
const HANDLED: [(i32, ExitKind); 3] = [
    (signal_hook::consts::SIGINT, ExitKind::Cancelled),
    (signal_hook::consts::SIGTERM, ExitKind::Terminated),
    (signal_hook::consts::SIGHUP, ExitKind::HungUp),
];
#[cfg(not(unix))]
const HANDLED: [(i32, ExitKind); 2] = [
    (signal_hook::consts::SIGINT, ExitKind::Cancelled),
    (signal_hook::consts::SIGTERM, ExitKind::Terminated),
];

impl Signals {
    /// Install the handlers. A signal whose handler cannot be installed keeps its default
    /// action (the process ends without closing the file, which `rst-sim recover` repairs).
    pub fn install() -> Self {
        let cancel = Arc::new(AtomicBool::new(false));
        let received = Arc::new(AtomicUsize::new(0));
        for (sig, kind) in HANDLED {
            if kind == ExitKind::HungUp && ignored_at_start(sig) {
                continue;
            }
            // the second signal: `cancel` is already set, so exit at once (registered first,
            // so that it sees the flag before the first handler's store)
            let _ = signal_hook::flag::register_conditional_shutdown(
                sig,
                i32::from(kind.code()),
                cancel.clone(),
            );
            let _ = signal_hook::flag::register_usize(sig, received.clone(), sig as usize);
            let _ = signal_hook::flag::register(sig, cancel.clone());
        }
        Self { cancel, received }
    }

    /// The flag the handlers set, for [`RunOptions::cancel`](super::RunOptions::cancel).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        self.cancel.clone()
    }

    /// The signal received, if any, as its name and exit kind.
    pub fn received(&self) -> Option<(&'static str, ExitKind)> {
        let sig = self.received.load(Ordering::SeqCst) as i32;
        HANDLED
            .iter()
            .find(|(s, _)| *s == sig)
            .map(|&(s, kind)| (name(s), kind))
    }
}

fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "SIGHUP",
    }
}

/// Whether signal `sig` was ignored when the process started (as `nohup` leaves SIGHUP), read
/// from the `SigIgn` mask of `/proc/self/status`; false where that cannot be read.
fn ignored_at_start(sig: i32) -> bool {
    std::fs::read_to_string("/proc/self/status").is_ok_and(|status| ignored_in(&status, sig))
}

/// Whether the `SigIgn:` line of a `/proc/PID/status` text has signal `sig`'s bit set.
fn ignored_in(status: &str, sig: i32) -> bool {
    status
        .lines()
        .find_map(|l| l.strip_prefix("SigIgn:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .is_some_and(|mask| (1..=64).contains(&sig) && mask & (1 << (sig - 1)) != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ignored_mask_has_one_bit_per_signal() {
        // as under `nohup`: SIGHUP (1) ignored; and SIGPIPE (13)
        let status = "Name:\trst-sim\nSigBlk:\t0000000000000002\nSigIgn:\t0000000000001001\n";
        assert!(ignored_in(status, 1));
        assert!(ignored_in(status, 13));
        assert!(!ignored_in(status, 2), "SigBlk is not SigIgn");
        assert!(!ignored_in(status, 15));
        assert!(!ignored_in(status, 0));
        assert!(!ignored_in("SigIgn:\tzz\n", 1));
    }
}
