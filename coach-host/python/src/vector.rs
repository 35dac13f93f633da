//! `VecEnv`: N [`CoachEnv`]s stepped together on the environment's own thread pool with the GIL
//! released, each step written into the caller's preallocated arrays. Autoreset is gymnasium's
//! NEXT_STEP: the step after a sub-environment's episode ended resets it (its action ignored)
//! and returns its first observation with reward 0 and neither flag set. Sub-environment `i` of
//! a reset with `seed` is the single environment reset with `seed + i`, episode for episode.

use coach_core::formation::Formation;
use coach_core::observation::{OBS_DIM, Observation};
use coach_host::team::TeamSpec;
use coach_host::train::env::{CoachEnv, EnvConfig, Step, StepInfo};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::env::color_name;
use crate::{
    ActionKind, EpisodeSeeds, continuous_formation, discrete_formation, env_config, parse_opponent, terms_pairs,
};

/// How many reward terms `step` writes per sub-environment.
pub const TERM_COUNT: usize = 5;

/// One sub-environment and where it is in its sequence of episodes.
struct Slot {
    env: CoachEnv,
    seeds: EpisodeSeeds,
    needs_reset: bool,
}

/// N coach-rl matches stepped together (see `coach_rl.CoachRLVectorEnv`).
#[pyclass(module = "coach_rl._native")]
pub struct VecEnv {
    config: EnvConfig,
    opponent: TeamSpec,
    action: ActionKind,
    num_envs: usize,
    slots: Vec<Slot>,
    pool: rayon::ThreadPool,
}

/// The caller's output arrays for one step, as slices.
struct Outputs<'a> {
    obs: &'a mut [f32],
    rewards: &'a mut [f32],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    events: &'a mut [i32],
    terms: &'a mut [f32],
}

impl Outputs<'_> {
    fn write(&mut self, i: usize, obs: &Observation, reward: f32, truncated: bool, info: &StepInfo) {
        if let Some(row) = self.obs.get_mut(i * OBS_DIM..(i + 1) * OBS_DIM) {
            row.copy_from_slice(obs);
        }
        if let Some(r) = self.rewards.get_mut(i) {
            *r = reward;
        }
        if let Some(t) = self.terminated.get_mut(i) {
            *t = false;
        }
        if let Some(t) = self.truncated.get_mut(i) {
            *t = truncated;
        }
        let counts = [info.goals_for, info.goals_against, info.penalties].map(i32::from);
        let events = [counts[0], counts[1], counts[2], i32::try_from(info.frames).unwrap_or(i32::MAX)];
        if let Some(row) = self.events.get_mut(i * 4..(i + 1) * 4) {
            row.copy_from_slice(&events);
        }
        if let Some(row) = self.terms.get_mut(i * TERM_COUNT..(i + 1) * TERM_COUNT) {
            for (slot, (_, value)) in row.iter_mut().zip(terms_pairs(&info.terms)) {
                *slot = value;
            }
        }
    }
}

fn check_len(what: &str, found: usize, expected: usize) -> PyResult<()> {
    if found == expected {
        Ok(())
    } else {
        Err(PyValueError::new_err(format!("{what} has {found} values, expected {expected}")))
    }
}

impl VecEnv {
    fn formations(&self, actions: &Bound<'_, PyAny>) -> PyResult<Vec<Formation>> {
        match self.action {
            ActionKind::Discrete => {
                let a: PyReadonlyArray1<'_, i64> = actions.extract()?;
                check_len("actions", a.len(), self.num_envs)?;
                a.as_slice()?.iter().map(|&x| discrete_formation(x)).collect()
            }
            ActionKind::Continuous => {
                let a: PyReadonlyArray2<'_, f32> = actions.extract()?;
                check_len("actions", a.len(), self.num_envs * 3)?;
                a.as_slice()?.chunks(3).map(continuous_formation).collect()
            }
        }
    }
}

