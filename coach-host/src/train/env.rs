//! The coach's training environment: one simulated match seen as a reinforcement-learning task.
//!
//! `reset(seed, opponent)` starts a match and returns the first observation; `step(formation)`
//! hands the learner's formation to its coach loop for one decision interval (60 frames by
//! default, the paper's one decision a second), plays those frames and returns the next
//! observation, the reward, whether the episode ended, and what happened.
//!
//! The learner is a [`Team`] like every other: coach-core's coach loop, whose decisions answer
//! the imposed formation ([`Team::learner`]). So it observes, decides, sanitises its wheel
//! speeds, and starts over at half time exactly as `coach run` does, and the observation a step
//! returns is the one its next decision is given ([`Coach::preview`]). A step ends early where
//! the loop decides early: at the first frame of the second half, after the half-time reset.
//! The reward comes from coach-core's reward terms: the ball-potential gradient each frame, plus
//! goals and penalties as the referee called them.
//!
//! A match ends only by its clock, so every episode ends in a time limit: [`Step::truncated`],
//! never a terminal state. A learner must bootstrap from the last observation (it carries the
//! time left), as CleanRL's trainers do with gymnasium's `truncated`. A [`VecEnv`] steps several
//! environments over the cores.

use coach_core::coach::{Coach, CoachConfig};
use coach_core::formation::{FORMATION_COUNT, Formation};
use coach_core::observation::{OBS_DIM, Observation};
use coach_core::reward::{self, FrameEvents, RewardTerms, RewardWeights};
use coach_core::world::TeamColor;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::sim::dropout::Dropout;
use crate::sim::game::{Match, MatchConfig};
use crate::sim::latency::MAX_LATENCY_FRAMES;
use crate::sim::referee::RefereeConfig;
use crate::team::{Team, TeamSpec};
use coach_core::vision_lead::MAX_LEAD_US;

mod rebuilt;

/// How long an episode lasts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeLength {
    /// The first half of a match.
    Half,
    /// A whole match: both halves, the sides changed at half time.
    Match,
}

/// How the environment plays.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvConfig {
    /// Length of each half, seconds (VSSS: 300).
    pub half_secs: f32,
    /// Whether an episode is a half or a whole match.
    pub episode: EpisodeLength,
    /// Frames between two decisions (the paper: 60, one a second).
    pub decision_frames: u32,
    /// Weights of the reward terms (defaults: the paper's event weights; see
    /// [`RewardWeights`]).
    pub reward: RewardWeights,
    /// Standard deviation of the simulated vision noise on positions, metres.
    pub vision_position_sd: f32,
    /// Objects missing from the simulated vision frames of training matches (off when absent),
    /// which both teams see through coach-core's vision hold, as `coach run` does. The trials
    /// that pick the network shipped play without it.
    #[serde(default, skip_serializing_if = "Dropout::is_off")]
    pub vision_dropout: Dropout,
    /// Frames between the camera taking a frame of a training match and both teams receiving it
    /// (0 when absent; at most [`MAX_LATENCY_FRAMES`]). The trials play without it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub vision_latency_frames: u32,
    /// How far both teams of a training match, the learner included, carry each world forward
    /// before acting on it, microseconds ([`coach_core::vision_lead`]; 0 when absent; at most
    /// [`MAX_LEAD_US`]). A model trained with a lead is meant to be run with it (`coach run
    /// --vision-lead-ms`). The trials play without it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub vision_lead_us: u64,
}

fn is_zero<T: Default + PartialEq>(value: &T) -> bool {
    *value == T::default()
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            half_secs: 300.0,
            episode: EpisodeLength::Match,
            decision_frames: 60,
            reward: RewardWeights::default(),
            vision_position_sd: MatchConfig::default().vision_position_sd,
            vision_dropout: Dropout::OFF,
            vision_latency_frames: 0,
            vision_lead_us: 0,
        }
    }
}

