//! The cooperative coordinator's step (issue 16): the commanded arm twists move the object as
//! commanded and hold the grasps (zero relative twist when held), correct a grasp error at the
//! gain's rate, and a grasp beyond its bound stops with a reported condition naming the arm.

use nalgebra::{Isometry3, Vector3};
use rst_coordinate::testing::{assert_bound_exceeded, Arms, ObjectSource, Outs, TwoArms};
use rst_coordinate::{space::CooperativeSpace, Cooperative, CoordinatedArm, Params};
use rst_core::{
    CommandStatus, Coordinator, JointFlags, ModuleError, PoseJacobian, TaskCommand, Tick, Twist,
};

/// Two arms (7 and 6 joints) at two bases, holding an object at `object` with two grasps;
/// `offset` displaces arm 1's POR from its grasp.
struct Rig {
    coordinator: Cooperative,
    arms: TwoArms,
}

fn rig(object: Isometry3<f64>, offset: Isometry3<f64>, twist: Twist, params: &Params) -> Rig {
    let bases = [
        Isometry3::new(Vector3::new(0.0, 0.5, 0.0), Vector3::new(0.0, 0.0, 0.4)),
        Isometry3::new(Vector3::new(0.2, -0.5, 0.1), Vector3::new(0.1, 0.0, -2.0)),
    ];
    let grasps = [
        Isometry3::new(Vector3::new(0.0, 0.15, 0.0), Vector3::new(1.5, 0.0, 0.0)),
        Isometry3::new(Vector3::new(0.0, -0.15, 0.02), Vector3::new(-1.5, 0.2, 0.0)),
    ];
    let dofs = [7, 6];
    let mut kinematics: Vec<PoseJacobian> = dofs.iter().map(|&n| PoseJacobian::zeros(n)).collect();
    for i in 0..2 {
        let world_from_por = if i == 1 {
            object * grasps[i] * offset
        } else {
            object * grasps[i]
        };
        kinematics[i].base_from_por = bases[i].inverse() * world_from_por;
    }
    let arms = TwoArms {
        ids: ["arm1", "arm2"],
        bases,
        grasps,
        inputs: Arms::with_kinematics(kinematics),
    };
    let coordinator =
        Cooperative::new(arms.arms(), Box::new(ObjectSource::constant(twist)), params)
            .expect("valid coordinator");
    Rig { coordinator, arms }
}

fn object() -> Isometry3<f64> {
    Isometry3::new(Vector3::new(0.7, 0.1, 0.5), Vector3::new(0.3, -0.2, 0.9))
}

fn step(r: &mut Rig) -> Result<(TaskCommand, Vec<TaskCommand>), ModuleError> {
    let tick = Tick::new(3, 0.08);
    let mut object = TaskCommand::default();
    let mut out = Outs::new(&[7, 6]);
    r.coordinator
        .step(&tick, &r.arms.inputs, &mut object, &mut out)?;
    Ok((object, out.commands))
}

/// Arm `i`'s commanded POR twist in `world`: (v, w).
fn world_twist(r: &Rig, cmds: &[TaskCommand], i: usize) -> (Vector3<f64>, Vector3<f64>) {
    let t = &cmds[i].twist_por_in_base;
    let rot = r.arms.bases[i].rotation;
    (
        rot * Vector3::new(t[0], t[1], t[2]),
        rot * Vector3::new(t[3], t[4], t[5]),
    )
}

fn por_world(r: &Rig, i: usize) -> Isometry3<f64> {
    r.arms.por()[i]
}

#[test]
fn held_grasps_give_twists_that_move_the_object_rigidly_as_commanded() {
    let twist = Twist::new(0.03, -0.01, 0.02, 0.1, -0.2, 0.05);
    let mut r = rig(object(), Isometry3::identity(), twist, &Params::default());
    let (obj, cmds) = step(&mut r).expect("a step");
    assert_eq!(obj.twist_por_in_base, twist);
    let (v0, w0) = world_twist(&r, &cmds, 0);
    let (v1, w1) = world_twist(&r, &cmds, 1);
    let (p0, p1) = (
        por_world(&r, 0).translation.vector,
        por_world(&r, 1).translation.vector,
    );
    // relative twist of grasp 1 seen from grasp 0: zero (the grasps are held)
    let rel_v = v1 - v0 - w0.cross(&(p1 - p0));
    let rel_w = w1 - w0;
    assert!(
        rel_v.norm() < 1e-14 && rel_w.norm() < 1e-14,
        "{rel_v} {rel_w}"
    );
    // each POR moves as a point of the object: v_o + w_o x (p_i - p_o)
    let p_o = object().translation.vector;
    let (v_o, w_o) = (
        twist.fixed_rows::<3>(0).into_owned(),
        twist.fixed_rows::<3>(3).into_owned(),
    );
    for (i, (v, w)) in [(v0, w0), (v1, w1)].into_iter().enumerate() {
        let p = por_world(&r, i).translation.vector;
        assert!(
            (v - (v_o + w_o.cross(&(p - p_o)))).norm() < 1e-14,
            "arm {i}"
        );
        assert!((w - w_o).norm() < 1e-15, "arm {i}");
        // status and goal are the object's, the goal carried to the arm's grasp in its base
        assert_eq!(cmds[i].status, CommandStatus::Cruise);
        let goal = cmds[i].goal_in_base.expect("a goal");
        let expected = r.arms.bases[i].inverse() * object() * r.arms.grasps[i];
        assert!(rst_kinematics::pose_error(&expected, &goal).norm() < 1e-12);
    }
}

