//! The URDF text read with roxmltree: well-formedness with the line of the fault, every check
//! of what the importer relies on (missing or malformed attributes, unknown joint types,
//! duplicate names, the limits' rules of the file's URDF version), each with the position of
//! the element, and the joints' kinematics in file order.
//!
//! Only what the kinematic import needs is read: names, joint types, parent and child links,
//! origins, axes, limits and mimic tags. Visuals, collisions, inertials, transmissions and
//! vendor extensions are not looked at, so a file whose only fault lies there still imports.
//! The tests read the same files with urdf-rs, an independent parser, as the oracle.

use crate::UrdfError;
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};
use rst_core::source::Position;
use rst_kinematics::from_rpy;
use std::collections::HashMap;

/// Positions of one `<joint>` and of its children that errors point at.
#[derive(Clone, Debug, Default)]
pub(crate) struct JointPos {
    pub joint: Option<Position>,
    pub axis: Option<Position>,
    pub limit: Option<Position>,
    pub mimic: Option<Position>,
}

/// The type of a URDF joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum JointKind {
    Revolute,
    Continuous,
    Prismatic,
    Fixed,
    Floating,
    Planar,
    Spherical,
}

impl JointKind {
    /// Every joint type URDF defines.
    const ALL: [Self; 7] = [
        Self::Revolute,
        Self::Continuous,
        Self::Prismatic,
        Self::Fixed,
        Self::Floating,
        Self::Planar,
        Self::Spherical,
    ];

    fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Revolute => "revolute",
            Self::Continuous => "continuous",
            Self::Prismatic => "prismatic",
            Self::Fixed => "fixed",
            Self::Floating => "floating",
            Self::Planar => "planar",
            Self::Spherical => "spherical",
        }
    }
}

/// A joint's `<limit>` as the file's URDF version reads it \[rad, rad/s, rad/s^2\].
///
/// No `<limit>`: every value 0 and no acceleration limit (infinite). Before URDF 1.2 an omitted
/// `lower`/`upper` is 0 and `acceleration` is not part of the format (ignored, infinite); from
/// URDF 1.2 an omitted value means no limit (infinite, `lower` negative).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limit {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub acceleration: f64,
}

/// One `<joint>` as the importer uses it.
#[derive(Clone, Debug)]
pub(crate) struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub parent: String,
    pub child: String,
    /// `<origin>`: the child frame in the parent frame at q = 0 (identity when absent) \[m\].
    pub origin: Isometry3<f64>,
    /// `<axis xyz>` in the joint frame, as written (default `1 0 0`).
    pub axis: [f64; 3],
    pub limit: Limit,
    /// The joint that a `<mimic>` names.
    pub mimic: Option<String>,
}

/// A URDF: the robot's name, its joints in file order, and the positions of the named elements.
#[derive(Clone, Debug, Default)]
pub(crate) struct XmlIndex {
    /// `<robot name>` (empty when absent).
    pub name: String,
    /// `<link name>` to position, and the links in file order.
    pub links: HashMap<String, Position>,
    pub link_order: Vec<String>,
    /// `<joint name>` to positions.
    pub joints: HashMap<String, JointPos>,
    /// The joints in file order.
    pub joint_list: Vec<Joint>,
}

fn pos_of(doc: &roxmltree::Document<'_>, node: roxmltree::Node<'_, '_>) -> Position {
    let p = doc.text_pos_at(node.range().start);
    Position {
        line: p.row as usize,
        col: p.col as usize,
    }
}

