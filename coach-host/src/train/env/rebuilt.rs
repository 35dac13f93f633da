//! A training environment rebuilt from what the learner's coach knows of its match: the model a
//! planner deployed on the strategy computer could build, where [`CoachEnv`]'s clone is the
//! whole match, hidden state and all.

use coach_core::coach::CoachConfig;
use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::observation::{MatchInfo, OBS_DIM};
use coach_core::vision_lead;
use coach_core::world::{RawFrame, TeamColor, World};

use super::{CoachEnv, EnvConfig};
use crate::sim::game::Match;
use crate::sim::referee::Referee;
use crate::team::Team;

impl CoachEnv {
    /// What the learner's coach knows of this match, as a new environment: the field as the
    /// learner's last vision frame shows it (through the vision hold), and the clock, sides and
    /// score ([`Match::resumed`]), with `opponent` (a team as it stands before a match) in place
    /// of the opponent. The learner's coach starts over holding the formation in force, the
    /// opponent's starts over, the referee's foul timers start at zero and the vision noise is
    /// drawn from `seed`; the motors, the ball's spin and rapier's contacts are not carried over. With a `lead_us`, the frame
    /// is first carried that far forward along its velocities ([`coach_core::vision_lead`]), for
    /// vision known to arrive that late; a frame the learner's vision refuses is taken as it is.
    pub fn rebuilt(&self, opponent: &Team, seed: u64, lead_us: u64) -> CoachEnv {
        let watched = self.game.referee();
        let goals = [TeamColor::Yellow, TeamColor::Blue].map(|color| watched.goals(color));
        let referee = Referee::resumed(*watched.config(), watched.frames(), watched.side(TeamColor::Yellow), goals);
        let seen = self.game.given_frame();
        let side = watched.side(self.learner);
        let frame = match World::from_raw(seen, self.learner, side) {
            Ok(world) if lead_us > 0 => vision_lead::lead(&world, lead_us).to_raw(self.learner, side),
            _ => seen.clone(),
        };
        let in_force = self.learner_coach().formation();
        CoachEnv::resumed(&self.config, self.learner, &frame, referee, in_force, opponent, seed)
    }

    /// An environment for a team that was given `world` (its team frame) and `info` with
    /// `in_force` its formation, as [`rebuilt`](CoachEnv::rebuilt) would make of a match it
    /// watched: the learner plays yellow defending −x, as the team frame has it, the clock is
    /// read off `info`'s time left in halves of `config.half_secs`, and `opponent` is the guess
    /// of the other team.
    pub fn from_world(
        config: &EnvConfig,
        world: &World,
        info: &MatchInfo,
        in_force: Formation,
        opponent: &Team,
        seed: u64,
    ) -> CoachEnv {
        let (match_config, _) = config.match_and_coach(seed);
        let per_half = Referee::new(match_config.referee).frames_per_half();
        let played = (1.0 - f64::from(info.time_left.clamp(0.0, 1.0))) * (2 * per_half) as f64;
        let goals = [info.goals_for, info.goals_against];
        let referee = Referee::resumed(match_config.referee, played.round() as u64, Side::Left, goals);
        let frame = world.to_raw(TeamColor::Yellow, Side::Left);
        CoachEnv::resumed(config, TeamColor::Yellow, &frame, referee, in_force, opponent, seed)
    }

    /// A new environment playing on from `frame` under `referee`, the learner (`learner`,
    /// holding `in_force`) and `opponent` starting over.
    fn resumed(
        config: &EnvConfig,
        learner: TeamColor,
        frame: &RawFrame,
        referee: Referee,
        in_force: Formation,
        opponent: &Team,
        seed: u64,
    ) -> CoachEnv {
        let (match_config, coach_config) = config.match_and_coach(seed);
        let learner_team = Team::learner(CoachConfig { initial_formation: in_force, ..coach_config });
        let (yellow, blue) = match learner {
            TeamColor::Yellow => (learner_team, opponent.clone()),
            TeamColor::Blue => (opponent.clone(), learner_team),
        };
        let game = Match::resumed(match_config, yellow, blue, frame, referee);
        let mut env = CoachEnv { config: config.clone(), learner, game, obs: [0.0; OBS_DIM] };
        env.obs = env.next_observation().unwrap_or([0.0; OBS_DIM]);
        env
    }
}

