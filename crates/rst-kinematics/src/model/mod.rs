//! The arm model: a RON file (degrees, milliseconds) parsed into an immutable [`ArmModel`] (SI).

mod ron_path;
mod spec;

pub use spec::{ArmSpec, AxisRow, DhRow, Geometry, JointSpec, MotorSpec, SensorSpec};

use crate::KinematicsError;
use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use ron_path::ron_error_with_path;
use rst_core::fmt::short;
use rst_core::limits;
use rst_core::source::{self, SourceError};
use std::path::Path;

/// A joint of an [`ArmModel`], SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// +1 or -1, `theta = sign * q` (already folded into [`ArmModel`]'s axes).
    pub sign: f64,
    /// Center (median) angle \[rad\].
    pub center_rad: f64,
    /// Low hardstop \[rad\].
    pub low_rad: f64,
    /// High hardstop \[rad\].
    pub high_rad: f64,
    /// Rate limit [rad/s].
    pub rate_limit_rad_s: f64,
    /// Acceleration limit [rad/s^2] (`f64::INFINITY` when none is given).
    pub accel_limit_rad_s2: f64,
    /// Segment inertia about the axis [kg m^2], if given.
    pub inertia_kg_m2: Option<f64>,
}

/// Motor and sensor defaults of the model, SI.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantDefaults {
    /// Motor lag time constant \[s\].
    pub time_constant_s: f64,
    /// Sensor noise standard deviation \[rad\].
    pub noise_rad: f64,
    /// Sensor bias \[rad\].
    pub bias_rad: f64,
    /// Encoder quantization step \[rad\] (0 = none).
    pub quantization_rad: f64,
}

/// An immutable serial arm of revolute joints, SI inside.
///
/// Internally every joint `i` is `parent_from_joint_i(q) = fixed_i * Rot(axis_i, q_i)`, where
/// `fixed_i` is the joint frame at `q_i = 0` in its parent's frame and `axis_i` is the unit axis
/// in the joint's own frame with the joint's sign folded in (so positive `q_i` is a right-handed
/// rotation about `axis_i`). Both file forms compile to this.
#[derive(Clone, Debug, PartialEq)]
pub struct ArmModel {
    name: String,
    joints: Vec<Joint>,
    fixed: Vec<Isometry3<f64>>,
    axes: Vec<Unit<Vector3<f64>>>,
    /// Constant angle added to `q_i` about `axis_i` (DH `sign * theta_offset`) \[rad\].
    offsets: Vec<f64>,
    por_offset: Vector3<f64>,
    plant: PlantDefaults,
    spec: ArmSpec,
}

const UNIT_TOL: f64 = 1e-6;

impl ArmModel {
    /// Read and check a RON model file.
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Self, KinematicsError> {
        let path = path.as_ref();
        let text = rst_core::source::read_text(path).map_err(|e| KinematicsError::Io {
            file: e.file,
            message: e.kind.to_string(),
        })?;
        Self::from_ron_str(&path.display().to_string(), &text)
    }

    /// Parse and check RON model text; `file` names it in errors. Returns the first error (in
    /// file order); see
    /// [`ArmModel::from_ron_str_all`] for all of them.
    pub fn from_ron_str(file: &str, text: &str) -> Result<Self, KinematicsError> {
        Self::from_ron_str_all(file, text).map_err(|errors| {
            errors
                .into_iter()
                .next()
                .expect("an Err of from_ron_str_all holds at least one error")
        })
    }

    /// Parse and check RON model text, reporting every error found: a syntax or schema error
    /// stops parsing and comes alone; every invalid value is reported, in file order. Each
    /// error is a [`KinematicsError::Source`] naming `file`, line, column and field path. The
    /// vector of an `Err` is never empty.
    pub fn from_ron_str_all(file: &str, text: &str) -> Result<Self, Vec<KinematicsError>> {
        source::check_nesting(file, text)
            .map_err(|e| vec![KinematicsError::Source(Box::new(e))])?;
        let spec: ArmSpec = source::ron_options().from_str(text).map_err(|e| {
            vec![KinematicsError::Source(Box::new(ron_error_with_path(
                file, text, &e,
            )))]
        })?;
        Self::build(spec).map_err(|issues| {
            let mut located: Vec<SourceError> = issues
                .into_iter()
                .map(|(field, message)| SourceError::at_field(file, text, &field, message))
                .collect();
            // file order; stable, so errors at one place keep the order of the checks
            located.sort_by_key(|e| e.pos);
            located
                .into_iter()
                .map(|e| KinematicsError::Source(Box::new(e)))
                .collect()
        })
    }

