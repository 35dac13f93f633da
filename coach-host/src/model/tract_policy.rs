//! An ONNX policy network run by tract-onnx.
//!
//! [`TractPolicy::load`] checks everything a coach relies on before the first call: the model
//! records this build's [`OBS_VERSION`] and an output mapping, takes `[1, OBS_DIM]` f32, and
//! gives exactly the mapping's number of outputs. The graph is optimised once; each call then
//! writes the observation into one input tensor kept between calls (no allocation for the
//! input) and runs the plan. As a coach-core [`Policy`] it maps outputs with coach-core's
//! [`coach_core::policy::OutputMapping`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use coach_core::formation::Formation;
use coach_core::observation::{OBS_DIM, OBS_VERSION, Observation};
use coach_core::policy::{Decision, Policy, PolicyError};
use tract_onnx::pb;
use tract_onnx::prelude::{
    Datum, DatumExt, Framework, InferenceModelExt, IntoRunnable, TValue, Tensor, TypedSimpleState, tvec,
};

use super::spec::Mapping;
use super::{ModelError, Result, onnx};

/// A policy network loaded from ONNX, optimised, ready to run.
pub struct TractPolicy {
    state: TypedSimpleState,
    input: Arc<Tensor>,
    mapping: Mapping,
    obs_version: u32,
    path: PathBuf,
}

impl std::fmt::Debug for TractPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TractPolicy")
            .field("path", &self.path)
            .field("mapping", &self.mapping)
            .field("obs_version", &self.obs_version)
            .finish_non_exhaustive()
    }
}

impl TractPolicy {
    /// Loads, checks and optimises the model at `path`.
    pub fn load(path: &Path) -> Result<TractPolicy> {
        TractPolicy::from_proto(&onnx::load_proto(path)?, path)
    }

    /// Checks and optimises a decoded model; `origin` names it in errors.
    pub fn from_proto(proto: &pb::ModelProto, origin: &Path) -> Result<TractPolicy> {
        let (mapping, obs_version) = onnx::coach_metadata(proto, origin)?;
        if obs_version != OBS_VERSION {
            return Err(ModelError::ObsVersion { path: origin.into(), found: obs_version, expected: OBS_VERSION });
        }
        let shape_error = |detail: String| ModelError::Shape { path: origin.into(), detail };
        let width = onnx::input_width(proto, origin)?;
        if width != OBS_DIM {
            return Err(shape_error(format!(
                "model expects {width} inputs, coach-core observation v{OBS_VERSION} has {OBS_DIM}"
            )));
        }
        let tract = |stage: &'static str| move |cause| ModelError::Tract { path: origin.into(), stage, cause };
        let model = tract_onnx::onnx()
            .model_for_proto_model(proto)
            .and_then(|m| m.with_input_fact(0, f32::fact([1, OBS_DIM]).into()))
            .map_err(tract("load"))?
            .into_optimized()
            .map_err(tract("optimise"))?;
        if model.outputs.len() != 1 {
            return Err(shape_error(format!(
                "the model has {} outputs, a policy has exactly one",
                model.outputs.len()
            )));
        }
        let fact = model.output_fact(0).map_err(tract("optimise"))?;
        let expected = [1, mapping.output_count()];
        if fact.shape.as_concrete() != Some(&expected[..]) || fact.datum_type != f32::datum_type() {
            return Err(shape_error(format!(
                "the model outputs {fact:?}, a `{mapping}` policy needs f32 {expected:?} ({} values)",
                mapping.output_count()
            )));
        }
        let plan = model.into_runnable().map_err(tract("optimise"))?;
        let state = plan.spawn().map_err(tract("optimise"))?;
        let input = Tensor::zero::<f32>(&[1, OBS_DIM]).map_err(tract("load"))?;
        Ok(TractPolicy { state, input: Arc::new(input), mapping, obs_version, path: origin.into() })
    }

    /// How the outputs select a formation.
    pub fn mapping(&self) -> Mapping {
        self.mapping
    }

    /// The observation version the model was trained on (always this build's).
    pub fn obs_version(&self) -> u32 {
        self.obs_version
    }

