//! Bad scenarios give an error with file, line and column and, where there is a choice, the
//! valid alternatives (issue 5, acceptance 6): one fixture per mistake in
//! tests/fixtures/scenarios/bad/, each marking the line the message must point at with
//! `// <- error`. The loader's message is snapshotted (insta), `rst-sim validate` prints the
//! same message and exits 1, and running the file exits 2 with it. Every shipped scenario and
//! model under scenarios/ validates.

// The helpers below are test code too (clippy's allow-unwrap-in-tests covers only #[test] fns).
#![allow(clippy::unwrap_used)]

use crate::run_support;

use std::path::Path;
use std::process::Command;

/// Fixture file, the token the message's line:column must point at, and the parts of the
/// message beyond the position (what happened, the field, the alternatives).
const CASES: &[(&str, &str, &[&str])] = &[
    // the stray second number
    ("syntax_error", "5, //", &["expected comma"]),
    (
        "unknown_resolver",
        "Whitny",
        &[
            "field `arms[0].resolver`",
            "unknown variant `Whitny`",
            "expected one of `Whitney`, `Dls`, `Nullspace`",
        ],
    ),
    (
        "unknown_weighting",
        "Dynamc",
        &[
            "field `arms[0].resolver.weights`",
            "unknown variant `Dynamc`",
            "`Unity`, `Constant`, `Dynamic`, `JointLimit`, `Inertia`",
        ],
    ),
    (
        "q0_count",
        "q0_deg",
        &[
            "field `arms[0].q0_deg`",
            "6 initial joint angles for the 7 joints",
        ],
    ),
    (
        "rate_zero",
        "rate_hz",
        &["field `rate_hz`", "to 1000000 Hz (1 us), got 0"],
    ),
    (
        "negative_duration",
        "duration_s",
        &["field `duration_s`", "> 0 s, got -5"],
    ),
    (
        "missing_model",
        "model",
        &[
            "field `arms[0].model`",
            "model file `../../../../../../scenarios/arms/rrc_k1706.ron` not found",
            "models there: ",
            "`rrc_k1607.ron`",
        ],
    ),
    (
        "duplicate_id",
        "id",
        &[
            "field `arms[1].id`",
            "arm id `arm1` is already used by arms[0]",
        ],
    ),
    (
        "unknown_field",
        "accel_ms2",
        &[
            "field `arms[0].command.accel_ms2`",
            "unknown field `accel_ms2` in `GoalOriented`",
            "`accel_m_s2`",
        ],
    ),
    (
        "bad_parameter",
        "damping",
        &[
            "field `arms[0].resolver.damping`",
            "must be finite and >= 0, got -0.1",
        ],
    ),
];

/// The fixture path relative to the crate folder (the working directory of tests).
fn fixture(name: &str) -> String {
    format!("tests/fixtures/scenarios/bad/{name}.ron")
}

