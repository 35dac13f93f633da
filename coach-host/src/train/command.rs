//! `coach train ddqn|ddpg`: runs a trainer with a progress bar, exports the learned network to
//! ONNX and writes its model card.
//!
//! The configuration is the algorithm's defaults (the paper's), then `--config FILE` (JSON with
//! any subset of the fields), then the command-line flags, which win.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use coach_core::formation::{DDPG_ATTACKER_BELOW, DDPG_DEFENDER_BELOW};
use coach_core::observation::{FRAME_LAYOUT, OBS_DIM, OBS_VERSION, STACK_CAPACITY, STACK_FRAMES, STACK_INTERVAL};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::json;

use super::ddpg::{self, DdpgConfig};
use super::ddqn::{self, DdqnConfig, TrainSummary};
use super::run::{GitState, RunPaths, git_state, stop_flag, write_json_atomically};
use crate::model::onnx;
use crate::model::spec::{Mapping, MlpSpec};

/// The algorithm to train.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// Double DQN over the 27 formations.
    Ddqn,
    /// DDPG with three tanh outputs, one per robot.
    Ddpg,
}

/// Arguments of `coach train`.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Which learner.
    #[arg(value_enum)]
    pub algorithm: Algorithm,
    /// Episodes to train (overrides the config).
    #[arg(long)]
    pub episodes: Option<u32>,
    /// Seed (overrides the config).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where the ONNX model goes; the card, log and checkpoint go beside it.
    #[arg(long, default_value = "out/model.onnx")]
    pub out: PathBuf,
    /// A JSON file with any of the algorithm's config fields.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Resume from a checkpoint (the path given as the run's `NAME.ckpt`).
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Length of each half in seconds (overrides the config's environment).
    #[arg(long)]
    pub half_secs: Option<f32>,
    /// Environments stepped in parallel (overrides the config).
    #[arg(long)]
    pub envs: Option<usize>,
}

fn load_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T> {
    match path {
        None => Ok(T::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| format!("reading the config {}", p.display()))?;
            serde_json::from_str(&text).with_context(|| format!("{} is not a valid training config", p.display()))
        }
    }
}

fn progress(episodes: u32) -> Result<ProgressBar> {
    let bar = ProgressBar::new(u64::from(episodes));
    bar.set_style(ProgressStyle::with_template("{bar:30} {pos}/{len} episodes {elapsed}/{duration} | {msg}")?);
    Ok(bar)
}

fn network_shape(spec: &MlpSpec) -> Vec<usize> {
    let mut dims: Vec<usize> = spec.layers.iter().map(|l| l.in_dim).collect();
    dims.extend(spec.layers.last().map(|l| l.out_dim));
    dims
}

fn mapping_description(mapping: Mapping) -> serde_json::Value {
    match mapping {
        Mapping::QValues => json!({
            "kind": "q_values",
            "outputs": 27,
            "rule": "argmax; action index = 9·role(robot 0) + 3·role(robot 1) + role(robot 2), role 0 attacker, 1 defender, 2 goalkeeper",
        }),
        Mapping::Ddpg => json!({
            "kind": "ddpg",
            "outputs": 3,
            "rule": format!("one tanh output per robot: < {DDPG_ATTACKER_BELOW} attacker, < {DDPG_DEFENDER_BELOW} defender, else goalkeeper"),
        }),
    }
}

/// Writes the model card for `spec`, trained as `run` says.
fn write_card<C: Serialize>(run: &Run<'_, C>, summary: &TrainSummary, spec: &MlpSpec) -> Result<()> {
    let Run { paths, algorithm, config, seed, decision_frames, .. } = *run;
    let commit = run.commit.as_ref().map(|g| g.commit.as_str());
    let dirty = run.commit.as_ref().map(|g| g.dirty);
    let card = json!({
        "name": paths.model.file_stem().map(|s| s.to_string_lossy().to_string()),
        "algorithm": algorithm,
        "observation": {
            "version": OBS_VERSION,
            "dim": OBS_DIM,
            "stack_frames": STACK_FRAMES,
            "stack_interval": STACK_INTERVAL,
            "stack_capacity": STACK_CAPACITY,
            "frame_layout": FRAME_LAYOUT.to_vec(),
            "order": "oldest frame first",
        },
        "decision_interval_frames": decision_frames,
        "action_mapping": mapping_description(spec.mapping),
        "network": { "dims": network_shape(spec), "parameters": spec.parameter_count() },
        "training": {
            "command": std::env::args().collect::<Vec<_>>().join(" "),
            "config": config,
            "seed": seed,
            "git_commit": commit,
            "git_dirty": dirty,
            "episodes": summary.episodes,
            "decisions": summary.total_steps,
            "gradient_steps": summary.gradient_steps,
            "wall_seconds": summary.wall_seconds,
            "decisions_per_sec": summary.decisions_per_sec,
            "gradient_steps_per_sec": summary.gradient_steps_per_sec,
            "log": paths.log.file_name().map(|s| s.to_string_lossy().to_string()),
            "selected_episode": summary.selected_episode,
            "trials": summary.trials,
        },
        "evaluation": serde_json::Value::Null,
    });
    Ok(write_json_atomically(&paths.card, &card)?)
}

