//! `coach model`: inspect, run and create ONNX policy models from the command line.
//!
//! - `coach model inspect PATH [--json]`: input/output shapes, ops in order, parameter count,
//!   metadata, and the model card (`PATH` with the extension `.json`) printed as-is if present.
//! - `coach model run PATH --obs FILE`: FILE (or `-` for standard input) is a JSON array of
//!   observation vectors; standard output gets a JSON array with one
//!   `{"outputs": [...], "formation": "GDA"}` per observation.
//! - `coach model random [--dims 180,128,128,27] [--mapping q|ddpg] [--seed S] -o PATH`: a seeded
//!   random network (ReLU hidden layers), the stand-in for trained models in tests and benchmarks.
//! - `coach model compile PATH -o OUT`: the ONNX network as coach-core's no_std model blob
//!   ([`coach_core::mlp`]), checked by opening it as the coach would and comparing its outputs
//!   with the ONNX network's on seeded random observations.
//!
//! Every failure returns an error naming the file and the problem; the caller exits with code 1.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use coach_core::mlp::Mlp;
use coach_core::observation::{FEATURE_LIMIT, OBS_DIM};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use serde_json::json;

use super::spec::{Mapping, MlpSpec, standard_activations};
use super::tract_policy::TractPolicy;
use super::{onnx, summary};

/// The `coach model` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ModelCommand {
    /// Describe an ONNX model: shapes, ops, parameters, metadata and its model card.
    Inspect {
        /// The ONNX file.
        path: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run a model on observations read from a JSON file.
    Run {
        /// The ONNX file.
        path: PathBuf,
        /// A JSON array of observation vectors (`-` reads standard input).
        #[arg(long)]
        obs: PathBuf,
    },
    /// Write a seeded random model.
    Random {
        /// Layer widths, input first; the input must be the observation width and the last the
        /// mapping's output count [default: 180,128,128,27 for q, 180,128,128,3 for ddpg].
        #[arg(long, value_delimiter = ',')]
        dims: Option<Vec<usize>>,
        /// Output mapping: `q` (27 Q-values) or `ddpg` (3 tanh outputs).
        #[arg(long, default_value = "q")]
        mapping: Mapping,
        /// Seed of the weight initialisation.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Where to write the ONNX file.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
    },
    /// Compile an ONNX model into coach-core's no_std model blob.
    Compile {
        /// The ONNX file (a chain of Gemm, Relu and Tanh, as `coach model random` and the
        /// trainers write).
        path: PathBuf,
        /// Where to write the blob.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
    },
}

/// Runs one `coach model` subcommand, writing its report to standard output.
pub fn run(command: &ModelCommand) -> Result<()> {
    match command {
        ModelCommand::Inspect { path, json } => inspect(path, *json),
        ModelCommand::Run { path, obs } => run_model(path, obs),
        ModelCommand::Random { dims, mapping, seed, output } => random(dims.as_deref(), *mapping, *seed, output),
        ModelCommand::Compile { path, output } => compile(path, output),
    }
}

fn card_path(path: &Path) -> PathBuf {
    path.with_extension("json")
}

/// Describes a compiled no_std blob (`coach model compile`'s output).
fn inspect_blob(path: &Path, as_json: bool) -> Result<()> {
    let mlp = crate::learned::OwnedMlp::load(path)?;
    let h = mlp.header();
    let dims: Vec<u32> = h.dims().to_vec();
    let parameters: u64 = dims.windows(2).map(|w| u64::from(w[0]) * u64::from(w[1]) + u64::from(w[1])).sum();
    let activations: Vec<String> = h.activations().iter().map(|a| format!("{a:?}")).collect();
    let mapping = format!("{:?}", h.mapping());
    let mut out = std::io::stdout().lock();
    if as_json {
        let value = json!({
            "path": path.display().to_string(),
            "format": "coach-core compiled MLP blob",
            "obs_version": h.obs_version(),
            "dims": dims,
            "activations": activations,
            "mapping": mapping,
            "parameter_count": parameters,
        });
        writeln!(out, "{value}")?;
        return Ok(());
    }
    let widths: Vec<String> = dims.iter().map(ToString::to_string).collect();
    writeln!(out, "{}: coach-core compiled MLP blob, observation version {}", path.display(), h.obs_version())?;
    writeln!(out, "  layers: {} ({})", widths.join("-"), activations.join(", "))?;
    writeln!(out, "  outputs: {mapping}")?;
    writeln!(out, "  parameters: {parameters}")?;
    Ok(())
}

fn inspect(path: &Path, as_json: bool) -> Result<()> {
    if path.extension().is_some_and(|e| e == "mlp") {
        return inspect_blob(path, as_json);
    }
    let proto = onnx::load_proto(path)?;
    let s = summary::summarize(&proto);
    let card_path = card_path(path);
    let card = if card_path != path && card_path.is_file() {
        Some(std::fs::read_to_string(&card_path).with_context(|| format!("cannot read {}", card_path.display()))?)
    } else {
        None
    };
    let mut out = std::io::stdout().lock();
    if as_json {
        let metadata: serde_json::Map<String, serde_json::Value> =
            s.metadata.iter().map(|(k, v)| (k.clone(), json!(v))).collect();
        let card = card.map(|text| serde_json::from_str::<serde_json::Value>(&text).unwrap_or(json!(text)));
        let value = json!({
            "path": path.display().to_string(),
            "ir_version": s.ir_version,
            "opset": s.opset,
            "producer": s.producer,
            "inputs": s.inputs,
            "outputs": s.outputs,
            "ops": s.ops,
            "parameter_count": s.parameter_count,
            "metadata": metadata,
            "card": card,
        });
        writeln!(out, "{value}")?;
        return Ok(());
    }
    let opset = s.opset.map_or_else(|| "none".to_owned(), |o| o.to_string());
    writeln!(out, "{}: ONNX ir_version {}, opset {opset}, producer {}", path.display(), s.ir_version, s.producer)?;
    for (label, list) in [("input", &s.inputs), ("output", &s.outputs)] {
        for t in list {
            writeln!(out, "  {label} {}: {}", t.name, t.describe())?;
        }
    }
    writeln!(out, "  ops ({}): {}", s.ops.len(), s.ops.join(" → "))?;
    writeln!(out, "  parameters: {}", s.parameter_count)?;
    for (k, v) in &s.metadata {
        writeln!(out, "  metadata {k} = {v}")?;
    }
    match card {
        Some(text) => writeln!(out, "model card {}:\n{}", card_path.display(), text.trim_end())?,
        None => writeln!(out, "  no model card ({} does not exist)", card_path.display())?,
    }
    Ok(())
}

