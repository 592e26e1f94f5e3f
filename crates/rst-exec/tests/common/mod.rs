//! Mock modules and sinks for the executive's tests and benches. The mocks compute simple but
//! state-dependent values (so that any change of ordering or feedback shows in the results),
//! and can be told to fail, panic, output NaN, sleep at random (seeded), or log what they saw.
#![allow(dead_code, clippy::unwrap_used)]

use rst_core::{
    ArmCycle, CommandSource, CommandStatus, CoordinatedInputs, CoordinatedOutputs, Coordinator,
    JointCommand, JointFlags, JointState, JointVec, Module, ModuleError, Plant, PlantOutput,
    PoseJacobian, Reasons, Resolver, ResolverInput, StateKinematics, TaskCommand, Tick,
};
use rst_exec::{
    ArmModules, CaptureSink, CoordinatedArm, CycleSink, EndReason, ExecConfig, ExecError,
    Executive, NullSink, Role, RunOutcome, RunReport, SinkError, Threads,
};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// A fault to inject at a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Return `ModuleError::Failed`.
    Error,
    /// Panic.
    Panic,
    /// Write NaN into the output.
    NaN,
    /// Resize an output vector (wrong dof).
    WrongDof,
}

/// Lifecycle counters of one module.
#[derive(Debug, Default)]
pub struct Calls {
    pub starts: AtomicU64,
    pub stops: AtomicU64,
    pub steps: AtomicU64,
}

impl Calls {
    pub fn get(&self) -> (u64, u64, u64) {
        (
            self.starts.load(Ordering::SeqCst),
            self.stops.load(Ordering::SeqCst),
            self.steps.load(Ordering::SeqCst),
        )
    }
}

/// What a mock observed at each step: (tick, the joint vector it read).
pub type Log = Arc<Mutex<Vec<(u64, Vec<f64>)>>>;

/// Behaviour common to the three mocks.
#[derive(Clone, Default)]
pub struct Behaviour {
    pub fault: Option<(u64, Fault)>,
    pub start_fails: bool,
    pub stop_fails: bool,
    /// Seed of random sleeps (0 to 150 us, on about half of the steps).
    pub sleep_seed: Option<u64>,
    /// A fixed sleep at one tick (to force a real-time overrun).
    pub sleep_at: Option<(u64, Duration)>,
    pub calls: Arc<Calls>,
    /// Inputs seen: (tick, q sensed) for the source and the resolver, (tick, qd) for the plant.
    pub log: Option<Log>,
    /// Plant only: outputs, (k + 1, sensed q) after the step of tick k, and (0, sensed q) of
    /// `initial`.
    pub out_log: Option<Log>,
}

impl Behaviour {
    fn fault_at(&self, tick: u64) -> Option<Fault> {
        self.fault.filter(|(t, _)| *t == tick).map(|(_, f)| f)
    }
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Shared plumbing of the mocks.
struct Core {
    kind: &'static str,
    b: Behaviour,
    rng: u64,
}

impl Core {
    fn new(kind: &'static str, b: Behaviour) -> Self {
        let rng = b.sleep_seed.unwrap_or(0);
        Self { kind, b, rng }
    }

