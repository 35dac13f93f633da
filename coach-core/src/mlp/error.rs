//! Why a blob was refused, or a network did not run.

use core::fmt;

use super::{FORMAT_VERSION, MAX_LAYERS, MAX_WIDTH};

/// Why a blob, or weights for it, were refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BlobError {
    /// Shorter than its own header.
    Truncated,
    /// Not a model blob: the first 8 bytes are not [`MAGIC`](super::MAGIC).
    BadMagic,
    /// A blob format this build does not read.
    UnsupportedVersion(u32),
    /// Not 1..=[`MAX_LAYERS`] layers.
    BadLayerCount(usize),
    /// A width of 0 or above [`MAX_WIDTH`]; `index` 0 is the input.
    BadDim {
        /// Which dim.
        index: usize,
        /// Its value.
        dim: u32,
    },
    /// The blob's length disagrees with its header's sizes.
    WrongLength {
        /// Length the header implies.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// The CRC does not match: the blob was corrupted.
    Crc,
    /// A reserved or padding byte is not zero.
    ReservedNotZero,
    /// An output mapping code this build does not know.
    UnknownMapping(u8),
    /// An activation code this build does not know.
    UnknownActivation {
        /// Which layer.
        layer: usize,
        /// Its code.
        code: u8,
    },
    /// Not one activation per layer.
    WrongActivationCount {
        /// Number of layers.
        expected: usize,
        /// Activations given.
        got: usize,
    },
    /// The last layer's width is not the number of outputs the mapping reads.
    WrongOutputDim {
        /// Outputs the mapping reads.
        expected: usize,
        /// Width of the last layer.
        got: usize,
    },
    /// The model was trained on another observation layout.
    WrongObsVersion {
        /// This build's [`OBS_VERSION`](crate::observation::OBS_VERSION).
        expected: u32,
        /// The model's.
        got: u32,
    },
    /// The model's input width is not [`OBS_DIM`](crate::observation::OBS_DIM).
    WrongInputDim {
        /// [`OBS_DIM`](crate::observation::OBS_DIM).
        expected: usize,
        /// The model's input width.
        got: usize,
    },
    /// Not as many weights as the dims need.
    WrongWeightCount {
        /// Weights and biases the dims need.
        expected: usize,
        /// Weights given.
        got: usize,
    },
    /// A weight is NaN or infinite.
    NotFinite {
        /// Its position among the weights.
        index: usize,
    },
    /// The output buffer is too small.
    BufferTooSmall {
        /// Length needed.
        needed: usize,
    },
}

impl fmt::Display for BlobError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BlobError::Truncated => write!(f, "the model blob is cut short"),
            BlobError::BadMagic => write!(f, "not a model blob (bad magic bytes)"),
            BlobError::UnsupportedVersion(v) => {
                write!(f, "model blob format {v} is not supported (this build reads {FORMAT_VERSION})")
            }
            BlobError::BadLayerCount(n) => write!(f, "{n} layers: a model has 1 to {MAX_LAYERS}"),
            BlobError::BadDim { index, dim } => write!(f, "dim {index} is {dim}: widths are 1 to {MAX_WIDTH}"),
            BlobError::WrongLength { expected, got } => {
                write!(f, "the model blob is {got} bytes where its header says {expected}")
            }
            BlobError::Crc => write!(f, "the model blob's CRC does not match: it is corrupted"),
            BlobError::ReservedNotZero => write!(f, "a reserved byte of the model blob is not zero"),
            BlobError::UnknownMapping(c) => write!(f, "unknown output mapping code {c}"),
            BlobError::UnknownActivation { layer, code } => {
                write!(f, "layer {layer} has unknown activation code {code}")
            }
            BlobError::WrongActivationCount { expected, got } => write!(f, "{got} activations for {expected} layers"),
            BlobError::WrongOutputDim { expected, got } => {
                write!(f, "the last layer has {got} outputs where the mapping reads {expected}")
            }
            BlobError::WrongObsVersion { expected, got } => {
                write!(f, "the model was trained on observation layout {got}, this build makes layout {expected}")
            }
            BlobError::WrongInputDim { expected, got } => {
                write!(f, "the model takes {got} inputs, an observation has {expected}")
            }
            BlobError::WrongWeightCount { expected, got } => write!(f, "{got} weights where the dims need {expected}"),
            BlobError::NotFinite { index } => write!(f, "weight {index} is NaN or infinite"),
            BlobError::BufferTooSmall { needed } => write!(f, "the buffer is too small: {needed} needed"),
        }
    }
}

impl core::error::Error for BlobError {}

/// Why [`Mlp::forward`](super::Mlp::forward) did not run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MlpError {
    /// The input does not have the network's input width.
    WrongInputLength {
        /// The network's input width.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// The output slice does not have the network's output width.
    WrongOutputLength {
        /// The network's output width.
        expected: usize,
        /// Room given.
        got: usize,
    },
    /// The weights do not fit the header (never the case for an [`Mlp`](super::Mlp) made by
    /// [`Mlp::new`](super::Mlp::new)).
    Inconsistent,
}

impl fmt::Display for MlpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MlpError::WrongInputLength { expected, got } => {
                write!(f, "{got} inputs where the network takes {expected}")
            }
            MlpError::WrongOutputLength { expected, got } => {
                write!(f, "room for {got} outputs where the network makes {expected}")
            }
            MlpError::Inconsistent => write!(f, "the network's weights do not fit its header"),
        }
    }
}

impl core::error::Error for MlpError {}
