//! The three role skills, and the team coordination that turns a formation into three wheel
//! commands.
//!
//! - **Attacker**: the attacker nearest the ball (counting a detour when it stands in front of
//!   the ball) goes to a point behind the ball on the line from the opponent's goal, then pushes
//!   through it toward the goal. Close to a wall or corner, or locked head-on against an
//!   opponent over a still ball, it spins to sweep the ball toward the goal. Other attackers
//!   take support positions behind the play instead of piling on, and stay out of the
//!   opponent's goal area (two attackers there with the ball is an attack fault).
//! - **Defender**: holds the point where the line from its own goal's centre to the ball crosses
//!   its defence line, clears the ball away from the goal when it comes close (a ball on a wall
//!   along the wall, from behind it, or swept off with a spin once it is pinned there), and
//!   keeps out of its own goal area and off its edge (a second robot there with the ball is a
//!   penalty). Several defenders spread along the line.
//! - **Goalkeeper**: the same on a line just in front of the goal, clamped to the goal mouth,
//!   moving to where the ball will cross when it comes at the goal, and pushing a slow ball out
//!   of the area before the referee calls it, or away from the area's edge, where no defender
//!   can reach its goal side.
//!
//! Everything is in the team frame and stateless: the commands depend on this frame's world and
//! the formation only. An unseen robot of ours is told to stop.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::skills::TeamSkills;
//! use coach_core::world::World;
//! let world = World::default(); // no robot seen
//! let wheels = TeamSkills::default().commands(&world, Formation::BALANCED);
//! assert!(wheels.iter().all(|w| w.left == 0.0 && w.right == 0.0));
//! ```

use core::f32::consts::FRAC_PI_2;

use serde::{Deserialize, Serialize};

use crate::field::{self, GOAL_AREA_DEPTH, GOAL_AREA_WIDTH, GOAL_WIDTH, Goal, HALF_LENGTH, HALF_WIDTH, Vec2};
use crate::formation::{Formation, Role};
use crate::motion::{MotionController, Target, angle_of};
use crate::predict::{BallModel, crossing};
use crate::robot::WheelSpeeds;
use crate::rules;
use crate::world::{ROBOTS_PER_TEAM, Robot, World};

/// Where the skills put their lines and how they judge the play. Lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillParams {
    /// x of the defence line (team frame).
    pub defender_line_x: f32,
    /// x of the goalkeeper's line (team frame).
    pub goalkeeper_line_x: f32,
    /// The goalkeeper stays within ±this of the goal's centre line.
    pub goalkeeper_reach_y: f32,
    /// Distance behind the ball the attacker lines up at.
    pub approach_distance: f32,
    /// How far past the ball the attacker aims when pushing it.
    pub push_through: f32,
    /// cos of the widest angle between robot→ball and ball→goal at which the attacker pushes.
    pub push_alignment: f32,
    /// Distance to the ball within which a defender or goalkeeper clears it.
    pub clear_distance: f32,
    /// A ball within this distance of a wall counts as on the wall: no robot fits between them
    /// (0.1 m: a robot beside the ball on the wall side would need the ball 0.097 m off the wall).
    pub wall_margin: f32,
    /// Distance between robots sharing a line.
    pub spread: f32,
    /// Seconds of ball motion the attacker leads by, at most.
    pub max_lead_time: f32,
    /// |y| of the two points in the goal mouth the attacker aims at, the one farther from the
    /// opponent's goalkeeper.
    pub shot_y: f32,
    /// x of the line extra goalkeepers hold, outside the area (team frame).
    pub second_keeper_line_x: f32,
    /// With no goalkeeper in the formation, a ball nearer the own goal than this x (team frame)
    /// makes the robot nearest the goal keep it.
    pub stand_in_keeper_x: f32,
    /// ... and so does a ball nearer than this x with an opponent behind it, pushing it at the
    /// goal (a penalty kick, a breakaway).
    pub stand_in_threat_x: f32,
    /// How the ball rolls, for the goalkeeper's prediction.
    pub ball: BallModel,
}

