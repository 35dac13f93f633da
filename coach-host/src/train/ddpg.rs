//! DDPG, in one file (after CleanRL's `ddpg_continuous_action.py`).
//!
//! The actor maps the stacked observation to three tanh outputs, one per robot, that coach-core
//! turns into roles (below −0.34 attacker, below 0.34 defender, else goalkeeper). The critic values
//! (observation, action) pairs. Exploration adds Ornstein–Uhlenbeck noise (time-correlated, so a
//! formation is held for a while rather than flickering); targets are soft-updated with τ. Every
//! default is the paper's code's value unless its doc says otherwise. TD3's three fixes are
//! options, off by default: a twin critic whose smaller target is the target, noise on the target
//! actor's action, and actor steps delayed behind the critic's; so are snapping the actions the
//! critic learns from to the roles they select, and a per-robot critic (`critic.rs`). Each episode
//! is logged (return, goals, penalties, critic and actor loss, critic value and TD target, noise
//! scale, formation counts).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::error::{Result, TrainError, require};
use candle_core::Tensor;
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use coach_core::formation::{FORMATION_COUNT, Formation, Role};
use coach_core::observation::OBS_DIM;
use coach_core::reward::RewardTerms;
use indicatif::ProgressBar;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::ddqn::TrainSummary;
use super::env::{EnvConfig, VecEnv};
use super::net::TrainableMlp;
use super::replay::Replay;
use super::run::{EpisodeLog, EpisodeLogger, Opponents, RunPaths, paper_opponents};
use super::selection::{Selection, SelectionConfig};
use crate::model::spec::{Activation, Mapping};
pub use critic::CriticKind;

mod critic;

/// Actor outputs: one per robot.
pub const ACTION_DIM: usize = 3;

/// Everything a DDPG run depends on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdpgConfig {
    /// Episodes to play, all environments together.
    pub episodes: u32,
    /// Seed of weights, noise, replay sampling, opponents and match seeds.
    pub seed: u64,
    /// Environments stepped in parallel.
    pub envs: usize,
    /// Opponents, one drawn at random each episode (the paper's three).
    pub opponents: Vec<String>,
    /// The environment.
    pub env: EnvConfig,
    /// Hidden layer widths of actor and critic (paper: 128, 128).
    pub hidden: Vec<usize>,
    /// Actor learning rate (paper: 5e-4).
    pub actor_learning_rate: f64,
    /// Critic learning rate (paper: 3e-4).
    pub critic_learning_rate: f64,
    /// Discount per decision (paper: 0.99).
    pub gamma: f32,
    /// Soft target update rate (paper: 0.005).
    pub tau: f64,
    /// Transitions the replay keeps.
    pub replay_capacity: usize,
    /// Transitions per gradient step.
    pub batch_size: usize,
    /// Transitions stored before the first gradient step.
    pub learning_starts: usize,
    /// Gradient steps per environment decision (paper: 1).
    pub updates_per_step: f32,
    /// A second critic, and targets from the smaller of the two target critics (TD3's clipped
    /// double Q, against the single critic's overestimation; paper: off).
    pub twin_critics: bool,
    /// Critic steps per actor step; target networks follow the actor (TD3: 2; paper: 1).
    pub policy_delay: u32,
    /// Standard deviation of the Gaussian noise added to the target actor's action before the
    /// target critic values it, so the target is an average over nearby actions (TD3: 0.2;
    /// paper: 0, none).
    pub target_noise: f32,
    /// That noise is clipped to ± this (TD3: 0.5).
    pub target_noise_clip: f32,
    /// Actions are snapped to the middle of the role they select (−0.67, 0, 0.67) where the critic
    /// learns from them: the replay keeps the roles played, and the target critic values the target
    /// actor's roles. The critic then learns the values of formations and interpolates between
    /// them, so its action gradient points toward a better neighbouring role instead of lying flat
    /// inside a role's range, where an output changes nothing (paper: off).
    pub snap_actions: bool,
    /// How the critic values an action: of the observation and all three outputs together (the
    /// paper's), or as the sum of each robot's role values, interpolated between role middles.
    pub critic: CriticKind,
    /// Ornstein–Uhlenbeck mean reversion θ (paper: 0.15).
    pub ou_theta: f32,
    /// Ornstein–Uhlenbeck scale σ at the start (paper: 0.3).
    pub ou_sigma: f32,
    /// σ at the end of training, reached linearly (the paper keeps 0.3 throughout).
    pub ou_sigma_end: f32,
    /// Episodes over which σ goes from `ou_sigma` to `ou_sigma_end`, held after (default: the
    /// run's episodes). A run shorter than its schedule plays the first episodes of the longer run
    /// it names, bit for bit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ou_sigma_episodes: Option<u32>,
    /// Episodes between checkpoints.
    pub checkpoint_every: u32,
    /// Trials that pick the actor shipped (off by default: the last one is).
    pub selection: SelectionConfig,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        DdpgConfig {
            episodes: 600,
            seed: 1,
            envs: 2,
            opponents: paper_opponents(),
            env: EnvConfig::default(),
            hidden: vec![128, 128],
            actor_learning_rate: 5e-4,
            critic_learning_rate: 3e-4,
            gamma: 0.99,
            tau: 0.005,
            replay_capacity: 500_000,
            batch_size: 32,
            learning_starts: 1000,
            updates_per_step: 1.0,
            twin_critics: false,
            policy_delay: 1,
            target_noise: 0.0,
            target_noise_clip: 0.5,
            snap_actions: false,
            critic: CriticKind::Joint,
            ou_theta: 0.15,
            ou_sigma: 0.3,
            ou_sigma_end: 0.3,
            ou_sigma_episodes: None,
            checkpoint_every: 50,
            selection: SelectionConfig::default(),
        }
    }
}

