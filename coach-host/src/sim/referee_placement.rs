//! VSSReferee's own placements (2862742, `replacements.json` for 3 v 3), which it uses for both
//! teams when the teams' placements put two robots closer than
//! [`MIN_ROBOT_DISTANCE`](coach_core::placement::MIN_ROBOT_DISTANCE): by role, goalkeeper first,
//! then the "attacker" and the "supporter" in id order.
//!
//! Coordinates are VSSReferee's, written for the team defending +x; the team defending −x gets
//! them mirrored in x (not rotated), as VSSReferee does. All in the absolute frame.
//!
//! ```
//! use coach_core::field::{Side, Vec2};
//! use coach_core::placement::Situation;
//! use coach_host::sim::referee_placement::default_placement;
//! let right = default_placement(Situation::KickOff, false, Side::Right, 0, Vec2::zeros());
//! assert_eq!(right[0], (Vec2::new(0.675, 0.0), 0.0));
//! ```

use coach_core::field::{Side, Vec2};
use coach_core::placement::{GOAL_KICK_SPOT, Situation};
use coach_core::world::ROBOTS_PER_TEAM;

/// Positions (absolute) and headings (radians) of one team's robots, by id.
pub type TeamPoses = [(Vec2, f32); ROBOTS_PER_TEAM];

/// VSSReferee's default placement of the team defending `side`, whose goalkeeper is robot
/// `goalkeeper`, for `situation` (a free ball's quadrant in the absolute frame); `kicking` says
/// whether it takes the kick, and `ball` is where the referee puts the ball (absolute).
pub fn default_placement(situation: Situation, kicking: bool, side: Side, goalkeeper: usize, ball: Vec2) -> TeamPoses {
    let mirror = match side {
        Side::Right => 1.0,
        Side::Left => -1.0,
    };
    // [goalkeeper, attacker, supporter], written for the team defending +x.
    let spots: [(f32, f32); 3] = match (situation, kicking) {
        (Situation::KickOff, _) => [(0.675, 0.0), (0.2, 0.0), (0.4, 0.0)],
        (Situation::PenaltyKick, true) => [(0.65, 0.0), (-0.3, 0.0), (0.1, 0.4)],
        (Situation::PenaltyKick, false) => [(0.7125, 0.0), (-0.1, 0.25), (-0.1, -0.4)],
        (Situation::GoalKick, true) => {
            let y = if ball.y >= 0.0 { 0.27 } else { -0.27 };
            [(0.675, y), (0.45, 0.32), (0.3, -0.47)]
        }
        (Situation::GoalKick, false) => [(0.675, 0.0), (-0.225, 0.1), (-0.15, -0.32)],
        (Situation::FreeBall(_), _) => {
            let flip = if ball.y < 0.0 { -1.0 } else { 1.0 };
            let own_x = ball.x * mirror;
            let supporter = if kicking { (-0.1, -0.2 * flip) } else { (0.3, -0.1 * flip) };
            [(0.675, 0.0), (own_x + 0.2, ball.y), supporter]
        }
    };
    let keeper = goalkeeper.min(ROBOTS_PER_TEAM - 1);
    let mut rest = (0..ROBOTS_PER_TEAM).filter(|&id| id != keeper);
    let order = [keeper, rest.next().unwrap_or(0), rest.next().unwrap_or(0)];
    let mut poses = [(Vec2::zeros(), 0.0); ROBOTS_PER_TEAM];
    for (role, id) in order.into_iter().enumerate() {
        let (x, y) = spots[role];
        if let Some(p) = poses.get_mut(id) {
            *p = (Vec2::new(x * mirror, y), 0.0);
        }
    }
    poses
}

/// Where VSSReferee puts the ball for `situation` taken by the team defending `kicker_side` (a
/// free ball's quadrant in the absolute frame); for a goal kick, `keeper_y` is the y of the
/// kicking team's goalkeeper as placed, which picks the spot's side.
pub fn ball_spot(situation: Situation, kicker_side: Side, keeper_y: f32) -> Vec2 {
    let toward_opponent = match kicker_side {
        Side::Left => 1.0,
        Side::Right => -1.0,
    };
    match situation {
        Situation::KickOff => Vec2::zeros(),
        Situation::PenaltyKick => Vec2::new(0.375 * toward_opponent, 0.0),
        Situation::GoalKick => {
            let y = if keeper_y >= 0.0 { GOAL_KICK_SPOT.1 } else { -GOAL_KICK_SPOT.1 };
            Vec2::new(GOAL_KICK_SPOT.0 * toward_opponent, y)
        }
        Situation::FreeBall(q) => q.free_ball_mark(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::field::Quadrant;
    use coach_core::placement::first_collision;

    #[test]
    fn the_defaults_of_both_teams_never_collide() {
        let situations = [
            Situation::KickOff,
            Situation::PenaltyKick,
            Situation::GoalKick,
            Situation::FreeBall(Quadrant::One),
            Situation::FreeBall(Quadrant::Three),
        ];
        for situation in situations {
            for kicker_side in [Side::Left, Side::Right] {
                for keeper in 0..3 {
                    let ball = ball_spot(situation, kicker_side, 0.27);
                    let a = default_placement(situation, true, kicker_side, keeper, ball);
                    let b = default_placement(situation, false, kicker_side.other(), 2 - keeper, ball);
                    let all: Vec<Vec2> = a.iter().chain(b.iter()).map(|p| p.0).collect();
                    assert_eq!(first_collision(&all), None, "{situation:?} {kicker_side:?}: {all:?}");
                }
            }
        }
    }

    #[test]
    fn the_left_team_is_mirrored_and_the_goalkeeper_is_the_named_robot() {
        let ball = ball_spot(Situation::PenaltyKick, Side::Left, 0.0);
        assert_eq!(ball, Vec2::new(0.375, 0.0));
        let left = default_placement(Situation::PenaltyKick, true, Side::Left, 1, ball);
        assert_eq!(left[1].0, Vec2::new(-0.65, 0.0));
        assert_eq!(left[0].0, Vec2::new(0.3, 0.0), "the attacker 0.075 m behind the ball");
        let free = default_placement(Situation::FreeBall(Quadrant::One), true, Side::Left, 0, Vec2::new(0.375, 0.4));
        assert!((free[1].0 - Vec2::new(0.175, 0.4)).norm() < 1e-6);
    }
}
