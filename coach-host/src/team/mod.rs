//! Teams: the one coach loop every team plays through, and the names that pick its policy.
//!
//! A [`Team`] is coach-core's [`Coach`] loop around a [`TeamPolicy`]: it observes every frame,
//! asks its policy on the first frame and every 60th after, drives the role skills of the
//! formation in force with sanitised wheel speeds, stops the robots when vision is refused or
//! lost, and starts over at a new half. Simulated matches, evaluation, recordings and their
//! checks, the training environment's learner and `coach run` all play this same loop, built in
//! one place ([`TeamSpec::build`]), so a figure from the simulator comes from the code that
//! deploys.
//!
//! A [`TeamSpec`] names a policy on the command line: `balanced` (GDA), `offensive` (GAA),
//! `heavily-offensive` (AAA), `formation:XYZ` with letters A, D, G, `ball-coach` (coach-core's
//! [`BallPolicy`], the formation from where the ball is, as a LARC team's coach does),
//! `position-coach` (coach-core's [`PositionPolicy`], the roles from where the robots are: keeper
//! nearest the goal, attacker nearest the ball), `onnx:PATH`, a learned policy (loaded and
//! checked when the name is parsed, so a bad file is refused before any match starts), or
//! `planner[:SPEC]`, a team whose formations a [`FormationPlanner`] chooses (the rollout planner
//! on matches rebuilt from its world, with SPEC, ball-coach by default, as its guess of the
//! opponent; [`crate::train::team_planner`]), each plan made four frames before its decision
//! ([`planning`]).
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::observation::MatchInfo;
//! use coach_core::world::World;
//! use coach_host::team::TeamSpec;
//! let mut team = TeamSpec::Fixed(Formation::OFFENSIVE).build();
//! let out = team.tick(0, Ok(&World::default()), &MatchInfo::KICK_OFF);
//! assert_eq!(out.formation, Formation::OFFENSIVE);
//! assert!(team.idle(200_000).stopped.is_some());
//! ```

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;

use coach_core::ball_policy::BallPolicy;
use coach_core::coach::{Coach, CoachConfig, CoachStats, TickOutput};
use coach_core::formation::Formation;
use coach_core::observation::{MatchInfo, Observation};
use coach_core::policy::{Decision, FixedPolicy, Policy, PolicyError};
use coach_core::position_policy::PositionPolicy;
use coach_core::robot::WheelSpeeds;
use coach_core::skills::TeamSkills;
use coach_core::world::{ROBOTS_PER_TEAM, World, WorldError};

use crate::learned::OwnedMlp;

pub mod planning;

pub use planning::{FormationPlanner, PLAN_WAIT, PlanJob, Planning};

/// What a team answered for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamOutput {
    /// The formation in force.
    pub formation: Formation,
    /// The three wheel commands.
    pub wheels: [WheelSpeeds; ROBOTS_PER_TEAM],
    /// The policy's decision, when it made one this frame.
    pub decision: Option<Decision>,
}

impl From<TickOutput> for TeamOutput {
    fn from(out: TickOutput) -> TeamOutput {
        TeamOutput { formation: out.formation, wheels: out.wheels, decision: out.decision }
    }
}

/// A formation chosen outside the loop (a training environment's learner), handed to the coach
/// loop at its next decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImposedPolicy {
    /// The formation the next decision answers.
    pub formation: Formation,
    /// The observation the last decision was given.
    pub last_observation: Option<Observation>,
}

impl Policy for ImposedPolicy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        self.last_observation = Some(*obs);
        Ok(Decision::without_outputs(self.formation))
    }
}

/// Every policy a team can play.
#[derive(Clone, Debug)]
pub enum TeamPolicy {
    /// One formation, always.
    Fixed(FixedPolicy),
    /// The formation from where the ball is.
    Ball(BallPolicy),
    /// The roles from where the robots are.
    Position(PositionPolicy),
    /// A learned model, checked when it was loaded.
    Learned(OwnedMlp),
    /// The formation a training environment chooses.
    Imposed(Box<ImposedPolicy>),
}

