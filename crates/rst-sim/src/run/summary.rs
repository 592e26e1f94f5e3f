//! The deterministic run summary: per-arm statistics and the inter-arm errors, printed by the
//! command line and written into the MCAP file's summary.

use serde::Serialize;

/// Per-arm statistics of a run, for the summary table and the MCAP run summary.
#[derive(Clone, Debug, Serialize)]
pub struct ArmSummary {
    /// Arm id.
    pub id: String,
    /// Command status at the last cycle.
    pub status: String,
    /// Sim time of the first cycle with status arrived \[s\].
    pub arrival_time_s: Option<f64>,
    /// Actual POR position error to the (last) goal at the end \[m\].
    pub final_position_error_m: Option<f64>,
    /// Actual POR attitude error to the (last) goal at the end \[rad\].
    pub final_angle_error_rad: Option<f64>,
    /// Total travel of each joint \[rad\] (sum of |dq| of the actual angles).
    pub joint_travel_rad: Vec<f64>,
    /// Stop contacts per joint.
    pub hit_stop: Vec<u64>,
    /// Cycles in which some joint rested on a stop.
    pub at_stop_cycles: u64,
    /// Cycles in which the plant's rate limit clipped some joint.
    pub plant_rate_limited_cycles: u64,
    /// Cycles in which the resolver scaled its rates down to respect the limits.
    pub resolver_rate_scaled_cycles: u64,
    /// Cycles in which the resolver added damping.
    pub damped_cycles: u64,
}

/// Inter-arm errors relative to the first arm (the paper's Figure 9).
#[derive(Clone, Debug, Serialize, Default)]
pub struct CoordinationSummary {
    /// Largest POR position error between an arm and arm 0 (relative to the initial offset) \[m\].
    pub max_position_m: f64,
    /// RMS of it over the run \[m\].
    pub rms_position_m: f64,
    /// Largest attitude error \[rad\].
    pub max_attitude_rad: f64,
    /// RMS attitude error \[rad\].
    pub rms_attitude_rad: f64,
}

/// The deterministic run summary (no wall-clock data): printed, and written into the MCAP.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Seed used.
    pub seed: u64,
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Complete cycles.
    pub ticks: u64,
    /// Sim time covered \[s\].
    pub sim_time_s: f64,
    /// Why the run ended.
    pub end: String,
    /// Per arm.
    pub arms: Vec<ArmSummary>,
    /// Inter-arm errors (runs of two or more arms).
    pub coordination: Option<CoordinationSummary>,
}
