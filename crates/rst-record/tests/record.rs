//! What a recording holds: every cycle of every arm, one clock, schemas that match the payloads,
//! frames that compose to the recorded POR, determinism, and clear errors.
// helpers of the tests below, outside #[test] functions
#![allow(clippy::unwrap_used)]

use crate::common;

use approx::assert_abs_diff_eq;
use common::{record, setup, RATE_HZ};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rst_core::{ArmCycle, CommandStatus, JointFlags, Reasons, Tick};
use rst_kinematics::forward_kinematics;
use rst_record::read::{
    read_attachments, read_metadata, read_schemas, run_summary, summary_counts, topic_messages,
};
use rst_record::{
    read_messages, topic_counts, McapRecorder, PlacedArm, RecordError, RecorderOptions,
    RecorderSetup,
};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Cursor;

/// Scene messages the recorder sends in `ticks` cycles at `rate_hz` (period 1 s, first at 0).
fn expected_scenes(ticks: u64, rate_hz: f64) -> u64 {
    let dt_ns = (1e9 / rate_hz).round() as u64;
    let mut last: Option<u64> = None;
    let mut n = 0;
    for k in 0..ticks {
        let t = k * dt_ns;
        if last.is_none_or(|l| t - l >= 1_000_000_000) {
            n += 1;
            last = Some(t);
        }
    }
    n
}

#[test]
fn every_cycle_of_every_arm_is_in_the_file() {
    let s = setup(2, RATE_HZ);
    let ticks = 125;
    let bytes = record(&s, ticks, &RecorderOptions::default());
    let counts = topic_counts(&bytes).unwrap();
    for arm in ["left", "right"] {
        for topic in ["joint_state", "por", "resolver"] {
            assert_eq!(counts[&format!("/{arm}/{topic}")], ticks, "/{arm}/{topic}");
        }
    }
    assert_eq!(counts["/tf"], ticks);
    assert_eq!(counts["/coordination/error"], ticks);
    assert_eq!(counts["/scene"], expected_scenes(ticks, RATE_HZ));
    assert!(counts["/scene"] >= 10, "scene about once a second");
    // the summary section agrees with the stream
    assert_eq!(summary_counts(&bytes).unwrap().unwrap(), counts);

    // every tick of every per-cycle topic, in order
    for arm in ["left", "right"] {
        let msgs = topic_messages(&bytes, &format!("/{arm}/joint_state")).unwrap();
        let ticks_seen: Vec<u64> = msgs
            .iter()
            .map(|m| m.value["tick"].as_u64().unwrap())
            .collect();
        assert_eq!(ticks_seen, (0..ticks).collect::<Vec<_>>());
    }
}

#[test]
fn one_arm_runs_have_no_coordination_topic() {
    let s = setup(1, RATE_HZ);
    let bytes = record(&s, 20, &RecorderOptions::default());
    let counts = topic_counts(&bytes).unwrap();
    assert!(!counts.contains_key("/coordination/error"));
    assert_eq!(counts["/left/por"], 20);
}

#[test]
fn one_clock_sim_time_in_log_publish_and_message_timestamps() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 40, &RecorderOptions::default());
    let dt_ns = 80_000_000u64;
    for m in read_messages(&bytes).unwrap() {
        assert_eq!(m.log_time, m.publish_time, "{}", m.topic);
        assert_eq!(m.log_time % dt_ns, 0, "{} on the tick grid", m.topic);
        let stamps: Vec<&Value> = match m.topic.as_str() {
            "/tf" => m.value["transforms"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| &t["timestamp"])
                .collect(),
            "/scene" => m.value["entities"]
                .as_array()
                .unwrap()
                .iter()
                .map(|e| &e["timestamp"])
                .collect(),
            _ => vec![&m.value["timestamp"]],
        };
        assert!(!stamps.is_empty());
        for ts in stamps {
            let ns = ts["sec"].as_u64().unwrap() * 1_000_000_000 + ts["nsec"].as_u64().unwrap();
            assert_eq!(ns, m.log_time, "{} timestamp", m.topic);
        }
        if let Some(tick) = m.value.get("tick") {
            assert_eq!(tick.as_u64().unwrap() * dt_ns, m.log_time, "{}", m.topic);
            let t_s = m.value["t_s"].as_f64().unwrap();
            assert_abs_diff_eq!(t_s, m.log_time as f64 * 1e-9, epsilon = 1e-12);
        }
    }
}

#[test]
fn same_input_gives_byte_identical_files() {
    let s = setup(2, RATE_HZ);
    let a = record(&s, 60, &RecorderOptions::default());
    let b = record(&s, 60, &RecorderOptions::default());
    assert!(a.len() > 1000);
    assert!(a == b, "two recordings of the same input differ");
    // and a different input does differ
    let c = record(&s, 61, &RecorderOptions::default());
    assert!(a != c);
}

