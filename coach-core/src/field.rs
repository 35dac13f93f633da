//! VSSS Division B (3 v 3) field geometry, and the team-relative frame.
//!
//! Coordinates are metres from the centre of the field, x along its length, y across it.
//! Every module above this one works in the **team-relative frame**: the team's own goal is at −x
//! and the opponent's at +x, whatever the team's colour and whichever side it defends. Turning an
//! absolute position into that frame is a rotation by π about the centre (x, y → −x, −y), which
//! keeps the handedness of the field, so wheel commands and angular speeds need no change. The
//! rotation is exact in floating point (a negation), so applying it twice gives back the very
//! same bits.
//!
//! ```
//! use coach_core::field::{self, Side, Vec2};
//! let p = Vec2::new(0.6, -0.1);
//! assert!(field::in_goal_area(Side::Right.to_team(p), field::Goal::Opponent) == false);
//! assert_eq!(Side::Right.to_team(Side::Right.to_team(p)), p);
//! assert!(field::in_goal_area(Vec2::new(-0.70, 0.1), field::Goal::Own));
//! ```

use serde::{Deserialize, Serialize};

/// A point or a vector on the field, in metres.
pub type Vec2 = nalgebra::Vector2<f32>;

/// Length of the playing field, goal line to goal line.
pub const FIELD_LENGTH: f32 = 1.50;
/// Width of the playing field, wall to wall.
pub const FIELD_WIDTH: f32 = 1.30;
/// Half the length: the goal lines are at x = ±HALF_LENGTH.
pub const HALF_LENGTH: f32 = FIELD_LENGTH / 2.0;
/// Half the width: the side walls are at y = ±HALF_WIDTH.
pub const HALF_WIDTH: f32 = FIELD_WIDTH / 2.0;
/// Width of the goal mouth.
pub const GOAL_WIDTH: f32 = 0.40;
/// Depth of the goal behind the goal line.
pub const GOAL_DEPTH: f32 = 0.10;
/// Depth of the goal area, measured into the field from the goal line.
pub const GOAL_AREA_DEPTH: f32 = 0.15;
/// Width of the goal area.
pub const GOAL_AREA_WIDTH: f32 = 0.70;
/// Distance of the penalty mark from the goal line.
pub const PENALTY_MARK_DISTANCE: f32 = 0.375;
/// Radius of the centre circle.
pub const CENTER_RADIUS: f32 = 0.20;
/// Length of each leg of the 45° triangles that cut the four corners.
pub const CORNER_LEG: f32 = 0.07;
/// Thickness of the walls (outside the playing field).
pub const WALL_THICKNESS: f32 = 0.025;
/// |x| and |y| of the four free-ball marks.
pub const FREE_BALL_MARK: (f32, f32) = (0.375, 0.40);
/// Radius of the ball (a golf ball).
pub const BALL_RADIUS: f32 = 0.0215;
/// Side of a robot's square footprint.
pub const ROBOT_SIZE: f32 = 0.075;

/// Which of the two goals, seen from a team.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Goal {
    /// The goal the team defends, at −x in its frame.
    Own,
    /// The goal the team attacks, at +x in its frame.
    Opponent,
}

impl Goal {
    /// The sign of x on this goal's side of the field in the team frame.
    pub const fn sign(self) -> f32 {
        match self {
            Goal::Own => -1.0,
            Goal::Opponent => 1.0,
        }
    }

    /// The centre of this goal's mouth (on the goal line), in the team frame.
    pub fn center(self) -> Vec2 {
        Vec2::new(self.sign() * HALF_LENGTH, 0.0)
    }

    /// The other goal.
    pub const fn other(self) -> Goal {
        match self {
            Goal::Own => Goal::Opponent,
            Goal::Opponent => Goal::Own,
        }
    }
}

/// The side of the field (in absolute coordinates) whose goal a team defends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// Defends the goal at absolute −x: its frame is the absolute frame.
    Left,
    /// Defends the goal at absolute +x: its frame is the absolute frame turned by π.
    Right,
}

impl Side {
    /// The other side (teams swap sides at half time).
    pub const fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// Turns an absolute point or vector into this team's frame (and back: the map is its own
    /// inverse, exactly).
    pub fn to_team(self, v: Vec2) -> Vec2 {
        match self {
            Side::Left => v,
            Side::Right => -v,
        }
    }

    /// Turns a team-frame point or vector into absolute coordinates.
    pub fn to_absolute(self, v: Vec2) -> Vec2 {
        self.to_team(v)
    }
}

/// True when `p` (team frame) lies in the playing field proper, walls excluded and corner
/// triangles cut off. Goals are not part of it.
pub fn in_playing_field(p: Vec2) -> bool {
    let (ax, ay) = (libm::fabsf(p.x), libm::fabsf(p.y));
    ax <= HALF_LENGTH && ay <= HALF_WIDTH && ax + ay <= HALF_LENGTH + HALF_WIDTH - CORNER_LEG
}

/// True when `p` (team frame) is inside the given goal, behind its goal line.
pub fn in_goal(p: Vec2, goal: Goal) -> bool {
    let x = goal.sign() * p.x;
    x > HALF_LENGTH && x <= HALF_LENGTH + GOAL_DEPTH && libm::fabsf(p.y) <= GOAL_WIDTH / 2.0
}

/// True when `p` (team frame) is inside the goal area in front of the given goal. The goal
/// itself counts as part of the area, as the referee sees it.
pub fn in_goal_area(p: Vec2, goal: Goal) -> bool {
    let x = goal.sign() * p.x;
    ((HALF_LENGTH - GOAL_AREA_DEPTH..=HALF_LENGTH).contains(&x) && libm::fabsf(p.y) <= GOAL_AREA_WIDTH / 2.0)
        || in_goal(p, goal)
}

