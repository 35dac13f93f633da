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
//! | 12 | 4 | observation version | u32, the layout the model was trained on ([`OBS_VERSION`]) |
//! | 16 | 1 | output mapping | u8, [`OutputMapping::code`]: 0 Q-values, 1 DDPG |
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

use core::fmt;

use crate::observation::{OBS_DIM, OBS_VERSION, Observation};
use crate::policy::{Decision, MAX_POLICY_OUTPUTS, OutputMapping, Policy, PolicyError};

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

/// A layer's activation function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// `x`.
    Identity,
    /// `max(x, 0)`; NaN stays NaN.
    Relu,
    /// `tanh(x)`.
    Tanh,
}

impl Activation {
    /// The code a blob stores: 0 identity, 1 relu, 2 tanh.
    pub const fn code(self) -> u8 {
        match self {
            Activation::Identity => 0,
            Activation::Relu => 1,
            Activation::Tanh => 2,
        }
    }

    /// The activation a code names, if any.
    pub const fn from_code(code: u8) -> Option<Activation> {
        match code {
            0 => Some(Activation::Identity),
            1 => Some(Activation::Relu),
            2 => Some(Activation::Tanh),
            _ => None,
        }
    }

    /// The activation of one value.
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Activation::Identity => x,
            Activation::Relu => {
                if x < 0.0 {
                    0.0
                } else {
                    x
                }
            }
            Activation::Tanh => libm::tanhf(x),
        }
    }

    fn apply_all(self, values: &mut [f32]) {
        match self {
            Activation::Identity => {}
            Activation::Relu => values.iter_mut().for_each(|v| *v = if *v < 0.0 { 0.0 } else { *v }),
            Activation::Tanh => values.iter_mut().for_each(|v| *v = libm::tanhf(*v)),
        }
    }
}

/// A blob's header, checked: its sizes agree with each other and with the blob it came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MlpHeader {
    obs_version: u32,
    mapping: OutputMapping,
    layers: usize,
    dims: [u32; MAX_LAYERS + 1],
    activations: [Activation; MAX_LAYERS],
    layout: Layout,
}

impl MlpHeader {
    /// The observation layout version the model was trained on.
    pub fn obs_version(&self) -> u32 {
        self.obs_version
    }

    /// How the outputs become a formation.
    pub fn mapping(&self) -> OutputMapping {
        self.mapping
    }

    /// Layer widths, inputs first: one more than there are layers.
    pub fn dims(&self) -> &[u32] {
        self.dims.get(..=self.layers).unwrap_or(&self.dims)
    }

    /// Each layer's activation.
    pub fn activations(&self) -> &[Activation] {
        self.activations.get(..self.layers).unwrap_or(&self.activations)
    }

    /// Number of inputs.
    pub fn input_dim(&self) -> usize {
        self.dims.first().map_or(0, |d| *d as usize)
    }

    /// Number of outputs.
    pub fn output_dim(&self) -> usize {
        self.dims().last().map_or(0, |d| *d as usize)
    }

    /// Number of weights and biases, all layers together.
    pub fn weight_count(&self) -> usize {
        self.layout.weight_count
    }

    /// Byte offset of the first weight in the blob.
    pub fn header_len(&self) -> usize {
        self.layout.header_len
    }

    /// Length in bytes of the whole blob.
    pub fn blob_len(&self) -> usize {
        self.layout.blob_len
    }

