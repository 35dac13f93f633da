//! Learned policies: a model file translated once into coach-core's no_std MLP, checked once.
//!
//! `onnx:PATH` on the command line loads an ONNX model (or a compiled `.mlp` blob) into an
//! [`OwnedMlp`]: coach-core's evaluator over weights this process owns, checked (shape, every
//! weight finite) when loaded and never again, and run inside coach-core's coach loop, the same
//! code a strategy computer or a microcontroller runs; tract cross-checks it in the tests.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use coach_core::mlp::{self, Mlp, MlpHeader};
use coach_core::observation::Observation;
use coach_core::policy::{Decision, Policy, PolicyError};

use crate::model::onnx;
use crate::model::spec::MlpSpec;

/// A compiled, checked MLP that owns its weights.
#[derive(Clone, Debug)]
pub struct OwnedMlp {
    net: Mlp<Vec<f32>>,
}

impl OwnedMlp {
    /// Opens a compiled blob, checking it fits coach-core's observation and its weights.
    pub fn from_blob(blob: &[u8]) -> Result<OwnedMlp> {
        let header = mlp::parse_coach_header(blob).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut weights = vec![0.0; header.weight_count()];
        mlp::copy_weights(blob, &header, &mut weights).map_err(|e| anyhow::anyhow!("{e}"))?;
        let net = Mlp::new(header, weights).map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(OwnedMlp { net })
    }

    /// Compiles a network into a blob and opens it.
    pub fn from_spec(spec: &MlpSpec) -> Result<OwnedMlp> {
        OwnedMlp::from_blob(&spec.to_blob()?)
    }

    /// Loads an ONNX model (or a compiled `.mlp` blob, by its extension).
    pub fn load(path: &Path) -> Result<OwnedMlp> {
        if path.extension().is_some_and(|e| e == "mlp") {
            let blob = crate::model::read_model_file(path)?;
            return OwnedMlp::from_blob(&blob)
                .with_context(|| format!("{} is not a usable compiled model", path.display()));
        }
        let spec = onnx::read_spec(path)?;
        OwnedMlp::from_spec(&spec).with_context(|| format!("compiling {}", path.display()))
    }

    /// The blob's header.
    pub fn header(&self) -> &MlpHeader {
        self.net.header()
    }

    /// The network's raw outputs for one observation.
    pub fn outputs(&self, obs: &[f32], out: &mut [f32]) -> Result<()> {
        self.net.forward(obs, out).map_err(|e| anyhow::anyhow!("{e}"))
    }
}

impl Policy for OwnedMlp {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        self.net.decide(obs)
    }
}

/// A model path named on the command line, checked to exist.
pub fn model_path(text: &str) -> Result<PathBuf> {
    let path = PathBuf::from(text);
    if !path.exists() {
        anyhow::bail!("no model at {}", path.display());
    }
    Ok(path)
}
