//! Team controllers: what decides a team's formation and drives its robots in a simulated match.
//!
//! Every controller ends in coach-core's [`TeamSkills`]: the formation is the only thing they
//! choose. A [`TeamSpec`] names a controller on the command line: `balanced` (GDA), `offensive`
//! (GAA), `heavily-offensive` (AAA), `formation:XYZ` with letters A, D, G, `ball-coach`, the
//! deterministic coach that picks the formation from where the ball is, as a LARC team does, or
//! `onnx:PATH`, a learned policy (loaded when the name is parsed, so a bad file is refused before
//! any match starts).

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;
use std::sync::Arc;

use coach_core::formation::Formation;
use coach_core::observation::MatchInfo;
use coach_core::robot::WheelSpeeds;
use coach_core::skills::TeamSkills;
use coach_core::world::{ROBOTS_PER_TEAM, World};

/// What a controller decided for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamOutput {
    /// The formation in force.
    pub formation: Formation,
    /// The three wheel commands.
    pub wheels: [WheelSpeeds; ROBOTS_PER_TEAM],
    /// The policy's decision, when a learned policy made one this frame.
    pub decision: Option<coach_core::policy::Decision>,
}

/// Decides a team's formation and wheel commands, frame by frame.
pub trait TeamController: Send {
    /// A short name for logs and results.
    fn name(&self) -> String;
    /// Forget everything before a new match.
    fn reset(&mut self) {}
    /// The formation in force (used to place the team at restarts).
    fn formation(&self) -> Formation;
    /// One frame: the world in the team frame.
    fn control(&mut self, world: &World, info: &MatchInfo) -> TeamOutput;
    /// Imposes a formation from outside (the training environment's learner); returns whether
    /// this controller takes one.
    fn set_formation(&mut self, _formation: Formation) -> bool {
        false
    }
}

/// A team that always plays one formation.
#[derive(Clone, Debug)]
pub struct FixedFormation {
    /// The formation played.
    pub formation: Formation,
    /// The role skills.
    pub skills: TeamSkills,
}

impl FixedFormation {
    /// A team playing `formation` with the default skills.
    pub fn new(formation: Formation) -> FixedFormation {
        FixedFormation { formation, skills: TeamSkills::default() }
    }
}

impl TeamController for FixedFormation {
    fn name(&self) -> String {
        format!("formation:{}", self.formation)
    }

    fn formation(&self) -> Formation {
        self.formation
    }

    fn control(&mut self, world: &World, _info: &MatchInfo) -> TeamOutput {
        TeamOutput { formation: self.formation, wheels: self.skills.commands(world, self.formation), decision: None }
    }

    fn set_formation(&mut self, formation: Formation) -> bool {
        self.formation = formation;
        true
    }
}

/// The ball-position coach: defensive with the ball in its own third, balanced in the middle,
/// offensive in the opponent's third, with hysteresis so it does not flicker on a boundary.
#[derive(Clone, Debug)]
pub struct BallCoach {
    /// The role skills.
    pub skills: TeamSkills,
    /// Ball x (team frame) below which the team defends.
    pub defend_below: f32,
    /// Ball x above which the team attacks.
    pub attack_above: f32,
    /// How far past a boundary the ball must go to change formation.
    pub hysteresis: f32,
    current: Formation,
}

impl BallCoach {
    /// Formation with the ball in the own third: goalkeeper and two defenders.
    pub const DEFENSIVE: Formation = Formation([
        coach_core::formation::Role::Goalkeeper,
        coach_core::formation::Role::Defender,
        coach_core::formation::Role::Defender,
    ]);

    /// A ball coach with thirds of the field as its zones.
    pub fn new() -> BallCoach {
        BallCoach {
            skills: TeamSkills::default(),
            defend_below: -0.25,
            attack_above: 0.25,
            hysteresis: 0.05,
            current: Formation::BALANCED,
        }
    }

