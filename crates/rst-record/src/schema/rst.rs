//! The JSON schemas of rst's own messages (`rst.*`): the per-cycle topics of each arm and the
//! inter-arm error.

use super::json::{array, boolean, int, num, numbers, object, quat, rpy, string, with_header, xyz};
use super::names;
use serde_json::{json, Value};

/// Schema of `/<arm>/joint_state`.
pub fn joint_state_schema() -> Value {
    object(
        Some(names::JOINT_STATE),
        "Joint state of one arm at one cycle; arrays have one entry per joint, base to tip",
        with_header(vec![
            ("position", numbers("Actual (true) joint angles q [rad]")),
            ("velocity", numbers("Actual joint rates qd [rad/s]")),
            (
                "commanded_velocity",
                numbers("Joint rates commanded by the resolver this cycle [rad/s]"),
            ),
            (
                "sensed_position",
                numbers("Joint angles as the controller sensed them [rad]"),
            ),
            (
                "sensed_velocity",
                numbers("Joint rates as the controller sensed them [rad/s]"),
            ),
            (
                "flags",
                array(
                    json!({"type": "integer"}),
                    "Plant event bits per joint: 1 at low stop, 2 at high stop, 4 hit a stop \
                     this step, 8 rate limited, 16 acceleration limited, 32 sensor dropout",
                ),
            ),
            (
                "at_stop",
                array(
                    json!({"type": "boolean"}),
                    "Joint rests on a hardstop (flags bit 1 or 2)",
                ),
            ),
            (
                "rate_limited",
                array(
                    json!({"type": "boolean"}),
                    "The plant's rate limit clipped the joint this step (flags bit 8)",
                ),
            ),
        ]),
    )
}

/// Schema of `/<arm>/por`.
pub fn por_schema() -> Value {
    object(
        Some(names::POR_STATE),
        "Point of resolution (POR) of one arm at one cycle, in `world` (z up). Actual values \
         come from forward kinematics of the actual joint angles; commanded values are the \
         command source's twist rotated from `base` into `world`. Non-finite values are null.",
        with_header(vec![
            ("frame_id", string("Frame of every vector here: `world`")),
            (
                "valid",
                boolean("False when the actual joint angles were not finite"),
            ),
            ("position", xyz("Actual POR position in world", "m")),
            ("orientation", quat("Actual POR orientation in world")),
            (
                "rpy_rad",
                rpy("Actual POR orientation as roll, pitch, yaw (R = Rz Ry Rx)"),
            ),
            (
                "velocity",
                xyz("Actual POR linear velocity J(q) qd, in world", "m/s"),
            ),
            (
                "angular_velocity",
                xyz("Actual POR angular velocity J(q) qd, in world", "rad/s"),
            ),
            ("speed_m_s", num("Norm of `velocity` [m/s]")),
            (
                "angular_speed_rad_s",
                num("Norm of `angular_velocity` [rad/s]"),
            ),
            (
                "commanded_velocity",
                xyz("Commanded POR linear velocity, in world", "m/s"),
            ),
            (
                "commanded_angular_velocity",
                xyz("Commanded POR angular velocity, in world", "rad/s"),
            ),
            (
                "mask",
                array(
                    json!({"type": "boolean"}),
                    "Task rows the resolver must meet, [vx, vy, vz, wx, wy, wz] in base",
                ),
            ),
            (
                "status",
                string(
                    "Command status: idle, accelerating, cruise, decelerating, arrived, stalled, \
                     streaming",
                ),
            ),
            (
                "status_code",
                int("Command status as a number, in the order of `status` (idle = 0)"),
            ),
            ("has_goal", boolean("The command source has a goal pose")),
            (
                "goal_index",
                int("Index of the current goal in a waypoint list"),
            ),
            (
                "goal",
                object(
                    None,
                    "Goal pose of the POR in world (zero and identity without a goal)",
                    vec![
                        ("position", xyz("Goal position in world", "m")),
                        ("orientation", quat("Goal orientation in world")),
                        ("rpy_rad", rpy("Goal orientation as roll, pitch, yaw")),
                    ],
                ),
            ),
            (
                "position_error_m",
                num("Remaining position error to the goal as the command source computed it [m]"),
            ),
            (
                "angle_error_rad",
                num("Remaining attitude error to the goal as the command source computed it [rad]"),
            ),
            (
                "actual_position_error_m",
                num("|p_goal - p_actual| from the actual pose [m] (0 without a goal)"),
            ),
            (
                "actual_angle_error_rad",
                num("|rotvec(R_goal R_actual^T)| from the actual pose [rad] (0 without a goal)"),
            ),
        ]),
    )
}

