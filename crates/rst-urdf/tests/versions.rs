//! The URDF version's rules, read by the importer's own parser and checked against urdf-rs (an
//! independent parser) on the same text: `<limit>` defaults and checks (1.0 against 1.2),
//! `quat_xyzw` origins (1.1), and faults outside the kinematics, which the import ignores.

use rst_kinematics::pose_error;
use rst_urdf::{import_urdf_str, UrdfError, UrdfOptions, CONTINUOUS_STOPS_DEG};

use crate::oracle;
use oracle::urdf_fk;

/// A two-joint arm `base -> l1 -> l2 (-> tool)`: `robot_attrs` go on `<robot>`, `limit1` is
/// joint j1's `<limit>` element (or empty), `origin2` joint j2's `<origin>`.
fn arm(robot_attrs: &str, limit1: &str, origin2: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="two"{robot_attrs}>
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    {limit1}
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    {origin2}
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/>
    <child link="tool"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>
"#
    )
}

const ORIGIN: &str = r#"<origin xyz="0 0 0.5"/>"#;
const DEFAULT_RATE_DEG_S: f64 = 30.0;

fn options() -> UrdfOptions {
    UrdfOptions {
        default_rate_limit_deg_s: Some(DEFAULT_RATE_DEG_S),
        ..Default::default()
    }
}

