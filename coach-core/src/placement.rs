//! Where a team puts its robots, and where the ball goes, when the referee stops play: kick-off,
//! penalty kick, goal kick and free ball.
//!
//! The same placement serves our simulator's referee (which places both teams) and a team at a
//! competition answering VSSReferee's placement request. Poses are in the team frame: the team's
//! own goal at −x. Ball spots are VSSReferee's (2862742); robots follow its default placements
//! by role (goalkeeper, then attackers, then defenders), with room for the extra robots of any
//! formation. **Promise**, checked over every situation, both sides, both kicking teams and all
//! 27 × 27 pairs of formations: no two robots of either team stand closer than
//! [`MIN_ROBOT_DISTANCE`] (VSSReferee halts the match for a person when they do), every robot is
//! on the field and clear of the ball, and at most one robot of a team stands in its own area.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::placement::{Situation, place};
//! let p = place(Situation::KickOff, true, Formation::BALANCED);
//! assert_eq!(p.ball.x, 0.0);
//! assert!(p.robots[2].pos.x < 0.0 && p.robots[2].pos.x > -0.25); // the attacker, ready to kick
//! ```

use core::f32::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use crate::field::{self, Goal, HALF_LENGTH, Quadrant, ROBOT_SIZE, Vec2};
use crate::formation::{Formation, Role};
use crate::world::ROBOTS_PER_TEAM;

/// Robots closer than this, centre to centre, collide for VSSReferee (1.1 robot sizes).
pub const MIN_ROBOT_DISTANCE: f32 = 1.1 * ROBOT_SIZE;

/// The goal-kick ball spot in the kicking team's frame: VSSReferee's (0.60 from the centre,
/// 0.375 − ball radius from the centre line), on the side its goalkeeper is placed.
pub const GOAL_KICK_SPOT: (f32, f32) = (-(HALF_LENGTH - field::GOAL_AREA_DEPTH), 0.375 - field::BALL_RADIUS);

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
        Situation::GoalKick => Vec2::new(GOAL_KICK_SPOT.0, GOAL_KICK_SPOT.1),
        Situation::FreeBall(q) => q.free_ball_mark(),
    }
}

fn pose(x: f32, y: f32) -> Pose {
    Pose { pos: Vec2::new(x, y), heading: 0.0 }
}

fn keeper(x: f32, y: f32) -> Pose {
    Pose { pos: Vec2::new(x, y), heading: FRAC_PI_2 }
}

/// The spots of one situation: the first goalkeeper's, and the field spots the other robots
/// take in turn, most advanced first (attackers, then defenders, then further goalkeepers). The
/// first field spot is the kicker's.
struct Spots {
    goalkeeper: Pose,
    field: [Pose; ROBOTS_PER_TEAM],
}

fn spots(situation: Situation, kicking: bool, ball: Vec2) -> Spots {
    let keeper_x = -HALF_LENGTH + 0.075;
    match (situation, kicking) {
        (Situation::KickOff, _) => Spots {
            goalkeeper: keeper(keeper_x, 0.0),
            field: [pose(-0.20, 0.0), pose(-0.30, 0.25), pose(-0.40, -0.15)],
        },
        (Situation::PenaltyKick, true) => Spots {
            goalkeeper: keeper(-HALF_LENGTH + 0.10, 0.0),
            field: [pose(ball.x - ROBOT_SIZE, 0.0), pose(0.0, 0.30), pose(-0.10, -0.40)],
        },
        (Situation::PenaltyKick, false) => Spots {
            goalkeeper: keeper(-HALF_LENGTH + ROBOT_SIZE / 2.0, 0.0),
            field: [pose(0.10, 0.25), pose(0.10, -0.40), pose(0.10, -0.07)],
        },
        (Situation::GoalKick, true) => Spots {
            goalkeeper: keeper(keeper_x, 0.27),
            field: [pose(-0.05, 0.0), pose(-0.30, 0.47), pose(-0.45, -0.30)],
        },
        (Situation::GoalKick, false) => {
            Spots { goalkeeper: keeper(keeper_x, 0.0), field: [pose(0.225, -0.10), pose(0.15, 0.32), pose(-0.20, 0.0)] }
        }
        (Situation::FreeBall(_), _) => {
            let side = if ball.y >= 0.0 { 1.0 } else { -1.0 };
            let kicker = pose(ball.x - 0.20, ball.y);
            let rest = if ball.x > 0.0 {
                [pose(-0.10, -0.20 * side), pose(-0.40, 0.05 * side)]
            } else {
                [pose(-0.10, 0.05 * side), pose(-0.35, -0.25 * side)]
            };
            Spots { goalkeeper: keeper(keeper_x, 0.0), field: [kicker, rest[0], rest[1]] }
        }
    }
}

