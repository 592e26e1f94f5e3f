//! Reading protobuf channels back: a `google.protobuf.FileDescriptorSet` (the MCAP schema of a
//! protobuf channel) parsed into message definitions, and payloads decoded by them into the
//! JSON values the JSON channels give, so that readers see one form whatever the encoding:
//! field names as in the schema, doubles as JSON numbers (non-finite ones as `null`, as the
//! JSON writer puts them), `google.protobuf.Timestamp` as `{sec, nsec}` (Foxglove's view), and
//! every field present (proto3 defaults filled in).

use serde_json::{json, Map, Value};
use std::collections::BTreeMap;

/// Why a schema or payload could not be read.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct DecodeError(pub String);

fn err<T>(what: impl Into<String>) -> Result<T, DecodeError> {
    Err(DecodeError(what.into()))
}

// descriptor.proto type numbers
const T_DOUBLE: u64 = 1;
const T_FLOAT: u64 = 2;
const T_INT64: u64 = 3;
const T_UINT64: u64 = 4;
const T_INT32: u64 = 5;
const T_FIXED64: u64 = 6;
const T_FIXED32: u64 = 7;
const T_BOOL: u64 = 8;
const T_STRING: u64 = 9;
const T_MESSAGE: u64 = 11;
const T_BYTES: u64 = 12;
const T_UINT32: u64 = 13;
const T_ENUM: u64 = 14;
const T_SFIXED32: u64 = 15;
const T_SFIXED64: u64 = 16;
const T_SINT32: u64 = 17;
const T_SINT64: u64 = 18;

#[derive(Clone, Debug)]
struct Field {
    name: String,
    number: u64,
    ty: u64,
    repeated: bool,
    /// Full name without the leading dot, for messages.
    type_name: String,
}

/// Message definitions by full name (`rst.JointState`).
#[derive(Clone, Debug, Default)]
pub(crate) struct Registry {
    messages: BTreeMap<String, Vec<Field>>,
}

/// A cursor over protobuf bytes.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }

    fn done(&self) -> bool {
        self.at >= self.b.len()
    }

    fn varint(&mut self) -> Result<u64, DecodeError> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let Some(byte) = self.b.get(self.at) else {
                return err("truncated varint");
            };
            self.at += 1;
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                return Ok(v);
            }
        }
        err("varint longer than 10 bytes")
    }

    fn bytes(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self.at.checked_add(n).filter(|e| *e <= self.b.len());
        let Some(end) = end else {
            return err("truncated field");
        };
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn len_delimited(&mut self) -> Result<&'a [u8], DecodeError> {
        let n = self.varint()?;
        self.bytes(usize::try_from(n).map_err(|_| DecodeError("length too large".into()))?)
    }

    fn fixed64(&mut self) -> Result<u64, DecodeError> {
        let s = self.bytes(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(s);
        Ok(u64::from_le_bytes(a))
    }

    fn fixed32(&mut self) -> Result<u32, DecodeError> {
        let s = self.bytes(4)?;
        let mut a = [0u8; 4];
        a.copy_from_slice(s);
        Ok(u32::from_le_bytes(a))
    }

    /// `(field number, wire type)`.
    fn tag(&mut self) -> Result<(u64, u64), DecodeError> {
        let t = self.varint()?;
        Ok((t >> 3, t & 7))
    }

    fn skip(&mut self, wire: u64) -> Result<(), DecodeError> {
        match wire {
            0 => self.varint().map(|_| ()),
            1 => self.bytes(8).map(|_| ()),
            2 => self.len_delimited().map(|_| ()),
            5 => self.bytes(4).map(|_| ()),
            other => err(format!("unsupported wire type {other}")),
        }
    }
}

fn utf8(b: &[u8]) -> Result<String, DecodeError> {
    String::from_utf8(b.to_vec()).map_err(|_| DecodeError("string is not UTF-8".into()))
}

