//! Cooperative runs: two arms holding one object. The object's pose is the absolute pose of the
//! arms' POR poses, actual and sensed; the grasp errors are zero while the arms hold the grasps
//! and the displacement of an arm otherwise; the file is sound in both encodings; and a setup
//! without a cooperation writes exactly what it wrote before.
// helpers of the tests below, outside #[test] functions
#![allow(clippy::unwrap_used)]

use crate::common::{self, RATE_HZ};
use crate::record::check_structure;

use approx::assert_abs_diff_eq;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3, Vector6};
use rst_coordinate::{grasp_error, CooperativeSpace};
use rst_core::{ArmCycle, CommandStatus, TaskCommand, Tick};
use rst_kinematics::forward_kinematics;
use rst_record::read::{read_metadata, read_schemas, summary_counts, topic_messages};
use rst_record::{
    read_messages, topic_counts, CooperationSetup, Encoding, McapRecorder, RecordError,
    RecorderOptions, RecorderSetup,
};
use serde_json::Value;
use std::io::Cursor;

const ENCODINGS: [Encoding; 2] = [Encoding::Json, Encoding::Protobuf];

fn options(encoding: Encoding) -> RecorderOptions {
    RecorderOptions {
        encoding,
        ..RecorderOptions::default()
    }
}

/// Joint angles of arm `a` in the static (held) fixture.
fn held_q(a: usize) -> Vec<f64> {
    rst_testkit::k1607_center_q()
        .iter()
        .enumerate()
        .map(|(j, q)| q + 0.1 * (a as f64 + 1.0) * (j as f64 * 0.7).sin())
        .collect()
}

/// Actual POR pose in world of arm `a` of `s` at `q`.
fn por(s: &RecorderSetup, a: usize, q: &[f64]) -> Isometry3<f64> {
    s.arms[a].world_from_base * forward_kinematics(&s.arms[a].model, q).unwrap()
}

/// Where the fixture's object is while the arms are at [`held_q`].
fn held_object() -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.5, 0.02, 0.6),
        UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3),
    )
}

/// The two fixture arms holding [`held_object`] with the grasps they have at [`held_q`].
fn cooperative_setup() -> RecorderSetup {
    let mut s = common::setup(2, RATE_HZ);
    let object = held_object();
    let grasps = (0..2)
        .map(|a| object.inverse() * por(&s, a, &held_q(a)))
        .collect();
    s.cooperation = Some(CooperationSetup {
        arms: vec![0, 1],
        object_from_grasp: grasps,
        size_m: [0.4, 0.25, 0.1],
    });
    s
}

fn space(s: &RecorderSetup) -> CooperativeSpace {
    let c = s.cooperation.as_ref().unwrap();
    let dofs: Vec<usize> = c.arms.iter().map(|&a| s.arms[a].model.dof()).collect();
    CooperativeSpace::new(c.object_from_grasp.clone(), &dofs).unwrap()
}

/// An object command of cycle `k`: a twist in world, a status, a goal from tick 3 on.
fn object_command(k: u64) -> TaskCommand {
    let f = k as f64;
    TaskCommand {
        twist_por_in_base: Vector6::new(0.01 * f, -0.02, 0.03, 0.001, 0.002 * f, -0.003),
        status: if k < 5 {
            CommandStatus::Accelerating
        } else {
            CommandStatus::Cruise
        },
        goal_in_base: (k >= 3).then(|| held_object() * Isometry3::translation(0.1, 0.0, 0.05)),
        position_error_m: 0.1 / (1.0 + f),
        angle_error_rad: 0.01 * f,
        goal_index: (k / 4) as u32,
        ..TaskCommand::default()
    }
}

