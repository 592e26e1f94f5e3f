//! What a finished run produced ([`RunResult`]), and what it means for the exit code
//! ([`failure`], [`ExitKind`], documented in `docs/cli.md`).

use super::summary::RunSummary;
use rst_exec::{EndReason, ExecError, RunReport, SinkPhase};
use rst_record::RecordReport;
use std::path::PathBuf;

/// Everything a finished run produced.
pub struct RunResult {
    /// The executive's report (with wall-clock timing).
    pub report: RunReport,
    /// The deterministic summary.
    pub summary: RunSummary,
    /// The MCAP file, if any.
    pub output: Option<PathBuf>,
    /// What the recorder wrote.
    pub record_report: Option<RecordReport>,
    /// The run's error, if it failed.
    pub error: Option<ExecError>,
    /// The recorder's error, if writing failed.
    pub record_error: Option<String>,
}

/// Why a run failed, with its exit code (documented in `docs/cli.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExitKind {
    /// 3: the run ended but some arm stalled or did not arrive within the duration.
    NotArrived,
    /// 4: a module returned an error, panicked, or output a non-finite value.
    Module,
    /// 5: the MCAP file could not be written.
    Write,
    /// 6: a real-time cycle overran with the `Abort` policy.
    Overrun,
    /// 9: a coordination bound was exceeded (a grasp that cannot be held).
    Coordination,
    /// 130: interrupted (SIGINT).
    Cancelled,
    /// 143: terminated (SIGTERM).
    Terminated,
    /// 129: hung up (SIGHUP).
    HungUp,
}

impl ExitKind {
    /// The process exit code.
    pub fn code(&self) -> u8 {
        match self {
            Self::NotArrived => 3,
            Self::Module => 4,
            Self::Write => 5,
            Self::Overrun => 6,
            Self::Coordination => 9,
            Self::Cancelled => 130,
            Self::Terminated => 143,
            Self::HungUp => 129,
        }
    }
}

/// An error that ends `rst-sim` with a specific exit code.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct RunFailure {
    /// What kind of failure.
    pub kind: ExitKind,
    /// What happened.
    pub message: String,
}

/// The failure of a finished run, if any, as an error with its exit code.
pub fn failure(r: &RunResult) -> Option<RunFailure> {
    if let Some(e) = &r.error {
        let kind = match e {
            ExecError::Cancelled { .. } => ExitKind::Cancelled,
            ExecError::Overrun { .. } => ExitKind::Overrun,
            ExecError::Sink { .. } => ExitKind::Write,
            e if matches!(
                e.module_error(),
                Some(rst_core::ModuleError::BoundExceeded { .. })
            ) =>
            {
                ExitKind::Coordination
            }
            _ => ExitKind::Module,
        };
        let mut message = match (e, &r.record_error) {
            (ExecError::Sink { phase, tick, .. }, Some(w)) => match phase {
                SinkPhase::Finish => format!("recording failed closing the file: {w}"),
                _ => format!("recording failed at tick {tick}: {w}"),
            },
            (_, Some(w)) => format!("{e}; recording also failed: {w}"),
            (_, None) => e.to_string(),
        };
        if let Some(p) = &r.output {
            message.push_str(&match &r.record_report {
                Some(rr) => format!(
                    " (the MCAP file {} holds {} cycles, closed with its summary)",
                    p.display(),
                    rr.ticks
                ),
                None => format!(
                    " (the MCAP file {p} is incomplete: `rst-sim recover {p} OUT.mcap` keeps its \
                     complete chunks)",
                    p = p.display()
                ),
            });
        }
        return Some(RunFailure { kind, message });
    }
    if let Some(w) = &r.record_error {
        return Some(RunFailure {
            kind: ExitKind::Write,
            message: format!("recording failed: {w}"),
        });
    }
    let not_arrived: Vec<String> = r
        .summary
        .arms
        .iter()
        .filter(|a| a.status != "arrived")
        .map(|a| format!("`{}` is {}", a.id, a.status))
        .collect();
    if !not_arrived.is_empty()
        && matches!(r.report.end, EndReason::TicksDone | EndReason::AllTerminal)
    {
        return Some(RunFailure {
            kind: ExitKind::NotArrived,
            message: format!("not every arm arrived: {}", not_arrived.join(", ")),
        });
    }
    None
}
