//! What both trainers share: the opponents drawn each episode, the per-episode JSONL log, the
//! Ctrl-C flag, checkpoint files, and the model card written beside an exported model.

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::de::DeserializeOwned;

use super::error::{Result, TrainError};
use coach_core::formation::FORMATION_COUNT;
use coach_core::reward::RewardTerms;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use crate::team::TeamSpec;

/// One line of the training log: one episode.
#[derive(Clone, Debug, Serialize)]
pub struct EpisodeLog {
    /// Episode number, from 0.
    pub episode: u32,
    /// The opponent of the episode.
    pub opponent: String,
    /// The match seed of the episode.
    pub seed: u64,
    /// Sum of the rewards.
    pub episode_return: f32,
    /// The episode's rewards summed term by term (their total is `episode_return`).
    pub reward_terms: RewardTerms,
    /// Goals the learner scored.
    pub goals_for: u32,
    /// Goals the learner conceded.
    pub goals_against: u32,
    /// Penalties called against the learner.
    pub penalties: u32,
    /// Mean loss of the gradient steps since the last log line (critic loss for DDPG).
    pub loss: f32,
    /// Mean actor loss since the last log line (DDPG only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actor_loss: Option<f32>,
    /// Mean loss of the second critic since the last log line (DDPG with `twin_critics` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second_critic_loss: Option<f32>,
    /// Mean value the learner gave the sampled transitions' actions over those gradient steps:
    /// Q(s, a) of the online Q-network (DDQN), or of the critic (DDPG).
    pub value_mean: f32,
    /// Mean TD target `r + γ·V(s')` over those gradient steps.
    pub td_target_mean: f32,
    /// Exploration: ε for DDQN, the noise scale σ for DDPG.
    pub exploration: f32,
    /// Decisions taken in the episode, by formation index (0 = AAA … 26 = GGG).
    pub formation_counts: [u32; FORMATION_COUNT],
    /// Environment decisions so far, all environments.
    pub total_steps: u64,
    /// Gradient steps so far.
    pub gradient_steps: u64,
    /// Seconds since the run (or its resumption) started.
    pub wall_seconds: f64,
}

/// Appends one JSON object per episode to a log file, flushed after each line.
pub struct EpisodeLogger {
    file: BufWriter<File>,
    path: PathBuf,
}

impl EpisodeLogger {
    /// Opens `path`: a resumed run (`append`) continues its log, a new run starts it afresh.
    pub fn open(path: &Path, append: bool) -> Result<EpisodeLogger> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|cause| TrainError::Io {
                what: "creating",
                path: dir.into(),
                cause,
            })?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(append)
            .write(true)
            .truncate(!append)
            .open(path)
            .map_err(|cause| TrainError::Io { what: "opening the training log", path: path.into(), cause })?;
        Ok(EpisodeLogger { file: BufWriter::new(file), path: path.into() })
    }

    /// Writes and flushes one line.
    pub fn write(&mut self, entry: &EpisodeLog) -> Result<()> {
        let what = "writing the training log";
        serde_json::to_writer(&mut self.file, entry).map_err(|cause| TrainError::Json {
            what,
            path: self.path.clone(),
            cause,
        })?;
        self.file.write_all(b"\n").and_then(|()| self.file.flush()).map_err(|cause| TrainError::Io {
            what,
            path: self.path.clone(),
            cause,
        })
    }
}

/// The opponents a learner meets, one drawn at random each episode.
#[derive(Clone, Debug)]
pub struct Opponents(pub Vec<TeamSpec>);

impl Opponents {
    /// Parses team names (`balanced`, `offensive`, ...).
    pub fn parse(names: &[String]) -> Result<Opponents> {
        if names.is_empty() {
            return Err(TrainError::Config("training needs at least one opponent".into()));
        }
        let specs = names.iter().map(|n| n.parse::<TeamSpec>().map_err(TrainError::Opponent)).collect::<Result<_>>()?;
        Ok(Opponents(specs))
    }

    /// One opponent, drawn uniformly.
    pub fn draw(&self, rng: &mut Pcg64Mcg) -> TeamSpec {
        self.0[rng.random_range(0..self.0.len())].clone()
    }
}

/// The generator of the round of episodes starting at `episode`: match seeds, opponents,
/// exploration and replay sampling all draw from it.
pub fn round_rng(seed: u64, episode: u32) -> Pcg64Mcg {
    use rand::SeedableRng;
    Pcg64Mcg::seed_from_u64(seed ^ u64::from(episode).wrapping_mul(0x9e37_79b9_7f4a_7c15))
}

/// The paper's three training opponents.
pub fn paper_opponents() -> Vec<String> {
    ["balanced", "offensive", "heavily-offensive"].map(String::from).to_vec()
}

/// A flag set by Ctrl-C (and SIGTERM): the trainer checks it between episodes, saves a
/// checkpoint and stops.
pub fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let handler_flag = flag.clone();
    if let Err(e) = ctrlc::set_handler(move || handler_flag.store(true, Ordering::SeqCst)) {
        tracing::warn!("Ctrl-C will not save a checkpoint: {e}");
    }
    flag
}