/// Order in which roles take the field spots.
fn field_rank(role: Role) -> u8 {
    match role {
        Role::Attacker => 0,
        Role::Defender => 1,
        Role::Goalkeeper => 2,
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
    let s = spots(situation, kicking, ball);
    let roles = formation.roles();
    let mut order = [0usize, 1, 2];
    order.sort_unstable_by_key(|&id| (roles.get(id).map_or(3, |r| field_rank(*r)), id));
    let mut goalkeeper = roles.iter().position(|r| *r == Role::Goalkeeper);
    if goalkeeper.is_none() && situation == Situation::PenaltyKick && !kicking {
        // Facing a penalty with no goalkeeper, the last robot to take a field spot stands in goal
        // (VSSReferee's default does the same with robot 0), and the skills keep it there.
        goalkeeper = order.last().copied();
    }
    let mut robots = [s.goalkeeper; ROBOTS_PER_TEAM];
    let mut next = s.field.iter();
    for id in order {
        if Some(id) == goalkeeper {
            continue;
        }
        if let (Some(robot), Some(spot)) = (robots.get_mut(id), next.next()) {
            *robot = *spot;
        }
    }
    Placement { ball, robots }
}

/// The first pair of `robots` (indices into the slice) whose centres are closer than
/// [`MIN_ROBOT_DISTANCE`], as VSSReferee's placement check finds it, or `None`.
pub fn first_collision(robots: &[Vec2]) -> Option<(usize, usize)> {
    for (i, a) in robots.iter().enumerate() {
        for (j, b) in robots.iter().enumerate().skip(i + 1) {
            if (*a - *b).norm() <= MIN_ROBOT_DISTANCE {
                return Some((i, j));
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Side;
    use crate::rules;

    const ABSOLUTE: [Situation; 7] = [
        Situation::KickOff,
        Situation::PenaltyKick,
        Situation::GoalKick,
        Situation::FreeBall(Quadrant::One),
        Situation::FreeBall(Quadrant::Two),
        Situation::FreeBall(Quadrant::Three),
        Situation::FreeBall(Quadrant::Four),
    ];

    /// A team's placement for an absolute situation, in absolute coordinates.
    fn absolute(situation: Situation, kicking: bool, formation: Formation, side: Side) -> (Vec2, [Vec2; 3]) {
        let own = match situation {
            Situation::FreeBall(q) => Situation::FreeBall(Quadrant::of(side.to_team(q.free_ball_mark()))),
            other => other,
        };
        let p = place(own, kicking, formation);
        (side.to_absolute(p.ball), p.robots.map(|r| side.to_absolute(r.pos)))
    }

    #[test]
    fn no_two_placements_collide_for_vssreferee_in_any_restart() {
        let mut checked = 0;
        for situation in ABSOLUTE {
            for a in Formation::all() {
                for b in Formation::all() {
                    for side_a in [Side::Left, Side::Right] {
                        for a_kicks in [true, false] {
                            let (ball_a, robots_a) = absolute(situation, a_kicks, a, side_a);
                            let (ball_b, robots_b) = absolute(situation, !a_kicks, b, side_a.other());
                            assert!((ball_a - ball_b).norm() < 1e-6, "{situation:?}: the teams put the ball apart");
                            let all = [robots_a[0], robots_a[1], robots_a[2], robots_b[0], robots_b[1], robots_b[2]];
                            assert_eq!(
                                first_collision(&all),
                                None,
                                "{situation:?} {a} v {b}, A on {side_a:?}, A kicks {a_kicks}: {all:?}"
                            );
                            for p in all {
                                assert!(field::in_playing_field(p), "{situation:?} {a} v {b}: {p:?} off the field");
                                assert!((p - ball_a).norm() > 0.07, "{situation:?} {a} v {b}: {p:?} on the ball");
                            }
                            for (robots, side) in [(robots_a, side_a), (robots_b, side_a.other())] {
                                let own = robots.map(|p| side.to_team(p));
                                assert!(rules::robots_in_area(&own, Goal::Own) <= 1, "{situation:?} {a}: {own:?}");
                                assert!(rules::robots_in_area(&own, Goal::Opponent) <= 1, "{situation:?}: {own:?}");
                            }
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 7 * 27 * 27 * 4);
    }

    #[test]
    fn the_ball_spots_are_vssrefereee_s() {
        assert_eq!(place(Situation::PenaltyKick, true, Formation::BALANCED).ball, Vec2::new(0.375, 0.0));
        assert_eq!(place(Situation::PenaltyKick, false, Formation::BALANCED).ball, Vec2::new(-0.375, 0.0));
        let goal_kick = place(Situation::GoalKick, true, Formation::BALANCED).ball;
        assert!((goal_kick - Vec2::new(-0.60, 0.3535)).norm() < 1e-6);
        assert_eq!(place(Situation::FreeBall(Quadrant::Two), true, Formation::BALANCED).ball, Vec2::new(-0.375, 0.40));
        assert_eq!(place(Situation::KickOff, false, Formation::BALANCED).ball, Vec2::zeros());
    }

    #[test]
    fn the_penalty_taker_stands_behind_the_ball_and_the_keeper_on_its_line() {
        let kick = place(Situation::PenaltyKick, true, Formation::BALANCED);
        let taker = kick.robots[2].pos;
        assert!((taker - Vec2::new(0.375 - ROBOT_SIZE, 0.0)).norm() < 1e-6, "{taker:?}");
        let defend = place(Situation::PenaltyKick, false, Formation::BALANCED);
        assert!((defend.robots[0].pos.x - (-HALF_LENGTH + ROBOT_SIZE / 2.0)).abs() < 1e-6, "back face on the line");
        assert!(defend.robots[1].pos.x > 0.0 && defend.robots[2].pos.x > 0.0);
    }

    #[test]
    fn a_formation_without_a_goalkeeper_or_attacker_still_fills_the_kicker_spot() {
        let p = place(Situation::PenaltyKick, true, Formation::from_index(13).unwrap());
        assert!(p.robots.iter().any(|r| (r.pos - Vec2::new(0.375 - ROBOT_SIZE, 0.0)).norm() < 1e-6), "DDD: {p:?}");
    }
}
