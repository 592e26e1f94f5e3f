//! `Threads::PerStage`: one thread per node and one for the sink; the tick loop (driver) on the
//! calling thread.
//!
//! Every edge of the graph is a `bounded(1)` channel of tick-stamped buffers with blocking send
//! and receive, and a return channel for its buffers (see `edge`). A node's thread, per tick
//! `k`: receives the tick from the driver, then every input (each checked to carry tick `k`),
//! steps, checks its outputs, and sends each output to its consumers: stamped `k` on a
//! same-tick edge, `k + 1` on a feedback edge (whose consumer reads it at the next tick; before
//! tick 0 the node sends its initial value stamped 0 there). Then it tells the driver it is
//! done. Control edges are sent before the sink's and the driver's copies, so a failure of the
//! sink never keeps a node from a tick it was released for.
//!
//! The driver releases tick `k` to every node, reads every arm's task command of `k` (for the
//! stop rule) and waits until every node is done with `k` before it decides to release
//! `k + 1`: nodes run in parallel where the graph allows and in lockstep. The sink runs behind
//! the nodes by at most a tick (back-pressure through its bounded inputs); it records cycle `k`
//! once every arm's state at `k + 1` arrived, so that every step of tick `k` succeeded, as in
//! the single-threaded driver. The task taps' commands reach the sink over bounded edges of
//! their own, like the arms' task commands, and go with the cycle of their tick.
//!
//! Shutdown: a thread that ends, normally or with a failure, drops its channel ends. Every peer
//! blocked on one of them is released with "disconnected" and ends too (after receiving what
//! was already sent), so the run always winds down without timeouts. The driver ends the run by
//! dropping its tick senders.

use crate::check;
use crate::driver::{
    bad_output, driver_failure, guarded, module_failure, sink_failure, AllocWindow, Failure,
    InitialValues, Lap, LoopContext, LoopResult, StatusTrack, SINK_RANK,
};
use crate::edge::{edge, recv_signal, signal, Inlet, Outlet, RecvFail, Warmup};
use crate::graph::{Graph, GraphNode};
use crate::node::{downcast, AnyMsg, Inputs, Outputs};
use crate::pacer::Pacer;
use crate::report::{Histogram, ModuleTiming, StageAllocations};
use crate::{CycleSink, ExecError, SinkPhase, TimingReport};
use crossbeam_channel::{Receiver, Sender};
use rst_core::{ArmCycle, JointCommand, Message, PlantOutput, Stamped, TaskCommand, Tick};

type Buf = Box<dyn AnyMsg>;

/// What a thread hands back when it ends.
struct StageExit {
    failure: Option<Failure>,
    hist: Histogram,
    allocs: Option<StageAllocations>,
    /// A node's output buffers after its last step.
    outputs: Vec<Buf>,
}

impl StageExit {
    fn new() -> Self {
        Self {
            failure: None,
            hist: Histogram::new(),
            allocs: None,
            outputs: Vec::new(),
        }
    }
}

/// One consumer of an output: the edge and whether it is a feedback edge.
struct Send1 {
    outlet: Outlet<Buf>,
    delayed: bool,
}

struct NodeWires {
    tick_rx: Receiver<Stamped<Tick>>,
    inputs: Vec<Inlet<Buf>>,
    /// Per output port: control consumers, then the sink's and the driver's copies.
    outputs: Vec<Vec<Send1>>,
    done_tx: Sender<Stamped<()>>,
}

struct DriverWires {
    tick_txs: Vec<Sender<Stamped<Tick>>>,
    done_rxs: Vec<Receiver<Stamped<()>>>,
    /// Per arm: its task command of every tick.
    commands: Vec<Inlet<Buf>>,
}

struct SinkInputs {
    state: Inlet<Buf>,
    command: Inlet<Buf>,
    joint_command: Inlet<Buf>,
}

/// Every input of the sink stage: per arm its taps, then per task tap its task command.
#[derive(Default)]
struct SinkWires {
    arms: Vec<SinkInputs>,
    tasks: Vec<Inlet<Buf>>,
}

