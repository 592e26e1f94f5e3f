//! The run form of the command line, `rst-sim SCENARIO.ron [options]`: its arguments
//! ([`RunArgs`], clap), their conversion into [`RunOptions`], and the command ([`command`]).

use super::execute::run;
use super::fault::Fault;
use super::options::{Output, RunOptions};
use super::outcome::{failure, ExitKind};
use super::print::print_summary;
use super::signals::Signals;
use crate::error::UsageError;
use anyhow::Context;
use clap::Args;
use rst_exec::Threads;
use rst_record::{Compression, Encoding};
use rst_scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Arguments of the run form, `rst-sim SCENARIO.ron [options]`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file to run (RON).
    #[arg(value_name = "SCENARIO.ron")]
    pub scenario: Option<PathBuf>,
    /// Output MCAP file (default: the scenario's `record.path`, else `runs/<name>.mcap`).
    #[arg(short = 'o', long = "output", value_name = "OUT.mcap")]
    pub output: Option<PathBuf>,
    /// Pace cycles on the wall clock at the scenario's rate; measure jitter and overruns and
    /// apply the scenario's `overrun_policy`.
    #[arg(long)]
    pub realtime: bool,
    /// Seed of every random generator, overriding the scenario's.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Longest run time in seconds, overriding the scenario's `duration_s`.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// No progress bar, no summary table: errors only.
    #[arg(long)]
    pub quiet: bool,
    /// Do not record (no MCAP file).
    #[arg(long)]
    pub no_record: bool,
    /// Encoding of the per-cycle messages, overriding the scenario's `record.encoding`.
    #[arg(long, value_enum, value_name = "ENCODING")]
    pub encoding: Option<Encoding>,
    /// Chunk compression, overriding the scenario's `record.compression`.
    #[arg(long, value_enum, value_name = "COMPRESSION")]
    pub compression: Option<Compression>,
    /// How module stages map to threads.
    #[arg(long, value_enum, default_value_t = Threads::PerStage)]
    pub threads: Threads,
    /// Fault injection for tests of the failure paths: `error@TICK`, `panic@TICK` or
    /// `nan@TICK` in the first arm's resolver, `write@BYTES` for an output that fails after
    /// that many bytes.
    #[arg(long, value_name = "KIND@N", hide = true)]
    pub inject_fault: Option<String>,
}

/// The environment variable that names a tick log file (see
/// [`RunSink::with_tick_log`](super::RunSink::with_tick_log)): for tests that kill
/// `rst-sim` and need to know which cycles it had recorded.
pub const TICK_LOG_ENV: &str = "RST_SIM_TICK_LOG";

impl RunArgs {
    /// The run options these arguments ask for, with `cancel` as the cancel flag and a progress
    /// bar when `progress`. The tick log comes from [`TICK_LOG_ENV`]. Bad values are a
    /// [`UsageError`].
    pub fn options(&self, cancel: Arc<AtomicBool>, progress: bool) -> anyhow::Result<RunOptions> {
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                return Err(UsageError(format!(
                    "--duration {d}: must be a positive number of seconds"
                ))
                .into());
            }
        }
        let output = match (&self.output, self.no_record) {
            (_, true) => Output::None,
            (Some(path), false) => Output::File(path.clone()),
            (None, false) => Output::FromScenario,
        };
        Ok(RunOptions {
            output,
            realtime: self.realtime,
            seed: self.seed,
            duration_s: self.duration,
            threads: self.threads,
            encoding: self.encoding,
            compression: self.compression,
            progress,
            cancel: Some(cancel),
            fault: self.inject_fault.as_deref().map(Fault::parse).transpose()?,
            tick_log: std::env::var_os(TICK_LOG_ENV).map(PathBuf::from),
        })
    }
}

/// Run the scenario of `args`: `rst-sim SCENARIO.ron [options]`.
pub fn command(args: &RunArgs, out: &mut dyn Write) -> anyhow::Result<ExitCode> {
    let path = args
        .scenario
        .as_ref()
        .ok_or_else(|| UsageError("no scenario file given".into()))?;
    let signals = Signals::install();
    let progress = !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let scenario = load_scenario(path)?;
    let result = run(scenario, &args.options(signals.cancel_flag(), progress)?)?;
    if !args.quiet {
        print_summary(out, &result).context("writing the summary")?;
    }
    match failure(&result) {
        None => Ok(ExitCode::SUCCESS),
        Some(mut f) => {
            if let (ExitKind::Cancelled, Some((name, kind))) = (f.kind, signals.received()) {
                f.kind = kind;
                f.message = format!("{name}: {}", f.message);
            }
            Err(f.into())
        }
    }
}

/// The scenario at `path`, read once. An arm model (an rst model, a URDF, or a RON file
/// pointing at one) is a [`UsageError`] that names the commands taking a model; an unreadable or
/// invalid scenario is a failure (exit 1), with the message `validate` gives.
fn load_scenario(path: &std::path::Path) -> anyhow::Result<Scenario> {
    let text = if rst_urdf::is_urdf_path(path) {
        None
    } else {
        let text = rst_core::source::read_text(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read scenario file: {}", e.file, e.kind))?;
        let kind = crate::validate::classify(&text);
        (kind == crate::validate::FileKind::Scenario).then_some(text)
    };
    let Some(text) = text else {
        return Err(UsageError(format!(
            "{p} is an arm model, not a scenario: `rst-sim inspect {p} --q-deg \"q1,...,qn\"` \
             shows its kinematics, `rst-sim validate {p}` checks it, and a scenario names it as an \
             arm's `model`",
            p = path.display()
        ))
        .into());
    };
    Scenario::from_str(path, &text).map_err(|e| anyhow::anyhow!("{e}"))
}
