//! Regressions of issue 19, hostile and extreme input: each case found by probing `rst-sim` as
//! a hostile or careless user would, kept as a test named after what it checks. Every scenario
//! here is written to a temporary folder and names the bundled K-1607 model by its absolute
//! path.

#![allow(clippy::unwrap_used)]

use crate::run_support::*;
use std::path::Path;

/// A one-arm K-1607 scenario: a 0.14 m goal-oriented move at 12.5 Hz, Whitney's law, the
/// simulated arm. Tests edit it with [`edit`].
fn base_scenario() -> String {
    let model = rst_testkit::workspace_root().join("scenarios/arms/rrc_k1607.ron");
    format!(
        r#"(
    name: "hostile",
    rate_hz: 12.5,
    duration_s: 20.0,
    arms: [(
        id: "arm1",
        model: "{}",
        q0_deg: [78.0, 63.0, 59.0, -117.0, 99.0, -64.0, 123.0],
        command: GoalOriented(
            goal: (xyz_m: (0.0, 0.10, -0.10), frame: World, relative: true),
            v_lim_m_s: 0.04, accel_m_s2: 0.02,
        ),
        resolver: Whitney(weights: Unity),
        plant: Simulated(),
    )],
)
"#,
        model.display()
    )
}

/// `rst-sim validate FILE`: the exit code and stderr.
fn validate(file: &Path) -> Output {
    rst_sim(&["validate", arg(file)])
}

/// Validation refuses `file` with a message holding every one of `parts`, and so does a run,
/// before it records anything.
fn refused_by_validate_and_run(dir: &Path, file: &Path, parts: &[&str]) {
    let v = validate(file);
    assert_eq!(v.code, Some(1), "{}: validate accepted it", file.display());
    for part in parts {
        assert!(v.stderr.contains(part), "`{part}` not in `{}`", v.stderr);
    }
    // short numbers: never a 309-digit 1e308
    assert!(!v.stderr.contains("0000000000"), "{}", v.stderr);
    let out = dir.join("out.mcap");
    let run = rst_sim(&[arg(file), "-o", arg(&out), "--quiet"]);
    assert_ne!(run.code, Some(0), "the run accepted {}", file.display());
    let first = v.stderr.lines().next().unwrap();
    assert!(
        run.stderr.contains(first),
        "the run's message differs from validate's:\n{}\n{first}",
        run.stderr
    );
    assert!(!out.exists() && !rst_sim::run::partial_path(&out).exists());
}

#[test]
fn validate_refuses_what_the_run_would_refuse() {
    let dir = tempdir();
    let base = base_scenario();
    // (name, edits, parts of the message)
    type Case<'a> = (&'a str, &'a [(&'a str, &'a str)], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            "rate_1e308",
            &[("rate_hz: 12.5", "rate_hz: 1e308")],
            &["field `rate_hz`", "got 1e308", ":3:5:"],
        ),
        (
            "rate_1e9",
            &[("rate_hz: 12.5", "rate_hz: 1e9")],
            &["field `rate_hz`", "got 1000000000"],
        ),
        (
            "duration_1e308",
            &[("duration_s: 20.0", "duration_s: 1e308")],
            &["field `duration_s`", "1e308 s at 12.5 Hz"],
        ),
        (
            "too_many_cycles",
            &[
                ("rate_hz: 12.5", "rate_hz: 100000.0"),
                ("duration_s: 20.0", "duration_s: 400.0"),
            ],
            &[
                "field `duration_s`",
                "40000000 cycles, more than `max_cycles` (10000000)",
            ],
        ),
        (
            "por_offset_1e308",
            &[(
                "        q0_deg",
                "        por_offset_m: (0.0, 1e308, 0.0),\n        q0_deg",
            )],
            &["field `arms[0].por_offset_m[1]`", "within +-1000 m, got 1e308"],
        ),
        (
            "goal_1e308",
            &[("xyz_m: (0.0, 0.10, -0.10)", "xyz_m: (0.0, 1e308, -0.10)")],
            &["arms[0].command.goal.xyz_m[1]", "got 1e308"],
        ),
        (
            "noise_1e308",
            &[("plant: Simulated()", "plant: Simulated(noise_deg: 1e308)")],
            &["field `arms[0].plant.noise_deg`", "got 1e308"],
        ),
        (
            "base_1e308",
            &[(
                "        q0_deg",
                "        world_from_base: (xyz_m: (1e308, 0.0, 0.0), rpy_deg: (0.0, 0.0, 0.0)),\n        q0_deg",
            )],
            &["field `arms[0].world_from_base.xyz_m[0]`", "got 1e308"],
        ),
    ];
    for (name, edits, parts) in cases {
        let file = write(dir.path(), &format!("{name}.ron"), &edit(&base, edits));
        refused_by_validate_and_run(dir.path(), &file, parts);
    }
    // a model with a 1e308 link length
    let model_text =
        std::fs::read_to_string(rst_testkit::workspace_root().join("scenarios/arms/rrc_k1607.ron"))
            .unwrap();
    assert!(model_text.contains("a_m: 0.0,"));
    let huge = model_text.replacen("a_m: 0.0,", "a_m: 1e308,", 1);
    let model = write(dir.path(), "huge_model.ron", &huge);
    let v = validate(&model);
    assert_eq!(v.code, Some(1), "{}", v.stderr);
    assert!(
        v.stderr
            .contains("a_m`: must be a finite number within +-1000 m, got 1e308"),
        "{}",
        v.stderr
    );
    let scenario = edit(
        &base,
        &[(
            rst_testkit::workspace_root()
                .join("scenarios/arms/rrc_k1607.ron")
                .to_str()
                .unwrap(),
            model.to_str().unwrap(),
        )],
    );
    let file = write(dir.path(), "huge_model_scenario.ron", &scenario);
    refused_by_validate_and_run(dir.path(), &file, &["huge_model.ron", "got 1e308"]);
}

