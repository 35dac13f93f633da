//! ONNX files for [`MlpSpec`] networks: writing them, reading them back, and describing any ONNX
//! file.
//!
//! [`export`] writes ir_version 8 / opset 17 with one input `obs` of shape `[1, in]` (f32), one
//! output `outputs` of shape `[1, out]`, one `Gemm` (`transB = 1`, weights `[out, in]` and bias
//! `[out]` as initializers) per layer, each followed by its `Relu` or `Tanh` node if it has one,
//! and metadata `coach.obs_version` and `coach.mapping`. [`read_spec`] turns exactly that shape of
//! graph back into the same spec; anything else (another op, a `Gemm` with other attributes, a
//! branching graph) is refused with an error naming what it found.

use std::collections::HashMap;
use std::path::Path;

use prost::Message;
use tract_onnx::pb;
use tract_onnx::pb::attribute_proto::AttributeType;
use tract_onnx::pb::tensor_proto::DataType;
use tract_onnx::pb::tensor_shape_proto::dimension;

use super::spec::{Activation, DenseLayer, Mapping, MlpSpec};
use super::summary::{TensorInfo, elem_type_name};
use super::{ModelError, Result};

/// Metadata key holding the observation layout version, e.g. `1`.
pub const OBS_VERSION_KEY: &str = "coach.obs_version";
/// Metadata key holding the output mapping, `q` or `ddpg`.
pub const MAPPING_KEY: &str = "coach.mapping";
/// Name of the graph input.
pub const INPUT_NAME: &str = "obs";
/// Name of the graph output.
pub const OUTPUT_NAME: &str = "outputs";
const IR_VERSION: i64 = 8;
const OPSET: i64 = 17;

/// The model [`export`] writes, before encoding.
pub fn to_proto(spec: &MlpSpec, metadata: &[(&str, &str)]) -> Result<pb::ModelProto> {
    spec.validate().map_err(|cause| ModelError::Spec { path: "the network".into(), cause })?;
    if let Some((key, _)) = metadata.iter().find(|(k, _)| *k == OBS_VERSION_KEY || *k == MAPPING_KEY) {
        return Err(ModelError::ReservedMetadata((*key).to_owned()));
    }
    let mut nodes = Vec::new();
    let mut initializers = Vec::new();
    let mut current = INPUT_NAME.to_owned();
    let last = spec.layers.len() - 1;
    for (i, layer) in spec.layers.iter().enumerate() {
        let (w, b) = (format!("layer{i}.weight"), format!("layer{i}.bias"));
        initializers.push(float_tensor(&w, &[layer.out_dim, layer.in_dim], &layer.weights));
        initializers.push(float_tensor(&b, &[layer.out_dim], &layer.bias));
        let activation = match layer.activation {
            Activation::Identity => None,
            Activation::Relu => Some(("Relu", "relu")),
            Activation::Tanh => Some(("Tanh", "tanh")),
        };
        let output = |suffix: &str| if i == last { OUTPUT_NAME.to_owned() } else { format!("layer{i}.{suffix}") };
        let gemm_out = if activation.is_some() { format!("layer{i}.gemm") } else { output("gemm") };
        let trans_b =
            pb::AttributeProto { name: "transB".into(), r#type: AttributeType::Int as i32, i: 1, ..Default::default() };
        nodes.push(node("Gemm", &format!("layer{i}.gemm"), vec![current, w, b], gemm_out.clone(), vec![trans_b]));
        current = gemm_out;
        if let Some((op, suffix)) = activation {
            let out = output(suffix);
            nodes.push(node(op, &format!("layer{i}.{suffix}"), vec![current], out.clone(), vec![]));
            current = out;
        }
    }
    let mut props =
        vec![(OBS_VERSION_KEY, spec.obs_version.to_string()), (MAPPING_KEY, spec.mapping.name().to_owned())];
    props.extend(metadata.iter().map(|(k, v)| (*k, (*v).to_owned())));
    Ok(pb::ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![pb::OperatorSetIdProto { domain: String::new(), version: OPSET }],
        producer_name: "coach-rl".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        graph: Some(pb::GraphProto {
            name: "coach_policy".into(),
            node: nodes,
            initializer: initializers,
            input: vec![value_info(INPUT_NAME, spec.input_dim())],
            output: vec![value_info(OUTPUT_NAME, spec.output_dim())],
            ..Default::default()
        }),
        metadata_props: props
            .into_iter()
            .map(|(key, value)| pb::StringStringEntryProto { key: key.to_owned(), value })
            .collect(),
        ..Default::default()
    })
}

/// Writes `spec` to `path` as ONNX, with `metadata` added to the coach keys (which it may not
/// repeat). The spec must pass [`MlpSpec::validate`].
pub fn export(spec: &MlpSpec, path: &Path, metadata: &[(&str, &str)]) -> Result<()> {
    let bytes = to_proto(spec, metadata)?.encode_to_vec();
    std::fs::write(path, bytes).map_err(|cause| ModelError::Write { path: path.into(), cause })
}

