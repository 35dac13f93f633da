//! A multilayer perceptron as plain data: what trainers produce, what ONNX files hold, and what
//! `coach model compile` turns into coach-core's blob.
//!
//! An [`MlpSpec`] is a chain of dense layers, each `y = act(W·x + b)` with `W` stored row-major
//! as `[out][in]` (the layout of ONNX `Gemm` with `transB = 1` and of PyTorch/candle `Linear`).
//! It also records how the outputs select a formation ([`Mapping`]) and which observation layout
//! it was trained on. [`MlpSpec::validate`] is the single definition of a well-formed spec;
//! [`MlpSpec::forward`] is the plain reference every faster evaluator is tested against.

use core::fmt;
use core::str::FromStr;

use coach_core::formation::Formation;
use coach_core::mlp::{self, BlobError};
use coach_core::policy::{OutputMapping, PolicyError};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// How a network's outputs select one of the 27 formations.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Mapping {
    /// 27 Q-values, one per formation in action order; the largest wins (DDQN).
    #[serde(rename = "q")]
    QValues,
    /// 3 tanh outputs, one per robot, thresholded into roles (DDPG actor).
    #[serde(rename = "ddpg")]
    Ddpg,
}

impl Mapping {
    /// How many outputs a network with this mapping has.
    pub const fn output_count(self) -> usize {
        match self {
            Mapping::QValues => OutputMapping::QValues.outputs(),
            Mapping::Ddpg => OutputMapping::Ddpg.outputs(),
        }
    }

    /// The name used in metadata and on the command line: `q` or `ddpg`.
    pub const fn name(self) -> &'static str {
        match self {
            Mapping::QValues => "q",
            Mapping::Ddpg => "ddpg",
        }
    }

    /// The activation of the last layer a standard network of this kind uses.
    pub const fn output_activation(self) -> Activation {
        match self {
            Mapping::QValues => Activation::Identity,
            Mapping::Ddpg => Activation::Tanh,
        }
    }

    /// The formation `outputs` select, by coach-core's [`OutputMapping::formation`] (the largest
    /// Q-value, lowest index on ties; DDPG thresholds), or why none.
    pub fn formation(self, outputs: &[f32]) -> Result<Formation, PolicyError> {
        OutputMapping::from(self).formation(outputs)
    }
}

impl From<Mapping> for OutputMapping {
    fn from(m: Mapping) -> OutputMapping {
        match m {
            Mapping::QValues => OutputMapping::QValues,
            Mapping::Ddpg => OutputMapping::Ddpg,
        }
    }
}

impl From<OutputMapping> for Mapping {
    fn from(m: OutputMapping) -> Mapping {
        match m {
            OutputMapping::QValues => Mapping::QValues,
            OutputMapping::Ddpg => Mapping::Ddpg,
        }
    }
}

impl fmt::Display for Mapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Mapping {
    type Err = SpecError;

    fn from_str(s: &str) -> Result<Mapping, SpecError> {
        match s {
            "q" | "q_values" | "ddqn" => Ok(Mapping::QValues),
            "ddpg" => Ok(Mapping::Ddpg),
            _ => Err(SpecError::UnknownMapping(s.to_owned())),
        }
    }
}

/// The nonlinearity after a layer: coach-core's, so a spec and its compiled blob name it alike.
pub use coach_core::mlp::Activation;

/// One dense layer: `y = activation(W·x + b)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DenseLayer {
    /// Width of the input.
    pub in_dim: usize,
    /// Width of the output.
    pub out_dim: usize,
    /// `out_dim × in_dim` weights, row-major: `weights[o * in_dim + i]` links input `i` to output `o`.
    pub weights: Vec<f32>,
    /// `out_dim` biases.
    pub bias: Vec<f32>,
    /// The nonlinearity applied after the affine map.
    pub activation: Activation,
}

impl DenseLayer {
    /// Appends this layer's outputs for input `x` to `out`.
    fn forward_into(&self, x: &[f32], out: &mut Vec<f32>) {
        for (row, b) in self.weights.chunks_exact(self.in_dim.max(1)).zip(&self.bias) {
            let dot: f32 = row.iter().zip(x).map(|(w, v)| w * v).sum();
            out.push(self.activation.apply(dot + b));
        }
    }
}

/// A multilayer perceptron policy: its layers, how its outputs map to a formation, and the
/// observation layout it reads.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpSpec {
    /// The layers, input side first.
    pub layers: Vec<DenseLayer>,
    /// How the outputs select a formation.
    pub mapping: Mapping,
    /// The [`coach_core::observation::OBS_VERSION`] the network was trained on.
    pub obs_version: u32,
}

/// The most weights and biases a network may have: as many f32 as fit in
/// [`MAX_MODEL_BYTES`](super::MAX_MODEL_BYTES).
pub const MAX_PARAMETERS: usize = (super::MAX_MODEL_BYTES / 4) as usize;

