//! The JSON schemas of Foxglove's messages the recorder writes (`foxglove.FrameTransforms`,
//! `foxglove.SceneUpdate`, `foxglove.Log`), after Foxglove's published JSON schemas: the
//! fields this recorder fills.

use super::json::{duration, time};
use super::names;
use serde_json::{json, Value};

fn fg_vector3(desc: &str) -> Value {
    json!({
        "title": "foxglove.Vector3",
        "description": desc,
        "type": "object",
        "properties": {
            "x": {"type": "number", "description": "x coordinate length"},
            "y": {"type": "number", "description": "y coordinate length"},
            "z": {"type": "number", "description": "z coordinate length"}
        }
    })
}

fn fg_point3() -> Value {
    json!({
        "title": "foxglove.Point3",
        "description": "A point representing a position in 3D space",
        "type": "object",
        "properties": {
            "x": {"type": "number", "description": "x coordinate position"},
            "y": {"type": "number", "description": "y coordinate position"},
            "z": {"type": "number", "description": "z coordinate position"}
        }
    })
}

fn fg_quaternion(desc: &str) -> Value {
    json!({
        "title": "foxglove.Quaternion",
        "description": desc,
        "type": "object",
        "properties": {
            "x": {"type": "number", "description": "x value"},
            "y": {"type": "number", "description": "y value"},
            "z": {"type": "number", "description": "z value"},
            "w": {"type": "number", "description": "w value"}
        }
    })
}

fn fg_color(desc: &str) -> Value {
    json!({
        "title": "foxglove.Color",
        "description": desc,
        "type": "object",
        "properties": {
            "r": {"type": "number", "description": "Red value between 0 and 1"},
            "g": {"type": "number", "description": "Green value between 0 and 1"},
            "b": {"type": "number", "description": "Blue value between 0 and 1"},
            "a": {"type": "number", "description": "Alpha value between 0 and 1"}
        }
    })
}

fn fg_pose(desc: &str) -> Value {
    json!({
        "title": "foxglove.Pose",
        "description": desc,
        "type": "object",
        "properties": {
            "position": fg_vector3("Point denoting position in 3D space"),
            "orientation": fg_quaternion("Quaternion denoting orientation in 3D space")
        }
    })
}

fn fg_sized_primitive(title: &str, desc: &str, size_desc: &str) -> Value {
    json!({
        "title": title,
        "description": desc,
        "type": "object",
        "properties": {
            "pose": fg_pose("Position of the center and orientation"),
            "size": fg_vector3(size_desc),
            "color": fg_color("Color")
        }
    })
}

/// Schema of `/tf` (`foxglove.FrameTransforms`).
pub fn frame_transforms_schema() -> Value {
    json!({
        "title": names::FRAME_TRANSFORMS,
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "description": "Array of transforms",
                "items": {
                    "title": "foxglove.FrameTransform",
                    "description": "A transform between two reference frames in 3D space",
                    "type": "object",
                    "properties": {
                        "timestamp": time("Timestamp of transform"),
                        "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                        "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                        "translation": fg_vector3("Translation component of the transform"),
                        "rotation": fg_quaternion("Rotation component of the transform")
                    }
                }
            }
        }
    })
}