impl Default for SkillParams {
    fn default() -> Self {
        SkillParams {
            defender_line_x: -0.42,
            goalkeeper_line_x: -HALF_LENGTH + 0.05,
            goalkeeper_reach_y: GOAL_WIDTH / 2.0 - 0.02,
            approach_distance: 0.09,
            push_through: 0.25,
            push_alignment: 0.85,
            clear_distance: 0.13,
            wall_margin: 0.1,
            spread: 0.14,
            max_lead_time: 0.6,
            shot_y: 0.12,
            second_keeper_line_x: -HALF_LENGTH + GOAL_AREA_DEPTH + 0.08,
            stand_in_keeper_x: -0.60,
            stand_in_threat_x: -0.30,
            ball: BallModel::default(),
        }
    }
}

/// What one robot is told to do this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Drive to a target; `avoid_ball` treats the ball as an obstacle to go round.
    Drive {
        /// Where to go.
        target: Target,
        /// Whether to go round the ball.
        avoid_ball: bool,
    },
    /// Spin in place at this turn rate (rad/s), sweeping the ball off a wall.
    Spin(f32),
    /// Stand still.
    Stop,
}

/// The role skills of one team, with their motion controller.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TeamSkills {
    /// Drives the robots.
    pub motion: MotionController,
    /// Lines and thresholds.
    pub params: SkillParams,
}

/// How near the end walls a target may be (the goal mouths lie beyond them, so pushes aim there).
const FIELD_CLAMP_X: f32 = HALF_LENGTH - 0.04;
/// How near the side walls a target may be: a robot centred there can stand at any heading (its
/// half-diagonal is 0.053 m), so an attacker lining up behind a ball on the wall reaches its spot
/// instead of pressing a corner into the wall forever.
const FIELD_CLAMP_Y: f32 = HALF_WIDTH - 0.055;

/// Half-width of the band of alignment (about the push threshold) across which the attacker's
/// target slides from behind the ball to past it.
const PUSH_BLEND: f32 = 0.05;

/// How far behind the ball (along the aim, metres) the attacker must be to count as behind it.
const BEHIND_MARGIN: f32 = 0.02;

/// Depth (metres) of the band behind [`BEHIND_MARGIN`] over which the attacker's target slides
/// from the spot beside the ball, where it goes round, to the spot behind it.
const ROUND_BLEND: f32 = 0.04;

fn clamp_to_field(p: Vec2) -> Vec2 {
    Vec2::new(p.x.clamp(-FIELD_CLAMP_X, FIELD_CLAMP_X), p.y.clamp(-FIELD_CLAMP_Y, FIELD_CLAMP_Y))
}

/// Moves a target out of the goal area in front of `goal`, so the robot's centre stays outside it
/// with a margin wide enough that a shove does not put it in (a single frame with two robots of a
/// team and the ball in its area is a penalty).
pub fn keep_out_of_area(p: Vec2, goal: Goal) -> Vec2 {
    let margin = field::ROBOT_SIZE / 2.0 + 0.06;
    let edge = HALF_LENGTH - GOAL_AREA_DEPTH - margin;
    let x = goal.sign() * p.x;
    if x > edge && libm::fabsf(p.y) < GOAL_AREA_WIDTH / 2.0 + margin { Vec2::new(goal.sign() * edge, p.y) } else { p }
}

/// How close (m) to its own goal area a robot other than the goalkeeper may come: nearer, it
/// steps back out.
const AREA_GUARD: f32 = 0.03;

/// How far (m) out of its area the goalkeeper goes to clear a slow ball: one just outside, in
/// front of the goal, is no other robot's (a defender cannot get to its goal side).
const KEEPER_REACH: f32 = 0.06;

