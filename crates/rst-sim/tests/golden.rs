//! Golden recordings: every bundled scenario (`scenarios/*.ron`), run by the `rst-sim` binary
//! and read back through `rst-record`'s reader, gives the same per-cycle values on every
//! recorded topic as the snapshot taken before a refactor (issue 12, acceptance 1).
//!
//! Each topic is reduced to its message count and a 64-bit FNV-1a digest over every message's
//! log time and decoded payload, printed as canonical JSON (keys sorted, floats in shortest
//! round-trip form, so a digest is over the exact bits of every value). The digest is over
//! decoded values, not over file bytes: a change of encoding or compression that keeps every
//! value keeps the digest, a change of any value in any bit moves it. The run summary the file
//! carries is digested too.
//!
//! The snapshots are of the test build (the dev profile): float results of the dev and the
//! release profile may differ in the last bit (`docs/performance.md`), so a release run is
//! checked by comparing MCAP files (see `docs/architecture.md`).

// Test code (clippy's allow-unwrap-in-tests covers only #[test] functions).
#![allow(clippy::unwrap_used)]

use crate::run_support;

use run_support::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// Per topic: message count and digest; then the run summary's digest.
fn digest_file(bytes: &[u8]) -> String {
    let mut topics: BTreeMap<String, (u64, Fnv)> = BTreeMap::new();
    for m in rst_record::read::messages(bytes).unwrap() {
        let m = m.unwrap();
        let (count, h) = topics.entry(m.topic.clone()).or_insert((0, Fnv::new()));
        *count += 1;
        h.write(&m.log_time.to_le_bytes());
        h.write(serde_json::to_string(&m.value).unwrap().as_bytes());
    }
    let mut out = String::new();
    for (topic, (count, h)) in &topics {
        writeln!(out, "{topic} {count} {:016x}", h.0).unwrap();
    }
    let summary = rst_record::read::run_summary(bytes)
        .unwrap()
        .expect("a run summary in the file");
    let mut h = Fnv::new();
    h.write(serde_json::to_string(&summary).unwrap().as_bytes());
    writeln!(out, "summary {:016x}", h.0).unwrap();
    out
}

/// The bundled scenarios (top level of `scenarios/`; arm models live in `scenarios/arms/`).
fn scenarios() -> Vec<String> {
    let dir = rst_testkit::workspace_root().join("scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .map(|p| p.file_stem().unwrap().to_str().unwrap().to_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn every_bundled_scenario_records_its_golden_values() {
    let names = scenarios();
    assert!(names.len() >= 7, "bundled scenarios: {names:?}");
    let dir = tempdir();
    for name in names {
        // a scenario of the `Qp` resolver runs only in a build with its solver (feature `qp`)
        if name == "hard_limits_qp" && !cfg!(feature = "qp") {
            continue;
        }
        let out = dir.path().join(format!("{name}.mcap"));
        let scenario = format!("scenarios/{name}.ron");
        let run = rst_sim(&[&scenario, "-o", arg(&out), "--quiet"]);
        assert!(
            matches!(run.code, Some(0) | Some(3)),
            "{name}: exit {:?}\n{}",
            run.code,
            run.stderr
        );
        let bytes = std::fs::read(&out).unwrap();
        insta::assert_snapshot!(name.clone(), digest_file(&bytes));
    }
}
