//! A small closed loop for the tests: kinematics.step -> source.step -> resolver.step ->
//! plant.step, with the timing of `rst_core::roles` (the kinematics stage, the source and the
//! resolver read the sensed state at tick k, the plant integrates over [t_k, t_k + dt]). The
//! executive crate is not used here.

#![allow(dead_code)]
// Test helpers outside `#[test]` functions: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Vector3};
use rst_arm_sim::{output_for, ArmSim};
use rst_core::{
    CommandSource, CommandStatus, JointCommand, JointFlags, JointState, Module, Plant,
    PoseJacobian, Resolver, ResolverInput, StateKinematics, TaskCommand, Tick,
};
use rst_kinematics::{forward_kinematics, ArmModel, KinematicsStage};

/// The POR pose and Jacobian of `sensed` on `arm`, as the arm's kinematics stage computes them.
pub fn kinematics_of(arm: &ArmModel, sensed: &JointState) -> PoseJacobian {
    let mut out = PoseJacobian::zeros(arm.dof());
    KinematicsStage::new(arm)
        .step(&Tick::new(0, 0.08), sensed, &mut out)
        .unwrap();
    out
}

/// A start pose of the K-1607 away from the planar center pose and from singularities [rad].
pub fn start_q() -> Vec<f64> {
    [10.0, 60.0, 15.0, -100.0, 20.0, -70.0, 5.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect()
}

/// Whitney's law with unity weights (rst-resolve), the resolver of the paper's Run 1.
pub fn whitney(arm: &ArmModel) -> rst_resolve::Whitney {
    rst_resolve::Whitney::new(arm, &rst_resolve::Params::default()).expect("default whitney")
}

/// One recorded cycle.
#[derive(Clone, Debug)]
pub struct Cycle {
    pub tick: Tick,
    /// The command of this tick (computed from the sensed state at tick k).
    pub cmd: TaskCommand,
    /// Actual POR pose at tick k (before the plant step).
    pub actual_por: Isometry3<f64>,
    /// Sensed POR pose at tick k.
    pub sensed_por: Isometry3<f64>,
    /// Actual and sensed q at tick k.
    pub actual_q: Vec<f64>,
    pub sensed_q: Vec<f64>,
    /// Plant flags of the step that produced the state at tick k.
    pub flags: Vec<JointFlags>,
}

/// Run until the source reports a terminal status (that cycle included) or `max_ticks`.
pub fn run(
    arm: &ArmModel,
    source: &mut dyn CommandSource,
    resolver: &mut dyn Resolver,
    plant: &mut ArmSim,
    dt_s: f64,
    max_ticks: u64,
) -> Vec<Cycle> {
    let mut out = output_for(plant);
    plant.initial(&mut out).unwrap();
    let mut cmd = TaskCommand::default();
    let mut jcmd = JointCommand::zeros(arm.dof());
    let mut stage = KinematicsStage::new(arm);
    let mut kinematics = PoseJacobian::zeros(arm.dof());
    let mut tick = Tick::new(0, dt_s);
    stage.start(&tick).unwrap();
    source.start(&tick).unwrap();
    resolver.start(&tick).unwrap();
    plant.start(&tick).unwrap();
    let mut trace = Vec::new();
    for _ in 0..max_ticks {
        stage.step(&tick, &out.sensed, &mut kinematics).unwrap();
        source
            .step(&tick, &out.sensed, &kinematics, &mut cmd)
            .unwrap();
        trace.push(Cycle {
            tick,
            cmd: cmd.clone(),
            actual_por: forward_kinematics(arm, out.actual.q.as_slice()).unwrap(),
            sensed_por: kinematics.base_from_por,
            actual_q: out.actual.q.as_slice().to_vec(),
            sensed_q: out.sensed.q.as_slice().to_vec(),
            flags: out.flags.clone(),
        });
        if cmd.status.is_terminal() {
            break;
        }
        let input = ResolverInput {
            command: &cmd,
            sensed: &out.sensed,
            kinematics: &kinematics,
        };
        resolver.step(&tick, &input, &mut jcmd).unwrap();
        plant.step(&tick, &jcmd, &mut out).unwrap();
        tick = tick.next();
    }
    trace
}

/// Distance of `p` from the line through `a` and `b` [m].
pub fn distance_from_line(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let u = (b - a).normalize();
    let r = p - a;
    (r - u * r.dot(&u)).norm()
}

/// Largest distance of the actual POR path from the straight line start -> goal [m].
pub fn worst_path_deviation(trace: &[Cycle], goal: &Isometry3<f64>) -> f64 {
    let a = trace[0].actual_por.translation.vector;
    let b = goal.translation.vector;
    trace
        .iter()
        .map(|c| distance_from_line(&c.actual_por.translation.vector, &a, &b))
        .fold(0.0, f64::max)
}

/// The terminal status of a trace, if it reached one.
pub fn final_status(trace: &[Cycle]) -> CommandStatus {
    trace.last().map(|c| c.cmd.status).unwrap_or_default()
}