/// Ornstein–Uhlenbeck noise, one process per actor output: `x ← x + θ(0 − x) + σ·N(0, 1)`
/// per decision.
#[derive(Clone, Debug)]
pub struct OuNoise {
    state: [f32; ACTION_DIM],
    theta: f32,
}

impl OuNoise {
    /// Noise at rest.
    pub fn new(theta: f32) -> OuNoise {
        OuNoise { state: [0.0; ACTION_DIM], theta }
    }

    /// Back to rest (a new episode).
    pub fn reset(&mut self) {
        self.state = [0.0; ACTION_DIM];
    }

    /// The next noise sample at scale `sigma`.
    pub fn sample(&mut self, sigma: f32, rng: &mut Pcg64Mcg) -> [f32; ACTION_DIM] {
        for x in self.state.iter_mut() {
            let n: f32 = StandardNormal.sample(rng);
            *x += -self.theta * *x + sigma * n;
        }
        self.state
    }
}

fn sigma_at(config: &DdpgConfig, episode: u32) -> f32 {
    let t = episode as f32 / config.ou_sigma_episodes.unwrap_or(config.episodes).max(1) as f32;
    config.ou_sigma + (config.ou_sigma_end - config.ou_sigma) * t.clamp(0.0, 1.0)
}

fn networks(config: &DdpgConfig, rng: &mut Pcg64Mcg) -> Result<(TrainableMlp, TrainableMlp)> {
    let mut actor_dims = vec![OBS_DIM];
    actor_dims.extend(&config.hidden);
    actor_dims.push(ACTION_DIM);
    let mut actor_acts = vec![Activation::Relu; config.hidden.len()];
    actor_acts.push(Activation::Tanh);
    Ok((TrainableMlp::new(&actor_dims, &actor_acts, rng)?, config.critic.network(&config.hidden, rng)?))
}

/// The target actor's actions with clipped Gaussian noise (TD3's target smoothing), kept in the
/// actor's range; drawn from `rng` so a run stays reproducible.
fn smoothed(actions: Tensor, config: &DdpgConfig, rng: &mut Pcg64Mcg) -> Result<Tensor> {
    let clip = config.target_noise_clip;
    let noise: Vec<f32> = (0..actions.elem_count())
        .map(|_| {
            let n: f32 = StandardNormal.sample(rng);
            (n * config.target_noise).clamp(-clip, clip)
        })
        .collect();
    let noise = Tensor::from_vec(noise, actions.shape(), actions.device())?;
    Ok((actions + noise)?.clamp(-1f32, 1f32)?)
}

/// An output moved to the middle of the range of the role it selects.
fn snap(x: f32) -> f32 {
    Role::from_ddpg(x).ddpg_center()
}