#[cfg(test)]
mod tests {
    use coach_core::observation::MatchInfo;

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
        let rebuilt = env.rebuilt(&TeamSpec::Fixed(Formation::BALANCED).build(), 11, 0);
        let (was, is) = (env.game().referee(), rebuilt.game().referee());
        assert_eq!((is.frames(), is.half()), (was.frames(), was.half()), "the clock");
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            assert_eq!((is.goals(color), is.side(color)), (was.goals(color), was.side(color)));
        }
        assert!(is.events().is_empty() && is.penalties(TeamColor::Yellow) == 0, "no history");
        let seen = env.game().given_frame();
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
        let led = env.rebuilt(&TeamSpec::Fixed(Formation::BALANCED).build(), 11, 50_000);
        let ball = |e: &CoachEnv| e.game().physics().ball();
        let expected = ball(&rebuilt).pos + ball(&rebuilt).vel * 0.05;
        assert!((ball(&led).pos - expected).norm() < 1e-4, "carried 50 ms forward: {:?}", ball(&led));
        assert!(end.finished() && end.frames() + 1 >= 2 * end.frames_per_half(), "it plays to full time");
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            assert!(end.goals(color) >= was.goals(color), "the score goes on from the one given");
        }
    }

    #[test]
    fn a_match_rebuilt_from_a_teams_world_puts_it_on_the_left_at_the_clock_it_was_told() {
        for seed in [4, 5] {
            let config = EnvConfig { half_secs: 8.0, ..EnvConfig::default() };
            let (mut env, _) = CoachEnv::new(config.clone(), seed, &TeamSpec::BallCoach);
            for _ in 0..10 {
                env.step(Formation::OFFENSIVE);
            }
            let me = env.learner();
            let world = env.game().world(me).expect("vision shows the learner its world");
            let info = env.game().info(me);
            let guess = TeamSpec::BallCoach.build();
            let model = CoachEnv::from_world(&config, &world, &info, Formation::OFFENSIVE, &guess, 1);
            assert_eq!(model.learner(), TeamColor::Yellow);
            let (was, is) = (env.game().referee(), model.game().referee());
            assert_eq!((is.half(), is.side(TeamColor::Yellow)), (2, coach_core::field::Side::Left));
            assert!(is.frames().abs_diff(was.frames()) <= 1, "{} for {}", is.frames(), was.frames());
            assert_eq!(
                (is.goals(TeamColor::Yellow), is.goals(TeamColor::Blue)),
                (was.goals(me), was.goals(me.other())),
                "the learner's goals are yellow's"
            );
            let seen = model.game().physics().ball().pos;
            assert!((seen - world.ball.pos).norm() < 1e-6, "the ball where the team's world has it");
            let ours = model.game().physics().robot(0).unwrap().pos;
            assert!((ours - world.ours[0].unwrap().pos).norm() < 1e-6, "its robot 0 is yellow 0");
            assert_eq!(model.learner_coach().formation(), Formation::OFFENSIVE);
        }
        let info = MatchInfo { goals_for: 1, goals_against: 2, time_left: 0.75 };
        let config = EnvConfig { half_secs: 10.0, ..EnvConfig::default() };
        let guess = TeamSpec::BallCoach.build();
        let model = CoachEnv::from_world(&config, &Default::default(), &info, Formation::BALANCED, &guess, 1);
        assert_eq!((model.game().referee().frames(), model.game().referee().half()), (300, 1), "5 s of 20");
    }
}
