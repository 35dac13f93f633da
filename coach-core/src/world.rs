//! The world state a coach sees: the ball and both teams' robots, in the team-relative frame.
//!
//! Vision arrives as a [`RawFrame`], plain data with nothing checked (as a FIRASim `Frame` or a
//! camera system gives it). [`World::from_raw`] validates it and turns it into a [`World`] that
//! cannot hold an invalid state: every number is finite, every position is on or near the field,
//! every id is 0, 1 or 2 and appears once. A robot absent from the frame is `None` (unseen), never
//! invented. Headings are stored as unit vectors, so turning the frame by π is an exact negation.
//!
//! No function here panics, whatever the raw frame holds.
//!
//! ```
//! use coach_core::field::Side;
//! use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor, World};
//! let mut raw = RawFrame::default();
//! raw.ball = Some(RawBall { x: 0.3, y: 0.1, vx: 0.0, vy: 0.0 });
//! raw.blue.push(RawRobot { id: 1, x: -0.5, ..RawRobot::default() }).unwrap();
//! let world = World::from_raw(&raw, TeamColor::Blue, Side::Right).unwrap();
//! assert_eq!(world.ball.pos.x, -0.3); // the blue team defends +x: its frame is turned by π
//! assert!(world.ours[0].is_none() && world.ours[1].is_some());
//! ```

use core::fmt;

use serde::{Deserialize, Serialize};

use crate::field::{GOAL_DEPTH, HALF_LENGTH, HALF_WIDTH, Side, Vec2};

/// Robots in one team.
pub const ROBOTS_PER_TEAM: usize = 3;
/// Most robot detections of one colour a raw frame can carry.
pub const MAX_RAW_ROBOTS: usize = 8;
/// How far past the field (and the goals) a detection may lie before it is refused, metres.
pub const FIELD_MARGIN: f32 = 0.15;
/// Fastest plausible speed of anything on the field, m/s; faster detections are refused.
pub const MAX_PLAUSIBLE_SPEED: f32 = 10.0;
/// Fastest plausible turn rate of a robot, rad/s.
pub const MAX_PLAUSIBLE_TURN_RATE: f32 = 100.0;

/// A team's colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TeamColor {
    /// The yellow team.
    Yellow,
    /// The blue team.
    Blue,
}

impl TeamColor {
    /// The other colour.
    pub const fn other(self) -> TeamColor {
        match self {
            TeamColor::Yellow => TeamColor::Blue,
            TeamColor::Blue => TeamColor::Yellow,
        }
    }
}

/// The ball as vision reports it, absolute coordinates, nothing checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RawBall {
    /// Position x, metres.
    pub x: f32,
    /// Position y, metres.
    pub y: f32,
    /// Velocity x, m/s.
    pub vx: f32,
    /// Velocity y, m/s.
    pub vy: f32,
}

/// One robot as vision reports it, absolute coordinates, nothing checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RawRobot {
    /// The robot's id within its team.
    pub id: u32,
    /// Position x, metres.
    pub x: f32,
    /// Position y, metres.
    pub y: f32,
    /// Heading, radians counter-clockwise from +x.
    pub orientation: f32,
    /// Velocity x, m/s.
    pub vx: f32,
    /// Velocity y, m/s.
    pub vy: f32,
    /// Turn rate, rad/s counter-clockwise.
    pub vorientation: f32,
}

/// One vision frame as it arrives, nothing checked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RawFrame {
    /// The ball, if vision saw it.
    pub ball: Option<RawBall>,
    /// Yellow robots seen.
    pub yellow: heapless::Vec<RawRobot, MAX_RAW_ROBOTS>,
    /// Blue robots seen.
    pub blue: heapless::Vec<RawRobot, MAX_RAW_ROBOTS>,
}

impl RawFrame {
    /// The robots of one colour.
    pub fn team(&self, color: TeamColor) -> &[RawRobot] {
        match color {
            TeamColor::Yellow => &self.yellow,
            TeamColor::Blue => &self.blue,
        }
    }

    /// The robots of one colour, to change.
    pub fn team_mut(&mut self, color: TeamColor) -> &mut heapless::Vec<RawRobot, MAX_RAW_ROBOTS> {
        match color {
            TeamColor::Yellow => &mut self.yellow,
            TeamColor::Blue => &mut self.blue,
        }
    }
}

/// The ball, validated, in the team frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ball {
    /// Position, metres.
    pub pos: Vec2,
    /// Velocity, m/s.
    pub vel: Vec2,
}