    /// Checks that a coach of this build can feed the model: same observation layout, and
    /// [`OBS_DIM`] inputs.
    pub fn check_coach(&self) -> Result<(), BlobError> {
        if self.obs_version != OBS_VERSION {
            return Err(BlobError::WrongObsVersion { expected: OBS_VERSION, got: self.obs_version });
        }
        if self.input_dim() != OBS_DIM {
            return Err(BlobError::WrongInputDim { expected: OBS_DIM, got: self.input_dim() });
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Layout {
    header_len: usize,
    weight_count: usize,
    blob_len: usize,
}

/// The sizes `dims` imply, once each is checked.
fn layout(dims: &[u32]) -> Result<Layout, BlobError> {
    let layers = dims.len().saturating_sub(1);
    if !(1..=MAX_LAYERS).contains(&layers) {
        return Err(BlobError::BadLayerCount(layers));
    }
    for (index, &dim) in dims.iter().enumerate() {
        if dim == 0 || dim as usize > MAX_WIDTH {
            return Err(BlobError::BadDim { index, dim });
        }
    }
    // Overflow needs a usize narrower than 32 bits: the largest network has 8 × 512 × 513 weights.
    let overflow = BlobError::BadLayerCount(layers);
    let mut weight_count: usize = 0;
    for pair in dims.windows(2) {
        if let &[inputs, outputs] = pair {
            let layer = (inputs as usize).checked_add(1).and_then(|i| i.checked_mul(outputs as usize));
            weight_count = layer.and_then(|n| weight_count.checked_add(n)).ok_or(overflow)?;
        }
    }
    let header_len = FIXED_LEN + 4 * dims.len() + layers.next_multiple_of(4);
    let blob_len = weight_count.checked_mul(4).and_then(|w| w.checked_add(header_len + CRC_LEN)).ok_or(overflow)?;
    Ok(Layout { header_len, weight_count, blob_len })
}

/// Length in bytes of a blob with these dims, or `None` if they are not a valid network.
pub fn blob_len(dims: &[u32]) -> Option<usize> {
    layout(dims).ok().map(|l| l.blob_len)
}

fn u32_at(blob: &[u8], at: usize) -> Option<u32> {
    let bytes = blob.get(at..at.checked_add(4)?)?;
    bytes.try_into().ok().map(u32::from_le_bytes)
}

/// Reads and checks a blob's header, sizes and CRC; the observation version and input width may be
/// anything (see [`parse_coach_header`]).
pub fn parse_header(blob: &[u8]) -> Result<MlpHeader, BlobError> {
    let fixed = blob.get(..FIXED_LEN).ok_or(BlobError::Truncated)?;
    let (magic, fields) = fixed.split_at_checked(MAGIC.len()).ok_or(BlobError::Truncated)?;
    if magic != MAGIC {
        return Err(BlobError::BadMagic);
    }
    let version = u32_at(blob, 8).ok_or(BlobError::Truncated)?;
    if version != FORMAT_VERSION {
        return Err(BlobError::UnsupportedVersion(version));
    }
    let obs_version = u32_at(blob, 12).ok_or(BlobError::Truncated)?;
    let &[_, _, _, _, _, _, _, _, mapping_code, layer_count, reserved0, reserved1] = fields else {
        return Err(BlobError::Truncated);
    };
    let layers = usize::from(layer_count);
    if !(1..=MAX_LAYERS).contains(&layers) {
        return Err(BlobError::BadLayerCount(layers));
    }
    let mut dims = [0u32; MAX_LAYERS + 1];
    for (i, dim) in dims.iter_mut().take(layers + 1).enumerate() {
        *dim = u32_at(blob, FIXED_LEN + 4 * i).ok_or(BlobError::Truncated)?;
    }
    let dims_used = dims.get(..=layers).ok_or(BlobError::BadLayerCount(layers))?;
    let layout = layout(dims_used)?;
    let codes_at = FIXED_LEN + 4 * (layers + 1);
    let codes = blob.get(codes_at..layout.header_len).ok_or(BlobError::Truncated)?;
    if blob.len() != layout.blob_len {
        return Err(BlobError::WrongLength { expected: layout.blob_len, got: blob.len() });
    }
    let (body, crc) = blob.split_last_chunk::<CRC_LEN>().ok_or(BlobError::Truncated)?;
    if u32::from_le_bytes(*crc) != CRC32.checksum(body) {
        return Err(BlobError::Crc);
    }
    let mapping = OutputMapping::from_code(mapping_code).ok_or(BlobError::UnknownMapping(mapping_code))?;
    let (codes, padding) = codes.split_at_checked(layers).ok_or(BlobError::Truncated)?;
    if reserved0 != 0 || reserved1 != 0 || padding.iter().any(|b| *b != 0) {
        return Err(BlobError::ReservedNotZero);
    }
    let mut activations = [Activation::Identity; MAX_LAYERS];
    for (layer, (slot, &code)) in activations.iter_mut().zip(codes).enumerate() {
        *slot = Activation::from_code(code).ok_or(BlobError::UnknownActivation { layer, code })?;
    }
    let header = MlpHeader { obs_version, mapping, layers, dims, activations, layout };
    if header.output_dim() != mapping.outputs() {
        return Err(BlobError::WrongOutputDim { expected: mapping.outputs(), got: header.output_dim() });
    }
    Ok(header)
}

/// [`parse_header`], then [`MlpHeader::check_coach`]: a model this build's coach can run.
pub fn parse_coach_header(blob: &[u8]) -> Result<MlpHeader, BlobError> {
    let header = parse_header(blob)?;
    header.check_coach()?;
    Ok(header)
}

/// Copies the weights of `blob`, whose header is `header`, into the start of `out`; returns how
/// many were copied ([`MlpHeader::weight_count`]).
pub fn copy_weights(blob: &[u8], header: &MlpHeader, out: &mut [f32]) -> Result<usize, BlobError> {
    if blob.len() != header.blob_len() {
        return Err(BlobError::WrongLength { expected: header.blob_len(), got: blob.len() });
    }
    let count = header.weight_count();
    let out = out.get_mut(..count).ok_or(BlobError::BufferTooSmall { needed: count })?;
    let (body, _) = blob.split_last_chunk::<CRC_LEN>().ok_or(BlobError::Truncated)?;
    let (words, _) = body.get(header.header_len()..).ok_or(BlobError::Truncated)?.as_chunks::<4>();
    for (w, b) in out.iter_mut().zip(words) {
        *w = f32::from_le_bytes(*b);
    }
    Ok(count)
}

/// Writes a blob into the start of `out`; returns its length ([`blob_len`]). `weights` holds each
/// layer's `[out][in]` weights then its biases, layer after layer; all must be finite.
pub fn write_blob(
    out: &mut [u8],
    obs_version: u32,
    mapping: OutputMapping,
    dims: &[u32],
    activations: &[Activation],
    weights: &[f32],
) -> Result<usize, BlobError> {
    let layout = layout(dims)?;
    let layers = activations.len();
    if layers + 1 != dims.len() {
        return Err(BlobError::WrongActivationCount { expected: dims.len().saturating_sub(1), got: layers });
    }
    let outputs = dims.last().map_or(0, |d| *d as usize);
    if outputs != mapping.outputs() {
        return Err(BlobError::WrongOutputDim { expected: mapping.outputs(), got: outputs });
    }
    check_weights(&layout, weights)?;
    let needed = layout.blob_len;
    let mut w = Writer { buf: out.get_mut(..needed).ok_or(BlobError::BufferTooSmall { needed })?, at: 0 };
    w.put(&MAGIC);
    w.put(&FORMAT_VERSION.to_le_bytes());
    w.put(&obs_version.to_le_bytes());
    // `layout` checked that the layer count is at most MAX_LAYERS, which fits a byte.
    w.put(&[mapping.code(), layers as u8, 0, 0]);
    dims.iter().for_each(|d| w.put(&d.to_le_bytes()));
    activations.iter().for_each(|a| w.put(&[a.code()]));
    (layers..layers.next_multiple_of(4)).for_each(|_| w.put(&[0]));
    weights.iter().for_each(|x| w.put(&x.to_le_bytes()));
    let crc = CRC32.checksum(w.buf.get(..w.at).unwrap_or_default());
    w.put(&crc.to_le_bytes());
    if w.at != needed {
        return Err(BlobError::WrongLength { expected: needed, got: w.at });
    }
    Ok(needed)
}

/// Writes bytes one after another into a buffer sized beforehand.
struct Writer<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, bytes: &[u8]) {
        let end = self.at.saturating_add(bytes.len());
        if let Some(dst) = self.buf.get_mut(self.at..end) {
            dst.copy_from_slice(bytes);
        }
        self.at = end;
    }
}

fn check_weights(layout: &Layout, weights: &[f32]) -> Result<(), BlobError> {
    if weights.len() != layout.weight_count {
        return Err(BlobError::WrongWeightCount { expected: layout.weight_count, got: weights.len() });
    }
    match weights.iter().position(|w| !w.is_finite()) {
        Some(index) => Err(BlobError::NotFinite { index }),
        None => Ok(()),
    }
}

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

/// `y = W x + b` for row-major `W`, [`ROWS`] rows at a time so that they share the loads of `x`
/// and keep enough independent sums in flight to fill the floating-point units.
fn dense(w: &[f32], bias: &[f32], x: &[f32], y: &mut [f32]) {
    let n = x.len();
    if n == 0 {
        return;
    }
    let blocks = w.chunks_exact(ROWS * n);
    let rest = blocks.remainder();
    let (bias_blocks, rest_bias) = bias.as_chunks::<ROWS>();
    let (y_blocks, rest_y) = y.as_chunks_mut::<ROWS>();
    for ((block, b), out) in blocks.zip(bias_blocks).zip(y_blocks) {
        let mut rows = block.chunks_exact(n);
        let (Some(r0), Some(r1), Some(r2), Some(r3)) = (rows.next(), rows.next(), rows.next(), rows.next()) else {
            continue;
        };
        for ((o, s), b) in out.iter_mut().zip(dot4([r0, r1, r2, r3], x)).zip(b) {
            *o = s + b;
        }
    }
    for ((row, b), o) in rest.chunks_exact(n).zip(rest_bias).zip(rest_y) {
        *o = dot1(row, x) + b;
    }
}

/// Rows [`dense`] works on together.
const ROWS: usize = 4;
/// Independent partial sums per row; two SSE or NEON registers, one AVX register.
const LANES: usize = 8;

type Lanes = [f32; LANES];

#[inline(always)]
fn mul_add(acc: &mut Lanes, w: &Lanes, x: &Lanes) {
    for ((a, w), x) in acc.iter_mut().zip(w).zip(x) {
        *a += w * x;
    }
}

fn tail_dot(w: &[f32], x: &[f32]) -> f32 {
    w.iter().zip(x).fold(0.0, |s, (w, x)| s + w * x)
}

/// Four rows' dot products with `x`.
#[inline(never)]
fn dot4(rows: [&[f32]; ROWS], x: &[f32]) -> [f32; ROWS] {
    let (x_chunks, x_tail) = x.as_chunks::<LANES>();
    let [(c0, t0), (c1, t1), (c2, t2), (c3, t3)] = rows.map(|r| r.as_chunks::<LANES>());
    let mut acc = [[0.0; LANES]; ROWS];
    for ((((xk, w0), w1), w2), w3) in x_chunks.iter().zip(c0).zip(c1).zip(c2).zip(c3) {
        let [a0, a1, a2, a3] = &mut acc;
        mul_add(a0, w0, xk);
        mul_add(a1, w1, xk);
        mul_add(a2, w2, xk);
        mul_add(a3, w3, xk);
    }
    finish(&acc, [t0, t1, t2, t3].map(|t| tail_dot(t, x_tail)))
}

/// One row's dot product with `x`.
#[inline(never)]
fn dot1(row: &[f32], x: &[f32]) -> f32 {
    let (x_chunks, x_tail) = x.as_chunks::<LANES>();
    let (w_chunks, w_tail) = row.as_chunks::<LANES>();
    let mut acc = [[0.0; LANES]];
    for (xk, wk) in x_chunks.iter().zip(w_chunks) {
        let [a] = &mut acc;
        mul_add(a, wk, xk);
    }
    let [sum] = finish(&acc, [tail_dot(w_tail, x_tail)]);
    sum
}

/// Adds up each row's lanes and tail, in a fixed order so that results are reproducible.
// This and the dot products stay out of line on purpose: inlined, the vectoriser splits the
// accumulators into mismatched lane pairs, or spills them, and the loops run 2–5 times slower.
#[inline(never)]
fn finish<const R: usize>(acc: &[Lanes; R], tails: [f32; R]) -> [f32; R] {
    let mut sums = tails;
    for (sum, &[s0, s1, s2, s3, s4, s5, s6, s7]) in sums.iter_mut().zip(acc) {
        *sum = *sum + (s0 + s4) + (s1 + s5) + (s2 + s6) + (s3 + s7);
    }
    sums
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

/// Why a blob, or weights for it, were refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BlobError {
    /// Shorter than its own header.
    Truncated,
    /// Not a model blob: the first 8 bytes are not [`MAGIC`].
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
        /// This build's [`OBS_VERSION`].
        expected: u32,
        /// The model's.
        got: u32,
    },
    /// The model's input width is not [`OBS_DIM`].
    WrongInputDim {
        /// [`OBS_DIM`].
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

/// Why [`Mlp::forward`] did not run.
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
    /// The weights do not fit the header (never the case for an [`Mlp`] made by [`Mlp::new`]).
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

#[cfg(test)]
mod tests {
    extern crate std;

    use super::*;
    use crate::formation::Formation;
    use proptest::prelude::*;
    use std::vec;
    use std::vec::Vec;

    /// Deterministic weights in [−1, 1).
    fn weights_for(dims: &[u32], seed: u32) -> Vec<f32> {
        let mut state = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
        let count = layout(dims).unwrap().weight_count;
        (0..count)
            .map(|_| {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                (state >> 8) as f32 / (1u32 << 23) as f32 - 1.0
            })
            .collect()
    }

    fn blob_for(obs_version: u32, mapping: OutputMapping, dims: &[u32], acts: &[Activation], w: &[f32]) -> Vec<u8> {
        let mut blob = vec![0; blob_len(dims).unwrap()];
        let n = write_blob(&mut blob, obs_version, mapping, dims, acts, w).unwrap();
        assert_eq!(n, blob.len());
        blob
    }

    fn small_blob() -> Vec<u8> {
        let dims = [5, 4, 3];
        blob_for(7, OutputMapping::Ddpg, &dims, &[Activation::Relu, Activation::Tanh], &weights_for(&dims, 1))
    }

    fn reference_forward(dims: &[u32], acts: &[Activation], w: &[f32], input: &[f32]) -> Vec<f32> {
        let mut x = input.to_vec();
        let mut at = 0;
        for (k, act) in acts.iter().enumerate() {
            let (n_in, n_out) = (dims[k] as usize, dims[k + 1] as usize);
            let mut y = vec![0.0f32; n_out];
            for o in 0..n_out {
                let mut sum = 0.0;
                for i in 0..n_in {
                    sum += w[at + o * n_in + i] * x[i];
                }
                y[o] = sum + w[at + n_in * n_out + o];
            }
            at += n_in * n_out + n_out;
            for v in y.iter_mut() {
                *v = match act {
                    Activation::Identity => *v,
                    Activation::Relu => v.max(0.0),
                    Activation::Tanh => libm::tanhf(*v),
                };
            }
            x = y;
        }
        x
    }

    fn recrc(blob: &mut [u8]) {
        let n = blob.len() - 4;
        let crc = CRC32.checksum(&blob[..n]);
        blob[n..].copy_from_slice(&crc.to_le_bytes());
    }

    #[test]
    fn the_layout_is_as_documented() {
        let blob = small_blob();
        assert_eq!(&blob[..8], b"CRMLP\0\0\x01");
        assert_eq!(&blob[8..20], &[1, 0, 0, 0, 7, 0, 0, 0, 1, 2, 0, 0]);
        assert_eq!(&blob[20..32], &[5, 0, 0, 0, 4, 0, 0, 0, 3, 0, 0, 0]);
        assert_eq!(&blob[32..36], &[1, 2, 0, 0]);
        let w = weights_for(&[5, 4, 3], 1);
        assert_eq!(w.len(), 4 * 6 + 3 * 5);
        assert_eq!(&blob[36..40], &w[0].to_le_bytes());
        assert_eq!(blob.len(), 36 + 4 * w.len() + 4);
        let h = parse_header(&blob).unwrap();
        assert_eq!(
            (h.obs_version(), h.mapping(), h.dims(), h.activations()),
            (7, OutputMapping::Ddpg, &[5, 4, 3][..], &[Activation::Relu, Activation::Tanh][..])
        );
        assert_eq!((h.input_dim(), h.output_dim(), h.weight_count(), h.header_len()), (5, 3, w.len(), 36));
    }

    #[test]
    fn every_truncation_is_refused() {
        let blob = small_blob();
        for n in 0..blob.len() {
            assert!(parse_header(&blob[..n]).is_err(), "accepted {n} of {} bytes", blob.len());
        }
        let mut longer = blob.clone();
        longer.push(0);
        assert_eq!(parse_header(&longer), Err(BlobError::WrongLength { expected: blob.len(), got: blob.len() + 1 }));
    }

    #[test]
    fn every_flipped_bit_is_refused() {
        let blob = small_blob();
        for i in 0..blob.len() {
            for bit in 0..8 {
                let mut bad = blob.clone();
                bad[i] ^= 1 << bit;
                assert!(parse_header(&bad).is_err(), "accepted a flip of bit {bit} of byte {i}");
            }
        }
    }

    #[test]
    fn header_fields_are_checked_even_under_a_good_crc() {
        let mut bad = small_blob();
        bad[16] = 9;
        recrc(&mut bad);
        assert_eq!(parse_header(&bad), Err(BlobError::UnknownMapping(9)));
        let mut bad = small_blob();
        bad[33] = 3;
        recrc(&mut bad);
        assert_eq!(parse_header(&bad), Err(BlobError::UnknownActivation { layer: 1, code: 3 }));
        let mut bad = small_blob();
        bad[35] = 1;
        recrc(&mut bad);
        assert_eq!(parse_header(&bad), Err(BlobError::ReservedNotZero));
        let mut bad = small_blob();
        bad[16] = OutputMapping::QValues.code();
        recrc(&mut bad);
        assert_eq!(parse_header(&bad), Err(BlobError::WrongOutputDim { expected: 27, got: 3 }));
        let mut bad = small_blob();
        bad[8] = 2;
        assert_eq!(parse_header(&bad), Err(BlobError::UnsupportedVersion(2)));
        let mut bad = small_blob();
        bad[17] = 9;
        assert_eq!(parse_header(&bad), Err(BlobError::BadLayerCount(9)));
        let mut bad = small_blob();
        bad[24..28].copy_from_slice(&u32::MAX.to_le_bytes());
        assert_eq!(parse_header(&bad), Err(BlobError::BadDim { index: 1, dim: u32::MAX }));
    }

    #[test]
    fn the_coach_refuses_models_of_another_observation() {
        let dims = [OBS_DIM as u32, 8, 27];
        let acts = [Activation::Relu, Activation::Identity];
        let w = weights_for(&dims, 2);
        let old = blob_for(OBS_VERSION + 1, OutputMapping::QValues, &dims, &acts, &w);
        assert!(parse_header(&old).is_ok());
        let got = OBS_VERSION + 1;
        assert_eq!(parse_coach_header(&old), Err(BlobError::WrongObsVersion { expected: OBS_VERSION, got }));
        let narrow = [100, 8, 27];
        let blob = blob_for(OBS_VERSION, OutputMapping::QValues, &narrow, &acts, &weights_for(&narrow, 3));
        assert_eq!(parse_coach_header(&blob), Err(BlobError::WrongInputDim { expected: OBS_DIM, got: 100 }));
        let mut buf = vec![0.0; 10_000];
        assert!(matches!(Mlp::open(&blob, &mut buf), Err(BlobError::WrongInputDim { .. })));
        let mut out = vec![0; 100_000];
        let short = [OBS_DIM as u32, 8, 26];
        let r = write_blob(&mut out, OBS_VERSION, OutputMapping::QValues, &short, &acts, &weights_for(&short, 4));
        assert_eq!(r, Err(BlobError::WrongOutputDim { expected: 27, got: 26 }));
        let good = blob_for(OBS_VERSION, OutputMapping::QValues, &dims, &acts, &w);
        let mut buf = vec![0.0; w.len()];
        let mut mlp = Mlp::open(&good, &mut buf).unwrap();
        let d = mlp.decide(&[0.1; OBS_DIM]).unwrap();
        assert_eq!(d.outputs().len(), 27);
        assert_eq!(Formation::from_index(d.formation.index()), Some(d.formation));
    }

    #[test]
    fn bad_weights_and_buffers_are_refused() {
        let dims = [2, 3];
        let mut out = [0u8; 64];
        let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &[0.0; 8]);
        assert_eq!(r, Err(BlobError::WrongWeightCount { expected: 9, got: 8 }));
        let mut w = [0.5; 9];
        w[4] = f32::NAN;
        let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &w);
        assert_eq!(r, Err(BlobError::NotFinite { index: 4 }));
        let r = write_blob(&mut out[..40], 1, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &[0.5; 9]);
        assert_eq!(r, Err(BlobError::BufferTooSmall { needed: 72 }));
        let r = write_blob(&mut out, 1, OutputMapping::Ddpg, &dims, &[], &[0.5; 9]);
        assert_eq!(r, Err(BlobError::WrongActivationCount { expected: 1, got: 0 }));
        assert_eq!(blob_len(&[2]), None);
        assert_eq!(blob_len(&[2, 0]), None);
        assert_eq!(blob_len(&[2; 10]), None);
        assert_eq!(blob_len(&[513, 3]), None);
        let blob = small_blob();
        let h = parse_header(&blob).unwrap();
        assert_eq!(copy_weights(&blob, &h, &mut [0.0; 10]), Err(BlobError::BufferTooSmall { needed: 39 }));
        assert!(matches!(copy_weights(&blob[1..], &h, &mut [0.0; 39]), Err(BlobError::WrongLength { .. })));
        let mut w = [0.0; 39];
        assert_eq!(Mlp::new(h, &w[..38]).err(), Some(BlobError::WrongWeightCount { expected: 39, got: 38 }));
        w[0] = f32::INFINITY;
        assert_eq!(Mlp::new(h, &w).err(), Some(BlobError::NotFinite { index: 0 }));
    }

