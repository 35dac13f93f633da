//! The two inference paths agree on real match play: on ≥ 10 000 observations recorded from
//! simulated matches, coach-core's no_std MLP (over the compiled blob) and tract (over the ONNX
//! file the blob was compiled from) choose the same formation every time, and no output differs
//! by more than 1e-4. Checked for a seeded random Q-network and DDPG actor, and for the shipped
//! `models/ddqn.onnx` and `models/ddpg.onnx` when they exist (skipped with a note otherwise).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use coach_core::mlp::Mlp;
use coach_core::observation::{OBS_DIM, Observation};
use coach_core::policy::Policy;
use coach_host::bench::record::{RecordConfig, record};
use coach_host::model::spec::{Mapping, MlpSpec, standard_activations};
use coach_host::model::{TractPolicy, onnx};

/// Largest difference allowed between the two paths' outputs.
const TOLERANCE: f32 = 1e-4;
/// Observations checked per model.
const OBSERVATIONS: usize = 10_000;

fn observations() -> &'static [Observation] {
    static OBS: OnceLock<Vec<Observation>> = OnceLock::new();
    OBS.get_or_init(|| {
        let obs = record(&RecordConfig::frames(OBSERVATIONS)).observations(1);
        assert!(obs.len() >= OBSERVATIONS, "{} observations", obs.len());
        obs
    })
}

fn temp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("inference_crosscheck");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs both paths on every observation, asserting agreement; returns the distinct formations
/// chosen.
fn crosscheck(name: &str, onnx_path: &Path) -> usize {
    let spec = onnx::read_spec(onnx_path).unwrap();
    let blob = spec.to_blob().unwrap();
    let mut buffer = vec![0.0; spec.parameter_count()];
    let mut mlp = Mlp::open(&blob, &mut buffer).unwrap();
    let mut tract = TractPolicy::load(onnx_path).unwrap();
    let mut worst = 0.0f32;
    let mut chosen = BTreeSet::new();
    for (i, obs) in observations().iter().enumerate() {
        let (a, b) = (mlp.decide(obs).unwrap(), tract.decide(obs).unwrap());
        assert_eq!(a.formation, b.formation, "{name}, observation {i}: {:?} vs {:?}", a.outputs(), b.outputs());
        assert_eq!(a.outputs().len(), spec.mapping.output_count());
        assert_eq!(a.outputs().len(), b.outputs().len());
        for (x, y) in a.outputs().iter().zip(b.outputs()) {
            let diff = (x - y).abs();
            assert!(diff <= TOLERANCE, "{name}, observation {i}: no_std {x} vs tract {y}");
            worst = worst.max(diff);
        }
        chosen.insert(a.formation.index());
    }
    println!(
        "{name}: {} observations, the same formation every time ({} distinct), outputs within {worst:.1e}",
        observations().len(),
        chosen.len()
    );
    chosen.len()
}

fn random_model(mapping: Mapping, seed: u64) -> PathBuf {
    let dims = [OBS_DIM, 128, 128, mapping.output_count()];
    let spec = MlpSpec::random(&dims, &standard_activations(3, mapping), mapping, seed).unwrap();
    let path = temp(&format!("random-{mapping}-{seed}.onnx"));
    onnx::export(&spec, &path, &[]).unwrap();
    path
}

#[test]
fn a_random_q_network_agrees() {
    let path = random_model(Mapping::QValues, 21);
    assert!(crosscheck("random q-network", &path) > 1, "a test that sees one formation proves little");
    std::fs::remove_file(path).unwrap();
}

#[test]
fn a_random_ddpg_actor_agrees() {
    let path = random_model(Mapping::Ddpg, 22);
    assert!(crosscheck("random ddpg actor", &path) > 1, "a test that sees one formation proves little");
    std::fs::remove_file(path).unwrap();
}

fn shipped(name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models").join(name);
    if !path.exists() {
        println!("skipped: {} does not exist (no trained model shipped yet)", path.display());
        return;
    }
    crosscheck(name, &path);
}

#[test]
fn the_shipped_ddqn_model_agrees() {
    shipped("ddqn.onnx");
}

#[test]
fn the_shipped_ddpg_model_agrees() {
    shipped("ddpg.onnx");
}