impl Registry {
    /// The messages of a serialized `FileDescriptorSet`.
    pub(crate) fn from_descriptor_set(bytes: &[u8]) -> Result<Self, DecodeError> {
        let mut reg = Registry::default();
        let mut r = Reader::new(bytes);
        while !r.done() {
            let (number, wire) = r.tag()?;
            if number == 1 && wire == 2 {
                reg.file(r.len_delimited()?)?;
            } else {
                r.skip(wire)?;
            }
        }
        Ok(reg)
    }

    fn file(&mut self, bytes: &[u8]) -> Result<(), DecodeError> {
        let mut package = String::new();
        let mut messages = Vec::new();
        let mut r = Reader::new(bytes);
        while !r.done() {
            match r.tag()? {
                (2, 2) => package = utf8(r.len_delimited()?)?,
                (4, 2) => messages.push(r.len_delimited()?),
                (_, wire) => r.skip(wire)?,
            }
        }
        for m in messages {
            self.message(&package, m)?;
        }
        Ok(())
    }

    fn message(&mut self, scope: &str, bytes: &[u8]) -> Result<(), DecodeError> {
        let mut name = String::new();
        let mut fields = Vec::new();
        let mut nested = Vec::new();
        let mut r = Reader::new(bytes);
        while !r.done() {
            match r.tag()? {
                (1, 2) => name = utf8(r.len_delimited()?)?,
                (2, 2) => fields.push(field(r.len_delimited()?)?),
                (3, 2) => nested.push(r.len_delimited()?),
                (_, wire) => r.skip(wire)?,
            }
        }
        let full = if scope.is_empty() {
            name
        } else {
            format!("{scope}.{name}")
        };
        for n in nested {
            self.message(&full, n)?;
        }
        self.messages.insert(full, fields);
        Ok(())
    }

    fn fields(&self, full_name: &str) -> Result<&[Field], DecodeError> {
        match self.messages.get(full_name) {
            Some(f) => Ok(f),
            None => err(format!("message `{full_name}` is not in the schema")),
        }
    }

    /// The JSON value of a `full_name` message.
    pub(crate) fn decode(&self, full_name: &str, bytes: &[u8]) -> Result<Value, DecodeError> {
        self.decode_depth(full_name, bytes, 0)
    }

    fn decode_depth(
        &self,
        full_name: &str,
        bytes: &[u8],
        depth: usize,
    ) -> Result<Value, DecodeError> {
        if depth > 64 {
            return err("messages nested more than 64 deep");
        }
        let fields = self.fields(full_name)?;
        let mut values: Vec<Value> = Vec::with_capacity(fields.len());
        for fd in fields {
            values.push(if fd.repeated {
                Value::Array(Vec::new())
            } else {
                self.default_value(fd, depth)?
            });
        }
        let mut r = Reader::new(bytes);
        while !r.done() {
            let (number, wire) = r.tag()?;
            let Some(k) = fields.iter().position(|fd| fd.number == number) else {
                r.skip(wire)?;
                continue;
            };
            let fd = &fields[k];
            if fd.repeated && wire == 2 && packable(fd.ty) {
                let mut p = Reader::new(r.len_delimited()?);
                while !p.done() {
                    let v = scalar(fd.ty, &mut p, element_wire(fd.ty))?;
                    push(&mut values[k], v);
                }
                continue;
            }
            let v = if fd.ty == T_MESSAGE {
                if wire != 2 {
                    return err(format!(
                        "field `{}`: wire type {wire} for a message",
                        fd.name
                    ));
                }
                self.decode_depth(&fd.type_name, r.len_delimited()?, depth + 1)?
            } else {
                scalar(fd.ty, &mut r, wire)?
            };
            if fd.repeated {
                push(&mut values[k], v);
            } else {
                values[k] = v;
            }
        }
        let mut map = Map::new();
        if is_time(full_name) {
            // {seconds, nanos} -> {sec, nsec}
            for (fd, v) in fields.iter().zip(values) {
                let key = match fd.name.as_str() {
                    "seconds" => "sec",
                    "nanos" => "nsec",
                    other => other,
                };
                map.insert(key.to_string(), v);
            }
        } else {
            for (fd, v) in fields.iter().zip(values) {
                map.insert(fd.name.clone(), v);
            }
        }
        Ok(Value::Object(map))
    }