#[test]
fn max_cycles_raises_the_cycle_limit() {
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[
            ("rate_hz: 12.5", "rate_hz: 100000.0"),
            ("duration_s: 20.0", "duration_s: 400.0"),
            ("    arms: [", "    max_cycles: 50000000,\n    arms: ["),
        ],
    );
    let file = write(dir.path(), "long.ron", &text);
    let v = validate(&file);
    assert_eq!(v.code, Some(0), "{}", v.stderr);
    // and `--duration` on the command line is held to the same limit
    let run = rst_sim(&[arg(&file), "--duration", "1e6", "--no-record", "--quiet"]);
    assert_eq!(run.code, Some(2), "{}", run.stderr);
    assert!(
        run.stderr.contains("more than `max_cycles` (50000000)"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_huge_motor_lag_does_not_move_the_arm() {
    // 1e20 ms: 1 - exp(-h/tau) rounds to 0, and the arm once followed its command with no lag
    // at all and arrived; the limit of a huge lag is an arm that does not move: it stalls
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[(
            "plant: Simulated()",
            "plant: Simulated(time_constant_ms: 1e20)",
        )],
    );
    let file = write(dir.path(), "lag.ron", &text);
    let scenario = rst_scenario::Scenario::load(&file).unwrap();
    let options = rst_sim::run::RunOptions {
        output: rst_sim::run::Output::None,
        ..Default::default()
    };
    let result = rst_sim::run::run(scenario, &options).unwrap();
    let arm = &result.summary.arms[0];
    assert_eq!(arm.status, "stalled");
    for (i, t) in arm.joint_travel_rad.iter().enumerate() {
        assert!(*t < 1e-9, "joint {} travelled {t} rad", i + 1);
    }
}

#[test]
fn a_jog_beyond_the_speed_range_is_refused_by_validate() {
    // a jog at 1e308 m/s once commanded zero rates and ended normally
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[
            (
                "command: GoalOriented(\n            goal: (xyz_m: (0.0, 0.10, -0.10), frame: World, relative: true),\n            v_lim_m_s: 0.04, accel_m_s2: 0.02,\n        ),",
                "command: Jog(v_m_s: (1e308, 0.0, 0.0), omega_deg_s: (0.0, 0.0, 0.0), duration_s: 1.0),",
            ),
        ],
    );
    let file = write(dir.path(), "jog.ron", &text);
    refused_by_validate_and_run(
        dir.path(),
        &file,
        &[
            "field `arms[0].command.v_m_s[0]`",
            "within +-1000 m/s, got 1e308",
        ],
    );
}