#[test]
fn chunks_span_at_most_the_chunk_period_of_sim_time() {
    let s = setup(2, RATE_HZ);
    for period_s in [1.0, 0.25] {
        let opts = RecorderOptions {
            chunk_period_s: period_s,
            ..RecorderOptions::default()
        };
        let bytes = record(&s, 125, &opts);
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let chunks = &summary.chunk_indexes;
        // a chunk holds the ticks of one period: ceil(period / dt) of them
        let expected_min = 125 / (period_s * RATE_HZ).ceil() as usize;
        assert!(
            chunks.len() >= expected_min,
            "{} chunks for {period_s} s period",
            chunks.len()
        );
        let period_ns = (period_s * 1e9) as u64;
        for c in chunks {
            assert!(
                c.message_end_time - c.message_start_time < period_ns,
                "chunk spans {} ns > {period_ns}",
                c.message_end_time - c.message_start_time
            );
            assert_eq!(c.compression, "zstd");
        }
    }
}

/// Check `value` against `schema` structurally: every declared property present (recursively),
/// primitive types right (numbers may be null: non-finite values).
pub(crate) fn check_structure(schema: &Value, value: &Value, path: &str) {
    if let Some(props) = schema.get("properties").and_then(Value::as_object) {
        let obj = value
            .as_object()
            .unwrap_or_else(|| panic!("{path}: expected an object, got {value}"));
        for (k, sub) in props {
            let v = obj
                .get(k)
                .unwrap_or_else(|| panic!("{path}: property `{k}` missing"));
            check_structure(sub, v, &format!("{path}.{k}"));
        }
        for k in obj.keys() {
            assert!(
                props.contains_key(k),
                "{path}: `{k}` is not declared in the schema"
            );
        }
        return;
    }
    if schema.get("oneOf").is_some() {
        let consts: Vec<&Value> = schema["oneOf"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| &c["const"])
            .collect();
        assert!(
            consts.contains(&value),
            "{path}: {value} not one of {consts:?}"
        );
        return;
    }
    match schema.get("type").and_then(Value::as_str) {
        Some("array") => {
            let items = value
                .as_array()
                .unwrap_or_else(|| panic!("{path}: expected an array"));
            for (i, it) in items.iter().enumerate() {
                check_structure(&schema["items"], it, &format!("{path}[{i}]"));
            }
        }
        Some("number") => assert!(value.is_number() || value.is_null(), "{path}: {value}"),
        Some("integer") => assert!(value.is_i64() || value.is_u64(), "{path}: {value}"),
        Some("boolean") => assert!(value.is_boolean(), "{path}: {value}"),
        Some("string") => assert!(value.is_string(), "{path}: {value}"),
        other => panic!("{path}: schema type {other:?} not handled"),
    }
}

#[test]
fn json_payloads_have_every_property_of_their_schema() {
    let s = setup(2, RATE_HZ);
    // a run with events so that /<arm>/events and /log have messages
    let mut m = common::motion(&s, 4.0);
    let mut c = common::cycles(&s);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    for k in 0..50 {
        let tick = Tick::new(k, 0.08);
        m.fill(&tick, &mut c);
        if (10..15).contains(&k) {
            c[1].plant_flags[3] = JointFlags::AT_HIGH_STOP;
            c[1].joint_command.diagnostics.reasons = Reasons::AT_STOP | Reasons::RATE_LIMITED;
        } else {
            c[1].plant_flags[3] = JointFlags::default();
            c[1].joint_command.diagnostics.reasons = Reasons::NONE;
        }
        rec.record(&tick, &c).unwrap();
    }
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let schemas = read_schemas(&bytes).unwrap();
    let mut seen = BTreeMap::new();
    for msg in read_messages(&bytes).unwrap() {
        let (name, schema) = &schemas[&msg.topic];
        assert_eq!(&msg.schema, name);
        assert_eq!(schema["type"], "object");
        assert!(schema["properties"].is_object());
        check_structure(schema, &msg.value, &msg.topic);
        *seen.entry(msg.topic.clone()).or_insert(0) += 1;
    }
    for topic in [
        "/right/events",
        "/log",
        "/scene",
        "/tf",
        "/coordination/error",
    ] {
        assert!(seen.get(topic).copied().unwrap_or(0) > 0, "{topic} checked");
    }
}

