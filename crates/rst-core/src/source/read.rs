//! Bounded reading of the text files rst loads: scenarios, arm models, URDF files, command
//! streams ([`read_text`]).

use std::io::Read;
use std::path::Path;

/// The largest text file rst reads unless [`MAX_FILE_BYTES_ENV`] says otherwise: 16 MiB. The
/// bundled files are at most a few tens of kB; a 100-joint chain model is 40 kB.
pub const DEFAULT_MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// The environment variable that overrides [`DEFAULT_MAX_FILE_BYTES`]: a whole number of
/// bytes, such as `RST_MAX_FILE_BYTES=268435456` for 256 MiB.
pub const MAX_FILE_BYTES_ENV: &str = "RST_MAX_FILE_BYTES";

/// Why a file could not be read as text.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {kind}")]
pub struct ReadError {
    /// The file, as given.
    pub file: String,
    /// What went wrong.
    pub kind: ReadErrorKind,
}

/// What went wrong reading a file ([`ReadError`]); its display has no file name, for loaders
/// that put the file elsewhere in their message.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ReadErrorKind {
    /// Nothing at that path.
    #[error("no such file")]
    NotFound,
    /// The path is a folder.
    #[error("is a folder, not a file")]
    Folder,
    /// Longer than the limit.
    #[error(
        "larger than {limit} bytes, the limit for a text file rst reads (set \
         {MAX_FILE_BYTES_ENV} to a larger number of bytes to raise it)"
    )]
    TooLarge {
        /// The limit \[bytes\].
        limit: u64,
    },
    /// Not UTF-8.
    #[error("not UTF-8 text (invalid byte at offset {offset})")]
    NotText {
        /// Offset of the first invalid byte.
        offset: usize,
    },
    /// [`MAX_FILE_BYTES_ENV`] holds something other than a whole number.
    #[error("{MAX_FILE_BYTES_ENV}=`{value}` is not a whole number of bytes")]
    BadLimit {
        /// The variable's value.
        value: String,
    },
    /// Any other error of the operating system.
    #[error("{message}")]
    Io {
        /// The operating system's message.
        message: String,
    },
}

/// The largest file [`read_text`] reads \[bytes\]: [`MAX_FILE_BYTES_ENV`] if set, else
/// [`DEFAULT_MAX_FILE_BYTES`]. The variable's value when it is not a whole number.
pub fn max_file_bytes() -> Result<u64, String> {
    match std::env::var(MAX_FILE_BYTES_ENV) {
        Err(_) => Ok(DEFAULT_MAX_FILE_BYTES),
        Ok(v) => v.trim().parse().map_err(|_| v),
    }
}

/// The contents of the text file `path`, read up to [`max_file_bytes`]: a larger file, a
/// device or a FIFO that delivers more, ends at the limit with [`ReadErrorKind::TooLarge`]
/// (having read at most one byte past it), a folder is [`ReadErrorKind::Folder`].
pub fn read_text(path: &Path) -> Result<String, ReadError> {
    let err = |kind| ReadError {
        file: path.display().to_string(),
        kind,
    };
    let limit = max_file_bytes().map_err(|value| err(ReadErrorKind::BadLimit { value }))?;
    let meta = std::fs::metadata(path).map_err(|e| err(io_kind(&e)))?;
    if meta.is_dir() {
        return Err(err(ReadErrorKind::Folder));
    }
    if meta.is_file() && meta.len() > limit {
        return Err(err(ReadErrorKind::TooLarge { limit }));
    }
    let file = std::fs::File::open(path).map_err(|e| err(io_kind(&e)))?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| err(io_kind(&e)))?;
    if bytes.len() as u64 > limit {
        return Err(err(ReadErrorKind::TooLarge { limit }));
    }
    String::from_utf8(bytes).map_err(|e| {
        err(ReadErrorKind::NotText {
            offset: e.utf8_error().valid_up_to(),
        })
    })
}

fn io_kind(e: &std::io::Error) -> ReadErrorKind {
    match e.kind() {
        std::io::ErrorKind::NotFound => ReadErrorKind::NotFound,
        std::io::ErrorKind::IsADirectory => ReadErrorKind::Folder,
        _ => ReadErrorKind::Io {
            message: e.to_string(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_is_named_as_a_folder_not_as_missing() {
        let e = read_text(Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap_err();
        assert_eq!(e.kind, ReadErrorKind::Folder);
        let e = read_text(Path::new("/no/such/file.ron")).unwrap_err();
        assert_eq!(e.kind, ReadErrorKind::NotFound);
        assert_eq!(e.to_string(), "/no/such/file.ron: no such file");
    }

    #[test]
    fn dev_zero_ends_at_the_size_limit() {
        if !Path::new("/dev/zero").exists() {
            return;
        }
        let e = read_text(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            e.kind,
            ReadErrorKind::TooLarge {
                limit: DEFAULT_MAX_FILE_BYTES
            }
        );
        assert!(e.to_string().contains(MAX_FILE_BYTES_ENV), "{e}");
    }

    #[test]
    fn a_file_over_the_limit_is_refused_before_it_is_read() {
        let dir = std::env::temp_dir().join(format!("rst-core-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let big = dir.join("big.ron");
        let f = std::fs::File::create(&big).unwrap();
        // a sparse 100 MB file: its length is known without reading it
        f.set_len(100_000_000).unwrap();
        let e = read_text(&big).unwrap_err();
        assert!(matches!(e.kind, ReadErrorKind::TooLarge { .. }), "{e}");
        let bad = dir.join("bad.ron");
        std::fs::write(&bad, b"(name: \"\xff\")").unwrap();
        assert_eq!(
            read_text(&bad).unwrap_err().kind,
            ReadErrorKind::NotText { offset: 8 }
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
