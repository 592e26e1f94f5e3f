//! rst's control cycle timed on the chains and poses of the reference figures, and, when built
//! by `crates/rst-bench/compare-k` (cfg `rst_compare_k`), beside the `k` crate in the same
//! process: forward kinematics, the 6 x n POR Jacobian and Whitney's weighted least-norm solve
//! (a 6 x 6 factorisation). Before timing, every pose is checked: rst's rates meet the task
//! (`J qd = x_dot`), and with `k`, both sides give the same POR pose, Jacobian and joint rates
//! (asserted).
//!
//! Ids (criterion group `compare_k`):
//! - `compare_k/rst/<arm>`: [`rst_bench::WeightedCycle`] (rst-kinematics + the resolver's
//!   `Chol6`);
//! - `compare_k/k/<arm>`: the same with `k` 0.32 (`benches/support/k_side.rs`; compare-k only);
//! - `compare_k/rst_whitney/<arm>`: everything one arm's resolution does per cycle, from joint
//!   angles to joint rates: the kinematics stage (`rst_kinematics::KinematicsStage`, FK +
//!   Jacobian of the sensed state), then the whole `Resolver::step` of rst-resolve's Whitney
//!   resolver (default parameters: unity weights, damping rule, refinement, rate scaling, stop
//!   checks, diagnostics in the default `Diagnostics::Cheap` mode);
//!
//! for `<arm>` in k1607, chain7, chain14, chain30, chain100. At the end the bench prints a table
//! of the medians of this run (read back from criterion's `new/estimates.json`), the ratio
//! k / rst, and how the cost grows with the joint count: the exponent of `t = c n^p` fitted
//! over the chains (and over n = 30, 100 alone), and the line `t = a + b n`. With
//! `RST_ANCHORS=<file>`, the stdout of `../shared/tools/anchors/run.sh` taken in the same
//! session (lines `lib op n median_ns`), it adds Pinocchio's `wln` (FK + Jacobian + weighted
//! solve) and the ratios rst / Pinocchio (`arm7`, the anchors' 7-joint arm, stands beside the
//! K-1607).
//!
//! Run: `taskset -c 1 cargo bench -p rst-bench --bench compare_k` (docs/performance.md; add
//! `-- --warm-up-time 1 --measurement-time 3` for a shorter run); with `k`:
//! `taskset -c 1 cargo bench --manifest-path crates/rst-bench/compare-k/Cargo.toml`.

// Bench code: failures are bugs of the bench setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[cfg(rst_compare_k)]
#[path = "support/k_bench.rs"]
mod k_bench;
#[cfg(rst_compare_k)]
#[path = "support/k_side.rs"]
mod k_side;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rst_bench::WeightedCycle;
use rst_core::{JointCommand, JointState, TaskCommand, Tick};
use rst_kinematics::{ArmModel, JacobianSvd, Kinematics, RANK_RTOL};
use rst_resolve::{Params, Whitney};
use rst_testkit::ResolverDriver;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::SystemTime;

/// Poses per arm, cycled through by the timing loops.
const POSES: usize = 64;
/// Only poses with a Jacobian condition number below this are used (far from singular, so the
/// solves of both sides agree to rounding).
const MAX_CONDITION: f64 = 1e3;

/// Poses of `arm` away from singularities.
fn regular_poses(arm: &ArmModel) -> Vec<Vec<f64>> {
    let mut kin = Kinematics::new(arm);
    let poses: Vec<Vec<f64>> = rst_bench::poses(arm, 4 * POSES)
        .into_iter()
        .filter(|q| {
            kin.update(arm, q).expect("finite pose");
            let s = JacobianSvd::new(kin.jacobian(), RANK_RTOL).singular_values;
            s[0] < MAX_CONDITION * s[5]
        })
        .take(POSES)
        .collect();
    assert!(
        poses.len() >= POSES / 2,
        "{}: too few regular poses",
        arm.name()
    );
    poses
}

fn compare(c: &mut Criterion) {
    let started = SystemTime::now();
    let mut group = c.benchmark_group("compare_k");
    for (name, arm) in rst_bench::arms() {
        let poses = regular_poses(&arm);
        let inv_w = rst_bench::inv_weights(arm.dof());
        let xdot = rst_bench::xdot();
        let mut ours = WeightedCycle::new(&arm);

        // rst's rates meet the task at every pose that is timed.
        let mut worst_residual = 0.0f64;
        for q in &poses {
            ours.run(&arm, q, &inv_w, &xdot)
                .expect("a regular pose solves");
            let r = (ours.kinematics().jacobian() * ours.qd() - xdot).norm() / xdot.norm();
            worst_residual = worst_residual.max(r);
        }
        assert!(
            worst_residual <= 1e-9,
            "{name}: relative residual {worst_residual:e}"
        );
        #[cfg(rst_compare_k)]
        let karm = k_bench::agree(&mut ours, name, &arm, &poses, &inv_w, &xdot);

        let mut k = 0;
        group.bench_function(BenchmarkId::new("rst", name), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                ours.run(&arm, black_box(&poses[k]), &inv_w, &xdot)
                    .expect("regular pose");
                black_box(ours.qd()[0])
            })
        });
        #[cfg(rst_compare_k)]
        k_bench::bench(&mut group, name, &karm, &poses, &inv_w, &xdot, &mut k);

        let mut whitney = Whitney::new(&arm, &Params::default()).expect("default parameters");
        let states: Vec<JointState> = poses
            .iter()
            .map(|q| JointState::at_rest(nalgebra::DVector::from_column_slice(q)))
            .collect();
        let cmd = TaskCommand {
            twist_por_in_base: xdot,
            ..TaskCommand::default()
        };
        let mut out = JointCommand::zeros(arm.dof());
        let tick = Tick::new(0, 1e-3);
        // The kinematics stage (FK + Jacobian of the sensed state), then the resolver's step.
        let mut driver = ResolverDriver::new(&arm);
        group.bench_function(BenchmarkId::new("rst_whitney", name), |b| {
            b.iter(|| {
                k = (k + 1) % states.len();
                driver
                    .step(
                        &mut whitney,
                        &tick,
                        black_box(&cmd),
                        black_box(&states[k]),
                        &mut out,
                    )
                    .expect("bench step");
                black_box(out.qd[0])
            })
        });
    }
    group.finish();
    report(started);
}