/// Record `ticks` cycles of the sine motion with the object command of each cycle; `edit` may
/// change a cycle's records first.
fn record_moving(
    s: &RecorderSetup,
    encoding: Encoding,
    ticks: u64,
    mut edit: impl FnMut(u64, &mut [ArmCycle]),
) -> Vec<u8> {
    let mut m = common::motion(s, 2.0);
    let mut c = common::cycles(s);
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), s, &options(encoding)).unwrap();
    for k in 0..ticks {
        let tick = Tick::new(k, 1.0 / s.rate_hz);
        m.fill(&tick, &mut c);
        edit(k, &mut c);
        rec.record_with_object(&tick, &c, Some(&object_command(k)))
            .unwrap();
    }
    rec.finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner()
}

/// Record `ticks` cycles with every arm at [`held_q`] (actual and sensed), without an object
/// command.
fn record_held(s: &RecorderSetup, encoding: Encoding, ticks: u64) -> Vec<u8> {
    let mut c = common::cycles(s);
    for (a, cycle) in c.iter_mut().enumerate() {
        cycle.actual.q.copy_from_slice(&held_q(a));
        cycle.sensed.q.copy_from_slice(&held_q(a));
    }
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), s, &options(encoding)).unwrap();
    for k in 0..ticks {
        rec.record_with_object(&Tick::new(k, 1.0 / s.rate_hz), &c, None)
            .unwrap();
    }
    rec.finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner()
}

/// Record one cycle `c` of setup `s` (tick 0, no object command); its `/coordination/error`.
fn first_coordination_error(s: &RecorderSetup, c: &[rst_core::ArmCycle]) -> Value {
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), s, &RecorderOptions::default()).unwrap();
    rec.record(&Tick::new(0, 1.0 / RATE_HZ), c).unwrap();
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    topic_messages(&bytes, "/coordination/error").unwrap()[0]
        .value
        .clone()
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    )
}

fn quat(v: &Value) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(
        v["w"].as_f64().unwrap(),
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    ))
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

#[test]
fn a_cooperative_file_is_sound_in_both_encodings_with_one_object_pose_per_cycle() {
    let s = cooperative_setup();
    let ticks = 30;
    for encoding in ENCODINGS {
        let bytes = record_moving(&s, encoding, ticks, |_, _| {});
        assert_eq!(
            bytes,
            record_moving(&s, encoding, ticks, |_, _| {}),
            "{encoding:?}: byte-identical reruns"
        );
        let counts = topic_counts(&bytes).unwrap();
        assert_eq!(summary_counts(&bytes).unwrap().unwrap(), counts);
        for topic in [
            "/object/pose",
            "/coordination/error",
            "/tf",
            "/left/por",
            "/right/joint_state",
        ] {
            assert_eq!(counts[topic], ticks, "{encoding:?} {topic}");
        }
        let schemas = read_schemas(&bytes).unwrap();
        assert_eq!(schemas["/object/pose"].0, "rst.ObjectPose");
        assert_eq!(
            schemas["/coordination/error"].0,
            "rst.CooperativeCoordinationError"
        );
        for m in read_messages(&bytes).unwrap() {
            let (name, schema) = &schemas[&m.topic];
            assert_eq!(&m.schema, name);
            check_structure(schema, &m.value, &m.topic);
        }
        // the object's frames on /tf, under world; the goal from tick 3 on
        let tf = topic_messages(&bytes, "/tf").unwrap();
        for (k, msg) in tf.iter().enumerate() {
            let transforms = msg.value["transforms"].as_array().unwrap();
            let find = |child: &str| transforms.iter().find(|t| t["child_frame_id"] == child);
            let object = find("object").unwrap();
            assert_eq!(object["parent_frame_id"], "world");
            assert_eq!(find("object_goal").is_some(), k >= 3, "tick {k}");
        }
        // the object's box on /scene, on the object frame
        let scene = topic_messages(&bytes, "/scene").unwrap();
        let entities = scene[0].value["entities"].as_array().unwrap();
        let object = entities.iter().find(|e| e["id"] == "object").unwrap();
        assert_eq!(object["frame_id"], "object");
        assert_eq!(object["frame_locked"], true);
        let cube = &object["cubes"][0];
        assert_eq!(
            [
                f(&cube["size"]["x"]),
                f(&cube["size"]["y"]),
                f(&cube["size"]["z"])
            ],
            [0.4, 0.25, 0.1]
        );
        assert!(f(&cube["color"]["a"]) < 1.0, "translucent");
        let meta = read_metadata(&bytes).unwrap();
        assert_eq!(meta["rst.cooperation"]["arms"], "left,right");
        assert_eq!(meta["rst.cooperation"]["reference_arm"], "left");
        assert_eq!(meta["rst.cooperation"]["size_m"], "0.4,0.25,0.1");
        assert!(meta["rst.cooperation"].contains_key("grasp.right.quat_wxyz"));
        // a recovered copy holds the same messages and metadata
        let (out, report) = rst_record::recover(&bytes[..], Cursor::new(Vec::new())).unwrap();
        assert!(report.input_complete);
        let out = out.into_inner();
        assert_eq!(read_messages(&out).unwrap(), read_messages(&bytes).unwrap());
        assert_eq!(read_metadata(&out).unwrap(), meta);
    }
}