/// Build every channel of the run.
fn wire(
    graph: &Graph,
    initial: &InitialValues,
    recording: bool,
) -> (Vec<NodeWires>, DriverWires, SinkWires) {
    let n = graph.nodes.len();
    let mut nodes: Vec<NodeWires> = Vec::with_capacity(n);
    let mut tick_txs = Vec::with_capacity(n);
    let mut done_rxs = Vec::with_capacity(n);
    for node in &graph.nodes {
        let (tick_tx, tick_rx) = signal();
        let (done_tx, done_rx) = signal();
        tick_txs.push(tick_tx);
        done_rxs.push(done_rx);
        nodes.push(NodeWires {
            tick_rx,
            inputs: Vec::with_capacity(node.inputs.len()),
            outputs: (0..node.outputs.len()).map(|_| Vec::new()).collect(),
            done_tx,
        });
    }
    // one channel per edge; inputs are filled in port order
    let mut inlets: Vec<Vec<Option<Inlet<Buf>>>> = graph
        .nodes
        .iter()
        .map(|g| (0..g.inputs.len()).map(|_| None).collect())
        .collect();
    for (i, g) in graph.nodes.iter().enumerate() {
        for (p, port) in g.outputs.iter().enumerate() {
            for &(cn, cp, delayed) in &port.consumers {
                let name = format!(
                    "{}.{}",
                    graph.nodes[cn].info.id, graph.nodes[cn].ports.inputs[cp].name
                );
                let proto = &initial[i][p];
                let (outlet, inlet) = edge(name, || proto.clone_box());
                nodes[i].outputs[p].push(Send1 { outlet, delayed });
                inlets[cn][cp] = Some(inlet);
            }
        }
    }
    for (w, list) in nodes.iter_mut().zip(inlets) {
        w.inputs = list
            .into_iter()
            .map(|i| i.expect("every input is connected (checked when the graph is built)"))
            .collect();
    }
    let mut tap = |(n, p): (usize, usize), name: String, delayed: bool| {
        let proto = &initial[n][p];
        let (outlet, inlet) = edge(name, || proto.clone_box());
        nodes[n].outputs[p].push(Send1 { outlet, delayed });
        inlet
    };
    let mut sink = SinkWires::default();
    if recording {
        for arm in &graph.arms {
            let id = &arm.tap.id;
            sink.arms.push(SinkInputs {
                state: tap(arm.state, format!("sink.{id}/state"), true),
                command: tap(arm.command, format!("sink.{id}/command"), false),
                joint_command: tap(arm.joint_command, format!("sink.{id}/joint_command"), false),
            });
        }
        for task in &graph.tasks {
            let name = format!("sink.{}", task.tap.id);
            sink.tasks.push(tap(task.port, name, false));
        }
    }
    let commands = graph
        .arms
        .iter()
        .map(|arm| tap(arm.command, format!("driver.{}/command", arm.tap.id), false))
        .collect();
    (
        nodes,
        DriverWires {
            tick_txs,
            done_rxs,
            commands,
        },
        sink,
    )
}

/// Warm the tick and done signals of every node in parallel (see `edge::Warmup`), and the
/// calling thread.
fn warm(nodes: &[NodeWires], driver: &DriverWires, dt_s: f64, wu: Warmup) {
    std::thread::scope(|s| {
        for (w, (tick_tx, done_rx)) in nodes
            .iter()
            .zip(driver.tick_txs.iter().zip(&driver.done_rxs))
        {
            // Each warm-up thread first makes its own wait context, so that an attempt's
            // allocation is the channel's registration, not the context's (on a loaded machine
            // an attempt can time out before it registers).
            s.spawn(move || {
                wu.thread();
                wu.channel(tick_tx, &w.tick_rx, || Stamped {
                    tick: 0,
                    payload: Tick::new(0, dt_s),
                })
            });
            s.spawn(move || {
                wu.thread();
                wu.channel(&w.done_tx, done_rx, || Stamped {
                    tick: 0,
                    payload: (),
                })
            });
        }
        wu.thread();
    });
}

/// Receive input `i` of a node or leave the stage loop.
fn recv_input(inlet: &Inlet<Buf>, k: u64, id: &str, rank: u64) -> Result<Buf, Option<Failure>> {
    match inlet.recv(k) {
        Ok(v) => Ok(v),
        Err(RecvFail::Gone) => Err(None),
        Err(RecvFail::Tick { expected, got }) => {
            Err(Some(mismatch(id, rank, inlet.name.clone(), expected, got)))
        }
    }
}

fn mismatch(id: &str, rank: u64, edge: String, expected: u64, got: u64) -> Failure {
    Failure {
        tick: expected,
        rank,
        error: ExecError::TickMismatch {
            id: id.to_owned(),
            edge,
            expected,
            got,
        },
    }
}

fn send_all(outputs: &[Vec<Send1>], values: &[Buf], k: u64) -> bool {
    for (port, value) in outputs.iter().zip(values) {
        for s in port {
            let stamp = if s.delayed { k + 1 } else { k };
            if s.outlet.send(stamp, value).is_err() {
                return false;
            }
        }
    }
    true
}

