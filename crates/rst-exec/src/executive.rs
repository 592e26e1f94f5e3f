//! The executive: a checked graph and its run sequence (shared by both drivers), and the choice
//! of the error a failed run reports.

use crate::arm::ArmModules;
use crate::coordinated::CooperativeModules;
use crate::driver::{
    bad_output, guarded, module_failure, sink_failure, Failure, InitialValues, LoopContext,
};
use crate::graph::{Graph, GraphBuilder};
use crate::node::{AnyMsg, Outputs};
use crate::report::{ArmReport, EndReason, RunReport};
use crate::{ArmInfo, CycleSink, ExecConfig, ExecError, RunInfo, SinkPhase, Threads, TimingReport};
use rst_core::Tick;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Arc;

/// What [`Executive::execute`] returns: the report (always) and the error, if the run failed.
#[derive(Debug)]
pub struct RunOutcome {
    /// The run report, also given to the sink's `finish`.
    pub report: RunReport,
    /// Why the run failed, or `None` when it ended by itself.
    pub error: Option<ExecError>,
}

impl RunOutcome {
    /// `Ok(report)` or `Err(error)`.
    pub fn into_result(self) -> Result<RunReport, ExecError> {
        match self.error {
            None => Ok(self.report),
            Some(e) => Err(e),
        }
    }
}

/// A configured run: the cyclic executive over a graph of nodes.
///
/// Per tick `k`, every node steps once, in an order where every producer of a same-tick input
/// steps before its consumer; a feedback edge carries its producer's value of tick `k - 1` (at
/// tick 0 its initial value). For the per-arm graph ([`ArmModules`]): the kinematics, command
/// and resolver nodes read the sensed state at tick `k` (the plant's output of tick `k - 1`, or
/// its `initial()` at tick 0), the plant integrates the joint command of tick `k` and outputs
/// the state at tick `k + 1`. The sink gets, per arm, the state at `k`, the task command and
/// the joint command of `k` ([`rst_core::ArmCycle`]).
pub struct Executive {
    config: ExecConfig,
    graph: Graph,
    cancel: Arc<AtomicBool>,
    progress: Option<Arc<AtomicU64>>,
}

impl std::fmt::Debug for Executive {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Executive")
            .field("config", &self.config)
            .field("graph", &self.graph)
            .finish()
    }
}

impl Executive {
    /// The per-arm graph of `arms` (see [`ArmModules::add_to`]). Checks `config` and the arms
    /// (at least one; ids unique, non-empty, without `/`; dof > 0).
    pub fn new(config: ExecConfig, arms: Vec<ArmModules>) -> Result<Self, ExecError> {
        config.validate()?;
        let list: Vec<(&str, usize)> = arms.iter().map(|a| (a.id.as_str(), a.dof)).collect();
        check_arms(&list)?;
        let mut graph = GraphBuilder::new();
        for arm in arms {
            arm.add_to(&mut graph);
        }
        Self::from_graph(config, graph)
    }

    /// The cooperative graph of `modules` (see [`CooperativeModules::add_to`]): one coordinator
    /// commanding every arm. Checks `config` and the arms as [`new`](Self::new) does, and that
    /// the coordinator was built for this number of arms ([`ExecError::Config`]). The
    /// coordinator's failures are reported as node `coordinator`; the sink gets its object
    /// command as the task tap `object` ([`CycleSink::cycle_with_tasks`]).
    pub fn cooperative(config: ExecConfig, modules: CooperativeModules) -> Result<Self, ExecError> {
        config.validate()?;
        let mut graph = GraphBuilder::new();
        modules.add_to(&mut graph)?;
        Self::from_graph(config, graph)
    }

    /// Any graph with at least one arm tap: checked here (see [`GraphBuilder::build`]).
    pub fn from_graph(config: ExecConfig, graph: GraphBuilder) -> Result<Self, ExecError> {
        config.validate()?;
        let graph = graph.build()?;
        if graph.arms.is_empty() {
            return Err(ExecError::Config {
                field: "arms".into(),
                reason: "a run needs at least one arm".into(),
            });
        }
        Ok(Self {
            config,
            graph,
            cancel: Arc::new(AtomicBool::new(false)),
            progress: None,
        })
    }