    fn start(&mut self) -> Result<(), ModuleError> {
        self.b.calls.starts.fetch_add(1, Ordering::SeqCst);
        if self.b.start_fails {
            return Err(ModuleError::Failed {
                kind: self.kind,
                message: "start refused".into(),
            });
        }
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ModuleError> {
        self.b.calls.stops.fetch_add(1, Ordering::SeqCst);
        if self.b.stop_fails {
            return Err(ModuleError::Failed {
                kind: self.kind,
                message: "stop refused".into(),
            });
        }
        Ok(())
    }

    /// Count, sleep, log, and inject the error or panic faults. Returns the fault to apply to
    /// the output (NaN, WrongDof).
    fn enter(&mut self, tick: &Tick, seen: &[f64]) -> Result<Option<Fault>, ModuleError> {
        self.b.calls.steps.fetch_add(1, Ordering::SeqCst);
        if self.b.sleep_seed.is_some() {
            let r = splitmix(&mut self.rng);
            if r & 1 == 1 {
                std::thread::sleep(Duration::from_micros((r >> 1) % 150));
            }
        }
        if let Some((t, d)) = self.b.sleep_at {
            if t == tick.index {
                std::thread::sleep(d);
            }
        }
        if let Some(log) = &self.b.log {
            log.lock().unwrap().push((tick.index, seen.to_vec()));
        }
        match self.b.fault_at(tick.index) {
            Some(Fault::Error) => Err(ModuleError::Failed {
                kind: self.kind,
                message: format!("injected failure at tick {}", tick.index),
            }),
            Some(Fault::Panic) => panic!("injected panic in {} at tick {}", self.kind, tick.index),
            other => Ok(other),
        }
    }
}

/// Command source: a twist that depends on time and on the sensed state; `Cruise`, then
/// `Arrived` (or `Stalled`) from `terminal_at`.
pub struct MockSource {
    core: Core,
    pub terminal_at: Option<u64>,
    pub stall: bool,
}

impl MockSource {
    pub fn new(b: Behaviour) -> Self {
        Self {
            core: Core::new("mock_source", b),
            terminal_at: None,
            stall: false,
        }
    }
}

impl Module for MockSource {
    fn kind(&self) -> &'static str {
        self.core.kind
    }
    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.core.start()
    }
    fn stop(&mut self) -> Result<(), ModuleError> {
        self.core.stop()
    }
}

impl CommandSource for MockSource {
    fn step(
        &mut self,
        tick: &Tick,
        sensed: &JointState,
        kinematics: &PoseJacobian,
        out: &mut TaskCommand,
    ) -> Result<(), ModuleError> {
        let fault = self.core.enter(tick, sensed.q.as_slice())?;
        let mean_q = sensed.q.mean();
        let x = kinematics.base_from_por.translation.vector.x;
        for i in 0..6 {
            out.twist_por_in_base[i] = 0.1 * (tick.t_s + i as f64).sin() - 0.05 * mean_q - 0.01 * x;
        }
        out.position_error_m = sensed.q.norm();
        out.angle_error_rad = mean_q.abs();
        out.goal_index = (tick.index / 10) as u32;
        out.status = match self.terminal_at {
            Some(t) if tick.index >= t => {
                if self.stall {
                    CommandStatus::Stalled
                } else {
                    CommandStatus::Arrived
                }
            }
            _ => CommandStatus::Cruise,
        };
        match fault {
            Some(Fault::NaN) => out.twist_por_in_base[2] = f64::NAN,
            Some(Fault::WrongDof) => {} // a task command has no joint vectors
            _ => {}
        }
        Ok(())
    }
}

/// Kinematics: POR at `(sum q, mean q, 0)`, Jacobian row 0 = `q`, row 1 = `qd`.
pub struct MockKinematics;

impl Module for MockKinematics {
    fn kind(&self) -> &'static str {
        "mock_kinematics"
    }
}

impl StateKinematics for MockKinematics {
    fn step(
        &mut self,
        _tick: &Tick,
        sensed: &JointState,
        out: &mut PoseJacobian,
    ) -> Result<(), ModuleError> {
        let v = &mut out.base_from_por.translation.vector;
        v.x = sensed.q.sum();
        v.y = sensed.q.mean();
        for i in 0..sensed.q.len() {
            out.jac_por_in_base[(0, i)] = sensed.q[i];
            out.jac_por_in_base[(1, i)] = sensed.qd[i];
        }
        Ok(())
    }
}

/// Resolver: `qd_i = twist[i % 6] (1 + 0.1 i) - 0.2 q_i - 0.1 J[1, i]` with diagnostics that
/// vary.
pub struct MockResolver {
    core: Core,
}

impl MockResolver {
    pub fn new(b: Behaviour) -> Self {
        Self {
            core: Core::new("mock_resolver", b),
        }
    }
}

impl Module for MockResolver {
    fn kind(&self) -> &'static str {
        self.core.kind
    }
    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.core.start()
    }
    fn stop(&mut self) -> Result<(), ModuleError> {
        self.core.stop()
    }
}