fn iso(t: &Value) -> Isometry3<f64> {
    let tr = &t["translation"];
    let r = &t["rotation"];
    Isometry3::from_parts(
        Translation3::new(
            tr["x"].as_f64().unwrap(),
            tr["y"].as_f64().unwrap(),
            tr["z"].as_f64().unwrap(),
        ),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r["w"].as_f64().unwrap(),
            r["x"].as_f64().unwrap(),
            r["y"].as_f64().unwrap(),
            r["z"].as_f64().unwrap(),
        )),
    )
}

fn v3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    )
}

fn q_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn tf_chain_composes_to_the_recorded_por_pose_and_to_forward_kinematics() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 30, &RecorderOptions::default());
    let tf = topic_messages(&bytes, "/tf").unwrap();
    for arm in &s.arms {
        let por = topic_messages(&bytes, &format!("/{}/por", arm.id)).unwrap();
        let js = topic_messages(&bytes, &format!("/{}/joint_state", arm.id)).unwrap();
        for k in 0..30 {
            let transforms = tf[k].value["transforms"].as_array().unwrap();
            // walk the chain world -> base -> link1 .. link7 -> por
            let mut frames = vec![format!("{}/base", arm.id)];
            frames.extend((1..=7).map(|i| format!("{}/link{i}", arm.id)));
            frames.push(format!("{}/por", arm.id));
            let mut parent = "world".to_string();
            let mut world_from = Isometry3::identity();
            for f in &frames {
                let t = transforms
                    .iter()
                    .find(|t| t["child_frame_id"] == f.as_str())
                    .unwrap_or_else(|| panic!("frame {f} missing at tick {k}"));
                assert_eq!(t["parent_frame_id"], parent.as_str());
                world_from *= iso(t);
                parent = f.clone();
            }
            let p = v3(&por[k].value["position"]);
            assert_abs_diff_eq!(world_from.translation.vector, p, epsilon = 1e-9);
            let fk = arm.world_from_base
                * forward_kinematics(&arm.model, &q_of(&js[k].value["position"])).unwrap();
            assert_abs_diff_eq!(fk.translation.vector, p, epsilon = 1e-9);
            let o = &por[k].value["orientation"];
            let q = UnitQuaternion::from_quaternion(Quaternion::new(
                o["w"].as_f64().unwrap(),
                o["x"].as_f64().unwrap(),
                o["y"].as_f64().unwrap(),
                o["z"].as_f64().unwrap(),
            ));
            assert!(q.angle_to(&fk.rotation) < 1e-9);
            assert!(world_from.rotation.angle_to(&fk.rotation) < 1e-9);
            // the goal frame hangs off the base
            let g = transforms
                .iter()
                .find(|t| t["child_frame_id"] == format!("{}/goal", arm.id).as_str())
                .unwrap();
            assert_eq!(g["parent_frame_id"], format!("{}/base", arm.id).as_str());
        }
    }
}

/// The pose the recorder exposes for a run summary is the forward kinematics of the cycle's
/// actual angles (the same bits), in `world` and in `base`; none before the first cycle, for a
/// cycle with non-finite actual angles, or for an arm that does not exist.
#[test]
fn recorder_exposes_the_actual_por_pose_of_the_last_cycle() {
    let s = setup(2, RATE_HZ);
    let mut m = common::motion(&s, 2.0);
    let mut c = common::cycles(&s);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    assert_eq!(rec.world_from_por(0), None);
    assert_eq!(rec.base_from_por(1), None);
    for k in 0..20u64 {
        let tick = Tick::new(k, 1.0 / RATE_HZ);
        m.fill(&tick, &mut c);
        if k == 7 {
            c[1].actual.q[3] = f64::NAN;
        }
        if k == 9 {
            // finite angles with a non-finite rate: the pose is known, the cycle is not valid
            c[0].actual.qd[2] = f64::INFINITY;
        }
        rec.record(&tick, &c).unwrap();
        for (a, arm) in s.arms.iter().enumerate() {
            let q = c[a].actual.q.as_slice();
            if q.iter().all(|v| v.is_finite()) {
                let base_from_por = forward_kinematics(&arm.model, q).unwrap();
                assert_eq!(
                    rec.base_from_por(a),
                    Some(base_from_por),
                    "arm {a} tick {k}"
                );
                assert_eq!(
                    rec.world_from_por(a),
                    Some(arm.world_from_base * base_from_por),
                    "arm {a} tick {k}"
                );
            } else {
                assert_eq!(rec.world_from_por(a), None, "arm {a} tick {k}");
                assert_eq!(rec.base_from_por(a), None, "arm {a} tick {k}");
            }
        }
        assert_eq!(rec.world_from_por(2), None);
    }
    // a rejected cycle changes nothing
    let before = rec.world_from_por(0);
    assert!(rec.record(&Tick::new(3, 1.0 / RATE_HZ), &c).is_err());
    assert_eq!(rec.world_from_por(0), before);
}