impl EpisodeLength {
    /// Whether an episode of this length is over in `game`.
    pub fn over(self, game: &Match) -> bool {
        match self {
            EpisodeLength::Half => game.referee().half() >= 2 || game.finished(),
            EpisodeLength::Match => game.finished(),
        }
    }
}

impl EnvConfig {
    /// Refuses a vision that cannot be played: a dropout [`Dropout::check`] refuses, a latency
    /// over [`MAX_LATENCY_FRAMES`] or a lead over [`MAX_LEAD_US`].
    pub fn check_playable(&self) -> Result<(), String> {
        self.vision_dropout.check()?;
        if self.vision_latency_frames > MAX_LATENCY_FRAMES {
            return Err(format!(
                "vision_latency_frames is {}, more than the longest latency, {MAX_LATENCY_FRAMES} frames",
                self.vision_latency_frames
            ));
        }
        if self.vision_lead_us > MAX_LEAD_US {
            return Err(format!(
                "a vision lead of {} ms is more than the longest lead, {} ms",
                self.vision_lead_us as f64 / 1000.0,
                MAX_LEAD_US / 1000
            ));
        }
        Ok(())
    }

    /// Refuses what cannot be played ([`EnvConfig::check_playable`]) or a trained
    /// model could not be deployed with. Every team, `coach run` included, plays coach-core's
    /// coach loop at its default decision interval
    /// ([`DECISION_INTERVAL`](coach_core::coach::DECISION_INTERVAL) frames), and a model does
    /// not carry another: one trained at a different interval would be played at one it never
    /// saw.
    pub fn check_deployable(&self) -> Result<(), String> {
        self.check_playable()?;
        let deployed = coach_core::coach::DECISION_INTERVAL;
        if self.decision_frames as usize == deployed {
            Ok(())
        } else {
            Err(format!(
                "env.decision_frames is {}, but play, eval, the trials and `coach run` decide every {deployed} frames: train at {deployed}",
                self.decision_frames
            ))
        }
    }

    /// The match an episode of seed `seed` plays, and the coach-loop settings of a learner in it.
    pub fn match_and_coach(&self, seed: u64) -> (MatchConfig, CoachConfig) {
        let match_config = MatchConfig {
            seed,
            referee: RefereeConfig { half_secs: self.half_secs, ..RefereeConfig::default() },
            vision_position_sd: self.vision_position_sd,
            vision_dropout: self.vision_dropout,
            vision_latency_frames: self.vision_latency_frames,
            vision_lead_us: [self.vision_lead_us; 2],
            ..MatchConfig::default()
        };
        (match_config, CoachConfig { decision_interval: self.decision_frames, ..CoachConfig::default() })
    }
}

/// What happened during one step, for logs and statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StepInfo {
    /// Goals the learner scored this step.
    pub goals_for: u16,
    /// Goals the learner conceded this step.
    pub goals_against: u16,
    /// Penalties called against the learner this step.
    pub penalties: u16,
    /// The reward, term by term.
    pub terms: RewardTerms,
    /// Frames played.
    pub frames: u32,
}

impl StepInfo {
    /// Hands `formation` to learner `color`'s coach loop, whose next decision (the step's first
    /// frame) puts it in force; the step's info so far: the charge for the roles it changes.
    pub fn impose(game: &mut Match, color: TeamColor, formation: Formation, weights: &RewardWeights) -> StepInfo {
        let in_force = game.team(color).formation();
        game.team_mut(color).impose(formation);
        let mut info = StepInfo::default();
        info.terms.add(&reward::role_change_reward(weights, in_force, formation));
        info
    }

    /// Adds one frame's outcome.
    pub fn add_frame(&mut self, (terms, events): &(RewardTerms, FrameEvents)) {
        self.terms.add(terms);
        self.goals_for += u16::from(events.goals_scored);
        self.goals_against += u16::from(events.goals_conceded);
        self.penalties += u16::from(events.penalties_committed);
        self.frames += 1;
    }
}

