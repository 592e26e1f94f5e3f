//! Small configuration types shared by the sources, and parameter checks.

use nalgebra::{Isometry3, Translation3, Vector3};
use rst_core::ModuleError;
use serde::{Deserialize, Serialize};

/// A pose in SI: position \[m\] and roll, pitch, yaw \[rad\] about fixed X, then Y, then Z
/// (`R = Rz Ry Rx`, see `docs/conventions.md`). The scenario file writes `rpy_deg`;
/// `rst-scenario` converts it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position \[m\].
    pub xyz_m: (f64, f64, f64),
    /// Roll, pitch, yaw \[rad\], fixed axes X then Y then Z; default zero.
    #[serde(default)]
    pub rpy_rad: (f64, f64, f64),
}

impl PoseSpec {
    /// The pose of an isometry (inverse of [`PoseSpec::to_isometry`]).
    pub fn from_isometry(pose: &Isometry3<f64>) -> Self {
        let p = pose.translation.vector;
        let (r, pi, y) = pose.rotation.euler_angles();
        Self {
            xyz_m: (p.x, p.y, p.z),
            rpy_rad: (r, pi, y),
        }
    }

    /// The isometry `frame_from_pose`.
    pub fn to_isometry(&self) -> Isometry3<f64> {
        let (x, y, z) = self.xyz_m;
        let (r, p, yaw) = self.rpy_rad;
        Isometry3::from_parts(
            Translation3::from(Vector3::new(x, y, z)),
            rst_kinematics::from_rpy(r, p, yaw),
        )
    }

    /// Check that every number is in range (`rst_core::limits`: a position within 1 km, an
    /// angle within ten turns); errors name `field.xyz_m[i]` or `field.rpy_rad[i]`.
    pub fn validate(&self, field: &str) -> Result<(), ModuleError> {
        let (x, y, z) = self.xyz_m;
        for (i, v) in [x, y, z].into_iter().enumerate() {
            in_range(
                &format!("{field}.xyz_m[{i}]"),
                rst_core::limits::length_m(v),
            )?;
        }
        let (r, p, yaw) = self.rpy_rad;
        for (i, v) in [r, p, yaw].into_iter().enumerate() {
            in_range(
                &format!("{field}.rpy_rad[{i}]"),
                rst_core::limits::angle_rad(v),
            )?;
        }
        Ok(())
    }
}

/// `ModuleError::InvalidParam` for `field`.
pub(crate) fn invalid(field: &str, reason: impl Into<String>) -> ModuleError {
    ModuleError::InvalidParam {
        field: field.to_string(),
        reason: reason.into(),
    }
}

/// A range check's result (`rst_core::limits`) as the error of `field`.
pub(crate) fn in_range(field: &str, check: Result<(), String>) -> Result<(), ModuleError> {
    check.map_err(|reason| invalid(field, reason))
}

/// The value must be finite and > 0.
pub(crate) fn positive(field: &str, v: f64) -> Result<(), ModuleError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be finite and > 0, got {}", rst_core::fmt::short(v)),
        ))
    }
}

/// A twist `[v; omega]` from two triples.
pub(crate) fn twist(v: (f64, f64, f64), w: (f64, f64, f64)) -> rst_core::Twist {
    rst_core::Twist::new(v.0, v.1, v.2, w.0, w.1, w.2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn pose_spec_round_trips_through_isometry() {
        let p = PoseSpec {
            xyz_m: (0.1, -0.2, 0.3),
            rpy_rad: (0.3, -0.4, 1.2),
        };
        let back = PoseSpec::from_isometry(&p.to_isometry());
        assert_relative_eq!(back.xyz_m.0, 0.1, epsilon = 1e-12);
        assert_relative_eq!(back.rpy_rad.2, 1.2, epsilon = 1e-12);
    }

    #[test]
    fn pose_spec_names_the_non_finite_field() {
        let p = PoseSpec {
            xyz_m: (0.1, f64::NAN, 0.3),
            rpy_rad: (0.0, 0.0, 0.0),
        };
        let e = p.validate("goal_in_base").unwrap_err().to_string();
        assert!(e.contains("goal_in_base.xyz_m[1]"), "{e}");
    }
}
