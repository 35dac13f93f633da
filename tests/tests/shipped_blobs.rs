//! The compiled blobs shipped beside the models are what `coach model compile` makes of them:
//! for every `models/NAME.onnx`, `models/NAME.mlp` exists and equals, byte for byte, the blob its
//! ONNX file compiles to. A retrained model whose blob was not rebuilt fails here.
//!
//! Rebuild one with `cargo run --release -p coach-host -- model compile models/NAME.onnx
//! --output models/NAME.mlp`.

use std::path::Path;

use coach_host::model::onnx;

#[test]
fn every_shipped_blob_is_its_onnx_model_compiled() {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut checked = Vec::new();
    for entry in std::fs::read_dir(&models).expect("models/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.extension().is_none_or(|e| e != "onnx") {
            continue;
        }
        let blob_path = path.with_extension("mlp");
        let shipped = std::fs::read(&blob_path)
            .unwrap_or_else(|e| panic!("{} has no compiled blob {}: {e}", path.display(), blob_path.display()));
        let spec = onnx::read_spec(&path).expect("the shipped model reads");
        let compiled = spec.to_blob().expect("the shipped model compiles");
        assert!(shipped == compiled, "{} is not `coach model compile` of {}", blob_path.display(), path.display());
        checked.push(path);
    }
    assert!(checked.len() >= 2, "the shipped DDQN and DDPG models: found {checked:?}");
}
