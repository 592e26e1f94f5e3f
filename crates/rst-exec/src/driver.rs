//! What both drivers share: the loop context and result, failures and their deterministic
//! order, guarded calls, command-status tracks, allocation windows and lap timing. The drivers
//! (`single`, `threaded`) and the executive that calls them depend on this module; it depends
//! on neither.

use crate::check::Bad;
use crate::error::panic_message;
use crate::node::AnyMsg;
use crate::report::{Histogram, StageAllocations};
use crate::{ExecConfig, ExecError, SinkPhase, TimingReport};
use rst_core::{CommandStatus, ModuleError, PlantOutput};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

/// What both drivers need besides the arms.
pub(crate) struct LoopContext<'a> {
    pub(crate) config: &'a ExecConfig,
    pub(crate) cancel: &'a AtomicBool,
    pub(crate) progress: Option<&'a AtomicU64>,
}

impl LoopContext<'_> {
    pub(crate) fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// Publish the number of completed ticks.
    #[inline]
    pub(crate) fn progress(&self, completed: u64) {
        if let Some(p) = self.progress {
            p.store(completed, Ordering::Relaxed);
        }
    }
}

/// What a driver's tick loop produced.
pub(crate) struct LoopResult {
    pub(crate) failures: Vec<Failure>,
    /// Ticks every module completed (the sink may have failed earlier; see the failures).
    pub(crate) completed: u64,
    pub(crate) all_terminal: bool,
    pub(crate) tracks: Vec<StatusTrack>,
    /// Per arm, the plant output after its last step.
    pub(crate) final_states: Vec<Option<PlantOutput>>,
    pub(crate) timing: TimingReport,
    pub(crate) allocations: Vec<StageAllocations>,
}

/// Rank of the sink among failures of the same tick (after every module).
pub(crate) const SINK_RANK: u64 = u64::MAX - 1;
/// Rank of the driver (cancel, overrun, wiring faults).
pub(crate) const DRIVER_RANK: u64 = u64::MAX;

/// A failure with its place in the deterministic order.
#[derive(Debug)]
pub(crate) struct Failure {
    pub(crate) tick: u64,
    pub(crate) rank: u64,
    pub(crate) error: ExecError,
}

impl Failure {
    /// Complete ticks when this failure is the one reported.
    pub(crate) fn ticks_run(&self) -> u64 {
        match self.error {
            // The late cycle itself completed.
            ExecError::Overrun { tick, .. } => tick + 1,
            _ => self.tick,
        }
    }
}

/// A caught fault of a module or sink call.
#[derive(Debug)]
pub(crate) enum Fault {
    Module(ModuleError),
    Sink(crate::SinkError),
    Panic(String),
}

impl From<crate::SinkError> for Fault {
    fn from(e: crate::SinkError) -> Self {
        Fault::Sink(e)
    }
}

impl From<ModuleError> for Fault {
    fn from(e: ModuleError) -> Self {
        Fault::Module(e)
    }
}

/// Call `f`, catching a panic. Allocation-free when `f` returns `Ok`.
#[inline]
pub(crate) fn guarded<E: Into<Fault>>(f: impl FnOnce() -> Result<(), E>) -> Result<(), Fault> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(e.into()),
        Err(payload) => Err(Fault::Panic(panic_message(payload.as_ref()))),
    }
}

/// A failure of node `id` (of rank `rank`, its declaration index) at `tick`.
pub(crate) fn module_failure(id: &str, rank: u64, tick: u64, f: Fault) -> Failure {
    let id = id.to_owned();
    let error = match f {
        Fault::Module(source) => ExecError::Module { id, tick, source },
        Fault::Panic(message) => ExecError::Panic { id, tick, message },
        Fault::Sink(e) => ExecError::Internal {
            id,
            message: format!("unexpected sink error from a module call: {e}"),
        },
    };
    Failure { tick, rank, error }
}

