//! A scenario's arm can name a URDF (`model: "panda.urdf"`) with its import options
//! (`urdf: (base_link: .., tip_link: ..)`, `docs/urdf.md`): it loads the same model as the RON
//! model the URDF was exported from, and a bad base or tip link is an error located at the
//! scenario's field.

use approx::assert_abs_diff_eq;
use rst_kinematics::{ArmModel, Geometry, Kinematics};
use rst_scenario::Scenario;
use std::path::{Path, PathBuf};

fn panda_ron() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/arms/franka_panda.ron")
}

/// A one-arm Panda scenario whose arm is `model: "<model>"` followed by `extra` (more arm
/// fields, e.g. `urdf: (..)`), one field per line.
fn scenario_text(model: &str, extra: &str) -> String {
    format!(
        r#"(
    name: "panda_urdf",
    rate_hz: 100.0,
    duration_s: 1.0,
    arms: [(
        id: "panda",
        model: "{model}",
{extra}
        q0_deg: [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0],
        command: GoalOriented(
            goal: (xyz_m: (0.0, 0.05, 0.0), rpy_deg: (0.0, 0.0, 0.0), frame: World, relative: true),
            v_lim_m_s: 0.1, accel_m_s2: 0.2, omega_lim_deg_s: 10.0, angular_accel_deg_s2: 20.0,
        ),
        resolver: Whitney(weights: Unity),
    )],
    record: (enabled: false),
)
"#
    )
}

/// A folder holding `panda.urdf`, the export of the bundled Panda model.
fn folder_with_panda_urdf() -> (tempfile::TempDir, ArmModel) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let model = ArmModel::from_ron_file(panda_ron()).expect("the bundled Panda loads");
    std::fs::write(dir.path().join("panda.urdf"), rst_urdf::to_urdf(&model))
        .expect("the URDF is written");
    (dir, model)
}

fn load(dir: &Path, text: &str) -> Result<Scenario, String> {
    Scenario::from_str(&dir.join("s.ron"), text).map_err(|e| e.to_string())
}

/// `file:line:col: ` of the first line of `text` containing `needle`, at its first character.
fn located(file: &Path, text: &str, needle: &str) -> String {
    let (line, col) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find(needle).map(|c| (i + 1, c + 1)))
        .expect("the needle is in the text");
    format!("{}:{line}:{col}: ", file.display())
}

#[test]
fn a_urdf_arm_loads_the_model_it_was_exported_from() {
    let (dir, ron_model) = folder_with_panda_urdf();
    let centers: Vec<String> = ron_model
        .centers()
        .iter()
        .map(|c| format!("{:?}", c.to_degrees()))
        .collect();
    let extra = format!(
        "        urdf: (base_link: \"base\", tip_link: \"ee\", centers_deg: [{}]),",
        centers.join(", ")
    );
    let from_urdf = load(dir.path(), &scenario_text("panda.urdf", &extra)).expect("loads");
    let from_ron = load(
        dir.path(),
        &scenario_text(&panda_ron().display().to_string(), ""),
    )
    .expect("loads");
    let a = &from_ron.arms[0].arm.model;
    let b = &from_urdf.arms[0].arm.model;
    assert_eq!(from_urdf.arms[0].model_path, dir.path().join("panda.urdf"));
    assert_eq!(b.dof(), a.dof());
    for (ja, jb) in a.joints().iter().zip(b.joints()) {
        assert_eq!(jb.name, ja.name);
        assert_abs_diff_eq!(jb.low_rad, ja.low_rad, epsilon = 1e-12);
        assert_abs_diff_eq!(jb.high_rad, ja.high_rad, epsilon = 1e-12);
        assert_abs_diff_eq!(jb.rate_limit_rad_s, ja.rate_limit_rad_s, epsilon = 1e-12);
        // from the scenario's `urdf.centers_deg`: the options reach the importer
        assert_abs_diff_eq!(jb.center_rad, ja.center_rad, epsilon = 1e-12);
    }
    let (Geometry::ModifiedDh(rows_a), Geometry::ModifiedDh(rows_b)) =
        (&a.spec().geometry, &b.spec().geometry)
    else {
        panic!("expected modified DH rows on both sides");
    };
    for (ra, rb) in rows_a.iter().zip(rows_b) {
        assert_abs_diff_eq!(ra.a_m, rb.a_m, epsilon = 1e-15);
        assert_abs_diff_eq!(ra.d_m, rb.d_m, epsilon = 1e-15);
        assert_abs_diff_eq!(ra.alpha_deg, rb.alpha_deg, epsilon = 1e-12);
    }
    let signs = |m: &ArmModel| m.joints().iter().map(|j| j.sign).collect::<Vec<_>>();
    assert_eq!(signs(b), signs(a));
    let (mut ka, mut kb) = (Kinematics::new(a), Kinematics::new(b));
    let poses = [
        from_ron.arms[0].q0.as_slice().to_vec(),
        vec![0.3, -0.2, 0.5, -1.9, 0.4, 1.2, -0.6],
        vec![-1.0, 0.8, -0.7, -0.5, 1.5, 3.0, 2.0],
    ];
    for q in &poses {
        ka.update(a, q).expect("finite q");
        kb.update(b, q).expect("finite q");
        let (pa, pb) = (ka.base_from_por(), kb.base_from_por());
        assert_abs_diff_eq!(
            pa.translation.vector,
            pb.translation.vector,
            epsilon = 1e-12
        );
        assert!(pa.rotation.angle_to(&pb.rotation) < 1e-12);
        assert_abs_diff_eq!(ka.jacobian(), kb.jacobian(), epsilon = 1e-12);
    }
}

