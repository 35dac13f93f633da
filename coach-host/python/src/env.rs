//! `Env`: one [`CoachEnv`] (the learner against one opponent) for the gymnasium wrapper.

use coach_core::world::TeamColor;
use coach_host::team::TeamSpec;
use coach_host::train::env::{CoachEnv, EnvConfig};
use numpy::{PyArray1, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{ActionKind, EpisodeSeeds, env_config, info_dict, parse_opponent};

/// The learner's colour, as Python sees it.
pub fn color_name(color: TeamColor) -> &'static str {
    match color {
        TeamColor::Yellow => "yellow",
        TeamColor::Blue => "blue",
    }
}

/// A step as Python gets it: observation, reward, truncated, info.
type StepResult<'py> = (Bound<'py, PyArray1<f32>>, f32, bool, Bound<'py, PyDict>);

/// One coach-rl match as a reinforcement-learning task (see `coach_rl.CoachRLEnv`).
#[pyclass(module = "coach_rl._native")]
pub struct Env {
    config: EnvConfig,
    opponent: TeamSpec,
    action: ActionKind,
    env: Option<CoachEnv>,
    seeds: EpisodeSeeds,
}

impl Env {
    fn started(&self) -> PyResult<&CoachEnv> {
        self.env.as_ref().ok_or_else(|| PyValueError::new_err("call reset() before step() or render()"))
    }
}

#[pymethods]
impl Env {
    /// `opponent` as on the command line; `episode` "match" or "half"; `action` "discrete" or
    /// "continuous"; each object missing from `vision_dropout` of the frames in gaps of
    /// `vision_gap_frames` on average, bridged by coach-core's vision hold; every frame reaching
    /// the teams `vision_latency_frames` frames after it was taken, and both teams leading it by
    /// `vision_lead_ms`.
    #[new]
    #[pyo3(signature = (opponent = "balanced", episode = "match", action = "discrete", half_secs = 300.0, decision_frames = 60, vision_dropout = 0.0, vision_gap_frames = 3.0, vision_latency_frames = 0, vision_lead_ms = 0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        opponent: &str,
        episode: &str,
        action: &str,
        half_secs: f32,
        decision_frames: u32,
        vision_dropout: f32,
        vision_gap_frames: f32,
        vision_latency_frames: u32,
        vision_lead_ms: u64,
    ) -> PyResult<Env> {
        Ok(Env {
            config: env_config(
                episode,
                half_secs,
                decision_frames,
                vision_dropout,
                vision_gap_frames,
                vision_latency_frames,
                vision_lead_ms,
            )?,
            opponent: parse_opponent(opponent)?,
            action: ActionKind::parse(action)?,
            env: None,
            seeds: EpisodeSeeds::default(),
        })
    }

    /// Starts an episode; a seed starts the sequence of episode seeds over from it, `None`
    /// continues it. Returns the first observation.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<f32>> {
        let seed = self.seeds.next(seed);
        let obs = match self.env.as_mut() {
            Some(env) => env.reset(seed, &self.opponent),
            None => {
                let (env, obs) = CoachEnv::new(self.config.clone(), seed, &self.opponent);
                self.env = Some(env);
                obs
            }
        };
        PyArray1::from_slice(py, &obs)
    }

    /// One decision interval: returns (observation, reward, truncated, info).
    fn step<'py>(&mut self, py: Python<'py>, action: &Bound<'py, PyAny>) -> PyResult<StepResult<'py>> {
        let formation = self.action.formation(action)?;
        let Some(env) = self.env.as_mut() else { return Err(PyValueError::new_err("call reset() before step()")) };
        let step = py.detach(|| env.step(formation));
        let learner = color_name(env.learner());
        Ok((PyArray1::from_slice(py, &step.obs), step.reward, step.truncated, info_dict(py, &step.info, learner)?))
    }

    /// An independent copy of the environment as it stands: the same match at the same frame,
    /// which steps on exactly as this one would (for planning by trying actions on copies).
    fn copy(&self) -> Env {
        Env {
            config: self.config.clone(),
            opponent: self.opponent.clone(),
            action: self.action,
            env: self.env.clone(),
            seeds: self.seeds,
        }
    }

    /// The learner's colour this episode ("yellow" or "blue").
    fn learner(&self) -> PyResult<&'static str> {
        Ok(color_name(self.started()?.learner()))
    }

    /// The score so far, (learner, opponent).
    fn score(&self) -> PyResult<(u16, u16)> {
        let env = self.started()?;
        let referee = env.game().referee();
        Ok((referee.goals(env.learner()), referee.goals(env.learner().other())))
    }

    /// The field from above as an RGB image (height, width, 3), `width` pixels wide.
    #[pyo3(signature = (width = 480))]
    fn render<'py>(&self, py: Python<'py>, width: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let env = self.started()?;
        crate::render::field_image(py, env.game().raw_frame(), width)
    }
}