fn read_observations(obs: &Path) -> Result<Vec<Vec<f32>>> {
    let text = if obs == Path::new("-") {
        let mut text = String::new();
        std::io::stdin().read_to_string(&mut text).context("cannot read observations from standard input")?;
        text
    } else {
        std::fs::read_to_string(obs).with_context(|| format!("cannot read {}", obs.display()))?
    };
    let observations: Vec<Vec<f32>> = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a JSON array of observation vectors (arrays of numbers)", obs.display()))?;
    if let Some((i, o)) = observations.iter().enumerate().find(|(_, o)| o.len() != OBS_DIM) {
        bail!("{}: observation {i} has {} values, the model expects {OBS_DIM}", obs.display(), o.len());
    }
    Ok(observations)
}

/// One line of `coach model run`'s answer.
#[derive(Serialize)]
struct RunResult {
    outputs: Vec<f32>,
    formation: String,
}

fn run_model(path: &Path, obs: &Path) -> Result<()> {
    let mut policy = TractPolicy::load(path)?;
    let observations = read_observations(obs)?;
    let mut results = Vec::with_capacity(observations.len());
    for (i, o) in observations.iter().enumerate() {
        let (formation, outputs) = policy.formation(o).with_context(|| format!("observation {i}"))?;
        results.push(RunResult { outputs, formation: formation.to_string() });
    }
    writeln!(std::io::stdout().lock(), "{}", serde_json::to_string(&results)?)?;
    Ok(())
}

fn random(dims: Option<&[usize]>, mapping: Mapping, seed: u64, output: &Path) -> Result<()> {
    let default = [OBS_DIM, 128, 128, mapping.output_count()];
    let dims = dims.unwrap_or(&default);
    if dims.first() != Some(&OBS_DIM) {
        bail!("--dims must start with the observation width {OBS_DIM}, not {:?}", dims.first().unwrap_or(&0));
    }
    let layers = dims.len().saturating_sub(1);
    let spec = MlpSpec::random(dims, &standard_activations(layers, mapping), mapping, seed)
        .with_context(|| format!("--dims {dims:?} with --mapping {mapping}"))?;
    let seed_text = seed.to_string();
    onnx::export(&spec, output, &[("coach.kind", "random"), ("coach.seed", &seed_text)])?;
    let widths: Vec<String> = dims.iter().map(ToString::to_string).collect();
    println!(
        "wrote {}: random {} network {}, seed {seed}, {} parameters",
        output.display(),
        mapping,
        widths.join("-"),
        spec.parameter_count()
    );
    Ok(())
}

/// Observations `compile` checks the blob on.
const COMPILE_PROBES: u64 = 32;
/// Largest difference allowed between the blob's and the ONNX network's outputs, relative to
/// max(1, |output|): Q-values run into the hundreds, where f32 summation order alone moves the
/// fourth decimal.
const COMPILE_TOLERANCE: f32 = 1e-4;

fn compile(path: &Path, output: &Path) -> Result<()> {
    let spec = onnx::read_spec(path)?;
    let blob = spec.to_blob().with_context(|| path.display().to_string())?;
    let mut buffer = vec![0.0; spec.parameter_count()];
    let mlp = Mlp::open(&blob, &mut buffer).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let mut rng = Pcg64Mcg::seed_from_u64(0);
    let mut worst = 0.0f32;
    let mut got = vec![0.0; spec.output_dim()];
    for _ in 0..COMPILE_PROBES {
        let obs: Vec<f32> = (0..OBS_DIM).map(|_| rng.random_range(-FEATURE_LIMIT..=FEATURE_LIMIT)).collect();
        mlp.forward(&obs, &mut got).map_err(|e| anyhow!("{}: the compiled blob does not run: {e}", path.display()))?;
        let diff =
            spec.forward(&obs).iter().zip(&got).map(|(a, b)| (a - b).abs() / a.abs().max(1.0)).fold(0.0, f32::max);
        worst = if diff.is_nan() { f32::INFINITY } else { worst.max(diff) };
    }
    if worst > COMPILE_TOLERANCE {
        bail!(
            "{}: the compiled blob's outputs differ from the ONNX network's by {worst} relative (limit {COMPILE_TOLERANCE})",
            path.display()
        );
    }
    std::fs::write(output, &blob).with_context(|| format!("cannot write {}", output.display()))?;
    println!(
        "wrote {}: {} bytes, {} network {:?}, outputs within {worst:.1e} (relative) of the ONNX network on {COMPILE_PROBES} observations",
        output.display(),
        blob.len(),
        spec.mapping,
        spec.dims()
    );
    Ok(())
}
