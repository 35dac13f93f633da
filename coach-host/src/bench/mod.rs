//! `coach bench tick` and `coach bench infer`: the coach tick and inference alone, measured on
//! recorded match play.
//!
//! - `coach bench tick [--model PATH] [--frames N] [--json]` records N frames (default 100 000)
//!   of simulated matches ([`record()`]) and replays them, each frame as `coach run` handles it
//!   (the vision hold and [`World::from_raw`](coach_core::world::World::from_raw), the coach
//!   loop's tick, the radio
//!   frame's encoding), twice: on the deployed path, the [`Team`] `coach run` plays (coach-core's
//!   coach loop over the compiled blob, checked once when loaded), and on the tract path,
//!   `Coach<TractPolicy>`. It reports each path's per-tick latency (p50, p99, max; decision
//!   ticks, one every 60 frames, included), heap allocations per tick, and inference
//!   alone per backend (mean of [`INFER_CALLS`] calls on recorded observations). `--json` prints
//!   one object: `tick_p50_us`, `tick_p99_us`, `tick_max_us` and `allocs_per_tick` for the deployed
//!   path, `tract_infer_us`, `mlp_infer_us`, then the tract path's `tract_tick_p50_us`,
//!   `tract_tick_p99_us`, `tract_tick_max_us` and `tract_allocs_per_tick`.
//! - `coach bench infer [--model PATH] [--json]` prints the inference figures only
//!   (`{"tract_infer_us", "mlp_infer_us"}`).
//!
//! The deployed path and the no_std MLP are timed before the first tract call of the process:
//! tract's AVX kernels return with the upper halves of the vector registers in use, and after
//! that the MLP's SSE code ran about 3× slower on this machine (AMD EPYC, Zen 5: 9.3 µs a decision
//! instead of 3.0, back to 3.0 after a `vzeroupper`). No deployed path runs tract (`coach run`,
//! `play`, `eval` and training load models into [`OwnedMlp`]), so the figures are the deployed
//! ones. [`tick`] therefore times the deployed ticks, then the MLP alone, then the tract ticks,
//! then tract alone.
//!
//! The model is `--model`, else `models/ddpg.onnx` if it exists, else a seeded random
//! 180-128-128-27 Q-network made in memory ([`model::BenchModel::choose`]); the text report says
//! which, and with `--json` it goes to standard error. Allocations are counted by the `coach`
//! binary's [`alloc::CountingAllocator`]; without it they are reported as `null`.
//!
//! | module | what it is |
//! |---|---|
//! | [`alloc`] | the counting global allocator |
//! | [`record`](mod@record) | recorded frames and observations of simulated matches |
//! | [`model`] | one network as a coach-core blob and as a tract model |
//! | [`measure`] | timing ticks and inference |

pub mod alloc;
pub mod measure;
pub mod model;
pub mod record;

use std::path::PathBuf;

use anyhow::Result;
use coach_core::coach::{Coach, CoachConfig};
use coach_core::observation::Observation;
use coach_core::skills::TeamSkills;
use serde::Serialize;

use measure::{TickStats, measure_inference, measure_ticks};
use model::BenchModel;

use crate::learned::OwnedMlp;
use crate::team::{Team, TeamPolicy};
use record::{RecordConfig, RecordedPlay, record};

/// Calls timed per backend for the inference figures.
pub const INFER_CALLS: usize = 50_000;
/// Frames recorded for `coach bench infer`.
pub const INFER_FRAMES: usize = 24_000;
/// Most distinct observations the inference figures cycle through.
pub const INFER_OBSERVATIONS: usize = 4_000;

