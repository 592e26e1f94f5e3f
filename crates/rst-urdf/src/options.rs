//! Import options: which chain of a URDF to take and what URDF cannot say (centers, plant
//! defaults). The same struct serves a RON option file and command-line flags.

use rst_kinematics::model::{MotorSpec, SensorSpec};
use serde::{Deserialize, Serialize};

/// Default stops of a continuous joint: +-1080 deg (three turns each way), as the K-1607's
/// tool roll. Wide enough that a continuous joint never reaches them in a maneuver, finite so
/// that joint-limit weightings stay defined.
pub const CONTINUOUS_STOPS_DEG: f64 = 1080.0;

/// Which of the two geometry forms of an rst model the importer writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum GeometryForm {
    /// Craig's modified DH rows when every joint of the chain is DH-shaped (frames exactly
    /// as DH frames, joint axis +-z), else joint axes. DH keeps every intermediate frame.
    #[default]
    Auto,
    /// Always the joint-axis form (axes and points in `base` at q = 0).
    JointAxes,
}

/// How to import a URDF. Every field is optional; command-line flags override a file's values
/// field by field ([`UrdfOptions::overridden_by`]).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct UrdfOptions {
    /// Base link of the chain; default: the URDF's only root link. Becomes the model's `base`.
    #[serde(default)]
    pub base_link: Option<String>,
    /// Tip link of the chain; default: the end of the chain from the base, which must not
    /// branch. Its origin becomes the point of resolution.
    #[serde(default)]
    pub tip_link: Option<String>,
    /// Model name; default: the `<robot name>`.
    #[serde(default)]
    pub name: Option<String>,
    /// Stops of continuous joints, `-x..+x` \[deg\]; default [`CONTINUOUS_STOPS_DEG`].
    #[serde(default)]
    pub continuous_stops_deg: Option<f64>,
    /// Rate limit \[deg/s\] for joints whose `<limit velocity>` is missing, zero or infinite;
    /// default: none (such a joint is an error naming it).
    #[serde(default)]
    pub default_rate_limit_deg_s: Option<f64>,
    /// Center angle of each joint of the chain, base to tip \[deg\]; default: the midpoint of
    /// the stops (0 for continuous joints).
    #[serde(default)]
    pub centers_deg: Option<Vec<f64>>,
    /// Geometry form of the resulting spec; default [`GeometryForm::Auto`].
    #[serde(default)]
    pub geometry: Option<GeometryForm>,
    /// Motor defaults for a simulated plant (URDF has none); default: no lag.
    #[serde(default)]
    pub motor: Option<MotorSpec>,
    /// Sensor defaults for a simulated plant (URDF has none); default: perfect sensing.
    #[serde(default)]
    pub sensor: Option<SensorSpec>,
}

impl UrdfOptions {
    /// These options with every field that `overrides` sets replaced by its value (for
    /// command-line flags over a RON option file).
    pub fn overridden_by(&self, overrides: &UrdfOptions) -> UrdfOptions {
        UrdfOptions {
            base_link: overrides
                .base_link
                .clone()
                .or_else(|| self.base_link.clone()),
            tip_link: overrides.tip_link.clone().or_else(|| self.tip_link.clone()),
            name: overrides.name.clone().or_else(|| self.name.clone()),
            continuous_stops_deg: overrides.continuous_stops_deg.or(self.continuous_stops_deg),
            default_rate_limit_deg_s: overrides
                .default_rate_limit_deg_s
                .or(self.default_rate_limit_deg_s),
            centers_deg: overrides
                .centers_deg
                .clone()
                .or_else(|| self.centers_deg.clone()),
            geometry: overrides.geometry.or(self.geometry),
            motor: overrides.motor.clone().or_else(|| self.motor.clone()),
            sensor: overrides.sensor.clone().or_else(|| self.sensor.clone()),
        }
    }
}

/// A RON model file that points at a URDF:
///
/// ```ron
/// (
///     urdf: "panda.urdf",            // relative to this file
///     options: (base_link: "panda_link0", tip_link: "panda_link8"),
/// )
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct UrdfModelFile {
    /// The URDF file, relative to the RON file's folder (or absolute).
    pub urdf: String,
    /// How to import it.
    #[serde(default)]
    pub options: UrdfOptions,
}
