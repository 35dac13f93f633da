//! The position coach as a policy: roles follow where the robots are, as a hand-written VSSS
//! coach's dynamic role assignment does.
//!
//! At each decision the robot nearest the own goal keeps it (the goalkeeper in force stays
//! unless another robot is nearer the goal by [`PositionPolicy::keeper_margin`], so two robots
//! at about the same distance do not swap the keeper back and forth), the nearest of the others
//! to the ball attacks, and the third defends, or attacks too once the ball is past
//! [`PositionPolicy::second_attacker_x`]. Robots vision does not show get no role of their own:
//! keeper and attacker go to the seen ones, the unseen defend. It reads only the observation (the
//! newest frame's ball, our robots, and the roles in force), so a strategy computer runs it
//! exactly as the simulator does, at the coach loop's decision interval.
//!
//! ```
//! use coach_core::formation::{Formation, Role};
//! use coach_core::observation::{self, MatchInfo, ObservationStack, FRAME_DIM};
//! use coach_core::policy::Policy;
//! use coach_core::position_policy::PositionPolicy;
//! use coach_core::field::Vec2;
//! use coach_core::world::{Ball, Robot, World};
//! let world = World {
//!     ball: Ball { pos: Vec2::new(-0.1, 0.3), vel: Vec2::zeros() },
//!     ours: [Some(Robot::at(Vec2::new(0.0, 0.3), 0.0)), Some(Robot::at(Vec2::new(-0.7, 0.0), 0.0)),
//!            Some(Robot::at(Vec2::new(0.3, -0.2), 0.0))],
//!     theirs: [None; 3],
//! };
//! let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
//! stack.push(observation::frame_features(&world, &MatchInfo::KICK_OFF, Formation::BALANCED));
//! let obs = observation::stacked(&stack).unwrap();
//! let formation = PositionPolicy::default().decide(&obs).unwrap().formation;
//! assert_eq!(formation, Formation([Role::Attacker, Role::Goalkeeper, Role::Defender]));
//! ```

use crate::field::{Goal, Vec2};
use crate::formation::{Formation, Role};
use crate::observation::{self, Observation};
use crate::policy::{Decision, Policy, PolicyError};
use crate::world::ROBOTS_PER_TEAM;

/// Assigns the roles from our robots' positions and the ball's (team frame, own goal at −x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionPolicy {
    /// Ball x, metres, past which the third robot attacks as well.
    pub second_attacker_x: f32,
    /// How much nearer the own goal, metres, another robot must be to take over from the
    /// goalkeeper in force.
    pub keeper_margin: f32,
}

impl PositionPolicy {
    /// The default coach: a second attacker once the ball is in the opponent's third
    /// (x > 0.25 m), a new goalkeeper only when one is 0.15 m nearer the goal.
    pub const fn new() -> PositionPolicy {
        PositionPolicy { second_attacker_x: 0.25, keeper_margin: 0.15 }
    }

    /// The formation for the ball at `ball`, our robots at `ours` (`None`: not seen), with
    /// `in_force` the formation in force.
    pub fn choose(&self, ball: Vec2, ours: [Option<Vec2>; ROBOTS_PER_TEAM], in_force: Formation) -> Formation {
        let goal = Goal::Own.center();
        let seen = |id: usize| ours.get(id).copied().flatten();
        let to_goal = |id: usize| seen(id).map(|p| (p - goal).norm());
        let to_ball = |id: usize| seen(id).map(|p| (p - ball).norm());
        let nearest = |distance: &dyn Fn(usize) -> Option<f32>, except: Option<usize>| {
            (0..ROBOTS_PER_TEAM)
                .filter(|id| Some(*id) != except)
                .filter_map(|id| distance(id).map(|d| (id, d)))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
        };
        let Some((nearest_goal, nearest_distance)) = nearest(&to_goal, None) else {
            return in_force;
        };
        let current_keeper = (0..ROBOTS_PER_TEAM)
            .find(|id| in_force.0.get(*id) == Some(&Role::Goalkeeper))
            .and_then(|id| to_goal(id).map(|d| (id, d)));
        let keeper = match current_keeper {
            Some((id, d)) if nearest_distance + self.keeper_margin >= d => id,
            _ => nearest_goal,
        };
        let attacker = nearest(&to_ball, Some(keeper)).map(|(id, _)| id);
        let third = if ball.x > self.second_attacker_x { Role::Attacker } else { Role::Defender };
        Formation(core::array::from_fn(|id| {
            if id == keeper {
                Role::Goalkeeper
            } else if Some(id) == attacker {
                Role::Attacker
            } else if seen(id).is_some() {
                third
            } else {
                Role::Defender
            }
        }))
    }
}

