//! URDF -> [`ArmModel`]: the serial chain between a base link and a tip link.

use crate::options::{GeometryForm, UrdfOptions, CONTINUOUS_STOPS_DEG};
use crate::xml::{self, JointKind, XmlIndex};
use crate::UrdfError;
use nalgebra::{Isometry3, Matrix3, Matrix6xX, Unit, UnitQuaternion, Vector3};
use rst_core::source::Position;
use rst_kinematics::model::{AxisRow, DhRow, JointSpec};
use rst_kinematics::{ArmModel, ArmSpec, Geometry, KinematicsError};
use std::collections::{HashMap, HashSet};
use std::path::Path;

/// Tolerance for recognising a joint's fixed transform as a modified-DH row: the largest
/// rotation-matrix entry and translation residual left over \[dimensionless, m\].
const DH_TOL: f64 = 1e-12;

/// The chain exactly as the URDF states it, for checking an import against the file:
/// joint `i` is `parent_from_child_i(q) = fixed_i * Rot(axis_i, q_i)` (fixed joints folded
/// into the next `fixed_i`), and the tip link is `tip_from_last` beyond the last joint.
#[derive(Clone, Debug, PartialEq)]
pub struct UrdfChain {
    fixed: Vec<Isometry3<f64>>,
    axes: Vec<Unit<Vector3<f64>>>,
    tip_from_last: Isometry3<f64>,
}

impl UrdfChain {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.axes.len()
    }

    /// Joint `i`'s frame at `q_i = 0` in the previous joint's frame (`base` for `i = 0`),
    /// fixed joints before it folded in \[m\].
    pub fn fixed_transform(&self, i: usize) -> &Isometry3<f64> {
        &self.fixed[i]
    }

    /// Unit axis of joint `i` in its own frame (the URDF `<axis>`, normalised).
    pub fn joint_axis(&self, i: usize) -> &Unit<Vector3<f64>> {
        &self.axes[i]
    }

    /// The tip link's frame in the last joint's frame (trailing fixed joints) \[m\].
    pub fn tip_from_last(&self) -> &Isometry3<f64> {
        &self.tip_from_last
    }

    /// Pose of the tip link in `base` at `q` \[rad\]; `q` must have `dof` entries.
    pub fn base_from_tip(&self, q: &[f64]) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for (i, qi) in q.iter().enumerate().take(self.dof()) {
            t = t * self.fixed[i] * UnitQuaternion::from_axis_angle(&self.axes[i], *qi);
        }
        t * self.tip_from_last
    }

    /// Jacobian of the tip link origin in `base`, 6 x dof, linear rows first (reference
    /// point at the tip origin, axes of `base`): maps `qd` \[rad/s\] to `[v; omega]`.
    pub fn jacobian(&self, q: &[f64]) -> Matrix6xX<f64> {
        let n = self.dof();
        let mut frames = Vec::with_capacity(n);
        let mut t = Isometry3::identity();
        for (i, qi) in q.iter().enumerate().take(n) {
            t = t * self.fixed[i] * UnitQuaternion::from_axis_angle(&self.axes[i], *qi);
            frames.push(t);
        }
        let p = (t * self.tip_from_last).translation.vector;
        let mut jac = Matrix6xX::zeros(n);
        for (i, f) in frames.iter().enumerate() {
            let u = f.rotation * self.axes[i].into_inner();
            let v = u.cross(&(p - f.translation.vector));
            for k in 0..3 {
                jac[(k, i)] = v[k];
                jac[(k + 3, i)] = u[k];
            }
        }
        jac
    }
}

