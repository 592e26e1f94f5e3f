//! Shared fixtures: K-1607 arms in sine motion, recorded into memory.
#![allow(dead_code)]
// fixtures of the tests, outside #[test] functions
#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rst_core::{ArmCycle, Tick};
use rst_record::testing::{SharedWriter, SineMotion};
use rst_record::{McapRecorder, PlacedArm, RecorderOptions, RecorderSetup};
use std::io::Cursor;

pub const RATE_HZ: f64 = 12.5;

pub fn base(y: f64, yaw: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, y, 0.0),
        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
    )
}

pub fn setup(arms: usize, rate_hz: f64) -> RecorderSetup {
    let model = rst_testkit::k1607();
    let arms = (0..arms)
        .map(|i| PlacedArm {
            id: ["left", "right", "third"][i].to_string(),
            model: model.clone(),
            world_from_base: base(0.6 - 1.2 * i as f64, 0.1 * i as f64),
        })
        .collect();
    let mut s = RecorderSetup::new("test_run", rate_hz, arms);
    s.scenario_file = "scenarios/test.ron".into();
    s.scenario_text = "(name: \"test_run\")\n".into();
    s.parameters_si = "{\n  \"rate_hz\": 12.5\n}".into();
    s.seed = 7;
    s
}

pub fn motion(setup: &RecorderSetup, duration_s: f64) -> SineMotion {
    SineMotion::for_setup(setup, &rst_testkit::k1607_center_q(), 0.4, duration_s)
}

pub fn cycles(setup: &RecorderSetup) -> Vec<ArmCycle> {
    setup
        .arms
        .iter()
        .map(|a| ArmCycle::zeros(a.model.dof()))
        .collect()
}

/// Record `ticks` cycles of the sine motion and finish; the file's bytes.
pub fn record(setup: &RecorderSetup, ticks: u64, options: &RecorderOptions) -> Vec<u8> {
    let mut m = motion(setup, ticks as f64 / setup.rate_hz);
    let mut c = cycles(setup);
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), setup, options).unwrap();
    for k in 0..ticks {
        let tick = Tick::new(k, 1.0 / setup.rate_hz);
        m.fill(&tick, &mut c);
        rec.record(&tick, &c).unwrap();
    }
    rec.finish(&serde_json::json!({"ticks": ticks, "arrived": true}))
        .unwrap()
        .writer
        .into_inner()
}

/// Record `ticks` cycles into a shared writer and finish; the first error stops it (the
/// recorder is then dropped, which tries to close the file).
pub fn record_shared(
    setup: &RecorderSetup,
    ticks: u64,
    out: SharedWriter,
) -> Result<(), rst_record::RecordError> {
    let mut m = motion(setup, ticks as f64 / setup.rate_hz);
    let mut c = cycles(setup);
    let mut rec = McapRecorder::new(out, setup, &RecorderOptions::default())?;
    for k in 0..ticks {
        let tick = Tick::new(k, 1.0 / setup.rate_hz);
        m.fill(&tick, &mut c);
        rec.record(&tick, &c)?;
    }
    rec.finish(&serde_json::json!({"ticks": ticks, "arrived": true}))?;
    Ok(())
}