/// Distance from `p` (team frame) to the centre of the given goal's mouth.
pub fn distance_to_goal(p: Vec2, goal: Goal) -> f32 {
    (p - goal.center()).norm()
}

/// The penalty mark in front of the given goal, in the team frame.
pub fn penalty_mark(goal: Goal) -> Vec2 {
    Vec2::new(goal.sign() * (HALF_LENGTH - PENALTY_MARK_DISTANCE), 0.0)
}

/// A quadrant of the field, numbered as VSSReferee does: 1 top-right, then anticlockwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Quadrant {
    /// x > 0, y > 0.
    One,
    /// x < 0, y > 0.
    Two,
    /// x < 0, y < 0.
    Three,
    /// x > 0, y < 0.
    Four,
}

impl Quadrant {
    /// The quadrant holding `p` (points on an axis go to the quadrant of the positive side).
    pub fn of(p: Vec2) -> Quadrant {
        match (p.x >= 0.0, p.y >= 0.0) {
            (true, true) => Quadrant::One,
            (false, true) => Quadrant::Two,
            (false, false) => Quadrant::Three,
            (true, false) => Quadrant::Four,
        }
    }

    /// The free-ball mark of this quadrant, in the same frame the quadrant was taken in.
    pub fn free_ball_mark(self) -> Vec2 {
        let (x, y) = FREE_BALL_MARK;
        match self {
            Quadrant::One => Vec2::new(x, y),
            Quadrant::Two => Vec2::new(-x, y),
            Quadrant::Three => Vec2::new(-x, -y),
            Quadrant::Four => Vec2::new(x, -y),
        }
    }

    /// VSSReferee's number for the quadrant (1 to 4).
    pub const fn number(self) -> u8 {
        match self {
            Quadrant::One => 1,
            Quadrant::Two => 2,
            Quadrant::Three => 3,
            Quadrant::Four => 4,
        }
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    use core::f32::consts::{PI, TAU};
    if !a.is_finite() {
        return 0.0;
    }
    let mut w = libm::remainderf(a, TAU);
    if w <= -PI {
        w += TAU;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn goal_areas_are_in_front_of_each_goal() {
        assert!(in_goal_area(Vec2::new(-0.68, 0.30), Goal::Own));
        assert!(!in_goal_area(Vec2::new(-0.68, 0.40), Goal::Own));
        assert!(!in_goal_area(Vec2::new(-0.55, 0.0), Goal::Own));
        assert!(in_goal_area(Vec2::new(0.70, 0.0), Goal::Opponent));
        assert!(!in_goal_area(Vec2::new(0.70, 0.0), Goal::Own));
        assert!(in_goal_area(Vec2::new(-0.80, 0.0), Goal::Own), "inside the goal counts");
    }

    #[test]
    fn goals_are_behind_the_goal_lines() {
        assert!(in_goal(Vec2::new(-0.80, 0.1), Goal::Own));
        assert!(!in_goal(Vec2::new(-0.80, 0.25), Goal::Own));
        assert!(!in_goal(Vec2::new(-0.74, 0.0), Goal::Own));
        assert!(in_goal(Vec2::new(0.76, -0.19), Goal::Opponent));
    }

    #[test]
    fn corners_are_cut() {
        assert!(in_playing_field(Vec2::new(0.0, 0.0)));
        assert!(!in_playing_field(Vec2::new(0.74, 0.64)));
        assert!(in_playing_field(Vec2::new(0.70, 0.55)));
        assert!(!in_playing_field(Vec2::new(0.80, 0.0)));
    }

    #[test]
    fn quadrants_follow_the_referee() {
        assert_eq!(Quadrant::of(Vec2::new(0.3, 0.3)).number(), 1);
        assert_eq!(Quadrant::of(Vec2::new(-0.3, 0.3)).number(), 2);
        assert_eq!(Quadrant::of(Vec2::new(-0.3, -0.3)).number(), 3);
        assert_eq!(Quadrant::of(Vec2::new(0.3, -0.3)).number(), 4);
        assert_eq!(Quadrant::Three.free_ball_mark(), Vec2::new(-0.375, -0.40));
    }

    #[test]
    fn penalty_marks_and_goal_distance() {
        assert!((penalty_mark(Goal::Opponent).x - 0.375).abs() < 1e-6);
        assert!((distance_to_goal(Vec2::new(0.0, 0.0), Goal::Own) - 0.75).abs() < 1e-6);
    }

    proptest! {
        #[test]
        fn mirroring_twice_is_the_identity(x in -2.0f32..2.0, y in -2.0f32..2.0) {
            let p = Vec2::new(x, y);
            for side in [Side::Left, Side::Right] {
                prop_assert_eq!(side.to_absolute(side.to_team(p)), p);
            }
        }

        #[test]
        fn mirroring_swaps_the_goals(x in -1.0f32..1.0, y in -0.8f32..0.8) {
            let p = Vec2::new(x, y);
            prop_assert_eq!(in_goal_area(p, Goal::Own), in_goal_area(Side::Right.to_team(p), Goal::Opponent));
        }

        #[test]
        fn wrapped_angles_stay_in_range(a in -100.0f32..100.0) {
            let w = wrap_angle(a);
            prop_assert!(w > -core::f32::consts::PI - 1e-6 && w <= core::f32::consts::PI + 1e-6);
            prop_assert!(libm::fabsf(libm::sinf(w) - libm::sinf(a)) < 1e-3);
        }
    }
}
