//! The networks the trainers learn: plain multilayer perceptrons on candle, initialised from our
//! own seeded generator (candle's CPU generator cannot be seeded), so that a training run with
//! the same seed starts from the same weights.
//!
//! Weights are stored `[out, in]`, the layout ONNX's `Gemm(transB = 1)` and coach-core's no_std
//! evaluator use, so exporting a network is a copy.

use std::collections::HashMap;

use super::error::{Result, TrainError, require};
use candle_core::{DType, Device, Tensor, Var};
use rand::Rng;
use rand_pcg::Pcg64Mcg;

use crate::model::spec::{Activation, DenseLayer, Mapping, MlpSpec};

/// One dense layer: `y = act(x · Wᵀ + b)`.
struct Layer {
    weight: Var,
    bias: Var,
    activation: Activation,
}

/// A multilayer perceptron whose parameters candle can differentiate.
pub struct TrainableMlp {
    layers: Vec<Layer>,
    dims: Vec<usize>,
}

impl TrainableMlp {
    /// A network with `dims` widths (input first) and one activation per layer, weights drawn
    /// uniformly in ±1/√fan_in as PyTorch's `Linear` does, from `rng`.
    pub fn new(dims: &[usize], activations: &[Activation], rng: &mut Pcg64Mcg) -> Result<TrainableMlp> {
        require(dims.len() >= 2 && activations.len() == dims.len() - 1, "an MLP needs n+1 widths for n activations")?;
        let mut layers = Vec::new();
        for (pair, activation) in dims.windows(2).zip(activations) {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let bound = 1.0 / (fan_in as f32).sqrt();
            let w: Vec<f32> = (0..fan_in * fan_out).map(|_| rng.random_range(-bound..bound)).collect();
            let b: Vec<f32> = (0..fan_out).map(|_| rng.random_range(-bound..bound)).collect();
            layers.push(Layer {
                weight: Var::from_vec(w, (fan_out, fan_in), &Device::Cpu)?,
                bias: Var::from_vec(b, fan_out, &Device::Cpu)?,
                activation: *activation,
            });
        }
        Ok(TrainableMlp { layers, dims: dims.to_vec() })
    }

    /// Layer widths, input first.
    pub fn dims(&self) -> &[usize] {
        &self.dims
    }

