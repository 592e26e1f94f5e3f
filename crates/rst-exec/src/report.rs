//! The run report: what ran, why it ended, per-arm outcome, and timing statistics.
//!
//! Everything except [`RunReport::timing`] and [`RunReport::allocations`] is a deterministic
//! function of the scenario (for a run that ends by itself; a cancel or an overrun abort happen
//! at a wall-clock moment). Timing is measured on the wall clock and differs from run to run: a
//! recorder that must write byte-identical files must not write it.

use crate::ExecError;
use rst_core::{CommandStatus, PlantOutput};
use std::fmt;
use std::time::Duration;

/// The role of a module in an arm, or of a node of several arms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    /// A `StateKinematics`: the POR pose and Jacobian of the sensed state.
    Kinematics,
    /// A `CommandSource` (MCAP topics `/<arm>/command/...`).
    Command,
    /// A `Resolver`.
    Resolver,
    /// A `Plant`.
    Plant,
    /// A `Coordinator`: one node for several arms, in place of their command sources (node id
    /// `"coordinator"`, no arm).
    Coordinator,
    /// A node of another kind (for example a coordinator of several arms).
    Node,
}

impl Role {
    /// The three swappable modules of an arm, in cycle order (the kinematics stage is not
    /// chosen by the scenario).
    pub const ALL: [Role; 3] = [Role::Command, Role::Resolver, Role::Plant];

    /// Stable lowercase name, as in module ids `"<arm>/<role>"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Kinematics => "kinematics",
            Self::Command => "command",
            Self::Resolver => "resolver",
            Self::Plant => "plant",
            Self::Coordinator => "coordinator",
            Self::Node => "node",
        }
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Why a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum EndReason {
    /// All `max_ticks` ticks ran.
    TicksDone,
    /// Every arm's command status was terminal (arrived or stalled) after the last tick.
    AllTerminal,
    /// The cancel flag was set.
    Cancelled,
    /// A real-time cycle overran with the `Abort` policy.
    Overrun,
    /// A module or the sink failed; `message` is the error's text (the error itself is what
    /// [`Executive::run`](crate::Executive::run) returns).
    Failed {
        /// The error message, e.g. `left/resolver failed at tick 12: ...`.
        message: String,
    },
}

impl EndReason {
    /// True when the run ended by itself (all ticks or all arms terminal).
    pub fn is_success(&self) -> bool {
        matches!(self, Self::TicksDone | Self::AllTerminal)
    }

    /// The reason for a run that ended with `error`.
    pub fn from_error(error: &ExecError) -> Self {
        match error {
            ExecError::Cancelled { .. } => Self::Cancelled,
            ExecError::Overrun { .. } => Self::Overrun,
            e => Self::Failed {
                message: e.to_string(),
            },
        }
    }
}

impl fmt::Display for EndReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TicksDone => f.write_str("all ticks ran"),
            Self::AllTerminal => f.write_str("every arm arrived or stalled"),
            Self::Cancelled => f.write_str("cancelled"),
            Self::Overrun => f.write_str("aborted on a deadline overrun"),
            Self::Failed { message } => write!(f, "failed: {message}"),
        }
    }
}

/// Outcome of one arm.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmReport {
    /// The arm id.
    pub id: String,
    /// Module kinds, in [`Role::ALL`] order (command source, resolver, plant; in the
    /// cooperative graph the coordinator's kind in place of the command source's).
    pub kinds: [&'static str; 3],
    /// The command status of the last complete tick (`Idle` when no tick completed).
    pub status: CommandStatus,
    /// The first tick whose command status was terminal (arrived or stalled), if any.
    pub first_terminal_tick: Option<u64>,
    /// The plant's state after the last complete tick (at `t = ticks_run * dt_s`), actual and
    /// sensed; `None` when a module or the sink failed.
    pub final_state: Option<PlantOutput>,
}

