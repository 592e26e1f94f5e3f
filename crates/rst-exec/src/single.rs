//! `Threads::Single`: every node and the sink on the calling thread.
//!
//! Within tick `k` the nodes step in the graph's execution order (every same-tick producer
//! before its consumers), then the sink gets every arm's cycle and the task taps' commands of
//! `k`. Each node writes into one persistent set of output buffers, exactly as in
//! `Threads::PerStage` (where each node's thread owns its outputs and sends copies), so both
//! drivers give bit-identical results. A
//! feedback edge reads a second buffer, the producer's output of the previous tick, which is
//! copied from the current one after the sink took the tick (or holds the initial value at
//! tick 0).

use crate::check;
use crate::driver::{
    bad_output, driver_failure, guarded, module_failure, sink_failure, AllocWindow, InitialValues,
    Lap, LoopContext, LoopResult, StatusTrack,
};
use crate::graph::Graph;
use crate::node::{downcast, AnyMsg, Inputs, Outputs};
use crate::pacer::Pacer;
use crate::report::{Histogram, ModuleTiming};
use crate::{CycleSink, ExecError, SinkPhase, TimingReport};
use rst_core::{ArmCycle, JointCommand, Message, PlantOutput, TaskCommand, Tick};

/// Run the tick loop on the calling thread.
pub(crate) fn run<'s>(
    ctx: &LoopContext<'_>,
    graph: &mut Graph,
    mut current: InitialValues,
    mut sink: Option<&mut (dyn CycleSink + 's)>,
) -> LoopResult {
    let config = ctx.config;
    let dt_s = config.dt_s();
    let recording = sink.is_some();
    // the previous tick's values of the outputs that keep them (feedback edges, state taps)
    let mut previous: Vec<Vec<Option<Box<dyn AnyMsg>>>> = current
        .iter()
        .zip(&graph.nodes)
        .map(|(outs, n)| {
            outs.iter()
                .zip(&n.outputs)
                .map(|(b, port)| port.keeps_previous.then(|| b.clone_box()))
                .collect()
        })
        .collect();
    let mut cycles: Vec<ArmCycle> = graph
        .arms
        .iter()
        .map(|a| ArmCycle::zeros(a.tap.dof))
        .collect();
    let mut tasks: Vec<TaskCommand> = graph.tasks.iter().map(|_| TaskCommand::default()).collect();
    let mut hists: Vec<Histogram> = graph.nodes.iter().map(|_| Histogram::new()).collect();
    let mut sink_hist = Histogram::new();
    let mut tracks = vec![StatusTrack::new(); graph.arms.len()];
    let mut pacer = Pacer::new(config);
    let mut allocs = AllocWindow::new(config.alloc_probe);
    let mut failures = Vec::new();
    let mut completed = 0u64;
    let mut all_terminal = false;

    'ticks: for k in 0..config.max_ticks {
        if ctx.cancelled() {
            failures.push(driver_failure(k, ExecError::Cancelled { tick: k }));
            break;
        }
        let release = pacer.begin(k);
        let timed = pacer.timed(k);
        let tick = Tick::new(k, dt_s);
        if recording {
            for (cycle, arm) in cycles.iter_mut().zip(&graph.arms) {
                let (n, p) = arm.state;
                let state = previous[n][p]
                    .as_deref()
                    .expect("a state tap keeps its previous value");
                check::cycle_state(cycle, downcast::<PlantOutput>(state));
            }
        }
        let mut lap = Lap::start(timed);
        for (i, node) in graph.nodes.iter_mut().enumerate() {
            let (before, rest) = current.split_at_mut(i);
            let inputs = Inputs::graph(&node.inputs, before, &previous);
            let mut outputs = Outputs::new(&mut rest[0]);
            // The next call's clock starts at the previous one's end (the cheap output check
            // counts to the next node): one clock read per call.
            let r = guarded(|| node.node.step(&tick, &inputs, &mut outputs));
            lap.lap(&mut hists[i]);
            if let Err(f) = r {
                failures.push(module_failure(&node.info.id, node.rank, k, f));
                break 'ticks;
            }
            if let Err(bad) = node.node.check(&outputs) {
                failures.push(bad_output(&node.info.id, node.rank, k, bad.0));
                break 'ticks;
            }
        }
        if let Some(sink) = sink.as_mut() {
            for (cycle, arm) in cycles.iter_mut().zip(&graph.arms) {
                let (n, p) = arm.command;
                cycle
                    .command
                    .copy_from_msg(downcast::<TaskCommand>(current[n][p].as_ref()));
                let (n, p) = arm.joint_command;
                cycle
                    .joint_command
                    .copy_from_msg(downcast::<JointCommand>(current[n][p].as_ref()));
            }
            for (task, tap) in tasks.iter_mut().zip(&graph.tasks) {
                let (n, p) = tap.port;
                task.copy_from_msg(downcast::<TaskCommand>(current[n][p].as_ref()));
            }
            let mut lap = Lap::start(timed);
            let r = guarded(|| sink.cycle_with_tasks(&tick, &cycles, &tasks));
            lap.lap(&mut sink_hist);
            if let Err(f) = r {
                failures.push(sink_failure(SinkPhase::Cycle, k, f));
                break;
            }
        }
        for (track, arm) in tracks.iter_mut().zip(&graph.arms) {
            let (n, p) = arm.command;
            track.push(k, downcast::<TaskCommand>(current[n][p].as_ref()).status);
        }
        // The outputs of tick k become the previous values of tick k + 1.
        for (prev, cur) in previous.iter_mut().zip(&current) {
            for (p, c) in prev.iter_mut().zip(cur) {
                if let Some(p) = p {
                    p.copy_from_any(c.as_ref());
                }
            }
        }
        completed = k + 1;
        ctx.progress(completed);
        allocs.tick_done();
        if let Err(e) = pacer.end(k, release) {
            failures.push(driver_failure(k, e));
            break;
        }
        if config.stop_when_all_terminal && tracks.iter().all(|t| t.terminal_at(k)) {
            all_terminal = true;
            break;
        }
    }

    pacer.finish();
    let mut timing = TimingReport::default();
    pacer.fill(&mut timing, completed);
    for (node, hist) in graph.nodes.iter().zip(&hists) {
        timing.modules.push(ModuleTiming {
            arm: node.info.arm.clone(),
            role: node.info.role,
            kind: node.node.kind(),
            step: hist.stats(),
        });
    }
    if recording {
        timing.sink = Some(sink_hist.stats());
    }
    let final_states = graph
        .arms
        .iter()
        .map(|arm| {
            let (n, p) = arm.state;
            Some(downcast::<PlantOutput>(current[n][p].as_ref()).clone())
        })
        .collect();
    LoopResult {
        failures,
        completed,
        all_terminal,
        tracks,
        final_states,
        timing,
        allocations: allocs.report("driver".into()).into_iter().collect(),
    }
}