/// Reads and decodes an ONNX file; refuses files that are not protobuf or have no graph.
pub fn load_proto(path: &Path) -> Result<pb::ModelProto> {
    let bytes = super::read_model_file(path)?;
    let not_onnx = |detail: String| ModelError::NotOnnx { path: path.into(), detail };
    if bytes.is_empty() {
        return Err(not_onnx("the file is empty".into()));
    }
    let proto = pb::ModelProto::decode(bytes.as_slice())
        .map_err(|e| not_onnx(format!("protobuf decoding failed ({e}); is the file truncated?")))?;
    if proto.ir_version <= 0 || proto.graph.is_none() {
        return Err(not_onnx("it decodes as protobuf but has no ir_version or no graph".into()));
    }
    Ok(proto)
}

/// Reads the [`MlpSpec`] an ONNX file written by [`export`] (or shaped like one) holds.
pub fn read_spec(path: &Path) -> Result<MlpSpec> {
    spec_from_proto(&load_proto(path)?, path)
}

/// The value of metadata entry `key`, if present.
pub fn metadata<'a>(proto: &'a pb::ModelProto, key: &str) -> Option<&'a str> {
    proto.metadata_props.iter().find(|e| e.key == key).map(|e| e.value.as_str())
}

/// The mapping and observation version a coach model declares; `origin` names it in errors.
pub fn coach_metadata(proto: &pb::ModelProto, origin: &Path) -> Result<(Mapping, u32)> {
    let get = |key: &str| {
        metadata(proto, key).ok_or_else(|| ModelError::Metadata {
            path: origin.into(),
            key: key.to_owned(),
            detail: "is missing: not a coach model, or exported without it".into(),
        })
    };
    let bad = |key: &str, detail: String| ModelError::Metadata { path: origin.into(), key: key.to_owned(), detail };
    let mapping = get(MAPPING_KEY)?;
    let mapping: Mapping = mapping.parse().map_err(|e| bad(MAPPING_KEY, format!("is `{mapping}`: {e}")))?;
    let version = get(OBS_VERSION_KEY)?;
    let version = version.parse().map_err(|_| bad(OBS_VERSION_KEY, format!("is `{version}`, not a version number")))?;
    Ok((mapping, version))
}

/// The width `n` of the single graph input, declared `[1, n]` (or `[batch, n]`).
pub fn input_width(proto: &pb::ModelProto, origin: &Path) -> Result<usize> {
    let graph = graph(proto, origin)?;
    let initialized: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
    let inputs: Vec<&pb::ValueInfoProto> =
        graph.input.iter().filter(|i| !initialized.contains(&i.name.as_str())).collect();
    let [input] = inputs.as_slice() else {
        return Err(shape(origin, format!("the model has {} inputs, a policy has exactly one", inputs.len())));
    };
    let info = TensorInfo::of(input);
    match info.shape.as_slice() {
        [_, n] if info.elem_type == "f32" => n
            .parse()
            .map_err(|_| shape(origin, format!("input `{}` has no fixed width: {}", input.name, info.describe()))),
        _ => Err(shape(origin, format!("input `{}` is {}, a policy takes f32 [1, n]", input.name, info.describe()))),
    }
}

/// Turns a decoded model of [`export`]'s shape into its spec; `origin` names it in errors.
pub fn spec_from_proto(proto: &pb::ModelProto, origin: &Path) -> Result<MlpSpec> {
    let (mapping, obs_version) = coach_metadata(proto, origin)?;
    let graph = graph(proto, origin)?;
    let unsupported = |detail: String| ModelError::Unsupported { path: origin.into(), detail };
    let inits: HashMap<&str, &pb::TensorProto> = graph.initializer.iter().map(|t| (t.name.as_str(), t)).collect();
    let input = graph.input.iter().find(|i| !inits.contains_key(i.name.as_str()));
    let mut current = input.map(|i| i.name.clone()).unwrap_or_default();
    let mut width = input_width(proto, origin)?;
    let mut layers: Vec<DenseLayer> = Vec::new();
    let mut after_gemm = false;
    for node in &graph.node {
        let name =
            if node.name.is_empty() { node.output.first().cloned().unwrap_or_default() } else { node.name.clone() };
        if node.input.first() != Some(&current) || node.output.len() != 1 {
            return Err(unsupported(format!(
                "{} node `{name}` does not take `{current}` alone to one output: only a single chain of layers is supported",
                node.op_type
            )));
        }
        match node.op_type.as_str() {
            "Gemm" => {
                check_gemm_attributes(node).map_err(|d| unsupported(format!("Gemm node `{name}`: {d}")))?;
                let weight_name = node.input.get(1).map(String::as_str).unwrap_or_default();
                let tensor = |n: &str| {
                    inits.get(n).copied().ok_or_else(|| {
                        unsupported(format!("Gemm node `{name}` reads `{n}`, which is not an initializer"))
                    })
                };
                let (dims, weights) = float_data(tensor(weight_name)?, origin)?;
                let &[out_dim, in_dim] = dims.as_slice() else {
                    return Err(shape(
                        origin,
                        format!("weight `{weight_name}` has shape {dims:?}, expected [out, in]"),
                    ));
                };
                if in_dim != width {
                    return Err(shape(
                        origin,
                        format!("weight `{weight_name}` is [{out_dim}, {in_dim}] but its input has width {width}"),
                    ));
                }
                let bias = match node.input.get(2).filter(|b| !b.is_empty()) {
                    None => vec![0.0; out_dim],
                    Some(b) => match float_data(tensor(b)?, origin)? {
                        (d, v) if d == [out_dim] || d == [1, out_dim] => v,
                        (d, _) => {
                            return Err(shape(origin, format!("bias `{b}` has shape {d:?}, expected [{out_dim}]")));
                        }
                    },
                };
                layers.push(DenseLayer { in_dim, out_dim, weights, bias, activation: Activation::Identity });
                width = out_dim;
                after_gemm = true;
            }
            op @ ("Relu" | "Tanh") => {
                let layer = layers
                    .last_mut()
                    .filter(|_| after_gemm)
                    .ok_or_else(|| unsupported(format!("{op} node `{name}` does not directly follow a Gemm")))?;
                layer.activation = if op == "Relu" { Activation::Relu } else { Activation::Tanh };
                after_gemm = false;
            }
            op => {
                return Err(unsupported(format!(
                    "unsupported op `{op}` (node `{name}`): only a chain of Gemm (transB=1), Relu and Tanh is supported"
                )));
            }
        }
        current = node.output[0].clone();
    }
    match graph.output.as_slice() {
        [out] if out.name == current => {}
        outs => {
            let names: Vec<&str> = outs.iter().map(|o| o.name.as_str()).collect();
            return Err(unsupported(format!(
                "the graph outputs {names:?}, but its chain of layers ends in `{current}`"
            )));
        }
    }
    let spec = MlpSpec { layers, mapping, obs_version };
    spec.validate().map_err(|cause| ModelError::Spec { path: origin.into(), cause })?;
    Ok(spec)
}

