//! Executive configuration: rate, length of the run, stop condition, pacing, threading.

use crate::ExecError;

/// How the executive paces cycles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Pacing {
    /// Run each cycle as soon as the previous one is done (the default).
    #[default]
    AsFastAsPossible,
    /// Start cycle `k` no earlier than its deadline on the wall clock, measure execution time and
    /// jitter, count overruns and apply `policy` to them.
    Realtime {
        /// What to do when a cycle does not finish within its period.
        policy: OverrunPolicy,
    },
}

/// What real-time pacing does when a cycle overruns, i.e. finishes after the start of the next
/// period. Pacing only decides *when* a cycle starts, never what it computes: tick indices and
/// simulation time always advance by one period per cycle, so every policy leaves the computed
/// and recorded values unchanged (`Abort` only ends the run earlier).
///
/// A scenario's `overrun_policy` spells it `Warn`, `Skip` or `Abort` (serde).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum OverrunPolicy {
    /// Keep the original schedule (cycle `k` is due at `t0 + k * dt`); a late cycle is followed
    /// at once by the next one, without waiting, until the run is back on schedule. Each overrun
    /// is logged with `tracing::warn!` and counted.
    #[default]
    Warn,
    /// Drop the missed deadlines: after a late cycle, the next one starts at the first deadline
    /// of the schedule still in the future, so the run never bursts to catch up; wall time then
    /// runs ahead of simulation time by the skipped periods (counted in
    /// [`TimingReport::skipped_periods`](crate::TimingReport::skipped_periods)). Overruns are
    /// counted, not logged one by one.
    Skip,
    /// End the run with [`ExecError::Overrun`] after the first late cycle (that cycle is
    /// complete and recorded).
    Abort,
}

/// How module stages are mapped to threads.
///
/// Serde spells it `PerStage` or `Single`; with the cargo feature `clap`, the command line's
/// `--threads` spells it `per-stage` or `single`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
pub enum Threads {
    /// One thread per module instance plus one for the sink (STYLE §2): stages exchange
    /// tick-stamped messages over `crossbeam_channel::bounded(1)` with blocking send and receive.
    /// Arms run in parallel; each thread hand-off costs microseconds.
    #[default]
    #[cfg_attr(
        feature = "clap",
        value(
            help = "One thread per module and one for the recorder, over bounded channels (STYLE §2)"
        )
    )]
    PerStage,
    /// Every module and the sink on the calling thread, in the fixed order arm by arm: command
    /// source, resolver, plant; then the sink. Same semantics and bit-identical results as
    /// `PerStage`, without hand-offs: the fast path for long batch runs.
    #[cfg_attr(
        feature = "clap",
        value(help = "Everything on one thread, same order and bit-identical results")
    )]
    Single,
}

/// Configuration of one run.
#[derive(Clone, Debug)]
pub struct ExecConfig {
    /// Control rate \[Hz\]; the period is `1 / rate_hz` s. The scenario layer defaults it to the
    /// paper's 12.5 Hz.
    pub rate_hz: f64,
    /// Ticks to run at most (ticks `0..max_ticks`); see [`ExecConfig::ticks_for_duration`].
    pub max_ticks: u64,
    /// Stop after the first tick at which every arm's command status is terminal
    /// (arrived or stalled).
    pub stop_when_all_terminal: bool,
    /// Pacing mode.
    pub pacing: Pacing,
    /// Thread mapping.
    pub threads: Threads,
    /// For allocation tests: a function returning the number of allocations the *calling
    /// thread* has made so far (e.g. `rst_testkit::alloc::allocations`). When set, every stage
    /// reads it after its first tick and after its last one, and the run report lists the
    /// difference per stage in [`RunReport::allocations`](crate::RunReport::allocations).
    pub alloc_probe: Option<fn() -> u64>,
    /// Time module calls (and, when not paced in real time, whole cycles) every
    /// `timing_stride_ticks`-th tick only: 1 (the default) times every tick. A clock read costs
    /// tens of nanoseconds, which is most of the executive's own cost per cycle in
    /// `Threads::Single`; long batch runs can sample instead. Real-time pacing always times
    /// every cycle (it needs each one for the deadline).
    pub timing_stride_ticks: u32,
}

impl ExecConfig {
    /// A configuration at `rate_hz` for `max_ticks` ticks, as fast as possible, one thread per
    /// stage, no early stop.
    pub fn new(rate_hz: f64, max_ticks: u64) -> Self {
        Self {
            rate_hz,
            max_ticks,
            stop_when_all_terminal: false,
            pacing: Pacing::AsFastAsPossible,
            threads: Threads::PerStage,
            alloc_probe: None,
            timing_stride_ticks: 1,
        }
    }