#[test]
fn limits_follow_the_files_version_as_urdf_rs_reads_them() {
    let full = r#"<limit lower="-1" upper="2" effort="1" velocity="1.5" acceleration="3"/>"#;
    let cases = [
        // (robot attributes, j1's limit): the acceleration exists from 1.2 only
        ("", full),
        (r#" version="1.0""#, full),
        (r#" version="1.1""#, full),
        (r#" version="1.2""#, full),
        // a malformed version reads as 1.0, as in urdfdom
        (r#" version="one.two""#, full),
        // 1.2: omitted position limits are none, an omitted velocity is none
        (r#" version="1.2""#, r#"<limit effort="1" velocity="1.5"/>"#),
        (r#" version="1.2""#, r#"<limit lower="-1" upper="2"/>"#),
        (
            r#" version="1.2""#,
            r#"<limit lower="-1" upper="2" velocity="0"/>"#,
        ),
        // before 1.2 an omitted lower is 0
        ("", r#"<limit upper="2" velocity="1"/>"#),
        // a negative velocity is allowed before 1.2 and is no usable rate limit
        ("", r#"<limit lower="-1" upper="2" velocity="-1"/>"#),
    ];
    for (attrs, limit) in cases {
        let text = arm(attrs, limit, ORIGIN);
        let robot = urdf_rs::read_from_string(&text).unwrap();
        let imp = import_urdf_str("arm.urdf", &text, &options())
            .unwrap_or_else(|e| panic!("{attrs} {limit}: {e}"));
        let l = &robot.joints[0].limit;
        let j = &imp.model.joints()[0];
        let case = format!("{attrs} {limit}");
        if l.lower == f64::NEG_INFINITY && l.upper == f64::INFINITY {
            let stops = CONTINUOUS_STOPS_DEG.to_radians();
            assert!((j.low_rad + stops).abs() < 1e-12, "{case}");
            assert!((j.high_rad - stops).abs() < 1e-12, "{case}");
            assert!(imp
                .notes
                .iter()
                .any(|n| n.contains("without position limits")));
        } else {
            assert!(l.lower.is_finite() && l.upper.is_finite(), "{case}");
            assert_eq!(j.low_rad, l.lower, "{case}");
            assert_eq!(j.high_rad, l.upper, "{case}");
        }
        if l.velocity.is_finite() && l.velocity > 0.0 {
            assert_eq!(j.rate_limit_rad_s, l.velocity, "{case}");
        } else {
            let default = DEFAULT_RATE_DEG_S.to_radians();
            assert!((j.rate_limit_rad_s - default).abs() < 1e-15, "{case}");
        }
        if l.acceleration.is_finite() {
            assert_eq!(j.accel_limit_rad_s2, l.acceleration, "{case}");
        } else {
            assert_eq!(j.accel_limit_rad_s2, f64::INFINITY, "{case}");
        }
    }
}

#[test]
fn quat_xyzw_origins_from_urdf_1_1_match_urdf_rs() {
    // a quaternion off unit length, as files often hold rounded ones
    let origin = r#"<origin xyz="0.1 -0.2 0.5" quat_xyzw="0.3 -0.2 0.5 0.78"/>"#;
    let q = [0.7, -1.1];
    for version in ["1.1", "1.2"] {
        let text = arm(
            &format!(r#" version="{version}""#),
            r#"<limit lower="-2" upper="2" velocity="1"/>"#,
            origin,
        );
        let robot = urdf_rs::read_from_string(&text).unwrap();
        let imp = import_urdf_str("arm.urdf", &text, &options()).unwrap();
        let err = pose_error(
            &urdf_fk(&robot, "base", "tool", &q),
            &imp.base_from_tip(&q).unwrap(),
        );
        assert!(err.norm() < 1e-12, "{version}: {err}");
        // the rotation is really there
        assert!(robot.joints[1].origin.rpy.0.iter().any(|a| a.abs() > 0.1));
    }
    // before 1.1 quat_xyzw is not part of URDF and is ignored, by both parsers
    let text = arm("", r#"<limit lower="-2" upper="2" velocity="1"/>"#, origin);
    let robot = urdf_rs::read_from_string(&text).unwrap();
    assert_eq!(robot.joints[1].origin.rpy.0, [0.0; 3]);
    let imp = import_urdf_str("arm.urdf", &text, &options()).unwrap();
    let err = pose_error(
        &urdf_fk(&robot, "base", "tool", &q),
        &imp.base_from_tip(&q).unwrap(),
    );
    assert!(err.norm() < 1e-12, "1.0: {err}");
}

/// The error of importing `text`, which urdf-rs must reject too.
fn rejected(text: &str) -> String {
    assert!(
        urdf_rs::read_from_string(text).is_err(),
        "urdf-rs accepts what the importer is to reject"
    );
    match import_urdf_str("arm.urdf", text, &options()) {
        Ok(_) => panic!("imported what urdf-rs rejects"),
        Err(e @ UrdfError::Invalid { pos: Some(_), .. }) => e.to_string(),
        Err(e) => panic!("not an Invalid error with a position: {e}"),
    }
}

#[test]
fn version_1_2_limit_faults_name_the_element_and_its_line() {
    let v12 = r#" version="1.2""#;
    let e = rejected(&arm(
        v12,
        r#"<limit lower="1" upper="-1" velocity="1"/>"#,
        ORIGIN,
    ));
    assert_eq!(
        e,
        "arm.urdf:11:5: joint `j1`: <limit> upper (-1) is below lower (1) (an error from URDF 1.2)"
    );
    let e = rejected(&arm(
        v12,
        r#"<limit lower="-1" upper="1" velocity="-2"/>"#,
        ORIGIN,
    ));
    assert_eq!(
        e,
        "arm.urdf:11:5: joint `j1`: <limit> `velocity` (-2) is negative (an error from URDF 1.2)"
    );
    let e = rejected(&arm(v12, r#"<limit velocity="1" jerk="-5"/>"#, ORIGIN));
    assert!(e.contains("`jerk` (-5) is negative"), "{e}");
}

#[test]
fn origin_faults_name_the_element_and_its_line() {
    let limit = r#"<limit lower="-1" upper="1" velocity="1"/>"#;
    let e = rejected(&arm(
        r#" version="1.1""#,
        limit,
        r#"<origin rpy="0 0 1" quat_xyzw="0 0 0 1"/>"#,
    ));
    assert_eq!(
        e,
        "arm.urdf:16:5: joint `j2`: <origin> has both `rpy` and `quat_xyzw`: give one of them"
    );
    let e = rejected(&arm(
        r#" version="1.1""#,
        limit,
        r#"<origin quat_xyzw="0 0 1"/>"#,
    ));
    assert_eq!(
        e,
        "arm.urdf:16:5: joint `j2`: <origin> attribute `quat_xyzw` must be 4 numbers, got \"0 0 1\""
    );
    // urdf-rs reads a NaN coordinate as a number; the importer does not
    let text = arm("", limit, r#"<origin xyz="0 0 nan"/>"#);
    let e = import_urdf_str("arm.urdf", &text, &options()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "arm.urdf:16:5: joint `j2`: <origin> attribute `xyz` must be 3 numbers, got \"0 0 nan\""
    );
}

#[test]
fn a_zero_quaternion_is_an_error_not_a_nan() {
    let text = arm(
        r#" version="1.1""#,
        r#"<limit lower="-1" upper="1" velocity="1"/>"#,
        r#"<origin quat_xyzw="0 0 0 0"/>"#,
    );
    let e = import_urdf_str("arm.urdf", &text, &options()).unwrap_err();
    assert!(
        e.to_string().starts_with(
            "arm.urdf:16:5: joint `j2`: <origin> attribute `quat_xyzw` must be a nonzero"
        ),
        "{e}"
    );
}

#[test]
fn faults_outside_the_kinematics_do_not_stop_the_import() {
    // a box with two sizes and an inertial without a mass: urdf-rs rejects the file, the
    // kinematic import does not read visuals or inertials
    let text = arm("", r#"<limit lower="-1" upper="1" velocity="1"/>"#, ORIGIN).replacen(
        "<link name=\"l1\"/>",
        "<link name=\"l1\"><visual><geometry><box size=\"1 1\"/></geometry></visual><inertial><inertia ixx=\"1\"/></inertial></link>",
        1,
    );
    assert!(urdf_rs::read_from_string(&text).is_err());
    let imp = import_urdf_str("arm.urdf", &text, &options()).unwrap();
    assert_eq!(imp.model.dof(), 2);
    let clean = arm("", r#"<limit lower="-1" upper="1" velocity="1"/>"#, ORIGIN);
    let same = import_urdf_str("arm.urdf", &clean, &options()).unwrap();
    let q = [0.4, 0.9];
    assert_eq!(
        imp.base_from_tip(&q).unwrap(),
        same.base_from_tip(&q).unwrap()
    );
}