struct Run<'a, C> {
    paths: &'a RunPaths,
    algorithm: &'a str,
    config: &'a C,
    seed: u64,
    commit: Option<GitState>,
    decision_frames: u32,
}

fn finish<C: Serialize>(run: &Run<'_, C>, summary: TrainSummary) -> Result<()> {
    let Run { paths, algorithm, .. } = *run;
    let spec = summary.spec.clone().context("the trainer returned no network")?;
    if let Some(dir) = paths.model.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let obs_version = OBS_VERSION.to_string();
    onnx::export(&spec, &paths.model, &[("coach.algorithm", algorithm), ("coach.obs_version_note", &obs_version)])?;
    write_card(run, &summary, &spec)?;
    println!(
        "{algorithm}: {} episodes, {} decisions ({:.0}/s), {} gradient steps ({:.0}/s) in {:.0} s{}",
        summary.episodes,
        summary.total_steps,
        summary.decisions_per_sec,
        summary.gradient_steps,
        summary.gradient_steps_per_sec,
        summary.wall_seconds,
        if summary.interrupted { " (interrupted: checkpoint saved, resume with --resume)" } else { "" }
    );
    if let Some(episode) = summary.selected_episode {
        println!("shipped the network of the best trial, at episode {episode} of {}", summary.episodes);
    }
    println!("model {}  card {}  log {}", paths.model.display(), paths.card.display(), paths.log.display());
    Ok(())
}

/// Runs `coach train`.
pub fn run(args: &TrainArgs) -> Result<()> {
    let paths = RunPaths::for_model(&args.out);
    let stop = stop_flag();
    let started = Instant::now();
    // The checkout's HEAD and whether it had uncommitted changes, read before training so that
    // later commits do not leak in. It is the checkout's, not necessarily the binary's.
    let commit = git_state();
    match args.algorithm {
        Algorithm::Ddqn => {
            let mut config: DdqnConfig = load_config(args.config.as_deref())?;
            config.episodes = args.episodes.unwrap_or(config.episodes);
            config.seed = args.seed.unwrap_or(config.seed);
            config.envs = args.envs.unwrap_or(config.envs);
            config.env.half_secs = args.half_secs.unwrap_or(config.env.half_secs);
            let bar = progress(config.episodes)?;
            let summary = ddqn::train(&config, &paths, args.resume.as_deref(), &stop, &bar)?;
            bar.finish();
            let run = Run {
                paths: &paths,
                algorithm: "ddqn",
                config: &config,
                seed: config.seed,
                commit,
                decision_frames: config.env.decision_frames,
            };
            finish(&run, summary)?;
        }
        Algorithm::Ddpg => {
            let mut config: DdpgConfig = load_config(args.config.as_deref())?;
            config.episodes = args.episodes.unwrap_or(config.episodes);
            config.seed = args.seed.unwrap_or(config.seed);
            config.envs = args.envs.unwrap_or(config.envs);
            config.env.half_secs = args.half_secs.unwrap_or(config.env.half_secs);
            let bar = progress(config.episodes)?;
            let summary = ddpg::train(&config, &paths, args.resume.as_deref(), &stop, &bar)?;
            bar.finish();
            let run = Run {
                paths: &paths,
                algorithm: "ddpg",
                config: &config,
                seed: config.seed,
                commit,
                decision_frames: config.env.decision_frames,
            };
            finish(&run, summary)?;
        }
    }
    tracing::info!("training took {:.0} s", started.elapsed().as_secs_f64());
    Ok(())
}
