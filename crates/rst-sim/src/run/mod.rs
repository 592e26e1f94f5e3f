//! Running a scenario: `rst-sim SCENARIO.ron [options]`, the main job, and the same as a
//! library call, [`run()`] with [`RunOptions`] (what `rst-report` uses).
//!
//! The scenario (`rst-scenario`) builds every module; the executive (`rst-exec`) runs them at
//! the scenario's rate; a [`RunSink`] records every cycle to MCAP (`rst-record`) and keeps the
//! run statistics of the summary table. On a terminal, a run that lasts longer than a second
//! shows a progress bar, drawn by the calling thread from the executive's progress counter
//! while the executive runs on a thread of its own. Whatever ends the run (every
//! arm arrived, a stall, a module error or panic, SIGINT, SIGTERM or SIGHUP, a failing writer), the sink's
//! `finish` closes the MCAP file with its summary where the process survives, and the exit code
//! says what happened (see [`ExitKind`] and `docs/cli.md`).
//!
//! The files, by job: `args` (the command line's [`RunArgs`] and [`command`]), `options`
//! ([`RunOptions`]), `execute` (the run: [`run()`], [`build_arms`]), `sink` ([`RunSink`], the
//! recorder's setup), `summary` ([`RunSummary`]), `print` (the summary table), `outcome`
//! ([`RunResult`], [`failure`], exit codes), `signals` (the signals a run handles,
//! [`Signals`]) and `fault` (fault injection, [`Fault`]).

mod args;
mod execute;
mod fault;
mod options;
mod outcome;
mod print;
mod signals;
mod sink;
mod summary;

pub use args::{command, RunArgs, TICK_LOG_ENV};
pub use execute::{build_arms, build_arms_with, build_graph, partial_path, prepare, run};
pub use fault::Fault;
pub use options::{Output, RunOptions};
pub use outcome::{failure, ExitKind, RunFailure, RunResult};
pub use print::print_summary;
pub use signals::Signals;
pub use sink::{recorder_options, recorder_setup, RunSink, WriteSeek};
pub use summary::{ArmSummary, CoordinationSummary, GraspSummary, ObjectSummary, RunSummary};
