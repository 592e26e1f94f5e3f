//! Acceptance 2 of issue 8: each construct the importer cannot model, and each malformed input,
//! gives its own clear error naming the element (and the line where the file has one).
//! The messages are insta snapshots (tests/snapshots/); CI never writes them.

use rst_urdf::{import_urdf_str, load_arm, UrdfError, UrdfOptions};

/// A two-joint arm `base -> l1 -> l2` followed by `extra` (more links and joints).
fn arm(extra: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
{extra}</robot>
"#
    )
}

fn err_with(text: &str, options: &UrdfOptions) -> UrdfError {
    match import_urdf_str("arm.urdf", text, options) {
        Ok(imp) => panic!("expected an error, imported {} joints", imp.model.dof()),
        Err(e) => e,
    }
}

fn err(text: &str) -> String {
    err_with(text, &UrdfOptions::default()).to_string()
}

fn tip(t: &str) -> UrdfOptions {
    UrdfOptions {
        tip_link: Some(t.into()),
        ..Default::default()
    }
}

#[test]
fn the_fixture_arm_itself_imports() {
    let imp = import_urdf_str("arm.urdf", &arm(""), &UrdfOptions::default()).unwrap();
    assert_eq!(imp.model.dof(), 2);
}

#[test]
fn malformed_xml_reports_the_line() {
    let text = arm("  <link name=\"l3\">\n  <joint name=\"j3\"/>\n");
    let e = err_with(&text, &UrdfOptions::default());
    assert!(matches!(e, UrdfError::Xml { pos: Some(_), .. }), "{e:?}");
    insta::assert_snapshot!(e.to_string());
}

#[test]
fn unclosed_attribute_reports_the_line() {
    insta::assert_snapshot!(err(&arm("  <link name=\"l3/>\n")));
}