    /// Publish progress: after every tick the driver stores the number of ticks completed so
    /// far in `counter` (relaxed ordering; for a progress bar polled from another thread).
    pub fn with_progress_counter(mut self, counter: Arc<AtomicU64>) -> Self {
        self.progress = Some(counter);
        self
    }

    /// Use `flag` as the cancel flag (e.g. one set by a SIGINT handler). When it becomes true
    /// the run stops before the next tick and returns [`ExecError::Cancelled`].
    pub fn with_cancel_flag(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = flag;
        self
    }

    /// The cancel flag (see [`with_cancel_flag`](Self::with_cancel_flag)).
    pub fn cancel_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.cancel)
    }

    /// The configuration.
    pub fn config(&self) -> &ExecConfig {
        &self.config
    }

    /// The checked graph.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    /// What the sink is told at start.
    pub fn info(&self) -> RunInfo {
        RunInfo {
            rate_hz: self.config.rate_hz,
            dt_s: self.config.dt_s(),
            max_ticks: self.config.max_ticks,
            arms: self
                .graph
                .arms()
                .map(|a| {
                    let [command_kind, resolver_kind, plant_kind] = a.kinds;
                    ArmInfo {
                        id: a.id.clone(),
                        dof: a.dof,
                        command_kind,
                        resolver_kind,
                        plant_kind,
                    }
                })
                .collect(),
            tasks: self.graph.tasks().map(|t| t.id.clone()).collect(),
        }
    }

    /// Run to the end and return the report, or the error that stopped the run. The sink's
    /// `finish` has been called either way; [`execute`](Self::execute) also gives the report of
    /// a failed run.
    pub fn run(self, sink: &mut dyn CycleSink) -> Result<RunReport, ExecError> {
        self.execute(sink).into_result()
    }

    /// Run to the end: sink `start`; every node's `set_diagnostics` (what
    /// [`CycleSink::diagnostics`] asks for) and `start` (in execution order); the initial values of the feedback outputs;
    /// the tick loop; every started node's `stop` (same order); sink `finish` with the report.
    /// The first failure stops the loop; failures are ranked by tick, then by the order the
    /// nodes were added to the graph, then the sink, so the error reported does not depend on
    /// thread timing.
    pub fn execute(mut self, sink: &mut dyn CycleSink) -> RunOutcome {
        let info = self.info();
        let dt_s = self.config.dt_s();
        let mut failures: Vec<Failure> = Vec::new();
        let mut started = vec![false; self.graph.nodes.len()];
        let mut result = None;
        let records = sink.records();

        match guarded(|| sink.start(&info)) {
            Ok(()) => {}
            Err(f) => failures.push(sink_failure(SinkPhase::Start, 0, f)),
        }
        if failures.is_empty() {
            let diagnostics = sink.diagnostics();
            let tick0 = Tick::new(0, dt_s);
            for (i, n) in self.graph.nodes.iter_mut().enumerate() {
                n.node.set_diagnostics(diagnostics);
                started[i] = true;
                if let Err(f) = guarded(|| n.node.start(&tick0)) {
                    failures.push(module_failure(&n.info.id, n.rank, 0, f));
                    break;
                }
            }
        }
        let mut initial = Vec::new();
        if failures.is_empty() {
            match initial_values(&mut self.graph) {
                Ok(values) => initial = values,
                Err(f) => failures.push(f),
            }
        }
        if failures.is_empty() {
            let sink = if records { Some(&mut *sink) } else { None };
            let ctx = LoopContext {
                config: &self.config,
                cancel: &self.cancel,
                progress: self.progress.as_deref(),
            };
            let mut r = match self.config.threads {
                Threads::PerStage => crate::threaded::run(&ctx, &mut self.graph, initial, sink),
                Threads::Single => crate::single::run(&ctx, &mut self.graph, initial, sink),
            };
            failures.append(&mut r.failures);
            result = Some(r);
        }

        // Choose the error before stopping: the stops' errors only count when nothing else went
        // wrong.
        failures.sort_by_key(|f| (f.tick, f.rank));
        let loop_failed = failures.iter().any(|f| {
            !matches!(
                f.error,
                ExecError::Cancelled { .. } | ExecError::Overrun { .. }
            )
        });
        let completed = result.as_ref().map_or(0, |r| r.completed);
        let ticks_run = failures
            .first()
            .map_or(completed, |f| f.ticks_run())
            .min(completed);

        let mut stop_failures = Vec::new();
        for (i, n) in self.graph.nodes.iter_mut().enumerate() {
            if started[i] {
                if let Err(f) = guarded(|| n.node.stop()) {
                    stop_failures.push(module_failure(&n.info.id, n.rank, ticks_run, f));
                }
            }
        }
        stop_failures.sort_by_key(|f| (f.tick, f.rank));

        let mut error = failures.into_iter().next().map(|f| f.error);
        if error.is_none() {
            error = stop_failures.into_iter().next().map(|f| f.error);
        }
        let end = match (&error, &result) {
            (Some(e), _) => EndReason::from_error(e),
            (None, Some(r)) if r.all_terminal => EndReason::AllTerminal,
            (None, _) => EndReason::TicksDone,
        };
        let (timing, allocations, tracks, mut finals) = match result {
            Some(r) => (r.timing, r.allocations, r.tracks, r.final_states),
            None => (TimingReport::default(), Vec::new(), Vec::new(), Vec::new()),
        };
        let arms = self
            .graph
            .arms()
            .enumerate()
            .map(|(a, tap)| {
                let track = tracks.get(a);
                ArmReport {
                    id: tap.id.clone(),
                    kinds: tap.kinds,
                    status: track
                        .and_then(|t| ticks_run.checked_sub(1).and_then(|k| t.at(k)))
                        .unwrap_or_default(),
                    first_terminal_tick: track
                        .and_then(|t| t.first_terminal)
                        .filter(|&k| k < ticks_run),
                    final_state: if loop_failed || completed != ticks_run {
                        None
                    } else {
                        finals.get_mut(a).and_then(Option::take)
                    },
                }
            })
            .collect();
        let report = RunReport {
            ticks_run,
            dt_s,
            end,
            arms,
            timing,
            allocations,
        };
        match guarded(|| sink.finish(&report)) {
            Ok(()) => {}
            Err(f) => {
                let f = sink_failure(SinkPhase::Finish, ticks_run, f);
                match &error {
                    None => error = Some(f.error),
                    Some(first) => tracing::error!(
                        "after `{first}`, the sink's finish failed too: {}",
                        f.error
                    ),
                }
            }
        }
        RunOutcome { report, error }
    }
}