#[test]
fn actual_por_velocity_is_the_time_derivative_of_the_pose() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 20, &RecorderOptions::default());
    let h = 1e-6;
    for arm in &s.arms {
        let por = topic_messages(&bytes, &format!("/{}/por", arm.id)).unwrap();
        let js = topic_messages(&bytes, &format!("/{}/joint_state", arm.id)).unwrap();
        for k in [0usize, 7, 19] {
            let q = q_of(&js[k].value["position"]);
            let qd = q_of(&js[k].value["velocity"]);
            let step = |sign: f64| -> Vec<f64> {
                q.iter().zip(&qd).map(|(a, b)| a + sign * h * b).collect()
            };
            let plus = arm.world_from_base * forward_kinematics(&arm.model, &step(1.0)).unwrap();
            let minus = arm.world_from_base * forward_kinematics(&arm.model, &step(-1.0)).unwrap();
            let v_fd = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
            let w_fd = rst_kinematics::rotation_vector(&(plus.rotation * minus.rotation.inverse()))
                / (2.0 * h);
            let v = v3(&por[k].value["velocity"]);
            let w = v3(&por[k].value["angular_velocity"]);
            assert_abs_diff_eq!(v, v_fd, epsilon = 1e-6);
            assert_abs_diff_eq!(w, w_fd, epsilon = 1e-6);
            assert!(v.norm() > 1e-3, "the motion moves the POR");
            assert_abs_diff_eq!(
                por[k].value["speed_m_s"].as_f64().unwrap(),
                v.norm(),
                epsilon = 1e-12
            );
            // the sine motion commands exactly J qd (in base), so commanded = actual in world
            let cv = v3(&por[k].value["commanded_velocity"]);
            assert_abs_diff_eq!(cv, v, epsilon = 1e-9);
        }
    }
}

/// Two arms with the same model and the same joint angles, bases apart by `world_from_base`.
fn coordination_run(second_base: Isometry3<f64>) -> Vec<Value> {
    let model = rst_testkit::k1607();
    let arms = vec![
        PlacedArm {
            id: "a".into(),
            model: model.clone(),
            world_from_base: Isometry3::identity(),
        },
        PlacedArm {
            id: "b".into(),
            model: model.clone(),
            world_from_base: second_base,
        },
    ];
    let s = RecorderSetup::new("coord", 10.0, arms);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let mut c = ArmCycle::zeros(7);
    for k in 0..5u64 {
        for (j, q) in rst_testkit::k1607_center_q().iter().enumerate() {
            c.actual.q[j] = q + 0.05 * k as f64;
        }
        rec.record(&Tick::new(k, 0.1), &[c.clone(), c.clone()])
            .unwrap();
    }
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    topic_messages(&bytes, "/coordination/error")
        .unwrap()
        .into_iter()
        .map(|m| m.value)
        .collect()
}

