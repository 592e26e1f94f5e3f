//! Import of a URDF whose frames are not DH frames (tests/fixtures/general_arm.urdf): tilted
//! mount, arbitrary joint rpy, skew axes, fixed joints inside the chain, a continuous joint,
//! a rotated tool frame, a gripper branch off the chain. The imported model must reproduce the
//! URDF's own kinematics, composed here directly from urdf-rs's parse.

use approx::assert_abs_diff_eq;
use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rst_kinematics::{forward_kinematics, jacobian, pose_error, ArmModel, Geometry};
use rst_testkit::assert_jacobian_matches_fd;
use rst_urdf::{
    import_urdf_file, import_urdf_str, load_arm, to_urdf, ArmSource, UrdfError, UrdfOptions,
    CONTINUOUS_STOPS_DEG,
};
use std::path::PathBuf;

use crate::oracle;
use oracle::urdf_fk;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn tip(tip: &str) -> UrdfOptions {
    UrdfOptions {
        tip_link: Some(tip.into()),
        ..Default::default()
    }
}

fn random_q(model: &ArmModel, rng: &mut ChaCha8Rng) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| rng.random_range(j.low_rad.max(-6.3)..=j.high_rad.min(6.3)))
        .collect()
}

#[test]
fn imported_chain_reproduces_the_urdf_kinematics_at_1000_random_poses() {
    let path = fixture("general_arm.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let robot = urdf_rs::read_from_string(&text).unwrap();
    let imp = import_urdf_file(&path, &tip("tool")).unwrap();
    assert_eq!(imp.base_link, "world");
    assert_eq!(imp.model.dof(), 7);
    assert!(matches!(imp.model.spec().geometry, Geometry::JointAxes(_)));
    assert!(imp.por_from_tip.angle() > 0.1, "the tool frame is rotated");
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let (mut dp, mut dr, mut dj) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..1000 {
        let q = random_q(&imp.model, &mut rng);
        let want = urdf_fk(&robot, "world", "tool", &q);
        let got = imp.base_from_tip(&q).unwrap();
        let e = pose_error(&want, &got);
        dp = dp.max(e.fixed_rows::<3>(0).norm());
        dr = dr.max(e.fixed_rows::<3>(3).norm());
        // the POR is the tip origin, so the Jacobians agree as they stand
        dj = dj.max((jacobian(&imp.model, &q).unwrap() - imp.chain.jacobian(&q)).amax());
        let c = pose_error(&want, &imp.chain.base_from_tip(&q));
        dp = dp.max(c.fixed_rows::<3>(0).norm());
        dr = dr.max(c.fixed_rows::<3>(3).norm());
    }
    assert!(
        dp < 1e-12 && dr < 1e-12 && dj < 1e-12,
        "position {dp:e}, orientation {dr:e}, Jacobian {dj:e}"
    );
}

#[test]
fn imported_jacobian_matches_finite_differences() {
    let imp = import_urdf_file(fixture("general_arm.urdf"), &tip("tool")).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..50 {
        let q = random_q(&imp.model, &mut rng);
        assert_jacobian_matches_fd(&imp.model, &q, 1e-6);
    }
}

#[test]
fn continuous_joint_gets_wide_stops_and_velocity_limits_convert() {
    let imp = import_urdf_file(fixture("general_arm.urdf"), &tip("tool")).unwrap();
    let j3 = &imp.model.joints()[2];
    assert_eq!(j3.name, "j3");
    assert_abs_diff_eq!(
        j3.high_rad,
        CONTINUOUS_STOPS_DEG.to_radians(),
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(
        j3.low_rad,
        -CONTINUOUS_STOPS_DEG.to_radians(),
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(j3.center_rad, 0.0, epsilon = 1e-15);
    assert_abs_diff_eq!(j3.rate_limit_rad_s, 2.0, epsilon = 1e-12);
    let j4 = &imp.model.joints()[3];
    assert_abs_diff_eq!(j4.low_rad, -2.5, epsilon = 1e-12);
    assert_abs_diff_eq!(j4.high_rad, 0.5, epsilon = 1e-12);
    assert_abs_diff_eq!(j4.center_rad, -1.0, epsilon = 1e-12);
    assert!(imp.notes.iter().any(|n| n.contains("`j3`: continuous")));
}

#[test]
fn link_lengths_are_the_segment_lengths_at_zero() {
    let path = fixture("general_arm.urdf");
    let robot = urdf_rs::read_file(&path).unwrap();
    let imp = import_urdf_file(&path, &tip("tool")).unwrap();
    assert_eq!(imp.link_lengths_m.len(), 8);
    let links = ["base_link", "l1", "l2", "l3", "l4", "l5", "l6", "l7"];
    // joint i sits at the origin of its child link; base origin for i = 0
    let zero = [0.0; 7];
    let mut prev = Vector3::zeros();
    let mut points: Vec<&str> = links[1..].to_vec();
    points.push("tool");
    for (i, p) in points.iter().enumerate() {
        let here = urdf_fk(&robot, "world", p, &zero).translation.vector;
        assert_abs_diff_eq!(imp.link_lengths_m[i], (here - prev).norm(), epsilon = 1e-12);
        prev = here;
    }
    assert_eq!(imp.joint_links, links[1..].to_vec());
}

#[test]
fn base_link_option_moves_the_base_frame() {
    let path = fixture("general_arm.urdf");
    let from_world = import_urdf_file(&path, &tip("tool")).unwrap();
    let from_base = import_urdf_file(
        &path,
        &UrdfOptions {
            base_link: Some("base_link".into()),
            tip_link: Some("tool".into()),
            ..Default::default()
        },
    )
    .unwrap();
    let robot = urdf_rs::read_file(&path).unwrap();
    let world_from_base = urdf_fk(&robot, "world", "base_link", &[]);
    let q = [0.3, -0.2, 1.1, -0.7, 0.4, 0.9, -1.3];
    let a = from_world.base_from_tip(&q).unwrap();
    let b = world_from_base * from_base.base_from_tip(&q).unwrap();
    assert!(pose_error(&a, &b).norm() < 1e-12);
}

#[test]
fn a_tip_inside_the_chain_ends_the_chain_there() {
    let imp = import_urdf_file(fixture("general_arm.urdf"), &tip("l4")).unwrap();
    assert_eq!(imp.model.dof(), 4);
    assert_eq!(imp.tip_link, "l4");
}

#[test]
fn reexport_of_an_import_keeps_the_kinematics() {
    let imp = import_urdf_file(fixture("general_arm.urdf"), &tip("tool")).unwrap();
    let again =
        import_urdf_str("again.urdf", &to_urdf(&imp.model), &UrdfOptions::default()).unwrap();
    let q = [0.3, -0.2, 1.1, -0.7, 0.4, 0.9, -1.3];
    let a = forward_kinematics(&imp.model, &q).unwrap();
    let b = forward_kinematics(&again.model, &q).unwrap() * again.por_from_tip;
    assert!(pose_error(&a, &b).norm() < 1e-12);
}

#[test]
fn ron_option_file_points_at_a_urdf_and_flags_override_it() {
    let ron = fixture("general_arm.ron");
    let ArmSource::Urdf(imp) = load_arm(&ron, &UrdfOptions::default()).unwrap() else {
        panic!("expected a URDF import");
    };
    assert_eq!(imp.model.name(), "general_arm_from_ron");
    assert_eq!(imp.base_link, "base_link");
    assert_eq!(imp.tip_link, "tool");
    assert_abs_diff_eq!(
        imp.model.joints()[2].high_rad,
        720f64.to_radians(),
        epsilon = 1e-12
    );
    assert_abs_diff_eq!(
        imp.model.plant_defaults().time_constant_s,
        0.015,
        epsilon = 1e-15
    );
    let flags = UrdfOptions {
        tip_link: Some("l6".into()),
        ..Default::default()
    };
    let imp = load_arm(&ron, &flags).unwrap();
    assert_eq!(imp.model().dof(), 6);
    assert_eq!(imp.model().name(), "general_arm_from_ron");
}

#[test]
fn load_arm_reads_ron_models_and_urdf_files() {
    let k = load_arm(
        rst_testkit::arm_path("rrc_k1607.ron"),
        &UrdfOptions::default(),
    )
    .unwrap();
    assert!(matches!(k, ArmSource::Ron(_)));
    assert_eq!(k.model().dof(), 7);
    let u = load_arm(fixture("general_arm.urdf"), &tip("l7")).unwrap();
    assert!(matches!(u, ArmSource::Urdf(_)));
    assert_eq!(u.model().dof(), 7);
    // a URDF without a tip: the gripper branch is an error naming the link
    let e = load_arm(fixture("general_arm.urdf"), &UrdfOptions::default()).unwrap_err();
    assert!(
        matches!(e, UrdfError::Branch { ref link, .. } if link == "flange"),
        "{e}"
    );
}