    /// The number of ticks that cover `[0, duration_s)` at `rate_hz`: `duration_s * rate_hz`
    /// rounded up, where a product within 1e-9 (relative) of an integer counts as that integer.
    /// 4 s at 12.5 Hz is 50 ticks (t = 0 to 3.92 s; the last plant step ends at 4 s).
    pub fn ticks_for_duration(rate_hz: f64, duration_s: f64) -> Result<u64, ExecError> {
        check_rate(rate_hz)?;
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(ExecError::Config {
                field: "duration_s".into(),
                reason: format!(
                    "must be a positive number of seconds, got {}",
                    rst_core::fmt::short(duration_s)
                ),
            });
        }
        let x = duration_s * rate_hz;
        let nearest = x.round();
        let ticks = if (x - nearest).abs() <= 1e-9 * x.max(1.0) {
            nearest
        } else {
            x.ceil()
        };
        if ticks > u64::MAX as f64 / 2.0 {
            return Err(ExecError::Config {
                field: "duration_s".into(),
                reason: format!(
                    "{} s at {} Hz is too many ticks",
                    rst_core::fmt::short(duration_s),
                    rst_core::fmt::short(rate_hz)
                ),
            });
        }
        Ok((ticks as u64).max(1))
    }

    /// A configuration for `duration_s` seconds at `rate_hz` (see
    /// [`ticks_for_duration`](Self::ticks_for_duration)).
    pub fn for_duration(rate_hz: f64, duration_s: f64) -> Result<Self, ExecError> {
        Ok(Self::new(
            rate_hz,
            Self::ticks_for_duration(rate_hz, duration_s)?,
        ))
    }

    /// The control period \[s\].
    pub fn dt_s(&self) -> f64 {
        1.0 / self.rate_hz
    }

    /// Check the fields.
    pub fn validate(&self) -> Result<(), ExecError> {
        check_rate(self.rate_hz)?;
        if self.timing_stride_ticks == 0 {
            return Err(ExecError::Config {
                field: "timing_stride_ticks".into(),
                reason: "must be at least 1".into(),
            });
        }
        if self.max_ticks == 0 {
            return Err(ExecError::Config {
                field: "max_ticks".into(),
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// The fastest cycle rate the executive runs \[Hz\]: a period of 1 us. Log times are whole
/// nanoseconds, so a shorter period would be represented only roughly.
pub const MAX_RATE_HZ: f64 = 1e6;

/// The slowest cycle rate the executive runs \[Hz\]: a period of 1000 s.
pub const MIN_RATE_HZ: f64 = 1e-3;

fn check_rate(rate_hz: f64) -> Result<(), ExecError> {
    if (MIN_RATE_HZ..=MAX_RATE_HZ).contains(&rate_hz) {
        Ok(())
    } else {
        Err(ExecError::Config {
            field: "rate_hz".into(),
            reason: format!(
                "must be a rate from {MIN_RATE_HZ} Hz (a period of 1000 s) to {MAX_RATE_HZ:e} Hz \
                 (1 us), got {}",
                rst_core::fmt::short(rate_hz)
            ),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duration_maps_to_ticks_covering_it() {
        assert_eq!(ExecConfig::ticks_for_duration(12.5, 4.0).unwrap(), 50);
        assert_eq!(ExecConfig::ticks_for_duration(1000.0, 0.001).unwrap(), 1);
        assert_eq!(ExecConfig::ticks_for_duration(1000.0, 0.0015).unwrap(), 2);
        // 0.1 * 30 is 3.0000000000000004 in binary: still 3 ticks.
        assert_eq!(ExecConfig::ticks_for_duration(30.0, 0.1).unwrap(), 3);
    }

    #[test]
    fn bad_rate_and_duration_are_config_errors() {
        for rate in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-320] {
            let e = ExecConfig::new(rate, 10).validate().unwrap_err();
            assert!(
                matches!(e, ExecError::Config { ref field, .. } if field == "rate_hz"),
                "{e}"
            );
        }
        for d in [0.0, -2.0, f64::NAN] {
            let e = ExecConfig::ticks_for_duration(12.5, d).unwrap_err();
            assert!(matches!(e, ExecError::Config { ref field, .. } if field == "duration_s"));
        }
        assert!(ExecConfig::new(12.5, 0).validate().is_err());
    }
}