    /// The output for a batch `x` of shape `[batch, in]`.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for layer in &self.layers {
            h = h.matmul(&layer.weight.as_tensor().t()?)?.broadcast_add(layer.bias.as_tensor())?;
            h = match layer.activation {
                Activation::Identity => h,
                Activation::Relu => h.relu()?,
                Activation::Tanh => h.tanh()?,
            };
        }
        Ok(h)
    }

    /// The outputs for one input vector.
    pub fn forward_one(&self, x: &[f32]) -> Result<Vec<f32>> {
        let t = Tensor::from_slice(x, (1, x.len()), &Device::Cpu)?;
        Ok(self.forward(&t)?.flatten_all()?.to_vec1::<f32>()?)
    }

    /// The trainable parameters.
    pub fn vars(&self) -> Vec<Var> {
        self.layers.iter().flat_map(|l| [l.weight.clone(), l.bias.clone()]).collect()
    }

    /// Copies every parameter of `other` into this network (a hard target update).
    pub fn copy_from(&self, other: &TrainableMlp) -> Result<()> {
        self.soft_update(other, 1.0)
    }

    /// `self ← τ·other + (1 − τ)·self` (a Polyak target update).
    pub fn soft_update(&self, other: &TrainableMlp, tau: f64) -> Result<()> {
        require(self.dims == other.dims, "networks of different shapes")?;
        for (mine, theirs) in self.vars().iter().zip(other.vars()) {
            let mixed = if tau >= 1.0 {
                theirs.as_tensor().clone()
            } else {
                ((theirs.as_tensor() * tau)? + (mine.as_tensor() * (1.0 - tau))?)?
            };
            mine.set(&mixed.detach())?;
        }
        Ok(())
    }

    /// The network as plain data for export.
    pub fn to_spec(&self, mapping: Mapping) -> Result<MlpSpec> {
        let mut layers = Vec::new();
        for l in &self.layers {
            let (out_dim, in_dim) = l.weight.as_tensor().dims2()?;
            layers.push(DenseLayer {
                in_dim,
                out_dim,
                weights: l.weight.as_tensor().flatten_all()?.to_vec1::<f32>()?,
                bias: l.bias.as_tensor().to_vec1::<f32>()?,
                activation: l.activation,
            });
        }
        Ok(MlpSpec { layers, mapping, obs_version: coach_core::observation::OBS_VERSION })
    }

    /// Named tensors for a checkpoint, names prefixed with `prefix`.
    pub fn tensors(&self, prefix: &str) -> HashMap<String, Tensor> {
        let mut map = HashMap::new();
        for (i, l) in self.layers.iter().enumerate() {
            map.insert(format!("{prefix}.{i}.weight"), l.weight.as_tensor().clone());
            map.insert(format!("{prefix}.{i}.bias"), l.bias.as_tensor().clone());
        }
        map
    }

    /// Loads parameters saved by [`tensors`](Self::tensors), refusing missing or mis-shaped ones.
    pub fn load(&self, map: &HashMap<String, Tensor>, prefix: &str) -> Result<()> {
        for (i, l) in self.layers.iter().enumerate() {
            for (name, var) in [("weight", &l.weight), ("bias", &l.bias)] {
                let key = format!("{prefix}.{i}.{name}");
                let Some(t) = map.get(&key) else { return Err(TrainError::MissingTensor(key)) };
                if t.dims() != var.dims() || t.dtype() != DType::F32 {
                    return Err(TrainError::TensorShape {
                        key,
                        found: t.dims().to_vec(),
                        expected: var.dims().to_vec(),
                    });
                }
                var.set(t)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn net(seed: u64) -> TrainableMlp {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        TrainableMlp::new(&[4, 8, 3], &[Activation::Relu, Activation::Tanh], &mut rng).unwrap()
    }

    #[test]
    fn the_same_seed_gives_the_same_network() {
        assert_eq!(
            net(1).forward_one(&[0.1, 0.2, 0.3, 0.4]).unwrap(),
            net(1).forward_one(&[0.1, 0.2, 0.3, 0.4]).unwrap()
        );
        assert_ne!(
            net(1).forward_one(&[0.1, 0.2, 0.3, 0.4]).unwrap(),
            net(2).forward_one(&[0.1, 0.2, 0.3, 0.4]).unwrap()
        );
    }

    #[test]
    fn the_spec_computes_what_candle_computes() {
        let n = net(3);
        let x = [0.5, -0.2, 0.9, 0.0];
        let spec = n.to_spec(Mapping::Ddpg).unwrap();
        let a = n.forward_one(&x).unwrap();
        let b = spec.forward(&x);
        assert!(a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-6), "{a:?} {b:?}");
    }

    #[test]
    fn updates_copy_and_mix_parameters() {
        let (a, b) = (net(4), net(5));
        a.soft_update(&b, 0.5).unwrap();
        b.copy_from(&a).unwrap();
        let x = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(a.forward_one(&x).unwrap(), b.forward_one(&x).unwrap());
    }

    #[test]
    fn exported_networks_run_in_tract_as_they_do_in_candle() {
        use coach_core::observation::OBS_DIM;
        let mut rng = Pcg64Mcg::seed_from_u64(11);
        let dir = std::env::temp_dir().join(format!("coach-net-export-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (mapping, out, act) in [(Mapping::QValues, 27, Activation::Identity), (Mapping::Ddpg, 3, Activation::Tanh)]
        {
            let net = TrainableMlp::new(&[OBS_DIM, 32, out], &[Activation::Relu, act], &mut rng).unwrap();
            let path = dir.join(format!("{mapping:?}.onnx"));
            crate::model::onnx::export(&net.to_spec(mapping).unwrap(), &path, &[]).unwrap();
            let mut tract = crate::model::tract_policy::TractPolicy::load(&path).unwrap();
            for k in 0..20 {
                let x: Vec<f32> = (0..OBS_DIM).map(|i| ((i * 7 + k * 13) % 19) as f32 / 9.5 - 1.0).collect();
                let (a, b) = (net.forward_one(&x).unwrap(), tract.outputs(&x).unwrap());
                assert!(a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-5), "{mapping:?}: {a:?} {b:?}");
            }
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_mismatched_checkpoint_is_refused() {
        let a = net(6);
        let mut rng = Pcg64Mcg::seed_from_u64(0);
        let other = TrainableMlp::new(&[4, 9, 3], &[Activation::Relu, Activation::Tanh], &mut rng).unwrap();
        let err = a.load(&other.tensors("q"), "q").unwrap_err().to_string();
        assert!(err.contains("shape"), "{err}");
        let err = a.load(&HashMap::new(), "q").unwrap_err().to_string();
        assert!(err.contains("no tensor q.0.weight"), "{err}");
    }
}