/// The checks of a run's arms, `(id, dof)` in order: at least one; ids non-empty, without `/`
/// and unique; dof > 0.
pub(crate) fn check_arms(arms: &[(&str, usize)]) -> Result<(), ExecError> {
    if arms.is_empty() {
        return Err(ExecError::Config {
            field: "arms".into(),
            reason: "a run needs at least one arm".into(),
        });
    }
    for (i, &(id, dof)) in arms.iter().enumerate() {
        let field = || format!("arms[{i}].id");
        if id.is_empty() || id.contains('/') {
            return Err(ExecError::Config {
                field: field(),
                reason: format!("`{id}` must be non-empty and must not contain `/`"),
            });
        }
        if arms[..i].iter().any(|&(other, _)| other == id) {
            return Err(ExecError::Config {
                field: field(),
                reason: format!("two arms are named `{id}`"),
            });
        }
        if dof == 0 {
            return Err(ExecError::Config {
                field: format!("arms[{i}].dof"),
                reason: "an arm needs at least one joint".into(),
            });
        }
    }
    Ok(())
}

fn initial_values(graph: &mut Graph) -> Result<InitialValues, Failure> {
    let mut values = Vec::with_capacity(graph.nodes.len());
    for n in &mut graph.nodes {
        let mut outs: Vec<Box<dyn AnyMsg>> = (0..n.ports.outputs.len())
            .map(|p| n.node.make_output(p))
            .collect();
        let any_initial = n.ports.outputs.iter().any(|p| p.initial);
        if any_initial {
            let mut o = Outputs::new(&mut outs);
            if let Err(f) = guarded(|| n.node.initial(&mut o)) {
                return Err(module_failure(&n.info.id, n.rank, 0, f));
            }
            if let Err(bad) = n.node.check(&o) {
                return Err(bad_output(&n.info.id, n.rank, 0, bad.0));
            }
        }
        values.push(outs);
    }
    Ok(values)
}
