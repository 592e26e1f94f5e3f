//! The recorder interface of the executive: a [`CycleSink`] receives every complete cycle.

use crate::{RunReport, SinkError};
use rst_core::{ArmCycle, Diagnostics, TaskCommand, Tick};

/// What a sink learns before tick 0.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Control period \[s\].
    pub dt_s: f64,
    /// Ticks the run will have at most.
    pub max_ticks: u64,
    /// The arms, in the order of the `arms` slice given to every [`CycleSink::cycle`].
    pub arms: Vec<ArmInfo>,
    /// The ids of the graph's task taps ([`TaskTap`](crate::TaskTap)), in the order of the
    /// `tasks` slice given to every [`CycleSink::cycle_with_tasks`]; empty for the per-arm graph.
    pub tasks: Vec<String>,
}

/// One arm of a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ArmInfo {
    /// The arm id (MCAP topics `/<id>/...`).
    pub id: String,
    /// Number of joints.
    pub dof: usize,
    /// Kind of the command source, e.g. `"min_jerk"` (of the coordinator that commands the arm
    /// in the cooperative graph).
    pub command_kind: &'static str,
    /// Kind of the resolver.
    pub resolver_kind: &'static str,
    /// Kind of the plant.
    pub plant_kind: &'static str,
}

/// A recorder of cycles. The executive calls `start` once, then
/// [`cycle_with_tasks`](Self::cycle_with_tasks) (by default [`cycle`](Self::cycle)) for every
/// complete tick in order `0, 1, 2, ...` without gaps, then `finish` exactly once, whatever
/// happened (also after a module failure, a panic, a cancel or an error of the sink itself),
/// with a report that says why the run ended, so a file can be closed with its summary.
///
/// In `Threads::PerStage` `cycle` runs in a stage thread of its own, fed over bounded blocking
/// channels: a slow sink slows the run down (back-pressure), it never loses a cycle. `start`
/// and `finish` run on the caller's thread.
pub trait CycleSink: Send {
    /// Called once before tick 0. An error aborts the run before any module starts.
    fn start(&mut self, _info: &RunInfo) -> Result<(), SinkError> {
        Ok(())
    }

    /// One complete cycle: `arms[i]` is the arm `info.arms[i]`. The slice and its buffers are
    /// reused from cycle to cycle: copy what you keep. An error stops the run.
    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError>;

    /// One complete cycle with the task commands of the graph's task taps of the same tick:
    /// `tasks[j]` is the tap `info.tasks[j]` (an empty slice when the graph has none). This is
    /// what the executive calls; by default it forwards to [`cycle`](Self::cycle) and ignores
    /// the tasks. Like `arms`, the slice is reused from cycle to cycle.
    fn cycle_with_tasks(
        &mut self,
        tick: &Tick,
        arms: &[ArmCycle],
        tasks: &[TaskCommand],
    ) -> Result<(), SinkError> {
        let _ = tasks;
        self.cycle(tick, arms)
    }

    /// Called once at the end. `report.timing` is wall-clock data: a recorder that must be
    /// byte-reproducible must not write it.
    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError>;

    /// False for a sink that ignores cycles: the executive then builds no sink stage and never
    /// calls `cycle` (`start` and `finish` are still called).
    fn records(&self) -> bool {
        true
    }

    /// Which diagnostics the sink needs from the nodes (the executive passes it to every
    /// node's `set_diagnostics` before start): by default exact ones when the sink records
    /// cycles. A sink that reads cycles without keeping the diagnostics (run statistics only)
    /// says [`Diagnostics::Cheap`], so that resolvers skip what nobody reads.
    fn diagnostics(&self) -> Diagnostics {
        if self.records() {
            Diagnostics::Exact
        } else {
            Diagnostics::Cheap
        }
    }
}

/// A sink that records nothing, for runs without recording.
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl CycleSink for NullSink {
    fn cycle(&mut self, _tick: &Tick, _arms: &[ArmCycle]) -> Result<(), SinkError> {
        Ok(())
    }

    fn finish(&mut self, _report: &RunReport) -> Result<(), SinkError> {
        Ok(())
    }

    fn records(&self) -> bool {
        false
    }
}

/// A sink that keeps a copy of every cycle in memory, and the final report. Allocates every
/// cycle: for tests and short runs, not for allocation-free runs.
#[derive(Clone, Debug, Default)]
pub struct CaptureSink {
    /// The run info given to `start`.
    pub info: Option<RunInfo>,
    /// Every cycle, in order.
    pub cycles: Vec<(Tick, Vec<ArmCycle>)>,
    /// The task commands of every cycle (`tasks[i]` goes with `cycles[i]`), in the order of
    /// `info.tasks`; empty vectors without task taps.
    pub tasks: Vec<Vec<TaskCommand>>,
    /// The report given to `finish`.
    pub report: Option<RunReport>,
    /// How many times `finish` was called (1 after a run).
    pub finish_calls: u32,
}

impl CaptureSink {
    /// An empty capture.
    pub fn new() -> Self {
        Self::default()
    }
}

impl CycleSink for CaptureSink {
    fn start(&mut self, info: &RunInfo) -> Result<(), SinkError> {
        self.info = Some(info.clone());
        Ok(())
    }

    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.cycle_with_tasks(tick, arms, &[])
    }

    fn cycle_with_tasks(
        &mut self,
        tick: &Tick,
        arms: &[ArmCycle],
        tasks: &[TaskCommand],
    ) -> Result<(), SinkError> {
        self.cycles.push((*tick, arms.to_vec()));
        self.tasks.push(tasks.to_vec());
        Ok(())
    }

    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError> {
        self.report = Some(report.clone());
        self.finish_calls += 1;
        Ok(())
    }
}
