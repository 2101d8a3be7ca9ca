//! One error type for every file this crate writes or reads. Its message is one sentence that
//! names the file the user asked for (not the temporary `.partial` beside it).

use crate::live::LiveError;
use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong, and with which file.
#[derive(Debug)]
pub enum RecordError {
    /// The `.rrd` recording could not be written.
    WriteRrd {
        /// The recording the caller asked for.
        path: PathBuf,
        /// Why, in words.
        detail: String,
    },
    /// The CSV table could not be written.
    WriteCsv {
        /// The table the caller asked for.
        path: PathBuf,
        /// Why, in words.
        detail: String,
    },
    /// The `.rrd` recording could not be read back.
    ReadRrd {
        /// The recording the caller asked for.
        path: PathBuf,
        /// Why, in words.
        detail: String,
    },
    /// The run could not be streamed to a viewer or served (`crate::live`).
    Live(LiveError),
}

impl RecordError {
    pub(crate) fn write_rrd(path: &Path, detail: impl fmt::Display) -> Self {
        Self::WriteRrd {
            path: path.to_path_buf(),
            detail: detail.to_string(),
        }
    }

    pub(crate) fn write_csv(path: &Path, detail: impl fmt::Display) -> Self {
        Self::WriteCsv {
            path: path.to_path_buf(),
            detail: detail.to_string(),
        }
    }

    pub(crate) fn read_rrd(path: &Path, detail: impl fmt::Display) -> Self {
        Self::ReadRrd {
            path: path.to_path_buf(),
            detail: detail.to_string(),
        }
    }

    /// The file the error is about (`None` for a viewer's error).
    pub fn path(&self) -> Option<&Path> {
        match self {
            Self::WriteRrd { path, .. }
            | Self::WriteCsv { path, .. }
            | Self::ReadRrd { path, .. } => Some(path),
            Self::Live(_) => None,
        }
    }

    /// True when the request is at fault, not the machine (`LiveError::input`): exit code 2.
    pub fn is_input(&self) -> bool {
        matches!(self, Self::Live(e) if e.input)
    }
}

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::WriteRrd { path, detail } => {
                write!(f, "cannot write the recording {}: {detail}", path.display())
            }
            Self::WriteCsv { path, detail } => {
                write!(f, "cannot write the CSV file {}: {detail}", path.display())
            }
            Self::ReadRrd { path, detail } => {
                write!(f, "cannot read the recording {}: {detail}", path.display())
            }
            Self::Live(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RecordError {}
