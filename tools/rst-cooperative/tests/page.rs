//! The whole page from the runs, into temporary folders: every placeholder of the template is
//! filled with a number or a sentence, the figures are SVG documents, and a second pass
//! writes the same files (determinism).

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used)]

use rst_cooperative::{generate, repo_root, Paths};

fn paths(dir: &std::path::Path) -> Paths {
    Paths {
        root: repo_root(),
        work: dir.join("runs"),
        out: dir.join("docs/cooperative"),
        doc: dir.join("docs/cooperative.md"),
    }
}

#[test]
fn the_page_is_filled_from_the_runs_and_a_rerun_writes_the_same_files() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let (results, written) = generate(&paths(a.path()), 2).unwrap();
    let page = std::fs::read_to_string(a.path().join("docs/cooperative.md")).unwrap();
    for bad in ["{{", "}}", "NaN", "inf", "n/a"] {
        assert!(!page.contains(bad), "`{bad}` in the page");
    }
    // the sweep's row at the scenario's gain is the recorded cooperative run (checked by the
    // analysis, which would have failed), and K = 0 corrects nothing: on the exact-sensing
    // plants it is the sweep's largest error
    for key in ["ideal", "lag"] {
        let p = &results.plants[key];
        let k0 = p.sweep.iter().find(|r| r.gain_per_s == 0.0).unwrap();
        assert!(p
            .sweep
            .iter()
            .all(|r| r.errors.max_position_mm <= k0.errors.max_position_mm));
    }
    for f in written
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
    {
        let svg = std::fs::read_to_string(f).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f:?}"
        );
    }
    generate(&paths(b.path()), 1).unwrap();
    for rel in [
        "docs/cooperative.md",
        "docs/cooperative/results.json",
        "docs/cooperative/fig_inter_arm_error.svg",
        "docs/cooperative/fig_gain_sweep.svg",
        "docs/cooperative/fig_sensed_actual.svg",
    ] {
        let (x, y) = (
            std::fs::read(a.path().join(rel)).unwrap(),
            std::fs::read(b.path().join(rel)).unwrap(),
        );
        assert!(x == y, "{rel} differs between two passes");
    }
}
