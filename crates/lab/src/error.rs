//! The one error type of the library's verbs (run, replay, sweep, merge, faults, calibrate,
//! rig-log): a sentence naming the file, key and expectation, and what kind of failure it is,
//! so every shell maps it the same way (the command line to its exit code, Python to an
//! exception).

use std::fmt;

/// What kind of failure.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// Bad input: a scene, a file, an argument, an output place that cannot be written
    /// (the command line's exit code 2).
    Input,
    /// A stop asked from outside (Ctrl-C, SIGTERM) ended the work; the message says what was
    /// kept.
    Interrupted,
    /// Anything else (the command line's exit code 1).
    Other,
}

/// A failure of a library verb.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LabError {
    /// What kind of failure.
    pub kind: ErrorKind,
    /// One readable sentence.
    pub message: String,
}

impl LabError {
    /// Bad input.
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            kind: ErrorKind::Input,
            message: message.into(),
        }
    }

    /// Stopped from outside; `message` says what was kept.
    pub fn interrupted(message: impl Into<String>) -> Self {
        Self {
            kind: ErrorKind::Interrupted,
            message: message.into(),
        }
    }

    /// Anything else.
    pub fn other(message: impl Into<String>) -> Self {
        Self {
            kind: ErrorKind::Other,
            message: message.into(),
        }
    }
}

impl fmt::Display for LabError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LabError {}

impl From<crate::scene::SceneError> for LabError {
    fn from(e: crate::scene::SceneError) -> Self {
        LabError::input(e.0)
    }
}