#[test]
fn coordination_error_is_the_distance_and_angle_between_the_pors() {
    // translated base: constant offset, no rotation
    let msgs = coordination_run(Isometry3::translation(0.0, 0.3, 0.0));
    assert_eq!(msgs.len(), 5);
    for m in &msgs {
        assert_abs_diff_eq!(m["position_m"].as_f64().unwrap(), 0.3, epsilon = 1e-12);
        assert_abs_diff_eq!(m["attitude_rad"].as_f64().unwrap(), 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(m["position_rms_m"].as_f64().unwrap(), 0.3, epsilon = 1e-12);
        assert_abs_diff_eq!(
            m["position_drift_m"].as_f64().unwrap(),
            0.0,
            epsilon = 1e-12
        );
        assert_eq!(m["reference_arm"], "a");
        assert_eq!(m["pairs"][0]["arm"], "b");
        assert_abs_diff_eq!(
            v3(&m["pairs"][0]["delta"]),
            Vector3::new(0.0, 0.3, 0.0),
            epsilon = 1e-12
        );
    }
    // base rotated about x through the origin: angle 0.2 between the PORs, distance |R p - p|
    let angle = 0.2;
    let msgs = coordination_run(Isometry3::rotation(Vector3::new(angle, 0.0, 0.0)));
    let model = rst_testkit::k1607();
    for (k, m) in msgs.iter().enumerate() {
        assert_abs_diff_eq!(m["attitude_rad"].as_f64().unwrap(), angle, epsilon = 1e-9);
        let q: Vec<f64> = rst_testkit::k1607_center_q()
            .iter()
            .map(|q| q + 0.05 * k as f64)
            .collect();
        let p = forward_kinematics(&model, &q).unwrap().translation.vector;
        let expected = (UnitQuaternion::from_euler_angles(angle, 0.0, 0.0) * p - p).norm();
        assert_abs_diff_eq!(m["position_m"].as_f64().unwrap(), expected, epsilon = 1e-12);
        assert!(expected > 0.05);
        // the relative pose changes as the arms move: drift is 0 only at the first cycle
        if k == 0 {
            assert_abs_diff_eq!(
                m["position_drift_m"].as_f64().unwrap(),
                0.0,
                epsilon = 1e-12
            );
            assert_abs_diff_eq!(
                m["attitude_drift_rad"].as_f64().unwrap(),
                0.0,
                epsilon = 1e-12
            );
        }
    }
    // running RMS over the cycles of position_m
    let pos: Vec<f64> = msgs
        .iter()
        .map(|m| m["position_m"].as_f64().unwrap())
        .collect();
    let rms = (pos.iter().map(|p| p * p).sum::<f64>() / pos.len() as f64).sqrt();
    assert_abs_diff_eq!(
        msgs[4]["position_rms_m"].as_f64().unwrap(),
        rms,
        epsilon = 1e-12
    );
}

#[test]
fn events_report_stop_contacts_rate_limits_and_status_changes() {
    let s = setup(1, 10.0);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let mut c = ArmCycle::zeros(7);
    c.actual.q.copy_from_slice(&rst_testkit::k1607_center_q());
    for k in 0..10u64 {
        c.plant_flags
            .iter_mut()
            .for_each(|f| *f = JointFlags::default());
        c.joint_command.diagnostics.reasons = Reasons::NONE;
        c.command.status = if k < 6 {
            CommandStatus::Cruise
        } else {
            CommandStatus::Stalled
        };
        match k {
            3 => c.plant_flags[3] = JointFlags::HIT_STOP | JointFlags::AT_HIGH_STOP,
            4 => {
                c.plant_flags[3] = JointFlags::AT_HIGH_STOP;
                c.plant_flags[1] = JointFlags::RATE_LIMITED;
                c.joint_command.diagnostics.reasons = Reasons::RATE_LIMITED;
            }
            _ => {}
        }
        rec.record(&Tick::new(k, 0.1), std::slice::from_ref(&c))
            .unwrap();
    }
    let counts = rec.event_counts(0).unwrap().clone();
    assert_eq!(counts.hit_stop[3], 1);
    assert_eq!(counts.at_stop_cycles[3], 2);
    assert_eq!(counts.rate_limited_cycles[1], 1);
    assert_eq!(counts.resolver_altered_cycles, 1);
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let ev = topic_messages(&bytes, "/left/events").unwrap();
    let by_tick: BTreeMap<u64, Vec<(String, i64, String)>> = ev
        .iter()
        .map(|m| {
            (
                m.value["tick"].as_u64().unwrap(),
                m.value["events"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| {
                        (
                            e["kind"].as_str().unwrap().to_string(),
                            e["joint"].as_i64().unwrap(),
                            e["detail"].as_str().unwrap().to_string(),
                        )
                    })
                    .collect(),
            )
        })
        .collect();
    let e = |k: &str, j: i64, d: &str| (k.to_string(), j, d.to_string());
    assert_eq!(by_tick[&0], vec![e("status", -1, "cruise")]);
    assert_eq!(
        by_tick[&3],
        vec![e("hit_stop", 3, "high"), e("stop_begin", 3, "high")]
    );
    assert_eq!(
        by_tick[&4],
        vec![
            e("rate_limit_begin", 1, ""),
            e("reason_begin", -1, "rate_limited")
        ]
    );
    assert_eq!(
        by_tick[&5],
        vec![
            e("rate_limit_end", 1, ""),
            e("stop_end", 3, "high"),
            e("reason_end", -1, "rate_limited")
        ]
    );
    assert_eq!(by_tick[&6], vec![e("status", -1, "stalled")]);
    assert_eq!(by_tick.len(), 5, "no events on quiet cycles: {by_tick:?}");
    // the joint name is filled in and /log has one line per event
    let first_joint_event = &ev[1].value["events"][0];
    assert_eq!(first_joint_event["joint_name"], "j4_elbow_pitch");
    let log = topic_messages(&bytes, "/log").unwrap();
    assert_eq!(log.len(), 1 + 2 + 2 + 3 + 1);
    assert!(log[1].value["message"]
        .as_str()
        .unwrap()
        .contains("joint 4 (j4_elbow_pitch) hit its stop, high"));
    assert_eq!(log[1].value["level"], 3);
    assert_eq!(log[1].value["name"], "left");
}

#[test]
fn bad_cycles_are_rejected_without_touching_the_file() {
    let s = setup(2, RATE_HZ);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let good = vec![ArmCycle::zeros(7), ArmCycle::zeros(7)];
    let t = |k| Tick::new(k, 0.08);
    rec.record(&t(0), &good).unwrap();
    match rec.record(&t(1), &good[..1]) {
        Err(RecordError::ArmCount {
            expected: 2,
            got: 1,
        }) => {}
        other => panic!("{other:?}"),
    }
    let mut bad = good.clone();
    bad[1].joint_command.qd = rst_core::JointVec::zeros(6);
    let err = rec.record(&t(1), &bad).unwrap_err();
    assert!(
        matches!(&err, RecordError::DofMismatch { arm, field: "joint_command.qd", expected: 7, got: 6 } if arm == "right"),
        "{err:?}"
    );
    assert!(err.to_string().contains("arm `right`"), "{err}");
    match rec.record(&t(0), &good) {
        Err(RecordError::TickOrder {
            previous: 0,
            got: 0,
        }) => {}
        other => panic!("{other:?}"),
    }
    match rec.record(&Tick::new(1, 0.001), &good) {
        Err(RecordError::TickPeriod { tick: 1, .. }) => {}
        other => panic!("{other:?}"),
    }
    rec.record(&t(1), &good).unwrap();
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let counts = topic_counts(&bytes).unwrap();
    assert_eq!(counts["/left/por"], 2);
    assert_eq!(counts["/tf"], 2);
}

#[test]
fn invalid_setups_name_the_field() {
    let opts = RecorderOptions::default();
    type Mutation = Box<dyn Fn(&mut RecorderSetup)>;
    let cases: Vec<(Mutation, &str)> = vec![
        (Box::new(|s| s.rate_hz = 0.0), "rate_hz"),
        (Box::new(|s| s.rate_hz = f64::NAN), "rate_hz"),
        (Box::new(|s| s.arms[1].id = "left".into()), "arms[1].id"),
        (Box::new(|s| s.arms[0].id = "le ft".into()), "arms[0].id"),
        (
            Box::new(|s| s.arms[0].id = "coordination".into()),
            "arms[0].id",
        ),
        (Box::new(|s| s.arms.clear()), "arms"),
    ];
    for (mutate, field) in cases {
        let mut s = setup(2, RATE_HZ);
        mutate(&mut s);
        match McapRecorder::new(Cursor::new(Vec::new()), &s, &opts) {
            Err(RecordError::InvalidSetup { field: f, .. }) => assert_eq!(f, field),
            Err(other) => panic!("{field}: {other:?}"),
            Ok(_) => panic!("{field}: accepted"),
        }
    }
    let s = setup(1, RATE_HZ);
    let bad = RecorderOptions {
        chunk_period_s: 0.0,
        ..RecorderOptions::default()
    };
    assert!(matches!(
        McapRecorder::new(Cursor::new(Vec::new()), &s, &bad),
        Err(RecordError::InvalidSetup { field, .. }) if field == "options.chunk_period_s"
    ));
}

#[test]
fn non_finite_values_are_written_as_null_and_the_file_stays_valid() {
    let s = setup(2, RATE_HZ);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let mut c = vec![ArmCycle::zeros(7), ArmCycle::zeros(7)];
    c[0].joint_command.diagnostics.condition = f64::INFINITY;
    c[1].actual.q[2] = f64::NAN;
    rec.record(&Tick::new(0, 0.08), &c).unwrap();
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let res = topic_messages(&bytes, "/left/resolver").unwrap();
    assert!(res[0].value["condition"].is_null());
    let por = topic_messages(&bytes, "/right/por").unwrap();
    assert_eq!(por[0].value["valid"], false);
    assert!(por[0].value["position"]["x"].is_null());
    assert_eq!(
        topic_messages(&bytes, "/left/por").unwrap()[0].value["valid"],
        true
    );
    let js = topic_messages(&bytes, "/right/joint_state").unwrap();
    assert!(js[0].value["position"][2].is_null());
    // /tf keeps the valid arm's chain and the invalid arm's base only
    let tf = topic_messages(&bytes, "/tf").unwrap();
    let children: Vec<&str> = tf[0].value["transforms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert!(children.contains(&"left/link7"));
    assert!(children.contains(&"right/base"));
    assert!(!children.contains(&"right/link1"));
    let coord = topic_messages(&bytes, "/coordination/error").unwrap();
    assert!(coord[0].value["position_m"].is_null());
}

#[test]
fn metadata_holds_scenario_parameters_seed_and_the_run_summary() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 30, &RecorderOptions::default());
    let meta = read_metadata(&bytes).unwrap();
    assert_eq!(meta["rst.run"]["seed"], "7");
    assert_eq!(meta["rst.run"]["rate_hz"], "12.5");
    assert_eq!(meta["rst.run"]["dt_ns"], "80000000");
    assert_eq!(meta["rst.run"]["arms"], "left,right");
    assert_eq!(meta["rst.scenario"]["text"], s.scenario_text);
    assert_eq!(meta["rst.scenario"]["file"], "scenarios/test.ron");
    assert_eq!(meta["rst.parameters"]["text"], s.parameters_si);
    assert_eq!(meta["rst.arm.right"]["dof"], "7");
    assert_eq!(meta["rst.arm.right"]["model"], "rrc_k1607");
    assert!(meta["rst.arm.right"]["joint_names"].starts_with("j1_shoulder_roll,"));
    assert_eq!(meta["rst.summary"]["ticks"], "30");
    let summary = run_summary(&bytes).unwrap().unwrap();
    assert_eq!(summary["ticks"], 30);
    let att = read_attachments(&bytes).unwrap();
    assert_eq!(att.len(), 1);
    assert_eq!(att[0].0, "summary.json");
    let parsed: Value = serde_json::from_slice(&att[0].2).unwrap();
    assert_eq!(parsed, summary);
    // no wall clock: the header names only the profile and library; times are sim times
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Header(h) => Some(h),
            _ => None,
        })
        .unwrap();
    assert_eq!(header.profile, "rst");
    assert!(header.library.starts_with("rst-record "));
    let last_ns = 29 * 80_000_000;
    let attachment = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .find_map(|r| match r.unwrap() {
            mcap::records::Record::Attachment { header, .. } => Some(header),
            _ => None,
        })
        .unwrap();
    assert_eq!(attachment.create_time, last_ns);
    assert_eq!(attachment.log_time, last_ns);
}

