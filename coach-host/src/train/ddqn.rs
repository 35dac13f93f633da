//! Double DQN, in one file (after CleanRL's `dqn.py`).
//!
//! The coach's 27 formations are the actions; the Q-network maps the stacked observation to 27
//! action values (or, with `action_values = per_robot`, to each robot's three role values,
//! summed into the 27: [`ActionValues`]). The online network picks the next action and the
//! target network values it (van Hasselt et al.:
//! `y = r + γ · Q_target(s', argmax_a Q_online(s', a))`), the loss is Huber,
//! the optimiser Adam, exploration ε-greedy with ε = end + (start − end)·e^(−steps/decay), as the
//! Coach-RL code schedules it. Every default is the paper's code's value unless its doc says
//! otherwise. Each episode is logged (return, goals, penalties, loss, ε, formation counts).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::error::{Result, TrainError, require};
use candle_core::{DType, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use coach_core::formation::{FORMATION_COUNT, Formation};
use coach_core::observation::OBS_DIM;
use coach_core::reward::RewardTerms;
use indicatif::ProgressBar;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::action_values::ActionValues;
use super::env::{EnvConfig, VecEnv};
use super::net::TrainableMlp;
use super::replay::Replay;
use super::run::{EpisodeLog, EpisodeLogger, Opponents, RunPaths, paper_opponents};
use super::selection::{Selection, SelectionConfig, Trial};
use crate::model::spec::{Activation, MlpSpec};

/// Everything a DDQN run depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdqnConfig {
    /// Episodes to play, all environments together.
    pub episodes: u32,
    /// Seed of weights, exploration, replay sampling, opponents and match seeds.
    pub seed: u64,
    /// Environments stepped in parallel.
    pub envs: usize,
    /// Opponents, one drawn at random each episode (the paper's three).
    pub opponents: Vec<String>,
    /// The environment.
    pub env: EnvConfig,
    /// Hidden layer widths (paper: 128, 128).
    pub hidden: Vec<usize>,
    /// Adam learning rate (paper: 5e-4).
    pub learning_rate: f64,
    /// Discount per decision (paper: 0.94).
    pub gamma: f32,
    /// Transitions the replay keeps (paper: 500 000).
    pub replay_capacity: usize,
    /// Transitions per gradient step (paper: 32).
    pub batch_size: usize,
    /// Transitions stored before the first gradient step.
    pub learning_starts: usize,
    /// Gradient steps after each episode (paper: 10).
    pub gradient_steps_per_episode: u32,
    /// Episodes between hard copies of the online network into the target (paper: 10).
    pub target_update_episodes: u32,
    /// ε at the start (paper: 0.99).
    pub epsilon_start: f32,
    /// ε it decays to (paper: 0.01).
    pub epsilon_end: f32,
    /// Decisions over which ε decays by a factor e (paper: 30 000).
    pub epsilon_decay_steps: f32,
    /// Huber loss threshold (smooth L1: 1).
    pub huber_delta: f32,
    /// Episodes between checkpoints.
    pub checkpoint_every: u32,
    /// Trials that pick the network shipped (off by default: the last one is).
    pub selection: SelectionConfig,
    /// What the last layer gives: `joint`, a value per formation (the paper's), or `per_robot`,
    /// a value per robot and role summed into the formation's (see [`ActionValues`]). Either
    /// ships as 27 Q-values.
    pub action_values: ActionValues,
}

impl Default for DdqnConfig {
    fn default() -> Self {
        DdqnConfig {
            episodes: 2000,
            seed: 1,
            envs: 2,
            opponents: paper_opponents(),
            env: EnvConfig::default(),
            hidden: vec![128, 128],
            learning_rate: 5e-4,
            gamma: 0.94,
            replay_capacity: 500_000,
            batch_size: 32,
            learning_starts: 1000,
            gradient_steps_per_episode: 10,
            target_update_episodes: 10,
            epsilon_start: 0.99,
            epsilon_end: 0.01,
            epsilon_decay_steps: 30_000.0,
            huber_delta: 1.0,
            checkpoint_every: 50,
            selection: SelectionConfig::default(),
            action_values: ActionValues::Joint,
        }
    }
}