impl ArmReport {
    /// True when the last status is `Arrived`.
    pub fn arrived(&self) -> bool {
        self.status == CommandStatus::Arrived
    }

    /// True when the last status is `Stalled`.
    pub fn stalled(&self) -> bool {
        self.status == CommandStatus::Stalled
    }
}

/// Allocations one stage made on its thread between the end of its first tick and the end of
/// its last one (only with [`ExecConfig::alloc_probe`](crate::ExecConfig::alloc_probe)).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StageAllocations {
    /// The node id (`"<arm>/<role>"`, `"coordinator"`), `"sink"` or `"driver"` (the tick loop on the calling thread; in
    /// `Threads::Single` it runs every module and the sink).
    pub stage: String,
    /// Ticks after the first one that the stage completed (the measured window).
    pub ticks_measured: u64,
    /// Allocations in the window; 0 is what the executive guarantees for its own code.
    pub allocations: u64,
}

/// Summary statistics of a set of durations, in seconds.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct DurationStats {
    /// Number of samples.
    pub count: u64,
    /// Smallest \[s\] (0 without samples).
    pub min_s: f64,
    /// Mean \[s\].
    pub mean_s: f64,
    /// 99th percentile \[s\], from a log-linear histogram (upper edge of the bucket, at most
    /// 1/16 above the true value, capped at the maximum).
    pub p99_s: f64,
    /// Largest \[s\].
    pub max_s: f64,
}

/// Execution time of one module's calls.
#[derive(Clone, Debug, PartialEq)]
pub struct ModuleTiming {
    /// The arm id (empty for a node of several arms, such as a coordinator).
    pub arm: String,
    /// The module's role.
    pub role: Role,
    /// The module's kind.
    pub kind: &'static str,
    /// Time in `step` (the plant's `initial` excluded).
    pub step: DurationStats,
}

/// Wall-clock measurements of a run. Not deterministic: keep it out of recorded data that must
/// be reproducible.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TimingReport {
    /// Wall time from the start of tick 0 to the end of the last tick \[s\].
    pub wall_s: f64,
    /// Complete ticks per wall-clock second.
    pub cycles_per_s: f64,
    /// Execution time of each (timed) cycle: from the start of the tick until every arm's plant
    /// step is done. In `Threads::PerStage` this includes the hand-offs and excludes the sink,
    /// which runs behind; in `Threads::Single` it includes the sink's `cycle` call.
    pub cycle: DurationStats,
    /// Real-time only: how late each cycle started after its deadline.
    pub start_jitter: Option<DurationStats>,
    /// Per node, in the graph's execution order (for the per-arm graph: arm by arm, kinematics
    /// then [`Role::ALL`] order).
    pub modules: Vec<ModuleTiming>,
    /// Time in the sink's `cycle` calls (`None` when the sink does not record).
    pub sink: Option<DurationStats>,
    /// Real-time only: cycles that finished after the start of the next period.
    pub overruns: u64,
    /// Real-time `Skip` policy only: deadlines dropped after overruns.
    pub skipped_periods: u64,
}

/// Everything a run produced besides the recorded cycles.
#[derive(Clone, Debug, PartialEq)]
pub struct RunReport {
    /// Complete ticks: `0..ticks_run` ran in every module and were accepted by the sink.
    pub ticks_run: u64,
    /// The control period \[s\].
    pub dt_s: f64,
    /// Why the run ended.
    pub end: EndReason,
    /// Per arm, in the order given.
    pub arms: Vec<ArmReport>,
    /// Wall-clock statistics (not deterministic).
    pub timing: TimingReport,
    /// Per-stage allocation counts, when an allocation probe was configured.
    pub allocations: Vec<StageAllocations>,
}

impl RunReport {
    /// Simulation time covered \[s\]: `ticks_run * dt_s`.
    pub fn sim_time_s(&self) -> f64 {
        self.ticks_run as f64 * self.dt_s
    }