    /// Check a spec and convert it to SI. The error is the first [`KinematicsError::Invalid`]
    /// found, naming the field path (`joints[2].low_deg`).
    pub fn from_spec(spec: ArmSpec) -> Result<Self, KinematicsError> {
        Self::build(spec).map_err(|issues| {
            let (field, message) = issues
                .into_iter()
                .next()
                .expect("build reports at least one issue on failure");
            KinematicsError::Invalid { field, message }
        })
    }

    /// Check every value of `spec` and convert it; on failure, every `(field path, message)`.
    fn build(spec: ArmSpec) -> Result<Self, Vec<(String, String)>> {
        let mut issues: Vec<(String, String)> = Vec::new();
        let mut issue = |field: String, message: String| issues.push((field, message));
        let not_finite = |v: f64| format!("not a finite number: {v}");
        let n = spec.joints.len();
        if n == 0 {
            issue("joints".into(), "the arm has no joints".into());
        }
        if spec.geometry.len() != n {
            issue(
                "geometry".into(),
                format!("{} geometry rows for {} joints", spec.geometry.len(), n),
            );
        }
        let por = spec.por_offset_m;
        for (k, v) in [por.0, por.1, por.2].into_iter().enumerate() {
            if let Err(m) = limits::length_m(v) {
                issue(format!("por_offset_m[{k}]"), m);
            }
        }
        let mut names = std::collections::HashSet::new();
        let mut joints = Vec::with_capacity(n);
        for (i, j) in spec.joints.iter().enumerate() {
            let f = |name: &str| format!("joints[{i}].{name}");
            let mut values_finite = true;
            for (name, v) in [("sign", Some(j.sign)), ("inertia_kg_m2", j.inertia_kg_m2)] {
                if let Some(v) = v.filter(|v| !v.is_finite()) {
                    issue(f(name), not_finite(v));
                    values_finite = false;
                }
            }
            type Check = fn(f64) -> Result<(), String>;
            for (name, v, check) in [
                ("center_deg", j.center_deg, limits::angle_deg as Check),
                ("low_deg", Some(j.low_deg), limits::angle_deg),
                ("high_deg", Some(j.high_deg), limits::angle_deg),
                (
                    "rate_limit_deg_s",
                    Some(j.rate_limit_deg_s),
                    limits::angular_speed_deg_s,
                ),
                ("accel_limit_deg_s2", j.accel_limit_deg_s2, |v| {
                    limits::angular_accel_rad_s2(v.to_radians())
                }),
            ] {
                if let Some(Err(m)) = v.map(check) {
                    issue(f(name), m);
                    values_finite = false;
                }
            }
            if j.name.trim().is_empty() {
                issue(f("name"), "empty joint name".into());
            } else if !names.insert(j.name.clone()) {
                issue(f("name"), format!("duplicate joint name `{}`", j.name));
            }
            if j.sign.is_finite() && j.sign != 1.0 && j.sign != -1.0 {
                issue(
                    f("sign"),
                    format!("sign must be 1 or -1, got {}", rst_core::fmt::short(j.sign)),
                );
            }
            let center = j.center_deg.unwrap_or(0.5 * (j.low_deg + j.high_deg));
            if values_finite {
                if j.low_deg >= j.high_deg {
                    issue(
                        f("low_deg"),
                        format!(
                            "low hardstop {} deg is not below high hardstop {} deg",
                            short(j.low_deg),
                            short(j.high_deg)
                        ),
                    );
                } else if center < j.low_deg || center > j.high_deg {
                    issue(
                        f("center_deg"),
                        format!(
                            "center {} deg is not within the hardstops [{}, {}] deg",
                            short(center),
                            short(j.low_deg),
                            short(j.high_deg)
                        ),
                    );
                }
                if j.rate_limit_deg_s <= 0.0 {
                    issue(
                        f("rate_limit_deg_s"),
                        format!(
                            "rate limit must be > 0, got {}",
                            rst_core::fmt::short(j.rate_limit_deg_s)
                        ),
                    );
                }
                if let Some(a) = j.accel_limit_deg_s2.filter(|a| *a <= 0.0) {
                    issue(
                        f("accel_limit_deg_s2"),
                        format!(
                            "acceleration limit must be > 0, got {}",
                            rst_core::fmt::short(a)
                        ),
                    );
                }
                if let Some(inertia) = j.inertia_kg_m2.filter(|m| *m <= 0.0) {
                    issue(
                        f("inertia_kg_m2"),
                        format!("inertia must be > 0, got {}", rst_core::fmt::short(inertia)),
                    );
                }
            }
            joints.push(Joint {
                name: j.name.clone(),
                sign: j.sign,
                center_rad: center.to_radians(),
                low_rad: j.low_deg.to_radians(),
                high_rad: j.high_deg.to_radians(),
                rate_limit_rad_s: j.rate_limit_deg_s.to_radians(),
                accel_limit_rad_s2: j.accel_limit_deg_s2.map_or(f64::INFINITY, f64::to_radians),
                inertia_kg_m2: j.inertia_kg_m2,
            });
        }
        let sign = |i: usize| joints.get(i).map_or(1.0, |j: &Joint| j.sign);
        let mut fixed = Vec::with_capacity(n);
        let mut axes = Vec::with_capacity(n);
        let mut offsets = Vec::with_capacity(n);
        match &spec.geometry {
            Geometry::ModifiedDh(rows) => {
                for (i, r) in rows.iter().enumerate() {
                    for (name, v, check) in [
                        (
                            "a_m",
                            r.a_m,
                            limits::length_m as fn(f64) -> Result<(), String>,
                        ),
                        ("alpha_deg", r.alpha_deg, limits::angle_deg),
                        ("d_m", r.d_m, limits::length_m),
                        ("theta_offset_deg", r.theta_offset_deg, limits::angle_deg),
                    ] {
                        if let Err(m) = check(v) {
                            issue(format!("geometry[{i}].{name}"), m);
                        }
                    }
                    // RotX(alpha) TransX(a) RotZ(theta) TransZ(d) = RotX(alpha) TransX(a) TransZ(d) RotZ(theta)
                    let rot = UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        r.alpha_deg.to_radians(),
                    );
                    let trans = Vector3::new(r.a_m, 0.0, 0.0) + rot * Vector3::new(0.0, 0.0, r.d_m);
                    fixed.push(Isometry3::from_parts(Translation3::from(trans), rot));
                    axes.push(Unit::new_unchecked(Vector3::z() * sign(i)));
                    offsets.push(sign(i) * r.theta_offset_deg.to_radians());
                }
            }
            Geometry::JointAxes(rows) => {
                let mut prev = Vector3::zeros();
                for (i, r) in rows.iter().enumerate() {
                    let a = Vector3::new(r.axis.0, r.axis.1, r.axis.2);
                    let p = Vector3::new(r.point_m.0, r.point_m.1, r.point_m.2);
                    let mut axis_finite = true;
                    for (k, v) in a.iter().enumerate() {
                        if !v.is_finite() {
                            issue(format!("geometry[{i}].axis[{k}]"), not_finite(*v));
                            axis_finite = false;
                        }
                    }
                    for (k, v) in p.iter().enumerate() {
                        if let Err(m) = limits::length_m(*v) {
                            issue(format!("geometry[{i}].point_m[{k}]"), m);
                        }
                    }
                    let norm = a.norm();
                    if axis_finite && norm == 0.0 {
                        issue(
                            format!("geometry[{i}].axis"),
                            "axis is the zero vector; it must be a unit vector".into(),
                        );
                    } else if axis_finite && (norm - 1.0).abs() > UNIT_TOL {
                        issue(
                            format!("geometry[{i}].axis"),
                            format!(
                                "axis must be a unit vector (norm within {UNIT_TOL:e} of 1), \
                                 its norm is {norm}"
                            ),
                        );
                    }
                    fixed.push(Isometry3::from_parts(
                        Translation3::from(p - prev),
                        UnitQuaternion::identity(),
                    ));
                    axes.push(Unit::new_normalize(a * sign(i)));
                    offsets.push(0.0);
                    prev = p;
                }
            }
        }
        let m = &spec.motor;
        if !(m.time_constant_ms.is_finite() && m.time_constant_ms >= 0.0) {
            issue(
                "motor.time_constant_ms".into(),
                format!(
                    "time constant must be finite and >= 0, got {}",
                    rst_core::fmt::short(m.time_constant_ms)
                ),
            );
        }
        let s = &spec.sensor;
        for (name, v, nonneg) in [
            ("sensor.noise_deg", s.noise_deg, true),
            ("sensor.bias_deg", s.bias_deg, false),
            ("sensor.quantization_deg", s.quantization_deg, true),
        ] {
            if let Err(m) = limits::angle_deg(v) {
                issue(name.into(), m);
            } else if nonneg && v < 0.0 {
                issue(
                    name.into(),
                    format!("must be >= 0, got {}", rst_core::fmt::short(v)),
                );
            }
        }
        if !issues.is_empty() {
            return Err(issues);
        }
        let plant = PlantDefaults {
            time_constant_s: m.time_constant_ms * 1e-3,
            noise_rad: s.noise_deg.to_radians(),
            bias_rad: s.bias_deg.to_radians(),
            quantization_rad: s.quantization_deg.to_radians(),
        };
        Ok(Self {
            name: spec.name.clone(),
            joints,
            fixed,
            axes,
            offsets,
            por_offset: Vector3::new(por.0, por.1, por.2),
            plant,
            spec,
        })
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// Point of resolution in the last joint frame \[m\].
    pub fn por_offset_m(&self) -> Vector3<f64> {
        self.por_offset
    }

