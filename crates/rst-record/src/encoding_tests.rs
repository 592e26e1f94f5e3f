//! The protobuf and the JSON encoding record the same content: the same run recorded both ways
//! reads back (through `crate::read`) as the same messages, message for message and value for
//! value, on every topic, including non-finite numbers, negative zero, subnormals, events,
//! goals appearing and disappearing, an invalid arm and several reason names at once.
//!
//! Values are compared exactly: the JSON text holds the shortest round-trip form of every
//! double and serde_json parses it correctly rounded (its `float_roundtrip` feature, on in the
//! workspace), while the protobuf path carries the bits themselves (also checked against the
//! recorded inputs below).

use crate::read::{read_messages, read_schemas};
use crate::testing::SineMotion;
use crate::{CooperationSetup, Encoding, McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector6};
use rst_core::{ArmCycle, CommandStatus, JointFlags, Reasons, TaskCommand, TaskMask, Tick};
use std::io::Cursor;

const RATE_HZ: f64 = 50.0;

fn setup(arms: usize) -> RecorderSetup {
    let model = rst_testkit::k1607();
    let arms = (0..arms)
        .map(|i| PlacedArm {
            id: ["left", "right_2", "third-arm"][i].to_string(),
            model: model.clone(),
            world_from_base: Isometry3::from_parts(
                Translation3::new(0.1, 0.6 - 1.2 * i as f64, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2 * i as f64),
            ),
        })
        .collect();
    RecorderSetup::new("equivalence", RATE_HZ, arms)
}

/// Three arms, the last two holding an object (cooperation order: third, then second).
fn cooperative_setup() -> RecorderSetup {
    let mut s = setup(3);
    s.cooperation = Some(CooperationSetup {
        arms: vec![2, 1],
        object_from_grasp: vec![
            Isometry3::translation(0.0, 0.6, 0.0),
            Isometry3::from_parts(
                Translation3::new(0.0, -0.6, 0.0),
                UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2),
            ),
        ],
        size_m: [1.2, 0.2, 0.1],
    });
    s
}

/// The object command of cycle `k` of a cooperative run: sometimes none, sometimes without a
/// goal, sometimes with odd numbers.
fn object_command(k: u64) -> Option<TaskCommand> {
    let f = k as f64;
    let mut cmd = TaskCommand {
        twist_por_in_base: Vector6::new(0.01 * f, -0.0, 5e-324, 0.1, -0.2, 0.3 * f),
        status: CommandStatus::Cruise,
        goal_in_base: Some(Isometry3::from_parts(
            Translation3::new(0.5, 0.1 * f, 0.3),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        )),
        position_error_m: 0.2,
        angle_error_rad: 0.1,
        goal_index: (k % 3) as u32,
        ..TaskCommand::default()
    };
    match k % 7 {
        1 => return None,
        2 => cmd.goal_in_base = None,
        3 => cmd.twist_por_in_base[4] = f64::NAN,
        4 => cmd.status = CommandStatus::Arrived,
        5 => cmd.position_error_m = f64::INFINITY,
        _ => {}
    }
    Some(cmd)
}