#[test]
fn prismatic_joint_in_the_chain() {
    insta::assert_snapshot!(err(&arm(r#"  <link name="slider"/>
  <joint name="rail" type="prismatic">
    <parent link="l2"/>
    <child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="1" velocity="0.1"/>
  </joint>
"#)));
}

#[test]
fn floating_joint_in_the_chain() {
    insta::assert_snapshot!(err(&arm(r#"  <link name="free"/>
  <joint name="free_joint" type="floating">
    <parent link="l2"/>
    <child link="free"/>
  </joint>
"#)));
}

#[test]
fn planar_joint_in_the_chain() {
    insta::assert_snapshot!(err(&arm(r#"  <link name="puck"/>
  <joint name="table" type="planar">
    <parent link="l2"/>
    <child link="puck"/>
    <axis xyz="0 0 1"/>
  </joint>
"#)));
}

#[test]
fn mimic_joint_in_the_chain() {
    insta::assert_snapshot!(err(&arm(r#"  <link name="l3"/>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <mimic joint="j2" multiplier="-1"/>
  </joint>
"#)));
}

const BRANCH: &str = r#"  <link name="finger_a"/>
  <link name="finger_b"/>
  <joint name="fa" type="revolute">
    <parent link="l2"/>
    <child link="finger_a"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="fb" type="revolute">
    <parent link="l2"/>
    <child link="finger_b"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
"#;

#[test]
fn branch_without_a_chosen_tip() {
    insta::assert_snapshot!(err(&arm(BRANCH)));
}

#[test]
fn branch_with_a_chosen_tip_imports() {
    let imp = import_urdf_str("arm.urdf", &arm(BRANCH), &tip("finger_b")).unwrap();
    assert_eq!(imp.model.dof(), 3);
    assert_eq!(imp.model.joints()[2].name, "fb");
}

#[test]
fn joint_names_a_missing_link() {
    insta::assert_snapshot!(err(&arm(r#"  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
"#)));
}

#[test]
fn tip_link_option_names_a_missing_link() {
    insta::assert_snapshot!(err_with(&arm(""), &tip("hand")).to_string());
}

#[test]
fn base_link_option_names_a_missing_link() {
    let options = UrdfOptions {
        base_link: Some("world".into()),
        ..Default::default()
    };
    insta::assert_snapshot!(err_with(&arm(""), &options).to_string());
}

#[test]
fn tip_not_below_base() {
    let options = UrdfOptions {
        base_link: Some("l2".into()),
        tip_link: Some("l1".into()),
        ..Default::default()
    };
    insta::assert_snapshot!(err_with(&arm(""), &options).to_string());
}

#[test]
fn link_with_two_parent_joints() {
    insta::assert_snapshot!(err(&arm(r#"  <joint name="j3" type="fixed">
    <parent link="base"/>
    <child link="l2"/>
  </joint>
"#)));
}

#[test]
fn two_roots_without_a_base_link() {
    insta::assert_snapshot!(err(&arm("  <link name=\"table\"/>\n")));
}

#[test]
fn chain_without_a_moving_joint() {
    let options = UrdfOptions {
        base_link: Some("l2".into()),
        ..Default::default()
    };
    insta::assert_snapshot!(err_with(&arm(""), &options).to_string());
}

#[test]
fn revolute_joint_without_limits() {
    let text = arm("").replace(
        "    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>\n  </joint>\n  <joint name=\"j2\"",
        "  </joint>\n  <joint name=\"j2\"",
    );
    insta::assert_snapshot!(err(&text));
}

#[test]
fn limit_without_velocity() {
    let text = arm("").replacen(" velocity=\"1\"", "", 1);
    insta::assert_snapshot!(err(&text));
}

#[test]
fn zero_velocity_needs_a_default_rate_limit() {
    let text = arm("").replacen("velocity=\"1\"", "velocity=\"0\"", 1);
    insta::assert_snapshot!(err(&text));
    let options = UrdfOptions {
        default_rate_limit_deg_s: Some(45.0),
        ..Default::default()
    };
    let imp = import_urdf_str("arm.urdf", &text, &options).unwrap();
    assert!((imp.model.joints()[0].rate_limit_rad_s - 45f64.to_radians()).abs() < 1e-12);
}

#[test]
fn zero_axis() {
    let text = arm("").replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>", 1);
    insta::assert_snapshot!(err(&text));
}

#[test]
fn unknown_joint_type() {
    let text = arm("").replacen("type=\"revolute\"", "type=\"hinge\"", 1);
    insta::assert_snapshot!(err(&text));
}

#[test]
fn origin_with_two_numbers() {
    let text = arm("").replacen("<origin xyz=\"0 0 0.5\"/>", "<origin xyz=\"0 0.5\"/>", 1);
    insta::assert_snapshot!(err(&text));
}

#[test]
fn joint_without_parent() {
    let text = arm("").replacen("    <parent link=\"l1\"/>\n", "", 1);
    insta::assert_snapshot!(err(&text));
}

#[test]
fn duplicate_link_name() {
    insta::assert_snapshot!(err(&arm("  <link name=\"l1\"/>\n")));
}

#[test]
fn root_element_is_not_robot() {
    insta::assert_snapshot!(err(
        "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n</sdf>\n"
    ));
}

#[test]
fn centers_of_the_wrong_length() {
    let options = UrdfOptions {
        centers_deg: Some(vec![0.0]),
        ..Default::default()
    };
    insta::assert_snapshot!(err_with(&arm(""), &options).to_string());
}

#[test]
fn center_outside_the_stops_names_the_joint() {
    let options = UrdfOptions {
        centers_deg: Some(vec![0.0, 80.0]),
        ..Default::default()
    };
    insta::assert_snapshot!(err_with(&arm(""), &options).to_string());
}

#[test]
fn ron_option_file_with_an_unknown_field() {
    let dir = std::env::temp_dir().join(format!("rst-urdf-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad_options.ron");
    std::fs::write(
        &path,
        "(\n    urdf: \"arm.urdf\",\n    options: (tip: \"l2\"),\n)\n",
    )
    .unwrap();
    let e = load_arm(&path, &UrdfOptions::default()).unwrap_err();
    let msg = e.to_string().replace(&dir.display().to_string(), "<tmp>");
    std::fs::remove_dir_all(&dir).ok();
    insta::assert_snapshot!(msg);
}

/// An error about an import option names that option (`UrdfError::option`), so that a caller
/// which took the options from its own file (a scenario's `urdf` field) can point at it; an
/// error inside the URDF names none.
#[test]
fn option_errors_name_their_option() {
    let base = |b: &str| UrdfOptions {
        base_link: Some(b.into()),
        ..Default::default()
    };
    let chain = |b: &str, t: &str| UrdfOptions {
        base_link: Some(b.into()),
        tip_link: Some(t.into()),
        ..Default::default()
    };
    let centers = UrdfOptions {
        centers_deg: Some(vec![0.0]),
        ..Default::default()
    };
    let none = UrdfOptions::default();
    let cases: [(String, &UrdfOptions, Option<&str>); 7] = [
        (arm(""), &tip("hand"), Some("tip_link")),
        (arm(""), &base("world"), Some("base_link")),
        (arm(""), &chain("l2", "l1"), Some("tip_link")),
        (arm(BRANCH), &none, Some("tip_link")),
        (arm("  <link name=\"table\"/>\n"), &none, Some("base_link")),
        (arm(""), &centers, Some("centers_deg")),
        (
            arm(r#"  <link name="slider"/>
  <joint name="rail" type="prismatic">
    <parent link="l2"/>
    <child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="1" velocity="0.1"/>
  </joint>
"#),
            &tip("slider"),
            None,
        ),
    ];
    for (text, options, option) in &cases {
        let e = err_with(text, options);
        assert_eq!(e.option(), *option, "{e}");
    }
}