    /// Ids of the arms whose last status is `Arrived`.
    pub fn arrived(&self) -> Vec<&str> {
        self.arms
            .iter()
            .filter(|a| a.arrived())
            .map(|a| a.id.as_str())
            .collect()
    }

    /// Ids of the arms whose last status is `Stalled`.
    pub fn stalled(&self) -> Vec<&str> {
        self.arms
            .iter()
            .filter(|a| a.stalled())
            .map(|a| a.id.as_str())
            .collect()
    }

    /// The report without its wall-clock parts (timing and allocation counts zeroed): what two
    /// runs of the same scenario must agree on.
    pub fn deterministic_part(&self) -> RunReport {
        RunReport {
            timing: TimingReport::default(),
            allocations: Vec::new(),
            ..self.clone()
        }
    }
}

impl fmt::Display for RunReport {
    /// A summary: ticks, end reason, one line per arm, then the timing table.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} ticks ({:.3} s simulated at {:.3} Hz): {}",
            self.ticks_run,
            self.sim_time_s(),
            1.0 / self.dt_s,
            self.end
        )?;
        for arm in &self.arms {
            let first = match arm.first_terminal_tick {
                Some(t) => format!(
                    " (terminal from tick {t}, t = {:.3} s)",
                    t as f64 * self.dt_s
                ),
                None => String::new(),
            };
            writeln!(
                f,
                "arm {:<12} {}/{}/{}: {}{}",
                arm.id,
                arm.kinds[0],
                arm.kinds[1],
                arm.kinds[2],
                arm.status.as_str(),
                first
            )?;
        }
        write!(f, "{}", self.timing)
    }
}

impl fmt::Display for TimingReport {
    /// A table in microseconds: one row per module, the sink and the whole cycle.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<24} {:<14} {:>9} {:>10} {:>10} {:>10} {:>10}",
            "stage", "kind", "calls", "min_us", "mean_us", "p99_us", "max_us"
        )?;
        let row = |f: &mut fmt::Formatter<'_>, name: &str, kind: &str, s: &DurationStats| {
            writeln!(
                f,
                "{:<24} {:<14} {:>9} {:>10.3} {:>10.3} {:>10.3} {:>10.3}",
                name,
                kind,
                s.count,
                s.min_s * 1e6,
                s.mean_s * 1e6,
                s.p99_s * 1e6,
                s.max_s * 1e6
            )
        };
        for m in &self.modules {
            if m.arm.is_empty() {
                // a node of several arms (a coordinator): its role is its name
                row(f, m.role.as_str(), m.kind, &m.step)?;
            } else {
                row(f, &format!("{}/{}", m.arm, m.role), m.kind, &m.step)?;
            }
        }
        if let Some(s) = &self.sink {
            row(f, "sink", "", s)?;
        }
        row(f, "cycle", "", &self.cycle)?;
        if let Some(j) = &self.start_jitter {
            row(f, "start jitter", "", j)?;
        }
        writeln!(
            f,
            "wall {:.3} s, {:.0} cycles/s, {} overruns, {} skipped periods",
            self.wall_s, self.cycles_per_s, self.overruns, self.skipped_periods
        )
    }
}

/// Sub-buckets per power of two (relative resolution 1/16).
const SUB_BITS: u32 = 4;
const SUB: u64 = 1 << SUB_BITS;
/// Buckets cover 0 ns to 2^41 ns (about 36 minutes); larger values go to the last bucket.
const MAX_EXP: u32 = 41;
const BUCKETS: usize = ((MAX_EXP - SUB_BITS + 1) as usize + 1) * SUB as usize;

/// Duration statistics accumulated without allocating: exact count, min, max and sum, plus a
/// log-linear histogram (16 buckets per power of two of nanoseconds) for the 99th percentile.
/// The buckets are allocated once, at construction.
#[derive(Clone, Debug)]
pub(crate) struct Histogram {
    count: u64,
    sum_ns: u128,
    min_ns: u64,
    max_ns: u64,
    buckets: Box<[u64]>,
}