/// One robot, validated, in the team frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Position of its centre, metres.
    pub pos: Vec2,
    /// Unit vector along its heading (cos θ, sin θ).
    pub heading: Vec2,
    /// Velocity, m/s.
    pub vel: Vec2,
    /// Turn rate, rad/s counter-clockwise.
    pub omega: f32,
}

impl Robot {
    /// A robot standing still at `pos`, facing `angle` radians.
    pub fn at(pos: Vec2, angle: f32) -> Robot {
        Robot { pos, heading: Vec2::new(libm::cosf(angle), libm::sinf(angle)), vel: Vec2::zeros(), omega: 0.0 }
    }

    /// Heading angle, radians in (−π, π].
    pub fn angle(&self) -> f32 {
        libm::atan2f(self.heading.y, self.heading.x)
    }
}

/// What a coach knows of the field in one frame, in its team's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct World {
    /// The ball.
    pub ball: Ball,
    /// Own robots by id; `None` when unseen this frame.
    pub ours: [Option<Robot>; ROBOTS_PER_TEAM],
    /// Opponent robots by id; `None` when unseen this frame.
    pub theirs: [Option<Robot>; ROBOTS_PER_TEAM],
}

/// The thing a [`WorldError`] is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Object {
    /// The ball.
    Ball,
    /// A robot of the given colour and reported id.
    Robot(TeamColor, u32),
}

/// Why a raw frame was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum WorldError {
    /// Vision did not see the ball.
    BallMissing,
    /// A number was NaN or infinite.
    NotFinite(Object),
    /// A position lay further than [`FIELD_MARGIN`] outside the field.
    OutOfField(Object),
    /// A speed or turn rate was beyond what anything on a VSSS field can do.
    ImplausibleSpeed(Object),
    /// A robot id outside 0..3.
    UnknownId(Object),
    /// Two detections of one colour had the same id.
    DuplicateId(Object),
}

impl fmt::Display for WorldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WorldError::BallMissing => write!(f, "the ball is not in the frame"),
            WorldError::NotFinite(o) => write!(f, "{o:?} has a NaN or infinite value"),
            WorldError::OutOfField(o) => write!(f, "{o:?} is far outside the field"),
            WorldError::ImplausibleSpeed(o) => write!(f, "{o:?} moves implausibly fast"),
            WorldError::UnknownId(o) => write!(f, "{o:?} has an id outside 0..{ROBOTS_PER_TEAM}"),
            WorldError::DuplicateId(o) => write!(f, "{o:?} appears twice"),
        }
    }
}

impl core::error::Error for WorldError {}

fn check_position(x: f32, y: f32, what: Object) -> Result<Vec2, WorldError> {
    if !(x.is_finite() && y.is_finite()) {
        return Err(WorldError::NotFinite(what));
    }
    if libm::fabsf(x) > HALF_LENGTH + GOAL_DEPTH + FIELD_MARGIN || libm::fabsf(y) > HALF_WIDTH + FIELD_MARGIN {
        return Err(WorldError::OutOfField(what));
    }
    Ok(Vec2::new(x, y))
}

fn check_velocity(vx: f32, vy: f32, what: Object) -> Result<Vec2, WorldError> {
    if !(vx.is_finite() && vy.is_finite()) {
        return Err(WorldError::NotFinite(what));
    }
    let v = Vec2::new(vx, vy);
    if v.norm() > MAX_PLAUSIBLE_SPEED {
        return Err(WorldError::ImplausibleSpeed(what));
    }
    Ok(v)
}

fn team_robots(raw: &[RawRobot], color: TeamColor, side: Side) -> Result<[Option<Robot>; ROBOTS_PER_TEAM], WorldError> {
    let mut robots = [None; ROBOTS_PER_TEAM];
    for r in raw {
        let what = Object::Robot(color, r.id);
        let pos = check_position(r.x, r.y, what)?;
        let vel = check_velocity(r.vx, r.vy, what)?;
        if !(r.orientation.is_finite() && r.vorientation.is_finite()) {
            return Err(WorldError::NotFinite(what));
        }
        if libm::fabsf(r.vorientation) > MAX_PLAUSIBLE_TURN_RATE {
            return Err(WorldError::ImplausibleSpeed(what));
        }
        let slot = usize::try_from(r.id).ok().and_then(|i| robots.get_mut(i)).ok_or(WorldError::UnknownId(what))?;
        if slot.is_some() {
            return Err(WorldError::DuplicateId(what));
        }
        let heading = Vec2::new(libm::cosf(r.orientation), libm::sinf(r.orientation));
        *slot = Some(Robot {
            pos: side.to_team(pos),
            heading: side.to_team(heading),
            vel: side.to_team(vel),
            omega: r.vorientation,
        });
    }
    Ok(robots)
}