#[test]
fn dropping_the_recorder_without_finish_leaves_a_valid_file_without_run_summary() {
    let s = setup(1, RATE_HZ);
    let out = rst_record::testing::SharedWriter::new();
    {
        let mut rec = McapRecorder::new(out.clone(), &s, &RecorderOptions::default()).unwrap();
        let c = vec![ArmCycle::zeros(7)];
        for k in 0..20 {
            rec.record(&Tick::new(k, 0.08), &c).unwrap();
        }
    }
    let bytes = out.contents();
    assert!(mcap::read::footer(&bytes).is_ok(), "closed with a footer");
    assert_eq!(topic_counts(&bytes).unwrap()["/left/joint_state"], 20);
    assert!(summary_counts(&bytes).unwrap().is_some());
    assert!(run_summary(&bytes).unwrap().is_none());
}

#[test]
fn custom_topics_are_written_on_the_same_clock() {
    let s = setup(1, RATE_HZ);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let schema = serde_json::json!({
        "type": "object",
        "properties": {"timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}, "step_us": {"type": "number"}}
    });
    let id = rec
        .add_topic("/exec/timing", "rst.Timing", &schema)
        .unwrap();
    assert!(matches!(
        rec.add_topic("/exec/timing", "rst.Timing", &schema),
        Err(RecordError::Topic { .. })
    ));
    assert!(matches!(
        rec.add_topic("/left/extra", "rst.Timing", &schema),
        Err(RecordError::Topic { .. })
    ));
    assert!(matches!(
        rec.add_topic("/exec/bare", "x", &serde_json::json!({"type": "object"})),
        Err(RecordError::Topic { .. })
    ));
    for k in 0..3 {
        rec.record(&Tick::new(k, 0.08), &[ArmCycle::zeros(7)])
            .unwrap();
        let ts = rec.sim_time(k);
        rec.write_json(id, k, &serde_json::json!({"timestamp": ts, "step_us": 1.5}))
            .unwrap();
    }
    let bytes = rec
        .finish(&serde_json::json!({}))
        .unwrap()
        .writer
        .into_inner();
    let msgs = topic_messages(&bytes, "/exec/timing").unwrap();
    assert_eq!(msgs.len(), 3);
    assert_eq!(msgs[2].log_time, 160_000_000);
    assert_eq!(msgs[2].value["timestamp"]["nsec"], 160_000_000);
}

#[test]
fn scene_draws_every_link_with_stable_frame_locked_entities() {
    let s = setup(2, RATE_HZ);
    let bytes = record(&s, 30, &RecorderOptions::default());
    let scenes = topic_messages(&bytes, "/scene").unwrap();
    assert_eq!(scenes.len() as u64, expected_scenes(30, RATE_HZ));
    let ids = |m: &Value| -> Vec<String> {
        m["entities"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e["id"].as_str().unwrap().to_string())
            .collect()
    };
    let first = ids(&scenes[0].value);
    for arm in ["left", "right"] {
        for frame in ["base", "link1", "link4", "link7", "por", "goal"] {
            let id = format!("{arm}/{frame}");
            assert!(first.contains(&id), "{id} drawn");
        }
    }
    for sc in &scenes {
        assert_eq!(ids(&sc.value), first, "stable ids");
        for e in sc.value["entities"].as_array().unwrap() {
            assert_eq!(e["frame_locked"], true);
            assert_eq!(e["frame_id"], e["id"]);
        }
    }
    // link 3 carries a joint housing and the segment to joint 4's origin (a = -0.10795 m)
    let link3 = scenes[0].value["entities"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["id"] == "left/link3")
        .unwrap();
    let cyl = link3["cylinders"].as_array().unwrap();
    assert_eq!(cyl.len(), 2);
    assert_abs_diff_eq!(
        cyl[1]["size"]["z"].as_f64().unwrap(),
        0.10795,
        epsilon = 1e-9
    );
}

#[test]
fn create_names_the_path_when_the_file_cannot_be_made() {
    let s = setup(1, RATE_HZ);
    let path = std::path::Path::new("/nonexistent-dir-rst-record/run.mcap");
    match McapRecorder::create(path, &s, &RecorderOptions::default()) {
        Err(e @ RecordError::Io { .. }) => {
            assert!(
                e.to_string()
                    .contains("/nonexistent-dir-rst-record/run.mcap"),
                "{e}"
            )
        }
        Err(other) => panic!("{other:?}"),
        Ok(_) => panic!("created"),
    }
}

#[test]
fn create_writes_a_complete_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let s = setup(2, RATE_HZ);
    let mut rec = McapRecorder::create(&path, &s, &RecorderOptions::default()).unwrap();
    let mut m = common::motion(&s, 2.0);
    let mut c = common::cycles(&s);
    for k in 0..25 {
        let tick = Tick::new(k, 0.08);
        m.fill(&tick, &mut c);
        rec.record(&tick, &c).unwrap();
    }
    let done = rec.finish(&serde_json::json!({"ok": true})).unwrap();
    assert_eq!(done.report.ticks, 25);
    assert_eq!(done.report.per_topic["/right/resolver"], 25);
    assert_eq!(done.report.end_ns, 24 * 80_000_000);
    drop(done);
    let bytes = rst_record::read::read_file(&path).unwrap();
    assert_eq!(topic_counts(&bytes).unwrap()["/tf"], 25);
}

