//! The run itself ([`run`]): build every module of a loaded scenario, open the recorder, run
//! the executive (on a thread of its own under a progress bar, when asked) and collect what it
//! produced.

use super::fault::{self, Fault};
use super::options::{Output, RunOptions};
use super::outcome::{ExitKind, RunFailure, RunResult};
use super::sink::{record_error_text, recorder_options, recorder_setup, RunSink};
use crate::error::UsageError;
use anyhow::Context;
use rst_core::Diagnostics;
use rst_exec::{ArmModules, ExecConfig, Executive, GraphBuilder, Pacing, RunOutcome};
use rst_record::McapRecorder;
use rst_scenario::coordination::CooperativeForm;
use rst_scenario::{modules, Scenario};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Run a loaded scenario with `options`: build its modules, record (where
/// [`RunOptions::output`] says) and run it to its end.
///
/// Errors before the first cycle are returned: a [`UsageError`] for an invalid option, an
/// error of the scenario's for what [`prepare`] refuses (a module that does not build, too many
/// cycles), a [`RunFailure`] of kind [`ExitKind::Write`] for an output file
/// that cannot be created. How the run itself ended (arrived, a module error, a write failure,
/// cancelled) is in the result: [`failure`](super::failure) turns it into an exit code.
///
/// Recording asks every resolver for exact diagnostics ([`Diagnostics::Exact`]: the recorded
/// smallest singular value and condition number); a run without recording leaves them cheap.
pub fn run(mut scenario: Scenario, options: &RunOptions) -> anyhow::Result<RunResult> {
    if let Some(seed) = options.seed {
        scenario.seed = seed;
    }
    if let Some(d) = options.duration_s {
        if !(d.is_finite() && d > 0.0) {
            return Err(UsageError(format!(
                "duration {d} s: must be a positive number of seconds"
            ))
            .into());
        }
        scenario.duration_s = d;
        scenario
            .cycles_for(d)
            .map_err(|e| UsageError(format!("--duration {}: {e}", rst_core::fmt::short(d))))?;
    }
    if let Some(e) = options.encoding {
        scenario.file.record.encoding = e;
    }
    if let Some(c) = options.compression {
        scenario.file.record.compression = c;
    }
    let output = output_path(&scenario, &options.output);
    let diagnostics = if output.is_some() {
        Diagnostics::Exact
    } else {
        Diagnostics::Cheap
    };
    // everything that can refuse the run is checked before the output file is created
    let mut exec = prepare(&scenario, options, diagnostics)?;
    let max_ticks = exec.config().max_ticks;
    let (recorder, partial) = match &output {
        None => (None, None),
        Some(out) if out.is_dir() => {
            return Err(RunFailure {
                kind: ExitKind::Write,
                message: format!(
                    "cannot create the output file {}: it is a folder",
                    out.display()
                ),
            }
            .into())
        }
        // a device or FIFO (`-o /dev/null`) is written as it is, never renamed over
        Some(out) if out.exists() && !out.is_file() => (
            Some(open_recorder(&scenario, out, options.fault)?),
            Some(out.clone()),
        ),
        Some(out) => {
            let partial = partial_path(out);
            (
                Some(open_recorder(&scenario, &partial, options.fault)?),
                Some(partial),
            )
        }
    };
    let renames = partial.as_ref() != output.as_ref();
    let mut sink = RunSink::new(&scenario, recorder, partial);
    if let (Some(out), true) = (&output, renames) {
        sink = sink.renaming_to(out.clone());
    }
    if let Some(path) = &options.tick_log {
        let log = std::fs::File::create(path)
            .with_context(|| format!("creating the tick log {}", path.display()))?;
        sink = sink.with_tick_log(log);
    }
    if let Some(cancel) = &options.cancel {
        exec = exec.with_cancel_flag(cancel.clone());
    }
    let outcome = if options.progress {
        execute_with_progress(exec, &mut sink, max_ticks)
            .context("cannot start the executive thread")?
    } else {
        exec.execute(&mut sink)
    };
    Ok(RunResult {
        summary: sink.take_summary(&outcome.report),
        report: outcome.report,
        output: sink.output().cloned(),
        record_report: sink.record_report.take(),
        error: outcome.error,
        record_error: sink.take_record_error(),
    })
}

/// The executive of a run of `scenario` with `options`, every module built with `diagnostics`:
/// what `rst-sim validate` and a run both check before the first tick. An error here is the
/// scenario's (exit 1, as `validate` reports it).
pub fn prepare(
    scenario: &Scenario,
    options: &RunOptions,
    diagnostics: Diagnostics,
) -> anyhow::Result<Executive> {
    scenario
        .cycles_for(scenario.duration_s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", scenario.path.display()))?;
    let graph =
        build_graph(scenario, diagnostics, options.fault).map_err(|e| anyhow::anyhow!("{e:#}"))?;
    let mut config = ExecConfig::for_duration(1.0 / scenario.dt_s, scenario.duration_s)
        .map_err(|e| anyhow::anyhow!("{}: {e}", scenario.path.display()))?;
    config.stop_when_all_terminal = scenario.file.stop_when_done;
    config.threads = options.threads;
    if options.realtime {
        config.pacing = Pacing::Realtime {
            policy: scenario.file.overrun_policy,
        };
    }
    Executive::from_graph(config, graph).map_err(|e| anyhow::anyhow!("{e}"))
}

/// The file a run writes while it runs: `OUT.mcap.partial` beside `OUT.mcap`, renamed over it
/// once closed with its summary.
pub fn partial_path(out: &Path) -> PathBuf {
    let mut name = out
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial");
    out.with_file_name(name)
}

/// Create `out` (and its folder) and start recording `scenario` into it; every failure is a
/// [`RunFailure`] of kind [`ExitKind::Write`].
fn open_recorder(
    scenario: &Scenario,
    out: &Path,
    fault: Option<Fault>,
) -> Result<McapRecorder<Box<dyn super::sink::WriteSeek>>, RunFailure> {
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| RunFailure {
            kind: ExitKind::Write,
            message: match dir.ancestors().find(|a| a.is_file()) {
                Some(file) => format!(
                    "cannot create the output folder {}: {} is a file",
                    dir.display(),
                    file.display()
                ),
                None => format!("cannot create the output folder {}: {e}", dir.display()),
            },
        })?;
    }
    let file = std::fs::File::create(out).map_err(|e| RunFailure {
        kind: ExitKind::Write,
        message: format!("cannot create the output file {}: {e}", out.display()),
    })?;
    let writer = fault::writer(fault, std::io::BufWriter::new(file));
    McapRecorder::new(
        writer,
        &recorder_setup(scenario),
        &recorder_options(scenario),
    )
    .map_err(|e| RunFailure {
        kind: ExitKind::Write,
        message: format!(
            "cannot start recording to {}: {}",
            out.display(),
            record_error_text(&e)
        ),
    })
}