impl Resolver for MockResolver {
    fn step(
        &mut self,
        tick: &Tick,
        input: &ResolverInput<'_>,
        out: &mut JointCommand,
    ) -> Result<(), ModuleError> {
        let (cmd, state) = (input.command, input.sensed);
        let fault = self.core.enter(tick, state.q.as_slice())?;
        let n = state.q.len();
        out.diagnostics.reset();
        for i in 0..n {
            out.qd[i] = cmd.twist_por_in_base[i % 6] * (1.0 + 0.1 * i as f64)
                - 0.2 * state.q[i]
                - 0.1 * input.kinematics.jac_por_in_base[(1, i)];
            out.diagnostics.weights[i] = 1.0 + (state.q[i] * 10.0).abs();
            out.diagnostics.at_stop[i] = state.q[i].abs() > 0.05;
        }
        out.diagnostics.sigma_min = 0.5 + 0.1 * state.q.norm();
        out.diagnostics.condition = if tick.index % 7 == 3 {
            f64::INFINITY // allowed: singular
        } else {
            2.0 + state.q[0]
        };
        out.diagnostics.manipulability = cmd.twist_por_in_base.norm();
        out.diagnostics.residual = 1e-3 * tick.t_s;
        out.diagnostics.rate_scale = 1.0 / (1.0 + state.qd.norm());
        out.diagnostics.damping = 0.01 * (tick.index % 3) as f64;
        if tick.index % 5 == 0 {
            out.diagnostics.reasons.insert(Reasons::DAMPED);
        }
        match fault {
            Some(Fault::NaN) => out.qd[n - 1] = f64::INFINITY,
            Some(Fault::WrongDof) => out.qd = JointVec::zeros(n + 1),
            _ => {}
        }
        Ok(())
    }
}

/// Plant: integrates `q += qd dt` (actual); sensed = actual + a deterministic bias depending on
/// the tick; flags mark |q| above 0.05.
pub struct MockPlant {
    core: Core,
    q0: JointVec,
}

impl MockPlant {
    pub fn new(q0: JointVec, b: Behaviour) -> Self {
        Self {
            core: Core::new("mock_plant", b),
            q0,
        }
    }
}

impl Module for MockPlant {
    fn kind(&self) -> &'static str {
        self.core.kind
    }
    fn start(&mut self, _tick: &Tick) -> Result<(), ModuleError> {
        self.core.start()
    }
    fn stop(&mut self) -> Result<(), ModuleError> {
        self.core.stop()
    }
}

impl Plant for MockPlant {
    fn initial(&mut self, out: &mut PlantOutput) -> Result<(), ModuleError> {
        out.actual.q.copy_from(&self.q0);
        out.actual.qd.fill(0.0);
        for i in 0..self.q0.len() {
            out.sensed.q[i] = self.q0[i] + 1e-4 * (i as f64 + 1.0);
        }
        out.sensed.qd.fill(0.0);
        out.flags.fill(JointFlags::default());
        if let Some(log) = &self.core.b.out_log {
            log.lock()
                .unwrap()
                .push((0, out.sensed.q.as_slice().to_vec()));
        }
        Ok(())
    }

    fn step(
        &mut self,
        tick: &Tick,
        cmd: &JointCommand,
        out: &mut PlantOutput,
    ) -> Result<(), ModuleError> {
        let fault = self.core.enter(tick, cmd.qd.as_slice())?;
        let n = out.actual.q.len();
        if cmd.qd.len() != n {
            return Err(ModuleError::DofMismatch {
                expected: n,
                got: cmd.qd.len(),
            });
        }
        for i in 0..n {
            out.actual.q[i] += cmd.qd[i] * tick.dt_s;
            out.actual.qd[i] = cmd.qd[i];
            let bias = 1e-4 * ((tick.index as f64) * 0.37 + i as f64).sin();
            out.sensed.q[i] = out.actual.q[i] + bias;
            out.sensed.qd[i] = out.actual.qd[i] - bias;
            out.flags[i] = if out.actual.q[i].abs() > 0.05 {
                JointFlags::AT_HIGH_STOP
            } else {
                JointFlags::default()
            };
        }
        if let Some(log) = &self.core.b.out_log {
            log.lock()
                .unwrap()
                .push((tick.index + 1, out.sensed.q.as_slice().to_vec()));
        }
        match fault {
            Some(Fault::NaN) => out.sensed.q[0] = f64::NAN,
            Some(Fault::WrongDof) => out.actual.qd = JointVec::zeros(n + 2),
            _ => {}
        }
        Ok(())
    }
}

