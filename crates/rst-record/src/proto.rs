//! Protocol buffers by hand: the wire format the per-cycle messages are written in, and the
//! message definitions from which each channel's schema (a serialized
//! `google.protobuf.FileDescriptorSet`, what Foxglove and `protoc --decode` read) is built.
//!
//! Wire format (<https://protobuf.dev/programming-guides/encoding/>): every field is a tag
//! `(number << 3) | wire type` then its value; varints for integers and booleans, 8 little-endian
//! bytes for doubles, a length prefix for strings, nested messages and packed repeated scalars.
//! Every field is written, in declaration order, zeros and empty strings included (a proto3
//! reader accepts explicit defaults), so the bytes depend only on the values: deterministic.

/// Field types used by the definitions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Ty {
    Double,
    Int32,
    Int64,
    Uint32,
    Uint64,
    Bool,
    String,
    /// A message, by full name (`"rst.Vector3"`).
    Message(&'static str),
}

/// One field of a message definition.
#[derive(Clone, Copy, Debug)]
pub(crate) struct FieldDef {
    pub name: &'static str,
    pub number: u32,
    pub ty: Ty,
    pub repeated: bool,
}

/// A message definition: full name (package and name) and fields.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MessageDef {
    pub full_name: &'static str,
    pub fields: &'static [FieldDef],
}

impl MessageDef {
    fn package(&self) -> &'static str {
        self.full_name
            .rsplit_once('.')
            .map_or("", |(package, _)| package)
    }

    fn name(&self) -> &'static str {
        self.full_name
            .rsplit_once('.')
            .map_or(self.full_name, |(_, name)| name)
    }
}

const fn f(name: &'static str, number: u32, ty: Ty) -> FieldDef {
    FieldDef {
        name,
        number,
        ty,
        repeated: false,
    }
}

const fn rep(name: &'static str, number: u32, ty: Ty) -> FieldDef {
    FieldDef {
        name,
        number,
        ty,
        repeated: true,
    }
}

use Ty::{Bool, Double, Int32, Int64, Message, String as Str, Uint32, Uint64};

/// `google.protobuf.Timestamp` (Foxglove shows it as `{sec, nsec}`).
pub(crate) const TIMESTAMP: MessageDef = MessageDef {
    full_name: "google.protobuf.Timestamp",
    fields: &[f("seconds", 1, Int64), f("nanos", 2, Int32)],
};

mod defs;
pub(crate) use defs::*;

/// A `.proto` file: name, its messages (all of one package), and the files of this crate it
/// imports (besides `google/protobuf/timestamp.proto`, imported when a field needs it).
struct FileDef {
    name: &'static str,
    messages: &'static [MessageDef],
    imports: &'static [&'static FileDef],
}

const TIMESTAMP_FILE: FileDef = FileDef {
    name: "google/protobuf/timestamp.proto",
    messages: &[TIMESTAMP],
    imports: &[],
};
const FOXGLOVE_FILE: FileDef = FileDef {
    name: "foxglove/FrameTransforms.proto",
    messages: &[
        FOXGLOVE_VECTOR3,
        FOXGLOVE_QUATERNION,
        FOXGLOVE_FRAME_TRANSFORM,
        FOXGLOVE_FRAME_TRANSFORMS,
    ],
    imports: &[],
};
const RST_FILE: FileDef = FileDef {
    name: "rst/messages.proto",
    messages: &[
        RST_VECTOR3,
        RST_QUATERNION,
        RST_RPY,
        RST_GOAL,
        RST_JOINT_STATE,
        RST_POR_STATE,
        RST_RESOLVER,
        RST_ARM_EVENT,
        RST_ARM_EVENTS,
        RST_PAIR_ERROR,
        RST_COORDINATION,
    ],
    imports: &[],
};
const RST_COOPERATION_FILE: FileDef = FileDef {
    name: "rst/cooperation.proto",
    messages: &[
        RST_COOPERATIVE_PAIR_ERROR,
        RST_COOPERATIVE_COORDINATION,
        RST_OBJECT_POSE,
    ],
    imports: &[&RST_FILE],
};