#[test]
fn a_tip_link_that_does_not_exist_is_located_at_the_arms_tip_link() {
    let (dir, _) = folder_with_panda_urdf();
    let text = scenario_text(
        "panda.urdf",
        "        urdf: (base_link: \"base\", tip_link: \"hand\"),",
    );
    let err = load(dir.path(), &text).expect_err("no link `hand`");
    let urdf = dir.path().join("panda.urdf");
    assert_eq!(
        err,
        format!(
            "{}field `arms[0].urdf.tip_link`: {}: option `tip_link`: no link `hand` in the URDF \
             (its links: `base`, `link1`, `link2`, `link3`, `link4`, `link5`, `link6`, `link7`, `ee`)",
            located(&dir.path().join("s.ron"), &text, "tip_link"),
            urdf.display()
        )
    );
}

#[test]
fn a_base_link_that_does_not_exist_is_located_at_the_arms_base_link() {
    let (dir, _) = folder_with_panda_urdf();
    let text = scenario_text("panda.urdf", "        urdf: (base_link: \"world\"),");
    let err = load(dir.path(), &text).expect_err("no link `world`");
    assert!(
        err.starts_with(&format!(
            "{}field `arms[0].urdf.base_link`: ",
            located(&dir.path().join("s.ron"), &text, "base_link")
        )),
        "{err}"
    );
    assert!(err.contains("option `base_link`: no link `world`"), "{err}");
}

#[test]
fn a_tip_link_above_the_base_link_is_located_at_the_arms_tip_link() {
    let (dir, _) = folder_with_panda_urdf();
    let text = scenario_text(
        "panda.urdf",
        "        urdf: (base_link: \"link3\", tip_link: \"link1\"),",
    );
    let err = load(dir.path(), &text).expect_err("link1 is not below link3");
    assert!(
        err.starts_with(&format!(
            "{}field `arms[0].urdf.tip_link`: ",
            located(&dir.path().join("s.ron"), &text, "tip_link")
        )),
        "{err}"
    );
    assert!(
        err.contains("tip link `link1` is not below base link `link3`"),
        "{err}"
    );
}

#[test]
fn a_fault_inside_the_urdf_names_the_urdf_line_from_the_arms_model_field() {
    let (dir, model) = folder_with_panda_urdf();
    let urdf = rst_urdf::to_urdf(&model).replacen("type=\"revolute\"", "type=\"prismatic\"", 1);
    std::fs::write(dir.path().join("panda.urdf"), &urdf).expect("the URDF is written");
    let text = scenario_text("panda.urdf", "");
    let err = load(dir.path(), &text).expect_err("a prismatic joint");
    let urdf_line = urdf
        .lines()
        .position(|l| l.contains("prismatic"))
        .expect("the joint is there")
        + 1;
    assert!(
        err.starts_with(&format!(
            "{}field `arms[0].model`: {}:{urdf_line}:",
            located(&dir.path().join("s.ron"), &text, "model:"),
            dir.path().join("panda.urdf").display()
        )),
        "{err}"
    );
    assert!(err.contains("a prismatic joint is in the chain"), "{err}");
}

#[test]
fn urdf_options_on_an_rst_model_are_an_error_at_the_arms_urdf_field() {
    let (dir, _) = folder_with_panda_urdf();
    let text = scenario_text(
        &panda_ron().display().to_string(),
        "        urdf: (tip_link: \"ee\"),",
    );
    let err = load(dir.path(), &text).expect_err("options for a RON model");
    assert!(
        err.starts_with(&format!(
            "{}field `arms[0].urdf`: URDF import options, but model ",
            located(&dir.path().join("s.ron"), &text, "urdf:")
        )),
        "{err}"
    );
}