/// Per-module behaviours of one mock arm.
#[derive(Clone, Default)]
pub struct ArmSpec {
    pub source: Behaviour,
    pub resolver: Behaviour,
    pub plant: Behaviour,
    pub terminal_at: Option<u64>,
    pub stall: bool,
}

/// A mock arm `id` with `dof` joints starting at `q0_i = 0.01 (i + 1) * offset`.
pub fn mock_arm(id: &str, dof: usize, offset: f64, spec: ArmSpec) -> ArmModules {
    let q0 = JointVec::from_fn(dof, |i, _| 0.01 * (i as f64 + 1.0) * offset);
    let mut source = MockSource::new(spec.source);
    source.terminal_at = spec.terminal_at;
    source.stall = spec.stall;
    ArmModules::new(
        id,
        dof,
        Box::new(MockKinematics),
        Box::new(source),
        Box::new(MockResolver::new(spec.resolver)),
        Box::new(MockPlant::new(q0, spec.plant)),
    )
}

/// Mock arm `id` of [`mock_arm`] without its command source, for a coordinator to command.
pub fn coordinated_arm(id: &str, dof: usize, offset: f64, spec: ArmSpec) -> CoordinatedArm {
    let ArmModules {
        id,
        dof,
        kinematics,
        resolver,
        plant,
        ..
    } = mock_arm(id, dof, offset, spec);
    CoordinatedArm::new(id, dof, kinematics, resolver, plant)
}

/// The object commands a [`PullCoordinator`] wrote: (tick, command).
pub type TaskLog = Arc<Mutex<Vec<(u64, TaskCommand)>>>;

/// Test coordinator: pulls each arm toward the next arm's POR (`gain * (p_next - p_self)`,
/// plus a small term of time and the arm's own sensed state), and commands the object with the
/// mean of the arms' twists; `goal_index` is the tick, `position_error_m` the distance of the
/// first two PORs. Can return `ModuleError::BoundExceeded` at a tick.
pub struct PullCoordinator {
    /// Arms it is built for.
    pub arms: usize,
    pub gain: f64,
    /// Tick at which `step` returns `ModuleError::BoundExceeded`.
    pub bound_at: Option<u64>,
    pub calls: Arc<Calls>,
    /// Every object command it wrote: (tick, command).
    pub log: Option<TaskLog>,
}

impl PullCoordinator {
    pub fn new(arms: usize) -> Self {
        Self {
            arms,
            gain: 0.3,
            bound_at: None,
            calls: Arc::default(),
            log: None,
        }
    }
}

/// `impl Module` for a test coordinator `$ty` of kind `$kind` whose field `calls: Arc<Calls>`
/// counts its starts and stops (its `step` counts its steps, see [`coordinator_step`]).
macro_rules! counted_module {
    ($ty:ty, $kind:literal) => {
        impl rst_core::Module for $ty {
            fn kind(&self) -> &'static str {
                $kind
            }
            fn start(&mut self, _tick: &rst_core::Tick) -> Result<(), rst_core::ModuleError> {
                self.calls
                    .starts
                    .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                Ok(())
            }
            fn stop(&mut self) -> Result<(), rst_core::ModuleError> {
                self.calls
                    .stops
                    .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                Ok(())
            }
        }
    };
}
#[allow(unused_imports)] // the realtime tests have no coordinator
pub(crate) use counted_module;

counted_module!(PullCoordinator, "test_pull");

