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
    /// The grasps of a cooperative run (none otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grasps: Option<GraspSummary>,
}

/// The relative grasp error of a cooperative run, from the actual poses: the largest, over the
/// arms after the first, of grasp `i` seen from grasp 0 against the held one.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct GraspSummary {
    /// Largest relative grasp position error \[m\].
    pub max_position_m: f64,
    /// RMS of it over the run \[m\].
    pub rms_position_m: f64,
    /// Largest relative grasp attitude error \[rad\].
    pub max_attitude_rad: f64,
    /// RMS of it \[rad\].
    pub rms_attitude_rad: f64,
}

/// The object of a cooperative run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ObjectSummary {
    /// Command status at the end (`arrived`, `stalled`, ...).
    pub status: String,
    /// Time of arrival \[s\], when it arrived.
    pub arrival_time_s: Option<f64>,
    /// Position error of the actual object pose (from the actual POR poses) from its goal at
    /// the end \[m\].
    pub final_position_error_m: Option<f64>,
    /// Angle error of it \[rad\].
    pub final_angle_error_rad: Option<f64>,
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
    /// The object the arms hold (cooperative runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub object: Option<ObjectSummary>,
}