    #[test]
    fn forward_checks_its_slices_and_policy_errors_are_typed() {
        let blob = small_blob();
        let h = parse_header(&blob).unwrap();
        let mut w = [0.0; 39];
        copy_weights(&blob, &h, &mut w).unwrap();
        let mut mlp = Mlp::new(h, &w).unwrap();
        assert_eq!(mlp.forward(&[0.0; 4], &mut [0.0; 3]), Err(MlpError::WrongInputLength { expected: 5, got: 4 }));
        assert_eq!(mlp.forward(&[0.0; 5], &mut [0.0; 4]), Err(MlpError::WrongOutputLength { expected: 3, got: 4 }));
        assert_eq!(mlp.decide(&[0.0; OBS_DIM]), Err(PolicyError::WrongInputCount { expected: 5, got: OBS_DIM }));
        let mut y = [0.0; 3];
        mlp.forward(&[f32::NAN; 5], &mut y).unwrap();
        assert!(y.iter().all(|v| v.is_nan()), "relu must not hide NaN: {y:?}");
        let dims = [OBS_DIM as u32, 3];
        let blob = blob_for(OBS_VERSION, OutputMapping::Ddpg, &dims, &[Activation::Tanh], &weights_for(&dims, 5));
        let mut buf = vec![0.0; 1000];
        let mut mlp = Mlp::open(&blob, &mut buf).unwrap();
        let mut obs = [0.0; OBS_DIM];
        obs[3] = f32::NAN;
        assert_eq!(mlp.decide(&obs), Err(PolicyError::NotFinite));
    }

