//! Why training could not start or go on: one flat enum for the trainers, their networks, replay,
//! logs and checkpoints. Each message carries its cause once (causes are fields, not sources), so
//! `{}` and a chain of causes print the same text.

use std::path::PathBuf;

/// Why a training run, or one of its parts, failed.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A configuration value the trainer cannot run with.
    #[error("invalid training configuration: {0}")]
    Config(String),
    /// A tensor operation failed (shapes, dtypes or the device).
    #[error("tensor computation failed: {0}")]
    Tensor(candle_core::Error),
    /// A file could not be read, written or created.
    #[error("{what} {}: {cause}", path.display())]
    Io {
        /// What was being done: "reading the checkpoint", "opening the training log", ...
        what: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// A checkpoint's tensors could not be read or written.
    #[error("{what} {}: {cause}", path.display())]
    Weights {
        /// What was being done: "reading the checkpoint weights" or "writing ...".
        what: &'static str,
        /// The safetensors file.
        path: PathBuf,
        /// candle's reason (boxed: candle's error is large, and this one is rare).
        cause: Box<candle_core::Error>,
    },
    /// A JSON file or line could not be read or written.
    #[error("{what} {}: {cause}", path.display())]
    Json {
        /// What was being done.
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// serde_json's reason.
        cause: serde_json::Error,
    },
    /// A checkpoint state file that is not one.
    #[error("{} is not a coach-rl checkpoint: {cause}", path.display())]
    NotACheckpoint {
        /// The state file.
        path: PathBuf,
        /// serde_json's reason.
        cause: serde_json::Error,
    },
    /// A checkpoint written by the other algorithm's trainer.
    #[error("{} is a {found} checkpoint, not a {expected} one", path.display())]
    WrongAlgorithm {
        /// The checkpoint's state file.
        path: PathBuf,
        /// The algorithm it records.
        found: String,
        /// The algorithm resuming it.
        expected: &'static str,
    },
    /// A checkpoint of networks of another shape than the run's.
    #[error("the checkpoint's networks have hidden layers {found:?}, this run {expected:?}")]
    HiddenLayers {
        /// The checkpoint's hidden widths.
        found: Vec<usize>,
        /// The run's.
        expected: Vec<usize>,
    },
    /// A tensor the network needs is missing from the checkpoint's weights.
    #[error("the checkpoint has no tensor {0}")]
    MissingTensor(String),
    /// A checkpoint tensor of the wrong shape.
    #[error("the checkpoint's {key} has shape {found:?}, the network needs {expected:?}")]
    TensorShape {
        /// The tensor's name.
        key: String,
        /// Its shape in the checkpoint.
        found: Vec<usize>,
        /// The shape the network needs.
        expected: Vec<usize>,
    },
    /// An opponent that is not a team.
    #[error("opponent: {0}")]
    Opponent(crate::team::TeamSpecError),
    /// The trained network does not export (never the case for a network the trainer built).
    #[error("exporting the network: {0}")]
    Export(crate::model::spec::SpecError),
    /// The learner's network could not be played in a trial (a weight went non-finite).
    #[error("trying the learner: {0}")]
    Trial(crate::model::ModelError),
}

impl From<candle_core::Error> for TrainError {
    fn from(e: candle_core::Error) -> TrainError {
        TrainError::Tensor(e)
    }
}

/// The result of training operations.
pub type Result<T, E = TrainError> = std::result::Result<T, E>;

/// `Err(TrainError::Config(..))` unless `ok`.
pub fn require(ok: bool, what: &str) -> Result<()> {
    if ok { Ok(()) } else { Err(TrainError::Config(what.to_string())) }
}
