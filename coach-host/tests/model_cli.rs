//! `coach model` end to end: `random` writes a model that `inspect` describes and `run` runs;
//! `compile` writes a blob coach-core opens; bad files and bad observations exit with code 1
//! and a message saying why.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use coach_host::model::{TractPolicy, onnx};

fn coach(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coach")).args(args).output().expect("run coach")
}

fn dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("model_cli").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stdout(out: &Output) -> String {
    assert!(out.status.success(), "coach failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(out: &Output) -> String {
    assert_eq!(out.status.code(), Some(1), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn random_model(dir: &Path, mapping: &str, seed: &str) -> PathBuf {
    let path = dir.join(format!("{mapping}-{seed}.onnx"));
    let p = path.to_str().unwrap();
    let text = stdout(&coach(&["model", "random", "--mapping", mapping, "--seed", seed, "-o", p]));
    assert!(text.contains("wrote") && text.contains("180-128-128"), "{text}");
    path
}

#[test]
fn model_random_then_inspect() {
    let dir = dir("inspect");
    let path = random_model(&dir, "q", "3");
    let p = path.to_str().unwrap();
    let text = stdout(&coach(&["model", "inspect", p]));
    assert!(text.contains("input obs: f32 [1, 180]") && text.contains("output outputs: f32 [1, 27]"), "{text}");
    assert!(text.contains("Gemm → Relu → Gemm → Relu → Gemm") && text.contains("no model card"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&stdout(&coach(&["model", "inspect", p, "--json"]))).unwrap();
    assert_eq!(v["parameter_count"], 180 * 128 + 128 + 128 * 128 + 128 + 128 * 27 + 27);
    assert_eq!(v["metadata"]["coach.mapping"], "q");
    assert_eq!(v["metadata"]["coach.obs_version"], "2");
    assert_eq!(v["metadata"]["coach.seed"], "3");
    assert_eq!(v["ops"].as_array().unwrap().len(), 5);
    assert!(v["card"].is_null());
    std::fs::write(path.with_extension("json"), "{\"trained_on\": \"nothing\"}\n").unwrap();
    let text = stdout(&coach(&["model", "inspect", p]));
    assert!(text.contains("{\"trained_on\": \"nothing\"}"), "the card is printed as-is: {text}");
    let v: serde_json::Value = serde_json::from_str(&stdout(&coach(&["model", "inspect", p, "--json"]))).unwrap();
    assert_eq!(v["card"]["trained_on"], "nothing");
}

#[test]
fn model_random_is_seeded() {
    let dir = dir("seeded");
    std::fs::create_dir_all(dir.join("again")).unwrap();
    let a = std::fs::read(random_model(&dir, "ddpg", "5")).unwrap();
    let b = std::fs::read(random_model(&dir.join("again"), "ddpg", "5")).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, std::fs::read(random_model(&dir, "ddpg", "6")).unwrap());
}

#[test]
fn model_run_gives_outputs_and_a_formation_per_observation() {
    let dir = dir("run");
    for mapping in ["q", "ddpg"] {
        let path = random_model(&dir, mapping, "1");
        let obs_path = dir.join("obs.json");
        let observations: Vec<Vec<f32>> = (0..3).map(|i| vec![0.1 * i as f32; 180]).collect();
        std::fs::write(&obs_path, serde_json::to_string(&observations).unwrap()).unwrap();
        let out = coach(&["model", "run", path.to_str().unwrap(), "--obs", obs_path.to_str().unwrap()]);
        let v: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
        let results = v.as_array().unwrap();
        assert_eq!(results.len(), 3);
        let spec = onnx::read_spec(&path).unwrap();
        let mut policy = TractPolicy::load(&path).unwrap();
        for (r, obs) in results.iter().zip(&observations) {
            let outputs: Vec<f32> = serde_json::from_value(r["outputs"].clone()).unwrap();
            assert_eq!(outputs, policy.outputs(obs).unwrap());
            let formation = spec.mapping.formation(&outputs).unwrap().to_string();
            assert_eq!(r["formation"], formation.as_str());
        }
    }
}

#[test]
fn model_run_names_the_observation_of_the_wrong_length() {
    let dir = dir("run_bad");
    let path = random_model(&dir, "q", "2");
    let obs_path = dir.join("obs.json");
    std::fs::write(&obs_path, format!("[{:?}, [0.5, 0.5]]", vec![0.0; 180])).unwrap();
    let err = fails(&coach(&["model", "run", path.to_str().unwrap(), "--obs", obs_path.to_str().unwrap()]));
    assert!(err.contains("observation 1 has 2 values, the model expects 180"), "{err}");
    std::fs::write(&obs_path, "{\"not\": \"a list\"}").unwrap();
    let err = fails(&coach(&["model", "run", path.to_str().unwrap(), "--obs", obs_path.to_str().unwrap()]));
    assert!(err.contains("is not a JSON array of observation vectors"), "{err}");
}

#[test]
fn model_bad_model_files_exit_1_with_the_reason() {
    let dir = dir("bad_files");
    let good = std::fs::read(random_model(&dir, "q", "4")).unwrap();
    let truncated = dir.join("truncated.onnx");
    std::fs::write(&truncated, &good[..good.len() - 1000]).unwrap();
    let garbage = dir.join("garbage.onnx");
    std::fs::write(&garbage, "definitely not protobuf\n").unwrap();
    let missing = dir.join("missing.onnx");
    let obs = dir.join("obs.json");
    std::fs::write(&obs, "[]").unwrap();
    for (path, reason) in [(&truncated, "truncated"), (&garbage, "is not an ONNX model"), (&missing, "cannot read")] {
        let p = path.to_str().unwrap();
        for args in [vec!["model", "inspect", p], vec!["model", "run", p, "--obs", obs.to_str().unwrap()]] {
            let err = fails(&coach(&args));
            assert!(err.contains(reason) && err.contains(p), "{args:?}: {err}");
        }
    }
    let narrow = dir.join("narrow.onnx");
    let err = fails(&coach(&["model", "random", "--dims", "120,27", "-o", narrow.to_str().unwrap()]));
    assert!(err.contains("must start with the observation width 180"), "{err}");
    let err =
        fails(&coach(&["model", "random", "--dims", "180,27", "--mapping", "ddpg", "-o", narrow.to_str().unwrap()]));
    assert!(err.contains("a `ddpg` network needs 3 outputs, this one has 27"), "{err}");
}

#[test]
fn model_compile_writes_a_blob_coach_core_opens() {
    let dir = dir("compile");
    let path = random_model(&dir, "ddpg", "8");
    let blob_path = dir.join("ddpg-8.crmlp");
    let text = stdout(&coach(&["model", "compile", path.to_str().unwrap(), "-o", blob_path.to_str().unwrap()]));
    assert!(text.contains("wrote") && text.contains("within"), "{text}");
    let blob = std::fs::read(&blob_path).unwrap();
    let spec = onnx::read_spec(&path).unwrap();
    let mut buffer = vec![0.0; spec.parameter_count()];
    let mlp = coach_core::mlp::Mlp::open(&blob, &mut buffer).unwrap();
    let obs = vec![0.25; 180];
    let mut out = [0.0; 3];
    mlp.forward(&obs, &mut out).unwrap();
    for (a, b) in out.iter().zip(spec.forward(&obs)) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
    let garbage = dir.join("garbage.onnx");
    std::fs::write(&garbage, [1u8, 2, 3]).unwrap();
    let err = fails(&coach(&["model", "compile", garbage.to_str().unwrap(), "-o", blob_path.to_str().unwrap()]));
    assert!(err.contains("is not an ONNX model"), "{err}");
}
