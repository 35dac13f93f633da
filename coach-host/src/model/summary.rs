//! What any ONNX model declares, read without judging whether a coach can use it: the summary
//! `coach model inspect` prints.

use serde::Serialize;
use tract_onnx::pb;
use tract_onnx::pb::tensor_proto::DataType;
use tract_onnx::pb::tensor_shape_proto::dimension;

/// The short name of an ONNX element type: `f32`, `f64`, `int64`, ...
pub(crate) fn elem_type_name(t: i32) -> String {
    match DataType::try_from(t) {
        Ok(DataType::Float) => "f32".into(),
        Ok(DataType::Double) => "f64".into(),
        Ok(other) => other.as_str_name().to_lowercase(),
        Err(_) => format!("unknown ({t})"),
    }
}

/// One graph input or output as declared: name, element type and shape (`?` for an unknown
/// dimension, the parameter's name for a symbolic one).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct TensorInfo {
    /// The value's name.
    pub name: String,
    /// `f32`, `f64`, `int64`, ...; `?` if undeclared.
    pub elem_type: String,
    /// The dimensions, outermost first.
    pub shape: Vec<String>,
}

impl TensorInfo {
    pub(crate) fn of(v: &pb::ValueInfoProto) -> TensorInfo {
        let tensor = v.r#type.as_ref().and_then(|t| match &t.value {
            Some(pb::type_proto::Value::TensorType(t)) => Some(t),
            _ => None,
        });
        let shape = tensor.and_then(|t| t.shape.as_ref()).map(|s| {
            s.dim
                .iter()
                .map(|d| match &d.value {
                    Some(dimension::Value::DimValue(n)) => n.to_string(),
                    Some(dimension::Value::DimParam(p)) if !p.is_empty() => p.clone(),
                    _ => "?".into(),
                })
                .collect()
        });
        TensorInfo {
            name: v.name.clone(),
            elem_type: tensor.map_or_else(|| "?".into(), |t| elem_type_name(t.elem_type)),
            shape: shape.unwrap_or_default(),
        }
    }

    /// `f32 [1, 180]`.
    pub fn describe(&self) -> String {
        format!("{} [{}]", self.elem_type, self.shape.join(", "))
    }
}

/// What any ONNX model declares, for `coach model inspect`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSummary {
    /// The ONNX IR version.
    pub ir_version: i64,
    /// The default-domain opset, if imported.
    pub opset: Option<i64>,
    /// Producer name and version, e.g. `coach-rl 0.1.0`.
    pub producer: String,
    /// Graph inputs that are not initializers.
    pub inputs: Vec<TensorInfo>,
    /// Graph outputs.
    pub outputs: Vec<TensorInfo>,
    /// The op of every node, in graph order.
    pub ops: Vec<String>,
    /// Elements over all initializers.
    pub parameter_count: u64,
    /// The metadata entries, in file order.
    pub metadata: Vec<(String, String)>,
}

/// Describes a decoded model without judging whether a coach can use it.
pub fn summarize(proto: &pb::ModelProto) -> ModelSummary {
    let empty = pb::GraphProto::default();
    let graph = proto.graph.as_ref().unwrap_or(&empty);
    let initialized: Vec<&str> = graph.initializer.iter().map(|t| t.name.as_str()).collect();
    ModelSummary {
        ir_version: proto.ir_version,
        opset: proto.opset_import.iter().find(|o| o.domain.is_empty() || o.domain == "ai.onnx").map(|o| o.version),
        producer: format!("{} {}", proto.producer_name, proto.producer_version).trim().to_owned(),
        inputs: graph.input.iter().filter(|i| !initialized.contains(&i.name.as_str())).map(TensorInfo::of).collect(),
        outputs: graph.output.iter().map(TensorInfo::of).collect(),
        ops: graph.node.iter().map(|n| n.op_type.clone()).collect(),
        parameter_count: graph
            .initializer
            .iter()
            .map(|t| t.dims.iter().map(|&d| u64::try_from(d).unwrap_or(0)).product::<u64>())
            .sum(),
        metadata: proto.metadata_props.iter().map(|e| (e.key.clone(), e.value.clone())).collect(),
    }
}