/// ε after `steps` decisions.
pub fn epsilon(config: &DdqnConfig, steps: u64) -> f32 {
    config.epsilon_end
        + (config.epsilon_start - config.epsilon_end) * (-(steps as f32) / config.epsilon_decay_steps).exp()
}

/// Double-DQN targets `r + γ (1 − done) Q_target(s', argmax_a Q_online(s', a))` for a batch.
pub fn double_dqn_targets(
    online_next: &Tensor,
    target_next: &Tensor,
    rewards: &Tensor,
    dones: &Tensor,
    gamma: f32,
) -> Result<Tensor> {
    let best = online_next.argmax_keepdim(1)?;
    let value = target_next.gather(&best, 1)?.squeeze(1)?;
    let not_done = dones.affine(-1.0, 1.0)?;
    Ok((rewards + (value * not_done)?.affine(f64::from(gamma), 0.0)?)?.detach())
}

/// Mean Huber loss of `prediction − target`.
pub fn huber(prediction: &Tensor, target: &Tensor, delta: f32) -> Result<Tensor> {
    let error = (prediction - target)?.abs()?;
    let quadratic = error.clamp(0.0f32, delta)?;
    let linear = (&error - &quadratic)?;
    let loss = ((quadratic.sqr()? * 0.5)? + (linear * f64::from(delta))?)?;
    Ok(loss.mean_all()?)
}

#[derive(Debug, Serialize, Deserialize)]
struct Checkpoint {
    algorithm: String,
    config: DdqnConfig,
    episode: u32,
    total_steps: u64,
    gradient_steps: u64,
    #[serde(default)]
    selection: Selection,
}

/// What a finished run reports.
#[derive(Clone, Debug, Serialize)]
pub struct TrainSummary {
    /// Episodes played in all (a resumed run counts those before it).
    pub episodes: u32,
    /// Environment decisions.
    pub total_steps: u64,
    /// Gradient steps.
    pub gradient_steps: u64,
    /// Seconds this process trained.
    pub wall_seconds: f64,
    /// Environment decisions per second.
    pub decisions_per_sec: f64,
    /// Gradient steps per second.
    pub gradient_steps_per_sec: f64,
    /// Whether the run was stopped early (Ctrl-C) after a checkpoint.
    pub interrupted: bool,
    /// The trials played, oldest first (none without selection).
    pub trials: Vec<Trial>,
    /// The episode count of the trial whose network is shipped; `None`: the last network is.
    pub selected_episode: Option<u32>,
    /// The network shipped.
    #[serde(skip)]
    pub spec: Option<MlpSpec>,
}

fn q_network(config: &DdqnConfig, rng: &mut Pcg64Mcg) -> Result<TrainableMlp> {
    let mut dims = vec![OBS_DIM];
    dims.extend(&config.hidden);
    dims.push(config.action_values.outputs());
    let mut activations = vec![Activation::Relu; config.hidden.len()];
    activations.push(Activation::Identity);
    TrainableMlp::new(&dims, &activations, rng)
}

fn save_checkpoint(path: &Path, online: &TrainableMlp, target: &TrainableMlp, state: &Checkpoint) -> Result<()> {
    let mut tensors = online.tensors("online");
    tensors.extend(target.tensors("target"));
    super::run::write_checkpoint(path, &tensors, state)
}

fn load_checkpoint(
    path: &Path,
    config: &DdqnConfig,
    online: &TrainableMlp,
    target: &TrainableMlp,
) -> Result<Checkpoint> {
    let state: Checkpoint = super::run::read_checkpoint_state(path, "ddqn", |s: &Checkpoint| &s.algorithm)?;
    if state.config.hidden != config.hidden {
        return Err(TrainError::HiddenLayers { found: state.config.hidden, expected: config.hidden.clone() });
    }
    require(
        state.config.action_values == config.action_values,
        "the checkpoint's action_values differ from the config's",
    )?;
    let tensors = super::run::read_checkpoint_tensors(path)?;
    online.load(&tensors, "online")?;
    target.load(&tensors, "target")?;
    Ok(state)
}