/// The start of a test coordinator's step of `tick`: count the step in `calls`, and at tick
/// `bound_at` fail it as a coordinator whose arm left the grasp (`ModuleError::BoundExceeded`
/// of `kind`, naming the tick).
pub fn coordinator_step(
    kind: &'static str,
    calls: &Calls,
    bound_at: Option<u64>,
    tick: &Tick,
) -> Result<(), ModuleError> {
    calls.steps.fetch_add(1, Ordering::SeqCst);
    if bound_at == Some(tick.index) {
        return Err(ModuleError::BoundExceeded {
            kind,
            message: format!(
                "arm 1 drifted beyond the grasp tolerance at tick {}",
                tick.index
            ),
        });
    }
    Ok(())
}

/// The POR positions (in base) of arm `a` and of the next arm (in a ring) that a test
/// coordinator pulls arm `a` toward.
pub fn own_and_next_por(input: &dyn CoordinatedInputs, a: usize) -> ([f64; 3], [f64; 3]) {
    let n = input.arms();
    let p = |a: usize| input.kinematics(a).base_from_por.translation.vector.into();
    (p(a), p((a + 1) % n))
}

impl Coordinator for PullCoordinator {
    fn arms(&self) -> usize {
        self.arms
    }

    fn step(
        &mut self,
        tick: &Tick,
        input: &dyn CoordinatedInputs,
        object: &mut TaskCommand,
        out: &mut dyn CoordinatedOutputs,
    ) -> Result<(), ModuleError> {
        coordinator_step(self.kind(), &self.calls, self.bound_at, tick)?;
        let n = input.arms();
        assert_eq!(n, out.arms());
        object.twist_por_in_base.fill(0.0);
        for a in 0..n {
            let (own, next) = own_and_next_por(input, a);
            let q = input.state(a).sensed.q.sum();
            let cmd = out.command(a);
            for r in 0..3 {
                cmd.twist_por_in_base[r] =
                    self.gain * (next[r] - own[r]) + 1e-3 * (tick.t_s + q).sin();
            }
            cmd.status = CommandStatus::Cruise;
            object.twist_por_in_base += cmd.twist_por_in_base;
        }
        object.twist_por_in_base /= n as f64;
        object.status = CommandStatus::Cruise;
        object.goal_index = tick.index as u32;
        let p0 = input.kinematics(0).base_from_por.translation.vector;
        let p1 = input.kinematics(1 % n).base_from_por.translation.vector;
        object.position_error_m = (p1 - p0).norm();
        if let Some(log) = &self.log {
            log.lock().unwrap().push((tick.index, object.clone()));
        }
        Ok(())
    }
}

/// A sink that fails (or panics) at a tick, and counts `finish` calls in a shared counter.
pub struct FailingSink {
    pub fail_at: Option<u64>,
    pub panic: bool,
    pub fail_finish: bool,
    pub cycles: u64,
    pub finished: Arc<AtomicU64>,
    pub last_report: Arc<Mutex<Option<RunReport>>>,
}

impl FailingSink {
    pub fn new(fail_at: Option<u64>) -> Self {
        Self {
            fail_at,
            panic: false,
            fail_finish: false,
            cycles: 0,
            finished: Arc::new(AtomicU64::new(0)),
            last_report: Arc::new(Mutex::new(None)),
        }
    }
}

impl CycleSink for FailingSink {
    fn cycle(&mut self, tick: &Tick, _arms: &[ArmCycle]) -> Result<(), SinkError> {
        assert_eq!(
            tick.index, self.cycles,
            "cycles arrive in order without gaps"
        );
        if self.fail_at == Some(tick.index) {
            if self.panic {
                panic!("sink panics at tick {}", tick.index);
            }
            return Err(SinkError::Io(std::io::Error::other("disk full")));
        }
        self.cycles += 1;
        Ok(())
    }

    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError> {
        self.finished.fetch_add(1, Ordering::SeqCst);
        *self.last_report.lock().unwrap() = Some(report.clone());
        if self.fail_finish {
            return Err(SinkError::failed("cannot close"));
        }
        Ok(())
    }
}

