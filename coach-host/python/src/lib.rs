//! `coach_rl._native`: coach-host's training environment for Python. The Python package
//! (`python/coach_rl`) wraps these classes in gymnasium and PettingZoo environments; nothing here
//! decides anything: every step is coach-host's [`CoachEnv`], [`SelfPlayEnv`], and coach-core's
//! coach loop, the code the Rust trainers and `coach run` use.
//!
//! Promises: no input from Python panics (a bad opponent, action, seed or buffer raises
//! `ValueError`); a seed gives the same trajectory as the Rust environment with that seed and
//! those actions, bit for bit; vector stepping runs with the GIL released on the environment's
//! own thread pool and writes into the caller's arrays.
//!
//! [`CoachEnv`]: coach_host::train::env::CoachEnv
//! [`SelfPlayEnv`]: coach_host::train::self_play::SelfPlayEnv

use coach_core::formation::{FORMATION_COUNT, Formation};
use coach_core::observation::OBS_DIM;
use coach_core::reward::RewardTerms;
use coach_host::sim::dropout::Dropout;
use coach_host::team::TeamSpec;
use coach_host::train::env::{EnvConfig, EpisodeLength, StepInfo};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod env;
mod render;
mod self_play;
mod vector;

/// Seed of episode `k` of an environment reset with `base`: the base itself, then steps of an
/// odd stride, so colours alternate and the episodes of neighbouring vector slots never meet.
pub const EPISODE_SEED_STRIDE: u64 = (1 << 32) + 1;

/// The seed of episode `k` after a reset with `base`.
pub fn episode_seed(base: u64, k: u64) -> u64 {
    base.wrapping_add(k.wrapping_mul(EPISODE_SEED_STRIDE))
}

/// Where an environment is in its sequence of episode seeds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EpisodeSeeds {
    base: u64,
    episodes: u64,
}

impl EpisodeSeeds {
    /// The seed of the episode a reset starts: a given seed starts the sequence over from it,
    /// `None` takes the next one.
    pub fn next(&mut self, seed: Option<u64>) -> u64 {
        if let Some(seed) = seed {
            *self = EpisodeSeeds { base: seed, episodes: 0 };
        }
        let seed = episode_seed(self.base, self.episodes);
        self.episodes += 1;
        seed
    }
}

/// How the learner's action is given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActionKind {
    /// A formation index, 0..27.
    Discrete,
    /// Three values in [−1, 1], one per robot, through coach-core's DDPG mapping.
    Continuous,
}

impl ActionKind {
    fn parse(text: &str) -> PyResult<ActionKind> {
        match text {
            "discrete" => Ok(ActionKind::Discrete),
            "continuous" => Ok(ActionKind::Continuous),
            _ => Err(PyValueError::new_err(format!("action must be 'discrete' or 'continuous', not {text:?}"))),
        }
    }

    /// The formation one Python action names: an int, or an array of 3 float32.
    pub fn formation(self, action: &Bound<'_, PyAny>) -> PyResult<Formation> {
        match self {
            ActionKind::Discrete => discrete_formation(action.extract::<i64>()?),
            ActionKind::Continuous => {
                let values: numpy::PyReadonlyArray1<'_, f32> = action.extract()?;
                continuous_formation(values.as_slice()?)
            }
        }
    }
}

/// The formation a discrete action names.
pub fn discrete_formation(action: i64) -> PyResult<Formation> {
    u8::try_from(action)
        .ok()
        .and_then(Formation::from_index)
        .ok_or_else(|| PyValueError::new_err(format!("a discrete action is 0..{FORMATION_COUNT}, not {action}")))
}

/// The formation three continuous actions map to.
pub fn continuous_formation(action: &[f32]) -> PyResult<Formation> {
    match action {
        [a, b, c] if action.iter().all(|x| x.is_finite()) => Ok(Formation::from_ddpg([*a, *b, *c])),
        _ => Err(PyValueError::new_err(format!("a continuous action is 3 finite values, not {action:?}"))),
    }
}

/// The environment settings the Python constructors take: each object missing from the fraction
/// `vision_dropout` of the frames, in gaps of `vision_gap_frames` on average, and every frame
/// reaching the teams `vision_latency_frames` frames after it was taken, which both teams lead by
/// `vision_lead_ms`.
pub fn env_config(
    episode: &str,
    half_secs: f32,
    decision_frames: u32,
    vision_dropout: f32,
    vision_gap_frames: f32,
    vision_latency_frames: u32,
    vision_lead_ms: u64,
) -> PyResult<EnvConfig> {
    let episode = match episode {
        "match" => EpisodeLength::Match,
        "half" => EpisodeLength::Half,
        _ => return Err(PyValueError::new_err(format!("episode must be 'match' or 'half', not {episode:?}"))),
    };
    if !(half_secs.is_finite() && half_secs > 0.0) {
        return Err(PyValueError::new_err(format!("half_secs must be a positive number of seconds, not {half_secs}")));
    }
    if decision_frames == 0 {
        return Err(PyValueError::new_err("decision_frames must be at least 1"));
    }
    let vision_dropout = Dropout { fraction: vision_dropout, mean_gap_frames: vision_gap_frames };
    let config = EnvConfig {
        half_secs,
        episode,
        decision_frames,
        vision_dropout,
        vision_latency_frames,
        vision_lead_us: vision_lead_ms.saturating_mul(1000),
        ..EnvConfig::default()
    };
    config.check_playable().map_err(PyValueError::new_err)?;
    Ok(config)
}

/// An opponent named as on the command line (`balanced`, `ball-coach`, `formation:GDA`,
/// `onnx:PATH.mlp`).
pub fn parse_opponent(spec: &str) -> PyResult<TeamSpec> {
    spec.parse().map_err(|e: coach_host::team::TeamSpecError| PyValueError::new_err(e.to_string()))
}

/// The reward terms by name, as the Python `info` carries them.
pub fn terms_pairs(t: &RewardTerms) -> [(&'static str, f32); 5] {
    [
        ("potential", t.potential),
        ("goals", t.goals),
        ("penalties", t.penalties),
        ("faults", t.faults),
        ("role_changes", t.role_changes),
    ]
}

/// A step's `info` dict: goals, penalties, frames and the reward terms.
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo, learner: &str) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("goals_for", info.goals_for)?;
    d.set_item("goals_against", info.goals_against)?;
    d.set_item("penalties", info.penalties)?;
    d.set_item("frames", info.frames)?;
    d.set_item("learner", learner)?;
    let terms = PyDict::new(py);
    for (name, value) in terms_pairs(&info.terms) {
        terms.set_item(name, value)?;
    }
    d.set_item("reward_terms", terms)?;
    Ok(d)
}

/// The Python module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("FORMATION_COUNT", FORMATION_COUNT)?;
    m.add("OBS_VERSION", coach_core::observation::OBS_VERSION)?;
    m.add("EPISODE_SEED_STRIDE", EPISODE_SEED_STRIDE)?;
    m.add("FORMATIONS", Formation::all().map(|f| f.to_string()).collect::<Vec<_>>())?;
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VecEnv>()?;
    m.add_class::<self_play::SelfPlay>()?;
    Ok(())
}