/// Why an [`MlpSpec`] is not well formed, or could not be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// No layers at all.
    #[error("the network has no layers")]
    NoLayers,
    /// More weights and biases than a model file may hold ([`MAX_PARAMETERS`]).
    #[error("{parameters} weights and biases, more than the {limit} a model may have")]
    TooLarge {
        /// Weights and biases asked for (saturating).
        parameters: usize,
        /// [`MAX_PARAMETERS`].
        limit: usize,
    },
    /// A layer with a zero input or output width.
    #[error("layer {layer} is {in_dim} → {out_dim}: widths must be at least 1")]
    ZeroWidth {
        /// Index of the layer.
        layer: usize,
        /// Its input width.
        in_dim: usize,
        /// Its output width.
        out_dim: usize,
    },
    /// A weight matrix of the wrong size.
    #[error("layer {layer} is {in_dim} → {out_dim} so needs {expected} weights, found {found}")]
    WeightCount {
        /// Index of the layer.
        layer: usize,
        /// Its input width.
        in_dim: usize,
        /// Its output width.
        out_dim: usize,
        /// `in_dim × out_dim`.
        expected: usize,
        /// The length of `weights`.
        found: usize,
    },
    /// A bias vector of the wrong size.
    #[error("layer {layer} has {expected} outputs but {found} biases")]
    BiasCount {
        /// Index of the layer.
        layer: usize,
        /// `out_dim`.
        expected: usize,
        /// The length of `bias`.
        found: usize,
    },
    /// A layer whose input width is not the previous layer's output width.
    #[error("layer {layer} takes {found} inputs but layer {} gives {expected}", layer - 1)]
    Chain {
        /// Index of the layer.
        layer: usize,
        /// The previous layer's output width.
        expected: usize,
        /// This layer's input width.
        found: usize,
    },
    /// A last layer whose width does not fit the mapping.
    #[error("a `{mapping}` network needs {expected} outputs, this one has {found}")]
    OutputCount {
        /// The mapping.
        mapping: Mapping,
        /// What the mapping needs.
        expected: usize,
        /// The last layer's output width.
        found: usize,
    },
    /// A NaN or infinite weight or bias.
    #[error("layer {layer} has a non-finite weight or bias")]
    NotFinite {
        /// Index of the layer.
        layer: usize,
    },
    /// `random` was given a number of activations that is not one per layer.
    #[error("{layers} layers need {layers} activations, got {found}")]
    ActivationCount {
        /// Layers the dims describe.
        layers: usize,
        /// Activations given.
        found: usize,
    },
    /// coach-core's blob writer refused the network (too wide, too deep, ...).
    #[error("coach-core cannot compile the network: {0}")]
    Blob(BlobError),
    /// A mapping name other than `q` or `ddpg`.
    #[error("unknown output mapping `{0}`: use `q` (27 Q-values) or `ddpg` (3 tanh outputs)")]
    UnknownMapping(String),
}

/// The activations of a standard network with `layers` layers: ReLU on every hidden layer,
/// then the mapping's [`Mapping::output_activation`].
pub fn standard_activations(layers: usize, mapping: Mapping) -> Vec<Activation> {
    let mut acts = vec![Activation::Relu; layers.saturating_sub(1)];
    if layers > 0 {
        acts.push(mapping.output_activation());
    }
    acts
}

impl MlpSpec {
    /// A network of widths `dims` (input first) with seeded random weights: He-uniform
    /// (`±√(6/in)`) before a ReLU, Xavier-uniform (`±√(6/(in+out))`) otherwise, and biases
    /// uniform in `±1/√in` (PyTorch's default). The same arguments give the same network.
    pub fn random(
        dims: &[usize],
        activations: &[Activation],
        mapping: Mapping,
        seed: u64,
    ) -> Result<MlpSpec, SpecError> {
        let layers = dims.len().saturating_sub(1);
        if layers == 0 {
            return Err(SpecError::NoLayers);
        }
        let parameters =
            dims.windows(2).map(|w| w[0].saturating_mul(w[1]).saturating_add(w[1])).fold(0usize, usize::saturating_add);
        if parameters > MAX_PARAMETERS {
            return Err(SpecError::TooLarge { parameters, limit: MAX_PARAMETERS });
        }
        if activations.len() != layers {
            return Err(SpecError::ActivationCount { layers, found: activations.len() });
        }
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let layers = dims
            .windows(2)
            .zip(activations)
            .map(|(w, &activation)| {
                let (in_dim, out_dim) = (w[0], w[1]);
                let fan_in = in_dim.max(1) as f32;
                let limit = match activation {
                    Activation::Relu => (6.0 / fan_in).sqrt(),
                    Activation::Identity | Activation::Tanh => (6.0 / (fan_in + out_dim as f32)).sqrt(),
                };
                let bias_limit = 1.0 / fan_in.sqrt();
                DenseLayer {
                    in_dim,
                    out_dim,
                    weights: (0..in_dim * out_dim).map(|_| rng.random_range(-limit..=limit)).collect(),
                    bias: (0..out_dim).map(|_| rng.random_range(-bias_limit..=bias_limit)).collect(),
                    activation,
                }
            })
            .collect();
        let spec = MlpSpec { layers, mapping, obs_version: coach_core::observation::OBS_VERSION };
        spec.validate()?;
        Ok(spec)
    }