#[test]
fn the_object_pose_is_the_absolute_pose_of_the_actual_and_the_sensed_por_poses() {
    let s = cooperative_setup();
    let sp = space(&s);
    for encoding in ENCODINGS {
        let bytes = record_moving(&s, encoding, 20, |_, _| {});
        let object = topic_messages(&bytes, "/object/pose").unwrap();
        let js: Vec<_> = ["left", "right"]
            .iter()
            .map(|a| topic_messages(&bytes, &format!("/{a}/joint_state")).unwrap())
            .collect();
        let tf = topic_messages(&bytes, "/tf").unwrap();
        for k in 0..20 {
            let o = &object[k].value;
            let actual: Vec<Isometry3<f64>> = (0..2)
                .map(|a| por(&s, a, &numbers(&js[a][k].value["position"])))
                .collect();
            let sensed: Vec<Isometry3<f64>> = (0..2)
                .map(|a| por(&s, a, &numbers(&js[a][k].value["sensed_position"])))
                .collect();
            let want = sp.absolute_pose(&actual);
            assert_eq!(o["valid"], true);
            assert_abs_diff_eq!(v3(&o["position"]), want.translation.vector, epsilon = 1e-12);
            assert!(quat(&o["orientation"]).angle_to(&want.rotation) < 1e-12);
            let want_sensed = sp.absolute_pose(&sensed);
            assert_eq!(o["sensed_valid"], true);
            assert_abs_diff_eq!(
                v3(&o["sensed_position"]),
                want_sensed.translation.vector,
                epsilon = 1e-12
            );
            assert!(quat(&o["sensed_orientation"]).angle_to(&want_sensed.rotation) < 1e-12);
            // the sensed joint angles differ a little from the actual ones
            assert!((want_sensed.translation.vector - want.translation.vector).norm() > 1e-7);
            // the `object` frame of /tf is the same pose
            let t = tf[k].value["transforms"]
                .as_array()
                .unwrap()
                .iter()
                .find(|t| t["child_frame_id"] == "object")
                .unwrap();
            assert_abs_diff_eq!(
                v3(&t["translation"]),
                want.translation.vector,
                epsilon = 1e-12
            );
            assert!(quat(&t["rotation"]).angle_to(&want.rotation) < 1e-12);
            // the object command as given, twist in world
            let cmd = object_command(k as u64);
            assert_eq!(o["frame_id"], "world");
            assert_eq!(o["has_command"], true);
            let tw = cmd.twist_por_in_base;
            assert_eq!(
                v3(&o["commanded_velocity"]),
                Vector3::new(tw[0], tw[1], tw[2])
            );
            assert_eq!(
                v3(&o["commanded_angular_velocity"]),
                Vector3::new(tw[3], tw[4], tw[5])
            );
            assert_eq!(o["status"], cmd.status.as_str());
            assert_eq!(o["status_code"], if k < 5 { 1 } else { 2 });
            assert_eq!(f(&o["position_error_m"]), cmd.position_error_m);
            assert_eq!(f(&o["angle_error_rad"]), cmd.angle_error_rad);
            assert_eq!(o["goal_index"], cmd.goal_index);
            match cmd.goal_in_base {
                Some(g) => {
                    assert_eq!(o["has_goal"], true);
                    assert_eq!(v3(&o["goal"]["position"]), g.translation.vector);
                    let e = rst_kinematics::pose_error(&g, &want);
                    assert_abs_diff_eq!(
                        f(&o["actual_position_error_m"]),
                        e.fixed_rows::<3>(0).norm(),
                        epsilon = 1e-12
                    );
                    assert_abs_diff_eq!(
                        f(&o["actual_angle_error_rad"]),
                        e.fixed_rows::<3>(3).norm(),
                        epsilon = 1e-12
                    );
                }
                None => {
                    assert_eq!(o["has_goal"], false);
                    assert!(o["goal"]["position"]["x"].is_null());
                    assert!(o["actual_position_error_m"].is_null());
                }
            }
        }
    }
}