/// Schema of `/scene` (`foxglove.SceneUpdate`).
pub fn scene_update_schema() -> Value {
    let deletion = json!({
        "title": "foxglove.SceneEntityDeletion",
        "description": "Command to remove previously published entities",
        "type": "object",
        "properties": {
            "timestamp": time("Only matching entities earlier than this timestamp will be deleted"),
            "type": {
                "title": "foxglove.SceneEntityDeletionType",
                "description": "Type of deletion action to perform",
                "oneOf": [
                    {"title": "MATCHING_ID", "const": 0, "description": "Delete the entity with the provided id"},
                    {"title": "ALL", "const": 1, "description": "Delete all entities on the topic"}
                ]
            },
            "id": {"type": "string", "description": "Identifier which must match if type is MATCHING_ID"}
        }
    });
    let arrow = json!({
        "title": "foxglove.ArrowPrimitive",
        "description": "A primitive representing an arrow",
        "type": "object",
        "properties": {
            "pose": fg_pose("Position of the arrow's tail and orientation; identity points along +x"),
            "shaft_length": {"type": "number", "description": "Length of the arrow shaft"},
            "shaft_diameter": {"type": "number", "description": "Diameter of the arrow shaft"},
            "head_length": {"type": "number", "description": "Length of the arrow head"},
            "head_diameter": {"type": "number", "description": "Diameter of the arrow head"},
            "color": fg_color("Color of the arrow")
        }
    });
    let cylinder = json!({
        "title": "foxglove.CylinderPrimitive",
        "description": "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        "type": "object",
        "properties": {
            "pose": fg_pose("Center of the cylinder; the flat faces are perpendicular to z"),
            "size": fg_vector3("Size of the cylinder's bounding box"),
            "bottom_scale": {"type": "number", "description": "0-1, ratio of the bottom face diameter to the bounding box"},
            "top_scale": {"type": "number", "description": "0-1, ratio of the top face diameter to the bounding box"},
            "color": fg_color("Color of the cylinder")
        }
    });
    let colors = json!({"type": "array", "items": fg_color("A color in RGBA format"), "description": "Per-point colors"});
    let indices = json!({"type": "array", "items": {"type": "integer", "minimum": 0}, "description": "Indices into points and colors"});
    let line = json!({
        "title": "foxglove.LinePrimitive",
        "description": "A primitive representing a series of points connected by lines",
        "type": "object",
        "properties": {
            "type": {
                "title": "foxglove.LineType",
                "description": "Drawing primitive to use for lines",
                "oneOf": [
                    {"title": "LINE_STRIP", "const": 0, "description": "Connected line segments"},
                    {"title": "LINE_LOOP", "const": 1, "description": "Closed polygon"},
                    {"title": "LINE_LIST", "const": 2, "description": "Individual line segments"}
                ]
            },
            "pose": fg_pose("Origin of lines relative to reference frame"),
            "thickness": {"type": "number", "description": "Line thickness"},
            "scale_invariant": {"type": "boolean", "description": "Thickness in screen pixels (true) or world units (false)"},
            "points": {"type": "array", "items": fg_point3(), "description": "Points along the line"},
            "color": fg_color("Solid color for the whole line"),
            "colors": colors,
            "indices": indices
        }
    });
    let triangles = json!({
        "title": "foxglove.TriangleListPrimitive",
        "description": "A primitive representing a set of triangles or a surface tiled by triangles",
        "type": "object",
        "properties": {
            "pose": fg_pose("Origin of triangles relative to reference frame"),
            "points": {"type": "array", "items": fg_point3(), "description": "Vertices to use for triangles, interpreted as a list of triples"},
            "color": fg_color("Solid color for the whole shape"),
            "colors": colors,
            "indices": indices
        }
    });
    let text = json!({
        "title": "foxglove.TextPrimitive",
        "description": "A primitive representing a text label",
        "type": "object",
        "properties": {
            "pose": fg_pose("Position of the center of the text box and orientation of the text"),
            "billboard": {"type": "boolean", "description": "Always face the camera (true)"},
            "font_size": {"type": "number", "description": "Font size (height of one line of text)"},
            "scale_invariant": {"type": "boolean", "description": "font_size in screen pixels (true) or world units (false)"},
            "color": fg_color("Color of the text"),
            "text": {"type": "string", "description": "Text"}
        }
    });
    let model = json!({
        "title": "foxglove.ModelPrimitive",
        "description": "A primitive representing a 3D model file",
        "type": "object",
        "properties": {
            "pose": fg_pose("Origin of model relative to reference frame"),
            "scale": fg_vector3("Scale factor to apply to the model along each axis"),
            "color": fg_color("Solid color to use for the whole model"),
            "override_color": {"type": "boolean", "description": "Whether to use the color instead of the model's materials"},
            "url": {"type": "string", "description": "URL pointing to model file"},
            "media_type": {"type": "string", "description": "Media type of embedded model"},
            "data": {"type": "string", "contentEncoding": "base64", "description": "Embedded model"}
        }
    });
    let entity = json!({
        "title": "foxglove.SceneEntity",
        "description": "A visual element in a 3D scene; its primitives share one frame of reference",
        "type": "object",
        "properties": {
            "timestamp": time("Timestamp of the entity"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "id": {"type": "string", "description": "Identifier; replaces any prior entity with the same id on the topic"},
            "lifetime": duration("Time after which the entity is removed; zero = until replaced or deleted"),
            "frame_locked": {"type": "boolean", "description": "Follow frame_id as it moves (true)"},
            "metadata": {
                "type": "array",
                "description": "Additional user-provided metadata",
                "items": {
                    "title": "foxglove.KeyValuePair",
                    "description": "A key with its associated value",
                    "type": "object",
                    "properties": {
                        "key": {"type": "string", "description": "Key"},
                        "value": {"type": "string", "description": "Value"}
                    }
                }
            },
            "arrows": {"type": "array", "items": arrow, "description": "Arrow primitives"},
            "cubes": {"type": "array", "items": fg_sized_primitive("foxglove.CubePrimitive", "A primitive representing a cube or rectangular prism", "Size of the cube along each axis"), "description": "Cube primitives"},
            "spheres": {"type": "array", "items": fg_sized_primitive("foxglove.SpherePrimitive", "A primitive representing a sphere or ellipsoid", "Size (diameter) of the sphere along each axis"), "description": "Sphere primitives"},
            "cylinders": {"type": "array", "items": cylinder, "description": "Cylinder primitives"},
            "lines": {"type": "array", "items": line, "description": "Line primitives"},
            "triangles": {"type": "array", "items": triangles, "description": "Triangle list primitives"},
            "texts": {"type": "array", "items": text, "description": "Text primitives"},
            "models": {"type": "array", "items": model, "description": "Model primitives"}
        }
    });
    json!({
        "title": names::SCENE_UPDATE,
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": {"type": "array", "items": deletion, "description": "Scene entities to delete"},
            "entities": {"type": "array", "items": entity, "description": "Scene entities to add or replace"}
        }
    })
}

/// Schema of `/log` (`foxglove.Log`).
pub fn log_schema() -> Value {
    json!({
        "title": names::LOG,
        "description": "A log message",
        "type": "object",
        "properties": {
            "timestamp": time("Timestamp of log message"),
            "level": {
                "title": "foxglove.LogLevel",
                "description": "Log level",
                "oneOf": [
                    {"title": "UNKNOWN", "const": 0},
                    {"title": "DEBUG", "const": 1},
                    {"title": "INFO", "const": 2},
                    {"title": "WARNING", "const": 3},
                    {"title": "ERROR", "const": 4},
                    {"title": "FATAL", "const": 5}
                ]
            },
            "message": {"type": "string", "description": "Log message"},
            "name": {"type": "string", "description": "Process or node name (here: the arm id)"},
            "file": {"type": "string", "description": "Filename"},
            "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"}
        }
    })
}
