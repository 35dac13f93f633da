//! Why a radio replay or the radio benchmark stopped: the link, the recording replayed, or
//! firmware-sim's harness served beside it.

use std::path::PathBuf;

use firmware_sim::harness::HarnessError;

use super::link::LinkError;
use crate::recording::RecordingError;

/// Why `coach replay --radio` or `coach bench radio` could not run to the end.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum RadioRunError {
    /// The link could not be opened or closed.
    #[error("{0}")]
    Link(LinkError),
    /// The recording being replayed could not be read.
    #[error("cannot read the recording {}: {cause}", path.display())]
    Recording {
        /// The recording.
        path: PathBuf,
        /// Why not.
        cause: RecordingError,
    },
    /// firmware-sim's harness could not start or failed.
    #[error("{what}: {cause}")]
    Harness {
        /// What was being done.
        what: &'static str,
        /// The harness's reason.
        cause: HarnessError,
    },
    /// The harness's thread could not be started.
    #[error("cannot start the firmware-sim harness: {0}")]
    Spawn(std::io::Error),
}

impl From<LinkError> for RadioRunError {
    fn from(e: LinkError) -> RadioRunError {
        RadioRunError::Link(e)
    }
}
