//! Picking the network a run ships: trials of the learner, frozen and greedy, during training.
//!
//! A trainer's last network is not its best: a DDQN learner can settle on a formation without a
//! goalkeeper late in a run, and the last episodes' returns are too noisy to tell. So every
//! [`SelectionConfig::every_episodes`] episodes the current network plays a trial, exactly as
//! `coach eval` plays it (the same coach loop, whole matches, colours alternating), against each
//! training opponent, and the network with the best trial score is the one written out. The score
//! is the mean over opponents of the mean goal difference, so every opponent weighs the same
//! whatever its goal rate.
//!
//! Trials use their own seeds ([`SelectionConfig::seed`], the same at every trial, so trials
//! compare networks and not luck), away from `coach eval`'s 1 000 000 + i; a network chosen on
//! them is still judged on seeds it never met.

use std::path::PathBuf;
use std::sync::Arc;

use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};

use super::error::{Result, TrainError};
use crate::eval::{play_against, summarize};
use crate::learned::OwnedMlp;
use crate::model::spec::MlpSpec;
use crate::sim::game::MatchConfig;
use crate::team::{LearnedSpec, TeamSpec};

/// How a run picks the network it ships.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectionConfig {
    /// Episodes between two trials (0: no trials, the last network is shipped).
    pub every_episodes: u32,
    /// Matches against each opponent in a trial.
    pub matches: u32,
    /// Seed of a trial's first match; match i uses seed + i.
    pub seed: u64,
}

impl Default for SelectionConfig {
    fn default() -> Self {
        SelectionConfig { every_episodes: 0, matches: 8, seed: 500_000 }
    }
}

impl SelectionConfig {
    /// Whether a trial falls between episode counts `before` (exclusive) and `after` (inclusive).
    pub fn due(&self, before: u32, after: u32) -> bool {
        self.every_episodes > 0 && self.matches > 0 && after / self.every_episodes != before / self.every_episodes
    }
}

/// One trial's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// Episodes trained when the trial was played.
    pub episode: u32,
    /// Mean goal difference (learner − opponent) against each opponent, in the config's order.
    pub goal_difference: Vec<(String, f64)>,
    /// The mean of those: what trials are ranked by.
    pub score: f64,
}

impl Trial {
    /// One line for the terminal: the score, then each opponent's goal difference.
    pub fn describe(&self) -> String {
        let each: Vec<String> = self.goal_difference.iter().map(|(o, d)| format!("{o} {d:+.2}")).collect();
        format!("trial at episode {}: score {:+.2} ({})", self.episode, self.score, each.join(", "))
    }
}

/// The trials of a run so far and the best network they found.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// Every trial, oldest first.
    pub trials: Vec<Trial>,
    /// The best trial's network so far.
    pub best: Option<Best>,
}

/// The network of the best trial so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Best {
    /// Episodes trained when it was tried.
    pub episode: u32,
    /// Its trial score.
    pub score: f64,
    /// The network.
    pub network: MlpSpec,
}

impl Selection {
    /// Plays a trial of `spec` against each of `opponents` (half length `half_secs`) and keeps
    /// the network if it scores above every earlier one; returns the trial.
    pub fn try_network(
        &mut self,
        config: &SelectionConfig,
        episode: u32,
        spec: &MlpSpec,
        opponents: &[TeamSpec],
        half_secs: f32,
    ) -> Result<&Trial> {
        let trial = play_trial(config, episode, spec, opponents, half_secs)?;
        if self.best.as_ref().is_none_or(|best| trial.score > best.score) {
            self.best = Some(Best { episode, score: trial.score, network: spec.clone() });
        }
        self.trials.push(trial);
        Ok(self.trials.last().expect("a trial was just pushed"))
    }

    /// The network to ship: the best trial's, or `last` when no trial was played.
    pub fn chosen(&self, last: MlpSpec) -> MlpSpec {
        self.best.as_ref().map_or(last, |best| best.network.clone())
    }
}