    fn network() -> impl Strategy<Value = (Vec<u32>, Vec<Activation>, OutputMapping)> {
        let act = prop_oneof![Just(Activation::Identity), Just(Activation::Relu), Just(Activation::Tanh)];
        let mapping = prop_oneof![Just(OutputMapping::QValues), Just(OutputMapping::Ddpg)];
        (proptest::collection::vec(1u32..20, 1..4), mapping).prop_flat_map(move |(mut dims, mapping)| {
            dims.push(mapping.outputs() as u32);
            let layers = dims.len() - 1;
            (Just(dims), proptest::collection::vec(act.clone(), layers), Just(mapping))
        })
    }

    proptest! {
        #[test]
        fn round_trip_matches_a_plain_forward_pass(
            (dims, acts, mapping) in network(),
            seed in any::<u32>(),
            input in proptest::collection::vec(-1.0f32..1.0, 20),
            obs_version in any::<u32>(),
        ) {
            let w = weights_for(&dims, seed);
            let blob = blob_for(obs_version, mapping, &dims, &acts, &w);
            let h = parse_header(&blob).unwrap();
            prop_assert_eq!((h.dims(), h.activations(), h.mapping(), h.obs_version()), (&dims[..], &acts[..], mapping, obs_version));
            let mut copied = vec![0.0; h.weight_count() + 3];
            prop_assert_eq!(copy_weights(&blob, &h, &mut copied), Ok(w.len()));
            prop_assert_eq!(&copied[..w.len()], &w[..]);
            let mlp = Mlp::new(h, &copied[..w.len()]).unwrap();
            let input = &input[..dims[0] as usize];
            let mut y = vec![0.0; h.output_dim()];
            mlp.forward(input, &mut y).unwrap();
            let expected = reference_forward(&dims, &acts, &w, input);
            for (a, b) in y.iter().zip(&expected) {
                prop_assert!((a - b).abs() <= 1e-5 * (1.0 + b.abs()), "{:?} vs {:?}", y, expected);
            }
        }

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
            let _ = parse_header(&bytes);
        }