impl World {
    /// Validates a raw frame and expresses it in the frame of the team of colour `team`
    /// defending `side`.
    pub fn from_raw(raw: &RawFrame, team: TeamColor, side: Side) -> Result<World, WorldError> {
        let b = raw.ball.ok_or(WorldError::BallMissing)?;
        let ball = Ball {
            pos: side.to_team(check_position(b.x, b.y, Object::Ball)?),
            vel: side.to_team(check_velocity(b.vx, b.vy, Object::Ball)?),
        };
        Ok(World {
            ball,
            ours: team_robots(raw.team(team), team, side)?,
            theirs: team_robots(raw.team(team.other()), team.other(), side)?,
        })
    }

    /// The frame a camera would give of this world, seen by `team` defending `side`: the
    /// inverse of [`World::from_raw`] for what it accepts, every seen robot under its id and
    /// the unseen ones left out.
    pub fn to_raw(&self, team: TeamColor, side: Side) -> RawFrame {
        let (ball_pos, ball_vel) = (side.to_absolute(self.ball.pos), side.to_absolute(self.ball.vel));
        let ball = RawBall { x: ball_pos.x, y: ball_pos.y, vx: ball_vel.x, vy: ball_vel.y };
        let mut raw = RawFrame { ball: Some(ball), ..RawFrame::default() };
        for (is_ours, id, robot) in self.seen_robots() {
            let (pos, vel, heading) =
                (side.to_absolute(robot.pos), side.to_absolute(robot.vel), side.to_absolute(robot.heading));
            let raw_robot = RawRobot {
                id: id as u32,
                x: pos.x,
                y: pos.y,
                orientation: libm::atan2f(heading.y, heading.x),
                vx: vel.x,
                vy: vel.y,
                vorientation: robot.omega,
            };
            let color = if is_ours { team } else { team.other() };
            let robots = match color {
                TeamColor::Yellow => &mut raw.yellow,
                TeamColor::Blue => &mut raw.blue,
            };
            // At most three robots a team, in lists of MAX_RAW_ROBOTS.
            let _ = robots.push(raw_robot);
        }
        raw
    }

    /// The same world seen by the other team: frame turned by π, teams swapped.
    pub fn for_opponent(&self) -> World {
        let turn =
            |r: &Option<Robot>| r.map(|r| Robot { pos: -r.pos, heading: -r.heading, vel: -r.vel, omega: r.omega });
        World {
            ball: Ball { pos: -self.ball.pos, vel: -self.ball.vel },
            ours: [turn(&self.theirs[0]), turn(&self.theirs[1]), turn(&self.theirs[2])],
            theirs: [turn(&self.ours[0]), turn(&self.ours[1]), turn(&self.ours[2])],
        }
    }