/// Schema of `/<arm>/resolver`.
pub fn resolver_schema() -> Value {
    object(
        Some(names::RESOLVER),
        "Redundancy-resolution diagnostics of one arm at one cycle. Non-finite values (a \
         condition number at a singularity) are null.",
        with_header(vec![
            (
                "weights",
                numbers("Diagonal of the weighting matrix A used this cycle (dimensionless)"),
            ),
            (
                "sigma_min",
                num("Smallest singular value of the weighted Jacobian J A^-1/2 (active rows)"),
            ),
            (
                "condition",
                num("Condition number sigma_max / sigma_min of the weighted Jacobian"),
            ),
            (
                "manipulability",
                num("sqrt(det(J J^T)) of the unweighted Jacobian (active rows)"),
            ),
            (
                "residual",
                num("|J qd - xdot| over the active rows after all alterations (mixed SI)"),
            ),
            (
                "rate_scale",
                num("Factor in (0, 1] applied to all rates to respect rate limits (1 = none)"),
            ),
            ("damping", num("Damping factor lambda used (0 = exact law)")),
            (
                "at_stop",
                array(
                    json!({"type": "boolean"}),
                    "Per joint: at a hardstop and commanded into it",
                ),
            ),
            (
                "reasons",
                int(
                    "Reason bits: 1 damped, 2 rate_limited, 4 at_stop, 8 residual, \
                     16 non_finite_input, 32 near_singular, 64 masked, 128 joint_locked",
                ),
            ),
            (
                "reason_names",
                array(json!({"type": "string"}), "Names of the set reason bits"),
            ),
        ]),
    )
}

/// Schema of `/<arm>/events`.
pub fn events_schema() -> Value {
    object(
        Some(names::EVENTS),
        "Events of one arm at one cycle; a message is written only on cycles with events",
        with_header(vec![(
            "events",
            array(
                object(
                    None,
                    "One event",
                    vec![
                        (
                            "kind",
                            string(
                                "hit_stop, stop_begin, stop_end, rate_limit_begin, \
                                 rate_limit_end, accel_limit_begin, accel_limit_end, \
                                 sensor_dropout_begin, sensor_dropout_end, reason_begin, \
                                 reason_end, status",
                            ),
                        ),
                        (
                            "joint",
                            int("Joint index, 0 = joint 1; -1 for arm-level events"),
                        ),
                        (
                            "joint_name",
                            string("Joint name from the model ('' for arm-level)"),
                        ),
                        (
                            "detail",
                            string(
                                "low or high for stops; the reason name; the new command \
                                 status",
                            ),
                        ),
                        (
                            "value",
                            num("Actual joint angle [rad] for joint events, else 0"),
                        ),
                    ],
                ),
                "Events of this cycle, joint events first, in joint order",
            ),
        )]),
    )
}

/// Schema of `/coordination/error`.
pub fn coordination_schema() -> Value {
    coordination_schema_with(
        names::COORDINATION,
        "Error of one arm's POR against the reference arm's",
        "POR errors between the reference arm (arm 0) and every other arm, in world",
        vec![],
        vec![],
    )
}

/// Schema of `/coordination/error` in a cooperative run: every field of
/// [`coordination_schema`], and the relative grasp errors of the holding arms.
pub fn cooperative_coordination_schema() -> Value {
    let pair_grasp = vec![
        (
            "grasp_position_error_m",
            num(
                "Position error of this arm's grasp seen from the reference grasp against the \
                 held relative pose, from the actual poses [m] (null when the arm holds \
                 nothing or is the grasp reference)",
            ),
        ),
        (
            "grasp_attitude_error_rad",
            num("Attitude error of the same relative grasp pose, actual [rad]"),
        ),
        (
            "sensed_grasp_position_error_m",
            num("Grasp position error from the sensed poses [m]"),
        ),
        (
            "sensed_grasp_attitude_error_rad",
            num("Grasp attitude error from the sensed poses [rad]"),
        ),
    ];
    let grasp =
        vec![
        (
            "grasp_reference_arm",
            string("Id of the reference of the grasp errors (the cooperation's first arm)"),
        ),
        (
            "grasp_position_error_m",
            num("Largest position error, over the other holding arms, of the pose of its grasp \
                 seen from the reference grasp against the held one, from the actual POR \
                 poses [m]"),
        ),
        (
            "grasp_attitude_error_rad",
            num("Largest attitude error of the same, from the actual POR poses [rad]"),
        ),
        (
            "sensed_grasp_position_error_m",
            num("Largest grasp position error from the sensed POR poses [m]"),
        ),
        (
            "sensed_grasp_attitude_error_rad",
            num("Largest grasp attitude error from the sensed POR poses [rad]"),
        ),
    ];
    coordination_schema_with(
        names::COOPERATIVE_COORDINATION,
        "Error of one arm's POR against the reference arm's, and of its grasp",
        "POR errors between the reference arm (arm 0) and every other arm, in world, and the \
         relative grasp errors of the arms holding the object",
        pair_grasp,
        grasp,
    )
}