/// `rst-sim` run in the crate folder, so that paths in messages read as in the snapshots.
fn rst_sim(args: &[&str]) -> run_support::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_rst-sim"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("rst-sim runs");
    run_support::Output {
        code: out.status.code(),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

/// `file:line:col: rest` -> (line, col, rest).
fn position(message: &str, file: &str) -> (usize, usize, String) {
    let rest = message
        .strip_prefix(file)
        .and_then(|r| r.strip_prefix(':'))
        .unwrap_or_else(|| panic!("`{message}` does not start with `{file}:`"));
    let mut parts = rest.splitn(3, ':');
    let line = parts.next().unwrap().parse().unwrap();
    let col = parts.next().unwrap().parse().unwrap();
    (line, col, parts.next().unwrap().trim_start().to_string())
}

/// The snapshot form of a message: the list of models found beside a missing one depends on
/// what scenarios/arms holds today, so it is replaced (and checked separately).
fn redacted(message: &str) -> String {
    match message.find("; models there: ") {
        Some(i) => format!(
            "{}; models there: [the arm models of that folder]",
            &message[..i]
        ),
        None => message.to_string(),
    }
}

#[test]
fn each_bad_scenario_is_reported_at_its_line_and_column_with_the_alternatives() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // every fixture in the folder is a case
    let mut files: Vec<String> = std::fs::read_dir(root.join("tests/fixtures/scenarios/bad"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            p.file_stem().unwrap().to_str().unwrap().to_string()
        })
        .collect();
    files.sort();
    let mut names: Vec<String> = CASES.iter().map(|c| c.0.to_string()).collect();
    names.sort();
    assert_eq!(files, names);

    for (name, token, parts) in CASES {
        let file = fixture(name);
        let text = std::fs::read_to_string(root.join(&file)).unwrap();
        let marked: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.trim_end().ends_with("// <- error"))
            .map(|(i, _)| i + 1)
            .collect();
        assert_eq!(marked.len(), 1, "{name}: one line must be marked");

        let error = rst_scenario::Scenario::load(root.join(&file)).unwrap_err();
        // the loader names the file as given: load it by the relative path for the snapshot
        let message = error
            .to_string()
            .replace(&format!("{}/", root.display()), "");
        let (line, col, rest) = position(&message, &file);
        assert_eq!(
            line, marked[0],
            "{name}: `{message}` points at the wrong line"
        );
        let at = &text.lines().nth(line - 1).unwrap()[col - 1..];
        assert!(
            at.starts_with(token),
            "{name}: column {col} points at `{at}`, not at `{token}`"
        );
        for part in *parts {
            assert!(rest.contains(part), "{name}: `{part}` not in `{message}`");
        }
        insta::assert_snapshot!(*name, redacted(&message));

        // `rst-sim validate` reports the same message and fails
        let v = rst_sim(&["validate", &file]);
        assert_eq!(v.code, Some(1), "{name}: validate exit code");
        assert_eq!(v.stdout, "", "{name}");
        let first = v.stderr.lines().next().unwrap();
        assert_eq!(first, message, "{name}: validate's message");
        assert!(v.stderr.contains("1 of 1 files failed validation"));

        // running it fails, exit 1 (as the table of docs/cli.md says), with the same message
        let r = rst_sim(&[&file, "--no-record"]);
        assert_eq!(
            r.code,
            Some(1),
            "{name}: run exit code, stderr {}",
            r.stderr
        );
        assert_eq!(r.stderr.trim_end(), format!("error: {message}"), "{name}");
        assert_eq!(r.stdout, "", "{name}: nothing ran");
    }
}

#[test]
fn validate_reports_every_bad_scenario_of_one_call() {
    let files: Vec<String> = CASES.iter().map(|c| fixture(c.0)).collect();
    let mut args = vec!["validate"];
    args.extend(files.iter().map(String::as_str));
    let v = rst_sim(&args);
    assert_eq!(v.code, Some(1));
    for f in &files {
        assert!(
            v.stderr.lines().any(|l| l.starts_with(&format!("{f}:"))),
            "no message for {f}"
        );
    }
    assert!(v.stderr.contains(&format!(
        "{n} of {n} files failed validation",
        n = files.len()
    )));
}

#[test]
fn validate_passes_every_file_under_scenarios() {
    let root = rst_testkit::workspace_root();
    let mut files = Vec::new();
    let mut dirs = vec![root.join("scenarios")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "ron") {
                files.push(p.strip_prefix(&root).unwrap().display().to_string());
            }
        }
    }
    files.sort();
    assert!(files.iter().any(|f| f == "scenarios/dual_arm.ron"));
    assert!(files.iter().any(|f| f == "scenarios/arms/rrc_k1607.ron"));
    let mut args = vec!["validate"];
    args.extend(files.iter().map(String::as_str));
    let v = run_support::rst_sim(&args);
    assert_eq!(v.code, Some(0), "stderr:\n{}", v.stderr);
    assert_eq!(v.stderr, "");
    let ok: Vec<&str> = v.stdout.lines().collect();
    let expected: Vec<String> = files.iter().map(|f| format!("ok {f}")).collect();
    assert_eq!(ok, expected);
}
