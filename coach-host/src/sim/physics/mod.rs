//! Rigid-body physics of a VSSS Division B match: the walled field with its goals and corner
//! triangles, the ball and six differential-drive robots, simulated top-down in 2D with rapier,
//! calibrated to the league's simulator (FIRASim 8955749) through recorded probes
//! (`tests/league/fixtures/`, checked by `tests/tests/firasim_fixture.rs`).
//!
//! **Robots** are 2.4 kg boxes on two wheels and two casters, as FIRASim builds them. Each wheel
//! is a velocity servo (FIRASim's ODE motor): it pushes the body toward the speed its command
//! implies with a force bounded by the motor's torque over the wheel radius, and within the tyre's
//! friction ellipse (forward and sideways grip differ). The two servos are solved together as two
//! bounded constraints, so one that saturates leaves the other holding its own speed: told (0, 60)
//! from rest, the robot pivots on its still wheel at once (FIRASim's `arc_0_60`), and told
//! (30, 60) it goes straight until the slower wheel reaches its speed, then turns (`turn_30_60`).
//! The casters cannot roll along the robot's axis, so driving forward or backward drags them with
//! a constant (Coulomb) force, while they roll freely sideways and when the robot spins.
//! Together these give FIRASim's slow start (≈ 1.2 m/s²), its hard braking, and a stopped robot
//! that a pusher cannot shove: a robot told to stand still brakes with both motors and the
//! casters. Contacts are inelastic with friction 0.5.
//! The ball also meets the wheels, which stand 5 mm out of each side over the wheel's diameter
//! (FIRASim's robot is 0.085 m across its wheels); robots and walls meet only the bodies.
//!
//! **The ball** slides before it rolls: it keeps the velocity its spin corresponds to, and floor
//! friction brings the two together (a ball launched without spin settles at 5/7 of its speed in
//! about 30 ms per m/s). Rolling, it slows by a constant deceleration and stops dead below a
//! threshold speed, as FIRASim's drag does. It bounces off walls and the goals' back walls with
//! restitution 0.5 and off robots with none (a pushed ball is carried, not kicked ahead). A ball
//! a robot drives into a wedge against another robot is squeezed out along it, faster than the
//! robot, as in FIRASim (the `squeeze_robot_wedge` probe: 1.0 m/s from a robot at 1.06 m/s).
//!
//! **Does not model**: the third dimension (ball lifted or bouncing over robots, robots tilting,
//! the pop with which FIRASim's ODE contacts throw a ball wedged against a wall out at up to
//! twice the robot's speed: ours jams there, as a planar roller with friction 0.5 does),
//! the ball's spin about a horizontal axis beyond sliding-to-rolling (no curve), tyre slip
//! dynamics beyond the grip limit, battery sag, vision noise or latency. Where the calibration
//! does not reach FIRASim the fixture test's output says by how much.
//!
//! **Units and conventions**: SI (metres, seconds, radians, kilograms), absolute field frame of
//! [`coach_core::field`] (x along the length, goals at x = ±0.75). Headings are counter-clockwise
//! from +x, in (−π, π]. Robot index 0..3 is yellow robots 0..2, 3..6 blue robots 0..2.
//!
//! **Promises**: no method panics, whatever its inputs; non-finite wheel commands count as 0,
//! non-finite placements as 0, and a non-finite or non-positive `dt` steps nothing, so states stay
//! finite. The same sequence of calls gives bit-identical states (no randomness, single thread).
//! Our stepping code allocates nothing; rapier reuses its buffers (its CCD pass makes a few small
//! vectors when a body moves fast).

mod ball;
mod colliders;
mod config;
mod drive;
#[cfg(test)]
mod tests;

pub use config::PhysicsConfig;

use coach_core::field::{BALL_RADIUS, ROBOT_SIZE, Vec2};
use coach_core::robot::{RobotModel, WheelSpeeds};
use coach_core::world::{ROBOTS_PER_TEAM, RawFrame};
use rapier2d::prelude::{
    ActiveHooks, CoefficientCombineRule, ColliderBuilder, PhysicsWorld, Pose, RigidBodyBuilder, RigidBodyHandle, Vector,
};

