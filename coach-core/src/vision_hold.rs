//! Short gaps in vision bridged: a ball or robot missing from a frame is stood in for by its last
//! sighting, moved on at the velocity it had then, for up to a hold time.
//!
//! Cameras lose the ball for a few frames when a robot covers it, and a robot when its marker is
//! misread. Without a hold, [`World::from_raw`] refuses a frame without the ball, and the coach
//! stops every robot for it; a missing robot of ours is stopped and its role handed to another.
//! A [`VisionHold`] sits between the raw frame and [`World::from_raw`]: [`VisionHold::fill`] puts
//! in every object (the ball, robots 0..3 of either colour) that the frame lacks and a frame that
//! validated showed within [`VisionHold::hold_us`], and [`VisionHold::remember`] keeps the
//! sightings of a frame that validated. A stand-in is never remembered, so a gap is bridged for
//! at most the hold after the last real sighting; then the frame is refused (no ball) or the robot
//! is unseen, as before.
//!
//! A stand-in moves on in a straight line at its last velocity (a robot turns on at its last turn
//! rate), and stays inside the walls: the field with its goals. The hold knows nothing of
//! restarts: for up to the hold after the referee moves the ball, a covered ball is stood in for
//! where it was going. It works on absolute coordinates, so a change of side does not touch it,
//! and it is the same for both teams. With nothing missing it changes nothing and copies nothing.
//! No function here panics.
//!
//! The coach's own vision timeout counts from the last frame that became commands, held ones
//! included, so after the last real sighting of the ball the robots may run on it for up to the
//! hold and then the timeout: 200 ms with the defaults.
//!
//! ```
//! use coach_core::field::Side;
//! use coach_core::vision_hold::VisionHold;
//! use coach_core::world::{RawBall, RawFrame, TeamColor};
//! let mut hold = VisionHold::default();
//! let mut raw = RawFrame { ball: Some(RawBall { x: 0.1, y: 0.0, vx: 1.0, vy: 0.0 }), ..RawFrame::default() };
//! assert_eq!(hold.world(0, &raw, TeamColor::Yellow, Side::Left).unwrap().stood_in, 0);
//! raw.ball = None; // covered by a robot, 50 ms later
//! let held = hold.world(50_000, &raw, TeamColor::Yellow, Side::Left).unwrap();
//! assert_eq!(held.stood_in, 1);
//! assert!((held.world.ball.pos.x - 0.15).abs() < 1e-6);
//! assert!(hold.world(200_000, &raw, TeamColor::Yellow, Side::Left).is_err(), "past the hold");
//! ```

use crate::field::{GOAL_DEPTH, HALF_LENGTH, HALF_WIDTH, Side};
use crate::world::{ROBOTS_PER_TEAM, RawBall, RawFrame, RawRobot, TeamColor, World, WorldError};

/// The default hold, microseconds: six frames at 60 Hz, the coach's vision timeout (the coach
/// module checks the two agree).
pub const HOLD_US: u64 = 100_000;

const COLORS: [TeamColor; 2] = [TeamColor::Yellow, TeamColor::Blue];

/// One object as last seen, and when.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sighting<T> {
    at_us: u64,
    seen: T,
}

/// A sighting within the hold and how old it is.
struct Aged<T> {
    seen: T,
    age_secs: f32,
}

/// The last sightings of the ball and of robots 0..3 of each colour.
#[derive(Clone, Debug, PartialEq)]
pub struct VisionHold {
    hold_us: u64,
    ball: Option<Sighting<RawBall>>,
    robots: [[Option<Sighting<RawRobot>>; ROBOTS_PER_TEAM]; 2],
}

/// A frame with stand-ins put in, and how many.
#[derive(Clone, Debug, PartialEq)]
pub struct Filled {
    /// The frame, stand-ins included.
    pub frame: RawFrame,
    /// Objects stood in for (the ball and robots), at least 1.
    pub stood_in: u8,
}

/// A validated world and how many of its objects were stood in for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldWorld {
    /// The world, in the team's frame.
    pub world: World,
    /// Objects stood in for (the ball and robots); 0 when the frame had everything it needed.
    pub stood_in: u8,
}

impl Default for VisionHold {
    fn default() -> Self {
        VisionHold::new(HOLD_US)
    }
}

impl VisionHold {
    /// A hold that has seen nothing, bridging gaps of up to `hold_us` (0 bridges none).
    pub const fn new(hold_us: u64) -> VisionHold {
        VisionHold { hold_us, ball: None, robots: [[None; ROBOTS_PER_TEAM]; 2] }
    }

    /// The longest gap bridged, microseconds.
    pub fn hold_us(&self) -> u64 {
        self.hold_us
    }

