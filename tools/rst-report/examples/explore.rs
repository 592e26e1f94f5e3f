//! How much do Runs 1 to 4 differ, and do the paper's claims c, d and f hold, for other
//! initial poses and maneuvers? Runs Runs 1 to 4 for `N` pseudo-random starts (fixed seed) and
//! POR moves of 0.6 m in a random world direction (with the rotation of claim h), and prints,
//! per candidate that is admissible (every run arrives, no stop contact, no rate scaling, every
//! joint at least 10 deg from its stops, the self-motion on the pitch joints at least 0.05 at
//! q0), how far Runs 2 to 4 are from Run 1 and whether claims c, d (first part) and f's rule
//! hold. The selection criterion is fixed before looking: the runs must differ (smallest RMS
//! joint difference of Runs 2 to 4 from Run 1), not agree with the paper.
//!
//! `cargo run --release -p rst-report --example explore -- [N] [WORK_DIR]`

use rst_report::claims::{self, rule_row};
use rst_report::jobs::{run_all, Edit, RunSpec};
use rst_report::metrics;
use rst_report::specs::{self, CLAIM_H_ROTATION_DEG, PERFORM_THRESHOLD};

/// xorshift64*: a small deterministic generator (no seeding from the clock).
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        lo + (hi - lo) * (x as f64 / (1u64 << 53) as f64)
    }
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(60), |s| s.parse())?;
    let work = std::path::PathBuf::from(args.get(2).map_or("runs/explore", String::as_str));
    let root = rst_report::repo_root();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rng = Rng(0x5eed_1607);
    let weights = [
        None,
        Some(vec![1.0, 1.0, 1.0, 1.0, 1.0, 100.0, 1.0]),
        Some(vec![1.0, 100.0, 1.0, 1.0, 1.0, 100.0, 1.0]),
    ];
    let mut specs = Vec::new();
    let mut candidates = Vec::new();
    for c in 0..n {
        let q0 = vec![
            rng.uniform(-150.0, 150.0),
            rng.uniform(0.0, 120.0),
            rng.uniform(-150.0, 150.0),
            rng.uniform(-165.0, -25.0),
            rng.uniform(-150.0, 150.0),
            rng.uniform(-165.0, -25.0),
            rng.uniform(-150.0, 150.0),
        ]
        .into_iter()
        .map(|x: f64| x.round())
        .collect::<Vec<f64>>();
        let (u, v) = (
            rng.uniform(-1.0, 1.0),
            rng.uniform(0.0, std::f64::consts::TAU),
        );
        let s = (1.0 - u * u).sqrt();
        let d = (0.6 * s * v.cos(), 0.6 * s * v.sin(), 0.6 * u);
        let d = (
            (d.0 * 100.0).round() / 100.0,
            (d.1 * 100.0).round() / 100.0,
            (d.2 * 100.0).round() / 100.0,
        );
        let common = vec![
            Edit::InitialJoints(q0.clone()),
            Edit::Displacement(d),
            Edit::Rotation(CLAIM_H_ROTATION_DEG),
        ];
        for (k, w) in weights.iter().enumerate() {
            let mut edits = common.clone();
            if let Some(w) = w {
                edits.push(Edit::Weights(rst_resolve::Weighting::Constant(w.clone())));
            }
            specs.push(RunSpec::variant(
                &format!("c{c:03}_run{}", k + 1),
                root.join(specs::PAPER_RUNS[0].1),
                edits,
            ));
        }
        let mut edits = common.clone();
        edits.push(Edit::Weights(rst_resolve::Weighting::Dynamic {
            max_ratio: 100.0,
        }));
        specs.push(RunSpec::variant(
            &format!("c{c:03}_run4"),
            root.join(specs::PAPER_RUNS[0].1),
            edits,
        ));
        candidates.push((q0, d));
    }
    // Candidates whose runs fail (do not arrive, module error) are dropped one by one.
    let mut rows = Vec::new();
    let (mut rejected_fail, mut rejected_limits) = (0, 0);
    for (c, (q0, d)) in candidates.iter().enumerate() {
        let chunk = &specs[4 * c..4 * c + 4];
        let Ok(done) = run_all(chunk, &work, threads) else {
            rejected_fail += 1;
            continue;
        };
        let data: Vec<rst_report::data::RunData> = done
            .iter()
            .map(|f| rst_report::data::RunData::read(&f.mcap, &["arm1".to_string()]))
            .collect::<anyhow::Result<_>>()?;
        let model = &done[0].scenario.arms[0].arm.model;
        let arms: Vec<_> = data.iter().map(|d| &d.arms[0]).collect();
        let mut margin = f64::INFINITY;
        for a in &arms {
            for q in &a.q {
                for (x, j) in q.iter().zip(model.joints()) {
                    margin = margin.min((x - j.low_rad).min(j.high_rad - x));
                }
            }
        }
        let stops: u64 = done
            .iter()
            .map(|f| f.summary.arms[0].hit_stop.iter().sum::<u64>())
            .sum();
        let scaled: usize = arms
            .iter()
            .map(|a| a.rate_scale.iter().filter(|&&s| s < 1.0).count())
            .sum();
        let share = claims::pitch_share(&claims::null_at(model, &arms[0].q[0])?);
        if stops > 0 || scaled > 0 || margin.to_degrees() < 10.0 || share < 0.05 {
            rejected_limits += 1;
            continue;
        }
        let rms: Vec<f64> = (1..4)
            .map(|k| metrics::rms_difference(&arms[k].q, &arms[0].q).to_degrees())
            .collect();
        let travel: Vec<Vec<f64>> = arms.iter().map(|a| metrics::travel(&a.q)).collect();
        let ratio = |k: usize, j: usize| travel[k][j] / travel[0][j];
        let c_holds =
            ratio(1, 5) < 0.5 && (0..7).filter(|&j| j != 5 && ratio(1, j) > 1.0).count() >= 4;
        let d1_holds = ratio(2, 1) < 1.0 && ratio(2, 5) < 1.0;
        let a4 = arms[3];
        let q15 = metrics::interpolate(&a4.t_s, &a4.q, 15.0)
            .unwrap_or_else(|| a4.q.last().cloned().unwrap_or_default());
        let dev: Vec<f64> = model
            .joints()
            .iter()
            .zip(&q15)
            .map(|(j, q)| 100.0 * rst_resolve::weighting::percent_deviation(j, *q))
            .collect();
        let perform: Vec<String> = (0..7)
            .map(|j| {
                let r = ratio(3, j);
                if r < 1.0 - PERFORM_THRESHOLD {
                    "+"
                } else if r > 1.0 + PERFORM_THRESHOLD {
                    "-"
                } else {
                    "0"
                }
                .to_string()
            })
            .collect();
        let rule = rule_row(&dev);
        let f_agree = perform.iter().zip(&rule).filter(|(a, b)| a == b).count();
        let path = (1..4)
            .map(|k| metrics::path_hausdorff(&arms[k].por_position, &arms[0].por_position) * 1e3)
            .fold(0.0, f64::max);
        rows.push((
            rms.iter().copied().fold(f64::INFINITY, f64::min),
            c,
            q0.clone(),
            *d,
            rms,
            c_holds,
            d1_holds,
            f_agree,
            perform.concat(),
            path,
            *a4.t_s.last().unwrap_or(&0.0),
        ));
    }
    rows.sort_by(|a, b| b.0.total_cmp(&a.0));
    println!(
        "{} candidates: {} admissible, {} failed (not arrived / error), {} at limits",
        n,
        rows.len(),
        rejected_fail,
        rejected_limits
    );
    let m = rows.len().max(1) as f64;
    println!(
        "claim c holds on {:.0} %, claim d (j2 and j6 both slowed) on {:.0} %, claim f rule agreement {:.1} of 7 joints on average",
        100.0 * rows.iter().filter(|r| r.5).count() as f64 / m,
        100.0 * rows.iter().filter(|r| r.6).count() as f64 / m,
        rows.iter().map(|r| r.7 as f64).sum::<f64>() / m
    );
    println!("cand  min_rms  rms(run2,run3,run4) deg      c  d1 f_rule perform  path_mm  end_s  q0_deg  displacement_m");
    for r in rows.iter().take(25) {
        println!(
            "c{:03} {:7.2}  ({:5.2}, {:5.2}, {:5.2})  {:>5} {:>5} {:>2}  {}  {:6.3} {:6.2}  {:?}  {:?}",
            r.1, r.0, r.4[0], r.4[1], r.4[2], r.5, r.6, r.7, r.8, r.9, r.10, r.2, r.3
        );
    }
    Ok(())
}