/// An allocation-free sink: folds every bit of every cycle into an FNV-1a hash.
#[derive(Default)]
pub struct HashSink {
    pub hash: u64,
    pub cycles: u64,
    pub finished: bool,
}

impl HashSink {
    pub fn new() -> Self {
        Self {
            hash: 0xcbf2_9ce4_8422_2325,
            cycles: 0,
            finished: false,
        }
    }

    fn eat(&mut self, v: u64) {
        for b in v.to_le_bytes() {
            self.hash ^= u64::from(b);
            self.hash = self.hash.wrapping_mul(0x100_0000_01b3);
        }
    }

    fn eat_all(&mut self, v: &[f64]) {
        for x in v {
            self.eat(x.to_bits());
        }
    }
}

impl CycleSink for HashSink {
    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.eat(tick.index);
        self.eat(tick.t_s.to_bits());
        for c in arms {
            self.eat_all(c.sensed.q.as_slice());
            self.eat_all(c.sensed.qd.as_slice());
            self.eat_all(c.actual.q.as_slice());
            self.eat_all(c.actual.qd.as_slice());
            for f in &c.plant_flags {
                self.eat(u64::from(f.bits()));
            }
            self.eat_all(c.command.twist_por_in_base.as_slice());
            self.eat(c.command.status as u64);
            self.eat_all(c.joint_command.qd.as_slice());
            self.eat_all(c.joint_command.diagnostics.weights.as_slice());
            self.eat(c.joint_command.diagnostics.condition.to_bits());
            self.eat(u64::from(c.joint_command.diagnostics.reasons.bits()));
        }
        self.cycles += 1;
        Ok(())
    }

    /// The arms' cycle as in `cycle`, then every task tap's command (nothing without task
    /// taps, so the per-arm graph hashes as before).
    fn cycle_with_tasks(
        &mut self,
        tick: &Tick,
        arms: &[ArmCycle],
        tasks: &[TaskCommand],
    ) -> Result<(), SinkError> {
        self.cycle(tick, arms)?;
        for t in tasks {
            self.eat_all(t.twist_por_in_base.as_slice());
            self.eat(t.status as u64);
            self.eat(u64::from(t.goal_index));
            self.eat(t.position_error_m.to_bits());
        }
        Ok(())
    }

    fn finish(&mut self, _report: &RunReport) -> Result<(), SinkError> {
        self.finished = true;
        Ok(())
    }
}

/// A sink that sets a flag after `after` cycles (to cancel a run from inside it).
pub struct CancellingSink {
    pub after: u64,
    pub flag: Arc<AtomicBool>,
    pub cycles: u64,
    pub finished: u32,
    pub report: Option<RunReport>,
}

impl CycleSink for CancellingSink {
    fn cycle(&mut self, _tick: &Tick, _arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.cycles += 1;
        if self.cycles == self.after {
            self.flag.store(true, Ordering::SeqCst);
        }
        Ok(())
    }

    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError> {
        self.finished += 1;
        self.report = Some(report.clone());
        Ok(())
    }
}

/// Every bit of a captured run, field by field, for bit-exact comparisons.
pub fn cycle_bits(cycles: &[(Tick, Vec<ArmCycle>)]) -> Vec<u64> {
    let mut v = Vec::new();
    let f = |v: &mut Vec<u64>, xs: &[f64]| v.extend(xs.iter().map(|x| x.to_bits()));
    for (tick, arms) in cycles {
        v.push(tick.index);
        v.push(tick.t_s.to_bits());
        v.push(tick.dt_s.to_bits());
        for c in arms {
            f(&mut v, c.sensed.q.as_slice());
            f(&mut v, c.sensed.qd.as_slice());
            f(&mut v, c.actual.q.as_slice());
            f(&mut v, c.actual.qd.as_slice());
            v.extend(c.plant_flags.iter().map(|x| u64::from(x.bits())));
            let cmd = &c.command;
            f(&mut v, cmd.twist_por_in_base.as_slice());
            v.extend(cmd.mask.0.iter().map(|b| u64::from(*b)));
            v.push(cmd.status as u64);
            v.push(cmd.position_error_m.to_bits());
            v.push(cmd.angle_error_rad.to_bits());
            v.push(u64::from(cmd.goal_index));
            v.push(u64::from(cmd.goal_in_base.is_some()));
            let jc = &c.joint_command;
            f(&mut v, jc.qd.as_slice());
            let d = &jc.diagnostics;
            f(
                &mut v,
                &[
                    d.sigma_min,
                    d.condition,
                    d.manipulability,
                    d.residual,
                    d.rate_scale,
                    d.damping,
                ],
            );
            f(&mut v, d.weights.as_slice());
            v.extend(d.at_stop.iter().map(|b| u64::from(*b)));
            v.push(u64::from(d.reasons.bits()));
        }
    }
    v
}