/// The recorder exposes the pose it recorded, the same bits as `absolute_pose` of the actual
/// POR poses.
#[test]
fn the_recorder_exposes_the_object_pose_of_the_last_cycle() {
    let s = cooperative_setup();
    let sp = space(&s);
    let mut m = common::motion(&s, 2.0);
    let mut c = common::cycles(&s);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    assert_eq!(rec.world_from_object(), None);
    for k in 0..6u64 {
        let tick = Tick::new(k, 1.0 / RATE_HZ);
        m.fill(&tick, &mut c);
        rec.record(&tick, &c).unwrap();
        let actual: Vec<Isometry3<f64>> = (0..2)
            .map(|a| por(&s, a, c[a].actual.q.as_slice()))
            .collect();
        assert_eq!(rec.world_from_object(), Some(sp.absolute_pose(&actual)));
    }
    let plain = common::setup(2, RATE_HZ);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &plain, &RecorderOptions::default()).unwrap();
    rec.record(&Tick::new(0, 1.0 / RATE_HZ), &c).unwrap();
    assert_eq!(rec.world_from_object(), None);
}

#[test]
fn grasp_errors_are_zero_while_the_arms_hold_the_grasps() {
    let s = cooperative_setup();
    for encoding in ENCODINGS {
        let bytes = record_held(&s, encoding, 5);
        let coord = topic_messages(&bytes, "/coordination/error").unwrap();
        let object = topic_messages(&bytes, "/object/pose").unwrap();
        assert_eq!(coord.len(), 5);
        for (c, o) in coord.iter().zip(&object) {
            let c = &c.value;
            assert_eq!(c["grasp_reference_arm"], "left");
            for key in [
                "grasp_position_error_m",
                "grasp_attitude_error_rad",
                "sensed_grasp_position_error_m",
                "sensed_grasp_attitude_error_rad",
            ] {
                assert_abs_diff_eq!(f(&c[key]), 0.0, epsilon = 1e-12);
                assert_abs_diff_eq!(f(&c["pairs"][0][key]), 0.0, epsilon = 1e-12);
            }
            assert_eq!(c["pairs"][0]["arm"], "right");
            // the distance between the PORs, as in every multi-arm run
            let d = por(&s, 1, &held_q(1)).translation.vector
                - por(&s, 0, &held_q(0)).translation.vector;
            assert_abs_diff_eq!(f(&c["position_m"]), d.norm(), epsilon = 1e-12);
            assert!(d.norm() > 0.1);
            // held exactly, the object is where the grasps were taken
            let o = &o.value;
            assert_abs_diff_eq!(
                v3(&o["position"]),
                held_object().translation.vector,
                epsilon = 1e-12
            );
            assert!(quat(&o["orientation"]).angle_to(&held_object().rotation) < 1e-12);
            // no command was given
            assert_eq!(o["has_command"], false);
            assert_eq!(o["status"], "");
            assert_eq!(o["status_code"], -1);
            assert!(o["commanded_velocity"]["x"].is_null());
            assert!(o["position_error_m"].is_null());
        }
    }
}