/// Plays one trial of `spec`, without keeping anything.
pub fn play_trial(
    config: &SelectionConfig,
    episode: u32,
    spec: &MlpSpec,
    opponents: &[TeamSpec],
    half_secs: f32,
) -> Result<Trial> {
    let origin = PathBuf::from(format!("the learner at episode {episode}"));
    let policy = OwnedMlp::from_spec(spec, &origin).map_err(TrainError::Trial)?;
    let learner = TeamSpec::Learned(LearnedSpec { path: origin, policy: Arc::new(policy) });
    let hidden = ProgressBar::hidden();
    let goal_difference: Vec<(String, f64)> = opponents
        .iter()
        .map(|opponent| {
            let outcomes =
                play_against(&learner, opponent, config.matches, MatchConfig::timed(config.seed, half_secs), &hidden);
            let s = summarize(&opponent.to_string(), &outcomes);
            (s.opponent, s.team_mean - s.opp_mean)
        })
        .collect();
    let score = goal_difference.iter().map(|(_, d)| d).sum::<f64>() / goal_difference.len().max(1) as f64;
    Ok(Trial { episode, goal_difference, score })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spec::{Mapping, standard_activations};
    use coach_core::formation::Formation;

    fn random_net(seed: u64) -> MlpSpec {
        let dims = [coach_core::observation::OBS_DIM, 16, 27];
        MlpSpec::random(&dims, &standard_activations(2, Mapping::QValues), Mapping::QValues, seed).unwrap()
    }

    #[test]
    fn trials_fall_every_so_many_episodes_and_never_when_off() {
        let c = SelectionConfig { every_episodes: 100, ..SelectionConfig::default() };
        assert!(!c.due(0, 2) && !c.due(98, 99));
        assert!(c.due(98, 100) && c.due(99, 101) && c.due(198, 200));
        let off = SelectionConfig { every_episodes: 0, ..SelectionConfig::default() };
        assert!(!off.due(0, 100) && !off.due(99, 100));
    }

    #[test]
    fn a_trial_plays_every_opponent_and_the_best_network_is_kept() {
        let config = SelectionConfig { every_episodes: 1, matches: 2, seed: 7 };
        let opponents = [TeamSpec::Fixed(Formation::BALANCED), TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE)];
        let mut selection = Selection::default();
        let (first, second) = (random_net(1), random_net(2));
        let a = selection.try_network(&config, 10, &first, &opponents, 20.0).unwrap().clone();
        assert_eq!(
            a.goal_difference.iter().map(|(o, _)| o.as_str()).collect::<Vec<_>>(),
            ["balanced", "heavily-offensive"]
        );
        assert!((a.score - (a.goal_difference[0].1 + a.goal_difference[1].1) / 2.0).abs() < 1e-12);
        assert_eq!(selection.best.as_ref().map(|b| b.episode), Some(10), "the first trial is the best so far");
        let b = selection.try_network(&config, 20, &second, &opponents, 20.0).unwrap().clone();
        let winner = if b.score > a.score { (20, &second) } else { (10, &first) };
        let best = selection.best.as_ref().unwrap();
        assert_eq!((best.episode, &best.network, best.score), (winner.0, winner.1, a.score.max(b.score)));
        assert_eq!(selection.trials.len(), 2);
        assert!(a.describe().starts_with("trial at episode 10: score "), "{}", a.describe());
        assert_eq!(&selection.chosen(random_net(3)), winner.1);
        assert_eq!(Selection::default().chosen(random_net(3)), random_net(3), "no trial: the last network");
    }

    #[test]
    fn the_same_network_on_the_same_seeds_scores_the_same() {
        let config = SelectionConfig { every_episodes: 1, matches: 2, seed: 11 };
        let opponents = [TeamSpec::BallCoach];
        let net = random_net(4);
        let a = play_trial(&config, 1, &net, &opponents, 15.0).unwrap();
        let b = play_trial(&config, 2, &net, &opponents, 15.0).unwrap();
        assert_eq!(a.goal_difference, b.goal_difference);
    }
}
