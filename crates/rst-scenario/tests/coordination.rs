//! The scenario's `coordination` (issue 16): a cooperative coordination loads with its grasps
//! and object, puts the coordinated arms first, and every mistake in it is refused with the
//! file, line and field.

use rst_scenario::Scenario;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `scenarios/dual_arm_cooperative.ron` with each `(from, to)` replaced once (each must occur).
fn cooperative(edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(root().join("scenarios/dual_arm_cooperative.ron"))
        .expect("the bundled scenario");
    for (from, to) in edits {
        assert!(text.contains(from), "`{from}` is not in the scenario");
        text = text.replacen(from, to, 1);
    }
    text
}

fn load(text: &str) -> Result<Scenario, String> {
    let path = root().join("scenarios/edited.ron");
    Scenario::from_str(&path, text).map_err(|e| e.to_string())
}

fn error(text: &str) -> String {
    match load(text) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(e) => e,
    }
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

fn assert_at(e: &str, text: &str, needle: &str, field: &str) {
    let line = line_of(text, needle);
    assert!(
        e.contains(&format!("edited.ron:{line}:")) && e.contains(&format!("field `{field}`")),
        "expected line {line}, field `{field}`: {e}"
    );
}

#[test]
fn the_cooperative_dual_arm_loads_with_identity_grasps_and_the_object_at_the_common_por() {
    let s = load(&cooperative(&[])).expect("the bundled scenario loads");
    let c = s.coordination.as_ref().expect("a cooperative coordination");
    assert_eq!(c.arms, [0, 1]);
    for g in &c.grasps {
        assert!(g.translation.vector.norm() < 1e-15 && g.rotation.angle() < 1e-15);
    }
    // the PORs coincide to 1e-6 m at the start: the object (their absolute pose) is there too
    let por: Vec<_> = s
        .arms
        .iter()
        .map(|a| {
            let t = rst_scenario::modules::CommandTarget::of_arm(a).unwrap();
            t.world_from_base * t.start_in_base
        })
        .collect();
    for p in &por {
        let d = rst_kinematics::pose_error(&c.world_from_object, p);
        assert!(d.fixed_rows::<3>(0).norm() < 1e-6, "{d}");
        assert!(d.fixed_rows::<3>(3).norm() < 1e-5, "{d}");
    }
    assert!(c.params.position_gain_per_s > 0.0);
}

#[test]
fn grasps_left_out_are_what_the_arms_hold_at_the_start() {
    let text = cooperative(&[(
        "        grasps: [(xyz_m: (0.0, 0.0, 0.0)), (xyz_m: (0.0, 0.0, 0.0))],\n",
        "        object: (xyz_m: (0.9, 0.0, 0.6)),\n",
    )]);
    let s = load(&text).expect("loads");
    let c = s.coordination.unwrap();
    for (g, a) in c.grasps.iter().zip(&s.arms) {
        let t = rst_scenario::modules::CommandTarget::of_arm(a).unwrap();
        let held = c.world_from_object * g;
        let d = rst_kinematics::pose_error(&held, &(t.world_from_base * t.start_in_base));
        assert!(d.norm() < 1e-12, "{d}");
    }
    assert!(
        (c.world_from_object.translation.vector - nalgebra::Vector3::new(0.9, 0.0, 0.6)).norm()
            < 1e-15
    );
}

#[test]
fn the_coordinated_arms_come_first_in_the_coordination_order() {
    let text = cooperative(&[(
        "    coordination: Cooperative(\n",
        "    coordination: Cooperative(\n        arms: [\"arm2\", \"arm1\"],\n",
    )]);
    let s = load(&text).expect("loads");
    let ids: Vec<&str> = s.arms.iter().map(|a| a.arm.id.as_str()).collect();
    assert_eq!(ids, ["arm2", "arm1"]);
    assert_eq!(s.coordination.unwrap().arms, [0, 1]);
}

#[test]
fn a_coordinated_arm_with_its_own_command_is_refused_at_that_command() {
    let text = cooperative(&[(
        "            resolver: Whitney(weights: Unity),\n            plant: Simulated(),\n        ),\n        (\n            id: \"arm2\",",
        "            command: Jog(v_m_s: (0.01, 0.0, 0.0)),\n            resolver: Whitney(weights: Unity),\n            plant: Simulated(),\n        ),\n        (\n            id: \"arm2\",",
    )]);
    let e = error(&text);
    assert_at(&e, &text, "command: Jog", "arms[0].command");
    assert!(e.contains("coordination.command"), "{e}");
}

#[test]
fn an_arm_without_a_command_outside_the_coordination_is_refused() {
    let text = cooperative(&[(
        "    coordination: Cooperative(\n",
        "    coordination: Cooperative(\n        arms: [\"arm1\"],\n",
    )]);
    let e = error(&text);
    assert!(e.contains("arm `arm2` has no `command`"), "{e}");
}

#[test]
fn an_unknown_or_repeated_coordinated_arm_is_refused() {
    let text = cooperative(&[(
        "    coordination: Cooperative(\n",
        "    coordination: Cooperative(\n        arms: [\"arm1\", \"arm2\", \"arm9\"],\n",
    )]);
    let e = error(&text);
    assert!(e.contains("field `coordination.arms[2]`"), "{e}");
    assert!(
        e.contains("no arm `arm9`") && e.contains("arm1, arm2"),
        "{e}"
    );

    let text = cooperative(&[(
        "    coordination: Cooperative(\n",
        "    coordination: Cooperative(\n        arms: [\"arm1\", \"arm2\", \"arm1\"],\n",
    )]);
    assert!(error(&text).contains("listed twice"));
}