/// Arm 1's base displaced by `world_from_shift` (applied in world) after the grasps were taken.
fn displaced(world_from_shift: Isometry3<f64>) -> RecorderSetup {
    let mut s = cooperative_setup();
    s.arms[1].world_from_base = world_from_shift * s.arms[1].world_from_base;
    s
}

#[test]
fn grasp_errors_are_the_displacement_of_an_arm_from_its_grasp() {
    // translated by d: a position error |d|, no attitude error
    let d = Vector3::new(0.003, -0.004, 0.012);
    let s = displaced(Isometry3::from_parts(
        Translation3::from(d),
        UnitQuaternion::identity(),
    ));
    for encoding in ENCODINGS {
        let bytes = record_held(&s, encoding, 3);
        for c in topic_messages(&bytes, "/coordination/error").unwrap() {
            let c = &c.value;
            for (pos, att) in [
                ("grasp_position_error_m", "grasp_attitude_error_rad"),
                (
                    "sensed_grasp_position_error_m",
                    "sensed_grasp_attitude_error_rad",
                ),
            ] {
                assert_abs_diff_eq!(f(&c[pos]), 0.013, epsilon = 1e-12);
                assert_abs_diff_eq!(f(&c[att]), 0.0, epsilon = 1e-12);
                assert_abs_diff_eq!(f(&c["pairs"][0][pos]), 0.013, epsilon = 1e-12);
                assert_abs_diff_eq!(f(&c["pairs"][0][att]), 0.0, epsilon = 1e-12);
            }
        }
    }
    // turned by 0.05 rad about world z through the origin: that angle, and the POR moved
    // by |R p - p|
    let angle = 0.05;
    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
    let s = displaced(Isometry3::from_parts(Translation3::identity(), r));
    let p1 = cooperative_setup().arms[1].world_from_base
        * forward_kinematics(&s.arms[1].model, &held_q(1)).unwrap();
    let moved = (r * p1.translation.vector - p1.translation.vector).norm();
    assert!(moved > 0.01);
    for encoding in ENCODINGS {
        let bytes = record_held(&s, encoding, 3);
        for c in topic_messages(&bytes, "/coordination/error").unwrap() {
            let c = &c.value;
            assert_abs_diff_eq!(f(&c["grasp_position_error_m"]), moved, epsilon = 1e-12);
            assert_abs_diff_eq!(f(&c["grasp_attitude_error_rad"]), angle, epsilon = 1e-12);
            assert_abs_diff_eq!(
                f(&c["pairs"][0]["grasp_attitude_error_rad"]),
                angle,
                epsilon = 1e-12
            );
        }
    }
}