/// [`snap`] on each robot's output.
fn snapped_action(action: [f32; ACTION_DIM]) -> [f32; ACTION_DIM] {
    action.map(snap)
}

/// [`snap`] on every output of a batch of actions.
fn snapped(actions: Tensor) -> Result<Tensor> {
    let values: Vec<f32> = actions.flatten_all()?.to_vec1::<f32>()?.into_iter().map(snap).collect();
    Ok(Tensor::from_vec(values, actions.shape(), actions.device())?)
}

#[derive(Debug, Serialize, Deserialize)]
struct Checkpoint {
    algorithm: String,
    config: DdpgConfig,
    episode: u32,
    total_steps: u64,
    gradient_steps: u64,
    #[serde(default)]
    selection: Selection,
}

struct Nets {
    actor: TrainableMlp,
    critic: TrainableMlp,
    actor_target: TrainableMlp,
    critic_target: TrainableMlp,
    /// The second critic and its target, with `twin_critics`.
    twin: Option<(TrainableMlp, TrainableMlp)>,
}

/// The networks a run starts from, drawn from the run's seed; targets start as copies.
fn build_nets(config: &DdpgConfig) -> Result<Nets> {
    let mut init_rng = Pcg64Mcg::seed_from_u64(config.seed);
    let (actor, critic) = networks(config, &mut init_rng)?;
    let (actor_target, critic_target) = networks(config, &mut init_rng)?;
    actor_target.copy_from(&actor)?;
    critic_target.copy_from(&critic)?;
    // Drawn after the paper's four, so runs without a twin keep their weights.
    let twin = if config.twin_critics {
        let (twin, twin_target) = (
            config.critic.network(&config.hidden, &mut init_rng)?,
            config.critic.network(&config.hidden, &mut init_rng)?,
        );
        twin_target.copy_from(&twin)?;
        Some((twin, twin_target))
    } else {
        None
    };
    Ok(Nets { actor, critic, actor_target, critic_target, twin })
}

fn save_checkpoint(path: &Path, nets: &Nets, state: &Checkpoint) -> Result<()> {
    let mut tensors = nets.actor.tensors("actor");
    tensors.extend(nets.critic.tensors("critic"));
    tensors.extend(nets.actor_target.tensors("actor_target"));
    tensors.extend(nets.critic_target.tensors("critic_target"));
    if let Some((twin, twin_target)) = &nets.twin {
        tensors.extend(twin.tensors("critic2"));
        tensors.extend(twin_target.tensors("critic2_target"));
    }
    super::run::write_checkpoint(path, &tensors, state)
}

fn load_checkpoint(path: &Path, config: &DdpgConfig, nets: &Nets) -> Result<Checkpoint> {
    let state: Checkpoint = super::run::read_checkpoint_state(path, "ddpg", |s: &Checkpoint| &s.algorithm)?;
    if state.config.hidden != config.hidden {
        return Err(TrainError::HiddenLayers { found: state.config.hidden, expected: config.hidden.clone() });
    }
    require(
        state.config.twin_critics == config.twin_critics,
        "the checkpoint's twin_critics differs from the config's",
    )?;
    require(state.config.critic == config.critic, "the checkpoint's critic differs from the config's")?;
    let tensors = super::run::read_checkpoint_tensors(path)?;
    nets.actor.load(&tensors, "actor")?;
    nets.critic.load(&tensors, "critic")?;
    nets.actor_target.load(&tensors, "actor_target")?;
    nets.critic_target.load(&tensors, "critic_target")?;
    if let Some((twin, twin_target)) = &nets.twin {
        twin.load(&tensors, "critic2")?;
        twin_target.load(&tensors, "critic2_target")?;
    }
    Ok(state)
}