/// 120 cycles of sine motion with something unusual in most of them.
fn record(s: &RecorderSetup, encoding: Encoding) -> Vec<u8> {
    let mut motion = SineMotion::for_setup(s, &rst_testkit::k1607_center_q(), 0.4, 2.0);
    let mut cycles: Vec<ArmCycle> = s
        .arms
        .iter()
        .map(|a| ArmCycle::zeros(a.model.dof()))
        .collect();
    let options = RecorderOptions {
        encoding,
        ..RecorderOptions::default()
    };
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), s, &options).unwrap();
    for k in 0..120u64 {
        let tick = Tick::new(k, 1.0 / RATE_HZ);
        motion.fill(&tick, &mut cycles);
        let which = k as usize % cycles.len();
        let c = &mut cycles[which];
        match k % 12 {
            1 => c.joint_command.diagnostics.condition = f64::INFINITY,
            2 => c.actual.q[3] = f64::NAN, // an invalid arm this cycle
            3 => {
                c.plant_flags[2] = JointFlags::AT_HIGH_STOP | JointFlags::HIT_STOP;
                c.plant_flags[5] = JointFlags::from_bits_retain(0xff); // every bit, some undefined
                c.joint_command.diagnostics.reasons = Reasons::AT_STOP
                    | Reasons::RATE_LIMITED
                    | Reasons::DAMPED
                    | Reasons::JOINT_LOCKED;
                c.joint_command.diagnostics.at_stop[2] = true;
            }
            4 => {
                c.command.goal_in_base = None; // the goal disappears
                c.command.mask = TaskMask([true, false, true, false, false, true]);
                c.command.status = CommandStatus::Stalled;
            }
            5 => {
                c.sensed.qd[0] = -0.0;
                c.sensed.qd[1] = 5e-324; // subnormal
                c.sensed.qd[2] = f64::MAX;
                c.joint_command.qd[3] = f64::NEG_INFINITY;
                c.joint_command.diagnostics.weights[4] = 1e-300;
            }
            6 => c.command.goal_index = u32::MAX,
            7 => c.actual.qd[6] = f64::NAN,
            _ => {}
        }
        if s.cooperation.is_some() {
            let object = object_command(k);
            rec.record_with_object(&tick, &cycles, object.as_ref())
                .unwrap();
        } else {
            rec.record(&tick, &cycles).unwrap();
        }
        // undo the oddities that would otherwise persist into the next cycles
        for c in &mut cycles {
            c.plant_flags.fill(JointFlags::default());
            c.joint_command.diagnostics.reasons = Reasons::NONE;
            c.joint_command.diagnostics.at_stop.fill(false);
            c.command.mask = TaskMask::FULL;
            c.command.goal_index = 0;
        }
    }
    rec.finish(&serde_json::json!({"ok": true}))
        .unwrap()
        .writer
        .into_inner()
}

#[test]
fn protobuf_and_json_files_hold_the_same_messages() {
    for (arms, s) in [(1, setup(1)), (3, setup(3)), (3, cooperative_setup())] {
        let cooperative = s.cooperation.is_some();
        let json = read_messages(&record(&s, Encoding::Json)).unwrap();
        let proto = read_messages(&record(&s, Encoding::Protobuf)).unwrap();
        assert_eq!(json.len(), proto.len(), "{arms} arms: message counts");
        let mut topics = std::collections::BTreeSet::new();
        for (j, p) in json.iter().zip(&proto) {
            assert_eq!(
                (&j.topic, &j.schema, j.log_time, j.publish_time, j.sequence),
                (&p.topic, &p.schema, p.log_time, p.publish_time, p.sequence)
            );
            assert_eq!(
                j.value, p.value,
                "{arms} arms, {} at {} ns: JSON and protobuf differ",
                j.topic, j.log_time
            );
            topics.insert(j.topic.clone());
        }
        for t in [
            "/left/joint_state",
            "/left/por",
            "/left/resolver",
            "/left/events",
            "/tf",
        ] {
            assert!(topics.contains(t), "{t} compared");
        }
        if arms > 1 {
            assert!(topics.contains("/coordination/error"));
            assert!(topics.contains("/third-arm/events"));
        }
        assert_eq!(topics.contains("/object/pose"), cooperative);
        if cooperative {
            let object: Vec<_> = json.iter().filter(|m| m.topic == "/object/pose").collect();
            assert_eq!(object.len(), 120);
            // the cases of the object command were all recorded (and compared above)
            assert!(object.iter().any(|m| m.value["has_command"] == false));
            assert!(object
                .iter()
                .any(|m| m.value["has_goal"] == false && m.value["has_command"] == true));
            assert!(object.iter().any(|m| m.value["valid"] == false));
            assert!(object
                .iter()
                .any(|m| m.value["commanded_angular_velocity"]["y"].is_null()));
            let coord = json
                .iter()
                .find(|m| m.topic == "/coordination/error")
                .unwrap();
            assert_eq!(coord.schema, "rst.CooperativeCoordinationError");
            assert_eq!(coord.value["grasp_reference_arm"], "third-arm");
            assert!(coord.value["grasp_position_error_m"].is_number());
        }
    }
}