/// Trains a DDQN coach; writes the log and checkpoints under `paths`; returns the summary
/// with the learned network. Stops early, after a checkpoint, when `stop` is set.
pub fn train(
    config: &DdqnConfig,
    paths: &RunPaths,
    resume: Option<&Path>,
    stop: &AtomicBool,
    bar: &ProgressBar,
) -> Result<TrainSummary> {
    require(config.envs >= 1 && config.batch_size >= 1, "envs and batch size must be at least 1")?;
    config.env.check_deployable().map_err(TrainError::Config)?;
    let opponents = Opponents::parse(&config.opponents)?;
    let mut init_rng = Pcg64Mcg::seed_from_u64(config.seed);
    let online = q_network(config, &mut init_rng)?;
    let target = q_network(config, &mut init_rng)?;
    target.copy_from(&online)?;
    let mut optimizer = AdamW::new(
        online.vars(),
        ParamsAdamW { lr: config.learning_rate, weight_decay: 0.0, ..ParamsAdamW::default() },
    )?;
    let (mut episode, mut total_steps, mut gradient_steps) = (0u32, 0u64, 0u64);
    let mut selection = Selection::default();
    if let Some(ckpt) = resume {
        let state = load_checkpoint(ckpt, config, &online, &target)?;
        (episode, total_steps, gradient_steps) = (state.episode, state.total_steps, state.gradient_steps);
        selection = state.selection;
    }
    let mut replay = Replay::new(config.replay_capacity, OBS_DIM, 1);
    let mut log = EpisodeLogger::open(&paths.log, resume.is_some())?;
    let started = Instant::now();
    let (steps_at_start, grads_at_start) = (total_steps, gradient_steps);
    let mut interrupted = false;
    bar.set_position(u64::from(episode));
    while episode < config.episodes {
        // Each round draws from its own generator, so a resumed run plays the rounds it would have.
        let mut rng = super::run::round_rng(config.seed, episode);
        let n = config.envs.min((config.episodes - episode) as usize);
        let seeds: Vec<u64> = (0..n).map(|_| rng.random()).collect();
        let specs: Vec<_> = (0..n).map(|_| opponents.draw(&mut rng)).collect();
        let (mut envs, mut obs) = VecEnv::new(&config.env, &seeds, &specs);
        let mut returns = vec![0.0f32; n];
        let mut counts = vec![[0u32; FORMATION_COUNT]; n];
        let mut goals = vec![(0u32, 0u32, 0u32); n];
        let mut terms = vec![RewardTerms::default(); n];
        let mut done = vec![false; n];
        while !done.iter().all(|d| *d) {
            let eps = epsilon(config, total_steps);
            let mut actions = Vec::with_capacity(n);
            for o in &obs {
                let a = if rng.random::<f32>() < eps {
                    rng.random_range(0..FORMATION_COUNT as u8)
                } else {
                    let q = config.action_values.forward_one(&online, o)?;
                    q.iter().enumerate().fold((0, f32::NEG_INFINITY), |b, (i, v)| if *v > b.1 { (i, *v) } else { b }).0
                        as u8
                };
                actions.push(a);
            }
            let formations: Vec<Formation> =
                actions.iter().map(|a| Formation::from_index(*a).unwrap_or(Formation::BALANCED)).collect();
            let steps = envs.step(&formations);
            for (i, s) in steps.iter().enumerate() {
                if done[i] {
                    continue;
                }
                // A match has no terminal state: its end is a time limit, so always bootstrap.
                replay.push(&obs[i], &[f32::from(actions[i])], s.reward, &s.obs, false);
                returns[i] += s.reward;
                terms[i].add(&s.info.terms);
                counts[i][usize::from(actions[i])] += 1;
                goals[i].0 += u32::from(s.info.goals_for);
                goals[i].1 += u32::from(s.info.goals_against);
                goals[i].2 += u32::from(s.info.penalties);
                obs[i] = s.obs;
                done[i] = s.truncated;
                total_steps += 1;
            }
        }
        let (mut losses, mut values, mut targets) = (Vec::new(), Vec::new(), Vec::new());
        if replay.len() >= config.learning_starts {
            for _ in 0..config.gradient_steps_per_episode as usize * n {
                let batch = replay.sample(config.batch_size, &mut rng)?;
                let q = config.action_values.forward(&online, &batch.obs)?;
                let taken = batch.actions.to_dtype(DType::U32)?;
                let q_taken = q.gather(&taken, 1)?.squeeze(1)?;
                let y = double_dqn_targets(
                    &config.action_values.forward(&online, &batch.next_obs)?.detach(),
                    &config.action_values.forward(&target, &batch.next_obs)?.detach(),
                    &batch.rewards,
                    &batch.dones,
                    config.gamma,
                )?;
                let loss = huber(&q_taken, &y, config.huber_delta)?;
                optimizer.backward_step(&loss)?;
                losses.push(loss.to_scalar::<f32>()?);
                values.push(q_taken.mean_all()?.to_scalar::<f32>()?);
                targets.push(y.mean_all()?.to_scalar::<f32>()?);
                gradient_steps += 1;
            }
        }
        let mean = |v: &[f32]| if v.is_empty() { 0.0 } else { v.iter().sum::<f32>() / v.len() as f32 };
        let mean_loss = mean(&losses);
        for i in 0..n {
            let entry = EpisodeLog {
                episode: episode + i as u32,
                opponent: specs[i].to_string(),
                seed: seeds[i],
                episode_return: returns[i],
                reward_terms: terms[i],
                goals_for: goals[i].0,
                goals_against: goals[i].1,
                penalties: goals[i].2,
                loss: mean_loss,
                actor_loss: None,
                second_critic_loss: None,
                value_mean: mean(&values),
                td_target_mean: mean(&targets),
                exploration: epsilon(config, total_steps),
                formation_counts: counts[i],
                total_steps,
                gradient_steps,
                wall_seconds: started.elapsed().as_secs_f64(),
            };
            log.write(&entry)?;
            bar.set_message(format!(
                "return {:7.1} goals {}–{} penalties {} ε {:.2} loss {:.3}",
                entry.episode_return,
                entry.goals_for,
                entry.goals_against,
                entry.penalties,
                entry.exploration,
                mean_loss
            ));
        }
        let before = episode;
        episode += n as u32;
        bar.set_position(u64::from(episode));
        if config.target_update_episodes > 0
            && episode / config.target_update_episodes != before / config.target_update_episodes
        {
            target.copy_from(&online)?;
        }
        if config.selection.due(before, episode) {
            let spec = config.action_values.export(&online)?;
            let trial = selection.try_network(&config.selection, episode, &spec, &opponents.0, config.env.half_secs)?;
            bar.suspend(|| eprintln!("{}", trial.describe()));
        }
        let stopping = stop.load(Ordering::SeqCst);
        let checkpoint_due =
            config.checkpoint_every > 0 && episode / config.checkpoint_every != before / config.checkpoint_every;
        if checkpoint_due || stopping || episode >= config.episodes {
            let state = Checkpoint {
                algorithm: "ddqn".into(),
                config: config.clone(),
                episode,
                total_steps,
                gradient_steps,
                selection: selection.clone(),
            };
            save_checkpoint(&paths.checkpoint, &online, &target, &state)?;
        }
        if stopping {
            interrupted = true;
            break;
        }
    }
    let wall = started.elapsed().as_secs_f64();
    Ok(TrainSummary {
        episodes: episode,
        total_steps,
        gradient_steps,
        wall_seconds: wall,
        decisions_per_sec: (total_steps - steps_at_start) as f64 / wall.max(1e-9),
        gradient_steps_per_sec: (gradient_steps - grads_at_start) as f64 / wall.max(1e-9),
        interrupted,
        selected_episode: selection.best.as_ref().map(|b| b.episode),
        spec: Some(selection.chosen(config.action_values.export(&online)?)),
        trials: selection.trials,
    })
}

#[cfg(test)]
mod tests;
