//! Record two K-1607 arms in a smooth joint-space motion (no executive): 10 s at the paper's
//! 12.5 Hz by default, side by side 1.2 m apart, to check the file in Foxglove.
//!
//!     cargo run -p rst-record --example demo -- [OUT.mcap] [--rate HZ] [--seconds S] [--arms N]
//!         [--zstd-level L]
//!
//! Prints the file size and MCAP bytes per cycle.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rst_core::{ArmCycle, Tick};
use rst_record::testing::SineMotion;
use rst_record::{McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut out = "runs/demo.mcap".to_string();
    let (mut rate_hz, mut seconds, mut arms) = (12.5f64, 10.0f64, 2usize);
    let mut options = RecorderOptions::default();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rate" => rate_hz = args.next().ok_or("--rate needs a value")?.parse()?,
            "--seconds" => seconds = args.next().ok_or("--seconds needs a value")?.parse()?,
            "--arms" => arms = args.next().ok_or("--arms needs a value")?.parse()?,
            "--zstd-level" => {
                options.zstd_level = args.next().ok_or("--zstd-level needs a value")?.parse()?
            }
            _ => out = a,
        }
    }
    if let Some(dir) = std::path::Path::new(&out).parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)?;
        }
    }
    let model = rst_testkit::k1607();
    let ids = ["arm1", "arm2", "arm3", "arm4"];
    let setup_arms: Vec<PlacedArm> = (0..arms.min(ids.len()))
        .map(|i| PlacedArm {
            id: ids[i].to_string(),
            model: model.clone(),
            world_from_base: Isometry3::from_parts(
                Translation3::new(0.0, 0.6 - 1.2 * i as f64, 0.0),
                UnitQuaternion::identity(),
            ),
        })
        .collect();
    let mut setup = RecorderSetup::new("demo_sine", rate_hz, setup_arms);
    setup.scenario_text = "// demo: sine joint motion, no scenario file\n".to_string();
    setup.parameters_si = format!("{{\"rate_hz\": {rate_hz}, \"duration_s\": {seconds}}}");
    let mut motion = SineMotion::for_setup(&setup, &rst_testkit::k1607_center_q(), 0.6, seconds);
    let mut cycles: Vec<ArmCycle> = setup.arms.iter().map(|_| ArmCycle::zeros(7)).collect();
    let mut rec = McapRecorder::create(&out, &setup, &options)?;
    let started = std::time::Instant::now();
    let ticks = (seconds * rate_hz).round() as u64 + 1;
    for k in 0..ticks {
        let tick = Tick::new(k, 1.0 / rate_hz);
        motion.fill(&tick, &mut cycles);
        rec.record(&tick, &cycles)?;
    }
    let done = rec.finish(&serde_json::json!({"ticks": ticks, "demo": true}))?;
    drop(done.writer);
    // wall time of the example itself (printed, never recorded), includes the sine motion's SVDs
    let elapsed = started.elapsed();
    let size = std::fs::metadata(&out)?.len();
    println!(
        "{out}: {ticks} cycles, {} arm(s), {} messages, {} chunks, {size} bytes, {:.0} bytes per \
         cycle, {:.1} us per cycle (motion + recording)",
        setup.arms.len(),
        done.report.messages,
        done.report.chunks,
        size as f64 / ticks as f64,
        elapsed.as_secs_f64() * 1e6 / ticks as f64
    );
    Ok(())
}