#[test]
fn a_panic_in_the_recording_thread_still_closes_the_file() {
    // The recorder is dropped while the thread unwinds: the drop writes the summary section.
    let s = setup(2, RATE_HZ);
    let out = rst_record::testing::SharedWriter::new();
    let handle = {
        let out = out.clone();
        std::thread::spawn(move || {
            let mut rec = McapRecorder::new(out, &s, &RecorderOptions::default()).unwrap();
            let c = vec![ArmCycle::zeros(7), ArmCycle::zeros(7)];
            for k in 0..10 {
                rec.record(&Tick::new(k, 0.08), &c).unwrap();
            }
            panic!("a module panicked mid-run");
        })
    };
    assert!(handle.join().is_err());
    let bytes = out.contents();
    assert!(mcap::read::footer(&bytes).is_ok());
    assert_eq!(summary_counts(&bytes).unwrap().unwrap()["/right/por"], 10);
    assert_eq!(topic_counts(&bytes).unwrap()["/tf"], 10);
}

#[test]
fn the_caller_can_finish_after_a_panic_elsewhere() {
    // A panic caught by the caller (a stage failing) leaves the recorder usable.
    let s = setup(1, RATE_HZ);
    let mut rec =
        McapRecorder::new(Cursor::new(Vec::new()), &s, &RecorderOptions::default()).unwrap();
    let c = vec![ArmCycle::zeros(7)];
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        for k in 0..5 {
            rec.record(&Tick::new(k, 0.08), &c).unwrap();
        }
        panic!("resolver panicked at tick 5");
    }));
    assert!(caught.is_err());
    let done = rec
        .finish(&serde_json::json!({"failure": "resolver panicked at tick 5"}))
        .unwrap();
    let bytes = done.writer.into_inner();
    assert_eq!(topic_counts(&bytes).unwrap()["/left/joint_state"], 5);
    assert_eq!(
        run_summary(&bytes).unwrap().unwrap()["failure"],
        "resolver panicked at tick 5"
    );
}