    /// Where the model came from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Runs the network on one observation of [`OBS_DIM`] values, returning its
    /// [`Mapping::output_count`] outputs.
    pub fn outputs(&mut self, obs: &[f32]) -> Result<Vec<f32>> {
        let out = self.run(obs)?;
        let values = out.to_plain_array_view::<f32>().map_err(|cause| self.run_error(cause))?;
        Ok(values.iter().copied().collect())
    }

    /// The formation the network picks for `obs`, and the outputs it came from.
    pub fn formation(&mut self, obs: &[f32]) -> Result<(Formation, Vec<f32>)> {
        let outputs = self.outputs(obs)?;
        let formation = self
            .mapping
            .formation(&outputs)
            .map_err(|cause| ModelError::NoFormation { path: self.path.clone(), cause })?;
        Ok((formation, outputs))
    }

    fn run(&mut self, obs: &[f32]) -> Result<TValue> {
        if obs.len() != OBS_DIM {
            return Err(ModelError::InputLength { expected: OBS_DIM, found: obs.len() });
        }
        // The plan drops its reference to the input after each run, so this does not copy.
        let input = Arc::make_mut(&mut self.input);
        let mut view = input.try_as_plain_ram_mut().map_err(|cause| run_error(&self.path, cause))?;
        view.as_slice_mut::<f32>().map_err(|cause| run_error(&self.path, cause))?.copy_from_slice(obs);
        let mut out =
            self.state.run(tvec!(TValue::from_const(self.input.clone()))).map_err(|c| run_error(&self.path, c))?;
        out.pop().ok_or_else(|| run_error(&self.path, anyhow::anyhow!("the plan returned no output")))
    }

    fn run_error(&self, cause: anyhow::Error) -> ModelError {
        run_error(&self.path, cause)
    }
}

impl Policy for TractPolicy {
    /// The decision for `obs`; a tract failure is logged and reported as [`PolicyError::Failed`].
    fn decide(&mut self, obs: &Observation) -> std::result::Result<Decision, PolicyError> {
        let mapping = self.mapping.into();
        let out = self.run(obs).and_then(|out| {
            let view = out.to_plain_array_view::<f32>().map_err(|cause| self.run_error(cause))?;
            let decision = match view.as_slice() {
                Some(values) => Decision::from_outputs(mapping, values),
                None => Decision::from_outputs(mapping, &view.iter().copied().collect::<Vec<_>>()),
            };
            Ok(decision)
        });
        out.unwrap_or_else(|e| {
            tracing::warn!("{e}");
            Err(PolicyError::Failed)
        })
    }
}

