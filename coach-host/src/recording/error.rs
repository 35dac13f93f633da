//! Why a recording could not be written or opened.
//!
//! A torn or corrupt tail is not an error: readers stop before it and report it as a
//! [`super::Tail`]. What is an error is a file that is not a recording at all, one of another
//! format version, one whose header is cut or damaged, and I/O failing.

/// Why a recording could not be written or read.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// Reading or writing the file failed (the I/O error is in the message, not a source, so a
    /// chain of causes prints it once).
    #[error("reading or writing the recording failed: {0}")]
    Io(std::io::Error),
    /// The file does not start with the recording magic bytes.
    #[error("not a coach recording (the file does not start with \"COACHREC\")")]
    NotARecording,
    /// The file is a recording of another format version.
    #[error("recording format version {found}, but this coach reads only versions {oldest} to {supported}")]
    UnsupportedVersion {
        /// The version in the file.
        found: u16,
        /// The oldest version this build reads.
        oldest: u16,
        /// The newest version this build reads (the one it writes).
        supported: u16,
    },
    /// The file ends before its header record is complete.
    #[error("the recording ends inside its header ({len} bytes in all)")]
    TruncatedHeader {
        /// Length of the file.
        len: u64,
    },
    /// The header record's length, checksum or contents are wrong.
    #[error("the recording's header is corrupt: {0}")]
    CorruptHeader(&'static str),
    /// A record could not be encoded.
    #[error("cannot encode a record: {0}")]
    Encode(postcard::Error),
    /// A record is longer than the format allows.
    #[error("a record of {len} bytes is longer than the format allows")]
    RecordTooLong {
        /// Its encoded length.
        len: usize,
    },
    /// The match's teams see vision through a hold other than coach-core's; a recording does not
    /// carry the hold, and its replay uses coach-core's, so it could not replay identically.
    #[error(
        "a match whose vision hold is {hold_us} µs cannot be recorded: its replay uses coach-core's, {} µs",
        coach_core::vision_hold::HOLD_US
    )]
    UnreplayableHold {
        /// The match's hold, microseconds.
        hold_us: u64,
    },
}

impl From<std::io::Error> for RecordingError {
    fn from(e: std::io::Error) -> RecordingError {
        RecordingError::Io(e)
    }
}

/// Regression (hardening issue, defect 10): the I/O variant printed its source as its own
/// message, so a chain of causes (`{:#}`) said it twice: "Is a directory (os error 21): Is a
/// directory (os error 21)".
#[cfg(test)]
mod cause_printed_once {
    use super::*;

    #[test]
    fn an_io_failure_names_its_cause_once() {
        let dir = std::env::temp_dir();
        let err = RecordingError::from(std::fs::read(&dir).unwrap_err());
        let cause = std::fs::read(&dir).unwrap_err().to_string();
        let text = format!("{:#}", anyhow::Error::from(err));
        assert_eq!(text.matches(&cause).count(), 1, "{text}");
        assert!(text.starts_with("reading or writing the recording failed: "), "{text}");
    }
}
