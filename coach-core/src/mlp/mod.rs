//! A multilayer perceptron evaluated from a compiled model blob, with no allocation.
//!
//! The host compiles a trained network (ONNX) into a blob with [`write_blob`]; the coach reads it
//! back with [`parse_header`] (or [`parse_coach_header`], which also checks that the model was
//! trained on this build's observation layout) and [`copy_weights`], and runs it as an [`Mlp`]:
//! a [`Policy`]. The same code writes and reads blobs, on the host, in tests and on a
//! microcontroller.
//!
//! A blob, all integers and floats little-endian, with `L` layers and dims `d₀ … d_L`:
//!
//! | offset | bytes | field | value |
//! |---|---|---|---|
//! | 0 | 8 | magic | `CRMLP\0\0\x01` |
//! | 8 | 4 | format version | u32, [`FORMAT_VERSION`] |
//! | 12 | 4 | observation version | u32, the layout the model was trained on ([`OBS_VERSION`](crate::observation::OBS_VERSION)) |
//! | 16 | 1 | output mapping | u8, [`OutputMapping::code`](crate::policy::OutputMapping::code): 0 Q-values, 1 DDPG |
//! | 17 | 1 | layer count `L` | u8, 1..=[`MAX_LAYERS`] |
//! | 18 | 2 | reserved | 0 |
//! | 20 | 4(L+1) | dims `d₀ … d_L` | u32 each, 1..=[`MAX_WIDTH`]; `d₀` inputs, `d_L` = the mapping's outputs |
//! | 24 + 4L | `L` rounded up to a multiple of 4 | activations | u8 each, [`Activation::code`], then zeros |
//! | `H` | 4W | weights | f32; for each layer k, `d_{k+1} × d_k` weights row-major `[out][in]`, then `d_{k+1}` biases |
//! | `H` + 4W | 4 | CRC | CRC-32/ISO-HDLC of every byte before it |
//!
//! `H` (a multiple of 4) is the header length and `W = Σ d_{k+1}(d_k + 1)` the weight count. A
//! blob is exactly `H + 4W + 4` bytes long. Layer k computes `y = act_k(W_k x + b_k)`.
//!
//! Parsing checks every offset and size before use, so truncated blobs, absurd dims and flipped
//! bytes are refused with a [`BlobError`]; nothing here panics or allocates. Weights are copied
//! out as `f32`s ([`copy_weights`]) because a byte blob need not be 4-byte aligned. [`Mlp::forward`]
//! works in two stack buffers of [`MAX_WIDTH`] floats.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::mlp::{self, Activation, Mlp};
//! use coach_core::observation::{OBS_DIM, OBS_VERSION};
//! use coach_core::policy::{OutputMapping, Policy};
//! let dims = [OBS_DIM as u32, 27];
//! let mut weights = vec![0.0; OBS_DIM * 27 + 27];
//! weights[OBS_DIM * 27 + Formation::BALANCED.index() as usize] = 1.0; // one bias wins
//! let mut blob = vec![0; mlp::blob_len(&dims).unwrap()];
//! mlp::write_blob(&mut blob, OBS_VERSION, OutputMapping::QValues, &dims, &[Activation::Identity], &weights)
//!     .unwrap();
//! let mut buffer = vec![0.0; weights.len()];
//! let mut policy = Mlp::open(&blob, &mut buffer).unwrap();
//! assert_eq!(policy.decide(&[0.0; OBS_DIM]).unwrap().formation, Formation::BALANCED);
//! ```

mod blob;
mod dense;
mod error;
#[cfg(test)]
mod tests;

pub use blob::{Activation, MlpHeader, blob_len, copy_weights, parse_coach_header, parse_header, write_blob};
pub use error::{BlobError, MlpError};

use core::fmt;

use crate::observation::{OBS_DIM, Observation};
use crate::policy::{Decision, MAX_POLICY_OUTPUTS, Policy, PolicyError};

use blob::check_weights;
use dense::dense;

/// The first 8 bytes of every blob.
pub const MAGIC: [u8; 8] = *b"CRMLP\0\0\x01";
/// The blob format this module reads and writes.
pub const FORMAT_VERSION: u32 = 1;
/// Most layers a blob may have.
pub const MAX_LAYERS: usize = 8;
/// Widest layer (inputs included) a blob may have.
pub const MAX_WIDTH: usize = 512;

const FIXED_LEN: usize = 20;
const CRC_LEN: usize = 4;
const CRC32: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