/// Build the modules of every arm of a loaded scenario, each resolver with the trait's default
/// diagnostics ([`Diagnostics::Cheap`]); see [`build_arms_with`].
pub fn build_arms(s: &Scenario) -> anyhow::Result<Vec<ArmModules>> {
    build_arms_with(s, Diagnostics::Cheap, None)
}

/// The modules of arm `i` of a scenario, each built on demand with the error naming the
/// scenario, the arm and the role.
struct ArmBuild<'a> {
    s: &'a Scenario,
    i: usize,
    a: &'a rst_scenario::ArmSetup,
}

impl ArmBuild<'_> {
    fn context(&self, role: &str) -> String {
        format!(
            "{}: arm `{}`: building the {role}",
            self.s.path.display(),
            self.a.arm.id
        )
    }

    fn source(&self) -> anyhow::Result<Box<dyn rst_core::CommandSource>> {
        modules::build_command(self.a, &self.s.dir())
            .map_err(anyhow::Error::new)
            .with_context(|| self.context("command source"))
    }

    /// The resolver, asked for `diagnostics`; the first arm's wrapped with `fault`, if it is
    /// one of a resolver.
    fn resolver(
        &self,
        diagnostics: Diagnostics,
        fault: Option<Fault>,
    ) -> anyhow::Result<Box<dyn rst_core::Resolver>> {
        let mut resolver = modules::build_resolver(self.a)
            .map_err(anyhow::Error::new)
            .with_context(|| self.context("resolver"))?;
        resolver.set_diagnostics(diagnostics);
        if let (0, Some(f)) = (self.i, fault) {
            resolver = f.wrap_resolver(resolver);
        }
        Ok(resolver)
    }

    fn plant(&self) -> anyhow::Result<Box<dyn rst_core::Plant>> {
        modules::build_plant(self.a, self.s.seed, self.i as u32)
            .map_err(anyhow::Error::new)
            .with_context(|| self.context("plant"))
    }

    /// Every module of an arm with its own command source and resolver.
    fn modules(
        &self,
        diagnostics: Diagnostics,
        fault: Option<Fault>,
    ) -> anyhow::Result<ArmModules> {
        let source = self.source()?;
        let resolver = self.resolver(diagnostics, fault)?;
        Ok(ArmModules::new(
            self.a.arm.id.clone(),
            self.a.arm.model.dof(),
            modules::build_kinematics(self.a),
            source,
            resolver,
            self.plant()?,
        ))
    }
}