/// The schemas of a cooperative run's protobuf channels describe their values as those of the
/// other runs do.
#[test]
fn cooperative_protobuf_schemas_describe_the_values() {
    let s = cooperative_setup();
    let a = record(&s, Encoding::Protobuf);
    assert_eq!(a, record(&s, Encoding::Protobuf), "byte-identical reruns");
    let schemas = read_schemas(&a).unwrap();
    assert_eq!(schemas["/object/pose"].0, "rst.ObjectPose");
    for m in read_messages(&a).unwrap() {
        let (_, schema) = &schemas[&m.topic];
        let props = schema["properties"].as_object().unwrap();
        let obj = m.value.as_object().unwrap();
        assert_eq!(
            props.keys().collect::<Vec<_>>(),
            obj.keys().collect::<Vec<_>>(),
            "{}: properties",
            m.topic
        );
    }
}

#[test]
fn protobuf_files_are_smaller_deterministic_and_their_schemas_describe_the_values() {
    let s = setup(2);
    let a = record(&s, Encoding::Protobuf);
    assert_eq!(a, record(&s, Encoding::Protobuf), "byte-identical reruns");
    let json = record(&s, Encoding::Json);
    assert!(
        a.len() < json.len(),
        "{} protobuf bytes, {} JSON",
        a.len(),
        json.len()
    );
    let schemas = read_schemas(&a).unwrap();
    let summary = mcap::Summary::read(&a).unwrap().unwrap();
    for ch in summary.channels.values() {
        let per_cycle = !matches!(ch.topic.as_str(), "/scene" | "/log");
        let want = if per_cycle { "protobuf" } else { "json" };
        assert_eq!(ch.message_encoding, want, "{}", ch.topic);
        let (name, schema) = &schemas[&ch.topic];
        assert_eq!(schema["type"], "object", "{name}");
        assert!(schema["properties"].is_object(), "{name}");
    }
    for m in read_messages(&a).unwrap() {
        let (_, schema) = &schemas[&m.topic];
        let props = schema["properties"].as_object().unwrap();
        let obj = m.value.as_object().unwrap();
        assert_eq!(
            props.keys().collect::<Vec<_>>(),
            obj.keys().collect::<Vec<_>>(),
            "{}: properties",
            m.topic
        );
    }
}

/// The protobuf path is bit-exact: the recorded joint angles and rates, read back, have the
/// bits they were recorded with (NaN payloads aside: non-finite values read as `null`).
#[test]
fn protobuf_doubles_read_back_bit_for_bit() {
    let s = setup(1);
    let options = RecorderOptions {
        encoding: Encoding::Protobuf,
        ..RecorderOptions::default()
    };
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), &s, &options).unwrap();
    let mut c = vec![ArmCycle::zeros(7)];
    let values = [
        0.22767609188704238,
        -0.0,
        5e-324,
        f64::MAX,
        1.0 / 3.0,
        -1.5707563267948965,
        1e300,
    ];
    for (j, v) in values.iter().enumerate() {
        c[0].actual.qd[j] = *v;
        c[0].sensed.q[j] = v * 0.5;
    }
    rec.record(&Tick::new(0, 1.0 / RATE_HZ), &c).unwrap();
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let js = crate::read::topic_messages(&bytes, "/left/joint_state").unwrap();
    for (j, v) in values.iter().enumerate() {
        let got = js[0].value["velocity"][j].as_f64().unwrap();
        assert_eq!(got.to_bits(), v.to_bits(), "velocity[{j}]");
        let got = js[0].value["sensed_position"][j].as_f64().unwrap();
        assert_eq!(got.to_bits(), (v * 0.5).to_bits(), "sensed_position[{j}]");
    }
}
