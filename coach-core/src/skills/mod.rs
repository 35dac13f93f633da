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

use serde::{Deserialize, Serialize};

use crate::field::{self, GOAL_AREA_DEPTH, GOAL_AREA_WIDTH, GOAL_WIDTH, Goal, HALF_LENGTH, HALF_WIDTH, Vec2};
use crate::formation::{Formation, Role};
use crate::motion::{MotionController, Target};
use crate::predict::BallModel;
use crate::robot::WheelSpeeds;
use crate::world::{ROBOTS_PER_TEAM, Robot, World};

mod attacker;
mod defender;
mod goalkeeper;
#[cfg(test)]
mod tests;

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
    /// Whether a ball at `ball` is on a wall: closer to one than a robot is wide.
    fn on_wall(&self, ball: Vec2) -> bool {
        libm::fabsf(ball.y) > HALF_WIDTH - self.params.wall_margin
            || libm::fabsf(ball.x) > HALF_LENGTH - self.params.wall_margin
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
