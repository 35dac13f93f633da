//! The VSSS rules a coach must respect, as predicates shared by the referee, the reward and the
//! analysis: goals, the penalty (too many defenders in their own area with the ball), and the
//! attack fault (too many attackers in the opponent's area with the ball).
//!
//! A robot counts as inside an area when its centre is, which is when at least half of it is
//! (VSSReferee's rule). Everything is in the team frame of the team being judged.
//!
//! ```
//! use coach_core::field::{Goal, Vec2};
//! use coach_core::rules;
//! let crowd = [Vec2::new(-0.70, 0.0), Vec2::new(-0.68, 0.1), Vec2::new(0.0, 0.0)];
//! assert!(rules::penalty_condition(Vec2::new(-0.65, 0.05), &crowd));
//! assert!(!rules::penalty_condition(Vec2::new(0.0, 0.0), &crowd));
//! assert_eq!(rules::goal_entered(Vec2::new(0.80, 0.0)), Some(Goal::Opponent));
//! ```

use crate::field::{self, BALL_RADIUS, GOAL_WIDTH, Goal, HALF_LENGTH, Vec2};
use crate::world::World;

/// More than this many of a team's robots in an area with the ball is a foul.
pub const MAX_ROBOTS_IN_AREA: usize = 1;

/// The goal the ball is wholly inside (past the goal line by its radius, between the posts), if
/// any. `Some(Goal::Opponent)` means the judged team scored.
pub fn goal_entered(ball: Vec2) -> Option<Goal> {
    if libm::fabsf(ball.y) > GOAL_WIDTH / 2.0 {
        return None;
    }
    if ball.x > HALF_LENGTH + BALL_RADIUS {
        Some(Goal::Opponent)
    } else if ball.x < -(HALF_LENGTH + BALL_RADIUS) {
        Some(Goal::Own)
    } else {
        None
    }
}

/// How many of `robots` stand inside the area in front of `goal`.
pub fn robots_in_area(robots: &[Vec2], goal: Goal) -> usize {
    robots.iter().filter(|p| field::in_goal_area(**p, goal)).count()
}

/// The penalty condition against a team: the ball and more than one of its robots inside its
/// own goal area.
pub fn penalty_condition(ball: Vec2, own_robots: &[Vec2]) -> bool {
    field::in_goal_area(ball, Goal::Own) && robots_in_area(own_robots, Goal::Own) > MAX_ROBOTS_IN_AREA
}

/// The attack fault of a team: the ball and more than one of its robots inside the opponent's
/// goal area (the defenders get a goal kick).
pub fn attack_fault_condition(ball: Vec2, own_robots: &[Vec2]) -> bool {
    field::in_goal_area(ball, Goal::Opponent) && robots_in_area(own_robots, Goal::Opponent) > MAX_ROBOTS_IN_AREA
}

/// Positions of a team's seen robots, as a fixed-size list.
pub fn positions(robots: &[Option<crate::world::Robot>; 3]) -> heapless::Vec<Vec2, 3> {
    robots.iter().flatten().map(|r| r.pos).collect()
}

/// The penalty condition against the team whose frame `world` is in.
pub fn penalty_against_us(world: &World) -> bool {
    penalty_condition(world.ball.pos, &positions(&world.ours))
}

/// The attack fault of the team whose frame `world` is in.
pub fn attack_fault_by_us(world: &World) -> bool {
    attack_fault_condition(world.ball.pos, &positions(&world.ours))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Ball, Robot};

    fn world(ball: Vec2, ours: [Vec2; 3]) -> World {
        World {
            ball: Ball { pos: ball, vel: Vec2::zeros() },
            ours: ours.map(|p| Some(Robot::at(p, 0.0))),
            theirs: [None; 3],
        }
    }

    #[test]
    fn goals_need_the_whole_ball_past_the_line() {
        assert_eq!(goal_entered(Vec2::new(-0.76, 0.0)), None);
        assert_eq!(goal_entered(Vec2::new(-0.78, 0.19)), Some(Goal::Own));
        assert_eq!(goal_entered(Vec2::new(0.78, 0.25)), None, "beside the post");
    }

    #[test]
    fn one_defender_in_the_area_is_allowed_two_are_a_penalty() {
        let ball = Vec2::new(-0.70, 0.0);
        let keeper = Vec2::new(-0.72, 0.05);
        let defender = Vec2::new(-0.65, -0.1);
        let away = Vec2::new(0.2, 0.0);
        assert!(!penalty_against_us(&world(ball, [keeper, away, away])));
        assert!(penalty_against_us(&world(ball, [keeper, defender, away])));
        assert!(!penalty_against_us(&world(Vec2::new(-0.3, 0.0), [keeper, defender, away])), "no ball, no foul");
    }

    #[test]
    fn unseen_robots_do_not_count() {
        let mut w = world(Vec2::new(-0.70, 0.0), [Vec2::new(-0.72, 0.0), Vec2::new(-0.65, 0.0), Vec2::zeros()]);
        w.ours[1] = None;
        assert!(!penalty_against_us(&w));
    }

    #[test]
    fn two_attackers_in_the_opponent_area_is_a_fault() {
        let ball = Vec2::new(0.70, 0.0);
        let a = Vec2::new(0.68, 0.1);
        let b = Vec2::new(0.66, -0.1);
        assert!(attack_fault_by_us(&world(ball, [a, b, Vec2::zeros()])));
        assert!(!attack_fault_by_us(&world(ball, [a, Vec2::zeros(), Vec2::zeros()])));
        assert!(!penalty_against_us(&world(ball, [a, b, Vec2::zeros()])));
    }
}