    /// Every robot seen, own and opponent, with whether it is one of ours.
    pub fn seen_robots(&self) -> impl Iterator<Item = (bool, usize, &Robot)> {
        let ours = self.ours.iter().enumerate().filter_map(|(i, r)| r.as_ref().map(|r| (true, i, r)));
        let theirs = self.theirs.iter().enumerate().filter_map(|(i, r)| r.as_ref().map(|r| (false, i, r)));
        ours.chain(theirs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn frame() -> RawFrame {
        let mut raw = RawFrame { ball: Some(RawBall { x: 0.1, y: -0.2, vx: 0.5, vy: 0.0 }), ..RawFrame::default() };
        for id in 0..3 {
            raw.yellow
                .push(RawRobot { id, x: -0.3, y: 0.1 * id as f32, orientation: 0.5, ..RawRobot::default() })
                .unwrap();
            raw.blue.push(RawRobot { id, x: 0.3, y: -0.1 * id as f32, ..RawRobot::default() }).unwrap();
        }
        raw
    }

    #[test]
    fn a_valid_frame_is_accepted_in_both_frames() {
        let raw = frame();
        let y = World::from_raw(&raw, TeamColor::Yellow, Side::Left).unwrap();
        let b = World::from_raw(&raw, TeamColor::Blue, Side::Right).unwrap();
        assert_eq!(y.ball.pos, Vec2::new(0.1, -0.2));
        assert_eq!(b.ball.pos, Vec2::new(-0.1, 0.2));
        assert_eq!(b.ball.vel, Vec2::new(-0.5, 0.0));
        assert_eq!(y.for_opponent(), b);
        assert!((y.ours[0].unwrap().angle() - 0.5).abs() < 1e-6);
    }

    #[test]
    fn bad_values_are_refused_with_what_was_wrong() {
        let mut raw = frame();
        raw.yellow[1].x = f32::NAN;
        assert_eq!(
            World::from_raw(&raw, TeamColor::Yellow, Side::Left),
            Err(WorldError::NotFinite(Object::Robot(TeamColor::Yellow, 1)))
        );
        let mut raw = frame();
        raw.ball = Some(RawBall { x: 3.0, ..RawBall::default() });
        assert_eq!(World::from_raw(&raw, TeamColor::Blue, Side::Left), Err(WorldError::OutOfField(Object::Ball)));
        let mut raw = frame();
        raw.blue[2].id = 7;
        assert_eq!(
            World::from_raw(&raw, TeamColor::Yellow, Side::Left),
            Err(WorldError::UnknownId(Object::Robot(TeamColor::Blue, 7)))
        );
        let mut raw = frame();
        raw.blue[2].id = 0;
        assert_eq!(
            World::from_raw(&raw, TeamColor::Yellow, Side::Left),
            Err(WorldError::DuplicateId(Object::Robot(TeamColor::Blue, 0)))
        );
        let mut raw = frame();
        raw.ball = None;
        assert_eq!(World::from_raw(&raw, TeamColor::Yellow, Side::Left), Err(WorldError::BallMissing));
        let mut raw = frame();
        raw.yellow[0].vx = 50.0;
        assert!(matches!(World::from_raw(&raw, TeamColor::Yellow, Side::Left), Err(WorldError::ImplausibleSpeed(_))));
    }

    #[test]
    fn a_world_turned_back_into_a_frame_reads_as_the_same_world() {
        let mut raw = frame();
        raw.blue.remove(1);
        for (team, side) in
            [(TeamColor::Yellow, Side::Left), (TeamColor::Blue, Side::Left), (TeamColor::Blue, Side::Right)]
        {
            let world = World::from_raw(&raw, team, side).unwrap();
            let back = world.to_raw(team, side);
            assert_eq!((back.yellow.len(), back.blue.len()), (3, 2), "the unseen robot left out");
            let again = World::from_raw(&back, team, side).unwrap();
            assert!((again.ball.pos - world.ball.pos).norm() < 1e-6 && again.ball.vel == world.ball.vel);
            for (a, b) in again.ours.iter().chain(&again.theirs).zip(world.ours.iter().chain(&world.theirs)) {
                match (a, b) {
                    (Some(a), Some(b)) => {
                        assert!((a.pos - b.pos).norm() < 1e-6 && (a.heading - b.heading).norm() < 1e-5)
                    }
                    (a, b) => assert_eq!(a.is_none(), b.is_none()),
                }
            }
        }
    }

    #[test]
    fn missing_robots_are_unseen_not_invented() {
        let mut raw = frame();
        raw.blue.remove(1);
        let w = World::from_raw(&raw, TeamColor::Yellow, Side::Left).unwrap();
        assert!(w.theirs[1].is_none());
        assert_eq!(w.seen_robots().count(), 5);
    }

    proptest! {
        #[test]
        fn any_raw_frame_is_accepted_or_refused_without_panic(
            vals in proptest::collection::vec(any::<f32>(), 36),
            ids in proptest::collection::vec(any::<u32>(), 6),
        ) {
            let mut raw = RawFrame { ball: Some(RawBall { x: vals[0], y: vals[1], vx: vals[2], vy: vals[3] }), ..RawFrame::default() };
            for (k, id) in ids.iter().enumerate() {
                let v = &vals[4 + 5 * k..];
                let r = RawRobot { id: *id % 5, x: v[0], y: v[1], orientation: v[2], vx: v[3], vy: v[4], vorientation: 0.0 };
                let team = if k % 2 == 0 { &mut raw.yellow } else { &mut raw.blue };
                team.push(r).unwrap();
            }
            if let Ok(w) = World::from_raw(&raw, TeamColor::Yellow, Side::Right) {
                prop_assert!(w.ball.pos.iter().all(|v| v.is_finite()));
                for (_, _, r) in w.seen_robots() {
                    prop_assert!((r.heading.norm() - 1.0).abs() < 1e-3);
                }
            }
        }
    }
}
