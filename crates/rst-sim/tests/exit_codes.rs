//! The exit codes of `docs/cli.md` and the program agree: every code of the table that is not
//! reserved is produced here by the case the table names, and no code is produced that the
//! table lacks.

#![allow(clippy::unwrap_used)]

use crate::run_support::*;
use std::path::Path;

/// The codes of the table in `docs/cli.md`, and whether each is reserved.
fn documented() -> Vec<(i32, bool)> {
    let text = std::fs::read_to_string(rst_testkit::workspace_root().join("docs/cli.md")).unwrap();
    let start = text.find("## Exit codes").expect("an exit code section");
    text[start..]
        .lines()
        .skip_while(|l| !l.starts_with("| code"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (cells[1].parse().unwrap(), cells[2].starts_with("reserved"))
        })
        .collect()
}

/// A copy of the dual-arm scenario in `dir` with `edits` applied (each `from` once).
fn dual_arm_with(dir: &Path, name: &str, edits: &[(&str, &str)]) -> String {
    bundled_with("dual_arm.ron", dir, name, edits)
}

/// A copy of the bundled scenario `bundled` in `dir` with `edits` applied (each `from` once).
fn bundled_with(bundled: &str, dir: &Path, name: &str, edits: &[(&str, &str)]) -> String {
    let root = rst_testkit::workspace_root();
    let text = std::fs::read_to_string(root.join("scenarios").join(bundled)).unwrap();
    let arms = root.join("scenarios/arms");
    let text = text.replace("\"arms/", &format!("\"{}/", arms.display()));
    let path = write(dir, name, &edit(&text, edits));
    path.to_str().unwrap().to_string()
}

/// Run the dual-arm scenario in real time and send `sig` once it has run a few cycles.
fn signalled(dir: &Path, sig: &str) -> Output {
    let log = dir.join(format!("{sig}.log"));
    let child = spawn(
        &["scenarios/dual_arm.ron", "--realtime", "--no-record"],
        Some(&log),
    );
    std::thread::sleep(std::time::Duration::from_millis(600));
    signal(&child, sig);
    finish(child)
}

#[test]
fn every_documented_exit_code_is_the_programs() {
    let dir = tempdir();
    let d = dir.path();
    let codes = documented();
    let listed: Vec<i32> = codes.iter().map(|c| c.0).collect();
    assert_eq!(listed, [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 129, 130, 143]);
    for (code, reserved) in codes {
        if reserved {
            continue;
        }
        let run = match code {
            0 => rst_sim(&["scenarios/dual_arm.ron", "--no-record", "--quiet"]),
            1 => {
                let bad = dual_arm_with(d, "bad.ron", &[("rate_hz: 12.5", "rate_hz: 0.0")]);
                rst_sim(&[&bad, "--no-record"])
            }
            2 => rst_sim(&["scenarios/dual_arm.ron", "--no-such-option"]),
            3 => rst_sim(&["scenarios/dual_arm.ron", "--no-record", "--duration", "1"]),
            4 => rst_sim(&[
                "scenarios/dual_arm.ron",
                "--no-record",
                "--inject-fault",
                "error@2",
            ]),
            5 => rst_sim(&["scenarios/dual_arm.ron", "-o", "/dev/full"]),
            6 => {
                // a 1 us period with the `Abort` policy: the first cycle overruns
                let fast = dual_arm_with(
                    d,
                    "fast.ron",
                    &[
                        ("rate_hz: 12.5", "rate_hz: 1000000.0"),
                        ("duration_s: 40.0", "duration_s: 0.01"),
                        (
                            "stop_when_done: true,",
                            "stop_when_done: true, overrun_policy: Abort,",
                        ),
                    ],
                );
                rst_sim(&[&fast, "--realtime", "--no-record"])
            }
            9 => {
                // the object's goal 2 m away: out of the arms' reach, their grasps drift apart
                let far = bundled_with(
                    "dual_arm_cooperative.ron",
                    d,
                    "far.ron",
                    &[("xyz_m: (0.0, 0.40, -0.45)", "xyz_m: (0.0, 2.0, -0.45)")],
                );
                rst_sim(&[&far, "--no-record"])
            }
            129 => signalled(d, "HUP"),
            130 => signalled(d, "INT"),
            143 => signalled(d, "TERM"),
            other => panic!("docs/cli.md documents exit code {other}: add its case here"),
        };
        assert_eq!(run.code, Some(code), "code {code}: stderr\n{}", run.stderr);
    }
}

#[test]
fn an_arm_model_given_as_the_scenario_says_so_and_suggests_inspect_and_validate() {
    for model in [
        "scenarios/arms/rrc_k1607.ron",
        "crates/rst-urdf/tests/fixtures/general_arm.urdf",
    ] {
        if !rst_testkit::workspace_root().join(model).exists() {
            continue;
        }
        let run = rst_sim(&[model]);
        assert_eq!(run.code, Some(2), "{model}: {}", run.stderr);
        for part in [
            "is an arm model, not a scenario",
            &format!("rst-sim inspect {model}"),
            &format!("rst-sim validate {model}"),
        ] {
            assert!(run.stderr.contains(part), "`{part}` not in {}", run.stderr);
        }
    }
}
