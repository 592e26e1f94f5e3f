//! A recorded run's resident memory does not grow with its duration: the recording streams to
//! disk chunk by chunk. The dual-arm scenario (scenarios/dual_arm.ron, at 1 kHz and for a
//! fixed number of ticks) runs in-process through the pipeline of `rst-sim` (its modules, the
//! executive, the run sink with the MCAP recorder writing a temporary file) for 16 s of sim
//! time, sampling the resident set every second; from the second second to the end the peak
//! resident set (`VmHWM`) may grow by the recorder's summary indexes and allocator slack only,
//! not by the recorded data. A final check shows that the measurement sees growth.
//!
//! One test function, alone in this binary: the resident set is the process's.

// Test code: failures are bugs of the setup.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use rst_bench::resident_memory_kib;
use rst_core::{ArmCycle, Tick};
use rst_exec::{CycleSink, ExecConfig, Executive, RunInfo, RunReport, SinkError};
use rst_record::McapRecorder;
use rst_scenario::Scenario;
use rst_sim::run::{self, RunSink, WriteSeek};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

const RATE_HZ: f64 = 1000.0;
/// Cycles between two samples of the resident set (1 s of sim time, one chunk).
const SAMPLE_EVERY: u64 = 1000;

/// The run's own sink, sampling `(tick, VmRSS, VmHWM)` every [`SAMPLE_EVERY`] cycles.
struct Sampling {
    inner: RunSink,
    samples: Vec<(u64, u64, u64)>,
}

impl CycleSink for Sampling {
    fn start(&mut self, info: &RunInfo) -> Result<(), SinkError> {
        self.inner.start(info)
    }
    fn cycle(&mut self, tick: &Tick, arms: &[ArmCycle]) -> Result<(), SinkError> {
        self.inner.cycle(tick, arms)?;
        if (tick.index + 1) % SAMPLE_EVERY == 0 {
            let (rss, hwm) = resident_memory_kib().unwrap();
            self.samples.push((tick.index + 1, rss, hwm));
        }
        Ok(())
    }
    fn finish(&mut self, report: &RunReport) -> Result<(), SinkError> {
        self.inner.finish(report)
    }
}

/// Run `ticks` cycles recording into `out`: the samples and the file's size.
fn run(s: &Scenario, ticks: u64, out: &Path) -> (Vec<(u64, u64, u64)>, u64) {
    let arms = run::build_arms(s).unwrap();
    let exec = Executive::new(ExecConfig::new(RATE_HZ, ticks), arms).unwrap();
    let file: Box<dyn WriteSeek> = Box::new(BufWriter::new(File::create(out).unwrap()));
    let recorder =
        McapRecorder::new(file, &run::recorder_setup(s), &run::recorder_options(s)).unwrap();
    let mut sink = Sampling {
        inner: RunSink::new(s, Some(recorder), Some(out.to_path_buf())),
        samples: Vec::with_capacity((ticks / SAMPLE_EVERY) as usize),
    };
    exec.run(&mut sink).unwrap();
    assert_eq!(sink.inner.record_report.as_ref().unwrap().ticks, ticks);
    (sink.samples, std::fs::metadata(out).unwrap().len())
}

#[test]
fn resident_memory_does_not_grow_with_the_run_length() {
    if resident_memory_kib().is_none() {
        eprintln!("no /proc/self/status here: nothing to measure");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let s = rst_bench::dual_arm_1khz();
    // warm-up: sizes the allocator's pools and every reused buffer
    run(&s, 2_000, &dir.path().join("warmup.mcap"));
    let ticks = 16_000;
    let (samples, bytes) = run(&s, ticks, &dir.path().join("run.mcap"));
    for (tick, rss, hwm) in &samples {
        println!("after {tick:>6} cycles: VmRSS {rss} KiB, VmHWM {hwm} KiB");
    }
    // after 2 s of sim time (two chunks written) against the end of the run, 8 times longer:
    // the recorded data (about 13 kB per cycle before compression, `bytes` written) streamed
    // to disk; what stays is the summary indexes (bytes per chunk) and allocator slack
    let early = samples[1];
    let last = samples[samples.len() - 1];
    let growth_kib = last.2.saturating_sub(early.2);
    println!(
        "{bytes} bytes written; peak resident set {} KiB after {} cycles, {} KiB after {}: \
         growth {growth_kib} KiB",
        early.2, early.0, last.2, last.0
    );
    assert!(
        bytes > 10_000_000,
        "the run wrote too little: {bytes} bytes"
    );
    let allowed_kib = 256;
    assert!(
        growth_kib <= allowed_kib,
        "the peak resident set grew by {growth_kib} KiB (allowed {allowed_kib}) from cycle {} \
         to cycle {} while {} KiB were written",
        early.0,
        last.0,
        bytes / 1024
    );

    // The measurement sees growth: 32 MiB held and touched raise the peak by about as much.
    let held: Vec<u8> = vec![1u8; 32 << 20];
    let touched: u64 = held.iter().step_by(4096).map(|b| u64::from(*b)).sum();
    let (_, hwm_held) = resident_memory_kib().unwrap();
    assert!(touched > 0);
    assert!(
        hwm_held >= last.2 + 30 * 1024,
        "32 MiB held raised the peak only from {} to {hwm_held} KiB",
        last.2
    );
    drop(held);
}
