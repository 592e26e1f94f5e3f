//! The `/scene` message: a `foxglove.SceneUpdate` that draws every arm from its model.
//!
//! Every entity is attached to one of the arm's frames in `/tf` (`frame_locked: true`) and
//! has a stable id, so re-sending the same update only refreshes it. Geometry comes from the
//! model alone: a link is a cylinder from a joint frame's origin to the next joint frame's
//! origin (zero-length segments are skipped), a joint is a short, wider cylinder along its
//! axis, the POR is a sphere with an axis triad, and the goal is a translucent sphere with a
//! larger triad. In a cooperative run the held object is a translucent box on the `object`
//! frame.

use crate::msg::Time;
use nalgebra::{UnitQuaternion, Vector3};
use rst_kinematics::ArmModel;
use serde_json::{json, Value};

/// Link diameter \[m\].
const LINK_DIAMETER_M: f64 = 0.07;
/// Joint housing diameter and length \[m\].
const JOINT_DIAMETER_M: f64 = 0.11;
const JOINT_LENGTH_M: f64 = 0.13;
/// Segments shorter than this are not drawn \[m\].
const MIN_SEGMENT_M: f64 = 1e-6;

/// Arm colours, by arm index (cycled).
const PALETTE: [(f64, f64, f64); 6] = [
    (0.12, 0.47, 0.71),
    (1.0, 0.5, 0.05),
    (0.17, 0.63, 0.17),
    (0.84, 0.15, 0.16),
    (0.58, 0.4, 0.74),
    (0.55, 0.34, 0.29),
];

/// Colour of the held object's box: cyan, translucent (none of the arm colours).
const OBJECT_COLOR: (f64, f64, f64, f64) = (0.09, 0.75, 0.81, 0.45);

fn color(r: f64, g: f64, b: f64, a: f64) -> Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

fn v3(v: &Vector3<f64>) -> Value {
    json!({"x": v.x, "y": v.y, "z": v.z})
}

fn quat(q: &UnitQuaternion<f64>) -> Value {
    json!({"x": q.i, "y": q.j, "z": q.k, "w": q.w})
}

fn pose(p: &Vector3<f64>, q: &UnitQuaternion<f64>) -> Value {
    json!({"position": v3(p), "orientation": quat(q)})
}

/// Rotation taking +z onto `dir` (any rotation by pi about x when `dir` is -z).
fn z_onto(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::z(), dir).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// A cylinder from `from` to `to` in the entity's frame.
fn segment(from: &Vector3<f64>, to: &Vector3<f64>, diameter: f64, c: Value) -> Option<Value> {
    let d = to - from;
    let len = d.norm();
    if len < MIN_SEGMENT_M {
        return None;
    }
    let mid = from + d * 0.5;
    Some(json!({
        "pose": pose(&mid, &z_onto(&d)),
        "size": {"x": diameter, "y": diameter, "z": len},
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": c
    }))
}

/// Arrows along x, y, z (red, green, blue) of length `len` from the frame origin.
fn triad(len: f64, alpha: f64) -> Vec<Value> {
    let x = UnitQuaternion::identity();
    let y = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    let z = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2);
    [
        (x, color(0.9, 0.1, 0.1, alpha)),
        (y, color(0.1, 0.8, 0.1, alpha)),
        (z, color(0.1, 0.3, 0.95, alpha)),
    ]
    .into_iter()
    .map(|(q, c)| {
        json!({
            "pose": pose(&Vector3::zeros(), &q),
            "shaft_length": len * 0.8,
            "shaft_diameter": len * 0.08,
            "head_length": len * 0.2,
            "head_diameter": len * 0.16,
            "color": c
        })
    })
    .collect()
}

struct Parts {
    arrows: Vec<Value>,
    cubes: Vec<Value>,
    spheres: Vec<Value>,
    cylinders: Vec<Value>,
    texts: Vec<Value>,
}

impl Parts {
    fn new() -> Self {
        Self {
            arrows: vec![],
            cubes: vec![],
            spheres: vec![],
            cylinders: vec![],
            texts: vec![],
        }
    }

    fn entity(self, t: Time, frame: &str, id: &str, arm: &str) -> Value {
        json!({
            "timestamp": {"sec": t.sec, "nsec": t.nsec},
            "frame_id": frame,
            "id": id,
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": true,
            "metadata": [{"key": "arm", "value": arm}],
            "arrows": self.arrows,
            "cubes": self.cubes,
            "spheres": self.spheres,
            "cylinders": self.cylinders,
            "lines": [],
            "triangles": [],
            "texts": self.texts,
            "models": []
        })
    }
}

/// What the scene needs of one arm.
pub(crate) struct SceneArm<'a> {
    pub index: usize,
    pub id: &'a str,
    pub model: &'a ArmModel,
    /// Frame names: base, link1..linkN, por, goal.
    pub frames: &'a [String],
    pub has_goal: bool,
    /// The previous scene drew a goal that is gone now: delete it.
    pub delete_goal: bool,
}