/// A URDF chain imported as an rst model, with what the model itself does not keep.
#[derive(Clone, Debug)]
pub struct UrdfImport {
    /// The arm: `base` is the base link's frame, the POR is the tip link's origin.
    pub model: ArmModel,
    /// The base link.
    pub base_link: String,
    /// The tip link.
    pub tip_link: String,
    /// The child link of each joint, base to tip.
    pub joint_links: Vec<String>,
    /// Straight-line lengths of the chain's segments at q = 0, for drawing: base origin to
    /// joint 1, joint i to joint i+1, last joint to the tip; `dof + 1` entries \[m\].
    pub link_lengths_m: Vec<f64>,
    /// Orientation of the tip link's frame in the model's POR frame (same origin):
    /// `base_from_tip(q) = base_from_por(q) * por_from_tip`. Identity when the model keeps
    /// the tip orientation exactly; otherwise the rotation an rst model cannot yet express
    /// (see the crate docs, "Conventions").
    pub por_from_tip: UnitQuaternion<f64>,
    /// The chain as the URDF states it.
    pub chain: UrdfChain,
    /// What the import decided that a user should know (continuous stops, joints off the
    /// chain that were ignored, a tip rotation the model does not keep).
    pub notes: Vec<String>,
}

impl UrdfImport {
    /// Pose of the tip link in `base` from the model: `base_from_por(q) * por_from_tip`.
    pub fn base_from_tip(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        let por = rst_kinematics::forward_kinematics(&self.model, q)?;
        Ok(por * self.por_from_tip)
    }
}

/// Read and import a URDF file.
pub fn import_urdf_file(
    path: impl AsRef<Path>,
    options: &UrdfOptions,
) -> Result<UrdfImport, UrdfError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = rst_core::source::read_text(path).map_err(|e| UrdfError::Io {
        file: file.clone(),
        message: e.kind.to_string(),
    })?;
    import_urdf_str(&file, &text, options)
}

/// Round to `1/scale` when within `tol` of it (cosmetic: 90.00000000000001 -> 90).
fn snap(x: f64, scale: f64, tol: f64) -> f64 {
    let r = (x * scale).round() / scale;
    if (x - r).abs() <= tol {
        r
    } else {
        x
    }
}

fn snap_m(x: f64) -> f64 {
    snap(x, 1e9, 1e-14)
}

fn snap_deg(x: f64) -> f64 {
    snap(x, 1e9, 1e-12)
}

/// `fixed` and `axis` as one modified-DH row and sign, if they are exactly of that shape:
/// `fixed = RotX(alpha) TransX(a) RotZ(theta0) TransZ(d)`, `axis = sign * z`.
fn dh_row(fixed: &Isometry3<f64>, axis: &Unit<Vector3<f64>>) -> Option<(DhRow, f64)> {
    let sign = if (axis.into_inner() - Vector3::z()).amax() <= DH_TOL {
        1.0
    } else if (axis.into_inner() + Vector3::z()).amax() <= DH_TOL {
        -1.0
    } else {
        return None;
    };
    let m: Matrix3<f64> = fixed.rotation.to_rotation_matrix().into_inner();
    if m[(0, 2)].abs() > DH_TOL {
        return None;
    }
    let alpha = (-m[(1, 2)]).atan2(m[(2, 2)]);
    let theta = (-m[(0, 1)]).atan2(m[(0, 0)]);
    let rebuilt = (UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta))
    .to_rotation_matrix()
    .into_inner();
    if (rebuilt - m).amax() > DH_TOL {
        return None;
    }
    let t = fixed.translation.vector;
    let (sa, ca) = alpha.sin_cos();
    let d = -sa * t.y + ca * t.z;
    let residual = ca * t.y + sa * t.z;
    if residual.abs() > DH_TOL {
        return None;
    }
    Some((
        DhRow {
            a_m: snap_m(t.x),
            alpha_deg: snap_deg(alpha.to_degrees()),
            d_m: snap_m(d),
            theta_offset_deg: snap_deg(theta.to_degrees()),
        },
        sign,
    ))
}