#[pymethods]
impl VecEnv {
    /// `num_envs` environments sharing the settings of `Env`; `threads` workers (0: one per core).
    #[new]
    #[pyo3(signature = (num_envs, opponent = "balanced", episode = "match", action = "discrete", half_secs = 300.0, decision_frames = 60, threads = 0, vision_dropout = 0.0, vision_gap_frames = 3.0, vision_latency_frames = 0, vision_lead_ms = 0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_envs: usize,
        opponent: &str,
        episode: &str,
        action: &str,
        half_secs: f32,
        decision_frames: u32,
        threads: usize,
        vision_dropout: f32,
        vision_gap_frames: f32,
        vision_latency_frames: u32,
        vision_lead_ms: u64,
    ) -> PyResult<VecEnv> {
        if !(1..=4096).contains(&num_envs) {
            return Err(PyValueError::new_err(format!("num_envs must be 1..=4096, not {num_envs}")));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("coach-rl-env-{i}"))
            .build()
            .map_err(|e| PyValueError::new_err(format!("cannot start the environment threads: {e}")))?;
        Ok(VecEnv {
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
            num_envs,
            slots: Vec::new(),
            pool,
        })
    }

    /// The number of sub-environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// The worker threads stepping them.
    #[getter]
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Resets every sub-environment, sub-environment `i` with `seed + i` (or, with no seed, the
    /// next episode of each), writing the first observations into `obs` (num_envs × OBS_DIM).
    #[pyo3(signature = (obs, seed = None))]
    fn reset(&mut self, py: Python<'_>, mut obs: PyReadwriteArray2<'_, f32>, seed: Option<u64>) -> PyResult<()> {
        check_len("obs", obs.len(), self.num_envs * OBS_DIM)?;
        let out = obs.as_slice_mut()?;
        let (config, opponent, n) = (&self.config, &self.opponent, self.num_envs);
        let (slots, pool) = (&mut self.slots, &self.pool);
        let slot_seed = |i: usize| seed.map(|s| s.wrapping_add(i as u64));
        py.detach(|| {
            pool.install(|| {
                if slots.is_empty() {
                    *slots = (0..n)
                        .into_par_iter()
                        .map(|i| {
                            let mut seeds = EpisodeSeeds::default();
                            let first = seeds.next(Some(slot_seed(i).unwrap_or(i as u64)));
                            let (env, _) = CoachEnv::new(config.clone(), first, opponent);
                            Slot { env, seeds, needs_reset: false }
                        })
                        .collect();
                } else {
                    slots.par_iter_mut().enumerate().for_each(|(i, slot)| {
                        slot.env.reset(slot.seeds.next(slot_seed(i)), opponent);
                        slot.needs_reset = false;
                    });
                }
            });
            for (row, slot) in out.chunks_mut(OBS_DIM).zip(slots.iter()) {
                row.copy_from_slice(slot.env.observation());
            }
        });
        Ok(())
    }

    /// Steps every sub-environment with its action (num_envs ints, or num_envs × 3 floats),
    /// writing observations, rewards, terminated and truncated flags, the events
    /// (goals for, goals against, penalties, frames: num_envs × 4) and the reward terms
    /// (num_envs × 5) into the given arrays.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        mut obs: PyReadwriteArray2<'_, f32>,
        mut rewards: PyReadwriteArray1<'_, f32>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut events: PyReadwriteArray2<'_, i32>,
        mut terms: PyReadwriteArray2<'_, f32>,
    ) -> PyResult<()> {
        if self.slots.is_empty() {
            return Err(PyValueError::new_err("call reset() before step()"));
        }
        let formations = self.formations(actions)?;
        let n = self.num_envs;
        check_len("obs", obs.len(), n * OBS_DIM)?;
        check_len("rewards", rewards.len(), n)?;
        check_len("terminated", terminated.len(), n)?;
        check_len("truncated", truncated.len(), n)?;
        check_len("events", events.len(), n * 4)?;
        check_len("terms", terms.len(), n * TERM_COUNT)?;
        let mut out = Outputs {
            obs: obs.as_slice_mut()?,
            rewards: rewards.as_slice_mut()?,
            terminated: terminated.as_slice_mut()?,
            truncated: truncated.as_slice_mut()?,
            events: events.as_slice_mut()?,
            terms: terms.as_slice_mut()?,
        };
        let (opponent, slots, pool) = (&self.opponent, &mut self.slots, &self.pool);
        py.detach(|| {
            let steps: Vec<Option<Step>> = pool.install(|| {
                slots
                    .par_iter_mut()
                    .zip(formations.par_iter())
                    .map(|(slot, &formation)| {
                        if slot.needs_reset {
                            slot.env.reset(slot.seeds.next(None), opponent);
                            slot.needs_reset = false;
                            return None;
                        }
                        let step = slot.env.step(formation);
                        slot.needs_reset = step.truncated;
                        Some(step)
                    })
                    .collect()
            });
            for (i, (slot, step)) in slots.iter().zip(&steps).enumerate() {
                match step {
                    Some(s) => out.write(i, &s.obs, s.reward, s.truncated, &s.info),
                    None => out.write(i, slot.env.observation(), 0.0, false, &StepInfo::default()),
                }
            }
        });
        Ok(())
    }

    /// Each sub-environment's learner colour this episode.
    fn learners(&self) -> Vec<&'static str> {
        self.slots.iter().map(|s| color_name(s.env.learner())).collect()
    }
}
