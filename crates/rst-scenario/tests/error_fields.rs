//! Errors that RON reports by type or bare name (an unknown enum variant, an unknown field)
//! name the scenario's field path, with the arm index, so that a message says where in the
//! scenario the mistake is: `field `arms[1].plant``, not `field `PlantConfig``.

use rst_scenario::Scenario;
use std::path::PathBuf;

/// A two-arm scenario; `second` is the second arm's body after its id.
fn scenario(top: &str, second: &str) -> String {
    format!(
        r#"(
    name: "errors",
    duration_s: 1.0,{top}
    arms: [
        (
            id: "a",
            model: "../../../scenarios/arms/rrc_k1607.ron",
            q0_deg: [0.0, 45.0, 0.0, -90.0, 0.0, -90.0, 0.0],
            command: Jog(v_m_s: (0.01, 0.0, 0.0)),
            resolver: Whitney(),
        ),
        (
            id: "b",
{second}
        ),
    ],
)
"#
    )
}

/// The body of a good second arm, with `line` added.
fn arm(extra: &str) -> String {
    format!(
        r#"            model: "../../../scenarios/arms/rrc_k1607.ron",
            q0_deg: [0.0, 45.0, 0.0, -90.0, 0.0, -90.0, 0.0],
            command: GoalOriented(goal: (xyz_m: (0.0, 0.1, 0.0), relative: true)),
            resolver: Nullspace(),
{extra}"#
    )
}

/// Load `text` as if it were a file in this crate's tests folder; return the error message.
fn error(text: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/errors.ron");
    match Scenario::from_str(&path, text) {
        Ok(_) => panic!("loaded:\n{text}"),
        Err(e) => e
            .to_string()
            .replace(&format!("{}/", env!("CARGO_MANIFEST_DIR")), ""),
    }
}

/// 1-based line of the first line of `text` containing `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn the_fixture_scenario_loads() {
    let text = scenario("", &arm("            plant: Ideal,"));
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/errors.ron");
    let s = Scenario::from_str(&path, &text).expect("valid scenario");
    assert_eq!(s.arms.len(), 2);
}

#[test]
fn an_unknown_plant_of_the_second_arm_names_its_path_and_the_variants() {
    let text = scenario("", &arm("            plant: Simulatd(),"));
    let e = error(&text);
    let line = line_of(&text, "Simulatd");
    assert!(
        e.starts_with(&format!(
            "tests/errors.ron:{line}:20: field `arms[1].plant`: "
        )),
        "{e}"
    );
    assert!(e.contains("unknown variant `Simulatd`; expected one of `Simulated`, `Ideal`"));
}

#[test]
fn an_unknown_goal_frame_names_the_nested_path() {
    let text = scenario(
        "",
        &arm("            plant: Ideal,").replace("relative: true", "relative: true, frame: Wrld"),
    );
    let e = error(&text);
    assert!(e.contains("field `arms[1].command.goal.frame`"), "{e}");
    assert!(e.contains("`Base`, `World`"), "{e}");
}

#[test]
fn an_unknown_plant_field_names_the_arm_role_and_the_field() {
    let text = scenario("", &arm("            plant: Simulated(noise_dg: 0.1),"));
    let e = error(&text);
    let line = line_of(&text, "noise_dg");
    assert!(e.starts_with(&format!("tests/errors.ron:{line}:")), "{e}");
    assert!(e.contains("field `arms[1].plant.noise_dg`"), "{e}");
    assert!(e.contains("`noise_deg`"), "{e}");
}

#[test]
fn top_level_mistakes_name_the_top_level_field() {
    let e = error(&scenario("\n    overrun_policy: Abrt,", &arm("")));
    assert!(e.contains("field `overrun_policy`"), "{e}");
    assert!(e.contains("`Warn`, `Skip`, `Abort`"), "{e}");
    let e = error(&scenario("\n    sed: 3,", &arm("")));
    assert!(
        e.contains("tests/errors.ron:4:5: field `sed`: unknown field `sed`"),
        "{e}"
    );
    assert!(e.contains("`seed`"), "{e}");
}

#[test]
fn record_encoding_and_compression_parse_and_default_to_json_and_zstd() {
    use rst_record::{Compression, Encoding};
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/errors.ron");
    let plain = Scenario::from_str(&path, &scenario("", &arm(""))).unwrap();
    assert_eq!(plain.file.record.encoding, Encoding::Json);
    assert_eq!(plain.file.record.compression, Compression::Zstd);
    let text = scenario(
        "\n    record: (encoding: Protobuf, compression: Lz4),",
        &arm(""),
    );
    let s = Scenario::from_str(&path, &text).unwrap();
    assert_eq!(s.file.record.encoding, Encoding::Protobuf);
    assert_eq!(s.file.record.compression, Compression::Lz4);
    let text = scenario("\n    record: (compression: None),", &arm(""));
    let s = Scenario::from_str(&path, &text).unwrap();
    assert_eq!(s.file.record.compression, Compression::None);
}

#[test]
fn an_unknown_record_encoding_names_the_field_and_the_variants() {
    let text = scenario("\n    record: (encoding: Protobuff),", &arm(""));
    let e = error(&text);
    let line = line_of(&text, "Protobuff");
    assert!(e.contains(&format!("tests/errors.ron:{line}:")), "{e}");
    assert!(e.contains("record.encoding"), "{e}");
    assert!(e.contains("`Json`, `Protobuf`"), "{e}");
}