impl Policy for TeamPolicy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        match self {
            TeamPolicy::Fixed(p) => p.decide(obs),
            TeamPolicy::Ball(p) => p.decide(obs),
            TeamPolicy::Position(p) => p.decide(obs),
            TeamPolicy::Learned(p) => p.decide(obs),
            TeamPolicy::Imposed(p) => p.decide(obs),
        }
    }

    fn reset(&mut self) {
        match self {
            TeamPolicy::Fixed(p) => p.reset(),
            TeamPolicy::Ball(p) => p.reset(),
            TeamPolicy::Position(p) => p.reset(),
            TeamPolicy::Learned(p) => p.reset(),
            TeamPolicy::Imposed(p) => p.reset(),
        }
    }
}

/// A team: coach-core's coach loop around its policy, with the default skills and timing (a
/// decision every 60 frames, 100 ms vision timeout).
#[derive(Clone, Debug)]
pub struct Team {
    coach: Coach<TeamPolicy>,
    name: String,
    /// What imposes the team's formations, if anything does.
    planning: Option<Planning>,
}

impl Team {
    /// A team called `name` playing `policy` with coach-core's default timing.
    pub fn new(name: String, policy: TeamPolicy) -> Team {
        Team::with_config(name, policy, CoachConfig::default())
    }

    /// A team with its own decision interval and vision timeout.
    pub fn with_config(name: String, policy: TeamPolicy, config: CoachConfig) -> Team {
        Team { coach: Coach::new(policy, TeamSkills::default(), config), name, planning: None }
    }

    /// A team whose decisions answer what `planner` plans for them, each plan made
    /// [`planning::PLAN_AHEAD_FRAMES`] frames before its decision.
    pub fn planning(name: String, planner: Box<dyn FormationPlanner>) -> Team {
        let policy = ImposedPolicy { formation: Formation::BALANCED, last_observation: None };
        let team = Team::with_config(name, TeamPolicy::Imposed(Box::new(policy)), CoachConfig::default());
        Team { planning: Some(Planning::inline(planner)), ..team }
    }

    /// A planning team makes its plans on a thread of their own from now on, so that a frame's
    /// commands do not wait on them, and a decision waits at most `wait` for a plan not done
    /// (then keeps the formation in force); plans done in time are the same. `false` for a team
    /// that does not plan.
    pub fn plan_in_background(&mut self, wait: std::time::Duration) -> bool {
        match self.planning.take() {
            Some(planning) => {
                self.planning = Some(planning.in_background(wait));
                true
            }
            None => false,
        }
    }

    /// A training environment's learner: its decisions answer the formation last
    /// [`impose`](Team::impose)d.
    pub fn learner(config: CoachConfig) -> Team {
        let policy = ImposedPolicy { formation: config.initial_formation, last_observation: None };
        Team::with_config("learner".to_string(), TeamPolicy::Imposed(Box::new(policy)), config)
    }

    /// The name it plays under (its team spec).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One frame: the validated world in the team frame, or why vision refused it.
    pub fn tick(&mut self, now_us: u64, world: Result<&World, WorldError>, info: &MatchInfo) -> TickOutput {
        if let (Some(planning), Ok(seen)) = (self.planning.as_mut(), world)
            && let Some(formation) = planning.before_tick(&self.coach, now_us, seen, info)
            && let TeamPolicy::Imposed(p) = self.coach.policy_mut()
        {
            p.formation = formation;
        }
        self.coach.tick(now_us, world, info)
    }

    /// No frame came: the last commands until the vision timeout, then stop.
    pub fn idle(&mut self, now_us: u64) -> TickOutput {
        self.coach.idle(now_us)
    }

