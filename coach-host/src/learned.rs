//! Learned policies: a model file translated once into coach-core's no_std MLP, checked once.
//!
//! `onnx:PATH` on the command line loads an ONNX model (or a compiled `.mlp` blob) into an
//! [`OwnedMlp`]: coach-core's evaluator over weights this process owns, checked (shape, every
//! weight finite) when loaded and never again, and run inside coach-core's coach loop, the same
//! code a strategy computer or a microcontroller runs; tract cross-checks it in the tests.

use std::path::Path;

use coach_core::mlp::{self, Mlp, MlpHeader};
use coach_core::observation::Observation;
use coach_core::policy::{Decision, Policy, PolicyError};

use crate::model::spec::MlpSpec;
use crate::model::{ModelError, Result};

/// A compiled, checked MLP that owns its weights.
#[derive(Clone, Debug)]
pub struct OwnedMlp {
    net: Mlp<Vec<f32>>,
}

impl OwnedMlp {
    /// Opens a compiled blob, checking it fits coach-core's observation and its weights;
    /// `origin` names the blob in an error (a file, or where the blob came from).
    pub fn from_blob(blob: &[u8], origin: &Path) -> Result<OwnedMlp> {
        let refused = |cause| ModelError::Blob { path: origin.to_path_buf(), cause };
        let header = mlp::parse_coach_header(blob).map_err(refused)?;
        let mut weights = vec![0.0; header.weight_count()];
        mlp::copy_weights(blob, &header, &mut weights).map_err(refused)?;
        let net = Mlp::new(header, weights).map_err(refused)?;
        Ok(OwnedMlp { net })
    }

    /// Compiles a network into a blob and opens it; `origin` names it in an error.
    pub fn from_spec(spec: &MlpSpec, origin: &Path) -> Result<OwnedMlp> {
        let blob = spec.to_blob().map_err(|cause| ModelError::Spec { path: origin.to_path_buf(), cause })?;
        OwnedMlp::from_blob(&blob, origin)
    }

    /// Loads an ONNX model (or a compiled `.mlp` blob, by its extension). Without the `cli`
    /// feature (no ONNX reader) only compiled blobs load; `coach model compile` makes them.
    pub fn load(path: &Path) -> Result<OwnedMlp> {
        if path.extension().is_some_and(|e| e == "mlp") {
            return OwnedMlp::from_blob(&crate::model::read_model_file(path)?, path);
        }
        #[cfg(feature = "cli")]
        return OwnedMlp::from_spec(&crate::model::onnx::read_spec(path)?, path);
        #[cfg(not(feature = "cli"))]
        Err(ModelError::Unsupported {
            path: path.to_path_buf(),
            detail: "this build reads compiled .mlp models only (make one with `coach model compile`)".into(),
        })
    }

    /// The blob's header.
    pub fn header(&self) -> &MlpHeader {
        self.net.header()
    }

    /// The network's raw outputs for one observation.
    pub fn outputs(&self, obs: &[f32], out: &mut [f32]) -> Result<()> {
        self.net.forward(obs, out).map_err(ModelError::Forward)
    }
}

impl Policy for OwnedMlp {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        self.net.decide(obs)
    }
}