    /// Forgets every sighting.
    pub fn clear(&mut self) {
        *self = VisionHold::new(self.hold_us);
    }

    /// `raw` with every object it lacks that was seen within the hold before `now_us` put in, or
    /// `None` when there is nothing to put in.
    pub fn fill(&self, now_us: u64, raw: &RawFrame) -> Option<Filled> {
        let mut filled: Option<Filled> = None;
        if raw.ball.is_none()
            && let Some(ball) = self.fresh(self.ball.as_ref(), now_us)
        {
            let f = copy_of(&mut filled, raw);
            f.frame.ball = Some(ball_moved_on(ball.seen, ball.age_secs));
            f.stood_in += 1;
        }
        for (color, sightings) in COLORS.into_iter().zip(&self.robots) {
            for (id, sighting) in (0u32..).zip(sightings) {
                if raw.team(color).iter().any(|r| r.id == id) {
                    continue;
                }
                if let Some(robot) = self.fresh(sighting.as_ref(), now_us) {
                    let f = copy_of(&mut filled, raw);
                    // A full list holds an id outside 0..3, and the frame is refused whatever
                    // is put in.
                    if f.frame.team_mut(color).push(robot_moved_on(robot.seen, robot.age_secs)).is_ok() {
                        f.stood_in += 1;
                    }
                }
            }
        }
        filled.filter(|f| f.stood_in > 0)
    }

    /// Keeps the sightings of `raw`, seen at `now_us`: the ball, and robots with ids 0..3. Call it
    /// with frames that validated; values that are not finite are not kept.
    pub fn remember(&mut self, now_us: u64, raw: &RawFrame) {
        if let Some(ball) = raw.ball.filter(|b| [b.x, b.y, b.vx, b.vy].iter().all(|v| v.is_finite())) {
            self.ball = Some(Sighting { at_us: now_us, seen: ball });
        }
        for (color, sightings) in COLORS.into_iter().zip(self.robots.iter_mut()) {
            for robot in raw.team(color) {
                let finite = [robot.x, robot.y, robot.orientation, robot.vx, robot.vy, robot.vorientation]
                    .iter()
                    .all(|v| v.is_finite());
                let slot = usize::try_from(robot.id).ok().and_then(|id| sightings.get_mut(id));
                if let (true, Some(slot)) = (finite, slot) {
                    *slot = Some(Sighting { at_us: now_us, seen: *robot });
                }
            }
        }
    }

    /// The world of `raw` for the team of colour `team` defending `side`, with the gaps bridged:
    /// [`VisionHold::fill`], then [`World::from_raw`], then, if the frame validated,
    /// [`VisionHold::remember`] of `raw`'s own sightings.
    pub fn world(&mut self, now_us: u64, raw: &RawFrame, team: TeamColor, side: Side) -> Result<HeldWorld, WorldError> {
        let filled = self.fill(now_us, raw);
        let (frame, stood_in) = filled.as_ref().map_or((raw, 0), |f| (&f.frame, f.stood_in));
        let world = World::from_raw(frame, team, side)?;
        self.remember(now_us, raw);
        Ok(HeldWorld { world, stood_in })
    }

    /// The sighting and its age at `now_us`, if it is within the hold.
    fn fresh<T: Copy>(&self, sighting: Option<&Sighting<T>>, now_us: u64) -> Option<Aged<T>> {
        let s = sighting?;
        let age_us = now_us.saturating_sub(s.at_us);
        (age_us <= self.hold_us && self.hold_us > 0).then_some(Aged { seen: s.seen, age_secs: age_us as f32 * 1e-6 })
    }
}

/// The frame being filled, copied from `raw` the first time something is put in.
fn copy_of<'a>(filled: &'a mut Option<Filled>, raw: &RawFrame) -> &'a mut Filled {
    filled.get_or_insert_with(|| Filled { frame: raw.clone(), stood_in: 0 })
}

/// A position kept inside the walls (the field and its goals).
fn inside_walls(x: f32, y: f32) -> (f32, f32) {
    (x.clamp(-(HALF_LENGTH + GOAL_DEPTH), HALF_LENGTH + GOAL_DEPTH), y.clamp(-HALF_WIDTH, HALF_WIDTH))
}

fn ball_moved_on(ball: RawBall, dt: f32) -> RawBall {
    let (x, y) = inside_walls(ball.x + ball.vx * dt, ball.y + ball.vy * dt);
    RawBall { x, y, ..ball }
}

fn robot_moved_on(robot: RawRobot, dt: f32) -> RawRobot {
    let (x, y) = inside_walls(robot.x + robot.vx * dt, robot.y + robot.vy * dt);
    RawRobot { x, y, orientation: robot.orientation + robot.vorientation * dt, ..robot }
}

#[cfg(test)]
mod tests;