    /// Carries every world it is given `lead_us` forward, for vision that arrives late
    /// ([`coach_core::vision_lead`]).
    pub fn set_vision_lead_us(&mut self, lead_us: u64) {
        self.coach.set_vision_lead_us(lead_us);
    }

    /// A new match or half: the frame stack, formation and policy start over.
    pub fn reset(&mut self) {
        self.coach.reset();
        if let Some(planning) = self.planning.as_mut() {
            planning.reset();
        }
    }

    /// The formation in force (used to place the team at restarts).
    pub fn formation(&self) -> Formation {
        self.coach.formation()
    }

    /// What the coach loop has done.
    pub fn stats(&self) -> CoachStats {
        self.coach.stats()
    }

    /// The coach loop.
    pub fn coach(&self) -> &Coach<TeamPolicy> {
        &self.coach
    }

    /// Plays `policy` from the next decision on, in place of the team's own (a planning team stops
    /// planning); the coach loop (its frame stack, formation in force and skills) carries on as
    /// it was.
    pub fn replace_policy(&mut self, policy: TeamPolicy) {
        *self.coach.policy_mut() = policy;
        self.planning = None;
    }

    /// Sets the formation a learner's next decision answers; `false` (and nothing changed) for
    /// a team that chooses its own.
    pub fn impose(&mut self, formation: Formation) -> bool {
        match self.coach.policy_mut() {
            TeamPolicy::Imposed(p) => {
                p.formation = formation;
                true
            }
            _ => false,
        }
    }
}

/// A learned policy named on the command line, loaded.
#[derive(Clone, Debug)]
pub struct LearnedSpec {
    /// Where it was loaded from.
    pub path: PathBuf,
    /// The compiled network.
    pub policy: Arc<crate::learned::OwnedMlp>,
}

impl PartialEq for LearnedSpec {
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path
    }
}

impl Eq for LearnedSpec {}

/// A team named on the command line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TeamSpec {
    /// A fixed formation.
    Fixed(Formation),
    /// The ball-position coach.
    BallCoach,
    /// The position coach (roles by where the robots are).
    PositionCoach,
    /// A learned policy.
    Learned(LearnedSpec),
    /// The rollout planner, guessing its opponent plays the team given (never itself a planner).
    Planner(Box<TeamSpec>),
}

/// Why a team name was not understood.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TeamSpecError {
    /// Not one of the known names.
    #[error(
        "unknown team '{0}': use balanced, offensive, heavily-offensive, ball-coach, position-coach, formation:XYZ (X, Y, Z in A, D, G), onnx:PATH or planner[:TEAM]"
    )]
    Unknown(String),
    /// `onnx:` followed by a model that could not be loaded.
    #[error("cannot use the model in '{spec}': {reason}")]
    BadModel {
        /// The text given.
        spec: String,
        /// Why the model was refused.
        reason: String,
    },
    /// `formation:` followed by something that is not a formation.
    #[error("bad formation in '{spec}': {reason}")]
    BadFormation {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl FromStr for TeamSpec {
    type Err = TeamSpecError;

    fn from_str(s: &str) -> Result<TeamSpec, TeamSpecError> {
        match s {
            "balanced" => Ok(TeamSpec::Fixed(Formation::BALANCED)),
            "offensive" => Ok(TeamSpec::Fixed(Formation::OFFENSIVE)),
            "heavily-offensive" => Ok(TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE)),
            "ball-coach" => Ok(TeamSpec::BallCoach),
            "position-coach" => Ok(TeamSpec::PositionCoach),
            "planner" => Ok(TeamSpec::Planner(Box::new(TeamSpec::BallCoach))),
            _ if s.starts_with("planner:") => match s["planner:".len()..].parse()? {
                TeamSpec::Planner(_) => Err(TeamSpecError::Unknown(s.to_string())),
                guess => Ok(TeamSpec::Planner(Box::new(guess))),
            },
            _ if s.starts_with("onnx:") => {
                let path = PathBuf::from(&s["onnx:".len()..]);
                let policy = crate::learned::OwnedMlp::load(&path)
                    .map_err(|e| TeamSpecError::BadModel { spec: s.to_string(), reason: format!("{e:#}") })?;
                Ok(TeamSpec::Learned(LearnedSpec { path, policy: Arc::new(policy) }))
            }
            _ => match s.strip_prefix("formation:") {
                Some(letters) => letters
                    .parse()
                    .map(TeamSpec::Fixed)
                    .map_err(|e| TeamSpecError::BadFormation { spec: s.to_string(), reason: e.to_string() }),
                None => Err(TeamSpecError::Unknown(s.to_string())),
            },
        }
    }
}

