//! Vision lead: a late frame's world carried forward to the time the coach acts on it.
//!
//! A camera frame reaches the coach some time after it was taken (exposure, the vision software,
//! the network), so the field it shows has moved on, and a robot steered by a stale picture of
//! itself overshoots. [`lead`] moves every object of a [`World`] along its measured velocity for
//! that time: each robot along its velocity and turned at its turn rate, the ball along its
//! velocity. Velocities are kept, and no object is carried through a wall it was inside of. It
//! knows nothing of the commands sent meanwhile, of contacts or of bounces, so it is right for
//! the tens of milliseconds a vision system takes, not for long gaps (the vision hold's job).
//!
//! A lead of 0, the default, returns the world unchanged. The work is bounded (seven objects) and
//! no input makes it panic: a lead beyond [`MAX_LEAD_US`] is taken as that.
//!
//! ```
//! use coach_core::field::Vec2;
//! use coach_core::vision_lead::lead;
//! use coach_core::world::{Robot, World};
//! let mut world = World::default();
//! world.ours[0] = Some(Robot { vel: Vec2::new(1.0, 0.0), ..Robot::at(Vec2::new(0.1, 0.0), 0.0) });
//! let led = lead(&world, 50_000);
//! assert!((led.ours[0].unwrap().pos.x - 0.15).abs() < 1e-6);
//! assert_eq!(lead(&world, 0), world);
//! ```

use crate::field::{BALL_RADIUS, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_SIZE, Vec2};
use crate::world::World;

/// The longest lead applied, microseconds: longer ones are taken as this.
pub const MAX_LEAD_US: u64 = 200_000;

/// `world` as it will be `lead_us` microseconds on, if everything keeps its velocity.
pub fn lead(world: &World, lead_us: u64) -> World {
    if lead_us == 0 {
        return *world;
    }
    let t = lead_us.min(MAX_LEAD_US) as f32 * 1e-6;
    let mut led = *world;
    led.ball.pos = inside_walls(world.ball.pos, world.ball.pos + world.ball.vel * t, BALL_RADIUS);
    for robot in led.ours.iter_mut().chain(led.theirs.iter_mut()).flatten() {
        robot.pos = inside_walls(robot.pos, robot.pos + robot.vel * t, ROBOT_SIZE / 2.0);
        let (sin, cos) = (libm::sinf(robot.omega * t), libm::cosf(robot.omega * t));
        let h = robot.heading;
        robot.heading = Vec2::new(cos * h.x - sin * h.y, sin * h.x + cos * h.y);
    }
    led
}