    fn choose(&self, ball_x: f32) -> Formation {
        let h = self.hysteresis;
        let (low, high) = match self.current {
            f if f == Self::DEFENSIVE => (self.defend_below + h, self.attack_above),
            f if f == Formation::OFFENSIVE => (self.defend_below, self.attack_above - h),
            _ => (self.defend_below - h, self.attack_above + h),
        };
        if ball_x < low {
            Self::DEFENSIVE
        } else if ball_x > high {
            Formation::OFFENSIVE
        } else {
            Formation::BALANCED
        }
    }
}

impl Default for BallCoach {
    fn default() -> Self {
        BallCoach::new()
    }
}

impl TeamController for BallCoach {
    fn name(&self) -> String {
        "ball-coach".to_string()
    }

    fn reset(&mut self) {
        self.current = Formation::BALANCED;
    }

    fn formation(&self) -> Formation {
        self.current
    }

    fn control(&mut self, world: &World, _info: &MatchInfo) -> TeamOutput {
        self.current = self.choose(world.ball.pos.x);
        TeamOutput { formation: self.current, wheels: self.skills.commands(world, self.current), decision: None }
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
    /// A learned policy.
    Learned(LearnedSpec),
}

/// Why a team name was not understood.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TeamSpecError {
    /// Not one of the known names.
    #[error(
        "unknown team '{0}': use balanced, offensive, heavily-offensive, ball-coach, formation:XYZ (X, Y, Z in A, D, G) or onnx:PATH"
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
            TeamSpec::Learned(l) => write!(f, "onnx:{}", l.path.display()),
        }
    }
}

impl TeamSpec {
    /// A fresh controller for this team.
    pub fn build(&self) -> Box<dyn TeamController> {
        match self {
            TeamSpec::Fixed(f) => Box::new(FixedFormation::new(*f)),
            TeamSpec::BallCoach => Box::new(BallCoach::new()),
            TeamSpec::Learned(l) => {
                Box::new(crate::learned::LearnedTeam::new(format!("onnx:{}", l.path.display()), (*l.policy).clone()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::field::Vec2;
    use coach_core::world::Ball;

    #[test]
    fn specs_parse_and_print_back() {
        for s in ["balanced", "offensive", "heavily-offensive", "ball-coach", "formation:DDA"] {
            assert_eq!(s.parse::<TeamSpec>().unwrap().to_string(), s);
        }
        assert_eq!("formation:GDA".parse::<TeamSpec>().unwrap().to_string(), "balanced");
    }

    #[test]
    fn bad_specs_say_what_is_wrong() {
        assert!(matches!("attack".parse::<TeamSpec>(), Err(TeamSpecError::Unknown(_))));
        let e = "formation:GXA".parse::<TeamSpec>().unwrap_err();
        assert!(e.to_string().contains("'X' is not a role"), "{e}");
        assert!(matches!("formation:GD".parse::<TeamSpec>(), Err(TeamSpecError::BadFormation { .. })));
    }

    #[test]
    fn the_ball_coach_follows_the_ball_with_hysteresis() {
        let mut coach = BallCoach::new();
        let mut at = |x: f32| {
            let world = World { ball: Ball { pos: Vec2::new(x, 0.0), vel: Vec2::zeros() }, ..World::default() };
            coach.control(&world, &MatchInfo::KICK_OFF).formation
        };
        assert_eq!(at(0.0), Formation::BALANCED);
        assert_eq!(at(0.28), Formation::BALANCED, "inside the hysteresis band");
        assert_eq!(at(0.31), Formation::OFFENSIVE);
        assert_eq!(at(0.22), Formation::OFFENSIVE, "holds until the ball is clearly back");
        assert_eq!(at(0.19), Formation::BALANCED);
        assert_eq!(at(-0.5), BallCoach::DEFENSIVE);
        assert_eq!(at(-0.22), BallCoach::DEFENSIVE);
        assert_eq!(at(-0.1), Formation::BALANCED);
    }
}