const _: () = assert!(OBS_DIM <= MAX_WIDTH && MAX_POLICY_OUTPUTS <= MAX_WIDTH && MAX_LAYERS <= u8::MAX as usize);

/// A network ready to run: a checked header and its weights, held in any storage that reads
/// as a slice (a borrowed `&[f32]` on a microcontroller, an owned vector on a host).
///
/// The weights are checked once, by [`Mlp::new`], and cannot change afterwards, so running the
/// network never checks them again.
#[derive(Clone, Copy)]
pub struct Mlp<W> {
    header: MlpHeader,
    weights: W,
}

impl<W: AsRef<[f32]>> fmt::Debug for Mlp<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Mlp").field("header", &self.header).field("weights", &self.weights.as_ref().len()).finish()
    }
}

impl<'a> Mlp<&'a [f32]> {
    /// Opens a model for the coach: [`parse_coach_header`], [`copy_weights`] into `buffer`, then
    /// [`Mlp::new`].
    pub fn open(blob: &[u8], buffer: &'a mut [f32]) -> Result<Mlp<&'a [f32]>, BlobError> {
        let header = parse_coach_header(blob)?;
        let count = copy_weights(blob, &header, buffer)?;
        let weights: &'a [f32] = buffer;
        Mlp::new(header, weights.get(..count).ok_or(BlobError::BufferTooSmall { needed: count })?)
    }
}

impl<W: AsRef<[f32]>> Mlp<W> {
    /// A network from a header and its weights (exactly [`MlpHeader::weight_count`], all finite).
    pub fn new(header: MlpHeader, weights: W) -> Result<Mlp<W>, BlobError> {
        check_weights(&header.layout, weights.as_ref())?;
        Ok(Mlp { header, weights })
    }

    /// The header.
    pub fn header(&self) -> &MlpHeader {
        &self.header
    }

    /// The weights, in blob order.
    pub fn weights(&self) -> &[f32] {
        self.weights.as_ref()
    }

    /// Runs the network: `input` must have [`MlpHeader::input_dim`] values and `output` room for
    /// exactly [`MlpHeader::output_dim`].
    pub fn forward(&self, input: &[f32], output: &mut [f32]) -> Result<(), MlpError> {
        let (inputs, outputs) = (self.header.input_dim(), self.header.output_dim());
        if input.len() != inputs {
            return Err(MlpError::WrongInputLength { expected: inputs, got: input.len() });
        }
        if output.len() != outputs {
            return Err(MlpError::WrongOutputLength { expected: outputs, got: output.len() });
        }
        let mut a = [0.0f32; MAX_WIDTH];
        let mut b = [0.0f32; MAX_WIDTH];
        let (mut x, mut y) = (&mut a, &mut b);
        x.get_mut(..inputs).ok_or(MlpError::Inconsistent)?.copy_from_slice(input);
        let mut rest = self.weights.as_ref();
        for (pair, act) in self.header.dims().windows(2).zip(self.header.activations()) {
            let &[n_in, n_out] = pair else { return Err(MlpError::Inconsistent) };
            let (n_in, n_out) = (n_in as usize, n_out as usize);
            let (w, tail) = rest.split_at_checked(n_in * n_out).ok_or(MlpError::Inconsistent)?;
            let (bias, tail) = tail.split_at_checked(n_out).ok_or(MlpError::Inconsistent)?;
            rest = tail;
            let layer_in = x.get(..n_in).ok_or(MlpError::Inconsistent)?;
            let layer_out = y.get_mut(..n_out).ok_or(MlpError::Inconsistent)?;
            dense(w, bias, layer_in, layer_out);
            act.apply_all(layer_out);
            core::mem::swap(&mut x, &mut y);
        }
        output.copy_from_slice(x.get(..outputs).ok_or(MlpError::Inconsistent)?);
        Ok(())
    }
}

impl<W: AsRef<[f32]>> Policy for Mlp<W> {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        let mapping = self.header.mapping();
        let mut outputs = [0.0; MAX_POLICY_OUTPUTS];
        let got = self.header.output_dim();
        let outputs =
            outputs.get_mut(..got).ok_or(PolicyError::WrongOutputCount { expected: mapping.outputs(), got })?;
        self.forward(obs, outputs).map_err(|e| match e {
            MlpError::WrongInputLength { expected, got } => PolicyError::WrongInputCount { expected, got },
            MlpError::WrongOutputLength { expected, got } => PolicyError::WrongOutputCount { expected, got },
            MlpError::Inconsistent => PolicyError::Failed,
        })?;
        Decision::from_outputs(mapping, outputs)
    }
}
