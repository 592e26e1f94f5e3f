//! Building blocks of the JSON schemas: typed properties with descriptions, and object schemas
//! whose properties are all required.

use serde_json::{json, Map, Value};

pub(crate) fn num(desc: &str) -> Value {
    json!({"type": "number", "description": desc})
}
pub(crate) fn int(desc: &str) -> Value {
    json!({"type": "integer", "description": desc})
}
pub(crate) fn boolean(desc: &str) -> Value {
    json!({"type": "boolean", "description": desc})
}
pub(crate) fn string(desc: &str) -> Value {
    json!({"type": "string", "description": desc})
}
pub(crate) fn array(items: Value, desc: &str) -> Value {
    json!({"type": "array", "items": items, "description": desc})
}
pub(crate) fn numbers(desc: &str) -> Value {
    array(json!({"type": "number"}), desc)
}

/// An object schema whose properties are all required, in the given order.
pub(crate) fn object(title: Option<&str>, desc: &str, props: Vec<(&str, Value)>) -> Value {
    let mut properties = Map::new();
    let mut required = Vec::new();
    for (k, v) in props {
        required.push(Value::String(k.to_string()));
        properties.insert(k.to_string(), v);
    }
    let mut m = Map::new();
    if let Some(t) = title {
        m.insert("title".into(), Value::String(t.into()));
    }
    m.insert("description".into(), Value::String(desc.into()));
    m.insert("type".into(), Value::String("object".into()));
    m.insert("properties".into(), Value::Object(properties));
    m.insert("required".into(), Value::Array(required));
    Value::Object(m)
}

pub(crate) fn time(desc: &str) -> Value {
    json!({
        "type": "object",
        "title": "time",
        "description": desc,
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        },
        "required": ["sec", "nsec"]
    })
}

pub(crate) fn duration(desc: &str) -> Value {
    json!({
        "type": "object",
        "title": "duration",
        "description": desc,
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

pub(crate) fn sim_timestamp() -> Value {
    time("Sim time of the cycle, tick * dt_ns (the message's log time)")
}

pub(crate) fn xyz(desc: &str, unit: &str) -> Value {
    object(
        None,
        desc,
        vec![
            ("x", num(&format!("x [{unit}]"))),
            ("y", num(&format!("y [{unit}]"))),
            ("z", num(&format!("z [{unit}]"))),
        ],
    )
}

pub(crate) fn quat(desc: &str) -> Value {
    object(
        None,
        desc,
        vec![
            ("x", num("x")),
            ("y", num("y")),
            ("z", num("z")),
            ("w", num("w")),
        ],
    )
}

pub(crate) fn rpy(desc: &str) -> Value {
    object(
        None,
        desc,
        vec![
            ("roll", num("about fixed X [rad]")),
            ("pitch", num("about fixed Y [rad]")),
            ("yaw", num("about fixed Z [rad]")),
        ],
    )
}

pub(crate) fn cycle_header() -> Vec<(&'static str, Value)> {
    vec![
        ("timestamp", sim_timestamp()),
        ("tick", int("Cycle index (authoritative clock)")),
        ("t_s", num("Sim time of the cycle [s], tick * dt")),
    ]
}

pub(crate) fn with_header(mut rest: Vec<(&'static str, Value)>) -> Vec<(&'static str, Value)> {
    let mut v = cycle_header();
    v.append(&mut rest);
    v
}
