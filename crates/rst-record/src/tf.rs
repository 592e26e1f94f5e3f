//! `/tf`: the transforms of every frame of every arm, from the kinematics of each arm's state,
//! and in a cooperative run the object's.

use crate::arm::ArmState;
use crate::msg::{FrameTransformMsg, Time};
use crate::schema::{OBJECT_FRAME, OBJECT_GOAL_FRAME};
use nalgebra::Isometry3;
use serde::Serialize;

/// `/tf` of all arms: world -> base -> link1 .. linkN -> por, and base -> goal; then, in a
/// cooperative run, world -> object and world -> object_goal.
pub(crate) struct TfMsg<'a> {
    pub t: Time,
    pub arms: &'a [ArmState],
    /// The object's frames of a cooperative run (`None` in other runs: no transform).
    pub object: Option<ObjectFrames>,
}

/// The object's poses in `world` for `/tf`, when known and finite.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ObjectFrames {
    /// `world_from_object` (actual), when every holding arm's pose was known.
    pub object: Option<Isometry3<f64>>,
    /// `world_from_object_goal`, while the object command has a goal.
    pub goal: Option<Isometry3<f64>>,
}

impl ObjectFrames {
    /// The `(child frame, world_from_child)` transforms to write, in order.
    fn transforms(&self) -> impl Iterator<Item = (&'static str, &Isometry3<f64>)> {
        let object = self.object.as_ref().map(|o| (OBJECT_FRAME, o));
        let goal = self
            .goal
            .as_ref()
            .filter(|g| goal_is_finite(g))
            .map(|g| (OBJECT_GOAL_FRAME, g));
        object.into_iter().chain(goal)
    }
}

impl Serialize for TfMsg<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut st = s.serialize_struct("FrameTransforms", 1)?;
        st.serialize_field("transforms", &TfList(self))?;
        st.end()
    }
}

struct TfList<'a, 'b>(&'b TfMsg<'a>);

impl Serialize for TfList<'_, '_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        let t = self.0.t;
        let mut seq = s.serialize_seq(None)?;
        for a in self.0.arms {
            let n = a.model.dof();
            seq.serialize_element(&FrameTransformMsg::new(t, "world", &a.frames[0], &a.tf[0]))?;
            if a.valid {
                for k in 1..=n + 1 {
                    seq.serialize_element(&FrameTransformMsg::new(
                        t,
                        &a.frames[k - 1],
                        &a.frames[k],
                        &a.tf[k],
                    ))?;
                }
            }
            if let Some(g) = &a.base_from_goal {
                if goal_is_finite(g) {
                    seq.serialize_element(&FrameTransformMsg::new(
                        t,
                        &a.frames[0],
                        &a.frames[n + 2],
                        g,
                    ))?;
                }
            }
        }
        if let Some(o) = &self.0.object {
            for (child, pose) in o.transforms() {
                seq.serialize_element(&FrameTransformMsg::new(t, "world", child, pose))?;
            }
        }
        seq.end()
    }
}

impl TfMsg<'_> {
    /// `foxglove.FrameTransforms`: the transforms of [`TfList`], in the same order.
    pub fn proto(&self, b: &mut Vec<u8>) {
        let t = self.t;
        for a in self.arms {
            let n = a.model.dof();
            FrameTransformMsg::new(t, "world", &a.frames[0], &a.tf[0]).proto(b, 1);
            if a.valid {
                for k in 1..=n + 1 {
                    FrameTransformMsg::new(t, &a.frames[k - 1], &a.frames[k], &a.tf[k]).proto(b, 1);
                }
            }
            if let Some(g) = &a.base_from_goal {
                if goal_is_finite(g) {
                    FrameTransformMsg::new(t, &a.frames[0], &a.frames[n + 2], g).proto(b, 1);
                }
            }
        }
        if let Some(o) = &self.object {
            for (child, pose) in o.transforms() {
                FrameTransformMsg::new(t, "world", child, pose).proto(b, 1);
            }
        }
    }
}

/// A goal pose with finite numbers only (others get no `/tf` transform).
fn goal_is_finite(g: &Isometry3<f64>) -> bool {
    g.translation.vector.iter().all(|v| v.is_finite())
        && g.rotation.coords.iter().all(|v| v.is_finite())
}
