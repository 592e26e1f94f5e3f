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
use crate::{Encoding, McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rst_core::{ArmCycle, CommandStatus, JointFlags, Reasons, TaskMask, Tick};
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
        rec.record(&tick, &cycles).unwrap();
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
    for arms in [1, 3] {
        let s = setup(arms);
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
