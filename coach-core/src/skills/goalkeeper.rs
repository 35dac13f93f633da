//! The goalkeeper: holds the goal mouth where the ball will cross its line, and clears a slow
//! ball out of the area or off its edge; extra goalkeepers hold a line outside the area.

use core::f32::consts::FRAC_PI_2;

use crate::field::{self, GOAL_AREA_WIDTH, Goal, HALF_LENGTH, Vec2};
use crate::motion::Target;
use crate::predict::crossing;
use crate::rules;
use crate::world::{Robot, World};

use super::{Action, TeamSkills, clamp_to_field, cross, keep_out_of_area, near_own_area, normalized_or, pusher};

/// How far (m) out of its area the goalkeeper goes to clear a slow ball: one just outside, in
/// front of the goal, is no other robot's (a defender cannot get to its goal side).
const KEEPER_REACH: f32 = 0.06;

impl TeamSkills {
    /// A goalkeeper's action; `slot` is its place among `count` goalkeepers. The first holds a
    /// line just in front of the goal, moving to where the ball will cross it (its roll slowing
    /// and bouncing off the side walls predicted; a ball an opponent is pushing counts as rolling
    /// along the push), and clears a slow ball out of the area or off its edge; any others hold
    /// a second line outside the area, where they cannot crowd it.
    pub fn keep_goal(&self, world: &World, robot: &Robot, slot: usize, count: usize) -> Action {
        let p = &self.params;
        let ball = world.ball;
        if slot > 0 {
            let shift = if count > 2 { (slot as f32 - 1.5) * 2.0 * p.spread } else { 0.0 };
            let y = (ball.pos.y * 0.5 + shift).clamp(-GOAL_AREA_WIDTH / 2.0, GOAL_AREA_WIDTH / 2.0);
            let spot = keep_out_of_area(Vec2::new(p.second_keeper_line_x, y), Goal::Own);
            let target = Target { final_heading: Some(FRAC_PI_2), ..Target::point(spot) };
            return Action::Drive { target, avoid_ball: ball.pos.x < robot.pos.x };
        }
        let line_x = p.goalkeeper_line_x;
        let slow = ball.vel.norm() < 0.3;
        if near_own_area(ball.pos, KEEPER_REACH) && slow && rules::goal_entered(ball.pos).is_none() {
            return self.clear_area(ball.pos, robot);
        }
        let vel = match pusher(world) {
            Some(r) if ball.vel.norm() < 0.8 => {
                // It drives the ball where it faces (either way: robots drive backwards too).
                let facing = if r.heading.x <= 0.0 { r.heading } else { -r.heading };
                let dir = if facing.x < -0.3 { facing } else { normalized_or(ball.pos - r.pos, Vec2::new(-1.0, 0.0)) };
                dir * ball.vel.norm().max(0.5)
            }
            _ => ball.vel,
        };
        let y = match crossing(&p.ball, ball.pos, vel, line_x) {
            Some(c) => c.pos.y,
            None => ball.pos.y,
        };
        let y = y.clamp(-p.goalkeeper_reach_y, p.goalkeeper_reach_y);
        let target = Target { final_heading: Some(FRAC_PI_2), ..Target::point(Vec2::new(line_x, y)) };
        Action::Drive { target, avoid_ball: ball.pos.x < robot.pos.x }
    }

    /// Clears a slow ball out of the own area: lines up on the goal side of it, on the line from
    /// the goal's centre through the ball, and pushes it out along that line; with no room
    /// behind it (on the goal line) sweeps it along the line, away from the goal, from its inner
    /// side.
    fn clear_area(&self, ball: Vec2, robot: &Robot) -> Action {
        let p = &self.params;
        let out = normalized_or(ball - Goal::Own.center(), Vec2::new(1.0, 0.0));
        let behind = ball - out * (field::ROBOT_SIZE / 2.0 + field::BALL_RADIUS + 0.01);
        if behind.x < -HALF_LENGTH + field::ROBOT_SIZE / 2.0 + 0.005 {
            let away = if ball.y >= 0.0 { 1.0 } else { -1.0 };
            let inner = libm::fabsf(robot.pos.y) < libm::fabsf(ball.y) - 0.03;
            let spot = if inner {
                Vec2::new(ball.x, ball.y + away * p.push_through)
            } else {
                Vec2::new(p.goalkeeper_line_x, ball.y - away * 0.09)
            };
            return Action::Drive { target: Target::point(clamp_to_field(spot)), avoid_ball: !inner };
        }
        let rel = robot.pos - ball;
        let lined_up = rel.dot(&out) < -0.03 && libm::fabsf(cross(out, rel)) < 0.025;
        if lined_up {
            Action::Drive { target: Target::point(clamp_to_field(ball + out * p.push_through)), avoid_ball: false }
        } else {
            Action::Drive { target: Target::point(behind), avoid_ball: true }
        }
    }
}