use colliders::{BALL_GROUPS, BODY_GROUPS, build_walls, wheels};
use drive::lag_gain;

/// Number of robots on the field: 3 yellow (indices 0..3), then 3 blue (3..6).
pub const NUM_ROBOTS: usize = 6;

/// Scale of rapier's contact tolerances (slop, prediction distance, corrective speed, contact
/// recycling), which are tuned for metre-sized bodies; ours are centimetre-sized. Rapier's
/// `length_unit` would scale them too, but also shrink the broad phase's 4 cm fat-AABB margin,
/// which costs a third more time for nothing: robots would leave it at almost every step.
const TOLERANCE_SCALE: f32 = 0.1;

/// How far ahead (m) contacts are predicted along a robot's motion. Without it, a robot moving
/// less than a quarter of its size per step (1.1 m/s, so not swept by CCD) could sink a few
/// millimetres into a wall before its contact is found; robots close at 2.4 m/s at most. The
/// ball has none: it is swept by CCD, and a predicted (speculative) contact at one step a frame
/// stops it dead against a robot instead of letting it bounce.
const ROBOT_SOFT_CCD: f32 = 0.05;

/// Longest `dt` one [`Physics::step_frame`] accepts, s; longer frames are cut to it.
const MAX_FRAME_DT: f32 = 0.1;

/// Position and velocity of one body, in the absolute field frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyState {
    /// Centre, metres.
    pub pos: Vec2,
    /// Heading, radians counter-clockwise from +x, in (−π, π]. Meaningless for the ball.
    pub heading: f32,
    /// Linear velocity, m/s.
    pub vel: Vec2,
    /// Angular velocity, rad/s, counter-clockwise positive.
    pub omega: f32,
}

/// The simulated field, ball and robots. See the [module docs](self).
pub struct Physics {
    config: PhysicsConfig,
    world: PhysicsWorld,
    ball: RigidBodyHandle,
    robots: [RigidBodyHandle; NUM_ROBOTS],
    /// The wheel speeds last commanded, rad/s, always finite and within the motors' limit.
    wheels: [WheelSpeeds; NUM_ROBOTS],
    /// The velocity the ball's rolling spin corresponds to (equal to its velocity once it rolls
    /// without sliding), m/s.
    ball_roll: Vec2,
}

/// A copy that steps on exactly as the original does: rapier's body, collider, contact and island
/// state is cloned, its pipelines (workspaces, not state) start afresh.
impl Clone for Physics {
    fn clone(&self) -> Physics {
        let w = &self.world;
        let world = PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            physics_pipeline: Default::default(),
            collision_pipeline: Default::default(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        };
        Physics { world, ..*self }
    }
}

