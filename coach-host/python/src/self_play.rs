//! `SelfPlay`: coach-host's [`SelfPlayEnv`], yellow's coach against blue's, for the PettingZoo
//! wrapper.

use coach_host::train::env::EnvConfig;
use coach_host::train::self_play::SelfPlayEnv;
use numpy::{PyArray1, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{ActionKind, EpisodeSeeds, env_config, info_dict};

type Observations<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);

/// Both teams' coaches learning in one match (see `coach_rl.CoachRLParallelEnv`).
#[pyclass(module = "coach_rl._native")]
pub struct SelfPlay {
    config: EnvConfig,
    action: ActionKind,
    env: Option<SelfPlayEnv>,
    seeds: EpisodeSeeds,
}

#[pymethods]
impl SelfPlay {
    /// `episode` "match" or "half"; `action` "discrete" or "continuous" for both teams.
    #[new]
    #[pyo3(signature = (episode = "match", action = "discrete", half_secs = 300.0, decision_frames = 60, vision_dropout = 0.0, vision_gap_frames = 3.0, vision_latency_frames = 0, vision_lead_ms = 0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        episode: &str,
        action: &str,
        half_secs: f32,
        decision_frames: u32,
        vision_dropout: f32,
        vision_gap_frames: f32,
        vision_latency_frames: u32,
        vision_lead_ms: u64,
    ) -> PyResult<SelfPlay> {
        Ok(SelfPlay {
            config: env_config(
                episode,
                half_secs,
                decision_frames,
                vision_dropout,
                vision_gap_frames,
                vision_latency_frames,
                vision_lead_ms,
            )?,
            action: ActionKind::parse(action)?,
            env: None,
            seeds: EpisodeSeeds::default(),
        })
    }

    /// Starts an episode (seeds as `Env.reset`); returns yellow's and blue's observations.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Observations<'py> {
        let seed = self.seeds.next(seed);
        let [y, b] = match self.env.as_mut() {
            Some(env) => env.reset(seed),
            None => {
                let (env, obs) = SelfPlayEnv::new(self.config.clone(), seed);
                self.env = Some(env);
                obs
            }
        };
        (PyArray1::from_slice(py, &y), PyArray1::from_slice(py, &b))
    }

    /// One decision interval for both teams; returns (yellow's obs, blue's obs, yellow's reward,
    /// blue's reward, truncated, yellow's info, blue's info).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        yellow: &Bound<'py, PyAny>,
        blue: &Bound<'py, PyAny>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<f32>>,
        f32,
        f32,
        bool,
        Bound<'py, PyDict>,
        Bound<'py, PyDict>,
    )> {
        let formations = [self.action.formation(yellow)?, self.action.formation(blue)?];
        let Some(env) = self.env.as_mut() else { return Err(PyValueError::new_err("call reset() before step()")) };
        let [y, b] = py.detach(|| env.step(formations));
        Ok((
            PyArray1::from_slice(py, &y.obs),
            PyArray1::from_slice(py, &b.obs),
            y.reward,
            b.reward,
            y.truncated,
            info_dict(py, &y.info, "yellow")?,
            info_dict(py, &b.info, "blue")?,
        ))
    }

    /// The score so far, (yellow, blue).
    fn score(&self) -> PyResult<(u16, u16)> {
        let env = self.env.as_ref().ok_or_else(|| PyValueError::new_err("call reset() first"))?;
        let referee = env.game().referee();
        Ok((referee.goals(coach_core::world::TeamColor::Yellow), referee.goals(coach_core::world::TeamColor::Blue)))
    }

    /// The field from above as an RGB image (height, width, 3).
    #[pyo3(signature = (width = 480))]
    fn render<'py>(&self, py: Python<'py>, width: u32) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let env = self.env.as_ref().ok_or_else(|| PyValueError::new_err("call reset() first"))?;
        crate::render::field_image(py, env.game().raw_frame(), width)
    }
}