/// Every arm of `s` as an [`ArmBuild`].
fn arm_builds(s: &Scenario) -> impl Iterator<Item = ArmBuild<'_>> {
    s.arms
        .iter()
        .enumerate()
        .map(move |(i, a)| ArmBuild { s, i, a })
}

/// Build the modules of every arm of a loaded scenario, each resolver asked for `diagnostics`
/// (a caller that records them asks for [`Diagnostics::Exact`]), the first arm's resolver with
/// `fault`, if it is one of a resolver.
pub fn build_arms_with(
    s: &Scenario,
    diagnostics: Diagnostics,
    fault: Option<Fault>,
) -> anyhow::Result<Vec<ArmModules>> {
    arm_builds(s)
        .map(|b| b.modules(diagnostics, fault))
        .collect()
}

/// The graph of a loaded scenario: every arm's modules (see [`build_arms_with`]) and, when the
/// scenario has a cooperative coordination, the coordinator in place of the coordinated arms'
/// command sources (`rst_exec::CooperativeModules`), or, in its joint form, in place of their
/// command sources and resolvers (`rst_exec::JointCooperativeModules`). The arms' taps are in
/// the scenario's arm order (a loaded scenario lists the coordinated arms first).
///
/// In the joint form, the resolver faults of `--inject-fault` (which go to the first arm's
/// resolver, which a jointly resolved arm does not have) are refused.
pub fn build_graph(
    s: &Scenario,
    diagnostics: Diagnostics,
    fault: Option<Fault>,
) -> anyhow::Result<GraphBuilder> {
    let mut graph = GraphBuilder::new();
    let Some(coop) = &s.coordination else {
        for arm in build_arms_with(s, diagnostics, fault)? {
            arm.add_to(&mut graph);
        }
        return Ok(graph);
    };
    let held = |b: &ArmBuild<'_>| coop.arms.contains(&b.i);
    let dir = s.dir();
    let context = |what: &str| format!("{}: building the {what}", s.path.display());
    let added = match coop.form {
        CooperativeForm::PerArm => {
            let mut arms = Vec::with_capacity(coop.arms.len());
            for b in arm_builds(s).filter(held) {
                arms.push(rst_exec::CoordinatedArm::new(
                    b.a.arm.id.clone(),
                    b.a.arm.model.dof(),
                    modules::build_kinematics(b.a),
                    b.resolver(diagnostics, fault)?,
                    b.plant()?,
                ));
            }
            let coordinator = rst_scenario::coordination::build(coop, &s.arms, &dir)
                .map_err(anyhow::Error::new)
                .with_context(|| context("coordinator"))?;
            rst_exec::CooperativeModules::new(Box::new(coordinator), arms).add_to(&mut graph)
        }
        CooperativeForm::Joint(_) => {
            if let Some(f) = fault.filter(|f| !matches!(f, Fault::Write(_))) {
                anyhow::bail!(
                    "--inject-fault {f:?}: the arms of {} are resolved jointly, without a \
                     resolver of their own to inject it into",
                    s.path.display()
                );
            }
            let mut arms = Vec::with_capacity(coop.arms.len());
            for b in arm_builds(s).filter(held) {
                arms.push(rst_exec::JointCoordinatedArm {
                    id: b.a.arm.id.clone(),
                    dof: b.a.arm.model.dof(),
                    kinematics: modules::build_kinematics(b.a),
                    plant: b.plant()?,
                });
            }
            let mut coordinator = rst_scenario::coordination::build_joint(coop, &s.arms, &dir)
                .map_err(anyhow::Error::new)
                .with_context(|| context("joint coordinator"))?;
            rst_core::JointCoordinator::set_diagnostics(&mut coordinator, diagnostics);
            rst_exec::JointCooperativeModules::new(Box::new(coordinator), arms).add_to(&mut graph)
        }
    };
    added.map_err(|e| anyhow::anyhow!("{}: {e}", s.path.display()))?;
    for b in arm_builds(s).filter(|b| !held(b)) {
        b.modules(diagnostics, fault)?.add_to(&mut graph);
    }
    Ok(graph)
}