/// Arguments of `coach bench tick`.
#[derive(Debug, clap::Args)]
pub struct TickArgs {
    /// ONNX model to run [default: models/ddpg.onnx if it exists, else a seeded random
    /// 180-128-128-27 Q-network].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Frames of recorded match play to tick over.
    #[arg(long, default_value_t = 100_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `coach bench infer`.
#[derive(Debug, clap::Args)]
pub struct InferArgs {
    /// ONNX model to run [default: models/ddpg.onnx if it exists, else a seeded random
    /// 180-128-128-27 Q-network].
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Inference alone, mean microseconds a call.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct InferReport {
    /// [`crate::model::TractPolicy`].
    pub tract_infer_us: f64,
    /// coach-core's no_std [`coach_core::mlp::Mlp`].
    pub mlp_infer_us: f64,
}

/// Everything `coach bench tick` measures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickReport {
    /// The deployed path: `Team` over the compiled blob (coach-core's coach loop and MLP).
    pub mlp: TickStats,
    /// The tract path, `Coach<TractPolicy>`.
    pub tract: TickStats,
    /// Inference alone.
    pub infer: InferReport,
}

impl TickReport {
    /// The `--json` object.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "tick_p50_us": self.mlp.p50_us,
            "tick_p99_us": self.mlp.p99_us,
            "tick_max_us": self.mlp.max_us,
            "allocs_per_tick": self.mlp.allocs_per_tick,
            "tract_infer_us": self.infer.tract_infer_us,
            "mlp_infer_us": self.infer.mlp_infer_us,
            "tract_tick_p50_us": self.tract.p50_us,
            "tract_tick_p99_us": self.tract.p99_us,
            "tract_tick_max_us": self.tract.max_us,
            "tract_allocs_per_tick": self.tract.allocs_per_tick,
        })
    }
}

/// Why a benchmark could not measure.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The model would not load or compile.
    #[error("{0}")]
    Model(crate::model::ModelError),
    /// A policy failed on a recorded observation.
    #[error("{backend} failed on a recorded observation: {cause}")]
    Inference {
        /// `the no_std MLP` or `tract`.
        backend: &'static str,
        /// coach-core's reason.
        cause: coach_core::policy::PolicyError,
    },
}

impl From<crate::model::ModelError> for BenchError {
    fn from(e: crate::model::ModelError) -> BenchError {
        BenchError::Model(e)
    }
}

/// Times inference alone on both backends over observations of `recording`, the MLP first.
pub fn infer(model: &BenchModel, recording: &RecordedPlay) -> Result<InferReport, BenchError> {
    let observations = infer_observations(recording);
    let mlp_infer_us = infer_mlp(model, &observations)?;
    Ok(InferReport { tract_infer_us: infer_tract(model, &observations)?, mlp_infer_us })
}

/// Times the deployed tick and the MLP alone, then the tract tick and tract alone, over
/// `recording` (in that order: see the module doc).
pub fn tick(model: &BenchModel, recording: &RecordedPlay) -> Result<TickReport, BenchError> {
    let observations = infer_observations(recording);
    let policy = OwnedMlp::from_blob(model.blob(), model.origin())?;
    let mut team = Team::new(model.description().to_string(), TeamPolicy::Learned(policy));
    let mlp = measure_ticks(&mut team, recording);
    let mlp_infer_us = infer_mlp(model, &observations)?;
    let mut coach = Coach::new(model.tract()?, TeamSkills::default(), CoachConfig::default());
    let tract = measure_ticks(&mut coach, recording);
    let infer = InferReport { tract_infer_us: infer_tract(model, &observations)?, mlp_infer_us };
    Ok(TickReport { mlp, tract, infer })
}

fn infer_observations(recording: &RecordedPlay) -> Vec<Observation> {
    recording.observations(recording.len().div_ceil(INFER_OBSERVATIONS).max(1))
}

fn infer_mlp(model: &BenchModel, observations: &[Observation]) -> Result<f64, BenchError> {
    let mut buffer = model.weight_buffer();
    let mut mlp = model.mlp(&mut buffer)?;
    measure_inference(&mut mlp, observations, INFER_CALLS)
        .map_err(|cause| BenchError::Inference { backend: "the no_std MLP", cause })
}