// descriptor.proto numbers (google/protobuf/descriptor.proto)
const LABEL_OPTIONAL: u64 = 1;
const LABEL_REPEATED: u64 = 3;
fn type_number(ty: Ty) -> u64 {
    match ty {
        Double => 1,
        Int64 => 3,
        Uint64 => 4,
        Int32 => 5,
        Bool => 8,
        Str => 9,
        Message(_) => 11,
        Uint32 => 13,
    }
}

/// The serialized `FileDescriptorSet` that is the MCAP schema of messages `full_name`: the
/// file defining it and the files it imports, imports first.
pub(crate) fn descriptor_set(full_name: &str) -> Vec<u8> {
    let file = [&FOXGLOVE_FILE, &RST_FILE, &RST_COOPERATION_FILE]
        .into_iter()
        .find(|f| f.messages.iter().any(|m| m.full_name == full_name))
        .expect("a schema of this crate");
    let mut out = Vec::new();
    let files = std::iter::once(&TIMESTAMP_FILE)
        .chain(file.imports.iter().copied())
        .chain(std::iter::once(file));
    for file in files {
        nested(&mut out, 1, |b| file_descriptor(b, file));
    }
    out
}

fn file_descriptor(b: &mut Vec<u8>, file: &FileDef) {
    string(b, 1, file.name);
    string(b, 2, file.messages[0].package());
    let deps = file
        .messages
        .iter()
        .flat_map(|m| m.fields)
        .any(|fd| fd.ty == Message(TIMESTAMP.full_name));
    if deps {
        string(b, 3, TIMESTAMP_FILE.name);
    }
    for import in file.imports {
        string(b, 3, import.name);
    }
    for m in file.messages {
        nested(b, 4, |b| {
            string(b, 1, m.name());
            for fd in m.fields {
                nested(b, 2, |b| {
                    string(b, 1, fd.name);
                    varint_field(b, 3, u64::from(fd.number));
                    let label = if fd.repeated {
                        LABEL_REPEATED
                    } else {
                        LABEL_OPTIONAL
                    };
                    varint_field(b, 4, label);
                    varint_field(b, 5, type_number(fd.ty));
                    if let Message(name) = fd.ty {
                        let mut full = String::with_capacity(name.len() + 1);
                        full.push('.');
                        full.push_str(name);
                        string(b, 6, &full);
                    }
                });
            }
        });
    }
    string(b, 12, "proto3");
}

/// Every message definition of this crate, by full name (for the tests' decoder).
#[cfg(test)]
pub(crate) fn definition(full_name: &str) -> Option<&'static MessageDef> {
    [
        &TIMESTAMP_FILE,
        &FOXGLOVE_FILE,
        &RST_FILE,
        &RST_COOPERATION_FILE,
    ]
    .into_iter()
    .flat_map(|f| f.messages.iter())
    .find(|m| m.full_name == full_name)
}

// ---------------------------------------------------------------------------------------------
// encoding

const VARINT: u32 = 0;
const FIXED64: u32 = 1;
const LEN: u32 = 2;

#[inline]
pub(crate) fn varint(b: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        b.push((v as u8) | 0x80);
        v >>= 7;
    }
    b.push(v as u8);
}

#[inline]
fn tag(b: &mut Vec<u8>, number: u32, wire: u32) {
    varint(b, u64::from((number << 3) | wire));
}

/// A varint field (uint32, uint64, bool as 0/1).
#[inline]
pub(crate) fn varint_field(b: &mut Vec<u8>, number: u32, v: u64) {
    tag(b, number, VARINT);
    varint(b, v);
}

/// An int32/int64 field (negative values as 10-byte two's complement varints).
#[inline]
pub(crate) fn int_field(b: &mut Vec<u8>, number: u32, v: i64) {
    varint_field(b, number, v as u64);
}

/// A bool field.
#[inline]
pub(crate) fn bool_field(b: &mut Vec<u8>, number: u32, v: bool) {
    varint_field(b, number, u64::from(v));
}