    fn default_value(&self, fd: &Field, depth: usize) -> Result<Value, DecodeError> {
        Ok(match fd.ty {
            T_DOUBLE | T_FLOAT => json!(0.0),
            T_BOOL => Value::Bool(false),
            T_STRING => Value::String(String::new()),
            T_BYTES => Value::Array(Vec::new()),
            T_MESSAGE => self.decode_depth(&fd.type_name, &[], depth + 1)?,
            _ => json!(0),
        })
    }

    /// A JSON-schema view of a `full_name` message (`type`, `properties`, `items`), the form the
    /// JSON channels' schemas have.
    pub(crate) fn json_schema(&self, full_name: &str) -> Result<Value, DecodeError> {
        self.json_schema_depth(full_name, 0)
    }

    fn json_schema_depth(&self, full_name: &str, depth: usize) -> Result<Value, DecodeError> {
        if depth > 64 {
            return err("messages nested more than 64 deep");
        }
        let mut props = Map::new();
        for fd in self.fields(full_name)? {
            let item = match fd.ty {
                T_DOUBLE | T_FLOAT => json!({"type": "number"}),
                T_BOOL => json!({"type": "boolean"}),
                T_STRING => json!({"type": "string"}),
                T_BYTES => json!({"type": "array", "items": {"type": "integer"}}),
                T_MESSAGE => self.json_schema_depth(&fd.type_name, depth + 1)?,
                _ => json!({"type": "integer"}),
            };
            let key = match (is_time(full_name), fd.name.as_str()) {
                (true, "seconds") => "sec".to_string(),
                (true, "nanos") => "nsec".to_string(),
                (_, name) => name.to_string(),
            };
            let sub = if fd.repeated {
                json!({"type": "array", "items": item})
            } else {
                item
            };
            props.insert(key, sub);
        }
        Ok(json!({"type": "object", "title": full_name, "properties": props}))
    }
}

fn is_time(full_name: &str) -> bool {
    matches!(
        full_name,
        "google.protobuf.Timestamp" | "google.protobuf.Duration"
    )
}

fn push(slot: &mut Value, v: Value) {
    if let Value::Array(a) = slot {
        a.push(v);
    }
}

fn field(bytes: &[u8]) -> Result<Field, DecodeError> {
    let mut fd = Field {
        name: String::new(),
        number: 0,
        ty: 0,
        repeated: false,
        type_name: String::new(),
    };
    let mut r = Reader::new(bytes);
    while !r.done() {
        match r.tag()? {
            (1, 2) => fd.name = utf8(r.len_delimited()?)?,
            (3, 0) => fd.number = r.varint()?,
            (4, 0) => fd.repeated = r.varint()? == 3,
            (5, 0) => fd.ty = r.varint()?,
            (6, 2) => {
                let name = utf8(r.len_delimited()?)?;
                fd.type_name = name.strip_prefix('.').unwrap_or(&name).to_string();
            }
            (_, wire) => r.skip(wire)?,
        }
    }
    if fd.ty == T_MESSAGE && fd.type_name.is_empty() {
        return err(format!(
            "field `{}`: a message without a type name",
            fd.name
        ));
    }
    Ok(fd)
}

fn packable(ty: u64) -> bool {
    !matches!(ty, T_STRING | T_BYTES | T_MESSAGE)
}

fn element_wire(ty: u64) -> u64 {
    match ty {
        T_DOUBLE | T_FIXED64 | T_SFIXED64 => 1,
        T_FLOAT | T_FIXED32 | T_SFIXED32 => 5,
        _ => 0,
    }
}

