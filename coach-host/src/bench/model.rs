//! The model a benchmark runs, in the two forms the two inference paths take: coach-core's
//! compiled blob for the no_std [`Mlp`], and the decoded ONNX graph for [`TractPolicy`].
//!
//! Both forms come from one network, so the two paths run the same weights. The default is the
//! shipped `models/ddpg.onnx` when it exists, else a seeded random Q-network made in memory, so a
//! benchmark needs no files.

use std::path::{Path, PathBuf};

use coach_core::mlp::{self, Mlp};
use coach_core::observation::OBS_DIM;
use tract_onnx::pb;

use crate::model::spec::{Mapping, MlpSpec, standard_activations};
use crate::model::{ModelError, Result, TractPolicy, onnx};

/// The shipped model benchmarks run by default, relative to the workspace.
pub const SHIPPED_MODEL: &str = "models/ddpg.onnx";
/// Hidden widths of the random stand-in model.
pub const RANDOM_HIDDEN: [usize; 2] = [128, 128];

/// One network, compiled for coach-core and decoded for tract.
#[derive(Clone, Debug)]
pub struct BenchModel {
    description: String,
    spec: MlpSpec,
    blob: Vec<u8>,
    proto: pb::ModelProto,
    origin: PathBuf,
}

impl BenchModel {
    /// The ONNX model at `path`.
    pub fn load(path: &Path) -> Result<BenchModel> {
        let proto = onnx::load_proto(path)?;
        let spec = onnx::spec_from_proto(&proto, path)?;
        let description = format!("{} ({} {})", path.display(), spec.mapping, dims_text(&spec));
        BenchModel::new(description, spec, proto, path.into())
    }

    /// A seeded random `OBS_DIM`-128-128-`outputs` network (ReLU hidden layers), made in memory.
    pub fn random(mapping: Mapping, seed: u64) -> Result<BenchModel> {
        let dims = [OBS_DIM, RANDOM_HIDDEN[0], RANDOM_HIDDEN[1], mapping.output_count()];
        let description = format!("seeded random {mapping} OBS_DIM-128-128 network (seed {seed}, in memory)");
        let spec = MlpSpec::random(&dims, &standard_activations(dims.len() - 1, mapping), mapping, seed)
            .map_err(|cause| ModelError::Spec { path: description.clone().into(), cause })?;
        let description = format!("seeded random {} {} (seed {seed}, in memory)", spec.mapping, dims_text(&spec));
        let proto = onnx::to_proto(&spec, &[])?;
        BenchModel::new(description.clone(), spec, proto, description.into())
    }

    /// The model at `path` if given; else the shipped model if it exists; else a random
    /// Q-network of seed 0, saying that the shipped model was not found.
    pub fn choose(path: Option<&Path>) -> Result<BenchModel> {
        if let Some(path) = path {
            return BenchModel::load(path);
        }
        match shipped_model() {
            Some(path) => BenchModel::load(&path),
            None => {
                let mut model = BenchModel::random(Mapping::QValues, 0)?;
                model.description.push_str(&format!("; {SHIPPED_MODEL} not found"));
                Ok(model)
            }
        }
    }

    fn new(description: String, spec: MlpSpec, proto: pb::ModelProto, origin: PathBuf) -> Result<BenchModel> {
        let blob = spec.to_blob().map_err(|cause| ModelError::Spec { path: origin.clone(), cause })?;
        mlp::parse_coach_header(&blob).map_err(|cause| ModelError::Blob { path: origin.clone(), cause })?;
        Ok(BenchModel { description, spec, blob, proto, origin })
    }

    /// The model's file, or a description of where it was made, for errors.
    pub fn origin(&self) -> &Path {
        &self.origin
    }

    /// What the model is and where it came from, for reports.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The network.
    pub fn spec(&self) -> &MlpSpec {
        &self.spec
    }

    /// The compiled blob, checked to open for this build's coach.
    pub fn blob(&self) -> &[u8] {
        &self.blob
    }

    /// A weight buffer of the size [`BenchModel::mlp`] needs.
    pub fn weight_buffer(&self) -> Vec<f32> {
        vec![0.0; self.spec.parameter_count()]
    }

    /// The no_std network over `buffer` (from [`BenchModel::weight_buffer`]).
    pub fn mlp<'a>(&self, buffer: &'a mut [f32]) -> Result<Mlp<&'a [f32]>> {
        Mlp::open(&self.blob, buffer).map_err(|cause| ModelError::Blob { path: self.origin.clone(), cause })
    }

    /// The network loaded, checked and optimised by tract.
    pub fn tract(&self) -> Result<TractPolicy> {
        TractPolicy::from_proto(&self.proto, &self.origin)
    }
}

/// The shipped model, looked for from the working directory, then from the source tree.
pub fn shipped_model() -> Option<PathBuf> {
    let candidates =
        [PathBuf::from(SHIPPED_MODEL), Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(SHIPPED_MODEL)];
    candidates.into_iter().find(|p| p.is_file())
}

fn dims_text(spec: &MlpSpec) -> String {
    spec.dims().iter().map(ToString::to_string).collect::<Vec<_>>().join("-")
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::policy::Policy;

    #[test]
    fn both_forms_run_the_same_network() {
        let model = BenchModel::random(Mapping::Ddpg, 4).unwrap();
        assert!(model.description().contains("ddpg 180-128-128-3 (seed 4"), "{}", model.description());
        let mut buffer = model.weight_buffer();
        let mut mlp = model.mlp(&mut buffer).unwrap();
        let mut tract = model.tract().unwrap();
        let obs = [0.3; OBS_DIM];
        let (a, b) = (mlp.decide(&obs).unwrap(), tract.decide(&obs).unwrap());
        assert_eq!(a.formation, b.formation);
        for (x, y) in a.outputs().iter().zip(b.outputs()) {
            assert!((x - y).abs() < 1e-5, "{x} vs {y}");
        }
    }

    #[test]
    fn a_missing_file_is_an_error_naming_it() {
        let err = BenchModel::choose(Some(Path::new("no/such/model.onnx"))).unwrap_err();
        assert!(format!("{err:#}").contains("no/such/model.onnx"), "{err:#}");
    }
}
