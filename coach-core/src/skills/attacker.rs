//! The attacker: the lead attacker lines up behind the ball on the line from the opponent's goal
//! (a short lead on a rolling ball) and pushes through it at the side of the goal mouth away from
//! the keeper, or spins to sweep it off a wall; other attackers wait behind the play.

use crate::field::{self, GOAL_AREA_DEPTH, GOAL_AREA_WIDTH, Goal, HALF_LENGTH, HALF_WIDTH, Vec2};
use crate::motion::{Target, angle_of};
use crate::world::{Robot, World};

use super::{Action, TeamSkills, along_wall, clamp_to_field, cross, keep_out_of_area, normalized_or};

/// Half-width of the band of alignment (about the push threshold) across which the attacker's
/// target slides from behind the ball to past it.
const PUSH_BLEND: f32 = 0.05;

/// How far behind the ball (along the aim, metres) the attacker must be to count as behind it.
const BEHIND_MARGIN: f32 = 0.02;

/// Depth (metres) of the band behind [`BEHIND_MARGIN`] over which the attacker's target slides
/// from the spot beside the ball, where it goes round, to the spot behind it.
const ROUND_BLEND: f32 = 0.04;

impl TeamSkills {
    /// Where the ball will be when an attacker at `from` can reach it (a short lead).
    fn lead_ball(&self, world: &World, from: Vec2) -> Vec2 {
        let ball = world.ball;
        let time = ((ball.pos - from).norm() / self.motion.model.max_speed()).min(self.params.max_lead_time);
        clamp_to_field(ball.pos + ball.vel * time)
    }

    /// The direction the attacker wants the ball to travel: toward the opponent goal's mouth,
    /// at the side farther from the robot guarding it (the opponent nearest the goal, if one is
    /// in front of it), else where the ball is.
    fn aim_in(&self, world: &World, ball: Vec2) -> Vec2 {
        if libm::fabsf(ball.y) > HALF_WIDTH - self.params.wall_margin && ball.x < HALF_LENGTH - 0.25 {
            // On a side wall there is no room behind the ball toward the goal: run it along the
            // wall and off it, instead of pinning it there.
            return along_wall(ball);
        }
        let goal = Goal::Opponent.center();
        let keeper = world
            .theirs
            .iter()
            .flatten()
            .map(|r| r.pos)
            .filter(|p| p.x > HALF_LENGTH - GOAL_AREA_DEPTH - 0.05 && libm::fabsf(p.y) < GOAL_AREA_WIDTH / 2.0)
            .min_by(|a, b| (*a - goal).norm().partial_cmp(&(*b - goal).norm()).unwrap_or(core::cmp::Ordering::Equal));
        let y = match keeper {
            Some(k) if k.y >= 0.0 => -self.params.shot_y,
            Some(_) => self.params.shot_y,
            None => ball.y.clamp(-self.params.shot_y, self.params.shot_y),
        };
        normalized_or(Vec2::new(HALF_LENGTH, y) - ball, Vec2::new(1.0, 0.0))
    }

    /// [`aim_in`](Self::aim_in) with nobody in front of the goal.
    pub(super) fn aim(&self, ball: Vec2) -> Vec2 {
        self.aim_in(&World::default(), ball)
    }

    /// How much work the attacker at `robot` has to reach the ball from behind.
    pub(super) fn attack_cost(&self, world: &World, robot: &Robot) -> f32 {
        let ball = world.ball.pos;
        let aim = self.aim_in(world, ball);
        let detour = if (robot.pos - ball).dot(&aim) > 0.0 { 0.25 } else { 0.0 };
        (ball - robot.pos).norm() + detour
    }

