//! The defender: holds the defence line between the ball and the own goal, clears a ball that
//! comes close away from the goal (along a wall, from behind, when it is on one) and keeps out of
//! the own goal area.

use core::f32::consts::FRAC_PI_2;

use crate::field::{self, Goal, Vec2};
use crate::motion::Target;
use crate::world::{Robot, World};

use super::{Action, TeamSkills, along_wall, clamp_to_field, cross, keep_out_of_area, normalized_or};

impl TeamSkills {
    /// A defender's action; `slot` is its place among `count` defenders.
    pub fn defend(&self, world: &World, robot: &Robot, slot: usize, count: usize) -> Action {
        let p = &self.params;
        let ball = world.ball.pos;
        let goal = Goal::Own.center();
        let from_goal = normalized_or(ball - goal, Vec2::new(1.0, 0.0));
        let to_ball = ball - robot.pos;
        let goal_side = (robot.pos - goal).norm() < (ball - goal).norm();
        // A ball in the own area is the goalkeeper's: going in after it crowds the area.
        let ball_in_area = field::in_goal_area(ball, Goal::Own);
        if to_ball.norm() < p.clear_distance && goal_side && !ball_in_area {
            // Pushed away from the goal, a ball on a wall or in a corner is pinned there: clear it
            // along the wall instead, and sweep it off with a spin once it sticks.
            let on_wall = self.on_wall(ball);
            let clear = if on_wall { along_wall(ball) } else { from_goal };
            let target = keep_out_of_area(clamp_to_field(ball + clear * p.push_through), Goal::Own);
            let push = Action::Drive { target: Target::point(target), avoid_ball: false };
            if !on_wall || normalized_or(to_ball, clear).dot(&clear) > p.push_alignment {
                return push;
            }
            if to_ball.norm() < field::ROBOT_SIZE {
                let sign = if cross(to_ball, clear) >= 0.0 { 1.0 } else { -1.0 };
                return Action::Spin(sign * self.motion.max_turn_rate);
            }
            let behind = keep_out_of_area(clamp_to_field(ball - clear * p.approach_distance), Goal::Own);
            if (behind - robot.pos).norm() < 2.0 * self.motion.arrive_radius {
                // The wall clamps the spot behind the ball beside it: push from there.
                return push;
            }
            return Action::Drive { target: Target::point(behind), avoid_ball: true };
        }
        let line_x = p.defender_line_x;
        let spot = if ball.x > line_x + 0.05 {
            let t = (line_x - goal.x) / (ball.x - goal.x);
            Vec2::new(line_x, goal.y + (ball.y - goal.y) * t)
        } else {
            ball - from_goal * p.approach_distance
        };
        let shift = (slot as f32 - (count.saturating_sub(1)) as f32 / 2.0) * p.spread;
        let spot = keep_out_of_area(clamp_to_field(spot + Vec2::new(0.0, shift)), Goal::Own);
        Action::Drive {
            target: Target { final_heading: Some(FRAC_PI_2), ..Target::point(spot) },
            avoid_ball: !goal_side,
        }
    }
}