    /// The same arm with another point of resolution (in the last joint frame, m).
    pub fn with_por_offset(&self, por_offset_m: Vector3<f64>) -> Self {
        let mut m = self.clone();
        m.por_offset = por_offset_m;
        m.spec.por_offset_m = (por_offset_m.x, por_offset_m.y, por_offset_m.z);
        m
    }

    /// Motor and sensor defaults, SI.
    pub fn plant_defaults(&self) -> &PlantDefaults {
        &self.plant
    }

    /// The spec this model was built from (file units), for export and recording.
    pub fn spec(&self) -> &ArmSpec {
        &self.spec
    }

    /// Joint frame `i` at `q_i = 0` in its parent's frame (the parent of joint 0 is `base`).
    pub fn fixed_transform(&self, i: usize) -> &Isometry3<f64> {
        &self.fixed[i]
    }

    /// Unit axis of joint `i` in its own frame, sign folded in.
    pub fn joint_axis(&self, i: usize) -> &Unit<Vector3<f64>> {
        &self.axes[i]
    }

    /// Constant angle added to `q_i` about joint `i`'s axis \[rad\] (`sign * theta_offset`).
    pub fn joint_offset_rad(&self, i: usize) -> f64 {
        self.offsets[i]
    }

    /// Joint centers \[rad\], base to tip.
    pub fn centers(&self) -> rst_core::JointVec {
        rst_core::JointVec::from_iterator(self.dof(), self.joints.iter().map(|j| j.center_rad))
    }

