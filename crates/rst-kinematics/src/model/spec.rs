//! The model file's schema: what a RON arm model file holds (degrees, milliseconds), before
//! conversion to an [`super::ArmModel`] (SI).

use serde::{Deserialize, Serialize};

/// One row of Craig's modified Denavit-Hartenberg table:
/// `T(i-1 -> i) = RotX(alpha_{i-1}) * TransX(a_{i-1}) * RotZ(theta_i) * TransZ(d_i)`,
/// `theta_i = theta_offset + sign * q_i`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct DhRow {
    /// `a_{i-1}`: distance along `x_{i-1}` \[m\].
    pub a_m: f64,
    /// `alpha_{i-1}`: twist about `x_{i-1}` \[deg\].
    pub alpha_deg: f64,
    /// `d_i`: distance along `z_i` \[m\].
    pub d_m: f64,
    /// Constant added to the joint angle \[deg\], default 0.
    #[serde(default)]
    pub theta_offset_deg: f64,
}

/// One joint of the paper's Figure 1 form: the joint's unit axis and a point on it, both in the
/// base frame at q = 0. Every joint frame is parallel to `base` at q = 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct AxisRow {
    /// Unit axis in `base` at q = 0 (normalised within 1e-6 is accepted; stored normalised).
    #[serde(deserialize_with = "triple")]
    pub axis: (f64, f64, f64),
    /// A point on the axis in `base` at q = 0 \[m\]: the joint frame's origin.
    #[serde(deserialize_with = "triple")]
    pub point_m: (f64, f64, f64),
}

/// The geometry of the chain, in either of the two first-class forms.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub enum Geometry {
    /// Craig's modified DH rows, one per joint.
    ModifiedDh(Vec<DhRow>),
    /// Joint axes and points at q = 0 in `base` (the paper's Figure 1), one per joint.
    JointAxes(Vec<AxisRow>),
}

impl Geometry {
    pub(crate) fn len(&self) -> usize {
        match self {
            Geometry::ModifiedDh(r) => r.len(),
            Geometry::JointAxes(r) => r.len(),
        }
    }
}

/// A joint as written in the model file (degrees).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct JointSpec {
    /// Joint name, unique in the arm.
    pub name: String,
    /// +1 or -1: maps the file's joint convention to the geometry's (`theta = sign * q`).
    #[serde(default = "one")]
    pub sign: f64,
    /// Center (median) angle \[deg\]; default: the midpoint of the hardstops.
    #[serde(default)]
    pub center_deg: Option<f64>,
    /// Low hardstop \[deg\].
    pub low_deg: f64,
    /// High hardstop \[deg\].
    pub high_deg: f64,
    /// Rate limit [deg/s], > 0.
    pub rate_limit_deg_s: f64,
    /// Acceleration limit [deg/s^2], > 0; default: no limit.
    #[serde(default)]
    pub accel_limit_deg_s2: Option<f64>,
    /// Moment of inertia of the segment about the joint axis [kg m^2], for inertia weighting.
    #[serde(default)]
    pub inertia_kg_m2: Option<f64>,
}

fn one() -> f64 {
    1.0
}

/// Motor defaults of the arm, for the simulated plant (file units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct MotorSpec {
    /// First-order lag time constant \[ms\], >= 0 (0 = no lag).
    #[serde(default)]
    pub time_constant_ms: f64,
}

impl Default for MotorSpec {
    fn default() -> Self {
        Self {
            time_constant_ms: 0.0,
        }
    }
}

/// Sensor defaults of the arm, for the simulated plant (file units).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct SensorSpec {
    /// Standard deviation of Gaussian noise on sensed joint angles \[deg\], >= 0.
    #[serde(default)]
    pub noise_deg: f64,
    /// Constant bias on sensed joint angles \[deg\].
    #[serde(default)]
    pub bias_deg: f64,
    /// Encoder quantization step \[deg\], >= 0 (0 = none).
    #[serde(default)]
    pub quantization_deg: f64,
}

/// The model file, as written (degrees). [`ArmModel::from_spec`](crate::ArmModel::from_spec) checks and converts it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "arbitrary", derive(arbitrary::Arbitrary))]
pub struct ArmSpec {
    /// Model name.
    pub name: String,
    /// Chain geometry, one row per joint.
    pub geometry: Geometry,
    /// Joints, base to tip, as many as geometry rows.
    pub joints: Vec<JointSpec>,
    /// Point of resolution (tool point) in the last joint frame \[m\].
    #[serde(deserialize_with = "triple")]
    pub por_offset_m: (f64, f64, f64),
    /// Motor defaults for a simulated plant.
    #[serde(default)]
    pub motor: MotorSpec,
    /// Sensor defaults for a simulated plant.
    #[serde(default)]
    pub sensor: SensorSpec,
}

/// Deserialize `(x, y, z)`, counting every element so that a tuple of two or four numbers is
/// reported as such ("expected three numbers (x, y, z) but found 2 elements instead").
pub(super) fn triple<'de, D: serde::Deserializer<'de>>(d: D) -> Result<(f64, f64, f64), D::Error> {
    struct Triple;
    impl<'de> serde::de::Visitor<'de> for Triple {
        type Value = (f64, f64, f64);
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("three numbers (x, y, z)")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> Result<Self::Value, A::Error> {
            let mut v = [0.0; 3];
            let mut count = 0;
            while let Some(x) = seq.next_element::<f64>()? {
                if let Some(slot) = v.get_mut(count) {
                    *slot = x;
                }
                count += 1;
            }
            if count != 3 {
                return Err(serde::de::Error::invalid_length(count, &self));
            }
            Ok((v[0], v[1], v[2]))
        }
    }
    d.deserialize_tuple(3, Triple)
}
