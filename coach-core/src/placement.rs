//! Where a team puts its robots, and where the ball goes, when the referee stops play: kick-off,
//! penalty kick, goal kick and free ball.
//!
//! The same placement serves our simulator's referee (which places both teams) and a team at a
//! competition answering VSSReferee's placement request. Poses are in the team frame: the team's
//! own goal at −x. Robots are placed by role, so that the goalkeeper of any formation stands in
//! its goal and attackers near the ball; several robots of one role are spread so they never
//! overlap, and no placement puts two robots of a team in its own goal area.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::placement::{Situation, place};
//! let p = place(Situation::KickOff, true, Formation::BALANCED);
//! assert_eq!(p.ball.x, 0.0);
//! assert!(p.robots[2].pos.x < 0.0 && p.robots[2].pos.x > -0.2); // the attacker, ready to kick
//! ```

use serde::{Deserialize, Serialize};

use crate::field::{self, GOAL_AREA_DEPTH, Goal, HALF_LENGTH, Quadrant, Vec2};
use crate::formation::{Formation, Role};
use crate::world::ROBOTS_PER_TEAM;

/// A stoppage the referee calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Situation {
    /// Restart from the centre.
    KickOff,
    /// A penalty kick at the goal of the team that committed the foul.
    PenaltyKick,
    /// A goal kick from the goal area of the team that defends it.
    GoalKick,
    /// A free ball at a quadrant's mark; the quadrant is in the team frame.
    FreeBall(Quadrant),
}

/// A robot's position and heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position, metres.
    pub pos: Vec2,
    /// Heading, radians.
    pub heading: f32,
}

/// A team's placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Where the ball goes (the same for both teams, each in its own frame).
    pub ball: Vec2,
    /// Each robot's pose, by id.
    pub robots: [Pose; ROBOTS_PER_TEAM],
}

/// Where the ball goes in `situation`, in the frame of the team that takes the kick.
pub fn ball_spot(situation: Situation) -> Vec2 {
    match situation {
        Situation::KickOff => Vec2::zeros(),
        Situation::PenaltyKick => field::penalty_mark(Goal::Opponent),
        Situation::GoalKick => Vec2::new(-(HALF_LENGTH - GOAL_AREA_DEPTH * 0.8), 0.0),
        Situation::FreeBall(q) => q.free_ball_mark(),
    }
}

fn pose(x: f32, y: f32) -> Pose {
    Pose { pos: Vec2::new(x, y), heading: 0.0 }
}

/// Home positions by role and by how many robots share that role (the k-th of them).
fn role_spot(role: Role, k: usize, ball: Vec2, kicking: bool, situation: Situation) -> Pose {
    let spread = [0.0, 0.22, -0.22];
    let dy = spread.get(k).copied().unwrap_or(0.0);
    let keeper_x = -HALF_LENGTH + 0.04;
    match (role, k) {
        (Role::Goalkeeper, 0) => pose(keeper_x, 0.0),
        // A second goalkeeper waits outside the area so the placement itself is no penalty.
        (Role::Goalkeeper, _) => pose(-0.50, dy),
        (Role::Defender, _) => pose(-0.42, dy * 1.2),
        (Role::Attacker, 0) if kicking => match situation {
            Situation::KickOff => pose(-0.09, 0.0),
            Situation::PenaltyKick => pose(ball.x - 0.09, 0.0),
            Situation::GoalKick => pose(-0.20, 0.0),
            Situation::FreeBall(_) => pose(ball.x - 0.20, ball.y),
        },
        (Role::Attacker, 0) => match situation {
            Situation::FreeBall(_) => pose(ball.x - 0.20, ball.y),
            _ => pose(-0.27, 0.0),
        },
        (Role::Attacker, _) => pose(-0.20, dy * 1.6),
    }
}

/// The placement of a team whose robots play `formation`, for `situation`; `kicking` says
/// whether this team takes the kick. The ball spot is in this team's frame.
pub fn place(situation: Situation, kicking: bool, formation: Formation) -> Placement {
    let kicker_frame_ball = ball_spot(situation);
    let ball = match situation {
        Situation::FreeBall(_) => kicker_frame_ball,
        _ if kicking => kicker_frame_ball,
        _ => -kicker_frame_ball,
    };
    let mut seen = [0usize; 3];
    let mut robots = [pose(0.0, 0.0); ROBOTS_PER_TEAM];
    for (robot, role) in robots.iter_mut().zip(formation.roles()) {
        let index = usize::from(role.digit());
        let k = seen.get(index).copied().unwrap_or(0);
        if let Some(count) = seen.get_mut(index) {
            *count += 1;
        }
        *robot = role_spot(role, k, ball, kicking, situation);
    }
    if situation == Situation::PenaltyKick && !kicking {
        // Only one goalkeeper may stay in the area; everyone else waits behind the ball.
        let mut waiting = [pose(-0.05, 0.25), pose(-0.05, -0.25), pose(-0.05, 0.0)].into_iter();
        let mut keeper_placed = false;
        for (robot, role) in robots.iter_mut().zip(formation.roles()) {
            if role == Role::Goalkeeper && !keeper_placed {
                keeper_placed = true;
            } else if let Some(spot) = waiting.next() {
                *robot = spot;
            }
        }
    }
    Placement { ball, robots }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rules;

    fn situations() -> [Situation; 7] {
        [
            Situation::KickOff,
            Situation::PenaltyKick,
            Situation::GoalKick,
            Situation::FreeBall(Quadrant::One),
            Situation::FreeBall(Quadrant::Two),
            Situation::FreeBall(Quadrant::Three),
            Situation::FreeBall(Quadrant::Four),
        ]
    }

    #[test]
    fn no_placement_overlaps_or_leaves_the_field_or_crowds_the_own_area() {
        for s in situations() {
            for f in Formation::all() {
                for kicking in [true, false] {
                    let p = place(s, kicking, f);
                    let positions = p.robots.map(|r| r.pos);
                    for i in 0..3 {
                        assert!(field::in_playing_field(positions[i]), "{s:?} {f} {positions:?}");
                        assert!((positions[i] - p.ball).norm() > 0.06, "{s:?} {f} {kicking} robot on the ball");
                        for j in i + 1..3 {
                            assert!((positions[i] - positions[j]).norm() > 0.09, "{s:?} {f} {positions:?}");
                        }
                    }
                    assert!(rules::robots_in_area(&positions, Goal::Own) <= 1, "{s:?} {f} {positions:?}");
                }
            }
        }
    }

    #[test]
    fn the_ball_spot_is_the_same_point_for_both_teams() {
        for s in situations() {
            let ours = place(s, true, Formation::BALANCED);
            let theirs = place(s, false, Formation::BALANCED);
            match s {
                Situation::FreeBall(_) => assert_eq!(ours.ball, theirs.ball),
                _ => assert_eq!(ours.ball, -theirs.ball),
            }
        }
    }

    #[test]
    fn the_penalty_taker_stands_behind_the_ball_and_defenders_clear_the_area() {
        let kick = place(Situation::PenaltyKick, true, Formation::BALANCED);
        assert!((kick.ball.x - 0.40).abs() < 1e-6);
        assert!(kick.robots[2].pos.x < kick.ball.x);
        let defend = place(Situation::PenaltyKick, false, Formation::BALANCED);
        assert!(field::in_goal_area(defend.robots[0].pos, Goal::Own));
        assert!(defend.robots[1].pos.x > defend.ball.x + 0.2);
    }
}