    /// The lead attacker's action.
    pub fn attack(&self, world: &World, robot: &Robot) -> Action {
        let p = &self.params;
        let ball = self.lead_ball(world, robot.pos);
        let aim = self.aim_in(world, ball);
        let to_ball = world.ball.pos - robot.pos;
        let distance = to_ball.norm();
        let on_wall = self.on_wall(world.ball.pos);
        let alignment = normalized_or(ball - robot.pos, aim).dot(&aim);
        let aligned = alignment > p.push_alignment;
        let contested = world.theirs.iter().flatten().any(|r| (r.pos - world.ball.pos).norm() < 0.09);
        let stalled = contested && world.ball.vel.norm() < 0.08 && distance < 0.07;
        if (on_wall && distance < field::ROBOT_SIZE && !aligned) || stalled {
            let sign = if cross(to_ball, aim) >= 0.0 { 1.0 } else { -1.0 };
            return Action::Spin(sign * self.motion.max_turn_rate);
        }
        let front = (robot.pos - ball).dot(&aim);
        let in_front = front > -BEHIND_MARGIN;
        if distance < 0.3 && !in_front && alignment > p.push_alignment - PUSH_BLEND {
            // Between lining up behind the ball and pushing it, the target slides from the spot
            // behind the ball to the point past it as the alignment grows through the blend: a
            // robot on the push threshold would otherwise turn toward the one and then the
            // other at every frame and never move.
            let push = ball + aim * p.push_through;
            let behind = ball - aim * p.approach_distance;
            let w = ((alignment - (p.push_alignment - PUSH_BLEND)) / (2.0 * PUSH_BLEND)).clamp(0.0, 1.0);
            let target = Target::point(keep_out_of_area(clamp_to_field(behind + (push - behind) * w), Goal::Own));
            return Action::Drive { target, avoid_ball: false };
        }
        if aligned && distance < 0.3 {
            let target = Target::point(keep_out_of_area(clamp_to_field(ball + aim * p.push_through), Goal::Own));
            return Action::Drive { target, avoid_ball: false };
        }
        // Go round the ball on the side the robot is already on, then line up behind it. The
        // target slides from the one spot to the other as the robot gets behind the ball, for the
        // reason the push blends in: on a hard edge between them a robot turning toward the spot
        // behind can step back in front, and then chase the two spots in turn for ever.
        let beside = Vec2::new(-aim.y, aim.x);
        let sign = if beside.dot(&(robot.pos - ball)) >= 0.0 { 1.0 } else { -1.0 };
        let around = ball + beside * (sign * 2.0 * p.approach_distance) - aim * (p.approach_distance / 2.0);
        let behind = ball - aim * p.approach_distance;
        let w = ((front + BEHIND_MARGIN + ROUND_BLEND) / ROUND_BLEND).clamp(0.0, 1.0);
        let blended = keep_out_of_area(clamp_to_field(behind + (around - behind) * w), Goal::Own);
        // Near a wall both spots are clamped onto one line, where the robot can reach a blend
        // and stand on it; there it heads for the spot behind.
        let spot = if (blended - robot.pos).norm() < 2.0 * self.motion.arrive_radius {
            keep_out_of_area(clamp_to_field(behind), Goal::Own)
        } else {
            blended
        };
        Action::Drive { target: Target::point(spot), avoid_ball: in_front }
    }

    /// A supporting attacker's action: wait behind the play, out of the opponent's area.
    pub(super) fn support(&self, world: &World, rank: usize) -> Action {
        let ball = world.ball.pos;
        let toward_centre = if ball.y > 0.0 { -1.0 } else { 1.0 };
        let offset = match rank {
            1 => Vec2::new(-0.22, 0.22 * toward_centre),
            _ => Vec2::new(-0.40, -0.18 * toward_centre),
        };
        let spot = keep_out_of_area(keep_out_of_area(clamp_to_field(ball + offset), Goal::Opponent), Goal::Own);
        let facing = angle_of(self.aim(spot));
        Action::Drive { target: Target { final_heading: Some(facing), ..Target::point(spot) }, avoid_ball: true }
    }
}