/// `to`, held inside the walls an object of half-size `radius` at `from` is inside of: the side
/// walls (a goal's own, for an object in the goal), the end walls, and the goal's back wall
/// within the goal mouth. An object already past a wall (vision puts it there) is not pulled back
/// beyond where it was.
fn inside_walls(from: Vec2, to: Vec2, radius: f32) -> Vec2 {
    let bound = |was: f32, limit: f32| limit.max(libm::fabsf(was));
    let in_goal = libm::fabsf(from.x) > HALF_LENGTH - radius;
    let side = if in_goal { GOAL_WIDTH / 2.0 } else { HALF_WIDTH };
    let y_limit = bound(from.y, side - radius);
    let y = to.y.clamp(-y_limit, y_limit);
    let in_mouth = libm::fabsf(y) < GOAL_WIDTH / 2.0 - radius && libm::fabsf(from.y) < GOAL_WIDTH / 2.0 - radius;
    let end = if in_mouth { HALF_LENGTH + GOAL_DEPTH } else { HALF_LENGTH };
    let x_limit = bound(from.x, end - radius);
    Vec2::new(to.x.clamp(-x_limit, x_limit), y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{Ball, Robot};

    fn moving(pos: Vec2, angle: f32, vel: Vec2, omega: f32) -> Robot {
        Robot { vel, omega, ..Robot::at(pos, angle) }
    }

    #[test]
    fn every_object_moves_along_its_velocity_and_robots_turn() {
        let mut world =
            World { ball: Ball { pos: Vec2::new(0.0, 0.1), vel: Vec2::new(-2.0, 1.0) }, ..World::default() };
        world.ours[1] = Some(moving(Vec2::new(0.2, -0.1), 0.0, Vec2::new(0.0, 0.8), 10.0));
        world.theirs[2] = Some(moving(Vec2::new(-0.3, 0.3), 1.0, Vec2::new(0.5, 0.5), -4.0));
        let led = lead(&world, 40_000);
        assert!((led.ball.pos - Vec2::new(-0.08, 0.14)).norm() < 1e-6, "{:?}", led.ball.pos);
        assert_eq!(led.ball.vel, world.ball.vel);
        let ours = led.ours[1].unwrap();
        assert!((ours.pos - Vec2::new(0.2, -0.068)).norm() < 1e-6);
        assert!((ours.angle() - 0.4).abs() < 1e-5, "turned 10 rad/s for 40 ms: {}", ours.angle());
        assert!((ours.heading.norm() - 1.0).abs() < 1e-6);
        let theirs = led.theirs[2].unwrap();
        assert!((theirs.pos - Vec2::new(-0.28, 0.32)).norm() < 1e-6);
        assert!((theirs.angle() - 0.84).abs() < 1e-5);
        assert_eq!((led.ours[0], led.theirs[0]), (None, None), "unseen robots stay unseen");
    }

    #[test]
    fn no_lead_changes_nothing_and_a_long_one_is_capped() {
        let mut world = World { ball: Ball { pos: Vec2::zeros(), vel: Vec2::new(0.1, 0.0) }, ..World::default() };
        world.ours[0] = Some(moving(Vec2::new(0.1, 0.1), 2.0, Vec2::new(0.3, -0.2), 1.0));
        assert_eq!(lead(&world, 0), world);
        assert_eq!(lead(&world, u64::MAX), lead(&world, MAX_LEAD_US));
        assert!((lead(&world, u64::MAX).ball.pos.x - 0.02).abs() < 1e-6);
    }

    #[test]
    fn nothing_is_carried_through_a_wall() {
        let mut world = World { ball: Ball { pos: Vec2::new(0.3, 0.6), vel: Vec2::new(0.0, 3.0) }, ..World::default() };
        world.ours[0] = Some(moving(Vec2::new(0.7, 0.4), 0.0, Vec2::new(2.0, 0.0), 0.0));
        world.ours[1] = Some(moving(Vec2::new(0.7, 0.0), 0.0, Vec2::new(2.0, 0.0), 0.0));
        world.theirs[0] = Some(moving(Vec2::new(-0.2, 0.66), 0.0, Vec2::new(0.0, 1.0), 0.0));
        let led = lead(&world, MAX_LEAD_US);
        assert!((led.ball.pos.y - (HALF_WIDTH - BALL_RADIUS)).abs() < 1e-6, "{:?}", led.ball.pos);
        assert!((led.ours[0].unwrap().pos.x - (HALF_LENGTH - ROBOT_SIZE / 2.0)).abs() < 1e-6);
        let in_goal = led.ours[1].unwrap().pos.x;
        assert!((in_goal - (HALF_LENGTH + GOAL_DEPTH - ROBOT_SIZE / 2.0)).abs() < 1e-6, "into the goal: {in_goal}");
        assert!((led.theirs[0].unwrap().pos.y - 0.66).abs() < 1e-6, "already past the wall: held where it was seen");
        let mut in_goal = World::default();
        in_goal.ours[2] = Some(moving(Vec2::new(-0.8, 0.1), 0.0, Vec2::new(0.0, 2.0), 0.0));
        let held = lead(&in_goal, MAX_LEAD_US).ours[2].unwrap().pos;
        assert!(
            (held - Vec2::new(-0.8, GOAL_WIDTH / 2.0 - ROBOT_SIZE / 2.0)).norm() < 1e-6,
            "the goal's side wall: {held:?}"
        );
    }

    #[test]
    fn any_input_gives_an_answer() {
        let mut world = World {
            ball: Ball { pos: Vec2::new(f32::NAN, 0.0), vel: Vec2::new(f32::INFINITY, 0.0) },
            ..World::default()
        };
        world.ours[0] = Some(moving(Vec2::new(0.0, 0.0), 0.0, Vec2::new(f32::MAX, -f32::MAX), f32::NAN));
        for lead_us in [1, 16_667, MAX_LEAD_US, u64::MAX] {
            let led = lead(&world, lead_us);
            assert_eq!(led.ours[0].map(|r| r.vel), world.ours[0].map(|r| r.vel), "velocities are kept");
            assert_eq!(led.ours[1], None);
        }
    }
}
