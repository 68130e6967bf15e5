//! The library's error type. A gate rejection or an unreachable IK target is *not* an error;
//! errors are for broken inputs and failed I/O.

use std::path::PathBuf;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("reading", "writing").
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },

    /// A URDF that is not valid XML / URDF.
    #[error("URDF {origin}: {message}")]
    UrdfParse {
        /// File path or shipped name.
        origin: String,
        /// What the parser said.
        message: String,
    },

    /// A URDF that parses but cannot be turned into a serial chain; names the element.
    #[error("URDF {origin}: {element}: {message}")]
    UrdfModel {
        /// File path or shipped name.
        origin: String,
        /// The offending element, e.g. `joint "joint_3"` or `link "tool0"`.
        element: String,
        /// What is wrong with it.
        message: String,
    },

    /// A remote service (the VLM endpoint) failed: unreachable, timed out, or answered with an
    /// HTTP error after the retries. Not bad input (exit code 1).
    #[error("{endpoint}: {message}")]
    Remote {
        /// The endpoint, without credentials.
        endpoint: String,
        /// What happened (HTTP status and the first 200 characters of the body, when any).
        message: String,
    },

    /// An input file larger than [`crate::limits::MAX_FILE_BYTES`], refused before it is read.
    #[error(
        "{path}: (file): is {bytes} bytes, larger than the {limit_mib} MiB limit for input files"
    )]
    FileTooLarge {
        /// The file.
        path: PathBuf,
        /// Its size.
        bytes: u64,
        /// The limit (MiB).
        limit_mib: u64,
    },

    /// A remote service (the VLM endpoint) answered, but not in the shape its protocol or the
    /// prompt requires: not JSON, a missing field, a value out of range. Bad input (exit 2):
    /// the reply is the program's input.
    #[error("{endpoint}: {field}: {message}")]
    BadReply {
        /// The endpoint, without credentials.
        endpoint: String,
        /// The field of the reply, or `(reply)` for the whole of it.
        field: String,
        /// What is wrong, with the start of the reply.
        message: String,
    },

    /// A failure no input caused: a serialiser or renderer that failed, a broken invariant.
    /// Exit code 1.
    #[error("{what}: {message}")]
    Internal {
        /// What was being done.
        what: &'static str,
        /// What failed.
        message: String,
    },

    /// A value given by the user (command line, settings, scene, model file) is invalid.
    #[error("{source_name}: {field}: {message}")]
    InvalidInput {
        /// The file (or "command line") the value came from.
        source_name: String,
        /// The field or JSON path, e.g. `grasps[17].pose.quaternion_xyzw`.
        field: String,
        /// What is wrong with it, including the value.
        message: String,
    },
}

impl Error {
    /// True when the error was caused by bad input (the CLI exits with code 2 for these).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Io { action, .. } => *action == "reading",
            Self::UrdfParse { .. }
            | Self::UrdfModel { .. }
            | Self::InvalidInput { .. }
            | Self::FileTooLarge { .. }
            | Self::BadReply { .. } => true,
            Self::Remote { .. } | Self::Internal { .. } => false,
        }
    }

    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(
        source_name: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::InvalidInput {
            source_name: source_name.into(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Result alias for the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;