#[test]
fn a_run_that_fails_at_start_leaves_the_existing_output_byte_identical() {
    let dir = tempdir();
    let out = dir.path().join("out.mcap");
    let previous = b"an earlier recording".to_vec();
    std::fs::write(&out, &previous).unwrap();
    // refused when loaded, refused by an option, refused by the cycle limit after an option
    let bad = write(
        dir.path(),
        "bad.ron",
        &edit(&base_scenario(), &[("rate_hz: 12.5", "rate_hz: 1e308")]),
    );
    let good = write(dir.path(), "good.ron", &base_scenario());
    for args in [
        vec![arg(&bad), "-o", arg(&out)],
        vec![arg(&good), "-o", arg(&out), "--duration", "-1"],
        vec![arg(&good), "-o", arg(&out), "--duration", "1e308"],
    ] {
        let run = rst_sim(&args);
        assert_ne!(run.code, Some(0), "{args:?}");
        assert_eq!(std::fs::read(&out).unwrap(), previous, "{args:?}");
        assert!(!rst_sim::run::partial_path(&out).exists(), "{args:?}");
    }
    // a run that ends replaces it, and leaves no partial file
    let run = rst_sim(&[arg(&good), "-o", arg(&out), "--quiet"]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert!(mcap::Summary::read(&std::fs::read(&out).unwrap())
        .unwrap()
        .is_some());
    assert!(!rst_sim::run::partial_path(&out).exists());
}

#[test]
fn validate_refuses_a_100000_deep_nesting_at_once() {
    let dir = tempdir();
    let file = write(dir.path(), "deep.ron", &"(".repeat(100_000));
    let v = validate(&file);
    assert_eq!(v.code, Some(1), "{}", v.stderr);
    assert!(
        v.stderr
            .contains("deep.ron:1:65: brackets nest deeper than 64 levels"),
        "{}",
        v.stderr
    );
    let run = rst_sim(&[arg(&file), "--no-record"]);
    assert_eq!(run.code, Some(1), "{}", run.stderr);
    assert!(run.stderr.contains("64 levels"), "{}", run.stderr);
}

#[test]
fn validate_stops_at_the_size_limit() {
    let dir = tempdir();
    // a sparse 100 MB file, /dev/zero, and a small limit set by the environment
    let big = dir.path().join("big.ron");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(100_000_000)
        .unwrap();
    for file in [big.as_path(), Path::new("/dev/zero")] {
        if !file.exists() {
            continue;
        }
        let v = validate(file);
        assert_eq!(v.code, Some(1), "{}", v.stderr);
        assert!(
            v.stderr
                .contains("larger than 16777216 bytes, the limit for a text file rst reads"),
            "{}",
            v.stderr
        );
        assert!(v.stderr.contains("RST_MAX_FILE_BYTES"), "{}", v.stderr);
    }
    let v = command(&["validate", "scenarios/dual_arm.ron"])
        .env("RST_MAX_FILE_BYTES", "100")
        .output()
        .unwrap();
    assert_eq!(v.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&v.stderr).contains("larger than 100 bytes"));
    let v = command(&["validate", "scenarios/dual_arm.ron"])
        .env("RST_MAX_FILE_BYTES", "100000000")
        .output()
        .unwrap();
    assert_eq!(v.status.code(), Some(0));
}

#[test]
fn a_resolver_error_names_its_field_as_written_with_its_position() {
    // once `s.ron:?: field `arms[0].resolver.stop_tolerance_deg``: a field the file does not have
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[(
            "Whitney(weights: Unity)",
            "Whitney(weights: Unity, stop_tolerance_rad: -1.0)",
        )],
    );
    let (line, col) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("stop_tolerance_rad").map(|c| (i + 1, c + 1)))
        .unwrap();
    let file = write(dir.path(), "tol.ron", &text);
    let v = validate(&file);
    assert_eq!(v.code, Some(1));
    let expected = format!("tol.ron:{line}:{col}: field `arms[0].resolver.stop_tolerance_rad`");
    assert!(
        v.stderr.contains(&expected),
        "{expected} not in {}",
        v.stderr
    );
    assert!(!v.stderr.contains(":?:"), "{}", v.stderr);
}