#[test]
fn grasps_of_the_wrong_count_or_not_held_at_the_start_are_refused_at_the_grasps() {
    let text = cooperative(&[(
        "grasps: [(xyz_m: (0.0, 0.0, 0.0)), (xyz_m: (0.0, 0.0, 0.0))]",
        "grasps: [(xyz_m: (0.0, 0.0, 0.0))]",
    )]);
    let e = error(&text);
    assert_at(&e, &text, "grasps:", "coordination.grasps");
    assert!(e.contains("1 grasps for the 2 coordinated arms"), "{e}");

    let text = cooperative(&[(
        "grasps: [(xyz_m: (0.0, 0.0, 0.0)), (xyz_m: (0.0, 0.0, 0.0))]",
        "grasps: [(xyz_m: (0.0, 0.0, 0.0)), (xyz_m: (0.0, 0.05, 0.0))]",
    )]);
    let e = error(&text);
    assert_at(&e, &text, "grasps:", "coordination.grasps");
    assert!(
        e.contains("do not hold the object") && e.contains("arm `arm2`"),
        "{e}"
    );
}

#[test]
fn a_gain_too_high_for_the_rate_and_a_bad_bound_are_refused_at_their_fields() {
    let text = cooperative(&[(
        "gains: (position_per_s: 3.0",
        "gains: (position_per_s: 20.0",
    )]);
    let e = error(&text);
    assert_at(&e, &text, "gains:", "coordination.gains.position_per_s");
    assert!(e.contains("at most 12.5 /s"), "{e}");

    let text = cooperative(&[("grasp_attitude_deg: 2.0", "grasp_attitude_deg: -2.0")]);
    let e = error(&text);
    assert_at(
        &e,
        &text,
        "bounds:",
        "coordination.bounds.grasp_attitude_deg",
    );
    assert!(e.contains("got -2"), "{e}");
}

#[test]
fn a_bad_object_command_is_refused_at_its_field() {
    let text = cooperative(&[("v_lim_m_s: 0.04, accel_m_s2: 0.02,\n            omega_lim_deg_s: 2.0, angular_accel_deg_s2: 1.0,\n            position_tol_m: 0.001, angle_tol_deg: 0.1, stall_time_s: 3.0,\n        ),\n        gains", "v_lim_m_s: -0.04, accel_m_s2: 0.02,\n            omega_lim_deg_s: 2.0, angular_accel_deg_s2: 1.0,\n            position_tol_m: 0.001, angle_tol_deg: 0.1, stall_time_s: 3.0,\n        ),\n        gains")]);
    let e = error(&text);
    assert_at(
        &e,
        &text,
        "v_lim_m_s: -0.04",
        "coordination.command.v_lim_m_s",
    );
}

#[test]
fn an_unknown_coordination_field_names_its_path() {
    let text = cooperative(&[("size_m: (0.3, 0.1, 0.05)", "sise_m: (0.3, 0.1, 0.05)")]);
    let e = error(&text);
    assert!(e.contains("sise_m"), "{e}");
    assert!(
        e.contains(&format!("edited.ron:{}:", line_of(&text, "sise_m"))),
        "{e}"
    );
}

#[test]
fn the_joint_form_refuses_a_resolver_of_a_coordinated_arm_and_bad_weights() {
    let joint = std::fs::read_to_string(root().join("scenarios/dual_arm_cooperative_joint.ron"))
        .expect("the bundled joint-form scenario");
    load(&joint).expect("the joint form loads");
    let text = joint.replacen(
        "            plant: Simulated(),",
        "            resolver: Whitney(),\n            plant: Simulated(),",
        1,
    );
    let e = error(&text);
    assert_at(&e, &text, "resolver: Whitney()", "arms[0].resolver");
    assert!(e.contains("joint form"), "{e}");

    let text = joint.replace(
        "form: Joint(damping: 0.001)",
        "form: Joint(damping: 0.001, weights: [[1, 1, 1, 1, 1, 1, 1], [1, 1, 1, -1, 1, 1, 1]])",
    );
    let e = error(&text);
    assert_at(&e, &text, "form: Joint", "coordination.form.weights[1][3]");
}

/// Found by the fuzz test: grasps taken at the start of arms hundreds of metres apart are held
/// exactly by the actual start, but the plants' sensor errors times such levers put the sensed
/// grasps beyond their bound at tick 0: refused at load, as the coordinator would at tick 0.
#[test]
fn grasps_the_sensors_cannot_hold_at_the_start_are_refused_at_load() {
    let three = std::fs::read_to_string(root().join("scenarios/three_arm_cooperative.ron"))
        .expect("the bundled three-arm scenario");
    load(&three).expect("the bundled scenario loads");
    let text = three.replacen(
        "(-0.054888, -0.304406, 0.030719)",
        "(-0.054888, -0.304406, -360.0)",
        1,
    );
    let e = error(&text);
    assert!(e.contains("field `coordination`"), "{e}");
    assert!(
        e.contains("sensed poses") && e.contains("arm `arm2`") && e.contains("360"),
        "{e}"
    );
    // the same arms with exact sensing hold their grasps
    let exact = text.replace(
        "            resolver: Whitney(weights: Unity),\n",
        "            resolver: Whitney(weights: Unity),\n            plant: Ideal,\n",
    );
    let exact = exact.replace(
        "            resolver: Whitney(weights: Dynamic()),\n",
        "            resolver: Whitney(weights: Dynamic()),\n            plant: Ideal,\n",
    );
    load(&exact).expect("with exact sensors the grasps hold at the start");
}