/// Whether `p` (team frame) is in the own goal area or within `margin` of it.
fn near_own_area(p: Vec2, margin: f32) -> bool {
    p.x < -(HALF_LENGTH - GOAL_AREA_DEPTH) + margin && libm::fabsf(p.y) < GOAL_AREA_WIDTH / 2.0 + margin
}

/// The way to run a ball on a wall along it and off it, away from the own end.
fn along_wall(ball: Vec2) -> Vec2 {
    Vec2::new(1.0, -0.3 * ball.y.signum()).normalize()
}

fn normalized_or(v: Vec2, fallback: Vec2) -> Vec2 {
    let n = v.norm();
    if n > 1e-6 { v / n } else { fallback }
}

/// The opponent right behind the ball on the side away from our goal, pushing it at the goal.
fn pusher(world: &World) -> Option<&Robot> {
    world.theirs.iter().flatten().find(|r| {
        let behind = world.ball.pos - r.pos;
        behind.norm() < 0.12 && behind.x < -0.02
    })
}

fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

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

    /// Whether a ball at `ball` is on a wall: closer to one than a robot is wide.
    fn on_wall(&self, ball: Vec2) -> bool {
        libm::fabsf(ball.y) > HALF_WIDTH - self.params.wall_margin
            || libm::fabsf(ball.x) > HALF_LENGTH - self.params.wall_margin
    }

    /// [`aim_in`](Self::aim_in) with nobody in front of the goal.
    fn aim(&self, ball: Vec2) -> Vec2 {
        self.aim_in(&World::default(), ball)
    }

    /// How much work the attacker at `robot` has to reach the ball from behind.
    fn attack_cost(&self, world: &World, robot: &Robot) -> f32 {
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
    fn support(&self, world: &World, rank: usize) -> Action {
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

    /// Each robot's action under `formation` (by robot id).
    pub fn actions(&self, world: &World, formation: Formation) -> [Action; ROBOTS_PER_TEAM] {
        let mut actions = [Action::Stop; ROBOTS_PER_TEAM];
        let roles = formation.roles();
        let seen_with = |role: Role| {
            let mut ids: heapless::Vec<usize, ROBOTS_PER_TEAM> = heapless::Vec::new();
            for (id, r) in world.ours.iter().enumerate() {
                if r.is_some() && roles.get(id) == Some(&role) {
                    // Capacity equals the number of robots: this push cannot fail.
                    let _ = ids.push(id);
                }
            }
            ids
        };
        let mut attackers = seen_with(Role::Attacker);
        attackers.sort_unstable_by(|a, b| {
            let cost = |id: &usize| world.ours.get(*id).and_then(|r| r.as_ref()).map(|r| self.attack_cost(world, r));
            cost(a).partial_cmp(&cost(b)).unwrap_or(core::cmp::Ordering::Equal).then(a.cmp(b))
        });
        for (rank, id) in attackers.iter().enumerate() {
            if let (Some(Some(robot)), Some(slot)) = (world.ours.get(*id), actions.get_mut(*id)) {
                *slot = if rank == 0 { self.attack(world, robot) } else { self.support(world, rank) };
            }
        }
        let defenders = seen_with(Role::Defender);
        for (k, id) in defenders.iter().enumerate() {
            if let (Some(Some(robot)), Some(slot)) = (world.ours.get(*id), actions.get_mut(*id)) {
                *slot = self.defend(world, robot, k, defenders.len());
            }
        }
        let keepers = seen_with(Role::Goalkeeper);
        for (k, id) in keepers.iter().enumerate() {
            if let (Some(Some(robot)), Some(slot)) = (world.ours.get(*id), actions.get_mut(*id)) {
                *slot = self.keep_goal(world, robot, k, keepers.len());
            }
        }
        let mut keeper = keepers.first().copied();
        let threat = world.ball.pos.x < self.params.stand_in_threat_x && pusher(world).is_some();
        if keeper.is_none() && (world.ball.pos.x < self.params.stand_in_keeper_x || threat) {
            // With no goalkeeper and the ball close to the own goal, the robot nearest the goal
            // keeps it until the ball is away: one robot in the area is allowed, and a ball left
            // there is a penalty.
            let goal = Goal::Own.center();
            let nearest = world.ours.iter().enumerate().filter_map(|(id, r)| r.map(|r| (id, r))).min_by(|a, b| {
                let d = |r: &Robot| (r.pos - goal).norm();
                d(&a.1).partial_cmp(&d(&b.1)).unwrap_or(core::cmp::Ordering::Equal)
            });
            if let Some((id, robot)) = nearest
                && let Some(slot) = actions.get_mut(id)
            {
                *slot = self.keep_goal(world, &robot, 0, 1);
                keeper = Some(id);
            }
        }
        for (id, (robot, slot)) in world.ours.iter().zip(actions.iter_mut()).enumerate() {
            if let Some(robot) = robot
                && Some(id) != keeper
                && near_own_area(robot.pos, AREA_GUARD)
            {
                // Anyone but the goalkeeper leaves the own area at once, and steps back from its
                // edge: with the ball there, a second robot inside on a single frame is a
                // penalty, and a robot going round others on the edge is soon inside.
                let exit = keep_out_of_area(Vec2::new(robot.pos.x, robot.pos.y), Goal::Own);
                *slot = Action::Drive { target: Target::point(exit), avoid_ball: true };
            }
        }
        actions
    }

    /// Wheel speeds for one robot carrying out `action`.
    pub fn execute(&self, world: &World, id: usize, action: &Action) -> WheelSpeeds {
        let Some(Some(robot)) = world.ours.get(id) else {
            return WheelSpeeds::STOP;
        };
        match action {
            Action::Stop => WheelSpeeds::STOP,
            Action::Spin(omega) => self.motion.model.wheels_from_body(0.0, *omega),
            Action::Drive { target, avoid_ball } => {
                let mut obstacles: heapless::Vec<Vec2, { 2 * ROBOTS_PER_TEAM }> = heapless::Vec::new();
                for (own, other_id, other) in world.seen_robots() {
                    if !(own && other_id == id) {
                        let _ = obstacles.push(other.pos);
                    }
                }
                if *avoid_ball {
                    let _ = obstacles.push(world.ball.pos);
                }
                self.motion.drive_to(robot, target, &obstacles)
            }
        }
    }

    /// The three wheel commands for `formation` in `world`.
    pub fn commands(&self, world: &World, formation: Formation) -> [WheelSpeeds; ROBOTS_PER_TEAM] {
        let actions = self.actions(world, formation);
        core::array::from_fn(|id| actions.get(id).map_or(WheelSpeeds::STOP, |a| self.execute(world, id, a)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Ball;

    fn world_with(ball: Vec2, ours: [Option<Vec2>; 3]) -> World {
        World {
            ball: Ball { pos: ball, vel: Vec2::zeros() },
            ours: ours.map(|p| p.map(|p| Robot::at(p, 0.0))),
            theirs: [None; 3],
        }
    }

    fn target_of(a: Action) -> Vec2 {
        match a {
            Action::Drive { target, .. } => target.pos,
            other => panic!("expected a drive, got {other:?}"),
        }
    }

    #[test]
    fn the_defender_stands_on_the_ball_goal_segment() {
        let s = TeamSkills::default();
        let ball = Vec2::new(0.2, 0.3);
        let w = world_with(ball, [None, Some(Vec2::new(-0.3, -0.3)), None]);
        let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
        let goal = Goal::Own.center();
        let along = (t - goal).normalize().dot(&(ball - goal).normalize());
        assert!(along > 0.9999, "on the segment: {t:?}");
        assert!((t.x - s.params.defender_line_x).abs() < 1e-6);
    }

    #[test]
    fn the_defender_never_targets_its_own_area() {
        let s = TeamSkills::default();
        for y in [-0.3f32, 0.0, 0.3] {
            let w = world_with(Vec2::new(-0.68, y), [None, Some(Vec2::new(-0.3, 0.0)), None]);
            let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
            assert!(!field::in_goal_area(t, Goal::Own), "{t:?}");
        }
    }

    #[test]
    fn a_defender_behind_a_ball_on_the_side_wall_runs_it_along_the_wall() {
        let s = TeamSkills::default();
        let ball = Vec2::new(-0.3, 0.6);
        let w = world_with(ball, [None, Some(ball - along_wall(ball) * 0.08), None]);
        let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
        assert!(t.x > ball.x + 0.15 && t.y < ball.y - 0.03, "along the wall and off it, not into it: {t:?}");
    }

    #[test]
    fn a_defender_beside_a_ball_pinned_on_the_wall_sweeps_it_off() {
        let s = TeamSkills::default();
        let ball = Vec2::new(-0.5, 0.6);
        let w = world_with(ball, [None, Some(Vec2::new(-0.52, 0.535)), None]);
        match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
            Action::Spin(rate) => assert!(rate.abs() > 0.0),
            other => panic!("pushing it from the goal side pins it on the wall: {other:?}"),
        }
    }

    #[test]
    fn a_defender_goes_behind_a_ball_on_the_wall_before_clearing_it() {
        let s = TeamSkills::default();
        let ball = Vec2::new(-0.5, 0.6);
        let w = world_with(ball, [None, Some(Vec2::new(-0.45, 0.5)), None]);
        match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
            Action::Drive { target, avoid_ball } => {
                assert!(avoid_ball, "it goes round the ball");
                assert!(target.pos.x < ball.x, "to the ball's own-goal side along the wall: {:?}", target.pos);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn no_robot_but_the_goalkeeper_stays_on_the_edge_of_its_area() {
        let s = TeamSkills::default();
        let edge = Vec2::new(-(HALF_LENGTH - GOAL_AREA_DEPTH) + 0.02, 0.1);
        let w = world_with(Vec2::new(-0.2, 0.3), [Some(Vec2::new(-0.7, 0.0)), Some(edge), Some(Vec2::new(0.0, 0.0))]);
        let actions = s.actions(&w, Formation::BALANCED);
        let t = target_of(actions[1]);
        assert_eq!(t, keep_out_of_area(edge, Goal::Own), "it steps straight back out");
        assert!(!near_own_area(t, AREA_GUARD));
    }

    #[test]
    fn the_goalkeeper_clears_a_slow_ball_off_the_edge_of_its_area() {
        let s = TeamSkills::default();
        let ball = Vec2::new(-(HALF_LENGTH - GOAL_AREA_DEPTH) + 0.01, 0.06);
        let w = world_with(ball, [Some(Vec2::new(-0.7, -0.02)), Some(Vec2::new(-0.49, 0.03)), None]);
        let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
        assert!((t - ball).norm() < 0.1, "it goes to the ball, not to its line: {t:?}");
        let far = world_with(Vec2::new(-0.3, 0.06), [Some(Vec2::new(-0.7, -0.02)), None, None]);
        let t = target_of(s.keep_goal(&far, far.ours[0].as_ref().unwrap(), 0, 1));
        assert!((t.x - s.params.goalkeeper_line_x).abs() < 1e-6, "a ball farther out is not its: {t:?}");
    }

    #[test]
    fn a_defender_whose_spot_behind_a_ball_on_the_wall_is_clamped_pushes_from_there() {
        let s = TeamSkills::default();
        let ball = Vec2::new(-0.52, -0.626);
        let spot = keep_out_of_area(clamp_to_field(ball - along_wall(ball) * s.params.approach_distance), Goal::Own);
        let w = world_with(ball, [None, Some(spot), None]);
        match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
            Action::Drive { target, avoid_ball: false } => assert!(target.pos.x > ball.x + 0.15, "{:?}", target.pos),
            other => panic!("standing on the clamped spot for ever: {other:?}"),
        }
    }

    #[test]
    fn the_goalkeeper_stays_in_the_goal_mouth() {
        let s = TeamSkills::default();
        for y in [-0.6f32, -0.1, 0.0, 0.4, 0.6] {
            let w = world_with(Vec2::new(0.0, y), [Some(Vec2::new(-0.7, 0.0)), None, None]);
            let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
            assert!(t.y.abs() <= GOAL_WIDTH / 2.0, "{t:?}");
            assert!((t.x - s.params.goalkeeper_line_x).abs() < 1e-6);
        }
    }

    #[test]
    fn the_goalkeeper_moves_to_where_a_shot_will_cross() {
        let s = TeamSkills::default();
        let mut w = world_with(Vec2::new(0.0, 0.0), [Some(Vec2::new(-0.7, 0.0)), None, None]);
        w.ball.vel = Vec2::new(-1.0, -0.1);
        let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
        assert!((t.y - -0.07).abs() < 1e-3, "{t:?}");
    }

    #[test]
    fn the_attacker_approaches_from_behind_the_ball() {
        let s = TeamSkills::default();
        let ball = Vec2::new(0.2, 0.2);
        let w = world_with(ball, [Some(Vec2::new(0.5, 0.4)), None, None]);
        let a = s.attack(&w, w.ours[0].as_ref().unwrap());
        let Action::Drive { target, avoid_ball } = a else { panic!("{a:?}") };
        assert!(avoid_ball, "it is in front of the ball and must go round it");
        let aim = s.aim(ball);
        let offset = target.pos - ball;
        assert!(offset.dot(&aim) < 0.0, "not past the ball: {:?}", target.pos);
        assert!(cross(aim, offset).abs() > 0.1, "beside the ball, to go round it: {:?}", target.pos);
        let behind = world_with(ball, [Some(Vec2::new(-0.3, 0.5)), None, None]);
        let t = target_of(s.attack(&behind, behind.ours[0].as_ref().unwrap()));
        assert!((t - ball).dot(&aim) < -0.05, "lines up behind the ball: {t:?}");
    }

    #[test]
    fn an_aligned_attacker_pushes_toward_the_goal() {
        let s = TeamSkills::default();
        let w = world_with(Vec2::new(0.3, 0.0), [Some(Vec2::new(0.2, 0.0)), None, None]);
        let t = target_of(s.attack(&w, w.ours[0].as_ref().unwrap()));
        assert!(t.x > 0.4);
    }

    #[test]
    fn attackers_do_not_pile_up() {
        let s = TeamSkills::default();
        let w = world_with(
            Vec2::new(0.5, 0.1),
            [Some(Vec2::new(0.1, 0.0)), Some(Vec2::new(0.2, 0.1)), Some(Vec2::new(0.0, -0.2))],
        );
        let actions = s.actions(&w, Formation::HEAVILY_OFFENSIVE);
        let targets = actions.map(target_of);
        for i in 0..3 {
            for j in i + 1..3 {
                assert!((targets[i] - targets[j]).norm() > 0.15, "{targets:?}");
            }
            assert!(!field::in_goal_area(targets[i], Goal::Opponent) || i == 1, "{targets:?}");
        }
    }

    #[test]
    fn unseen_robots_stop_and_wheels_are_finite() {
        let s = TeamSkills::default();
        let w = world_with(Vec2::new(0.0, 0.0), [Some(Vec2::new(-0.2, 0.0)), None, Some(Vec2::new(-0.6, 0.1))]);
        for f in Formation::all() {
            let wheels = s.commands(&w, f);
            assert_eq!(wheels[1], WheelSpeeds::STOP);
            assert!(wheels.iter().all(|w| w.left.is_finite() && w.right.is_finite()));
        }
    }
}