    /// Check that `q` \[rad\] has `dof` finite entries (pass a `JointVec` as `q.as_slice()`).
    pub fn check_q(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::DofMismatch {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(KinematicsError::NonFinite {
                joint: i,
                value: q[i],
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::ron_path::{JOINT_FIELDS, MOTOR_FIELDS, ROW_FIELDS, SENSOR_FIELDS, TOP_FIELDS};
    use super::*;

    /// The field lists used to name fields in RON errors are the fields serde knows.
    #[test]
    fn field_lists_match_the_serde_fields() {
        let keys = |ron_text: &str| -> Vec<String> {
            // a struct serialised alone: `(a: .., b: ..)`; top-level keys only
            let mut keys = Vec::new();
            let mut depth = 0;
            let mut ident = String::new();
            for c in ron_text.chars() {
                match c {
                    '(' | '[' => {
                        depth += 1;
                        ident.clear();
                    }
                    ')' | ']' => depth -= 1,
                    ':' if depth == 1 => keys.push(std::mem::take(&mut ident)),
                    c if c.is_alphanumeric() || c == '_' => ident.push(c),
                    _ => ident.clear(),
                }
            }
            keys
        };
        let joint = JointSpec {
            name: "j".into(),
            sign: 1.0,
            center_deg: Some(0.0),
            low_deg: -1.0,
            high_deg: 1.0,
            rate_limit_deg_s: 1.0,
            accel_limit_deg_s2: Some(1.0),
            inertia_kg_m2: Some(1.0),
        };
        let dh = DhRow {
            a_m: 0.0,
            alpha_deg: 0.0,
            d_m: 0.0,
            theta_offset_deg: 0.0,
        };
        let axis = AxisRow {
            axis: (0.0, 0.0, 1.0),
            point_m: (0.0, 0.0, 0.0),
        };
        let spec = ArmSpec {
            name: "a".into(),
            geometry: Geometry::ModifiedDh(vec![]),
            joints: vec![],
            por_offset_m: (0.0, 0.0, 0.0),
            motor: MotorSpec::default(),
            sensor: SensorSpec::default(),
        };
        assert_eq!(keys(&ser(&joint)), JOINT_FIELDS);
        let mut rows = keys(&ser(&dh));
        rows.extend(keys(&ser(&axis)));
        assert_eq!(rows, ROW_FIELDS);
        assert_eq!(keys(&ser(&spec)), TOP_FIELDS);
        assert_eq!(keys(&ser(&MotorSpec::default())), MOTOR_FIELDS);
        assert_eq!(keys(&ser(&SensorSpec::default())), SENSOR_FIELDS);
    }

    fn ser<T: serde::Serialize>(value: &T) -> String {
        ron::to_string(value).expect("serialisable")
    }
}