/// Criterion's output directory: `$CRITERION_HOME`, `$CARGO_TARGET_DIR/criterion`, or
/// `criterion` in the target directory this bench binary was built into
/// (`<target>/<profile>/deps/compare_k-*`).
fn criterion_dir() -> Option<PathBuf> {
    if let Some(home) = std::env::var_os("CRITERION_HOME") {
        return Some(PathBuf::from(home));
    }
    if let Some(target) = std::env::var_os("CARGO_TARGET_DIR") {
        return Some(PathBuf::from(target).join("criterion"));
    }
    let exe = std::env::current_exe().ok()?;
    Some(exe.parent()?.parent()?.parent()?.join("criterion"))
}

/// The median [ns] criterion wrote for `compare_k/<function>/<arm>` in this run.
fn median_ns(dir: &std::path::Path, function: &str, arm: &str, since: SystemTime) -> Option<f64> {
    let path = dir
        .join("compare_k")
        .join(function)
        .join(arm)
        .join("new/estimates.json");
    let modified = std::fs::metadata(&path).ok()?.modified().ok()?;
    if modified < since {
        return None; // not measured in this run (filtered out)
    }
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).ok()?).ok()?;
    v["median"]["point_estimate"].as_f64()
}

/// Pinocchio's `wln` median [ns] per anchors arm (`arm7`, `7`, `14`, ...) from the file named
/// by `RST_ANCHORS` (stdout of `../shared/tools/anchors/run.sh`: `lib op n median_ns`).
fn anchors() -> Vec<(String, f64)> {
    let Some(path) = std::env::var_os("RST_ANCHORS") else {
        return Vec::new();
    };
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("RST_ANCHORS={}: {e}", PathBuf::from(&path).display()));
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            match f.as_slice() {
                ["pin", "wln", n, ns] => Some((n.to_string(), ns.parse().ok()?)),
                _ => None,
            }
        })
        .collect()
}

/// The anchors' arm that stands beside ours: `arm7` for the K-1607, `n` for `chain<n>`.
fn anchor_name(arm: &str) -> &str {
    if arm == "k1607" {
        "arm7"
    } else {
        arm.trim_start_matches("chain")
    }
}

fn report(since: SystemTime) {
    let Some(dir) = criterion_dir() else {
        println!("compare_k: criterion's output directory not found; no summary table");
        return;
    };
    let pin = anchors();
    let us = |v: Option<f64>| v.map_or("-".to_string(), |ns| format!("{:.3}", ns * 1e-3));
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => format!("{:.2}", a / b),
        _ => "-".to_string(),
    };
    println!();
    println!("compare_k, medians of this run [us] (load {})", loadavg());
    println!(
        "{:<9} {:>8} {:>8} {:>7} {:>12} {:>10} {:>8} {:>14}",
        "arm", "rst", "k", "k/rst", "rst_whitney", "Pinocchio", "rst/pin", "whitney/pin"
    );
    let mut fits: Vec<(&str, Vec<(f64, f64)>)> = vec![("rst", vec![]), ("k", vec![])];
    for (name, arm) in rst_bench::arms() {
        let ours = median_ns(&dir, "rst", name, since);
        let theirs = median_ns(&dir, "k", name, since);
        let whitney = median_ns(&dir, "rst_whitney", name, since);
        let p = pin
            .iter()
            .find(|(n, _)| n == anchor_name(name))
            .map(|(_, ns)| *ns);
        println!(
            "{:<9} {:>8} {:>8} {:>7} {:>12} {:>10} {:>8} {:>14}",
            name,
            us(ours),
            us(theirs),
            ratio(theirs, ours),
            us(whitney),
            us(p),
            ratio(ours, p),
            ratio(whitney, p)
        );
        if name.starts_with("chain") {
            let n = arm.dof() as f64;
            for (side, t) in [(0, ours), (1, theirs)] {
                if let Some(t) = t {
                    fits[side].1.push((n, t));
                }
            }
        }
    }
    if pin.is_empty() {
        println!("(no Pinocchio column: set RST_ANCHORS to the anchors' stdout of this session)");
    }
    for (side, points) in &fits {
        let ns: Vec<f64> = points.iter().map(|x| x.0).collect();
        if let Some((p, c)) = rst_bench::fit_power_law(points) {
            println!("{side}: t = {c:.1} ns * n^{p:.2} over n = {ns:?}");
        }
        let tail: Vec<(f64, f64)> = points.iter().copied().filter(|x| x.0 >= 30.0).collect();
        if let Some((p, _)) = rst_bench::fit_power_law(&tail) {
            println!("{side}: exponent {p:.2} over n = 30, 100");
        }
        if let Some((a, b)) = rst_bench::fit_linear(points) {
            println!("{side}: t = {a:.0} ns + {b:.1} ns * n (least squares)");
        }
    }
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".to_string())
}

criterion_group!(benches, compare);
criterion_main!(benches);
