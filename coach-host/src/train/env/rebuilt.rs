//! A training environment rebuilt from what the learner's coach knows of its match: the model a
//! planner deployed on the strategy computer could build, where [`CoachEnv`]'s clone is the
//! whole match, hidden state and all.

use coach_core::coach::CoachConfig;
use coach_core::world::TeamColor;

use super::CoachEnv;
use crate::sim::game::Match;
use crate::sim::referee::Referee;
use crate::team::Team;

impl CoachEnv {
    /// What the learner's coach knows of this match, as a new environment: the field as the
    /// learner's last vision frame shows it, and the clock, sides and score ([`Match::resumed`]),
    /// with `opponent` (a team as it stands before a match) in place of the opponent. The
    /// learner's coach starts over holding the formation in force, the opponent's starts over, the
    /// referee's foul timers start at zero and the vision noise is drawn from `seed`; the motors,
    /// the ball's spin and rapier's contacts are not carried over.
    pub fn rebuilt(&self, opponent: &Team, seed: u64) -> CoachEnv {
        let (match_config, coach_config) = self.config.match_and_coach(seed);
        let in_force = self.learner_coach().formation();
        let learner = Team::learner(CoachConfig { initial_formation: in_force, ..coach_config });
        let (yellow, blue) = match self.learner {
            TeamColor::Yellow => (learner, opponent.clone()),
            TeamColor::Blue => (opponent.clone(), learner),
        };
        let watched = self.game.referee();
        let goals = [TeamColor::Yellow, TeamColor::Blue].map(|color| watched.goals(color));
        let referee = Referee::resumed(*watched.config(), watched.frames(), watched.side(TeamColor::Yellow), goals);
        let game = Match::resumed(match_config, yellow, blue, self.game.raw_frame(), referee);
        let mut env = CoachEnv { config: self.config.clone(), learner: self.learner, game, obs: self.obs };
        if let Some(obs) = env.next_observation() {
            env.obs = obs;
        }
        env
    }
}

#[cfg(test)]
mod tests {
    use coach_core::field::Vec2;
    use coach_core::formation::Formation;
    use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

    use crate::team::TeamSpec;
    use crate::train::env::{CoachEnv, EnvConfig};

    #[test]
    fn a_rebuilt_match_holds_what_the_learner_saw_and_plays_on_from_it() {
        let config = EnvConfig { half_secs: 8.0, vision_latency_frames: 3, ..EnvConfig::default() };
        let (mut env, _) = CoachEnv::new(config, 5, &TeamSpec::BallCoach);
        for _ in 0..6 {
            env.step(Formation::HEAVILY_OFFENSIVE);
        }
        let rebuilt = env.rebuilt(&TeamSpec::Fixed(Formation::BALANCED).build(), 11);
        let (was, is) = (env.game().referee(), rebuilt.game().referee());
        assert_eq!((is.frames(), is.half()), (was.frames(), was.half()), "the clock");
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            assert_eq!((is.goals(color), is.side(color)), (was.goals(color), was.side(color)));
        }
        assert!(is.events().is_empty() && is.penalties(TeamColor::Yellow) == 0, "no history");
        let seen = env.game().raw_frame();
        let ball = seen.ball.expect("no dropout");
        assert!((rebuilt.game().physics().ball().pos - Vec2::new(ball.x, ball.y)).norm() < 1e-6);
        for (first, robots) in [(0, &seen.yellow), (ROBOTS_PER_TEAM, &seen.blue)] {
            for robot in robots {
                let placed = rebuilt.game().physics().robot(first + robot.id as usize).unwrap();
                assert!((placed.pos - Vec2::new(robot.x, robot.y)).norm() < 1e-6, "{placed:?} for {robot:?}");
            }
        }
        assert_eq!(rebuilt.learner(), env.learner());
        assert_eq!(rebuilt.learner_coach().formation(), Formation::HEAVILY_OFFENSIVE, "the formation in force");
        let opponent = rebuilt.game().team(env.learner().other());
        assert_eq!(opponent.name(), "balanced", "the opponent given, not the one played");
        let mut played = rebuilt.clone();
        let mut truncated = false;
        while !truncated {
            truncated = played.step(Formation::OFFENSIVE).truncated;
        }
        let end = played.game().referee();
        assert!(end.finished() && end.frames() + 1 >= 2 * end.frames_per_half(), "it plays to full time");
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            assert!(end.goals(color) >= was.goals(color), "the score goes on from the one given");
        }
    }
}