#[test]
fn a_degree_fields_bad_value_is_shown_in_degrees() {
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[("plant: Simulated()", "plant: Simulated(noise_deg: -2.0)")],
    );
    let file = write(dir.path(), "noise.ron", &text);
    let v = validate(&file);
    assert_eq!(v.code, Some(1));
    assert!(
        v.stderr
            .contains("field `arms[0].plant.noise_deg`: must be finite and >= 0, got -2"),
        "{}",
        v.stderr
    );
}

#[test]
fn a_start_past_a_stop_is_refused_by_validate_as_by_the_plant() {
    // joint 2 of the K-1607 stops at 135 deg (scenarios/arms/rrc_k1607.ron); 1e-13 deg beyond
    // once passed the loader (a 1e-12 rad tolerance) and failed in the plant
    let dir = tempdir();
    let text = edit(
        &base_scenario(),
        &[("[78.0, 63.0, 59.0", "[78.0, 135.0000000000001, 59.0")],
    );
    let file = write(dir.path(), "stop.ron", &text);
    let v = validate(&file);
    assert_eq!(v.code, Some(1), "{}", v.stderr);
    assert!(
        v.stderr.contains("field `arms[0].q0_deg[1]`"),
        "{}",
        v.stderr
    );
    assert!(v.stderr.contains("outside the hardstops"), "{}", v.stderr);
}

#[test]
fn a_folder_given_as_the_model_is_named_a_folder() {
    let dir = tempdir();
    let model = rst_testkit::workspace_root().join("scenarios/arms/rrc_k1607.ron");
    let arms = rst_testkit::workspace_root().join("scenarios/arms");
    let text = edit(
        &base_scenario(),
        &[(model.to_str().unwrap(), arms.to_str().unwrap())],
    );
    let file = write(dir.path(), "folder.ron", &text);
    let v = validate(&file);
    assert_eq!(v.code, Some(1));
    assert!(v.stderr.contains("is a folder"), "{}", v.stderr);
    assert!(!v.stderr.contains("not found"), "{}", v.stderr);
    let v = validate(&arms);
    assert!(v.stderr.contains("is a folder, not a file"), "{}", v.stderr);
}

#[test]
fn every_formulation_resolves_a_huge_twist_at_the_rate_limits_in_its_direction() {
    let arm = rst_testkit::k1607();
    let q: Vec<f64> = [10.0, 60.0, 20.0, -80.0, 30.0, -70.0, 10.0]
        .iter()
        .map(|d: &f64| d.to_radians())
        .collect();
    let jac = rst_kinematics::jacobian(&arm, &q).unwrap();
    let direction = nalgebra::Vector6::new(0.0, 0.6, -0.8, 0.0, 0.0, 0.0);
    let limits: Vec<f64> = arm.joints().iter().map(|j| j.rate_limit_rad_s).collect();
    for config in ["Whitney(weights: Unity)", "Dls()", "Nullspace()"] {
        for speed in [1e3, 1e200, 1e308] {
            let mut r = rst_scenario::modules::ResolverConfig::from_ron(config)
                .unwrap()
                .build(&arm)
                .unwrap();
            let cmd = rst_core::TaskCommand {
                twist_por_in_base: direction * speed,
                ..Default::default()
            };
            let out = rst_testkit::step_at_rest(r.as_mut(), &arm, &cmd, &q);
            let fastest = out
                .qd
                .iter()
                .zip(&limits)
                .map(|(v, l)| v.abs() / l)
                .fold(0.0, f64::max);
            assert!(
                (fastest - 1.0).abs() < 1e-9,
                "{config} at {speed:e}: fastest joint at {fastest} of its limit"
            );
            let v = &jac * &out.qd;
            let cos = v.dot(&direction) / v.norm();
            assert!(cos > 0.999, "{config} at {speed:e}: J qd = {v:?}");
        }
    }
}

#[test]
fn an_arm_id_with_a_control_character_is_refused() {
    // found by the fuzz test: an id holding a NUL passed validation and panicked the run
    // (a thread name may not hold a NUL)
    let dir = tempdir();
    let text = edit(&base_scenario(), &[("id: \"arm1\"", "id: \"ar\\u{0}m\"")]);
    let file = write(dir.path(), "nul.ron", &text);
    refused_by_validate_and_run(
        dir.path(),
        &file,
        &[
            "field `arms[0].id`",
            "without spaces, control characters or `/`",
        ],
    );
}
