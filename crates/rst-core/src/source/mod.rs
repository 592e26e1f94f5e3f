//! Where a field stands in a RON file.
//!
//! serde reports line and column for syntax errors and unknown or missing fields, but a value
//! that parses and then fails validation (a low hardstop above the high one, a non-unit axis)
//! has no position once deserialized. [`locate`] finds it again: it scans the RON text, tracks
//! the path of struct fields and list indices, and returns the 1-based line and column of the
//! field named by a path such as `joints[3].low_deg`.
//!
//! The scanner knows RON's comments (line and nested block), strings, raw strings and chars, so
//! brackets or names inside them never count. Unnamed parentheses (enum variant wrappers such as
//! `ModifiedDh([...])`, tuples such as `(0.0, 0.0, 1.0)`) count as list-like levels: a tuple's
//! elements are addressed by index (`por_offset_m[2]`), and a variant wrapper's single element
//! may be skipped in the path (`geometry[1].a_m` for `geometry: ModifiedDh([..., (a_m: ...)])`).

//!
//! Reading is bounded ([`read_text`]): a file larger than [`max_file_bytes`] (16 MiB unless the
//! environment variable [`MAX_FILE_BYTES_ENV`] says otherwise), special files such as
//! `/dev/zero` included, ends at the limit with an error that names it; a text nested deeper
//! than [`MAX_NESTING`] is refused before it is parsed ([`check_nesting`]); and [`locate`] does
//! work linear in the text.

mod error;
mod locate;
mod read;

pub use error::{from_ron_str, ron_error, ron_options, SourceError};
#[doc(hidden)]
pub use locate::locate_counting;
pub use locate::{check_nesting, locate, parse_path, Position, Segment, MAX_NESTING};
pub use read::{
    max_file_bytes, read_text, ReadError, ReadErrorKind, DEFAULT_MAX_FILE_BYTES, MAX_FILE_BYTES_ENV,
};
