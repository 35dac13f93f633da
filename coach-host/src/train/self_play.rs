//! Self-play: one simulated match in which both teams are learners, yellow's coach against
//! blue's, each given its formation by its own agent.
//!
//! Both teams are [`Team::learner`]s with the same decision interval, started together and
//! started over together at half time, so their decisions fall on the same frames: a step plays
//! from one shared decision to the frame before the next, exactly as [`CoachEnv::step`] does for
//! one learner, and returns each team's observation, reward and events from its own side (its
//! own frame, its own goals). The rewards are coach-core's terms, one set per team; with the
//! default weights a goal is worth the same to the scorer as it costs the conceder, but the
//! ball-potential terms of the two teams need not cancel exactly (each sees the ball through its
//! own vision noise). Every episode ends by the clock ([`Step::truncated`]).
//!
//! [`CoachEnv::step`]: super::env::CoachEnv::step

use coach_core::formation::Formation;
use coach_core::observation::{OBS_DIM, Observation};
use coach_core::world::TeamColor;

use super::env::{EnvConfig, FrameStart, Step, StepInfo};
use crate::sim::game::Match;
use crate::team::Team;

/// The two teams, in the order every pair in this module lists them.
pub const TEAMS: [TeamColor; 2] = [TeamColor::Yellow, TeamColor::Blue];

/// A match between two learners.
pub struct SelfPlayEnv {
    config: EnvConfig,
    game: Match,
    obs: [Observation; 2],
}

impl SelfPlayEnv {
    /// A fresh environment: `reset` has already been called with `seed`; returns the first
    /// observations, yellow's then blue's.
    pub fn new(config: EnvConfig, seed: u64) -> (SelfPlayEnv, [Observation; 2]) {
        let game = start(&config, seed);
        let mut env = SelfPlayEnv { config, game, obs: [[0.0; OBS_DIM]; 2] };
        env.refresh_observations();
        let first = env.obs;
        (env, first)
    }

    /// Starts a new episode with `seed`; returns yellow's and blue's first observations.
    pub fn reset(&mut self, seed: u64) -> [Observation; 2] {
        self.game = start(&self.config, seed);
        self.obs = [[0.0; OBS_DIM]; 2];
        self.refresh_observations();
        self.obs
    }

    /// The match being played.
    pub fn game(&self) -> &Match {
        &self.game
    }

    /// The latest observations, yellow's then blue's.
    pub fn observations(&self) -> &[Observation; 2] {
        &self.obs
    }

    fn refresh_observations(&mut self) {
        for (slot, color) in self.obs.iter_mut().zip(TEAMS) {
            let world = self.game.world(color);
            if let Some(obs) = world.and_then(|w| self.game.team(color).coach().preview(&w, &self.game.info(color))) {
                *slot = obs;
            }
        }
    }

    /// Plays one decision interval with yellow's and blue's formations; returns each team's
    /// step, yellow's then blue's.
    pub fn step(&mut self, formations: [Formation; 2]) -> [Step; 2] {
        let [yellow, blue] = formations;
        let weights = &self.config.reward;
        let mut infos = [
            StepInfo::impose(&mut self.game, TeamColor::Yellow, yellow, weights),
            StepInfo::impose(&mut self.game, TeamColor::Blue, blue, weights),
        ];
        let episode = self.config.episode;
        while !episode.over(&self.game) {
            let before = TEAMS.map(|color| FrameStart::of(&self.game, color));
            let restart = self.game.step().is_some();
            for (info, start) in infos.iter_mut().zip(&before) {
                info.add_frame(&start.outcome(&self.config.reward, &self.game, restart));
            }
            if TEAMS.iter().any(|&color| self.game.team(color).coach().decision_due()) {
                break;
            }
        }
        let truncated = episode.over(&self.game);
        self.refresh_observations();
        let step = |i: usize, info: StepInfo| Step { obs: self.obs[i], reward: info.terms.total(), truncated, info };
        let [yellow, blue] = infos;
        [step(0, yellow), step(1, blue)]
    }
}

fn start(config: &EnvConfig, seed: u64) -> Match {
    let (match_config, coach_config) = config.match_and_coach(seed);
    Match::new(match_config, Team::learner(coach_config), Team::learner(coach_config))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::env::EpisodeLength;

    fn short() -> EnvConfig {
        EnvConfig { half_secs: 10.0, episode: EpisodeLength::Half, ..EnvConfig::default() }
    }

    #[test]
    fn goals_are_seen_from_both_sides_and_the_episode_ends_by_the_clock() {
        let (mut env, first) = SelfPlayEnv::new(short(), 3);
        assert_ne!(first[0], first[1], "each team sees the match from its own side");
        let (mut scored, mut conceded, mut steps) = ([0u32; 2], [0u32; 2], 0);
        loop {
            let [y, b] = env.step([Formation::HEAVILY_OFFENSIVE, Formation::BALANCED]);
            steps += 1;
            for (i, s) in [&y, &b].into_iter().enumerate() {
                scored[i] += u32::from(s.info.goals_for);
                conceded[i] += u32::from(s.info.goals_against);
            }
            assert_eq!(y.truncated, b.truncated);
            assert_eq!(y.info.frames, b.info.frames, "both teams decide on the same frames");
            if y.truncated {
                break;
            }
        }
        assert_eq!((scored[0], conceded[0]), (conceded[1], scored[1]));
        assert_eq!(scored[0], u32::from(env.game().referee().goals(TeamColor::Yellow)));
        assert!((9..=11).contains(&steps), "{steps} one-second decisions in a 10 s half");
    }

    #[test]
    fn a_seed_replays_the_same_match() {
        let play = |seed| {
            let (mut env, _) = SelfPlayEnv::new(short(), seed);
            (0..5u8)
                .map(|i| env.step([Formation::from_index(i).unwrap(), Formation::BALANCED])[1].obs[0].to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(play(11), play(11));
    }
}
