//! The options of a run ([`RunOptions`]), what the command line's flags and library callers
//! (such as `rst-report`) ask of [`run`](super::run).

use super::fault::Fault;
use rst_exec::Threads;
use rst_record::{Compression, Encoding};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Where a run records.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Output {
    /// As the scenario says: its `record.path` (default `runs/<name>.mcap`), or nothing when
    /// its `record.enabled` is false.
    #[default]
    FromScenario,
    /// This MCAP file, whatever the scenario says.
    File(PathBuf),
    /// No recording (statistics and summary only).
    None,
}

/// The options of one run. [`Default`]: record as the scenario says, as fast as possible, the
/// scenario's seed, duration, encoding and compression, one thread per stage, no progress bar,
/// no cancel flag.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Where to record.
    pub output: Output,
    /// Pace cycles on the wall clock at the scenario's rate, applying the scenario's
    /// `overrun_policy`.
    pub realtime: bool,
    /// Seed of every random generator, instead of the scenario's.
    pub seed: Option<u64>,
    /// Longest run time \[s\], > 0, instead of the scenario's `duration_s`.
    pub duration_s: Option<f64>,
    /// How module stages map to threads.
    pub threads: Threads,
    /// Encoding of the per-cycle messages, instead of the scenario's `record.encoding`.
    pub encoding: Option<Encoding>,
    /// Chunk compression, instead of the scenario's `record.compression`.
    pub compression: Option<Compression>,
    /// Draw a progress bar on stderr once the run has lasted a second.
    pub progress: bool,
    /// Set to true from anywhere (a signal handler) to end the run after the current cycle.
    pub cancel: Option<Arc<AtomicBool>>,
    /// A fault to inject (tests of the failure paths).
    pub fault: Option<Fault>,
    /// A file to which the index of every recorded cycle is appended (see
    /// [`RunSink::with_tick_log`](super::RunSink::with_tick_log)).
    pub tick_log: Option<PathBuf>,
}
