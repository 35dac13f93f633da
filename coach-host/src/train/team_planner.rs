//! The rollout planner as a team (`planner[:TEAM]`): at each of its decisions it rebuilds a
//! match from what its coach loop was given ([`CoachEnv::from_world`]: the world in its team
//! frame, the score and the clock, its formation in force), with a guess of the opponent, and
//! plays the formation the [`Planner`] finds best on it, trying each for one decision (1 s).
//! Ball-coach is its base: with a horizon of one decision no base plays in a rollout, and
//! ball-coach's choice only stands where no formation earns more ([`best`]).
//!
//! [`best`]: super::planner::best
//!
//! It knows what a deployed coach knows, no more: not the field's true state, the referee's
//! timers, the opponent's policy or the noise to come. The 1 s horizon is the one that did best
//! rebuilt from vision (`docs/experiments.md`). It reads the clock in 300 s halves, the rules'
//! length: in shorter matches it takes itself for earlier in the half than it is, which only
//! matters to rollouts that would reach half or full time. Its noise is drawn from a fixed seed
//! and the count of decisions since the last reset, so a match it plays is as deterministic as
//! any other.
//!
//! Cost: 27 rollouts of one decision interval a decision, about 10 ms on the two cores. The team
//! plans four frames before each decision ([`crate::team::planning`]); under `coach run` on a
//! thread of its own, so no frame's commands wait on it unless it takes longer than four frames
//! (then for 8 ms at most).

use coach_core::ball_policy::BallPolicy;
use coach_core::formation::Formation;
use coach_core::observation::MatchInfo;
use coach_core::world::World;

use super::env::{CoachEnv, EnvConfig};
use super::planner::{Planner, RolloutBase};
use crate::team::{FormationPlanner, PlanJob, Team, TeamPolicy};

/// Decisions a rollout lasts.
pub const HORIZON_DECISIONS: u32 = 1;

/// Where a planning team's model draws its noise from.
const SEED: u64 = 0x7ea_3f1a_2c0e;

/// A [`FormationPlanner`] that plans on matches rebuilt from its team's world.
#[derive(Clone, Debug)]
pub struct TeamPlanner {
    planner: Planner,
    opponent: Team,
    config: EnvConfig,
    decisions: u64,
}

impl TeamPlanner {
    /// A planner guessing its opponent plays `opponent` (a team before its match).
    pub fn new(opponent: Team) -> TeamPlanner {
        let base = RolloutBase::Policy(Box::new(TeamPolicy::Ball(BallPolicy::new())));
        let planner = Planner::new(base, HORIZON_DECISIONS).without_foresight(SEED);
        TeamPlanner { planner, opponent, config: EnvConfig::default(), decisions: 0 }
    }

    /// The match this planner would rebuild for its next decision.
    pub fn model(&self, world: &World, info: &MatchInfo, in_force: Formation) -> CoachEnv {
        let seed = SEED ^ self.decisions.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        CoachEnv::from_world(&self.config, world, info, in_force, &self.opponent, seed)
    }
}

impl FormationPlanner for TeamPlanner {
    fn prepare(&mut self, world: &World, info: &MatchInfo, in_force: Formation) -> PlanJob {
        let model = self.model(world, info, in_force);
        self.decisions += 1;
        let prepared = self.planner.prepare(&model);
        Box::new(move || prepared.run().formation)
    }

    fn reset(&mut self) {
        self.planner.reset();
        self.decisions = 0;
    }

    fn boxed_clone(&self) -> Box<dyn FormationPlanner> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::game::{Match, MatchConfig};
    use crate::team::TeamSpec;
    use coach_core::world::TeamColor;

    #[test]
    fn a_planning_team_plays_what_its_planner_finds_on_the_match_it_rebuilt() {
        let mut unlike_the_default = 0;
        for seed in 0..6 {
            let config = EnvConfig { half_secs: 6.0, ..EnvConfig::default() };
            let (mut env, _) = CoachEnv::new(config, seed, &TeamSpec::Fixed(Formation::OFFENSIVE));
            for _ in 0..3 {
                env.step(Formation::BALANCED);
            }
            let me = env.learner();
            let (world, info) = (env.game().world(me).unwrap(), env.game().info(me));
            let planner = TeamPlanner::new(TeamSpec::BallCoach.build());
            let expected = planner.planner.clone().plan(&planner.model(&world, &info, Formation::BALANCED)).formation;
            let mut team = TeamSpec::Planner(Box::new(TeamSpec::BallCoach)).build();
            assert_eq!(team.name(), "planner");
            let out = team.tick(0, Ok(&world), &info);
            assert_eq!(out.formation, expected, "its first decision is its planner's answer (seed {seed})");
            unlike_the_default += usize::from(expected != Formation::BALANCED);
        }
        assert!(unlike_the_default > 0, "some answer differs from the imposed policy's default");
    }

    #[test]
    fn a_match_with_a_planning_team_is_deterministic_and_it_changes_formation() {
        let play = || {
            let spec: TeamSpec = "planner".parse().unwrap();
            let mut game = Match::new(MatchConfig::timed(3, 10.0), spec.build(), TeamSpec::BallCoach.build());
            let mut formations = std::collections::BTreeSet::new();
            while !game.finished() {
                game.step();
                formations.insert(game.team(TeamColor::Yellow).formation());
            }
            (game.result().digest, formations.len())
        };
        let (digest, formations) = play();
        assert_eq!(play().0, digest);
        assert!(formations > 1, "it plans: {formations} formation(s)");
    }
}