/// Parse `text` (the contents of `file`), check what the importer relies on and read the joints.
pub(crate) fn index(file: &str, text: &str) -> Result<XmlIndex, UrdfError> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| {
        let p = e.pos();
        UrdfError::Xml {
            file: file.to_string(),
            pos: Some(Position {
                line: p.row as usize,
                col: p.col as usize,
            }),
            // roxmltree ends its message with " at ROW:COL"; the position is reported already
            message: {
                let m = e.to_string();
                let suffix = format!(" at {}:{}", p.row, p.col);
                m.strip_suffix(&suffix).map(str::to_string).unwrap_or(m)
            },
        }
    })?;
    let root = doc.root_element();
    let invalid =
        |node: roxmltree::Node<'_, '_>, element: String, message: String| UrdfError::Invalid {
            file: file.to_string(),
            pos: Some(pos_of(&doc, node)),
            element,
            message,
        };
    if root.tag_name().name() != "robot" {
        return Err(invalid(
            root,
            format!("<{}>", root.tag_name().name()),
            "the root element must be <robot>".into(),
        ));
    }
    let version = root
        .attribute("version")
        .and_then(|v| {
            let (a, b) = v.trim().split_once('.')?;
            Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?))
        })
        .unwrap_or((1, 0));
    let mut idx = XmlIndex {
        name: root.attribute("name").unwrap_or_default().to_string(),
        ..Default::default()
    };
    for node in root.children().filter(|n| n.is_element()) {
        match node.tag_name().name() {
            "link" => {
                let name = node.attribute("name").ok_or_else(|| {
                    invalid(node, "<link>".into(), "has no `name` attribute".into())
                })?;
                let p = pos_of(&doc, node);
                if let Some(first) = idx.links.insert(name.to_string(), p) {
                    return Err(invalid(
                        node,
                        format!("link `{name}`"),
                        format!("duplicate link name (first defined at line {})", first.line),
                    ));
                }
                idx.link_order.push(name.to_string());
            }
            "joint" => {
                let name = node.attribute("name").ok_or_else(|| {
                    invalid(node, "<joint>".into(), "has no `name` attribute".into())
                })?;
                let element = format!("joint `{name}`");
                let kind = node.attribute("type").ok_or_else(|| {
                    invalid(node, element.clone(), "has no `type` attribute".into())
                })?;
                let Some(kind) = JointKind::parse(kind) else {
                    return Err(invalid(
                        node,
                        element,
                        format!(
                            "unknown joint type `{kind}` (URDF types: {})",
                            JointKind::ALL.map(JointKind::as_str).join(", ")
                        ),
                    ));
                };
                let mut jp = JointPos {
                    joint: Some(pos_of(&doc, node)),
                    ..Default::default()
                };
                let mut links = [String::new(), String::new()];
                for (role, link) in ["parent", "child"].into_iter().zip(&mut links) {
                    let child = node
                        .children()
                        .find(|c| c.is_element() && c.tag_name().name() == role)
                        .ok_or_else(|| {
                            invalid(node, element.clone(), format!("has no <{role}> element"))
                        })?;
                    *link = child
                        .attribute("link")
                        .ok_or_else(|| {
                            invalid(
                                child,
                                element.clone(),
                                format!("<{role}> has no `link` attribute"),
                            )
                        })?
                        .to_string();
                }
                let [parent, child] = links;
                let mut joint = Joint {
                    name: name.to_string(),
                    kind,
                    parent,
                    child,
                    origin: Isometry3::identity(),
                    axis: [1.0, 0.0, 0.0],
                    limit: Limit {
                        lower: 0.0,
                        upper: 0.0,
                        velocity: 0.0,
                        acceleration: f64::INFINITY,
                    },
                    mimic: None,
                };
                // the first of each element counts, as in urdfdom
                let mut origin = false;
                for c in node.children().filter(|c| c.is_element()) {
                    let bad = |m: String| invalid(c, element.clone(), m);
                    match c.tag_name().name() {
                        "origin" if !origin => {
                            origin = true;
                            joint.origin = read_origin(c, version).map_err(bad)?;
                        }
                        "axis" if jp.axis.is_none() => {
                            jp.axis = Some(pos_of(&doc, c));
                            joint.axis = floats::<3>(c, "xyz")
                                .map_err(bad)?
                                .ok_or_else(|| bad("<axis> has no `xyz` attribute".into()))?;
                        }
                        "limit" if jp.limit.is_none() => {
                            jp.limit = Some(pos_of(&doc, c));
                            joint.limit = read_limit(c, version).map_err(bad)?;
                        }
                        "mimic" if jp.mimic.is_none() => {
                            jp.mimic = Some(pos_of(&doc, c));
                            joint.mimic = Some(
                                c.attribute("joint")
                                    .ok_or_else(|| bad("<mimic> has no `joint` attribute".into()))?
                                    .to_string(),
                            );
                        }
                        _ => {}
                    }
                }
                idx.joint_list.push(joint);
                if let Some(first) = idx.joints.insert(name.to_string(), jp) {
                    return Err(invalid(
                        node,
                        element,
                        format!(
                            "duplicate joint name (first defined at line {})",
                            first.joint.map(|p| p.line).unwrap_or(0)
                        ),
                    ));
                }
            }
            _ => {}
        }
    }
    Ok(idx)
}

