//! ONNX export and import: round trips, refused specs and files, and foreign graphs named.

use super::*;
use crate::model::spec::standard_activations;
use crate::model::summary::summarize;
use std::path::PathBuf;

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("coach-onnx-{}-{name}", std::process::id()))
}

fn spec(mapping: Mapping, seed: u64) -> MlpSpec {
    let dims = [168, 32, 16, mapping.output_count()];
    MlpSpec::random(&dims, &standard_activations(3, mapping), mapping, seed).unwrap()
}

fn error_of(path: &Path) -> String {
    read_spec(path).unwrap_err().to_string()
}

#[test]
fn read_spec_gives_back_what_export_wrote() {
    for (i, mapping) in [Mapping::QValues, Mapping::Ddpg].into_iter().enumerate() {
        let s = spec(mapping, 7);
        let path = temp(&format!("roundtrip{i}.onnx"));
        export(&s, &path, &[("coach.note", "test")]).unwrap();
        assert_eq!(read_spec(&path).unwrap(), s);
        let proto = load_proto(&path).unwrap();
        assert_eq!(metadata(&proto, "coach.note"), Some("test"));
        let summary = summarize(&proto);
        let ops = ["Gemm", "Relu", "Gemm", "Relu", "Gemm", "Tanh"];
        assert_eq!(summary.ops, ops[..5 + usize::from(mapping == Mapping::Ddpg)]);
        assert_eq!(summary.parameter_count, s.parameter_count() as u64);
        assert_eq!(summary.inputs[0].describe(), "f32 [1, 168]");
        assert_eq!(summary.outputs[0].shape, [String::from("1"), mapping.output_count().to_string()]);
        assert_eq!((summary.ir_version, summary.opset), (8, Some(17)));
        std::fs::remove_file(&path).unwrap();
    }
}

#[test]
fn reserved_metadata_and_bad_specs_are_not_exported() {
    let s = spec(Mapping::QValues, 1);
    let err = to_proto(&s, &[(MAPPING_KEY, "ddpg")]).unwrap_err().to_string();
    assert!(err.contains("`coach.mapping`"), "{err}");
    let mut bad = s.clone();
    bad.layers[2].bias.pop();
    let err = to_proto(&bad, &[]).unwrap_err().to_string();
    assert!(err.contains("layer 2 has 27 outputs but 26 biases"), "{err}");
}

#[test]
fn bad_files_are_refused_with_the_reason() {
    let missing = temp("missing.onnx");
    assert!(error_of(&missing).starts_with(&format!("cannot read {}", missing.display())));
    let good = temp("good.onnx");
    export(&spec(Mapping::QValues, 2), &good, &[]).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let cases = [
        ("truncated.onnx", bytes[..bytes.len() / 2].to_vec(), "truncated"),
        ("garbage.onnx", b"this is not a model at all\n".to_vec(), "not an ONNX model"),
        ("empty.onnx", vec![], "the file is empty"),
    ];
    for (name, content, expected) in cases {
        let path = temp(name);
        std::fs::write(&path, content).unwrap();
        let err = error_of(&path);
        assert!(err.contains(expected) && err.contains(name), "{name}: {err}");
        std::fs::remove_file(&path).unwrap();
    }
    std::fs::remove_file(&good).unwrap();
}

fn refused(edit: impl FnOnce(&mut pb::ModelProto)) -> String {
    let mut proto = to_proto(&spec(Mapping::QValues, 3), &[]).unwrap();
    edit(&mut proto);
    spec_from_proto(&proto, Path::new("edited.onnx")).unwrap_err().to_string()
}

#[test]
fn other_graphs_are_refused_naming_what_was_found() {
    let err = refused(|p| p.graph.as_mut().unwrap().node[1].op_type = "Sigmoid".into());
    assert!(err.starts_with("edited.onnx: unsupported op `Sigmoid` (node `layer0.relu`)"), "{err}");
    let err = refused(|p| p.graph.as_mut().unwrap().node[0].attribute[0].i = 0);
    assert!(err.contains("Gemm node `layer0.gemm`: attribute transB=0"), "{err}");
    let err = refused(|p| p.metadata_props.clear());
    assert!(err.contains("metadata `coach.mapping` is missing"), "{err}");
    let err = refused(|p| p.metadata_props[0].value = "one".into());
    assert!(err.contains("`coach.obs_version` is `one`"), "{err}");
    let err = refused(|p| p.graph.as_mut().unwrap().initializer[2].dims = vec![32, 31]);
    assert!(err.contains("initializer `layer1.weight` has shape [32, 31] (992 values) but holds 512"), "{err}");
    let err = refused(|p| p.graph.as_mut().unwrap().node.swap(1, 2));
    assert!(err.contains("Gemm node `layer1.gemm` does not take `layer0.gemm` alone"), "{err}");
    let err = refused(|p| p.graph.as_mut().unwrap().input[0].name = "x".into());
    assert!(err.contains("does not take `x`"), "{err}");
}
