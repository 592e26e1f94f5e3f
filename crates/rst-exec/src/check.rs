//! Output checks (shape and finiteness) and allocation-free copies of the messages.
//!
//! Every module output is checked right after the call that wrote it: its vectors must have the
//! arm's dof (so the copies below, which require equal shapes, cannot panic) and the values that
//! feed the control loop must be finite.

use rst_core::{ArmCycle, JointCommand, PlantOutput, PoseJacobian, TaskCommand};

/// What is wrong with an output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Bad {
    NonFinite(&'static str),
    Shape {
        field: &'static str,
        expected: usize,
        got: usize,
    },
}

fn finite(field: &'static str, values: &[f64]) -> Result<(), Bad> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Bad::NonFinite(field))
    }
}

fn shape(field: &'static str, expected: usize, got: usize) -> Result<(), Bad> {
    if expected == got {
        Ok(())
    } else {
        Err(Bad::Shape {
            field,
            expected,
            got,
        })
    }
}

/// A command source's output: the twist, the errors and the goal must be finite.
pub(crate) fn task_command(cmd: &TaskCommand) -> Result<(), Bad> {
    finite("twist_por_in_base", cmd.twist_por_in_base.as_slice())?;
    finite("position_error_m", &[cmd.position_error_m])?;
    finite("angle_error_rad", &[cmd.angle_error_rad])?;
    if let Some(goal) = &cmd.goal_in_base {
        finite("goal_in_base", goal.translation.vector.as_slice())?;
        finite("goal_in_base", goal.rotation.coords.as_slice())?;
    }
    Ok(())
}

/// A resolver's output: `qd` and the weights sized by dof and finite; `at_stop` sized by dof.
/// The other diagnostics may be infinite by definition (the condition number at a
/// singularity) and are not checked.
pub(crate) fn joint_command(cmd: &JointCommand, dof: usize) -> Result<(), Bad> {
    shape("qd", dof, cmd.qd.len())?;
    shape("diagnostics.weights", dof, cmd.diagnostics.weights.len())?;
    shape("diagnostics.at_stop", dof, cmd.diagnostics.at_stop.len())?;
    finite("qd", cmd.qd.as_slice())?;
    finite("diagnostics.weights", cmd.diagnostics.weights.as_slice())?;
    Ok(())
}

/// A plant's output: every vector sized by dof and finite.
pub(crate) fn plant_output(out: &PlantOutput, dof: usize) -> Result<(), Bad> {
    shape("actual.q", dof, out.actual.q.len())?;
    shape("actual.qd", dof, out.actual.qd.len())?;
    shape("sensed.q", dof, out.sensed.q.len())?;
    shape("sensed.qd", dof, out.sensed.qd.len())?;
    shape("flags", dof, out.flags.len())?;
    finite("actual.q", out.actual.q.as_slice())?;
    finite("actual.qd", out.actual.qd.as_slice())?;
    finite("sensed.q", out.sensed.q.as_slice())?;
    finite("sensed.qd", out.sensed.qd.as_slice())?;
    Ok(())
}

/// The kinematics stage's output: a finite POR pose and a 6 x dof finite Jacobian.
pub(crate) fn pose_jacobian(kin: &PoseJacobian, dof: usize) -> Result<(), Bad> {
    shape("jac_por_in_base", dof, kin.jac_por_in_base.ncols())?;
    finite(
        "base_from_por",
        kin.base_from_por.translation.vector.as_slice(),
    )?;
    finite(
        "base_from_por",
        kin.base_from_por.rotation.coords.as_slice(),
    )?;
    finite("jac_por_in_base", kin.jac_por_in_base.as_slice())?;
    Ok(())
}

/// Write the plant part of a cycle record (the state at tick k and its flags).
pub(crate) fn cycle_state(dst: &mut ArmCycle, state: &PlantOutput) {
    let PlantOutput {
        actual,
        sensed,
        flags,
    } = state;
    dst.sensed.copy_from(sensed);
    dst.actual.copy_from(actual);
    dst.plant_flags.copy_from_slice(flags);
}

#[cfg(test)]
mod tests {
    use super::*;
    use rst_core::{JointFlags, JointVec, Message, Reasons};

    #[test]
    fn joint_command_copy_is_complete() {
        let mut src = JointCommand::zeros(3);
        src.qd = JointVec::from_vec(vec![1.0, 2.0, 3.0]);
        src.diagnostics.sigma_min = 0.5;
        src.diagnostics.condition = f64::INFINITY;
        src.diagnostics.manipulability = 0.1;
        src.diagnostics.residual = 1e-3;
        src.diagnostics.rate_scale = 0.7;
        src.diagnostics.damping = 0.05;
        src.diagnostics.weights = JointVec::from_vec(vec![1.0, 100.0, 1.0]);
        src.diagnostics.at_stop = vec![false, true, false];
        src.diagnostics.reasons = Reasons::DAMPED | Reasons::AT_STOP;
        let mut dst = JointCommand::zeros(3);
        dst.copy_from_msg(&src);
        assert_eq!(dst, src);
    }

    #[test]
    fn checks_name_the_bad_field() {
        let mut out = PlantOutput::at_rest(&JointVec::zeros(2));
        assert_eq!(plant_output(&out, 2), Ok(()));
        assert_eq!(
            plant_output(&out, 3),
            Err(Bad::Shape {
                field: "actual.q",
                expected: 3,
                got: 2
            })
        );
        out.sensed.qd[1] = f64::NAN;
        assert_eq!(plant_output(&out, 2), Err(Bad::NonFinite("sensed.qd")));
        out.flags.push(JointFlags::default());
        assert!(matches!(
            plant_output(&out, 2),
            Err(Bad::Shape { field: "flags", .. })
        ));

        let mut cmd = TaskCommand::default();
        assert_eq!(task_command(&cmd), Ok(()));
        cmd.twist_por_in_base[4] = f64::NEG_INFINITY;
        assert_eq!(task_command(&cmd), Err(Bad::NonFinite("twist_por_in_base")));

        let mut jc = JointCommand::zeros(2);
        jc.diagnostics.condition = f64::INFINITY; // allowed
        assert_eq!(joint_command(&jc, 2), Ok(()));
        jc.qd[0] = f64::NAN;
        assert_eq!(joint_command(&jc, 2), Err(Bad::NonFinite("qd")));
    }
}