/// Both drivers, the single-threaded one first.
pub const BOTH: [Threads; 2] = [Threads::Single, Threads::PerStage];

/// A run of `ticks` ticks at 100 Hz with `threads`.
pub fn config(threads: Threads, ticks: u64) -> ExecConfig {
    let mut c = ExecConfig::new(100.0, ticks);
    c.threads = threads;
    c
}

/// Every bit of a captured run: the arms' cycles, then every cycle's task commands.
pub fn capture_bits(sink: &CaptureSink) -> Vec<u64> {
    let mut v = cycle_bits(&sink.cycles);
    for tasks in &sink.tasks {
        for t in tasks {
            v.extend(t.twist_por_in_base.iter().map(|x| x.to_bits()));
            v.push(t.status as u64);
            v.push(u64::from(t.goal_index));
            v.push(t.position_error_m.to_bits());
        }
    }
    v
}

/// Run `exec` into a capture sink; it must run and record all its `ticks` ticks.
pub fn run_captured(exec: Executive, ticks: u64) -> CaptureSink {
    let mut sink = CaptureSink::new();
    let report = exec.run(&mut sink).unwrap();
    assert_eq!(report.ticks_run, ticks);
    assert_eq!(sink.cycles.len(), ticks as usize);
    sink
}

/// `run(threads, sleep_seed)` captures one run of a graph. Every run, in both drivers, without
/// and with random sleeps, must be bit-identical to the single-threaded run without sleeps,
/// which is returned.
pub fn assert_bit_identical_in_both_drivers(
    run: impl Fn(Threads, Option<u64>) -> CaptureSink,
) -> CaptureSink {
    let single = run(Threads::Single, None);
    let reference = capture_bits(&single);
    for threads in BOTH {
        for sleep in [None, Some(1), Some(2)] {
            let other = run(threads, sleep);
            assert!(
                capture_bits(&other) == reference,
                "{threads:?} with sleeps {sleep:?} differs from the single-threaded run"
            );
        }
    }
    single
}

/// The run of `outcome` (into `sink`, with `threads`) was stopped by its coordinator of kind
/// `kind` (lifecycle counters `calls`) returning `ModuleError::BoundExceeded` at tick 5 (see
/// [`coordinator_step`]): the error names node `coordinator`, the tick and the kind, and stays
/// that variant; ticks 0..5 completed and were recorded, with their object commands; the sink
/// finished once; the coordinator started, stepped 6 times and stopped. Returns the error.
pub fn assert_stopped_by_bound_at_tick_5<'o>(
    outcome: &'o RunOutcome,
    sink: &CaptureSink,
    calls: &Calls,
    kind: &str,
    threads: Threads,
) -> &'o ExecError {
    let error = outcome.error.as_ref().expect("the run fails");
    match error {
        ExecError::Module {
            id,
            tick,
            source: ModuleError::BoundExceeded { kind: k, message },
        } => {
            assert_eq!((id.as_str(), *tick, *k), ("coordinator", 5, kind));
            assert!(message.contains("tick 5"), "{message}");
        }
        other => panic!("{threads:?}: {other:?}"),
    }
    assert!(matches!(
        error.module_error(),
        Some(ModuleError::BoundExceeded { .. })
    ));
    assert_eq!(outcome.report.ticks_run, 5);
    assert!(matches!(outcome.report.end, EndReason::Failed { .. }));
    assert_eq!(sink.finish_calls, 1);
    assert_eq!(sink.cycles.len(), 5, "{threads:?}");
    assert_eq!(sink.tasks.len(), 5, "{threads:?}");
    assert_eq!(sink.tasks[4][0].goal_index, 4);
    assert_eq!(calls.get(), (1, 1, 6), "{threads:?}");
    error
}