        #[test]
        fn arbitrary_bytes_after_a_good_prefix_never_panic(tail in proptest::collection::vec(any::<u8>(), 0..200), cut in 0usize..36) {
            let mut bytes = small_blob()[..cut].to_vec();
            bytes.extend_from_slice(&tail);
            let _ = parse_header(&bytes);
        }
    }

    #[test]
    #[ignore = "timing; run with --release -- --ignored --nocapture"]
    fn forward_timing() {
        let dims = [OBS_DIM as u32, 128, 128, 27];
        let acts = [Activation::Relu, Activation::Relu, Activation::Identity];
        let w = weights_for(&dims, 9);
        let mlp = Mlp::new(parse_header(&blob_for(OBS_VERSION, OutputMapping::QValues, &dims, &acts, &w)).unwrap(), &w)
            .unwrap();
        let input: Vec<f32> = (0..OBS_DIM).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut y = [0.0; 27];
        let mut best = std::time::Duration::MAX;
        for _ in 0..500 {
            let start = std::time::Instant::now();
            for _ in 0..200 {
                mlp.forward(core::hint::black_box(&input), &mut y).unwrap();
                core::hint::black_box(&y);
            }
            best = best.min(start.elapsed() / 200);
        }
        std::println!("forward {dims:?}: {best:?} per call (best of 500 batches of 200)");
    }
}