/// A bad output of node `id` (of rank `rank`) at `tick`.
pub(crate) fn bad_output(id: &str, rank: u64, tick: u64, bad: Bad) -> Failure {
    let id = id.to_owned();
    let error = match bad {
        Bad::NonFinite(field) => ExecError::NonFinite { id, tick, field },
        Bad::Shape {
            field,
            expected,
            got,
        } => ExecError::Shape {
            id,
            tick,
            field,
            expected,
            got,
        },
    };
    Failure { tick, rank, error }
}

pub(crate) fn sink_failure(phase: SinkPhase, tick: u64, f: Fault) -> Failure {
    let error = match f {
        Fault::Sink(source) => ExecError::Sink {
            phase,
            tick,
            source,
        },
        Fault::Panic(message) => ExecError::Panic {
            id: "sink".into(),
            tick,
            message,
        },
        Fault::Module(e) => ExecError::Internal {
            id: "sink".into(),
            message: format!("unexpected module error from the sink: {e}"),
        },
    };
    Failure {
        tick,
        rank: SINK_RANK,
        error,
    }
}

pub(crate) fn driver_failure(tick: u64, error: ExecError) -> Failure {
    Failure {
        tick,
        rank: DRIVER_RANK,
        error,
    }
}

/// The command statuses of the last few ticks of one arm (enough to know the status of the last
/// tick the sink accepted, which lags the modules by at most two ticks), and the first terminal
/// tick.
#[derive(Clone, Debug)]
pub(crate) struct StatusTrack {
    ring: [(u64, CommandStatus); 4],
    pub(crate) first_terminal: Option<u64>,
}

impl StatusTrack {
    pub(crate) fn new() -> Self {
        Self {
            ring: [(u64::MAX, CommandStatus::Idle); 4],
            first_terminal: None,
        }
    }

    pub(crate) fn push(&mut self, tick: u64, status: CommandStatus) {
        self.ring[(tick % 4) as usize] = (tick, status);
        if status.is_terminal() && self.first_terminal.is_none() {
            self.first_terminal = Some(tick);
        }
    }

    pub(crate) fn at(&self, tick: u64) -> Option<CommandStatus> {
        let (t, s) = self.ring[(tick % 4) as usize];
        (t == tick).then_some(s)
    }

    pub(crate) fn terminal_at(&self, tick: u64) -> bool {
        self.at(tick).is_some_and(|s| s.is_terminal())
    }
}

/// Per-stage allocation counting with [`ExecConfig::alloc_probe`].
pub(crate) struct AllocWindow {
    probe: Option<fn() -> u64>,
    first: u64,
    last: u64,
    ticks: u64,
}

impl AllocWindow {
    pub(crate) fn new(probe: Option<fn() -> u64>) -> Self {
        Self {
            probe,
            first: 0,
            last: 0,
            ticks: 0,
        }
    }

    /// Call at the end of every completed tick.
    #[inline]
    pub(crate) fn tick_done(&mut self) {
        if let Some(p) = self.probe {
            let n = p();
            if self.ticks == 0 {
                self.first = n;
            }
            self.last = n;
            self.ticks += 1;
        }
    }

    pub(crate) fn report(&self, stage: String) -> Option<StageAllocations> {
        self.probe.map(|_| StageAllocations {
            stage,
            ticks_measured: self.ticks.saturating_sub(1),
            allocations: self.last - self.first,
        })
    }
}

/// Times consecutive calls with one clock read per call: each lap ends the previous one.
pub(crate) struct Lap(Option<Instant>);

impl Lap {
    /// Start timing (when `timed`).
    #[inline]
    pub(crate) fn start(timed: bool) -> Self {
        Self(timed.then(Instant::now))
    }

    /// Record the time since the previous lap into `hist` (when timing).
    #[inline]
    pub(crate) fn lap(&mut self, hist: &mut Histogram) {
        if let Some(prev) = self.0 {
            let now = Instant::now();
            hist.record(now.saturating_duration_since(prev));
            self.0 = Some(now);
        }
    }
}

/// Every output buffer of every node (in execution order) before tick 0, the outputs declared
/// with an initial value holding it: what the consumers of a feedback edge read at tick 0, and
/// what the producer's buffer holds when its first step writes it.
pub(crate) type InitialValues = Vec<Vec<Box<dyn AnyMsg>>>;