fn run_error(path: &Path, cause: anyhow::Error) -> ModelError {
    ModelError::Tract { path: path.into(), stage: "run", cause }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spec::{MlpSpec, standard_activations};
    use coach_core::observation::FEATURE_LIMIT;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("coach-tract-{}-{name}", std::process::id()))
    }

    fn spec(dims: &[usize], mapping: Mapping, seed: u64) -> MlpSpec {
        MlpSpec::random(dims, &standard_activations(dims.len() - 1, mapping), mapping, seed).unwrap()
    }

    fn observations(n: usize, seed: u64) -> Vec<Vec<f32>> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        (0..n).map(|_| (0..OBS_DIM).map(|_| rng.random_range(-FEATURE_LIMIT..=FEATURE_LIMIT)).collect()).collect()
    }

    fn load_error(spec: &MlpSpec, name: &str) -> String {
        let path = temp(name);
        onnx::export(spec, &path, &[]).unwrap();
        let err = TractPolicy::load(&path).unwrap_err().to_string();
        std::fs::remove_file(&path).unwrap();
        err
    }

    #[test]
    fn tract_agrees_with_the_reference_forward_pass() {
        for (i, mapping) in [Mapping::QValues, Mapping::Ddpg].into_iter().enumerate() {
            let s = spec(&[OBS_DIM, 128, 128, mapping.output_count()], mapping, 11 + i as u64);
            let path = temp(&format!("agree{i}.onnx"));
            onnx::export(&s, &path, &[]).unwrap();
            let mut policy = TractPolicy::load(&path).unwrap();
            assert_eq!((policy.mapping(), policy.obs_version()), (mapping, OBS_VERSION));
            for obs in observations(100, i as u64) {
                let expected = s.forward(&obs);
                let got = policy.outputs(&obs).unwrap();
                assert_eq!(got.len(), mapping.output_count());
                for (a, b) in got.iter().zip(&expected) {
                    assert!((a - b).abs() <= 1e-5, "{mapping}: tract {a} vs reference {b}");
                }
                let obs: Observation = obs.as_slice().try_into().unwrap();
                let decision = policy.decide(&obs).unwrap();
                assert_eq!(decision.outputs(), got.as_slice());
                assert_eq!(Ok(decision.formation), mapping.formation(&got));
            }
            std::fs::remove_file(&path).unwrap();
        }
    }

    #[test]
    fn models_a_coach_cannot_feed_are_refused() {
        let err = load_error(&spec(&[120, 16, 27], Mapping::QValues, 0), "narrow.onnx");
        assert!(err.ends_with("model expects 120 inputs, coach-core observation v2 has 180"), "{err}");
        let mut old = spec(&[OBS_DIM, 8, 3], Mapping::Ddpg, 0);
        old.obs_version = 0;
        let err = load_error(&old, "old.onnx");
        assert!(err.contains("was made for observation v0, but this coach-core builds observation v2"), "{err}");
    }

    #[test]
    fn outputs_that_do_not_fit_the_mapping_are_refused() {
        let mut proto = onnx::to_proto(&spec(&[OBS_DIM, 8, 27], Mapping::QValues, 0), &[]).unwrap();
        let entry = proto.metadata_props.iter_mut().find(|e| e.key == onnx::MAPPING_KEY).unwrap();
        entry.value = "ddpg".into();
        let err = TractPolicy::from_proto(&proto, Path::new("relabelled.onnx")).unwrap_err().to_string();
        assert!(err.starts_with("relabelled.onnx: the model outputs"), "{err}");
        assert!(err.contains("a `ddpg` policy needs f32 [1, 3] (3 values)"), "{err}");
    }

    #[test]
    fn bad_files_and_bad_observations_are_errors() {
        let path = temp("garbage.onnx");
        std::fs::write(&path, [0xff; 64]).unwrap();
        let err = TractPolicy::load(&path).unwrap_err().to_string();
        assert!(err.contains("is not an ONNX model"), "{err}");
        std::fs::remove_file(&path).unwrap();
        let path = temp("short.onnx");
        onnx::export(&spec(&[OBS_DIM, 4, 3], Mapping::Ddpg, 0), &path, &[]).unwrap();
        let mut policy = TractPolicy::load(&path).unwrap();
        let err = policy.outputs(&[0.0; 10]).unwrap_err().to_string();
        assert_eq!(err, "the observation has 10 values, the model expects 180");
        assert_eq!(policy.outputs(&[0.0; OBS_DIM]).unwrap().len(), 3);
        assert_eq!(Arc::strong_count(&policy.input), 1, "the plan keeps no reference to the input");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_policy_can_move_to_another_thread() {
        fn send<T: Send>() {}
        send::<TractPolicy>();
    }

    /// `cargo test --release -p coach-host tract_speed -- --ignored --nocapture`
    #[test]
    #[ignore = "timing; run in release"]
    fn tract_speed() {
        let s = spec(&[OBS_DIM, 128, 128, 27], Mapping::QValues, 5);
        let path = temp("speed.onnx");
        onnx::export(&s, &path, &[]).unwrap();
        let mut policy = TractPolicy::load(&path).unwrap();
        let obs = observations(64, 9);
        for o in &obs {
            policy.outputs(o).unwrap();
        }
        let calls = 20_000;
        let start = std::time::Instant::now();
        let mut sink = 0.0;
        for i in 0..calls {
            sink += policy.outputs(&obs[i % obs.len()]).unwrap()[0];
        }
        let per_call = start.elapsed().as_secs_f64() * 1e6 / calls as f64;
        println!("TractPolicy::outputs, {OBS_DIM}-128-128-27: {per_call:.2} µs/call (checksum {sink:.3})");
        std::fs::remove_file(&path).unwrap();
    }
}