/// Wall time after which a run shows its progress bar.
const PROGRESS_AFTER: std::time::Duration = std::time::Duration::from_secs(1);

/// Run `exec` on a thread of its own while this thread draws a progress bar on stderr from the
/// executive's progress counter, once the run has lasted [`PROGRESS_AFTER`]; the bar is cleared
/// at the end. Drawing here, not in the sink, keeps terminal output off the stage threads
/// (whose writes to stderr would wait for `main`'s lock on it) and off the cycle's path.
fn execute_with_progress(
    exec: Executive,
    sink: &mut RunSink,
    max_ticks: u64,
) -> std::io::Result<RunOutcome> {
    let counter = Arc::new(AtomicU64::new(0));
    let exec = exec.with_progress_counter(counter.clone());
    let started = std::time::Instant::now();
    std::thread::scope(|scope| {
        let run = std::thread::Builder::new()
            .name("rst-executive".into())
            .spawn_scoped(scope, move || exec.execute(sink))?;
        let mut bar: Option<indicatif::ProgressBar> = None;
        while !run.is_finished() {
            std::thread::sleep(std::time::Duration::from_millis(50));
            if bar.is_none() && started.elapsed() >= PROGRESS_AFTER {
                let b = indicatif::ProgressBar::new(max_ticks).with_elapsed(started.elapsed());
                b.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} cycles",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar = Some(b);
            }
            if let Some(b) = &bar {
                b.set_position(counter.load(Ordering::Relaxed));
            }
        }
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        Ok(run.join())
    })
    .map(|joined| match joined {
        Ok(outcome) => outcome,
        // the executive catches module and sink panics; anything else is a bug: re-raise it
        Err(panic) => std::panic::resume_unwind(panic),
    })
}

/// The file a run of `scenario` records to under `output`, if any.
fn output_path(scenario: &Scenario, output: &Output) -> Option<PathBuf> {
    match output {
        Output::FromScenario => scenario.record_path.clone(),
        Output::File(path) => Some(path.clone()),
        Output::None => None,
    }
}