/// Trains a DDPG coach; writes the log and checkpoints under `paths`; returns the summary with
/// the learned actor. Stops early, after a checkpoint, when `stop` is set.
pub fn train(
    config: &DdpgConfig,
    paths: &RunPaths,
    resume: Option<&Path>,
    stop: &AtomicBool,
    bar: &ProgressBar,
) -> Result<TrainSummary> {
    require(config.envs >= 1 && config.batch_size >= 1, "envs and batch size must be at least 1")?;
    require(config.policy_delay >= 1, "policy_delay must be at least 1")?;
    require(config.target_noise >= 0.0 && config.target_noise_clip >= 0.0, "target noise must not be negative")?;
    config.env.check_deployable().map_err(TrainError::Config)?;
    let opponents = Opponents::parse(&config.opponents)?;
    let nets = build_nets(config)?;
    let adam = |lr| ParamsAdamW { lr, weight_decay: 0.0, ..ParamsAdamW::default() };
    let mut actor_opt = AdamW::new(nets.actor.vars(), adam(config.actor_learning_rate))?;
    let mut critic_opt = AdamW::new(nets.critic.vars(), adam(config.critic_learning_rate))?;
    let mut twin_opt = match &nets.twin {
        Some((twin, _)) => Some(AdamW::new(twin.vars(), adam(config.critic_learning_rate))?),
        None => None,
    };
    let (mut episode, mut total_steps, mut gradient_steps) = (0u32, 0u64, 0u64);
    let mut selection = Selection::default();
    if let Some(ckpt) = resume {
        let state = load_checkpoint(ckpt, config, &nets)?;
        (episode, total_steps, gradient_steps) = (state.episode, state.total_steps, state.gradient_steps);
        selection = state.selection;
    }
    let mut replay = Replay::new(config.replay_capacity, OBS_DIM, ACTION_DIM);
    let mut log = EpisodeLogger::open(&paths.log, resume.is_some())?;
    let started = Instant::now();
    let (steps_at_start, grads_at_start) = (total_steps, gradient_steps);
    let mut interrupted = false;
    let mut update_credit = 0.0f32;
    bar.set_position(u64::from(episode));
    while episode < config.episodes {
        // Each round draws from its own generator, so a resumed run plays the rounds it would have.
        let mut rng = super::run::round_rng(config.seed, episode);
        let n = config.envs.min((config.episodes - episode) as usize);
        let seeds: Vec<u64> = (0..n).map(|_| rng.random()).collect();
        let specs: Vec<_> = (0..n).map(|_| opponents.draw(&mut rng)).collect();
        let (mut envs, mut obs) = VecEnv::new(&config.env, &seeds, &specs);
        let mut noise = vec![OuNoise::new(config.ou_theta); n];
        let sigma = sigma_at(config, episode);
        let mut returns = vec![0.0f32; n];
        let mut counts = vec![[0u32; FORMATION_COUNT]; n];
        let mut goals = vec![(0u32, 0u32, 0u32); n];
        let mut terms = vec![RewardTerms::default(); n];
        let mut done = vec![false; n];
        let (mut critic_losses, mut actor_losses, mut twin_losses) = (Vec::new(), Vec::new(), Vec::new());
        let (mut values, mut targets) = (Vec::new(), Vec::new());
        while !done.iter().all(|d| *d) {
            let mut actions = Vec::with_capacity(n);
            for (o, noise) in obs.iter().zip(noise.iter_mut()) {
                let mu = nets.actor.forward_one(o)?;
                let eps = noise.sample(sigma, &mut rng);
                let a: [f32; ACTION_DIM] = std::array::from_fn(|k| (mu[k] + eps[k]).clamp(-1.0, 1.0));
                actions.push(a);
            }
            let formations: Vec<Formation> = actions.iter().map(|a| Formation::from_ddpg(*a)).collect();
            let steps = envs.step(&formations);
            for (i, s) in steps.iter().enumerate() {
                if done[i] {
                    continue;
                }
                let stored = if config.snap_actions { snapped_action(actions[i]) } else { actions[i] };
                // A match has no terminal state: its end is a time limit, so always bootstrap.
                replay.push(&obs[i], &stored, s.reward, &s.obs, false);
                returns[i] += s.reward;
                terms[i].add(&s.info.terms);
                counts[i][usize::from(formations[i].index())] += 1;
                goals[i].0 += u32::from(s.info.goals_for);
                goals[i].1 += u32::from(s.info.goals_against);
                goals[i].2 += u32::from(s.info.penalties);
                obs[i] = s.obs;
                done[i] = s.truncated;
                total_steps += 1;
                update_credit += config.updates_per_step;
            }
            while replay.len() >= config.learning_starts && update_credit >= 1.0 {
                update_credit -= 1.0;
                let batch = replay.sample(config.batch_size, &mut rng)?;
                let mut next_actions = nets.actor_target.forward(&batch.next_obs)?;
                if config.target_noise > 0.0 {
                    next_actions = smoothed(next_actions, config, &mut rng)?;
                }
                if config.snap_actions {
                    next_actions = snapped(next_actions)?;
                }
                let kind = config.critic;
                let mut next_q = kind.value(&nets.critic_target, &batch.next_obs, &next_actions)?;
                if let Some((_, twin_target)) = &nets.twin {
                    next_q = next_q.minimum(&kind.value(twin_target, &batch.next_obs, &next_actions)?)?;
                }
                let not_done = batch.dones.affine(-1.0, 1.0)?;
                let y = (&batch.rewards + (next_q * not_done)?.affine(f64::from(config.gamma), 0.0)?)?.detach();
                let q = kind.value(&nets.critic, &batch.obs, &batch.actions)?;
                values.push(q.mean_all()?.to_scalar::<f32>()?);
                targets.push(y.mean_all()?.to_scalar::<f32>()?);
                let critic_loss = (q - &y)?.sqr()?.mean_all()?;
                critic_opt.backward_step(&critic_loss)?;
                critic_losses.push(critic_loss.to_scalar::<f32>()?);
                if let (Some((twin, _)), Some(opt)) = (&nets.twin, twin_opt.as_mut()) {
                    let twin_loss = (kind.value(twin, &batch.obs, &batch.actions)? - &y)?.sqr()?.mean_all()?;
                    opt.backward_step(&twin_loss)?;
                    twin_losses.push(twin_loss.to_scalar::<f32>()?);
                }
                if gradient_steps % u64::from(config.policy_delay) == 0 {
                    let policy_actions = nets.actor.forward(&batch.obs)?;
                    let actor_loss = kind.value(&nets.critic, &batch.obs, &policy_actions)?.mean_all()?.neg()?;
                    actor_opt.backward_step(&actor_loss)?;
                    nets.actor_target.soft_update(&nets.actor, config.tau)?;
                    nets.critic_target.soft_update(&nets.critic, config.tau)?;
                    if let Some((twin, twin_target)) = &nets.twin {
                        twin_target.soft_update(twin, config.tau)?;
                    }
                    actor_losses.push(actor_loss.to_scalar::<f32>()?);
                }
                gradient_steps += 1;
            }
        }
        let mean = |v: &[f32]| if v.is_empty() { 0.0 } else { v.iter().sum::<f32>() / v.len() as f32 };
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
                loss: mean(&critic_losses),
                actor_loss: Some(mean(&actor_losses)),
                second_critic_loss: nets.twin.as_ref().map(|_| mean(&twin_losses)),
                value_mean: mean(&values),
                td_target_mean: mean(&targets),
                exploration: sigma,
                formation_counts: counts[i],
                total_steps,
                gradient_steps,
                wall_seconds: started.elapsed().as_secs_f64(),
            };
            log.write(&entry)?;
            bar.set_message(format!(
                "return {:7.1} goals {}–{} penalties {} σ {:.2} critic {:.2} actor {:.2}",
                entry.episode_return,
                entry.goals_for,
                entry.goals_against,
                entry.penalties,
                sigma,
                entry.loss,
                entry.actor_loss.unwrap_or(0.0)
            ));
        }
        let before = episode;
        episode += n as u32;
        bar.set_position(u64::from(episode));
        if config.selection.due(before, episode) {
            let spec = nets.actor.to_spec(Mapping::Ddpg)?;
            let trial = selection.try_network(&config.selection, episode, &spec, &opponents.0, config.env.half_secs)?;
            bar.suspend(|| eprintln!("{}", trial.describe()));
        }
        let stopping = stop.load(Ordering::SeqCst);
        let checkpoint_due =
            config.checkpoint_every > 0 && episode / config.checkpoint_every != before / config.checkpoint_every;
        if checkpoint_due || stopping || episode >= config.episodes {
            let state = Checkpoint {
                algorithm: "ddpg".into(),
                config: config.clone(),
                episode,
                total_steps,
                gradient_steps,
                selection: selection.clone(),
            };
            save_checkpoint(&paths.checkpoint, &nets, &state)?;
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
        spec: Some(selection.chosen(nets.actor.to_spec(Mapping::Ddpg)?)),
        trials: selection.trials,
    })
}

#[cfg(test)]
mod tests;