#[test]
fn a_grasp_error_is_corrected_at_the_gains_rate() {
    // arm 2 is 4 mm and 0.5 deg off its grasp; the object stands still
    let offset = Isometry3::new(
        Vector3::new(0.004, 0.0, -0.001),
        Vector3::new(0.0, 0.5f64.to_radians(), 0.0),
    );
    let params = Params::default();
    let mut r = rig(object(), offset, Twist::zeros(), &params);
    let (_, cmds) = step(&mut r).expect("a step");
    let space = CooperativeSpace::new(r.arms.grasps.to_vec(), &[7, 6]).unwrap();
    let por = [por_world(&r, 0), por_world(&r, 1)];
    let e = rst_kinematics::pose_error(&space.held_relative(1), &space.relative_pose(&por, 1));
    // the relative twist the commands produce, in grasp 0's frame, against the error's rate of
    // decay -K e (first order: exact for the position part, to the angle's square for the rest)
    let (v0, w0) = world_twist(&r, &cmds, 0);
    let (v1, w1) = world_twist(&r, &cmds, 1);
    let r0 = por[0].rotation.inverse();
    let d = por[1].translation.vector - por[0].translation.vector;
    let rel_v = r0 * (v1 - v0 - w0.cross(&d));
    let rel_w = r0 * (w1 - w0);
    let k = params.position_gain_per_s;
    // d/dt (p_held - p_rel) = -rel_v must be -K (p_held - p_rel) + the lever of the rotation
    // correction; compare the attitude part exactly and the position part to the lever term
    let e_w = e.fixed_rows::<3>(3).into_owned();
    assert!(
        (rel_w - k * e_w).norm() < 1e-3 * k * e_w.norm(),
        "{rel_w} vs {}",
        k * e_w
    );
    let e_v = e.fixed_rows::<3>(0).into_owned();
    assert!(
        rel_v.dot(&e_v) > 0.9 * k * e_v.norm_squared(),
        "{rel_v} against {e_v}"
    );
}

#[test]
fn a_grasp_beyond_its_bound_stops_naming_the_arm_the_bound_and_its_limits() {
    let params = Params {
        max_grasp_error_m: 0.01,
        ..Params::default()
    };
    let offset = Isometry3::translation(0.0, 0.02, 0.0);
    let mut r = rig(object(), offset, Twist::zeros(), &params);
    r.arms.inputs.states[1].flags[3] = JointFlags::AT_HIGH_STOP;
    assert_bound_exceeded(
        step(&mut r),
        "cooperative",
        &[
            "grasp of arm `arm2` relative to arm `arm1`",
            "relative grasp position error 20.000 mm exceeds its bound 10 mm",
            "joint 4 at its stop",
            "smallest singular value",
        ],
    );
    // within the bound, the same rig steps
    let mut r = rig(
        object(),
        Isometry3::translation(0.0, 0.005, 0.0),
        Twist::zeros(),
        &params,
    );
    assert!(step(&mut r).is_ok());
}

#[test]
fn bad_parameters_and_too_few_arms_are_refused() {
    for (p, field) in [
        (
            Params {
                position_gain_per_s: -1.0,
                ..Params::default()
            },
            "position_gain_per_s",
        ),
        (
            Params {
                attitude_gain_per_s: f64::NAN,
                ..Params::default()
            },
            "attitude_gain_per_s",
        ),
        (
            Params {
                max_grasp_error_m: 0.0,
                ..Params::default()
            },
            "max_grasp_error_m",
        ),
        (
            Params {
                max_grasp_error_rad: -1.0,
                ..Params::default()
            },
            "max_grasp_error_rad",
        ),
    ] {
        match p.validate() {
            Err(ModuleError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
    let p = Params {
        position_gain_per_s: 13.0,
        ..Params::default()
    };
    assert!(p.validate_rate(0.08).is_err());
    assert!(p.validate_rate(0.05).is_ok());
    let one = vec![CoordinatedArm {
        id: "a".into(),
        dof: 7,
        world_from_base: Isometry3::identity(),
        object_from_grasp: Isometry3::identity(),
    }];
    let e = Cooperative::new(
        one,
        Box::new(ObjectSource::constant(Twist::zeros())),
        &Params::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("at least two arms"), "{e}");
}