fn graph<'a>(proto: &'a pb::ModelProto, origin: &Path) -> Result<&'a pb::GraphProto> {
    proto.graph.as_ref().ok_or_else(|| ModelError::NotOnnx { path: origin.into(), detail: "it has no graph".into() })
}

fn shape(origin: &Path, detail: String) -> ModelError {
    ModelError::Shape { path: origin.into(), detail }
}

fn check_gemm_attributes(node: &pb::NodeProto) -> std::result::Result<(), String> {
    for a in &node.attribute {
        let ok = match a.name.as_str() {
            "transA" => a.i == 0,
            "transB" => a.i == 1,
            "alpha" | "beta" => a.f == 1.0,
            _ => false,
        };
        if !ok {
            let value = if a.r#type == AttributeType::Float as i32 { a.f.to_string() } else { a.i.to_string() };
            return Err(format!("attribute {}={value} is not supported (only transB=1, alpha=beta=1)", a.name));
        }
    }
    if node.attribute.iter().any(|a| a.name == "transB") { Ok(()) } else { Err("transB=0 is not supported".into()) }
}

fn float_data(t: &pb::TensorProto, origin: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
    let bad = |detail: String| shape(origin, format!("initializer `{}` {detail}", t.name));
    if t.data_type != DataType::Float as i32 {
        return Err(bad(format!("has element type {}, expected f32", elem_type_name(t.data_type))));
    }
    if t.data_location == Some(pb::tensor_proto::DataLocation::External as i32) {
        return Err(bad("keeps its data in an external file, which is not supported".into()));
    }
    let dims: Vec<usize> = t
        .dims
        .iter()
        .map(|&d| usize::try_from(d))
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(format!("has negative dimensions {:?}", t.dims)))?;
    let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| bad("is too large".into()))?;
    let values: Vec<f32> = if t.raw_data.is_empty() {
        t.float_data.clone()
    } else {
        t.raw_data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    };
    if values.len() != count || (!t.raw_data.is_empty() && t.raw_data.len() != 4 * count) {
        return Err(bad(format!("has shape {dims:?} ({count} values) but holds {}", values.len())));
    }
    Ok((dims, values))
}

fn float_tensor(name: &str, dims: &[usize], values: &[f32]) -> pb::TensorProto {
    pb::TensorProto {
        name: name.to_owned(),
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: DataType::Float as i32,
        raw_data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ..Default::default()
    }
}

fn node(op: &str, name: &str, input: Vec<String>, output: String, attribute: Vec<pb::AttributeProto>) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.into(),
        name: name.into(),
        input,
        output: vec![output],
        attribute,
        ..Default::default()
    }
}

fn value_info(name: &str, width: usize) -> pb::ValueInfoProto {
    let dim = |d: usize| pb::tensor_shape_proto::Dimension {
        value: Some(dimension::Value::DimValue(d as i64)),
        ..Default::default()
    };
    let tensor = pb::type_proto::Tensor {
        elem_type: DataType::Float as i32,
        shape: Some(pb::TensorShapeProto { dim: vec![dim(1), dim(width)] }),
    };
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto { value: Some(pb::type_proto::Value::TensorType(tensor)), ..Default::default() }),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests;
