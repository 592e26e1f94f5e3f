//! Naming the full field path (`joints[1].low_deg`) of an error in a model file.

use rst_core::source::{self, Position, SourceError};

/// Field names of the model file, per level. Kept equal to the serde fields by a unit test.
pub(super) const TOP_FIELDS: &[&str] = &[
    "name",
    "geometry",
    "joints",
    "por_offset_m",
    "motor",
    "sensor",
];
pub(super) const JOINT_FIELDS: &[&str] = &[
    "name",
    "sign",
    "center_deg",
    "low_deg",
    "high_deg",
    "rate_limit_deg_s",
    "accel_limit_deg_s2",
    "inertia_kg_m2",
];
pub(super) const ROW_FIELDS: &[&str] = &[
    "a_m",
    "alpha_deg",
    "d_m",
    "theta_offset_deg",
    "axis",
    "point_m",
];
pub(super) const MOTOR_FIELDS: &[&str] = &["time_constant_ms"];
pub(super) const SENSOR_FIELDS: &[&str] = &["noise_deg", "bias_deg", "quantization_deg"];

/// [`source::ron_error`], with the field given as a full path (`joints[1].low_deg`).
///
/// RON names an unknown or missing field without saying in which list element it is, and
/// names no field at all for a wrong type or length (`por_offset_m: (0.0, 0.0)`). The error's
/// position tells: the path is recovered from the model schema and [`source::locate`].
pub(super) fn ron_error_with_path(
    file: &str,
    text: &str,
    e: &ron::error::SpannedError,
) -> SourceError {
    use ron::Error as E;
    let mut err = source::ron_error(file, e);
    let Some(pos) = err.pos else { return err };
    let in_struct = |outer: &Option<String>, field: &str| -> Option<String> {
        let parent = match outer.as_deref()? {
            "JointSpec" => element_at(text, "joints", pos)?,
            "DhRow" | "AxisRow" => element_at(text, "geometry", pos)?,
            "MotorSpec" => "motor".to_string(),
            "SensorSpec" => "sensor".to_string(),
            _ => return None,
        };
        Some(format!("{parent}.{field}"))
    };
    let path = match &e.code {
        E::NoSuchStructField { found, outer, .. } => in_struct(outer, found),
        E::MissingStructField { field, outer } | E::DuplicateStructField { field, outer } => {
            in_struct(outer, field)
        }
        E::NoSuchEnumVariant { outer, .. } if outer.as_deref() == Some("Geometry") => {
            Some("geometry".to_string())
        }
        // a value of the wrong type or length: name the field being read
        E::ExpectedArray
        | E::ExpectedBoolean
        | E::ExpectedChar
        | E::ExpectedFloat
        | E::FloatUnderscore
        | E::ExpectedInteger
        | E::IntegerOutOfBounds
        | E::InvalidIntegerDigit { .. }
        | E::ExpectedOption
        | E::ExpectedMap
        | E::ExpectedStructLike
        | E::ExpectedNamedStructLike(_)
        | E::ExpectedUnit
        | E::ExpectedString
        | E::InvalidValueForType { .. }
        | E::ExpectedDifferentLength { .. }
        | E::Message(_)
            if err.field.is_none() =>
        {
            path_at(text, pos)
        }
        // syntax errors (a missing comma, trailing characters, ...): the position alone
        _ => None,
    };
    if path.is_some() {
        err.field = path;
    }
    err
}

/// The element `list[i]` of a top-level list field whose start is the last one at or before
/// `pos`, as a path.
fn element_at(text: &str, list: &str, pos: Position) -> Option<String> {
    let last = (0..)
        .map_while(|i| source::locate(text, &format!("{list}[{i}]")).map(|p| (i, p)))
        .take_while(|(_, p)| *p <= pos)
        .last()?;
    Some(format!("{list}[{}]", last.0))
}

/// The deepest model-file field whose name starts at or before `pos` and that encloses it.
fn path_at(text: &str, pos: Position) -> Option<String> {
    let last_before = |candidates: Vec<String>| {
        candidates
            .into_iter()
            .filter_map(|c| {
                source::locate(text, &c)
                    .filter(|p| *p <= pos)
                    .map(|p| (p, c))
            })
            .max_by_key(|(p, _)| *p)
            .map(|(_, c)| c)
    };
    let top = last_before(TOP_FIELDS.iter().map(|f| f.to_string()).collect())?;
    let (parent, fields) = match top.as_str() {
        "joints" => (element_at(text, "joints", pos), JOINT_FIELDS),
        "geometry" => (element_at(text, "geometry", pos), ROW_FIELDS),
        "motor" => (Some(top.clone()), MOTOR_FIELDS),
        "sensor" => (Some(top.clone()), SENSOR_FIELDS),
        _ => return Some(top),
    };
    let Some(parent) = parent else {
        return Some(top);
    };
    let field = last_before(fields.iter().map(|f| format!("{parent}.{f}")).collect());
    Some(field.unwrap_or(parent))
}