/// What the scene needs of the held object of a cooperative run.
pub(crate) struct SceneObject<'a> {
    /// Edge lengths of the box along the `object` frame's x, y, z \[m\].
    pub size_m: [f64; 3],
    /// Ids of the holding arms, comma-separated (the entity's metadata).
    pub arms: &'a str,
}

/// The whole `/scene` update at sim time `t`; with `object`, the object's box last.
pub(crate) fn scene_update(
    t: Time,
    arms: &[SceneArm<'_>],
    object: Option<&SceneObject<'_>>,
) -> Value {
    let mut entities = Vec::new();
    let mut deletions = Vec::new();
    for arm in arms {
        let (r, g, b) = PALETTE[arm.index % PALETTE.len()];
        let link_color = color(r, g, b, 1.0);
        let joint_color = color(r * 0.45, g * 0.45, b * 0.45, 1.0);
        let n = arm.model.dof();
        let zero = Vector3::zeros();

        // base: a block at the base origin, the segment to joint 1's origin, and a label
        let mut base = Parts::new();
        base.cubes.push(json!({
            "pose": pose(&Vector3::new(0.0, 0.0, -0.06), &UnitQuaternion::identity()),
            "size": {"x": 0.2, "y": 0.2, "z": 0.12},
            "color": color(0.35, 0.35, 0.38, 1.0)
        }));
        let first = arm.model.fixed_transform(0).translation.vector;
        if let Some(c) = segment(&zero, &first, LINK_DIAMETER_M, link_color.clone()) {
            base.cylinders.push(c);
        }
        base.texts.push(json!({
            "pose": pose(&Vector3::new(0.0, 0.0, -0.22), &UnitQuaternion::identity()),
            "billboard": true,
            "font_size": 14.0,
            "scale_invariant": true,
            "color": color(r, g, b, 1.0),
            "text": arm.id
        }));
        entities.push(base.entity(t, &arm.frames[0], &arm.frames[0], arm.id));

        // links 1..n: the joint housing along the joint axis and the segment to the next origin
        for i in 0..n {
            let mut link = Parts::new();
            let axis = arm.model.joint_axis(i).into_inner();
            let half = axis * (JOINT_LENGTH_M * 0.5);
            if let Some(c) = segment(&-half, &half, JOINT_DIAMETER_M, joint_color.clone()) {
                link.cylinders.push(c);
            }
            let next = if i + 1 < n {
                arm.model.fixed_transform(i + 1).translation.vector
            } else {
                arm.model.por_offset_m()
            };
            if let Some(c) = segment(&zero, &next, LINK_DIAMETER_M, link_color.clone()) {
                link.cylinders.push(c);
            }
            let frame = &arm.frames[i + 1];
            entities.push(link.entity(t, frame, frame, arm.id));
        }

        // POR: a sphere and a small triad
        let mut por = Parts::new();
        por.spheres.push(json!({
            "pose": pose(&zero, &UnitQuaternion::identity()),
            "size": {"x": 0.05, "y": 0.05, "z": 0.05},
            "color": color(1.0, 0.85, 0.1, 1.0)
        }));
        por.arrows = triad(0.12, 1.0);
        let frame = &arm.frames[n + 1];
        entities.push(por.entity(t, frame, frame, arm.id));

        // goal: a translucent sphere and a larger triad, while there is a goal
        let goal_frame = &arm.frames[n + 2];
        if arm.has_goal {
            let mut goal = Parts::new();
            goal.spheres.push(json!({
                "pose": pose(&zero, &UnitQuaternion::identity()),
                "size": {"x": 0.07, "y": 0.07, "z": 0.07},
                "color": color(r, g, b, 0.35)
            }));
            goal.arrows = triad(0.2, 0.6);
            entities.push(goal.entity(t, goal_frame, goal_frame, arm.id));
        } else if arm.delete_goal {
            deletions.push(json!({
                "timestamp": {"sec": t.sec, "nsec": t.nsec},
                "type": 0,
                "id": goal_frame
            }));
        }
    }
    if let Some(o) = object {
        entities.push(object_entity(t, o));
    }
    json!({"deletions": deletions, "entities": entities})
}

/// The held object: a translucent box of its size centred on the `object` frame's origin, and
/// a small triad.
fn object_entity(t: Time, o: &SceneObject<'_>) -> Value {
    let frame = crate::schema::OBJECT_FRAME;
    let (r, g, b, a) = OBJECT_COLOR;
    let mut parts = Parts::new();
    parts.cubes.push(json!({
        "pose": pose(&Vector3::zeros(), &UnitQuaternion::identity()),
        "size": {"x": o.size_m[0], "y": o.size_m[1], "z": o.size_m[2]},
        "color": color(r, g, b, a)
    }));
    parts.arrows = triad(0.1, 0.8);
    let mut entity = parts.entity(t, frame, frame, "");
    entity["metadata"] = json!([{"key": "arms", "value": o.arms}]);
    entity
}