fn scalar(ty: u64, r: &mut Reader<'_>, wire: u64) -> Result<Value, DecodeError> {
    if wire != element_wire(ty) && !(wire == 2 && matches!(ty, T_STRING | T_BYTES)) {
        return err(format!("wire type {wire} for field type {ty}"));
    }
    Ok(match ty {
        T_DOUBLE => Value::from(f64::from_bits(r.fixed64()?)),
        T_FLOAT => Value::from(f64::from(f32::from_bits(r.fixed32()?))),
        T_FIXED64 => Value::from(r.fixed64()?),
        T_SFIXED64 => Value::from(r.fixed64()? as i64),
        T_FIXED32 => Value::from(r.fixed32()?),
        T_SFIXED32 => Value::from(r.fixed32()? as i32),
        T_INT64 => Value::from(r.varint()? as i64),
        T_INT32 | T_ENUM => Value::from(r.varint()? as i32),
        T_UINT64 => Value::from(r.varint()?),
        T_UINT32 => Value::from(r.varint()? as u32),
        T_SINT32 | T_SINT64 => {
            let v = r.varint()?;
            Value::from(((v >> 1) as i64) ^ -((v & 1) as i64))
        }
        T_BOOL => Value::Bool(r.varint()? != 0),
        T_STRING => Value::String(utf8(r.len_delimited()?)?),
        T_BYTES => Value::Array(r.len_delimited()?.iter().map(|b| Value::from(*b)).collect()),
        other => return err(format!("unsupported field type {other}")),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proto;

    #[test]
    fn descriptor_sets_of_this_crate_parse_back_to_their_definitions() {
        for name in [
            "rst.JointState",
            "rst.PorState",
            "rst.ResolverDiagnostics",
            "rst.ArmEvents",
            "rst.CoordinationError",
            "foxglove.FrameTransforms",
        ] {
            let reg = Registry::from_descriptor_set(&proto::descriptor_set(name)).unwrap();
            let mut pending = vec![name.to_string()];
            while let Some(n) = pending.pop() {
                let def = proto::definition(&n).unwrap();
                let got = reg.fields(&n).unwrap();
                assert_eq!(got.len(), def.fields.len(), "{n}");
                for (g, d) in got.iter().zip(def.fields) {
                    assert_eq!(g.name, d.name);
                    assert_eq!(g.number, u64::from(d.number));
                    assert_eq!(g.repeated, d.repeated);
                    if let proto::Ty::Message(m) = d.ty {
                        assert_eq!(g.type_name, m);
                        pending.push(m.to_string());
                    }
                }
            }
        }
    }

    #[test]
    fn missing_fields_get_defaults_and_bad_bytes_are_errors() {
        let reg = Registry::from_descriptor_set(&proto::descriptor_set("rst.JointState")).unwrap();
        let v = reg.decode("rst.JointState", &[]).unwrap();
        assert_eq!(v["tick"], json!(0));
        assert_eq!(v["timestamp"], json!({"sec": 0, "nsec": 0}));
        assert_eq!(v["position"], json!([]));
        assert!(reg.decode("rst.JointState", &[0x19, 1, 2]).is_err()); // truncated double
        assert!(reg.decode("rst.Nope", &[]).is_err());
        assert!(Registry::from_descriptor_set(&[0x0a, 0x05, 1]).is_err());
    }

    #[test]
    fn the_cooperative_descriptor_sets_parse_back_to_their_definitions() {
        for name in ["rst.CooperativeCoordinationError", "rst.ObjectPose"] {
            let reg = Registry::from_descriptor_set(&proto::descriptor_set(name)).unwrap();
            let mut pending = vec![name.to_string()];
            while let Some(n) = pending.pop() {
                let def = proto::definition(&n).unwrap();
                let got = reg.fields(&n).unwrap();
                assert_eq!(got.len(), def.fields.len(), "{n}");
                for (g, d) in got.iter().zip(def.fields) {
                    assert_eq!((g.name.as_str(), g.number), (d.name, u64::from(d.number)));
                    assert_eq!(g.repeated, d.repeated);
                    if let proto::Ty::Message(m) = d.ty {
                        assert_eq!(g.type_name, m);
                        pending.push(m.to_string());
                    }
                }
            }
        }
    }
}