/// One team's side of the match just before a frame: the referee's counts and the ball where
/// the team sees it.
#[derive(Clone, Copy, Debug)]
pub struct FrameStart {
    team: TeamColor,
    goals_for: u16,
    goals_against: u16,
    penalties: u16,
    faults: u16,
    ball: Option<coach_core::field::Vec2>,
}

impl FrameStart {
    /// Team `team`'s side of `game` now.
    pub fn of(game: &Match, team: TeamColor) -> FrameStart {
        let referee = game.referee();
        FrameStart {
            team,
            goals_for: referee.goals(team),
            goals_against: referee.goals(team.other()),
            penalties: referee.penalties(team),
            faults: referee.attack_faults(team),
            ball: game.world_now(team).map(|w| w.ball.pos),
        }
    }

    /// What the frame just played earned the team: coach-core's reward terms and the events
    /// behind them, the ball's progress judged on the camera's frames of now
    /// ([`Match::world_now`]), not on the late ones the teams receive. A restart teleports the
    /// ball, which is no progress of the team's.
    pub fn outcome(&self, weights: &RewardWeights, game: &Match, restart: bool) -> (RewardTerms, FrameEvents) {
        let referee = game.referee();
        let counted = |now: u16, then: u16| u8::try_from(now.saturating_sub(then)).unwrap_or(u8::MAX);
        let events = FrameEvents {
            goals_scored: counted(referee.goals(self.team), self.goals_for),
            goals_conceded: counted(referee.goals(self.team.other()), self.goals_against),
            penalties_committed: counted(referee.penalties(self.team), self.penalties),
            attack_faults: counted(referee.attack_faults(self.team), self.faults),
        };
        let (from, to) = match (restart, self.ball, game.world_now(self.team)) {
            (false, Some(b), Some(w)) => (b, w.ball.pos),
            _ => (Default::default(), Default::default()),
        };
        let dt = referee.config().frame_dt;
        (reward::frame_reward(weights, from, to, dt, events), events)
    }
}

/// The result of one step.
#[derive(Clone, Debug)]
pub struct Step {
    /// The observation the learner's next decision is given.
    pub obs: Observation,
    /// The reward earned during the step.
    pub reward: f32,
    /// Whether the episode ended by its time limit (every episode does; see the module doc).
    pub truncated: bool,
    /// What happened.
    pub info: StepInfo,
}

/// One training environment: the learner against one opponent, in one match at a time. A clone
/// steps on exactly as the original would, so a planner can try each formation from here.
#[derive(Clone)]
pub struct CoachEnv {
    config: EnvConfig,
    learner: TeamColor,
    game: Match,
    obs: Observation,
}

fn learner_color(seed: u64) -> TeamColor {
    if seed.is_multiple_of(2) { TeamColor::Yellow } else { TeamColor::Blue }
}

impl CoachEnv {
    /// A fresh environment: `reset` has already been called with `seed` and `opponent`.
    pub fn new(config: EnvConfig, seed: u64, opponent: &TeamSpec) -> (CoachEnv, Observation) {
        let learner = learner_color(seed);
        let game = Self::start(&config, seed, opponent, learner);
        let mut env = CoachEnv { config, learner, game, obs: [0.0; OBS_DIM] };
        env.obs = env.next_observation().unwrap_or([0.0; OBS_DIM]);
        let first = env.obs;
        (env, first)
    }

    fn start(config: &EnvConfig, seed: u64, opponent: &TeamSpec, learner: TeamColor) -> Match {
        let (match_config, coach_config) = config.match_and_coach(seed);
        let learner_team = Team::learner(coach_config);
        let (yellow, blue) = match learner {
            TeamColor::Yellow => (learner_team, opponent.build()),
            TeamColor::Blue => (opponent.build(), learner_team),
        };
        Match::new(match_config, yellow, blue)
    }