impl Histogram {
    pub(crate) fn new() -> Self {
        Self {
            count: 0,
            sum_ns: 0,
            min_ns: u64::MAX,
            max_ns: 0,
            buckets: vec![0; BUCKETS].into_boxed_slice(),
        }
    }

    fn bucket(ns: u64) -> usize {
        if ns < SUB {
            return ns as usize;
        }
        let exp = 63 - ns.leading_zeros(); // >= SUB_BITS
        if exp > MAX_EXP {
            return BUCKETS - 1;
        }
        let sub = (ns >> (exp - SUB_BITS)) & (SUB - 1);
        ((exp - SUB_BITS + 1) as u64 * SUB + sub) as usize
    }

    /// Upper edge (exclusive) of bucket `i` in ns.
    fn upper_edge(i: usize) -> u64 {
        let i = i as u64;
        if i < SUB {
            return i + 1;
        }
        let exp = (i / SUB) as u32 + SUB_BITS - 1;
        let sub = i % SUB;
        (SUB + sub + 1) << (exp - SUB_BITS)
    }

    pub(crate) fn record(&mut self, d: Duration) {
        let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
        self.count += 1;
        self.sum_ns += u128::from(ns);
        self.min_ns = self.min_ns.min(ns);
        self.max_ns = self.max_ns.max(ns);
        self.buckets[Self::bucket(ns)] += 1;
    }

    pub(crate) fn stats(&self) -> DurationStats {
        if self.count == 0 {
            return DurationStats::default();
        }
        let rank = (self.count * 99).div_ceil(100).max(1);
        let mut seen = 0u64;
        let mut p99_ns = self.max_ns;
        for (i, n) in self.buckets.iter().enumerate() {
            seen += n;
            if seen >= rank {
                p99_ns = Self::upper_edge(i).saturating_sub(1).min(self.max_ns);
                break;
            }
        }
        DurationStats {
            count: self.count,
            min_s: self.min_ns as f64 * 1e-9,
            mean_s: self.sum_ns as f64 / self.count as f64 * 1e-9,
            p99_s: p99_ns as f64 * 1e-9,
            max_s: self.max_ns as f64 * 1e-9,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bucket_edges_contain_their_values() {
        for ns in (0..5000u64).chain([1 << 20, (1 << 20) + 12345, 1 << 40, 3 << 39]) {
            let b = Histogram::bucket(ns);
            assert!(ns < Histogram::upper_edge(b), "ns {ns} bucket {b}");
            if b > 0 {
                assert!(ns >= Histogram::upper_edge(b - 1), "ns {ns} bucket {b}");
            }
            // relative width at most 1/16
            let lo = if b == 0 {
                0
            } else {
                Histogram::upper_edge(b - 1)
            };
            let hi = Histogram::upper_edge(b);
            assert!(
                (hi - lo) as f64 <= (lo as f64 / 16.0).max(1.0),
                "{lo}..{hi}"
            );
        }
        assert_eq!(Histogram::bucket(u64::MAX), BUCKETS - 1);
    }

    #[test]
    fn stats_of_known_samples() {
        let mut h = Histogram::new();
        for us in 1..=100u64 {
            h.record(Duration::from_micros(us));
        }
        let s = h.stats();
        assert_eq!(s.count, 100);
        approx_eq(s.min_s, 1e-6);
        approx_eq(s.max_s, 100e-6);
        approx_eq(s.mean_s, 50.5e-6);
        // the 99th of 100 sorted samples is 99 us; the bucket edge is within 1/16 above it
        assert!(
            s.p99_s >= 99e-6 && s.p99_s <= 99e-6 * (1.0 + 1.0 / 16.0),
            "{}",
            s.p99_s
        );
        assert_eq!(Histogram::new().stats(), DurationStats::default());
    }

    fn approx_eq(a: f64, b: f64) {
        assert!((a - b).abs() <= 1e-12, "{a} vs {b}");
    }
}