/// A double field (any value, NaN and infinities included, bit for bit).
#[inline]
pub(crate) fn double(b: &mut Vec<u8>, number: u32, v: f64) {
    tag(b, number, FIXED64);
    b.extend_from_slice(&v.to_le_bytes());
}

/// A string field.
#[inline]
pub(crate) fn string(b: &mut Vec<u8>, number: u32, s: &str) {
    tag(b, number, LEN);
    varint(b, s.len() as u64);
    b.extend_from_slice(s.as_bytes());
}

/// A length-delimited field whose content `body` writes; the length is back-patched (one byte
/// reserved, the content shifted in the rare case it needs more).
#[inline]
pub(crate) fn nested(b: &mut Vec<u8>, number: u32, body: impl FnOnce(&mut Vec<u8>)) {
    tag(b, number, LEN);
    let at = b.len();
    b.push(0);
    body(b);
    let len = b.len() - at - 1;
    if len < 0x80 {
        b[at] = len as u8;
    } else {
        let mut prefix = [0u8; 10];
        let mut n = 0;
        let mut v = len as u64;
        while v >= 0x80 {
            prefix[n] = (v as u8) | 0x80;
            v >>= 7;
            n += 1;
        }
        prefix[n] = v as u8;
        n += 1;
        // make room for n - 1 more bytes, then move the content right
        b.resize(b.len() + n - 1, 0);
        b.copy_within(at + 1..at + 1 + len, at + n);
        b[at..at + n].copy_from_slice(&prefix[..n]);
    }
}

/// A packed repeated double field (nothing for an empty slice).
#[inline]
pub(crate) fn packed_doubles(b: &mut Vec<u8>, number: u32, v: &[f64]) {
    if v.is_empty() {
        return;
    }
    tag(b, number, LEN);
    varint(b, 8 * v.len() as u64);
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
}

/// A packed repeated varint field of byte-sized values (booleans as 0/1, flag bits): one byte
/// each below 128, two from 128; nothing for an empty iterator.
#[inline]
pub(crate) fn packed_u8(b: &mut Vec<u8>, number: u32, v: impl Iterator<Item = u8> + Clone) {
    let len: usize = v.clone().map(|x| 1 + usize::from(x >= 0x80)).sum();
    if len == 0 {
        return;
    }
    tag(b, number, LEN);
    varint(b, len as u64);
    for x in v {
        varint(b, u64::from(x));
    }
}

/// Bytes of the varint `v`.
#[inline]
fn varint_len(v: u64) -> usize {
    // 1 + floor(log2(v) / 7), with 1 for 0
    (64 - (v | 1).leading_zeros() as usize).div_ceil(7)
}

/// A `google.protobuf.Timestamp` field (its length known in advance: no back-patching).
#[inline]
pub(crate) fn timestamp(b: &mut Vec<u8>, number: u32, sec: u64, nsec: u32) {
    let len = 2 + varint_len(sec) + varint_len(u64::from(nsec));
    tag(b, number, LEN);
    b.push(len as u8);
    int_field(b, 1, sec as i64);
    int_field(b, 2, i64::from(nsec));
}

/// A `{x, y, z}` field (three doubles: 27 bytes).
#[inline]
pub(crate) fn vector3(b: &mut Vec<u8>, number: u32, x: f64, y: f64, z: f64) {
    tag(b, number, LEN);
    b.push(27);
    double(b, 1, x);
    double(b, 2, y);
    double(b, 3, z);
}