fn node_stage(
    g: &mut GraphNode,
    mut outs: Vec<Buf>,
    w: NodeWires,
    dt_s: f64,
    probe: Option<fn() -> u64>,
    stride: u64,
) -> StageExit {
    Warmup { probe }.thread();
    let (id, rank) = (g.info.id.clone(), g.rank);
    let mut exit = StageExit::new();
    let mut allocs = AllocWindow::new(probe);
    let mut received: Vec<Buf> = Vec::with_capacity(w.inputs.len());
    // Seed the feedback edges (and the sink's state tap) with the initial values (tick 0).
    let mut seeded = true;
    for (port, value) in w.outputs.iter().zip(&outs) {
        for s in port.iter().filter(|s| s.delayed) {
            seeded &= s.outlet.send(0, value).is_ok();
        }
    }
    let mut k = 0u64;
    'run: while seeded && k < u64::MAX {
        let tick = match recv_signal(&w.tick_rx, k) {
            Ok(t) => t,
            Err(RecvFail::Gone) => break,
            Err(RecvFail::Tick { expected, got }) => {
                exit.failure = Some(mismatch(&id, rank, "tick".into(), expected, got));
                break;
            }
        };
        debug_assert_eq!(tick.dt_s, dt_s);
        for inlet in &w.inputs {
            match recv_input(inlet, k, &id, rank) {
                Ok(b) => received.push(b),
                Err(f) => {
                    exit.failure = f;
                    break 'run;
                }
            }
        }
        let inputs = Inputs::received(&received);
        let mut outputs = Outputs::new(&mut outs);
        let mut lap = Lap::start(k % stride == 0);
        let r = guarded(|| g.node.step(&tick, &inputs, &mut outputs));
        lap.lap(&mut exit.hist);
        let checked = r.is_ok().then(|| g.node.check(&outputs));
        for (inlet, b) in w.inputs.iter().zip(received.drain(..)) {
            inlet.release(b);
        }
        if let Err(f) = r {
            exit.failure = Some(module_failure(&id, rank, k, f));
            break;
        }
        if let Some(Err(bad)) = checked {
            exit.failure = Some(bad_output(&id, rank, k, bad.0));
            break;
        }
        if !send_all(&w.outputs, &outs, k) {
            break;
        }
        if w.done_tx
            .send(Stamped {
                tick: k,
                payload: (),
            })
            .is_err()
        {
            break;
        }
        allocs.tick_done();
        k += 1;
    }
    exit.allocs = allocs.report(id);
    exit.outputs = outs;
    exit
}