impl Physics {
    /// Builds the field with the ball at the centre and the robots in a neutral formation
    /// (yellow on −x facing +x, blue mirrored); callers place everything before play anyway.
    pub fn new(config: PhysicsConfig) -> Physics {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::ZERO;
        world.integration_parameters.num_solver_iterations = config.solver_iterations.max(1);
        let ip = &mut world.integration_parameters;
        ip.normalized_allowed_linear_error *= TOLERANCE_SCALE;
        ip.normalized_prediction_distance *= TOLERANCE_SCALE;
        ip.normalized_max_corrective_velocity *= TOLERANCE_SCALE;
        ip.normalized_contact_recycle_distance *= TOLERANCE_SCALE;
        build_walls(&mut world, &config);
        let ball_body = RigidBodyBuilder::dynamic()
            .ccd_enabled(true)
            .can_sleep(false)
            .angular_damping(finite_or(config.ball_angular_damping, 0.0).max(0.0));
        // Restitution combines by the minimum: the walls' value with a wall, the robots' 0 with a
        // robot. Friction is the lower of the ball's and the other body's. The active hook (a
        // no-op: `step` runs with no hooks) keeps rapier from recycling the ball's contacts
        // between steps, which freezes their normals and jams a ball rolling between a robot and
        // another body; FIRASim lets such a ball out.
        let ball_collider = ColliderBuilder::ball(BALL_RADIUS)
            .mass(config.ball_mass)
            .restitution(config.ball_wall_restitution.max(0.0))
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .friction(finite_or(config.ball_friction, 0.5).max(0.0))
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(BALL_GROUPS)
            .active_hooks(ActiveHooks::MODIFY_SOLVER_CONTACTS);
        let (ball, _) = world.insert(ball_body, ball_collider);
        let wheels = wheels(&config);
        let robots = core::array::from_fn(|_| {
            let body = RigidBodyBuilder::dynamic().can_sleep(false).soft_ccd_prediction(ROBOT_SOFT_CCD);
            let collider = ColliderBuilder::cuboid(ROBOT_SIZE / 2.0, ROBOT_SIZE / 2.0)
                .mass(config.robot.mass)
                .friction(config.robot_friction.max(0.0))
                .restitution(0.0)
                .restitution_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(BODY_GROUPS);
            let handle = world.insert(body, collider).0;
            if let Some(wheels) = wheels.clone() {
                world.insert_collider(wheels, Some(handle));
            }
            handle
        });
        let mut physics =
            Physics { config, world, ball, robots, wheels: [WheelSpeeds::STOP; NUM_ROBOTS], ball_roll: Vec2::zeros() };
        for i in 0..NUM_ROBOTS {
            let (sign, heading) = if i < 3 { (-1.0, 0.0) } else { (1.0, core::f32::consts::PI) };
            let slot = [(0.65, 0.0), (0.35, 0.2), (0.35, -0.2)][i % 3];
            physics.place_robot(i, Vec2::new(sign * slot.0, sign * slot.1), heading);
        }
        physics.place_ball(Vec2::zeros(), Vec2::zeros());
        physics
    }

    /// The configuration this simulation was built with.
    pub fn config(&self) -> &PhysicsConfig {
        &self.config
    }

