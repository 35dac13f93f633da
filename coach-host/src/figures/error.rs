//! Why a figure or a training log could not be drawn or read.

use std::path::PathBuf;

use plotters::drawing::DrawingAreaErrorKind;

/// Why a figure was not written, or a training log not read.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The folder of a figure could not be created.
    #[error("creating {}: {cause}", path.display())]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// plotters could not draw or write a figure's file.
    #[error("drawing {}: {cause}", path.display())]
    Draw {
        /// The PNG or SVG file.
        path: PathBuf,
        /// plotters' reason.
        cause: DrawError,
    },
    /// A training log could not be read.
    #[error("reading the training log {}: {cause}", path.display())]
    ReadLog {
        /// The log.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// A line of a training log is not an entry.
    #[error("{source_name} line {line}: not a training log entry: {cause}")]
    LogLine {
        /// The log's name.
        source_name: String,
        /// The line, from 1.
        line: usize,
        /// serde_json's reason.
        cause: serde_json::Error,
    },
}

/// A drawing failure in plotters' words (its error type is generic over the backend, so the
/// figures keep its text).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> DrawError {
        DrawError(e.to_string())
    }
}

/// The result of drawing onto a backend.
pub(super) type Drawn<T = ()> = Result<T, DrawError>;