/// The timing of `report` has the coordinator's: of no arm, of kind `kind`, `steps` steps.
pub fn assert_coordinator_timing(report: &RunReport, kind: &str, steps: u64) {
    let timing = report
        .timing
        .modules
        .iter()
        .find(|m| m.role == Role::Coordinator)
        .unwrap();
    assert_eq!((timing.arm.as_str(), timing.kind), ("", kind));
    assert_eq!(timing.step.count, steps);
}

/// `config_error(coordinator_arms, arms)` builds a cooperative graph of a coordinator built
/// for `coordinator_arms` arms and mock arms `(id, dof)`, and returns the field and reason of
/// its `ExecError::Config`. The arms are checked as a per-arm run's: at least one, ids unique,
/// dof > 0; and none may be named `OBJECT_TAP`.
pub fn assert_cooperative_arms_checked(
    config_error: impl Fn(usize, &[(&str, usize)]) -> (String, String),
) {
    assert_eq!(config_error(0, &[]).0, "arms");
    assert_eq!(
        config_error(2, &[("a", 3), ("a", 3)]),
        ("arms[1].id".into(), "two arms are named `a`".into())
    );
    assert_eq!(config_error(1, &[("a", 0)]).0, "arms[0].dof");
    let (field, reason) = config_error(2, &[("a", 3), (rst_exec::OBJECT_TAP, 3)]);
    assert_eq!(field, "arms[1].id");
    assert!(reason.contains("`object`"), "{reason}");
}

/// `config` with the allocation probe of rst-testkit's counting allocator (the binary's
/// global allocator, `alloc.rs`).
pub fn with_alloc_probe(config: ExecConfig) -> ExecConfig {
    ExecConfig {
        alloc_probe: Some(rst_testkit::alloc::allocations),
        ..config
    }
}

/// Every stage of `report` (`stages` of them) measured `ticks - 1` ticks without allocating.
pub fn assert_no_allocations(report: &RunReport, stages: usize, ticks: u64) {
    assert_eq!(report.allocations.len(), stages, "{:?}", report.allocations);
    for s in &report.allocations {
        assert_eq!(s.ticks_measured, ticks - 1, "{s:?}");
        assert_eq!(s.allocations, 0, "stage {} allocated", s.stage);
    }
}

/// The arms of the allocation tests: `(id, dof)`.
pub const PROBE_ARMS: [(&str, usize); 3] = [("left", 7), ("right", 7), ("long", 30)];

/// `run(config, sleep_seed, sink)` runs a cooperative graph of `stages` stages per stage (the
/// driver, the nodes and the sink) with the allocation probe: no stage allocates per cycle in
/// both drivers, with and without random sleeps, with and without a recording sink.
pub fn assert_cooperative_graph_allocates_nothing(
    run: impl Fn(ExecConfig, Option<u64>, &mut dyn CycleSink) -> RunReport,
    stages: usize,
) {
    for (sleep, ticks) in [(None, 400), (Some(4), 150)] {
        let mut sink = HashSink::new();
        let report = run(ExecConfig::new(1000.0, ticks), sleep, &mut sink);
        assert_eq!(sink.cycles, ticks);
        assert_no_allocations(&report, stages, ticks);
        let report = run(ExecConfig::new(1000.0, ticks), sleep, &mut NullSink);
        assert_no_allocations(&report, stages - 1, ticks);
    }
    let mut config = ExecConfig::new(1000.0, 500);
    config.threads = Threads::Single;
    let mut sink = HashSink::new();
    let report = run(config.clone(), None, &mut sink);
    assert_eq!(sink.cycles, 500);
    assert_no_allocations(&report, 1, 500);
    let report = run(config, None, &mut NullSink);
    assert_no_allocations(&report, 1, 500);
}
