//! `rst-sim inspect --twist --resolver` against the library (issue 3, acceptance 6), and URDF
//! input and export through the CLI (issue 8).
#![allow(clippy::unwrap_used)]

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_rst-sim");

fn root() -> std::path::PathBuf {
    rst_testkit::workspace_root()
}

const Q_DEG: [f64; 7] = [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0];
const TWIST: [f64; 6] = [0.01, 0.04, -0.045, 1.5, -2.0, 0.5];

fn inspect_json(model: &str, resolver: &str) -> serde_json::Value {
    let q = Q_DEG.map(|v| v.to_string()).join(",");
    let t = TWIST.map(|v| v.to_string()).join(",");
    let out = Command::new(BIN)
        .current_dir(root())
        .args([
            "inspect",
            model,
            "--q-deg",
            &q,
            "--twist",
            &t,
            "--resolver",
            resolver,
            "--json",
        ])
        .output()
        .expect("rst-sim runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// The library's rates for the same model, pose, twist and resolver.
fn library_rates(resolver: &str) -> Vec<f64> {
    let model = rst_testkit::k1607();
    let config = rst_scenario::ResolverConfig::from_ron(resolver).unwrap();
    let mut r = config.build(&model).unwrap();
    let q: Vec<f64> = Q_DEG.iter().map(|d| d.to_radians()).collect();
    let twist = rst_core::Twist::new(
        TWIST[0],
        TWIST[1],
        TWIST[2],
        TWIST[3].to_radians(),
        TWIST[4].to_radians(),
        TWIST[5].to_radians(),
    );
    let cmd = rst_core::TaskCommand {
        twist_por_in_base: twist,
        status: rst_core::CommandStatus::Streaming,
        ..rst_core::TaskCommand::default()
    };
    let state = rst_core::JointState::at_rest(rst_core::JointVec::from_vec(q));
    let mut out = rst_core::JointCommand::zeros(7);
    let tick = rst_core::Tick::new(0, 0.08);
    r.start(&tick).unwrap();
    let kinematics = rst_testkit::pose_jacobian(&model, &state.q);
    let input = rst_core::ResolverInput {
        command: &cmd,
        sensed: &state,
        kinematics: &kinematics,
    };
    r.step(&tick, &input, &mut out).unwrap();
    out.qd.iter().copied().collect()
}

#[test]
fn json_rates_equal_the_library_bit_for_bit_for_every_formulation() {
    for resolver in [
        "Whitney()",
        "Whitney(weights: Constant([1,1,1,1,1,100,1]))",
        "Whitney(weights: Dynamic())",
        "Dls()",
        "Nullspace()",
        "GradientProjection()",
        "GradientProjection(criteria: [(criterion: Stops, weight: 1.0), (criterion: Manipulability, weight: 2.0)])",
        "TaskPriority()",
        "TaskPriority(tasks: [Orientation, Position, Centers], gain_per_s: 1.0)",
        "MinTravel()",
    ] {
        let json = inspect_json("scenarios/arms/rrc_k1607.ron", resolver);
        let res = &json["resolution"];
        let printed: Vec<f64> = res["qd_rad_s"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let lib = library_rates(resolver);
        assert_eq!(printed.len(), 7);
        for (a, b) in printed.iter().zip(&lib) {
            // JSON carries the shortest representation that reads back to the same f64
            assert_eq!(a.to_bits(), b.to_bits(), "{resolver}: {a} vs {b}");
        }
        assert!(res["residual"].as_f64().unwrap().is_finite());
        assert_eq!(res["weights"].as_array().unwrap().len(), 7);
    }
}

#[test]
fn text_rates_equal_the_library_to_the_last_printed_digit() {
    let q = Q_DEG.map(|v| v.to_string()).join(",");
    let t = TWIST.map(|v| v.to_string()).join(",");
    let out = Command::new(BIN)
        .current_dir(root())
        .args([
            "inspect",
            "scenarios/arms/rrc_k1607.ron",
            "--q-deg",
            &q,
            "--twist",
            &t,
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("qd [deg/s]"))
        .expect("a qd [deg/s] line");
    let printed: Vec<&str> = line.split_whitespace().skip(2).collect();
    let lib = library_rates("Whitney()");
    let expected: Vec<String> = lib
        .iter()
        .map(|v| rst_sim::inspect::num(v.to_degrees()))
        .collect();
    assert_eq!(printed, expected);
}

#[test]
fn a_bad_resolver_or_twist_is_a_usage_error() {
    let q = Q_DEG.map(|v| v.to_string()).join(",");
    let out = Command::new(BIN)
        .current_dir(root())
        .args([
            "inspect",
            "scenarios/arms/rrc_k1607.ron",
            "--q-deg",
            &q,
            "--twist",
            "0,0,0,0,0,0",
            "--resolver",
            "Whitny()",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("Whitny") && err.contains("Whitney"), "{err}");
    let out = Command::new(BIN)
        .current_dir(root())
        .args([
            "inspect",
            "scenarios/arms/rrc_k1607.ron",
            "--q-deg",
            &q,
            "--twist",
            "0,0,0",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("6 numbers"));
}

#[test]
fn exported_urdf_inspects_like_the_ron_model() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = dir.path().join("k1607.urdf");
    let out = Command::new(BIN)
        .current_dir(root())
        .args(["export-urdf", "scenarios/arms/rrc_k1607.ron", "-o"])
        .arg(&urdf)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(BIN)
        .args(["validate"])
        .arg(&urdf)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let from_urdf = inspect_json(urdf.to_str().unwrap(), "Whitney()");
    let from_ron = inspect_json("scenarios/arms/rrc_k1607.ron", "Whitney()");
    for key in ["jacobian", "singular_values"] {
        let a: Vec<f64> = flatten(&from_urdf[key]);
        let b: Vec<f64> = flatten(&from_ron[key]);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-12, "{key}: {x} vs {y}");
        }
    }
    let pa = flatten(&from_urdf["por"]["position_m"]);
    let pb = flatten(&from_ron["por"]["position_m"]);
    for (x, y) in pa.iter().zip(&pb) {
        assert!((x - y).abs() <= 1e-12);
    }
}

fn flatten(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(flatten).collect(),
        serde_json::Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => vec![],
    }
}
