//! The blob format of the [module docs](super): its header, checked, and writing and reading it.

use super::{BlobError, CRC_LEN, CRC32, FIXED_LEN, FORMAT_VERSION, MAGIC, MAX_LAYERS, MAX_WIDTH};
use crate::observation::{OBS_DIM, OBS_VERSION};
use crate::policy::OutputMapping;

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

    pub(super) fn apply_all(self, values: &mut [f32]) {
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
    pub(super) layout: Layout,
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
pub(super) struct Layout {
    pub(super) header_len: usize,
    pub(super) weight_count: usize,
    pub(super) blob_len: usize,
}

/// The sizes `dims` imply, once each is checked.
pub(super) fn layout(dims: &[u32]) -> Result<Layout, BlobError> {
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

pub(super) fn check_weights(layout: &Layout, weights: &[f32]) -> Result<(), BlobError> {
    if weights.len() != layout.weight_count {
        return Err(BlobError::WrongWeightCount { expected: layout.weight_count, got: weights.len() });
    }
    match weights.iter().position(|w| !w.is_finite()) {
        Some(index) => Err(BlobError::NotFinite { index }),
        None => Ok(()),
    }
}