/// The files a training run writes.
#[derive(Clone, Debug)]
pub struct RunPaths {
    /// The exported ONNX model.
    pub model: PathBuf,
    /// The model card beside it.
    pub card: PathBuf,
    /// The per-episode log.
    pub log: PathBuf,
    /// The checkpoint (two files: `.safetensors` and `.json`).
    pub checkpoint: PathBuf,
}

impl RunPaths {
    /// Paths derived from the model path `models/NAME.onnx`: `models/NAME.json` (card),
    /// `NAME.train.jsonl` and `NAME.ckpt` beside it.
    pub fn for_model(model: &Path) -> RunPaths {
        let with = |ext: &str| model.with_extension(ext);
        RunPaths { model: model.to_path_buf(), card: with("json"), log: with("train.jsonl"), checkpoint: with("ckpt") }
    }
}

/// The checkout a run was started in: its HEAD commit, and whether tracked files differed from
/// it (then the commit alone does not reproduce the run).
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct GitState {
    /// `git rev-parse HEAD`.
    pub commit: String,
    /// Whether `git status --porcelain --untracked-files=no` listed any change.
    pub dirty: bool,
}

/// The state of the git checkout in the current directory, if it is one.
pub fn git_state() -> Option<GitState> {
    let git = |args: &[&str]| {
        let out = std::process::Command::new("git").args(args).output().ok()?;
        out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
    };
    let commit = git(&["rev-parse", "HEAD"])?;
    let dirty = !git(&["status", "--porcelain", "--untracked-files=no"])?.is_empty();
    Some(GitState { commit, dirty })
}

/// Writes `value` as pretty JSON to `path`, through a temporary file so a crash never leaves a
/// half-written file behind.
pub fn write_json_atomically(path: &Path, value: &serde_json::Value) -> Result<()> {
    let tmp = path.with_extension("json.tmp");
    let text = serde_json::to_string_pretty(value).map_err(|cause| TrainError::Json {
        what: "writing",
        path: path.into(),
        cause,
    })?;
    std::fs::write(&tmp, text + "\n").map_err(|cause| TrainError::Io { what: "writing", path: tmp.clone(), cause })?;
    std::fs::rename(&tmp, path).map_err(|cause| TrainError::Io { what: "writing", path: path.into(), cause })
}

/// Writes a checkpoint: its tensors (`PATH.ckpt.safetensors`), then its state (`PATH.ckpt.json`).
pub fn write_checkpoint<S: Serialize>(
    path: &Path,
    tensors: &std::collections::HashMap<String, candle_core::Tensor>,
    state: &S,
) -> Result<()> {
    let weights = path.with_extension("ckpt.safetensors");
    candle_core::safetensors::save(tensors, &weights).map_err(|cause| TrainError::Weights {
        what: "writing the checkpoint weights",
        path: weights,
        cause: Box::new(cause),
    })?;
    let json = path.with_extension("ckpt.json");
    let value = serde_json::to_value(state).map_err(|cause| TrainError::Json {
        what: "writing the checkpoint",
        path: json.clone(),
        cause,
    })?;
    write_json_atomically(&json, &value)
}

/// A checkpoint's state (`PATH.ckpt.json`) written by the trainer of `algorithm`.
pub fn read_checkpoint_state<S: DeserializeOwned>(
    path: &Path,
    algorithm: &'static str,
    found_algorithm: impl Fn(&S) -> &str,
) -> Result<S> {
    let json = path.with_extension("ckpt.json");
    let text = std::fs::read_to_string(&json).map_err(|cause| TrainError::Io {
        what: "reading the checkpoint",
        path: json.clone(),
        cause,
    })?;
    let state: S =
        serde_json::from_str(&text).map_err(|cause| TrainError::NotACheckpoint { path: json.clone(), cause })?;
    let found = found_algorithm(&state);
    if found != algorithm {
        return Err(TrainError::WrongAlgorithm { path: json, found: found.to_string(), expected: algorithm });
    }
    Ok(state)
}

/// A checkpoint's tensors (`PATH.ckpt.safetensors`).
pub fn read_checkpoint_tensors(path: &Path) -> Result<std::collections::HashMap<String, candle_core::Tensor>> {
    let weights = path.with_extension("ckpt.safetensors");
    candle_core::safetensors::load(&weights, &candle_core::Device::Cpu).map_err(|cause| TrainError::Weights {
        what: "reading the checkpoint weights",
        path: weights,
        cause: Box::new(cause),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression (hardening issue): a model card's `git_commit` was the checkout's HEAD with no
    /// word of uncommitted changes, and the code claimed it was the commit the trainer was built
    /// from. The state now carries the dirty flag, read the same way `git status` does.
    #[test]
    fn the_checkout_state_is_read_with_its_dirty_flag() {
        let Some(state) = git_state() else {
            eprintln!("not a git checkout here: nothing to compare");
            return;
        };
        assert_eq!(state.commit.len(), 40, "{state:?}");
        assert!(state.commit.chars().all(|c| c.is_ascii_hexdigit()), "{state:?}");
        let porcelain = std::process::Command::new("git")
            .args(["status", "--porcelain", "--untracked-files=no"])
            .output()
            .expect("git runs where git_state did");
        assert_eq!(state.dirty, !porcelain.stdout.is_empty());
    }
}