fn model_error(
    e: KinematicsError,
    file: &str,
    names: &[String],
    positions: &[Option<Position>],
) -> UrdfError {
    if let KinematicsError::Invalid { field, message } = &e {
        for prefix in ["joints[", "geometry["] {
            if let Some(rest) = field.strip_prefix(prefix) {
                if let Some(i) = rest.split(']').next().and_then(|s| s.parse::<usize>().ok()) {
                    if i < names.len() {
                        return UrdfError::Joint {
                            file: file.to_string(),
                            pos: positions[i],
                            joint: names[i].clone(),
                            message: format!("{message} (model field `{field}`)"),
                        };
                    }
                }
            }
        }
    }
    UrdfError::Model(e)
}

/// Import URDF text (the contents of `file`, which names it in errors).
pub fn import_urdf_str(
    file: &str,
    text: &str,
    options: &UrdfOptions,
) -> Result<UrdfImport, UrdfError> {
    let idx: XmlIndex = xml::index(file, text)?;
    let joints = &idx.joint_list;
    let joint_pos = |name: &str| idx.joints.get(name).and_then(|p| p.joint);
    let link_pos = |name: &str| idx.links.get(name).copied();

    // Every joint's links exist; every link has at most one parent joint.
    let mut parent_of: HashMap<&str, usize> = HashMap::new();
    let mut children_of: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in joints.iter().enumerate() {
        for (role, link) in [("parent", &j.parent), ("child", &j.child)] {
            if !idx.links.contains_key(link.as_str()) {
                return Err(UrdfError::MissingLink {
                    file: file.into(),
                    pos: joint_pos(&j.name),
                    joint: j.name.clone(),
                    role,
                    link: link.clone(),
                });
            }
        }
        if let Some(other) = parent_of.insert(j.child.as_str(), k) {
            return Err(UrdfError::NotATree {
                file: file.into(),
                pos: link_pos(&j.child),
                link: j.child.clone(),
                message: format!(
                    "is the child of two joints, `{}` and `{}`: the URDF is not a tree",
                    joints[other].name, j.name
                ),
            });
        }
        children_of.entry(j.parent.as_str()).or_default().push(k);
    }
    // Children in file order.
    let known = || idx.link_order.clone();

    let base: String = match &options.base_link {
        Some(b) => {
            if !idx.links.contains_key(b.as_str()) {
                return Err(UrdfError::NoSuchLink {
                    file: file.into(),
                    option: "base_link",
                    link: b.clone(),
                    known: known(),
                });
            }
            b.clone()
        }
        None => {
            let roots: Vec<String> = idx
                .link_order
                .iter()
                .filter(|l| !parent_of.contains_key(l.as_str()))
                .cloned()
                .collect();
            match roots.len() {
                1 => roots[0].clone(),
                0 => {
                    let first = idx.link_order.first().cloned().unwrap_or_default();
                    return Err(UrdfError::NotATree {
                        file: file.into(),
                        pos: link_pos(&first),
                        link: first,
                        message: "every link is some joint's child: the joints form a cycle".into(),
                    });
                }
                _ => {
                    return Err(UrdfError::MultipleRoots {
                        file: file.into(),
                        roots,
                    })
                }
            }
        }
    };

    let cycle = |link: &str| UrdfError::NotATree {
        file: file.into(),
        pos: link_pos(link),
        link: link.to_string(),
        message: "lies on a cycle of joints".into(),
    };
    let mut path: Vec<usize> = Vec::new();
    let tip: String = match &options.tip_link {
        Some(t) => {
            if !idx.links.contains_key(t.as_str()) {
                return Err(UrdfError::NoSuchLink {
                    file: file.into(),
                    option: "tip_link",
                    link: t.clone(),
                    known: known(),
                });
            }
            let mut cur: &str = t.as_str();
            let mut seen = HashSet::new();
            while cur != base {
                if !seen.insert(cur) {
                    return Err(cycle(cur));
                }
                match parent_of.get(cur) {
                    Some(&k) => {
                        path.push(k);
                        cur = joints[k].parent.as_str();
                    }
                    None => {
                        return Err(UrdfError::NotBelow {
                            file: file.into(),
                            base: base.clone(),
                            tip: t.clone(),
                            root: cur.to_string(),
                        })
                    }
                }
            }
            path.reverse();
            t.clone()
        }
        None => {
            let mut cur: &str = base.as_str();
            let mut seen = HashSet::new();
            loop {
                if !seen.insert(cur) {
                    return Err(cycle(cur));
                }
                match children_of.get(cur).map(|v| v.as_slice()) {
                    None | Some([]) => break,
                    Some([k]) => {
                        path.push(*k);
                        cur = joints[*k].child.as_str();
                    }
                    Some(many) => {
                        return Err(UrdfError::Branch {
                            file: file.into(),
                            pos: link_pos(cur),
                            link: cur.to_string(),
                            children: many.iter().map(|&k| joints[k].name.clone()).collect(),
                        })
                    }
                }
            }
            cur.to_string()
        }
    };

    // Walk the chain: fold fixed joints, take revolute and continuous ones.
    let mut notes = Vec::new();
    let mut acc = Isometry3::identity();
    let mut fixed = Vec::new();
    let mut axes = Vec::new();
    let mut moving: Vec<&xml::Joint> = Vec::new();
    for &k in &path {
        let j = &joints[k];
        let origin = j.origin;
        match j.kind {
            JointKind::Fixed => acc *= origin,
            JointKind::Revolute | JointKind::Continuous => {
                if let Some(m) = &j.mimic {
                    return Err(UrdfError::Mimic {
                        file: file.into(),
                        pos: idx.joints.get(&j.name).and_then(|p| p.mimic.or(p.joint)),
                        joint: j.name.clone(),
                        mimicked: m.clone(),
                    });
                }
                let a = Vector3::from(j.axis);
                let norm = a.norm();
                if !(norm.is_finite() && norm > 1e-9) {
                    return Err(UrdfError::Joint {
                        file: file.into(),
                        pos: idx.joints.get(&j.name).and_then(|p| p.axis.or(p.joint)),
                        joint: j.name.clone(),
                        message: format!("<axis xyz> {:?} has no direction", j.axis),
                    });
                }
                fixed.push(acc * origin);
                axes.push(Unit::new_normalize(a));
                acc = Isometry3::identity();
                moving.push(j);
            }
            other => {
                return Err(UrdfError::UnsupportedJoint {
                    file: file.into(),
                    pos: joint_pos(&j.name),
                    joint: j.name.clone(),
                    kind: other.as_str().to_string(),
                    tip: tip.clone(),
                })
            }
        }
    }
    if moving.is_empty() {
        return Err(UrdfError::NoJoints {
            file: file.into(),
            base,
            tip,
        });
    }
    let chain = UrdfChain {
        fixed,
        axes,
        tip_from_last: acc,
    };
    let n = chain.dof();
    let names: Vec<String> = moving.iter().map(|j| j.name.clone()).collect();
    let positions: Vec<Option<Position>> = names.iter().map(|nm| joint_pos(nm)).collect();
    let off_chain = joints.len() - path.len();
    if off_chain > 0 {
        notes.push(format!(
            "{off_chain} joint(s) off the chain from `{base}` to `{tip}` ignored"
        ));
    }

    // Joint limits.
    let stops = options.continuous_stops_deg.unwrap_or(CONTINUOUS_STOPS_DEG);
    if !(stops.is_finite() && stops > 0.0) {
        return Err(UrdfError::Option {
            field: "continuous_stops_deg".into(),
            message: format!(
                "must be finite and > 0, got {}",
                rst_core::fmt::short(stops)
            ),
        });
    }
    if let Some(r) = options.default_rate_limit_deg_s {
        if !(r.is_finite() && r > 0.0) {
            return Err(UrdfError::Option {
                field: "default_rate_limit_deg_s".into(),
                message: format!("must be finite and > 0, got {}", rst_core::fmt::short(r)),
            });
        }
    }
    if let Some(c) = &options.centers_deg {
        if c.len() != n {
            return Err(UrdfError::Option {
                field: "centers_deg".into(),
                message: format!(
                    "{} centers for the {n} joints of the chain ({})",
                    c.len(),
                    names.join(", ")
                ),
            });
        }
    }
    let mut joint_specs = Vec::with_capacity(n);
    for (i, j) in moving.iter().enumerate() {
        let limit_pos = idx.joints.get(&j.name).and_then(|p| p.limit.or(p.joint));
        let joint_err = |message: String| UrdfError::Joint {
            file: file.into(),
            pos: limit_pos,
            joint: j.name.clone(),
            message,
        };
        let l = &j.limit;
        let (low_deg, high_deg) = match j.kind {
            JointKind::Continuous => {
                notes.push(format!(
                    "joint `{}`: continuous, stops set to +-{stops} deg",
                    j.name
                ));
                (-stops, stops)
            }
            _ if l.lower == f64::NEG_INFINITY && l.upper == f64::INFINITY => {
                notes.push(format!(
                    "joint `{}`: revolute without position limits, stops set to +-{stops} deg",
                    j.name
                ));
                (-stops, stops)
            }
            _ => {
                if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                    return Err(joint_err(format!(
                        "a revolute joint needs <limit> with lower < upper, got lower {} upper {} rad (a missing <limit> reads as 0 0)",
                        l.lower, l.upper
                    )));
                }
                (l.lower.to_degrees(), l.upper.to_degrees())
            }
        };
        let rate_limit_deg_s = if l.velocity.is_finite() && l.velocity > 0.0 {
            l.velocity.to_degrees()
        } else if let Some(r) = options.default_rate_limit_deg_s {
            notes.push(format!(
                "joint `{}`: no velocity limit in the URDF, rate limit {r} deg/s (option)",
                j.name
            ));
            r
        } else {
            return Err(joint_err(format!(
                "no usable velocity limit (<limit velocity> is {}); give option `default_rate_limit_deg_s`",
                l.velocity
            )));
        };
        let accel_limit_deg_s2 = (l.acceleration.is_finite() && l.acceleration > 0.0)
            .then(|| l.acceleration.to_degrees());
        joint_specs.push(JointSpec {
            name: j.name.clone(),
            sign: 1.0,
            center_deg: options.centers_deg.as_ref().map(|c| c[i]),
            low_deg,
            high_deg,
            rate_limit_deg_s,
            accel_limit_deg_s2,
            inertia_kg_m2: None,
        });
    }

    // Geometry: DH when every joint is DH-shaped, else joint axes.
    let form = options.geometry.unwrap_or_default();
    let dh: Option<Vec<(DhRow, f64)>> = match form {
        GeometryForm::Auto => (0..n)
            .map(|i| dh_row(chain.fixed_transform(i), chain.joint_axis(i)))
            .collect(),
        GeometryForm::JointAxes => None,
    };
    let tail = chain.tip_from_last;
    let (geometry, por_offset, por_from_tip) = match dh {
        Some(rows) => {
            let mut out = Vec::with_capacity(n);
            for (i, (row, sign)) in rows.into_iter().enumerate() {
                joint_specs[i].sign = sign;
                out.push(row);
            }
            (
                Geometry::ModifiedDh(out),
                tail.translation.vector,
                tail.rotation,
            )
        }
        None => {
            let mut rows = Vec::with_capacity(n);
            let mut t = Isometry3::identity();
            for i in 0..n {
                t *= chain.fixed_transform(i);
                let u = t.rotation * chain.joint_axis(i).into_inner();
                let p = t.translation.vector;
                rows.push(AxisRow {
                    axis: (snap_m(u.x), snap_m(u.y), snap_m(u.z)),
                    point_m: (snap_m(p.x), snap_m(p.y), snap_m(p.z)),
                });
            }
            (
                Geometry::JointAxes(rows),
                t.rotation * tail.translation.vector,
                t.rotation * tail.rotation,
            )
        }
    };
    if por_from_tip.angle() > 1e-12 {
        let (r, p, y) = por_from_tip.euler_angles();
        notes.push(format!(
            "the tip link `{tip}` is rotated by rpy ({}, {}, {}) deg from the model's POR frame, which an rst model cannot yet express: POR orientation = tip orientation * that rotation's inverse",
            r.to_degrees(),
            p.to_degrees(),
            y.to_degrees()
        ));
    }

    // Segment lengths at q = 0.
    let mut link_lengths_m = Vec::with_capacity(n + 1);
    let mut t = Isometry3::identity();
    let mut prev = Vector3::zeros();
    for i in 0..n {
        t *= chain.fixed_transform(i);
        link_lengths_m.push((t.translation.vector - prev).norm());
        prev = t.translation.vector;
    }
    link_lengths_m.push(((t * tail).translation.vector - prev).norm());

    let spec = ArmSpec {
        name: options.name.clone().unwrap_or_else(|| idx.name.clone()),
        geometry,
        joints: joint_specs,
        por_offset_m: (
            snap_m(por_offset.x),
            snap_m(por_offset.y),
            snap_m(por_offset.z),
        ),
        motor: options.motor.clone().unwrap_or_default(),
        sensor: options.sensor.clone().unwrap_or_default(),
    };
    let model = ArmModel::from_spec(spec).map_err(|e| model_error(e, file, &names, &positions))?;
    Ok(UrdfImport {
        model,
        base_link: base,
        tip_link: tip,
        joint_links: moving.iter().map(|j| j.child.clone()).collect(),
        link_lengths_m,
        por_from_tip,
        chain,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dh(a: f64, alpha: f64, theta0: f64, d: f64) -> Isometry3<f64> {
        let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta0);
        let t = Vector3::new(a, 0.0, 0.0)
            + UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha)
                * Vector3::new(0.0, 0.0, d);
        Isometry3::from_parts(t.into(), rot)
    }

    #[test]
    fn dh_row_recovers_the_parameters_and_the_sign() {
        let f = dh(0.25, 0.7, -1.2, 0.4);
        let (row, sign) = dh_row(&f, &Vector3::z_axis()).unwrap();
        assert!((row.a_m - 0.25).abs() < 1e-15);
        assert!((row.d_m - 0.4).abs() < 1e-15);
        assert!((row.alpha_deg - 0.7f64.to_degrees()).abs() < 1e-12);
        assert!((row.theta_offset_deg - (-1.2f64).to_degrees()).abs() < 1e-12);
        assert_eq!(sign, 1.0);
        let (_, sign) = dh_row(&f, &-Vector3::z_axis()).unwrap();
        assert_eq!(sign, -1.0);
    }

    #[test]
    fn dh_row_rejects_what_dh_cannot_express() {
        let f = dh(0.25, 0.7, -1.2, 0.4);
        // axis not along z
        assert!(dh_row(&f, &Vector3::x_axis()).is_none());
        // translation off the x / rotated-z plane
        let shifted = Isometry3::from_parts(
            (f.translation.vector + Vector3::new(0.0, 0.7f64.cos(), 0.7f64.sin()) * 1e-6).into(),
            f.rotation,
        );
        assert!(dh_row(&shifted, &Vector3::z_axis()).is_none());
        // a rotation with a y component
        let tilted = Isometry3::from_parts(
            f.translation,
            f.rotation * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 1e-6),
        );
        assert!(dh_row(&tilted, &Vector3::z_axis()).is_none());
    }

    #[test]
    fn snap_only_moves_rounding_residue() {
        assert_eq!(snap_deg(90.00000000000001), 90.0);
        assert_eq!(snap_deg(90.000001), 90.000001);
        assert_eq!(snap_m(0.1428750000000001), 0.142875);
        assert_eq!(snap_m(1e-9 + 1e-12), 1e-9 + 1e-12);
    }
}
