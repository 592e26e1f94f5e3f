//! Cycle pacing on the wall clock, overrun detection and cycle timing, shared by both drivers.

use crate::report::Histogram;
use crate::{ExecConfig, ExecError, OverrunPolicy, Pacing, TimingReport};
use std::time::{Duration, Instant};

/// Cycle pacing and cycle timing, shared by both drivers.
pub(crate) struct Pacer {
    pacing: Pacing,
    dt_ns: u64,
    period_s: f64,
    t0: Option<Instant>,
    /// Index of the schedule slot the current cycle was released in.
    slot: u64,
    last_end: Option<Instant>,
    stride: u64,
    pub(crate) cycle: Histogram,
    pub(crate) jitter: Histogram,
    pub(crate) overruns: u64,
    pub(crate) skipped: u64,
}

impl Pacer {
    pub(crate) fn new(config: &ExecConfig) -> Self {
        let period_s = config.dt_s();
        Self {
            pacing: config.pacing,
            dt_ns: ((period_s * 1e9).round() as u64).max(1),
            period_s,
            t0: None,
            slot: 0,
            last_end: None,
            stride: u64::from(config.timing_stride_ticks.max(1)),
            cycle: Histogram::new(),
            jitter: Histogram::new(),
            overruns: 0,
            skipped: 0,
        }
    }

    fn deadline(&self, t0: Instant, slot: u64) -> Instant {
        t0 + Duration::from_nanos(slot.saturating_mul(self.dt_ns))
    }

    /// True when module calls of `tick` are timed (see `ExecConfig::timing_stride_ticks`).
    #[inline]
    pub(crate) fn timed(&self, tick: u64) -> bool {
        tick % self.stride == 0
    }

    /// Wait for the current slot's deadline (real-time) and return the release instant, or
    /// `None` for an unpaced cycle that is not timed.
    pub(crate) fn begin(&mut self, tick: u64) -> Option<Instant> {
        let Some(t0) = self.t0 else {
            let now = Instant::now();
            self.t0 = Some(now);
            if matches!(self.pacing, Pacing::Realtime { .. }) {
                self.jitter.record(Duration::ZERO);
            }
            return Some(now);
        };
        Some(match self.pacing {
            Pacing::AsFastAsPossible if !self.timed(tick) => return None,
            Pacing::AsFastAsPossible => Instant::now(),
            Pacing::Realtime { .. } => {
                let deadline = self.deadline(t0, self.slot);
                let now = Instant::now();
                if now < deadline {
                    std::thread::sleep(deadline - now);
                }
                let release = Instant::now();
                self.jitter
                    .record(release.saturating_duration_since(deadline));
                release
            }
        })
    }

    /// The tick loop has ended: mark the end of the wall-clock span.
    pub(crate) fn finish(&mut self) {
        if self.t0.is_some() {
            self.last_end = Some(Instant::now());
        }
    }

    /// The cycle of `tick`, released at `release`, is complete: time it, detect an overrun and
    /// apply the policy (choosing the next slot).
    pub(crate) fn end(&mut self, tick: u64, release: Option<Instant>) -> Result<(), ExecError> {
        let Some(release) = release else {
            return Ok(());
        };
        let done = Instant::now();
        let exec = done.saturating_duration_since(release);
        self.cycle.record(exec);
        self.last_end = Some(done);
        let (Pacing::Realtime { policy }, Some(t0)) = (self.pacing, self.t0) else {
            return Ok(());
        };
        let next = self.slot + 1;
        if done <= self.deadline(t0, next) {
            self.slot = next;
            return Ok(());
        }
        self.overruns += 1;
        match policy {
            OverrunPolicy::Warn => {
                if self.overruns <= 10 || self.overruns % 1000 == 0 {
                    tracing::warn!(
                        tick,
                        exec_s = exec.as_secs_f64(),
                        period_s = self.period_s,
                        overruns = self.overruns,
                        "cycle overran its deadline"
                    );
                }
                self.slot = next;
            }
            OverrunPolicy::Skip => {
                let elapsed = done.saturating_duration_since(t0).as_nanos();
                let first_future = u64::try_from(elapsed.div_ceil(u128::from(self.dt_ns)))
                    .unwrap_or(u64::MAX)
                    .max(next);
                self.skipped += first_future - next;
                self.slot = first_future;
            }
            OverrunPolicy::Abort => {
                self.slot = next;
                return Err(ExecError::Overrun {
                    tick,
                    exec_s: exec.as_secs_f64(),
                    period_s: self.period_s,
                });
            }
        }
        Ok(())
    }

    /// Fill the cycle part of a timing report.
    pub(crate) fn fill(&self, timing: &mut TimingReport, completed: u64) {
        timing.cycle = self.cycle.stats();
        if matches!(self.pacing, Pacing::Realtime { .. }) {
            timing.start_jitter = Some(self.jitter.stats());
        }
        timing.overruns = self.overruns;
        timing.skipped_periods = self.skipped;
        if let (Some(t0), Some(end)) = (self.t0, self.last_end) {
            timing.wall_s = end.saturating_duration_since(t0).as_secs_f64();
            if timing.wall_s > 0.0 {
                timing.cycles_per_s = completed as f64 / timing.wall_s;
            }
        }
    }
}