/// The sensed grasp errors come from the sensed joint angles: `grasp_error` of the sensed POR
/// poses, while the actual ones stay zero.
#[test]
fn sensed_grasp_errors_come_from_the_sensed_joint_angles() {
    let s = cooperative_setup();
    let sp = space(&s);
    let mut c = common::cycles(&s);
    for (a, cycle) in c.iter_mut().enumerate() {
        cycle.actual.q.copy_from_slice(&held_q(a));
        cycle.sensed.q.copy_from_slice(&held_q(a));
    }
    c[1].sensed.q[2] += 0.01;
    c[1].sensed.q[5] -= 0.02;
    let msg = &first_coordination_error(&s, &c);
    let sensed: Vec<Isometry3<f64>> = (0..2)
        .map(|a| por(&s, a, c[a].sensed.q.as_slice()))
        .collect();
    let want = grasp_error(&sp, &sensed);
    assert!(want.position_m > 1e-3 && want.attitude_rad > 1e-3);
    assert_abs_diff_eq!(
        f(&msg["sensed_grasp_position_error_m"]),
        want.position_m,
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(
        f(&msg["sensed_grasp_attitude_error_rad"]),
        want.attitude_rad,
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(f(&msg["grasp_position_error_m"]), 0.0, epsilon = 1e-12);
    assert_abs_diff_eq!(f(&msg["grasp_attitude_error_rad"]), 0.0, epsilon = 1e-12);
}

/// Three arms, the third holding the object with the first (cooperation order [2, 0]): the
/// grasp errors are the third's against the first's grasp; the second arm holds nothing and has
/// none; the pairs stay against setup arm 0.
#[test]
fn a_cooperation_of_some_arms_in_its_own_order() {
    let mut s = common::setup(3, RATE_HZ);
    let q = |a: usize| held_q(a % 2);
    let object = held_object();
    s.cooperation = Some(CooperationSetup {
        arms: vec![2, 0],
        object_from_grasp: vec![
            object.inverse() * por(&s, 2, &q(2)),
            object.inverse() * por(&s, 0, &q(0)),
        ],
        size_m: [0.1, 0.1, 0.1],
    });
    // displace arm 0 by 1 cm along x
    s.arms[0].world_from_base = Isometry3::translation(0.01, 0.0, 0.0) * s.arms[0].world_from_base;
    let mut c = common::cycles(&s);
    for (a, cycle) in c.iter_mut().enumerate() {
        cycle.actual.q.copy_from_slice(&q(a));
        cycle.sensed.q.copy_from_slice(&q(a));
    }
    let msg = &first_coordination_error(&s, &c);
    assert_eq!(msg["reference_arm"], "left");
    assert_eq!(msg["grasp_reference_arm"], "third");
    assert_abs_diff_eq!(f(&msg["grasp_position_error_m"]), 0.01, epsilon = 1e-12);
    // pairs: right (holds nothing), third (the grasp reference): no per-pair grasp error
    assert_eq!(msg["pairs"][0]["arm"], "right");
    assert!(msg["pairs"][0]["grasp_position_error_m"].is_null());
    assert_eq!(msg["pairs"][1]["arm"], "third");
    assert!(msg["pairs"][1]["grasp_position_error_m"].is_null());
}

#[test]
fn non_finite_joint_angles_make_the_object_pose_and_grasp_errors_null() {
    let s = cooperative_setup();
    for encoding in ENCODINGS {
        let bytes = record_moving(&s, encoding, 4, |k, c| {
            if k == 1 {
                c[1].actual.q[3] = f64::NAN;
            }
            if k == 2 {
                c[0].sensed.q[0] = f64::INFINITY;
            }
        });
        let object = topic_messages(&bytes, "/object/pose").unwrap();
        let coord = topic_messages(&bytes, "/coordination/error").unwrap();
        let tf = topic_messages(&bytes, "/tf").unwrap();
        let has_object_frame = |k: usize| {
            tf[k].value["transforms"]
                .as_array()
                .unwrap()
                .iter()
                .any(|t| t["child_frame_id"] == "object")
        };
        // tick 1: the actual pose is unknown, the sensed one known
        assert_eq!(object[1].value["valid"], false);
        assert!(object[1].value["position"]["x"].is_null());
        assert!(object[1].value["rpy_rad"]["roll"].is_null());
        assert_eq!(object[1].value["sensed_valid"], true);
        assert!(coord[1].value["grasp_position_error_m"].is_null());
        assert!(coord[1].value["pairs"][0]["grasp_attitude_error_rad"].is_null());
        assert!(coord[1].value["sensed_grasp_position_error_m"].is_number());
        assert!(!has_object_frame(1));
        // tick 2: the other way round
        assert_eq!(object[2].value["valid"], true);
        assert_eq!(object[2].value["sensed_valid"], false);
        assert!(object[2].value["sensed_position"]["x"].is_null());
        assert!(coord[2].value["grasp_position_error_m"].is_number());
        assert!(coord[2].value["sensed_grasp_position_error_m"].is_null());
        assert!(has_object_frame(2));
        assert!(has_object_frame(3));
    }
}

/// Without a cooperation, `record_with_object(.., None)` is `record`, byte for byte; an object
/// command is refused without touching the file; no object topic, frame or schema appears.
#[test]
fn a_setup_without_cooperation_records_what_it_recorded_before() {
    let s = common::setup(2, RATE_HZ);
    for encoding in ENCODINGS {
        let opts = options(encoding);
        let via_record = common::record(&s, 30, &opts);
        let mut m = common::motion(&s, 30.0 / RATE_HZ);
        let mut c = common::cycles(&s);
        let mut rec = McapRecorder::new(Cursor::new(Vec::new()), &s, &opts).unwrap();
        for k in 0..30 {
            let tick = Tick::new(k, 1.0 / RATE_HZ);
            m.fill(&tick, &mut c);
            if k == 10 {
                let err = rec
                    .record_with_object(&tick, &c, Some(&TaskCommand::default()))
                    .unwrap_err();
                assert!(
                    matches!(err, RecordError::ObjectWithoutCooperation { tick: 10 }),
                    "{err:?}"
                );
            }
            rec.record_with_object(&tick, &c, None).unwrap();
        }
        let bytes = rec
            .finish(&serde_json::json!({"ticks": 30, "arrived": true}))
            .unwrap()
            .writer
            .into_inner();
        assert!(bytes == via_record, "{encoding:?}: the bytes differ");
        let counts = topic_counts(&bytes).unwrap();
        assert!(!counts.contains_key("/object/pose"));
        assert_eq!(
            read_schemas(&bytes).unwrap()["/coordination/error"].0,
            "rst.CoordinationError"
        );
        assert!(!read_metadata(&bytes)
            .unwrap()
            .contains_key("rst.cooperation"));
        for m in topic_messages(&bytes, "/tf").unwrap() {
            for t in m.value["transforms"].as_array().unwrap() {
                assert!(!t["child_frame_id"].as_str().unwrap().starts_with("object"));
            }
        }
        let coord = topic_messages(&bytes, "/coordination/error").unwrap();
        assert!(coord[0].value.get("grasp_position_error_m").is_none());
        assert!(coord[0].value["pairs"][0]
            .get("grasp_position_error_m")
            .is_none());
    }
}

#[test]
fn invalid_cooperations_name_the_field() {
    type Mutation = Box<dyn Fn(&mut RecorderSetup)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (
            Box::new(|s| s.cooperation.as_mut().unwrap().arms = vec![0]),
            "cooperation.arms",
        ),
        (
            Box::new(|s| s.cooperation.as_mut().unwrap().arms = vec![0, 2]),
            "cooperation.arms[1]",
        ),
        (
            Box::new(|s| s.cooperation.as_mut().unwrap().arms = vec![1, 1]),
            "cooperation.arms[1]",
        ),
        (
            Box::new(|s| {
                s.cooperation
                    .as_mut()
                    .unwrap()
                    .object_from_grasp
                    .push(Isometry3::identity())
            }),
            "cooperation.object_from_grasp",
        ),
        (
            Box::new(|s| {
                s.cooperation.as_mut().unwrap().object_from_grasp[1] =
                    Isometry3::translation(f64::NAN, 0.0, 0.0)
            }),
            "cooperation.object_from_grasp[1]",
        ),
        (
            Box::new(|s| s.cooperation.as_mut().unwrap().size_m = [0.1, -0.1, 0.1]),
            "cooperation.size_m",
        ),
        (Box::new(|s| s.arms[1].id = "object".into()), "arms[1].id"),
    ];
    for (mutate, field) in cases {
        let mut s = cooperative_setup();
        mutate(&mut s);
        match McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()) {
            Err(RecordError::InvalidSetup { field: got, .. }) => assert_eq!(got, field),
            Err(other) => panic!("{field}: {other:?}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    // an arm may be called `object` in a run without a cooperation
    let mut s = common::setup(2, RATE_HZ);
    s.arms[1].id = "object".into();
    assert!(McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).is_ok());
    // and a cooperative run keeps `/object/` for itself
    let s = cooperative_setup();
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let schema = serde_json::json!({"type": "object", "properties": {}});
    assert!(rec.add_topic("/object/extra", "x", &schema).is_err());
    assert!(rec.add_topic("/exec/extra", "x", &schema).is_ok());
}