/// The coordination schema named `name`, with `pair_extra` after the fields of a pair and
/// `extra` after the top-level fields.
fn coordination_schema_with(
    name: &str,
    pair_desc: &str,
    desc: &str,
    pair_extra: Vec<(&'static str, Value)>,
    extra: Vec<(&'static str, Value)>,
) -> Value {
    let mut pair_fields = vec![
        ("arm", string("Arm id")),
        ("position_m", num("|p_arm - p_ref| in world [m]")),
        ("attitude_rad", num("Angle of R_arm R_ref^T [rad]")),
        ("delta", xyz("p_arm - p_ref in world", "m")),
        (
            "position_drift_m",
            num("|d - d_0|, d = p_arm - p_ref, d_0 its value at the first cycle [m]"),
        ),
        (
            "attitude_drift_rad",
            num(
                "Angle of (R_arm R_ref^T)(R_arm,0 R_ref,0^T)^T: change since the first cycle [rad]",
            ),
        ),
    ];
    pair_fields.extend(pair_extra);
    let pair = object(None, pair_desc, pair_fields);
    let mut fields = with_header(vec![
        ("reference_arm", string("Id of arm 0, the reference")),
        (
            "position_m",
            num("Largest |p_arm - p_ref| over the other arms [m]"),
        ),
        (
            "attitude_rad",
            num("Largest rotation angle between the arm's and the reference's POR [rad]"),
        ),
        (
            "position_rms_m",
            num("RMS over the cycles so far of `position_m` [m]"),
        ),
        (
            "attitude_rms_rad",
            num("RMS over the cycles so far of `attitude_rad` [rad]"),
        ),
        (
            "position_drift_m",
            num("Largest `position_drift_m` over the other arms [m]"),
        ),
        (
            "attitude_drift_rad",
            num("Largest `attitude_drift_rad` over the other arms [rad]"),
        ),
        (
            "pairs",
            array(pair, "One entry per other arm, in setup order"),
        ),
    ]);
    fields.extend(extra);
    object(Some(name), desc, fields)
}

/// Schema of `/object/pose` (cooperative runs).
pub fn object_pose_schema() -> Value {
    object(
        Some(names::OBJECT_POSE),
        "The object the cooperating arms hold, in `world` (z up): its pose as the absolute \
         pose of the arms' POR poses (rst_coordinate::CooperativeSpace::absolute_pose), from \
         the actual and from the sensed joint angles, and the coordinator's object command. \
         Non-finite values are null.",
        with_header(vec![
            ("frame_id", string("Frame of every vector here: `world`")),
            (
                "valid",
                boolean("False when a holding arm's actual joint angles were not finite"),
            ),
            (
                "position",
                xyz("Object position from the actual POR poses, in world", "m"),
            ),
            (
                "orientation",
                quat("Object orientation from the actual POR poses, in world"),
            ),
            (
                "rpy_rad",
                rpy("The same orientation as roll, pitch, yaw (R = Rz Ry Rx)"),
            ),
            (
                "sensed_valid",
                boolean("False when a holding arm's sensed joint angles were not finite"),
            ),
            (
                "sensed_position",
                xyz("Object position from the sensed POR poses, in world", "m"),
            ),
            (
                "sensed_orientation",
                quat("Object orientation from the sensed POR poses, in world"),
            ),
            (
                "sensed_rpy_rad",
                rpy("The sensed orientation as roll, pitch, yaw"),
            ),
            (
                "has_command",
                boolean("An object command was recorded this cycle"),
            ),
            (
                "commanded_velocity",
                xyz(
                    "Commanded linear velocity of the object origin, in world (null without a \
                     command)",
                    "m/s",
                ),
            ),
            (
                "commanded_angular_velocity",
                xyz(
                    "Commanded angular velocity of the object, in world",
                    "rad/s",
                ),
            ),
            (
                "status",
                string(
                    "Object command status: idle, accelerating, cruise, decelerating, arrived, \
                     stalled, streaming ('' without a command)",
                ),
            ),
            (
                "status_code",
                int("Status as a number, idle = 0 .. streaming = 6, -1 without a command"),
            ),
            ("has_goal", boolean("The object command has a goal pose")),
            (
                "goal_index",
                int("Index of the object's current goal in a waypoint list"),
            ),
            (
                "goal",
                object(
                    None,
                    "Goal pose of the object in world (null without a goal)",
                    vec![
                        ("position", xyz("Goal position in world", "m")),
                        ("orientation", quat("Goal orientation in world")),
                        ("rpy_rad", rpy("Goal orientation as roll, pitch, yaw")),
                    ],
                ),
            ),
            (
                "position_error_m",
                num("Remaining position error to the goal as the coordinator computed it [m]"),
            ),
            (
                "angle_error_rad",
                num("Remaining attitude error to the goal as the coordinator computed it [rad]"),
            ),
            (
                "actual_position_error_m",
                num("|p_goal - p_object| from the actual object pose [m] (null without a goal)"),
            ),
            (
                "actual_angle_error_rad",
                num("|rotvec(R_goal R_object^T)| from the actual object pose [rad]"),
            ),
        ]),
    )
}