impl fmt::Display for TeamSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TeamSpec::Fixed(x) if *x == Formation::BALANCED => write!(f, "balanced"),
            TeamSpec::Fixed(x) if *x == Formation::OFFENSIVE => write!(f, "offensive"),
            TeamSpec::Fixed(x) if *x == Formation::HEAVILY_OFFENSIVE => write!(f, "heavily-offensive"),
            TeamSpec::Fixed(x) => write!(f, "formation:{x}"),
            TeamSpec::BallCoach => write!(f, "ball-coach"),
            TeamSpec::PositionCoach => write!(f, "position-coach"),
            TeamSpec::Learned(l) => write!(f, "onnx:{}", l.path.display()),
            TeamSpec::Planner(guess) if **guess == TeamSpec::BallCoach => write!(f, "planner"),
            TeamSpec::Planner(guess) => write!(f, "planner:{guess}"),
        }
    }
}

impl TeamSpec {
    /// The learned model this team plays, itself or as a planner's guess of its opponent.
    pub fn learned_model(&self) -> Option<&LearnedSpec> {
        match self {
            TeamSpec::Learned(l) => Some(l),
            TeamSpec::Planner(guess) => guess.learned_model(),
            _ => None,
        }
    }

    /// A fresh team playing this spec. A fixed formation is in force from the start (so it is
    /// placed in it at kick-offs); the others start balanced until their first decision.
    pub fn build(&self) -> Team {
        let (policy, initial_formation) = match self {
            TeamSpec::Planner(guess) => {
                let planner = crate::train::team_planner::TeamPlanner::new(guess.build());
                return Team::planning(self.to_string(), Box::new(planner));
            }
            TeamSpec::Fixed(f) => (TeamPolicy::Fixed(FixedPolicy(*f)), *f),
            TeamSpec::BallCoach => (TeamPolicy::Ball(BallPolicy::new()), Formation::BALANCED),
            TeamSpec::PositionCoach => (TeamPolicy::Position(PositionPolicy::new()), Formation::BALANCED),
            TeamSpec::Learned(l) => (TeamPolicy::Learned((*l.policy).clone()), Formation::BALANCED),
        };
        Team::with_config(self.to_string(), policy, CoachConfig { initial_formation, ..CoachConfig::default() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::field::Vec2;
    use coach_core::world::Ball;

    #[test]
    fn specs_parse_and_print_back() {
        for s in ["balanced", "offensive", "heavily-offensive", "ball-coach", "position-coach", "formation:DDA"] {
            assert_eq!(s.parse::<TeamSpec>().unwrap().to_string(), s);
        }
        assert_eq!("formation:GDA".parse::<TeamSpec>().unwrap().to_string(), "balanced");
        for s in ["planner", "planner:balanced", "planner:formation:DDA"] {
            assert_eq!(s.parse::<TeamSpec>().unwrap().to_string(), s);
        }
        assert_eq!("planner:ball-coach".parse::<TeamSpec>().unwrap().to_string(), "planner");
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        assert!(matches!("attack".parse::<TeamSpec>(), Err(TeamSpecError::Unknown(_))));
        let e = "formation:GXA".parse::<TeamSpec>().unwrap_err();
        assert!(e.to_string().contains("'X' is not a role"), "{e}");
        assert!(matches!("formation:GD".parse::<TeamSpec>(), Err(TeamSpecError::BadFormation { .. })));
        assert!(matches!("planner:planner".parse::<TeamSpec>(), Err(TeamSpecError::Unknown(_))));
        assert!(matches!("planner:attack".parse::<TeamSpec>(), Err(TeamSpecError::Unknown(_))));
    }

    #[test]
    fn the_ball_coach_decides_from_the_ball_once_a_decision_interval() {
        let mut team = TeamSpec::BallCoach.build();
        let at = |x: f32| World { ball: Ball { pos: Vec2::new(x, 0.0), vel: Vec2::zeros() }, ..World::default() };
        let mut tick = |t: u64, x: f32| team.tick(t * 16_667, Ok(&at(x)), &MatchInfo::KICK_OFF).formation;
        assert_eq!(tick(0, 0.5), Formation::OFFENSIVE, "the first frame decides");
        for t in 1..60 {
            assert_eq!(tick(t, -0.5), Formation::OFFENSIVE, "held until the next decision");
        }
        assert_eq!(tick(60, -0.5), BallPolicy::DEFENSIVE);
    }

    #[test]
    fn the_position_coach_gives_the_roles_by_where_the_robots_are() {
        use coach_core::formation::Role::{Attacker as A, Defender as D, Goalkeeper as G};
        use coach_core::world::Robot;
        let mut team = TeamSpec::PositionCoach.build();
        let world = World {
            ball: Ball { pos: Vec2::new(0.1, 0.2), vel: Vec2::zeros() },
            ours: [
                Some(Robot::at(Vec2::new(-0.3, 0.0), 0.0)),
                Some(Robot::at(Vec2::new(0.2, 0.2), 0.0)),
                Some(Robot::at(Vec2::new(-0.7, 0.0), 0.0)),
            ],
            theirs: [None; 3],
        };
        let out = team.tick(0, Ok(&world), &MatchInfo::KICK_OFF);
        assert_eq!(out.formation, Formation([D, A, G]));
    }

    #[test]
    fn a_learner_answers_the_imposed_formation_with_what_it_saw() {
        let mut learner = Team::learner(CoachConfig::default());
        assert!(learner.impose(Formation::HEAVILY_OFFENSIVE));
        let world = World::default();
        let expected = learner.coach().preview(&world, &MatchInfo::KICK_OFF).unwrap();
        let out = learner.tick(0, Ok(&world), &MatchInfo::KICK_OFF);
        assert_eq!(out.formation, Formation::HEAVILY_OFFENSIVE);
        let TeamPolicy::Imposed(p) = learner.coach().policy() else { unreachable!() };
        assert_eq!(p.last_observation, Some(expected));
        assert!(!TeamSpec::BallCoach.build().impose(Formation::BALANCED), "other teams choose their own");
    }

    #[test]
    fn reset_starts_the_loop_and_the_policy_over() {
        let mut team = TeamSpec::BallCoach.build();
        let world = World { ball: Ball { pos: Vec2::new(0.5, 0.0), vel: Vec2::zeros() }, ..World::default() };
        team.tick(0, Ok(&world), &MatchInfo::KICK_OFF);
        assert_eq!(team.formation(), Formation::OFFENSIVE);
        team.reset();
        assert_eq!(team.formation(), Formation::BALANCED);
        assert!(team.coach().decision_due());
    }

    #[test]
    fn a_refused_frame_stops_the_team() {
        let mut team = TeamSpec::Fixed(Formation::BALANCED).build();
        let out = team.tick(0, Err(WorldError::BallMissing), &MatchInfo::KICK_OFF);
        assert_eq!(out.wheels, [WheelSpeeds::STOP; ROBOTS_PER_TEAM]);
        assert!(out.stopped.is_some());
    }
}