    /// Checks the spec is well formed: at least one layer, nonzero widths, every weight matrix
    /// and bias vector of the size its widths say, each layer taking what the previous gives,
    /// the last giving what the mapping needs, and every parameter finite. The input width is
    /// not checked against the observation: that belongs to whoever feeds it.
    pub fn validate(&self) -> Result<(), SpecError> {
        let last = self.layers.last().ok_or(SpecError::NoLayers)?;
        for (layer, l) in self.layers.iter().enumerate() {
            if l.in_dim == 0 || l.out_dim == 0 {
                return Err(SpecError::ZeroWidth { layer, in_dim: l.in_dim, out_dim: l.out_dim });
            }
            let expected = l.in_dim * l.out_dim;
            if l.weights.len() != expected {
                let (in_dim, out_dim, found) = (l.in_dim, l.out_dim, l.weights.len());
                return Err(SpecError::WeightCount { layer, in_dim, out_dim, expected, found });
            }
            if l.bias.len() != l.out_dim {
                return Err(SpecError::BiasCount { layer, expected: l.out_dim, found: l.bias.len() });
            }
            if let Some(prev) = layer.checked_sub(1).and_then(|p| self.layers.get(p))
                && prev.out_dim != l.in_dim
            {
                return Err(SpecError::Chain { layer, expected: prev.out_dim, found: l.in_dim });
            }
            if !l.weights.iter().chain(&l.bias).all(|v| v.is_finite()) {
                return Err(SpecError::NotFinite { layer });
            }
        }
        let expected = self.mapping.output_count();
        if last.out_dim != expected {
            return Err(SpecError::OutputCount { mapping: self.mapping, expected, found: last.out_dim });
        }
        Ok(())
    }

    /// Width of the input (0 for a spec with no layers).
    pub fn input_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.in_dim)
    }

    /// Width of the output (0 for a spec with no layers).
    pub fn output_dim(&self) -> usize {
        self.layers.last().map_or(0, |l| l.out_dim)
    }

    /// Weights plus biases over all layers.
    pub fn parameter_count(&self) -> usize {
        self.layers.iter().map(|l| l.weights.len() + l.bias.len()).sum()
    }

    /// The widths, input first: `[180, 128, 128, 27]`.
    pub fn dims(&self) -> Vec<usize> {
        self.layers.first().map(|l| l.in_dim).into_iter().chain(self.layers.iter().map(|l| l.out_dim)).collect()
    }

    /// The network as a coach-core model blob ([`coach_core::mlp::write_blob`]), which
    /// `coach_core::mlp::Mlp` runs with neither std nor alloc.
    pub fn to_blob(&self) -> Result<Vec<u8>, SpecError> {
        self.validate()?;
        let dims: Vec<u32> = self.dims().iter().map(|&d| u32::try_from(d).unwrap_or(u32::MAX)).collect();
        let activations: Vec<Activation> = self.layers.iter().map(|l| l.activation).collect();
        let weights: Vec<f32> = self.layers.iter().flat_map(|l| l.weights.iter().chain(&l.bias).copied()).collect();
        let write =
            |out: &mut [u8]| mlp::write_blob(out, self.obs_version, self.mapping.into(), &dims, &activations, &weights);
        let Some(len) = mlp::blob_len(&dims) else {
            // Writing into nothing reports why the dims are refused.
            return Err(SpecError::Blob(write(&mut []).err().unwrap_or(BlobError::BadLayerCount(self.layers.len()))));
        };
        let mut blob = vec![0; len];
        let written = write(&mut blob).map_err(SpecError::Blob)?;
        blob.truncate(written);
        Ok(blob)
    }

    /// The network's outputs for input `x`, computed plainly in f32, one dot product at a time.
    ///
    /// # Panics
    /// If `x.len()` is not [`MlpSpec::input_dim`]. On a spec that fails [`MlpSpec::validate`]
    /// the result is meaningless but nothing panics.
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        assert_eq!(x.len(), self.input_dim(), "input width");
        let mut current = x.to_vec();
        let mut next = Vec::new();
        for layer in &self.layers {
            next.clear();
            layer.forward_into(&current, &mut next);
            core::mem::swap(&mut current, &mut next);
        }
        current
    }
}

#[cfg(test)]
mod tests;
