//! An arm as a run places it: what every part of a run that deals with several arms (the
//! scenario, the recorder, the reports) knows of each.

use crate::ArmModel;
use nalgebra::Isometry3;

/// One arm of a run: its id, the model the run uses for it and where its base stands. The
/// scenario's arm set-up carries one, and the recorder is given one per arm.
#[derive(Clone, Debug)]
pub struct PlacedArm {
    /// Arm id, unique in the run; prefixes its topics and frames (`/left/por`, `left/link3`).
    /// Letters, digits, `_` and `-` only.
    pub id: String,
    /// The arm's model (with the scenario's POR offset already applied).
    pub model: ArmModel,
    /// Pose of the arm's `base` frame in `world` \[m\].
    pub world_from_base: Isometry3<f64>,
}