impl Default for PositionPolicy {
    fn default() -> Self {
        PositionPolicy::new()
    }
}

impl Policy for PositionPolicy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        let ball = observation::newest_ball_position(obs);
        let ours = observation::newest_own_positions(obs);
        let finite = |p: Vec2| p.x.is_finite() && p.y.is_finite();
        if !finite(ball) || !ours.iter().flatten().all(|p| finite(*p)) {
            return Err(PolicyError::NotFinite);
        }
        Ok(Decision::without_outputs(self.choose(ball, ours, observation::newest_formation(obs))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::HALF_LENGTH;
    use crate::observation::{FRAME_DIM, MatchInfo, ObservationStack, frame_features, stacked};
    use crate::world::{Ball, Robot, World};
    use Role::{Attacker as A, Defender as D, Goalkeeper as G};

    fn obs(ball: Vec2, ours: [Option<Vec2>; 3], in_force: Formation) -> Observation {
        let world = World {
            ball: Ball { pos: ball, vel: Vec2::zeros() },
            ours: ours.map(|p| p.map(|p| Robot::at(p, 0.0))),
            theirs: [None; 3],
        };
        let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
        stack.push(frame_features(&world, &MatchInfo::KICK_OFF, in_force));
        stacked(&stack).unwrap()
    }

    fn decide(ball: Vec2, ours: [Option<Vec2>; 3], in_force: Formation) -> Formation {
        PositionPolicy::new().decide(&obs(ball, ours, in_force)).unwrap().formation
    }

    fn at(x: f32, y: f32) -> Option<Vec2> {
        Some(Vec2::new(x, y))
    }

    #[test]
    fn the_robot_nearest_the_goal_keeps_it_and_the_nearest_other_to_the_ball_attacks() {
        let ours = [at(0.2, 0.0), at(-0.3, 0.2), at(-0.7, 0.1)];
        assert_eq!(decide(Vec2::new(0.1, 0.1), ours, Formation::BALANCED), Formation([A, D, G]));
        assert_eq!(decide(Vec2::new(-0.4, 0.3), ours, Formation::BALANCED), Formation([D, A, G]));
    }

    #[test]
    fn past_the_line_the_third_robot_attacks_too() {
        let ours = [at(0.5, 0.0), at(0.1, 0.2), at(-0.7, 0.1)];
        assert_eq!(decide(Vec2::new(0.6, 0.0), ours, Formation::BALANCED), Formation([A, A, G]));
        assert_eq!(decide(Vec2::new(0.22, -0.1), ours, Formation::BALANCED), Formation([A, D, G]));
    }

    #[test]
    fn the_goalkeeper_in_force_stays_unless_another_is_clearly_nearer_the_goal() {
        let goal_x = -HALF_LENGTH;
        let ours = [at(goal_x + 0.30, 0.0), at(goal_x + 0.20, 0.0), at(0.3, 0.0)];
        let keeper_first = Formation([G, D, A]);
        assert_eq!(decide(Vec2::new(0.0, 0.0), ours, keeper_first).0[0], G, "0.10 m nearer is not enough");
        let ours = [at(goal_x + 0.40, 0.0), at(goal_x + 0.20, 0.0), at(0.3, 0.0)];
        assert_eq!(decide(Vec2::new(0.0, 0.0), ours, keeper_first).0[1], G, "0.20 m nearer takes over");
    }

    #[test]
    fn unseen_robots_get_no_keeper_or_attacker_role() {
        let ours = [None, at(-0.2, 0.0), None];
        assert_eq!(decide(Vec2::new(-0.1, 0.0), ours, Formation::BALANCED), Formation([D, G, D]));
        assert_eq!(decide(Vec2::new(0.0, 0.0), [None; 3], Formation::OFFENSIVE), Formation::OFFENSIVE);
    }

    #[test]
    fn a_nan_ball_is_a_policy_error() {
        let mut o = obs(Vec2::zeros(), [at(0.0, 0.0), None, None], Formation::BALANCED);
        o[(crate::observation::STACK_FRAMES - 1) * FRAME_DIM] = f32::NAN;
        assert_eq!(PositionPolicy::new().decide(&o), Err(PolicyError::NotFinite));
    }
}