    /// Starts a new episode against `opponent`; the learner plays yellow for even seeds, blue
    /// for odd ones.
    pub fn reset(&mut self, seed: u64, opponent: &TeamSpec) -> Observation {
        self.learner = learner_color(seed);
        self.game = Self::start(&self.config, seed, opponent, self.learner);
        self.obs = self.next_observation().unwrap_or([0.0; OBS_DIM]);
        self.obs
    }

    /// What the learner's next decision will be given, if the next frame brings one and vision
    /// shows the learner its world.
    fn next_observation(&self) -> Option<Observation> {
        let me = self.learner;
        let world = self.game.world(me)?;
        self.game.team(me).coach().preview(&world, &self.game.info(me))
    }

    /// The current observation.
    pub fn observation(&self) -> &Observation {
        &self.obs
    }

    /// The match being played.
    pub fn game(&self) -> &Match {
        &self.game
    }

    /// The learner's coach loop.
    pub fn learner_coach(&self) -> &Coach<crate::team::TeamPolicy> {
        self.game.team(self.learner).coach()
    }

    /// Rearranges the field by hand (scripted situations in tests).
    pub fn arrange(&mut self, place: impl FnOnce(&mut crate::sim::physics::Physics)) {
        self.game.arrange(place);
        if let Some(obs) = self.next_observation() {
            self.obs = obs;
        }
    }

    /// The opponent plays `policy` from its next decision on ([`Team::replace_policy`]).
    pub fn replace_opponent_policy(&mut self, policy: crate::team::TeamPolicy) {
        self.game.team_mut(self.learner.other()).replace_policy(policy);
    }

    /// Draws the match's vision noise from `seed` from here on ([`Match::reseed_vision`]).
    pub fn reseed_vision(&mut self, seed: u64) {
        self.game.reseed_vision(seed);
    }

    /// The learner's colour this episode.
    pub fn learner(&self) -> TeamColor {
        self.learner
    }

    /// Plays one decision interval with `formation` handed to the learner: from its next
    /// decision to the frame before the one after.
    pub fn step(&mut self, formation: Formation) -> Step {
        let me = self.learner;
        let mut info = StepInfo::impose(&mut self.game, me, formation, &self.config.reward);
        let episode = self.config.episode;
        while !episode.over(&self.game) {
            let before = FrameStart::of(&self.game, me);
            let restart = self.game.step().is_some();
            info.add_frame(&before.outcome(&self.config.reward, &self.game, restart));
            if self.game.team(me).coach().decision_due() {
                break;
            }
        }
        let truncated = episode.over(&self.game);
        if let Some(obs) = self.next_observation() {
            self.obs = obs;
        }
        Step { obs: self.obs, reward: info.terms.total(), truncated, info }
    }
}

/// Several environments stepped together over the cores.
pub struct VecEnv {
    envs: Vec<CoachEnv>,
}

impl VecEnv {
    /// `count` environments, the i-th reset with `seeds[i]` and `opponents[i]`.
    pub fn new(config: &EnvConfig, seeds: &[u64], opponents: &[TeamSpec]) -> (VecEnv, Vec<Observation>) {
        let (envs, obs) = seeds.iter().zip(opponents).map(|(s, o)| CoachEnv::new(config.clone(), *s, o)).unzip();
        (VecEnv { envs }, obs)
    }

    /// The environments.
    pub fn envs(&mut self) -> &mut [CoachEnv] {
        &mut self.envs
    }

    /// Steps every environment with its own formation, in parallel.
    pub fn step(&mut self, formations: &[Formation]) -> Vec<Step> {
        self.envs.par_iter_mut().zip(formations.par_iter()).map(|(env, f)| env.step(*f)).collect()
    }
}

/// Counts of each formation chosen, by action index.
pub type FormationCounts = [u32; FORMATION_COUNT];

#[cfg(test)]
mod tests;
