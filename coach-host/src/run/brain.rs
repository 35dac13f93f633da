//! The team's decision maker in `coach run`: coach-core's [`Coach`] loop for every team spec.
//!
//! Fixed formations and learned models are coach-core policies ([`FixedPolicy`], the compiled
//! MLP of [`OwnedMlp`]); the ball-position coach picks its formation from the ball each frame and
//! hands it to the coach loop. Either way the coach loop observes, decides, drives the role
//! skills, stops the robots when vision is lost, and counts what it did.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::observation::MatchInfo;
//! use coach_core::world::World;
//! use coach_host::run::brain::Brain;
//! use coach_host::team::TeamSpec;
//! let mut brain = Brain::new(&TeamSpec::Fixed(Formation::OFFENSIVE));
//! let out = brain.tick(0, &World::default(), &MatchInfo::KICK_OFF);
//! assert_eq!(out.formation, Formation::OFFENSIVE);
//! assert!(brain.idle(200_000).stopped.is_some());
//! ```

use coach_core::coach::{Coach, CoachConfig, CoachStats, TickOutput};
use coach_core::formation::Formation;
use coach_core::observation::{MatchInfo, Observation};
use coach_core::policy::{Decision, FixedPolicy, Policy, PolicyError};
use coach_core::skills::TeamSkills;
use coach_core::world::World;

use crate::learned::OwnedMlp;
use crate::team::{BallCoach, TeamController, TeamSpec};

/// The policies `coach run` can play.
#[derive(Clone, Debug)]
pub enum RunPolicy {
    /// One formation (also the ball coach's latest choice).
    Fixed(FixedPolicy),
    /// A learned model.
    Learned(OwnedMlp),
}

impl Policy for RunPolicy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        match self {
            RunPolicy::Fixed(p) => p.decide(obs),
            RunPolicy::Learned(p) => p.decide(obs),
        }
    }
}

/// The coach loop plus, for `ball-coach`, the rule that picks its formation.
pub struct Brain {
    coach: Coach<RunPolicy>,
    ball_coach: Option<BallCoach>,
    name: String,
}

impl Brain {
    /// The brain of a team spec, with coach-core's default timing (a decision every 60 frames,
    /// 100 ms vision timeout).
    pub fn new(spec: &TeamSpec) -> Brain {
        let (policy, ball_coach) = match spec {
            TeamSpec::Fixed(f) => (RunPolicy::Fixed(FixedPolicy(*f)), None),
            TeamSpec::BallCoach => (RunPolicy::Fixed(FixedPolicy(Formation::BALANCED)), Some(BallCoach::new())),
            TeamSpec::Learned(l) => (RunPolicy::Learned((*l.policy).clone()), None),
        };
        let coach = Coach::new(policy, TeamSkills::default(), CoachConfig::default());
        Brain { coach, ball_coach, name: spec.to_string() }
    }

    /// The team spec it was made from.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One valid frame.
    pub fn tick(&mut self, now_us: u64, world: &World, info: &MatchInfo) -> TickOutput {
        if let Some(ball_coach) = self.ball_coach.as_mut() {
            let formation = ball_coach.control(world, info).formation;
            *self.coach.policy_mut() = RunPolicy::Fixed(FixedPolicy(formation));
            self.coach.set_formation(formation);
        }
        self.coach.tick(now_us, Ok(world), info)
    }

    /// No valid frame came: the last commands until the vision timeout, then stop.
    pub fn idle(&mut self, now_us: u64) -> TickOutput {
        self.coach.idle(now_us)
    }

    /// A new half: the frame stack and formation start over.
    pub fn reset(&mut self) {
        self.coach.reset();
        if let Some(b) = self.ball_coach.as_mut() {
            b.reset();
        }
    }

    /// The formation in force.
    pub fn formation(&self) -> Formation {
        self.coach.formation()
    }

    /// What the coach loop has done.
    pub fn stats(&self) -> CoachStats {
        self.coach.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::field::Vec2;
    use coach_core::world::Ball;

    #[test]
    fn the_ball_coach_changes_formation_with_the_ball_every_frame() {
        let mut brain = Brain::new(&TeamSpec::BallCoach);
        let at = |x: f32| World { ball: Ball { pos: Vec2::new(x, 0.0), vel: Vec2::zeros() }, ..World::default() };
        assert_eq!(brain.tick(0, &at(0.0), &MatchInfo::KICK_OFF).formation, Formation::BALANCED);
        assert_eq!(brain.tick(16_667, &at(0.5), &MatchInfo::KICK_OFF).formation, Formation::OFFENSIVE);
        assert_eq!(brain.tick(33_333, &at(-0.5), &MatchInfo::KICK_OFF).formation, BallCoach::DEFENSIVE);
    }
}