fn infer_tract(model: &BenchModel, observations: &[Observation]) -> Result<f64, BenchError> {
    measure_inference(&mut model.tract()?, observations, INFER_CALLS)
        .map_err(|cause| BenchError::Inference { backend: "tract", cause })
}

fn allocs_text(allocs: Option<f64>) -> String {
    allocs.map_or_else(|| "allocations not counted".into(), |a| format!("{a} heap allocations a tick"))
}

fn tick_line(path: &str, s: &TickStats) -> String {
    format!(
        "  {path}: p50 {:.2} µs, p99 {:.2} µs, max {:.1} µs, mean {:.2} µs (slowest decision tick {:.1} µs); {}",
        s.p50_us,
        s.p99_us,
        s.max_us,
        s.mean_us,
        s.decision_max_us,
        allocs_text(s.allocs_per_tick)
    )
}

fn infer_line(r: &InferReport) -> String {
    format!(
        "  inference alone, mean of {INFER_CALLS} calls on recorded observations: no_std MLP {:.2} µs, tract {:.2} µs",
        r.mlp_infer_us, r.tract_infer_us
    )
}

fn recording_text(r: &RecordedPlay) -> String {
    let seeds = r.tracks().iter().map(|t| t.seed).collect::<std::collections::BTreeSet<_>>().len();
    format!(
        "{} frames of {} v {} ({} match{}, both teams' views, {} tracks)",
        r.len(),
        record::TEAMS[0],
        record::TEAMS[1],
        seeds,
        if seeds == 1 { "" } else { "es" },
        r.tracks().len()
    )
}

/// `coach bench tick`.
pub fn run_tick(args: &TickArgs) -> Result<()> {
    let model = BenchModel::choose(args.model.as_deref())?;
    let frames = usize::try_from(args.frames)?;
    let recording = record(&RecordConfig::frames(frames));
    let report = tick(&model, &recording)?;
    if args.json {
        eprintln!("bench tick: model {}; {}", model.description(), recording_text(&recording));
        println!("{}", report.json());
        return Ok(());
    }
    println!("bench tick: model {}", model.description());
    println!("  ticking over {}; {} decision ticks", recording_text(&recording), report.mlp.decisions);
    println!("{}", tick_line("deployed path, Team (no_std MLP) ", &report.mlp));
    println!("{}", tick_line("tract path, Coach<TractPolicy>  ", &report.tract));
    println!("{}", infer_line(&report.infer));
    Ok(())
}

/// `coach bench infer`.
pub fn run_infer(args: &InferArgs) -> Result<()> {
    let model = BenchModel::choose(args.model.as_deref())?;
    let report = infer(&model, &record(&RecordConfig::frames(INFER_FRAMES)))?;
    if args.json {
        eprintln!("bench infer: model {}", model.description());
        println!("{}", serde_json::to_value(report)?);
    } else {
        println!("bench infer: model {}", model.description());
        println!("{}", infer_line(&report));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_json_report_has_the_documented_keys() {
        let recording = record(&RecordConfig { frames: 300, seed: 0, half_secs: 2.0 });
        let report = tick(&BenchModel::random(crate::model::spec::Mapping::QValues, 0).unwrap(), &recording).unwrap();
        let json = report.json();
        let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
        for key in ["tick_p50_us", "tick_p99_us", "tick_max_us", "allocs_per_tick", "tract_infer_us", "mlp_infer_us"] {
            assert!(keys.contains(&key), "{key} missing from {json}");
        }
        assert!(keys.iter().all(|k| k.starts_with("tick_")
            || k.starts_with("tract_")
            || *k == "allocs_per_tick"
            || *k == "mlp_infer_us"));
        assert!(json["tick_p99_us"].as_f64().unwrap() > 0.0);
        assert!(json["allocs_per_tick"].is_null(), "not counted in unit tests");
    }
}
