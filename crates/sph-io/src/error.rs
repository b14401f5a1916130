use std::path::PathBuf;

/// Every error `sph-io` returns. File errors name the file; input errors name the parameter
/// and what it may be.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    /// An operating-system I/O error while reading or writing `path`.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file being read or written.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A caller-supplied value is out of its allowed range.
    #[error("invalid `{param}`: {reason}")]
    InvalidInput {
        /// The parameter (or field of a parameter) at fault, e.g. `fields[2].data`.
        param: String,
        /// What was wrong and what is allowed.
        reason: String,
    },
    /// The file does not start with the checkpoint magic bytes `FSISPHCK`.
    #[error("{}: not an fsisph checkpoint (magic bytes {found:?}, expected \"FSISPHCK\")", path.display())]
    BadMagic {
        /// The checkpoint file.
        path: PathBuf,
        /// The first (up to) eight bytes found.
        found: Vec<u8>,
    },
    /// The checkpoint was written in a container format this build does not read.
    #[error("{}: checkpoint format version {found}, this build reads version {expected} (written by another build of fsisph: resume it with that build)", path.display())]
    VersionMismatch {
        /// The checkpoint file.
        path: PathBuf,
        /// Version in the file header.
        found: u32,
        /// Version this build reads and writes.
        expected: u32,
    },
    /// The file is shorter than its header says.
    #[error("{}: truncated checkpoint: {actual} bytes, expected {expected}", path.display())]
    Truncated {
        /// The checkpoint file.
        path: PathBuf,
        /// Bytes the header promises (header + payload).
        expected: u64,
        /// Bytes actually present.
        actual: u64,
    },
    /// The file is longer than its header says, or the payload has bytes its type does not use.
    #[error("{}: checkpoint has {extra} unexpected trailing byte(s)", path.display())]
    TrailingData {
        /// The checkpoint file.
        path: PathBuf,
        /// Number of unexpected bytes.
        extra: u64,
    },
    /// The payload's CRC-32 does not match the header: the file is corrupted.
    #[error(
        "{}: checkpoint checksum mismatch (stored CRC-32 {stored:#010x}, computed {computed:#010x}); the file is corrupted",
        path.display()
    )]
    ChecksumMismatch {
        /// The checkpoint file.
        path: PathBuf,
        /// CRC-32 stored in the header.
        stored: u32,
        /// CRC-32 of the payload as read.
        computed: u32,
    },
    /// Serialising or deserialising a checkpoint payload failed (for reading: the file holds
    /// a different type than the one asked for).
    #[error("{}: checkpoint payload {action} failed: {source}", path.display())]
    Payload {
        /// The checkpoint file.
        path: PathBuf,
        /// `"encoding"` or `"decoding"`.
        action: &'static str,
        /// The postcard error.
        #[source]
        source: postcard::Error,
    },
    /// JSON (de)serialisation of a run summary failed.
    #[error("{}: JSON: {source}", path.display())]
    Json {
        /// The summary file.
        path: PathBuf,
        /// The serde_json error.
        #[source]
        source: serde_json::Error,
    },
    /// A file is not in the format this crate writes (e.g. a `.pvd` it cannot parse).
    #[error("{}: {reason}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        reason: String,
    },
    /// Drawing a plot or render failed inside the drawing library.
    #[error("drawing failed: {0}")]
    Draw(String),
}

impl IoError {
    /// Shorthand for [`IoError::InvalidInput`].
    pub(crate) fn invalid(param: impl Into<String>, reason: impl Into<String>) -> Self {
        Self::InvalidInput {
            param: param.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`IoError::Io`].
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
