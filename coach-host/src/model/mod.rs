//! Policy networks on the host: the plain [`MlpSpec`] trainers produce, ONNX files to store and
//! exchange them, tract-onnx to run them, and the `coach model` commands.
//!
//! | module | what it is |
//! |---|---|
//! | [`spec`] | the network as plain data, its validation, seeded random init, a reference forward pass |
//! | [`onnx`] | writing an [`MlpSpec`] as ONNX and reading it back |
//! | [`summary`] | what any ONNX file declares, for `coach model inspect` |
//! | [`tract_policy`] | an ONNX model optimised once by tract and run per observation |
//! | [`command`] | the `coach model` subcommands |
//!
//! Every failure on a bad file (missing, truncated, not ONNX, unsupported ops, wrong shapes,
//! wrong observation version) is a [`ModelError`] naming the file and the problem, never a panic.

#[cfg(feature = "cli")]
pub mod command;
#[cfg(feature = "cli")]
pub mod onnx;
pub mod spec;
#[cfg(feature = "cli")]
pub mod summary;
#[cfg(feature = "cli")]
pub mod tract_policy;

use std::path::PathBuf;

#[cfg(feature = "cli")]
pub use command::ModelCommand;
pub use spec::{Activation, DenseLayer, Mapping, MlpSpec, SpecError};
#[cfg(feature = "cli")]
pub use tract_policy::TractPolicy;

/// The largest model file read, bytes: far above any coach network (the shipped ones are about
/// 100 kB, a 68-256-256-27 MLP 350 kB), and small enough that a wrong path such as `/dev/zero`
/// is refused at once instead of filling memory.
pub const MAX_MODEL_BYTES: u64 = 64 << 20;

/// Reads a model file (ONNX or a compiled blob) of at most [`MAX_MODEL_BYTES`].
pub fn read_model_file(path: &std::path::Path) -> Result<Vec<u8>, ModelError> {
    use std::io::Read;
    let read = |cause| ModelError::Read { path: path.into(), cause };
    let file = std::fs::File::open(path).map_err(read)?;
    let mut bytes = Vec::new();
    file.take(MAX_MODEL_BYTES + 1).read_to_end(&mut bytes).map_err(read)?;
    if bytes.len() as u64 > MAX_MODEL_BYTES {
        return Err(ModelError::TooLarge { path: path.into(), limit: MAX_MODEL_BYTES });
    }
    Ok(bytes)
}

/// What went wrong reading, writing or running a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file is larger than any model (or endless, like `/dev/zero`).
    #[error("{} is larger than {limit} bytes: not a model", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// [`MAX_MODEL_BYTES`].
        limit: u64,
    },
    /// The file could not be read.
    #[error("cannot read {}: {cause}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// The file could not be written.
    #[error("cannot write {}: {cause}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        cause: std::io::Error,
    },
    /// The file is not an ONNX model at all.
    #[error("{} is not an ONNX model: {detail}", path.display())]
    NotOnnx {
        /// The file.
        path: PathBuf,
        /// Why not.
        detail: String,
    },
    /// An ONNX model, but not of the shape this code handles (an op, attribute or structure).
    #[error("{}: {detail}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What was found.
        detail: String,
    },
    /// A tensor or graph input/output of the wrong shape or type.
    #[error("{}: {detail}", path.display())]
    Shape {
        /// The file.
        path: PathBuf,
        /// Expected against found.
        detail: String,
    },
    /// A coach metadata entry missing or unreadable.
    #[error("{}: metadata `{key}` {detail}", path.display())]
    Metadata {
        /// The file.
        path: PathBuf,
        /// The metadata key.
        key: String,
        /// What is wrong with it.
        detail: String,
    },
    /// A model made for another observation layout.
    #[error(
        "{} was made for observation v{found}, but this coach-core builds observation v{expected}: retrain or re-export it",
        path.display()
    )]
    ObsVersion {
        /// The file.
        path: PathBuf,
        /// The version the model records.
        found: u32,
        /// [`coach_core::observation::OBS_VERSION`].
        expected: u32,
    },
    /// The network itself is malformed.
    #[error("{}: {cause}", path.display())]
    Spec {
        /// The file, or a description of where the network came from.
        path: PathBuf,
        /// What is malformed.
        cause: SpecError,
    },
    /// A compiled blob coach-core refused (not a blob, truncated, a shape it does not take,
    /// non-finite weights).
    #[error("{} is not a usable compiled model: {cause}", path.display())]
    Blob {
        /// The file, or a description of where the blob came from.
        path: PathBuf,
        /// coach-core's reason.
        cause: coach_core::mlp::BlobError,
    },
    /// coach-core's evaluator did not run (an input or output of the wrong width).
    #[error("the network did not run: {0}")]
    Forward(coach_core::mlp::MlpError),
    /// tract refused or failed to run the model.
    #[error("{}: tract could not {stage} the model: {cause:#}", path.display())]
    Tract {
        /// The file.
        path: PathBuf,
        /// `load`, `optimise` or `run`.
        stage: &'static str,
        /// tract's error chain.
        cause: anyhow::Error,
    },
    /// The outputs select no formation (NaN where a value is needed).
    #[error("{}: the outputs select no formation: {cause}", path.display())]
    NoFormation {
        /// The file.
        path: PathBuf,
        /// coach-core's reason.
        cause: coach_core::policy::PolicyError,
    },
    /// An observation of the wrong length.
    #[error("the observation has {found} values, the model expects {expected}")]
    InputLength {
        /// The model's input width.
        expected: usize,
        /// The observation's length.
        found: usize,
    },
    /// Caller metadata that would overwrite a key written from the spec.
    #[error("metadata key `{0}` is written from the network itself and cannot be given")]
    ReservedMetadata(String),
}

/// The result of model operations.
pub type Result<T, E = ModelError> = std::result::Result<T, E>;