/// A `{x, y, z, w}` field (four doubles: 36 bytes).
#[inline]
pub(crate) fn quaternion(b: &mut Vec<u8>, number: u32, x: f64, y: f64, z: f64, w: f64) {
    tag(b, number, LEN);
    b.push(36);
    double(b, 1, x);
    double(b, 2, y);
    double(b, 3, z);
    double(b, 4, w);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_length_fields_match_the_back_patched_form() {
        for (sec, nsec) in [(0u64, 0u32), (1, 999_999_999), (127, 128), (1 << 40, 5)] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            timestamp(&mut a, 1, sec, nsec);
            nested(&mut b, 1, |b| {
                int_field(b, 1, sec as i64);
                int_field(b, 2, i64::from(nsec));
            });
            assert_eq!(a, b, "timestamp {sec} {nsec}");
        }
        let (mut a, mut b) = (Vec::new(), Vec::new());
        vector3(&mut a, 4, 1.0, f64::NAN, -0.0);
        quaternion(&mut a, 5, 0.5, -0.5, 0.5, -0.5);
        nested(&mut b, 4, |b| {
            double(b, 1, 1.0);
            double(b, 2, f64::NAN);
            double(b, 3, -0.0);
        });
        nested(&mut b, 5, |b| {
            for (i, v) in [0.5, -0.5, 0.5, -0.5].into_iter().enumerate() {
                double(b, i as u32 + 1, v);
            }
        });
        assert_eq!(a, b);
        for v in [0u64, 1, 127, 128, 16_383, 16_384, u64::MAX] {
            let mut x = Vec::new();
            varint(&mut x, v);
            assert_eq!(varint_len(v), x.len(), "{v}");
        }
    }

    #[test]
    fn varints_and_long_nested_lengths() {
        let mut b = Vec::new();
        varint(&mut b, 300);
        assert_eq!(b, [0xac, 0x02]);
        b.clear();
        int_field(&mut b, 2, -1);
        assert_eq!(b.len(), 11); // tag + 10 bytes
                                 // a nested body of 200 bytes gets a two-byte length, content intact
        b.clear();
        nested(&mut b, 1, |b| b.extend((0..200u32).map(|i| i as u8)));
        assert_eq!(&b[..3], &[0x0a, 0xc8, 0x01]);
        assert_eq!(b.len(), 203);
        assert!(b[3..].iter().enumerate().all(|(i, v)| *v == i as u8));
        // and of 20000 bytes a three-byte one
        b.clear();
        nested(&mut b, 1, |b| b.resize(b.len() + 20_000, 7));
        assert_eq!(&b[..4], &[0x0a, 0xa0, 0x9c, 0x01]);
        assert_eq!(b.len(), 20_004);
    }

    #[test]
    fn every_referenced_message_is_defined_in_its_file_or_the_timestamp_file() {
        for file in [&FOXGLOVE_FILE, &RST_FILE] {
            for m in file.messages {
                for fd in m.fields {
                    if let Message(name) = fd.ty {
                        let here = file.messages.iter().any(|x| x.full_name == name);
                        assert!(
                            here || name == TIMESTAMP.full_name,
                            "{name} of {}",
                            m.full_name
                        );
                    }
                }
                let mut numbers: Vec<u32> = m.fields.iter().map(|fd| fd.number).collect();
                numbers.dedup();
                assert_eq!(
                    numbers.len(),
                    m.fields.len(),
                    "{}: duplicate numbers",
                    m.full_name
                );
            }
        }
    }

    #[test]
    fn the_cooperation_file_refers_to_its_own_and_its_imports_messages_only() {
        let file = &RST_COOPERATION_FILE;
        for m in file.messages {
            for fd in m.fields {
                if let Message(name) = fd.ty {
                    let known = std::iter::once(file)
                        .chain(file.imports.iter().copied())
                        .flat_map(|f| f.messages.iter())
                        .any(|x| x.full_name == name);
                    assert!(
                        known || name == TIMESTAMP.full_name,
                        "{name} of {}",
                        m.full_name
                    );
                }
            }
            let mut numbers: Vec<u32> = m.fields.iter().map(|fd| fd.number).collect();
            numbers.dedup();
            assert_eq!(numbers.len(), m.fields.len(), "{}", m.full_name);
        }
        // its schemas hold the timestamp file, the imported one, then its own
        let set = descriptor_set("rst.ObjectPose");
        let rst_only = descriptor_set("rst.PorState");
        assert!(set.len() > rst_only.len());
        assert_eq!(
            &set[..rst_only.len()],
            &rst_only[..],
            "imports first, unchanged"
        );
    }
}