fn sink_stage(
    sink: &mut (dyn CycleSink + '_),
    wires: SinkWires,
    dofs: Vec<usize>,
    dt_s: f64,
    probe: Option<fn() -> u64>,
    stride: u64,
) -> StageExit {
    Warmup { probe }.thread();
    let mut exit = StageExit::new();
    let mut allocs = AllocWindow::new(probe);
    let SinkWires {
        arms: inputs,
        tasks: task_inputs,
    } = wires;
    let mut cycles: Vec<ArmCycle> = dofs.iter().map(|&n| ArmCycle::zeros(n)).collect();
    let mut tasks: Vec<TaskCommand> = task_inputs.iter().map(|_| TaskCommand::default()).collect();
    let mut k = 0u64;
    macro_rules! take {
        ($inlet:expr, $k:expr, $end:lifetime) => {
            match recv_input(&$inlet, $k, "sink", SINK_RANK) {
                Ok(v) => v,
                Err(f) => {
                    exit.failure = f;
                    break $end;
                }
            }
        };
    }
    // The state at k + 1 is held (one buffer per arm) until cycle k is written, then becomes
    // cycle k + 1's.
    let mut next: Vec<Option<Buf>> = (0..inputs.len()).map(|_| None).collect();
    'run: {
        for (cycle, input) in cycles.iter_mut().zip(&inputs) {
            let state = take!(input.state, 0, 'run);
            check::cycle_state(cycle, downcast::<PlantOutput>(state.as_ref()));
            input.state.release(state);
        }
        loop {
            for ((cycle, input), held) in cycles.iter_mut().zip(&inputs).zip(next.iter_mut()) {
                let cmd = take!(input.command, k, 'run);
                cycle
                    .command
                    .copy_from_msg(downcast::<TaskCommand>(cmd.as_ref()));
                input.command.release(cmd);
                let jcmd = take!(input.joint_command, k, 'run);
                cycle
                    .joint_command
                    .copy_from_msg(downcast::<JointCommand>(jcmd.as_ref()));
                input.joint_command.release(jcmd);
                *held = Some(take!(input.state, k + 1, 'run));
            }
            for (task, inlet) in tasks.iter_mut().zip(&task_inputs) {
                let cmd = take!(inlet, k, 'run);
                task.copy_from_msg(downcast::<TaskCommand>(cmd.as_ref()));
                inlet.release(cmd);
            }
            let tick = Tick::new(k, dt_s);
            let mut lap = Lap::start(k % stride == 0);
            let r = guarded(|| sink.cycle_with_tasks(&tick, &cycles, &tasks));
            lap.lap(&mut exit.hist);
            if let Err(f) = r {
                exit.failure = Some(sink_failure(SinkPhase::Cycle, k, f));
                break 'run;
            }
            for ((cycle, input), held) in cycles.iter_mut().zip(&inputs).zip(next.iter_mut()) {
                if let Some(state) = held.take() {
                    check::cycle_state(cycle, downcast::<PlantOutput>(state.as_ref()));
                    input.state.release(state);
                }
            }
            allocs.tick_done();
            k += 1;
        }
    }
    exit.allocs = allocs.report("sink".into());
    exit
}

/// Run the tick loop with one thread per node.
pub(crate) fn run<'s>(
    ctx: &LoopContext<'_>,
    graph: &mut Graph,
    initial: InitialValues,
    sink: Option<&mut (dyn CycleSink + 's)>,
) -> LoopResult {
    let config = ctx.config;
    let dt_s = config.dt_s();
    let probe = config.alloc_probe;
    let stride = u64::from(config.timing_stride_ticks.max(1));
    let recording = sink.is_some();
    let n_arms = graph.arms.len();

    let (node_wires, driver, sink_inputs) = wire(graph, &initial, recording);
    let wu = Warmup { probe };
    warm(&node_wires, &driver, dt_s, wu);
    warm_edges(&node_wires, &driver, &sink_inputs, wu);
    let dofs: Vec<usize> = graph.arms.iter().map(|a| a.tap.dof).collect();
    let ids: Vec<String> = graph.nodes.iter().map(|g| g.info.id.clone()).collect();
    let state_taps: Vec<(usize, usize)> = graph.arms.iter().map(|a| a.state).collect();

    let mut failures = Vec::new();
    let mut tracks = vec![StatusTrack::new(); n_arms];
    let mut pacer = Pacer::new(config);
    let mut driver_allocs = AllocWindow::new(probe);
    let mut completed = 0u64;
    let mut all_terminal = false;
    let DriverWires {
        tick_txs,
        done_rxs,
        commands,
    } = driver;

    let (node_exits, sink_exit) = std::thread::scope(|s| {
        let mut handles = Vec::with_capacity(graph.nodes.len());
        for ((g, w), outs) in graph.nodes.iter_mut().zip(node_wires).zip(initial) {
            // a thread name may not hold a NUL: module ids come from users' files
            let name = format!("rst-{}", g.info.id.replace('/', "-").replace('\0', "?"));
            let h = std::thread::Builder::new()
                .name(name)
                .spawn_scoped(s, move || node_stage(g, outs, w, dt_s, probe, stride));
            handles.push(h);
        }
        let sink_handle = sink.map(|sink| {
            std::thread::Builder::new()
                .name("rst-sink".into())
                .spawn_scoped(s, move || {
                    sink_stage(sink, sink_inputs, dofs, dt_s, probe, stride)
                })
        });

        // The driver: the tick loop.
        let spawned =
            handles.iter().all(|h| h.is_ok()) && sink_handle.as_ref().is_none_or(|h| h.is_ok());
        if !spawned {
            failures.push(driver_failure(
                0,
                ExecError::Internal {
                    id: "driver".into(),
                    message: "could not spawn the stage threads".into(),
                },
            ));
        }
        let mut k = 0u64;
        'ticks: while spawned && k < config.max_ticks {
            if ctx.cancelled() {
                failures.push(driver_failure(k, ExecError::Cancelled { tick: k }));
                break;
            }
            let release = pacer.begin(k);
            let tick = Tick::new(k, dt_s);
            for tx in &tick_txs {
                if tx
                    .send(Stamped {
                        tick: k,
                        payload: tick,
                    })
                    .is_err()
                {
                    break 'ticks;
                }
            }
            for (a, inlet) in commands.iter().enumerate() {
                match recv_input(inlet, k, "driver", crate::driver::DRIVER_RANK) {
                    Ok(cmd) => {
                        tracks[a].push(k, downcast::<TaskCommand>(cmd.as_ref()).status);
                        inlet.release(cmd);
                    }
                    Err(None) => break 'ticks,
                    Err(Some(f)) => {
                        failures.push(f);
                        break 'ticks;
                    }
                }
            }
            for rx in &done_rxs {
                match recv_signal(rx, k) {
                    Ok(()) => {}
                    Err(RecvFail::Gone) => break 'ticks,
                    Err(RecvFail::Tick { expected, got }) => {
                        failures.push(driver_failure(
                            expected,
                            ExecError::TickMismatch {
                                id: "driver".into(),
                                edge: "done".into(),
                                expected,
                                got,
                            },
                        ));
                        break 'ticks;
                    }
                }
            }
            completed = k + 1;
            ctx.progress(completed);
            driver_allocs.tick_done();
            if let Err(e) = pacer.end(k, release) {
                failures.push(driver_failure(k, e));
                break;
            }
            if config.stop_when_all_terminal && tracks.iter().all(|t| t.terminal_at(k)) {
                all_terminal = true;
                break;
            }
            k += 1;
        }
        pacer.finish();
        // End of the run: release every stage.
        drop(tick_txs);
        drop(commands);
        drop(done_rxs);

        let node_exits: Vec<StageExit> = handles
            .into_iter()
            .zip(&ids)
            .map(|(h, id)| match h {
                Ok(h) => h
                    .join()
                    .unwrap_or_else(|payload| lost_stage(id.clone(), payload.as_ref())),
                Err(_) => StageExit::new(),
            })
            .collect();
        let sink_exit = sink_handle.map(|h| match h {
            Ok(h) => h
                .join()
                .unwrap_or_else(|payload| lost_stage("sink".into(), payload.as_ref())),
            Err(_) => StageExit::new(),
        });
        (node_exits, sink_exit)
    });

    // Assemble the result.
    let mut timing = TimingReport::default();
    pacer.fill(&mut timing, completed);
    let mut allocations = Vec::new();
    allocations.extend(driver_allocs.report("driver".into()));
    for (g, exit) in graph.nodes.iter().zip(&node_exits) {
        timing.modules.push(ModuleTiming {
            arm: g.info.arm.clone(),
            role: g.info.role,
            kind: g.node.kind(),
            step: exit.hist.stats(),
        });
    }
    let final_states = state_taps
        .iter()
        .map(|&(n, p)| {
            node_exits[n]
                .outputs
                .get(p)
                .map(|b| downcast::<PlantOutput>(b.as_ref()).clone())
        })
        .collect();
    for exit in node_exits {
        allocations.extend(exit.allocs);
        failures.extend(exit.failure);
    }
    if let Some(exit) = sink_exit {
        timing.sink = Some(exit.hist.stats());
        allocations.extend(exit.allocs);
        failures.extend(exit.failure);
    }
    if completed < config.max_ticks && !all_terminal && failures.is_empty() {
        failures.push(driver_failure(
            completed,
            ExecError::Internal {
                id: "driver".into(),
                message: format!("a stage ended without a failure at tick {completed}"),
            },
        ));
    }
    LoopResult {
        failures,
        completed,
        all_terminal,
        tracks,
        final_states,
        timing,
        allocations,
    }
}

/// Warm every edge: each outlet of a node against the inlet it feeds. The inlets live in the
/// consumers' wires (and the sink's and the driver's); pair them by name.
fn warm_edges(nodes: &[NodeWires], driver: &DriverWires, sink: &SinkWires, wu: Warmup) {
    let mut inlets: Vec<&Inlet<Buf>> = Vec::new();
    for w in nodes {
        inlets.extend(&w.inputs);
    }
    for s in &sink.arms {
        inlets.extend([&s.state, &s.command, &s.joint_command]);
    }
    inlets.extend(&sink.tasks);
    inlets.extend(&driver.commands);
    std::thread::scope(|s| {
        for w in nodes {
            for port in &w.outputs {
                for send in port {
                    if let Some(inlet) = inlets.iter().find(|i| send.outlet.feeds(i)) {
                        let inlet: &Inlet<Buf> = inlet;
                        let outlet = &send.outlet;
                        s.spawn(move || {
                            wu.thread();
                            wu.edge(outlet, inlet)
                        });
                    }
                }
            }
        }
    });
}

/// A stage thread that panicked outside a guarded call (an executive fault).
fn lost_stage(id: String, payload: &(dyn std::any::Any + Send)) -> StageExit {
    let mut exit = StageExit::new();
    exit.failure = Some(driver_failure(
        0,
        ExecError::Internal {
            id,
            message: format!(
                "stage thread panicked: {}",
                crate::error::panic_message(payload)
            ),
        },
    ));
    exit
}
