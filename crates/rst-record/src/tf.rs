//! `/tf`: the transforms of every frame of every arm, from the kinematics of each arm's state.

use crate::arm::ArmState;
use crate::msg::{FrameTransformMsg, Time};
use nalgebra::Isometry3;
use serde::Serialize;

/// `/tf` of all arms: world -> base -> link1 .. linkN -> por, and base -> goal.
pub(crate) struct TfMsg<'a> {
    pub t: Time,
    pub arms: &'a [ArmState],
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
    }
}

/// A goal pose with finite numbers only (others get no `/tf` transform).
fn goal_is_finite(g: &Isometry3<f64>) -> bool {
    g.translation.vector.iter().all(|v| v.is_finite())
        && g.rotation.coords.iter().all(|v| v.is_finite())
}