/// An optional attribute that, when present, must hold `N` numbers (infinite allowed, NaN not).
fn floats<const N: usize>(
    node: roxmltree::Node<'_, '_>,
    attr: &str,
) -> Result<Option<[f64; N]>, String> {
    let Some(v) = node.attribute(attr) else {
        return Ok(None);
    };
    let mut out = [0.0; N];
    let mut count = 0;
    let mut ok = true;
    for word in v.split_whitespace() {
        match word.parse::<f64>() {
            Ok(x) if !x.is_nan() && count < N => out[count] = x,
            _ => ok = false,
        }
        count += 1;
    }
    if ok && count == N {
        Ok(Some(out))
    } else {
        Err(format!(
            "<{}> attribute `{attr}` must be {N} number{}, got \"{v}\"",
            node.tag_name().name(),
            if N == 1 { "" } else { "s" }
        ))
    }
}

/// `<origin xyz rpy>` (or, from URDF 1.1, `quat_xyzw` instead of `rpy`, normalised; before
/// 1.1 `quat_xyzw` is not part of the format and is ignored, as urdfdom does).
fn read_origin(c: roxmltree::Node<'_, '_>, version: (u32, u32)) -> Result<Isometry3<f64>, String> {
    let [x, y, z] = floats::<3>(c, "xyz")?.unwrap_or([0.0; 3]);
    let rpy = floats::<3>(c, "rpy")?;
    let quat = if version >= (1, 1) {
        floats::<4>(c, "quat_xyzw")?
    } else {
        None
    };
    let rotation = match (rpy, quat) {
        (Some(_), Some(_)) => {
            return Err("<origin> has both `rpy` and `quat_xyzw`: give one of them".into())
        }
        (_, Some([qx, qy, qz, qw])) => {
            let q = Quaternion::new(qw, qx, qy, qz);
            let norm = q.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(format!(
                    "<origin> attribute `quat_xyzw` must be a nonzero finite quaternion, got {:?}",
                    [qx, qy, qz, qw]
                ));
            }
            UnitQuaternion::from_quaternion(q)
        }
        (rpy, None) => {
            let [r, p, yaw] = rpy.unwrap_or([0.0; 3]);
            from_rpy(r, p, yaw)
        }
    };
    Ok(Isometry3::from_parts(Translation3::new(x, y, z), rotation))
}

/// `<limit>` by the rules of the file's URDF version (see [`Limit`]); from URDF 1.2 a negative
/// effort, velocity, acceleration, deceleration or jerk and `upper < lower` are errors.
fn read_limit(c: roxmltree::Node<'_, '_>, version: (u32, u32)) -> Result<Limit, String> {
    let one = |attr: &str| floats::<1>(c, attr).map(|v| v.map(|[x]| x));
    let lower = one("lower")?;
    let upper = one("upper")?;
    let velocity = one("velocity")?;
    let effort = one("effort")?;
    let acceleration = one("acceleration")?;
    let deceleration = one("deceleration")?;
    let jerk = one("jerk")?;
    if version < (1, 2) {
        let velocity = velocity.ok_or_else(|| {
            "<limit> has no `velocity` attribute (required before URDF 1.2)".to_string()
        })?;
        return Ok(Limit {
            lower: lower.unwrap_or(0.0),
            upper: upper.unwrap_or(0.0),
            velocity,
            acceleration: f64::INFINITY,
        });
    }
    if let (Some(l), Some(u)) = (lower, upper) {
        if u < l {
            return Err(format!(
                "<limit> upper ({u}) is below lower ({l}) (an error from URDF 1.2)"
            ));
        }
    }
    for (attr, v) in [
        ("effort", effort),
        ("velocity", velocity),
        ("acceleration", acceleration),
        ("deceleration", deceleration),
        ("jerk", jerk),
    ] {
        if let Some(v) = v.filter(|v| *v < 0.0) {
            return Err(format!(
                "<limit> `{attr}` ({v}) is negative (an error from URDF 1.2)"
            ));
        }
    }
    Ok(Limit {
        lower: lower.unwrap_or(f64::NEG_INFINITY),
        upper: upper.unwrap_or(f64::INFINITY),
        velocity: velocity.unwrap_or(f64::INFINITY),
        acceleration: acceleration.unwrap_or(f64::INFINITY),
    })
}