    /// Advances one frame of `dt` seconds (normally 1/60) in [`PhysicsConfig::substeps`] steps,
    /// with `commands[i]` the wheel speeds sent to robot `i`. Commands are cut to the motors'
    /// limit, keeping the path's curvature; non-finite ones count as 0. A non-finite or
    /// non-positive `dt` does nothing; `dt` above 0.1 s is cut to 0.1 s.
    pub fn step_frame(&mut self, commands: &[WheelSpeeds; NUM_ROBOTS], dt: f32) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let n = self.config.substeps.max(1);
        let h = dt.min(MAX_FRAME_DT) / n as f32;
        let motors = RobotModel { max_wheel_speed: self.config.motor_max_wheel_speed.max(0.0), ..self.config.robot };
        self.wheels = commands.map(|c| motors.saturate(c));
        let drive_gain = lag_gain(h, self.config.drive_tau);
        self.world.integration_parameters.dt = h;
        for _ in 0..n {
            for i in 0..NUM_ROBOTS {
                self.drive(i, h, drive_gain);
            }
            self.roll_ball(h);
            let before = from_rapier(self.world.bodies[self.ball].linvel());
            self.world.step();
            self.bounce_spin(before);
        }
        self.recover_non_finite();
    }

    /// The ball's state.
    pub fn ball(&self) -> BodyState {
        self.state(self.ball)
    }

    /// Robot `i`'s state (0..3 yellow, 3..6 blue), or `None` if `i` ≥ 6.
    pub fn robot(&self, i: usize) -> Option<BodyState> {
        self.robots.get(i).map(|&h| self.state(h))
    }

    /// All six robots' states, in index order.
    pub fn robots(&self) -> [BodyState; NUM_ROBOTS] {
        self.robots.map(|h| self.state(h))
    }

    /// The wheel speeds robot `i`'s motors were last told to hold (cut to their limit), or
    /// `None`.
    pub fn wheel_speeds(&self, i: usize) -> Option<WheelSpeeds> {
        self.wheels.get(i).copied()
    }

    /// Puts the ball at `pos` moving at `vel`, without spin (so it slides before it rolls, as a
    /// ball FIRASim places does). Non-finite components count as 0.
    pub fn place_ball(&mut self, pos: Vec2, vel: Vec2) {
        let body = &mut self.world.bodies[self.ball];
        body.set_enabled(true);
        body.set_position(Pose::new(to_rapier(pos), 0.0), true);
        body.set_linvel(to_rapier(vel), true);
        body.set_angvel(0.0, true);
        self.ball_roll = Vec2::zeros();
    }

    /// Puts robot `i` at `pos` facing `heading`, at rest with its motors stopped. Non-finite
    /// inputs count as 0; an index ≥ 6 is ignored.
    pub fn place_robot(&mut self, i: usize, pos: Vec2, heading: f32) {
        let Some(&handle) = self.robots.get(i) else { return };
        let body = &mut self.world.bodies[handle];
        body.set_enabled(true);
        body.set_position(Pose::new(to_rapier(pos), finite_or(heading, 0.0)), true);
        body.set_linvel(Vector::ZERO, true);
        body.set_angvel(0.0, true);
        self.wheels[i] = WheelSpeeds::STOP;
    }

    /// Puts the ball at `pos` rolling at `vel` without slipping (its spin matching its motion),
    /// as a ball seen moving across the field most often is. Non-finite components count as 0.
    pub fn place_rolling_ball(&mut self, pos: Vec2, vel: Vec2) {
        self.place_ball(pos, vel);
        self.ball_roll = from_rapier(to_rapier(vel));
    }

    /// Puts robot `i` in `state` (position, heading and both velocities), its motors still
    /// holding their last command. Non-finite components count as 0; an index ≥ 6 is ignored.
    pub fn move_robot(&mut self, i: usize, state: &BodyState) {
        let Some(&handle) = self.robots.get(i) else { return };
        let body = &mut self.world.bodies[handle];
        body.set_enabled(true);
        body.set_position(Pose::new(to_rapier(state.pos), finite_or(state.heading, 0.0)), true);
        body.set_linvel(to_rapier(state.vel), true);
        body.set_angvel(finite_or(state.omega, 0.0), true);
    }

    /// Puts the ball and every robot where `frame` shows them, at the velocities it shows: the
    /// ball rolling ([`place_rolling_ball`](Physics::place_rolling_ball)), each robot's motors
    /// holding their last command ([`move_robot`](Physics::move_robot)). What the frame lacks (a
    /// missing ball, robot or id of 3 or more) stays as it is; of two robots with one id, the
    /// later counts.
    pub fn place_as_seen(&mut self, frame: &RawFrame) {
        if let Some(ball) = &frame.ball {
            self.place_rolling_ball(Vec2::new(ball.x, ball.y), Vec2::new(ball.vx, ball.vy));
        }
        for (first, robots) in [(0, &frame.yellow), (ROBOTS_PER_TEAM, &frame.blue)] {
            for robot in robots.iter().filter(|r| (r.id as usize) < ROBOTS_PER_TEAM) {
                let state = BodyState {
                    pos: Vec2::new(robot.x, robot.y),
                    heading: robot.orientation,
                    vel: Vec2::new(robot.vx, robot.vy),
                    omega: robot.vorientation,
                };
                self.move_robot(first + robot.id as usize, &state);
            }
        }
    }

    /// Rapier disables a body whose state became non-finite; put it back at rest instead.
    fn recover_non_finite(&mut self) {
        for i in 0..NUM_ROBOTS {
            if !self.world.bodies[self.robots[i]].is_enabled() {
                let state = self.state(self.robots[i]);
                self.place_robot(i, state.pos, state.heading);
            }
        }
        if !self.world.bodies[self.ball].is_enabled() {
            self.place_ball(self.ball().pos, Vec2::zeros());
        }
    }

    fn state(&self, handle: RigidBodyHandle) -> BodyState {
        let body = &self.world.bodies[handle];
        let heading = body.rotation().angle();
        BodyState {
            pos: from_rapier(body.translation()),
            heading: if heading <= -core::f32::consts::PI { core::f32::consts::PI } else { heading },
            vel: from_rapier(body.linvel()),
            omega: body.angvel(),
        }
    }
}

fn finite_or(x: f32, fallback: f32) -> f32 {
    if x.is_finite() { x } else { fallback }
}

fn to_rapier(v: Vec2) -> Vector {
    Vector::new(finite_or(v.x, 0.0), finite_or(v.y, 0.0))
}

fn from_rapier(v: Vector) -> Vec2 {
    Vec2::new(v.x, v.y)
}
