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

use coach_core::field::{
    BALL_RADIUS, CORNER_LEG, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH, ROBOT_SIZE, Vec2, WALL_THICKNESS,
};
use coach_core::robot::{RobotModel, WheelSpeeds};
use rapier2d::prelude::{
    ActiveHooks, CoefficientCombineRule, ColliderBuilder, Group, InteractionGroups, InteractionTestMode, PhysicsWorld,
    Pose, RigidBodyBuilder, RigidBodyHandle, SharedShape, Vector,
};
use serde::{Deserialize, Serialize};

/// Number of robots on the field: 3 yellow (indices 0..3), then 3 blue (3..6).
pub const NUM_ROBOTS: usize = 6;

/// Scale of rapier's contact tolerances (slop, prediction distance, corrective speed, contact
/// recycling), which are tuned for metre-sized bodies; ours are centimetre-sized. Rapier's
/// `length_unit` would scale them too, but also shrink the broad phase's 4 cm fat-AABB margin,
/// which costs a third more time for nothing: robots would leave it at almost every step.
const TOLERANCE_SCALE: f32 = 0.1;

/// How far ahead (m) contacts are predicted along a robot's motion. Without it, a robot moving
/// less than half its size per step (so not swept by CCD) could sink a few millimetres into a
/// wall before its contact is found; robots close at 2.4 m/s at most. The ball has none: it is
/// swept by CCD, and a predicted (speculative) contact at one step a frame stops it dead against
/// a robot instead of letting it bounce.
const ROBOT_SOFT_CCD: f32 = 0.05;

/// Thickness of the wall colliders, m: more than the real walls', which changes nothing inside
/// the field and leaves nothing able to tunnel through them.
const WALL_COLLIDER_THICKNESS: f32 = 4.0 * WALL_THICKNESS;

/// Who touches whom: the ball, the robots' bodies and the walls all meet each other; the robots'
/// [`wheels`] meet the ball only, as FIRASim's touch nothing but the ball and the floor.
const BALL_GROUPS: InteractionGroups = groups(Group::GROUP_1, Group::GROUP_2.union(Group::GROUP_3));
const BODY_GROUPS: InteractionGroups = groups(Group::GROUP_2, Group::GROUP_1.union(Group::GROUP_2));
const WHEEL_GROUPS: InteractionGroups = groups(Group::GROUP_3, Group::GROUP_1);

const fn groups(memberships: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(memberships, filter, InteractionTestMode::And)
}

/// Longest `dt` one [`Physics::step_frame`] accepts, s; longer frames are cut to it.
const MAX_FRAME_DT: f32 = 0.1;

/// Every physical constant of the simulation, in one place; the defaults are FIRASim's robot,
/// ball and field materials (8955749, Division B, its default `Parsian.ini` as read on Linux).
/// Field geometry comes from [`coach_core::field`]. Values are used as given: masses, forces,
/// coefficients and time constants should be positive and finite. A team whose robots differ
/// writes its own (every field may be left out of a TOML or JSON file and keeps its default).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// The robots' kinematics and mass, shared with the coach's motion control. Its
    /// `max_wheel_speed` is what the coach commands at most; the motors themselves obey any
    /// command up to [`motor_max_wheel_speed`](Self::motor_max_wheel_speed).
    pub robot: RobotModel,
    /// Physics steps per frame (0 counts as 1), about 3.5 µs each; the wheel forces are refreshed
    /// at each. One step a frame with two solver iterations (rapier's internal substeps) keeps
    /// robots squeezed in a pile within 4 mm of each other.
    pub substeps: u32,
    /// Rapier solver iterations per step (0 counts as 1): its internal substeps, which re-solve
    /// the contacts without running collision detection again.
    pub solver_iterations: usize,
    /// Standard gravity, m/s²: it sets the tyres', casters' and ball's friction with the floor.
    pub gravity: f32,
    /// Largest torque of each wheel's motor, N·m (FIRASim: 0.11).
    pub motor_max_torque: f32,
    /// Largest wheel speed the motors reach, rad/s: commands are cut to it (FIRASim has no limit).
    pub motor_max_wheel_speed: f32,
    /// Time constant of the wheel servo, s: how hard a motor below its torque limit pulls the
    /// wheel's ground speed toward its command; 0 closes the gap in one step, as FIRASim's motor
    /// (a velocity constraint) does.
    pub drive_tau: f32,
    /// Share of the robot's weight each wheel carries (FIRASim: a third; the casters the rest).
    pub wheel_load_share: f32,
    /// Mass equivalent of both wheels' spin, kg: it joins the body's in every change of speed
    /// while the wheels roll (FIRASim's 0.2 kg wheels; fitted to its 1.25 m/s² start).
    pub wheel_spin_mass: f32,
    /// Tyre–floor friction along the wheel (FIRASim: 0.8); forward and sideways grip are
    /// bounded separately, as ODE's friction pyramid does.
    pub tyre_grip_forward: f32,
    /// Tyre–floor friction across the wheel (FIRASim: 1.0).
    pub tyre_grip_sideways: f32,
    /// Friction of the two casters sliding along the robot's axis (FIRASim: 1.0); they carry
    /// the weight the wheels do not.
    pub caster_friction: f32,
    /// Friction coefficient of robot–robot, robot–wall and robot–ball contacts (FIRASim: 0.5).
    pub robot_friction: f32,
    /// Friction of the ball against robots and walls; the lower of it and theirs applies
    /// (FIRASim: 0.5, as the robots'). Lower values let a ball squeezed in a wedge out faster:
    /// 0.2 brings the wall wedge close to FIRASim's and match restarts replayed from FIRASim's
    /// recordings much closer (`docs/league.md`), but throws a ball out of a wedge between two
    /// robots half as fast again as FIRASim does.
    pub ball_friction: f32,
    /// How far each wheel stands out of the robot's side, m (FIRASim: its 0.005 m wheel
    /// thickness): the ball meets a wheel, as long as the wheel's diameter, on each side of the
    /// body; robots and walls meet the body only, as in FIRASim. 0 leaves the wheels out.
    pub wheel_thickness: f32,
    /// Mass of the ball, kg (FIRASim: 0.043).
    pub ball_mass: f32,
    /// Restitution of the ball with the walls and the goals' back walls (FIRASim: 0.5); robot
    /// contacts have none.
    pub ball_wall_restitution: f32,
    /// Sliding friction of the ball on the floor (FIRASim: 1.0): how fast a ball launched without
    /// spin, or knocked off its rolling line, starts to roll.
    pub ball_floor_friction: f32,
    /// Deceleration of a rolling ball, m/s² (FIRASim's drag: 0.0756).
    pub ball_rolling_decel: f32,
    /// A ball slower than this stops dead, m/s (FIRASim: 0.01).
    pub ball_stop_speed: f32,
    /// Ball angular damping, 1/s (spin about the vertical axis, picked up from glancing contacts).
    pub ball_angular_damping: f32,
    /// Share of its rolling spin toward a wall or robot the ball keeps when it bounces off it;
    /// the rest is lost to the contact's friction (fitted to FIRASim's rebounds).
    pub ball_bounce_spin_kept: f32,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            robot: RobotModel::FIRASIM,
            substeps: 1,
            solver_iterations: 2,
            gravity: 9.81,
            motor_max_torque: 0.11,
            motor_max_wheel_speed: 1000.0,
            drive_tau: 0.0,
            wheel_load_share: 1.0 / 3.0,
            wheel_spin_mass: 0.12,
            tyre_grip_forward: 0.8,
            tyre_grip_sideways: 1.0,
            caster_friction: 1.0,
            robot_friction: 0.5,
            ball_friction: 0.5,
            wheel_thickness: 0.005,
            ball_mass: 0.043,
            ball_wall_restitution: 0.5,
            ball_floor_friction: 1.0,
            ball_rolling_decel: 0.0756,
            ball_stop_speed: 0.01,
            ball_angular_damping: 2.0,
            ball_bounce_spin_kept: 0.2,
        }
    }
}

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

    /// Applies robot `i`'s wheel and caster forces for one step of `h` seconds, as impulses. Each
    /// wheel's servo pulls its ground speed toward its command, within the motor's force and the
    /// tyre's friction ellipse, and cancels sideways sliding within the same ellipse; the casters
    /// then drag against forward motion without reversing it.
    fn drive(&mut self, i: usize, h: f32, drive_gain: f32) {
        let c = &self.config;
        let model = c.robot;
        let body = &mut self.world.bodies[self.robots[i]];
        let (cos, sin) = (body.rotation().cos(), body.rotation().sin());
        let (forward, left) = (Vector::new(cos, sin), Vector::new(-sin, cos));
        let vel = body.linvel();
        let (v_forward, v_side, omega) = (vel.dot(forward), vel.dot(left), body.angvel());
        let m = model.mass;
        let inertia = m * ROBOT_SIZE * ROBOT_SIZE / 6.0;
        let half_track = model.wheel_base / 2.0;
        let w = self.wheels[i];
        let r = model.wheel_radius;
        let weight = m * c.gravity.max(0.0) * h;
        let share = c.wheel_load_share.clamp(0.0, 0.5);
        let caster = c.caster_friction.max(0.0) * (1.0 - 2.0 * share) * weight;
        // The motors hold their speed against the casters' drag as a velocity constraint would.
        let expected_drag = if v_forward.abs() > 1e-4 { -v_forward.signum() * caster } else { 0.0 };
        let left_gap = w.left * r - (v_forward - omega * half_track);
        let right_gap = w.right * r - (v_forward + omega * half_track);
        let motor = (c.motor_max_torque.max(0.0) / r.max(1e-6)) * h;
        let load = share * weight;
        let bound = motor.min(c.tyre_grip_forward.max(0.0) * load);
        let driven = wheel_impulses(
            m,
            inertia,
            half_track,
            [left_gap * drive_gain, right_gap * drive_gain],
            -expected_drag,
            bound,
        );
        let slide = -m * v_side / 2.0;
        let grip_sideways = c.tyre_grip_sideways.max(0.0) * load;
        let sideways = slide.clamp(-grip_sideways, grip_sideways);
        let mut long = driven[0] + driven[1];
        let lateral = 2.0 * sideways;
        let torque = (driven[1] - driven[0]) * half_track;
        let coasting = v_forward + long / m;
        long -= coasting.signum() * caster.min(m * coasting.abs());
        // The wheels' own spin takes part of every change of speed while they roll.
        let rolling = m / (m + c.wheel_spin_mass.max(0.0));
        if long.is_finite() && lateral.is_finite() && torque.is_finite() {
            body.apply_impulse(forward * (long * rolling) + left * lateral, true);
            body.apply_torque_impulse(torque, true);
        }
    }

    /// Advances the ball's contact with the floor by `h` seconds: sliding friction brings its
    /// velocity and its rolling speed together (a solid sphere: the velocity loses 2/7 of the
    /// slip, the spin gains 5/7), then a rolling ball slows by the constant deceleration and stops
    /// dead below the stop speed.
    fn roll_ball(&mut self, h: f32) {
        let c = &self.config;
        let body = &mut self.world.bodies[self.ball];
        let mut vel = from_rapier(body.linvel());
        let slip = vel - self.ball_roll;
        let slip_speed = slip.norm();
        let closing = 3.5 * c.ball_floor_friction.max(0.0) * c.gravity.max(0.0) * h;
        if slip_speed > 0.0 {
            if slip_speed <= closing {
                vel -= slip / 3.5;
                self.ball_roll = vel;
            } else {
                let dir = slip / slip_speed;
                vel -= dir * (closing / 3.5);
                self.ball_roll += dir * (closing * 2.5 / 3.5);
            }
        }
        let speed = vel.norm();
        let dv = (c.ball_rolling_decel.max(0.0) * h).min(speed);
        if speed > 0.0 && dv > 0.0 {
            vel *= 1.0 - dv / speed;
            let roll = self.ball_roll.norm();
            self.ball_roll *= 1.0 - dv.min(roll) / roll.max(1e-9);
        }
        if vel.norm() < c.ball_stop_speed {
            vel = Vec2::zeros();
            self.ball_roll = Vec2::zeros();
        }
        if vel.x.is_finite() && vel.y.is_finite() {
            body.set_linvel(to_rapier(vel), true);
        } else {
            self.ball_roll = Vec2::zeros();
        }
    }

    /// After a step in which a contact pushed the ball back against its motion (a bounce), keeps
    /// only [`PhysicsConfig::ball_bounce_spin_kept`] of its rolling spin along the push.
    fn bounce_spin(&mut self, before: Vec2) {
        let after = from_rapier(self.world.bodies[self.ball].linvel());
        let change = after - before;
        let size = change.norm();
        if size < 1e-4 || !size.is_finite() {
            return;
        }
        let normal = change / size;
        if before.dot(&normal) < 0.0 {
            let along = self.ball_roll.dot(&normal);
            if along < 0.0 {
                let kept = self.config.ball_bounce_spin_kept.clamp(0.0, 1.0);
                self.ball_roll -= normal * (along * (1.0 - kept));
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

/// The robot's two wheels where they stand out of its sides (left and right of its heading), as
/// FIRASim builds them, in one collider of no mass of its own (the body's mass is the whole
/// robot's) that only the ball meets; `None` if the wheels do not stand out.
fn wheels(config: &PhysicsConfig) -> Option<ColliderBuilder> {
    let thickness = finite_or(config.wheel_thickness, 0.0);
    let radius = finite_or(config.robot.wheel_radius, 0.0);
    if thickness <= 0.0 || radius <= 0.0 {
        return None;
    }
    let wheel = |side: f32| {
        (
            Pose::from_translation(Vector::new(0.0, side * (ROBOT_SIZE + thickness) / 2.0)),
            SharedShape::cuboid(radius, thickness / 2.0),
        )
    };
    Some(
        ColliderBuilder::compound(vec![wheel(-1.0), wheel(1.0)])
            .mass(0.0)
            .friction(config.robot_friction.max(0.0))
            .restitution(0.0)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(WHEEL_GROUPS),
    )
}

/// Adds the static colliders: side walls, end walls beside the goal mouths (which also form the
/// goals' side walls), goal back walls and corner triangles, all of the ball's restitution and
/// the robots' friction.
fn build_walls(world: &mut PhysicsWorld, config: &PhysicsConfig) {
    let friction = config.robot_friction.max(0.0);
    let restitution = config.ball_wall_restitution.max(0.0);
    let t = WALL_COLLIDER_THICKNESS;
    let outer_x = HALF_LENGTH + GOAL_DEPTH + t;
    let mut walls = Vec::with_capacity(16);
    for sy in [-1.0, 1.0] {
        let centre = Vector::new(0.0, sy * (HALF_WIDTH + t / 2.0));
        walls.push(ColliderBuilder::cuboid(outer_x, t / 2.0).translation(centre));
    }
    let mouth = GOAL_WIDTH / 2.0;
    for sx in [-1.0, 1.0] {
        let end_half = Vector::new((GOAL_DEPTH + t) / 2.0, (HALF_WIDTH - mouth) / 2.0);
        for sy in [-1.0, 1.0] {
            let centre = Vector::new(sx * (HALF_LENGTH + end_half.x), sy * (mouth + end_half.y));
            walls.push(ColliderBuilder::cuboid(end_half.x, end_half.y).translation(centre));
            let corner = Vector::new(sx * HALF_LENGTH, sy * HALF_WIDTH);
            let along_x = corner - Vector::new(sx * CORNER_LEG, 0.0);
            let along_y = corner - Vector::new(0.0, sy * CORNER_LEG);
            let (b, c) = if sx * sy > 0.0 { (along_x, along_y) } else { (along_y, along_x) };
            walls.push(ColliderBuilder::triangle(corner, b, c));
        }
        let back = Vector::new(sx * (HALF_LENGTH + GOAL_DEPTH + t / 2.0), 0.0);
        walls.push(ColliderBuilder::cuboid(t / 2.0, mouth).translation(back));
    }
    for wall in walls {
        let wall = wall
            .friction(friction)
            .restitution(restitution)
            .restitution_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(BODY_GROUPS);
        world.insert_collider(wall, None);
    }
}

/// The forward impulses of the left and right wheels of a robot of mass `m` and moment of inertia
/// `inertia` with wheels `half_track` from its centre line, that change each wheel's ground speed
/// by `gaps` (m/s) while pushing `extra` (N·s, split evenly) against the casters, each within
/// `±bound`. Each wheel is its own motor, a velocity constraint with a force limit, as ODE's are:
/// when one saturates the other still holds its own speed, so a robot told to turn on one wheel
/// pivots on it from the start rather than lurching forward first.
fn wheel_impulses(m: f32, inertia: f32, half_track: f32, gaps: [f32; 2], extra: f32, bound: f32) -> [f32; 2] {
    // An impulse at one wheel changes its own ground speed by `own` per N·s and the other's by
    // `cross` (negative for a robot whose track is wide for its inertia).
    let lever = half_track * half_track / inertia.max(1e-9);
    let (own, cross) = (1.0 / m + lever, 1.0 / m - lever);
    let want = [gaps[0] + extra / m, gaps[1] + extra / m];
    let det = own * own - cross * cross;
    let exact = [(own * want[0] - cross * want[1]) / det, (own * want[1] - cross * want[0]) / det];
    if exact.iter().all(|j| j.abs() <= bound) {
        return exact;
    }
    // Projected Gauss–Seidel on the two bounded constraints; |cross| < own, so it converges.
    let mut j = [0.0f32; 2];
    for _ in 0..12 {
        j[0] = ((want[0] - cross * j[1]) / own).clamp(-bound, bound);
        j[1] = ((want[1] - cross * j[0]) / own).clamp(-bound, bound);
    }
    j
}

/// Fraction of the remaining gap a first-order lag with time constant `tau` closes in `h`.
fn lag_gain(h: f32, tau: f32) -> f32 {
    if tau > 0.0 { 1.0 - (-h / tau).exp() } else { 1.0 }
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

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;

    const DT: f32 = 1.0 / 60.0;
    const HALF_ROBOT: f32 = ROBOT_SIZE / 2.0;

    fn wheels(left: f32, right: f32) -> WheelSpeeds {
        WheelSpeeds { left, right }
    }

    /// A field with robot 0 at `pos`/`heading`, the ball out of the way and the other robots
    /// parked along the side walls.
    fn field_with(pos: Vec2, heading: f32) -> Physics {
        let mut p = Physics::new(PhysicsConfig::default());
        for i in 1..NUM_ROBOTS {
            let x = -0.5 + 0.25 * (i - 1) as f32;
            p.place_robot(i, Vec2::new(x, -0.58), 0.0);
        }
        p.place_ball(Vec2::new(0.6, 0.55), Vec2::zeros());
        p.place_robot(0, pos, heading);
        p
    }

    fn run(p: &mut Physics, commands: [WheelSpeeds; NUM_ROBOTS], frames: usize) {
        for _ in 0..frames {
            p.step_frame(&commands, DT);
        }
    }

    #[test]
    fn the_ball_meets_the_wheels_and_robots_meet_only_bodies() {
        let stop = [WheelSpeeds::STOP; NUM_ROBOTS];
        for (thickness, rests_at) in [(0.005, HALF_ROBOT + 0.005 + BALL_RADIUS), (0.0, HALF_ROBOT + BALL_RADIUS)] {
            let config = PhysicsConfig { wheel_thickness: thickness, ..PhysicsConfig::default() };
            let mut p = Physics::new(config);
            p.place_robot(0, Vec2::zeros(), 0.0);
            p.place_ball(Vec2::new(0.0, 0.25), Vec2::new(0.0, -0.5));
            run(&mut p, stop, 90);
            let y = p.ball().pos.y;
            assert!((y - rests_at).abs() < 0.002, "wheels {thickness}: the ball stopped at {y}, not {rests_at}");
        }
        let mut p = field_with(Vec2::zeros(), 0.0);
        let beside = Vec2::new(0.0, ROBOT_SIZE + 0.003);
        p.place_robot(1, beside, 0.0);
        run(&mut p, stop, 30);
        let moved = (p.robots()[1].pos - beside).norm();
        assert!(moved < 1e-4, "wheels overlapping by 7 mm pushed the robots apart by {moved} m");
    }

    fn only_robot_0(w: WheelSpeeds) -> [WheelSpeeds; NUM_ROBOTS] {
        let mut c = [WheelSpeeds::STOP; NUM_ROBOTS];
        c[0] = w;
        c
    }

    fn robot(p: &Physics, i: usize) -> BodyState {
        p.robot(i).expect("index in range")
    }

    #[test]
    fn straight_command_reaches_the_wheel_speed_along_the_heading() {
        for heading in [0.0f32, 0.7, -2.5] {
            let start = Vec2::new(-0.25, 0.1) - 0.25 * Vec2::new(heading.cos(), heading.sin());
            let mut p = field_with(start, heading);
            run(&mut p, only_robot_0(wheels(30.0, 30.0)), 60);
            let r = robot(&p, 0);
            let dir = Vec2::new(heading.cos(), heading.sin());
            assert!((r.vel.norm() - 0.6).abs() < 0.02, "speed {}", r.vel.norm());
            assert!(r.vel.dot(&dir) > 0.59, "velocity {:?} not along {heading}", r.vel);
            let moved = r.pos - start;
            assert!(moved.dot(&dir) > 0.2 && (moved - dir * moved.dot(&dir)).norm() < 0.005);
            assert!((r.heading - heading).abs() < 0.01);
        }
    }

    #[test]
    fn turning_follows_the_wheel_difference() {
        let mut p = field_with(Vec2::zeros(), 0.0);
        run(&mut p, only_robot_0(wheels(-10.0, 10.0)), 6);
        let r = robot(&p, 0);
        assert!(r.heading > 0.2 && r.omega > 3.0, "{r:?}");
        let mut p = field_with(Vec2::zeros(), 0.0);
        run(&mut p, only_robot_0(wheels(30.0, 20.0)), 40);
        let r = robot(&p, 0);
        assert!(r.heading < -0.2 && r.pos.y < 0.0 && r.pos.x > 0.05, "{r:?}");
    }

    #[test]
    fn a_robot_told_to_turn_on_one_wheel_pivots_on_it_from_the_start() {
        let mut p = field_with(Vec2::zeros(), 0.0);
        run(&mut p, only_robot_0(wheels(0.0, 60.0)), 12);
        let r = robot(&p, 0);
        let half_track = PhysicsConfig::default().robot.wheel_base / 2.0;
        let left_wheel = r.pos + Vec2::new(-r.heading.sin(), r.heading.cos()) * half_track;
        assert!(r.heading > 0.25, "FIRASim has turned 0.34 rad by 0.2 s: {r:?}");
        assert!((left_wheel - Vec2::new(0.0, half_track)).norm() < 0.01, "the held wheel stays put: {left_wheel:?}");
    }

    #[test]
    fn wheel_impulses_are_exact_when_free_and_bounded_when_not() {
        let (m, inertia, half_track) = (2.4, 2.4 * ROBOT_SIZE * ROBOT_SIZE / 6.0, 0.0375);
        let free = wheel_impulses(m, inertia, half_track, [0.01, 0.02], 0.0, 1.0);
        let lever = half_track * half_track / inertia;
        let change = |j: [f32; 2], k: usize| j[k] * (1.0 / m + lever) + j[1 - k] * (1.0 / m - lever);
        assert!((change(free, 0) - 0.01).abs() < 1e-6 && (change(free, 1) - 0.02).abs() < 1e-6, "{free:?}");
        let bound = 0.01;
        let held = wheel_impulses(m, inertia, half_track, [0.0, 1.0], 0.0, bound);
        assert_eq!(held[1], bound, "the far wheel saturates: {held:?}");
        assert!(held[0].abs() < bound && change(held, 0).abs() < 1e-6, "the still wheel holds its speed: {held:?}");
        let both = wheel_impulses(m, inertia, half_track, [1.0, 2.0], 0.0, bound);
        assert_eq!(both, [bound, bound], "both saturated push straight, as FIRASim's 30/60 start does");
    }

    #[test]
    fn heading_stays_in_range_while_spinning() {
        let mut p = field_with(Vec2::zeros(), PI);
        for _ in 0..120 {
            p.step_frame(&only_robot_0(wheels(-60.0, 60.0)), DT);
            let h = robot(&p, 0).heading;
            assert!(h > -PI && h <= PI);
        }
    }

    #[test]
    fn ball_bounces_off_a_wall_and_stays_in() {
        let mut p = field_with(Vec2::new(-0.5, -0.3), 0.0);
        p.place_ball(Vec2::new(0.1, 0.3), Vec2::new(0.0, 1.5));
        let mut max_y: f32 = 0.0;
        for _ in 0..60 {
            p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
            max_y = max_y.max(p.ball().pos.y);
        }
        let b = p.ball();
        assert!(max_y <= HALF_WIDTH - BALL_RADIUS + 0.002, "max y {max_y}");
        assert!(max_y > HALF_WIDTH - BALL_RADIUS - 0.001, "bounced early at {max_y}");
        assert!(b.vel.y < -0.1 && b.vel.y > -0.6, "rebound {:?}", b.vel);
        assert!(b.pos.y < 0.6);
    }

    #[test]
    fn fast_ball_bounces_off_a_robot() {
        for speed in [2.0, 4.0] {
            let mut p = field_with(Vec2::new(0.2, 0.0), 0.3);
            p.place_ball(Vec2::new(-0.4, 0.0), Vec2::new(speed, 0.0));
            for _ in 0..30 {
                p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
                assert!(p.ball().pos.x < 0.2, "ball went through: {:?}", p.ball());
            }
            assert!(p.ball().pos.x < robot(&p, 0).pos.x, "{:?}", p.ball());
        }
    }

    #[test]
    fn ball_shot_into_the_goal_stays_inside_the_goal_box_until_it_bounces_out() {
        for y in [0.0, 0.15, -0.17] {
            let mut p = field_with(Vec2::new(0.3, 0.3), 0.0);
            p.place_ball(Vec2::new(-0.4, y), Vec2::new(-2.0, 0.0));
            let mut entered = false;
            for _ in 0..180 {
                p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
                let b = p.ball().pos;
                if b.x < -HALF_LENGTH {
                    entered |= b.x < -HALF_LENGTH - BALL_RADIUS;
                    assert!(b.x >= -HALF_LENGTH - GOAL_DEPTH + BALL_RADIUS - 0.002, "{b:?}");
                    assert!(b.y.abs() <= GOAL_WIDTH / 2.0 - BALL_RADIUS + 0.002, "{b:?}");
                }
            }
            assert!(entered, "the ball never went wholly into the goal");
            assert!(p.ball().pos.x > -HALF_LENGTH - BALL_RADIUS, "the back wall sends it out: {:?}", p.ball().pos);
        }
    }

    #[test]
    fn a_ball_launched_without_spin_slides_to_five_sevenths_then_rolls_to_a_stop() {
        let mut p = field_with(Vec2::new(0.0, -0.4), 0.0);
        p.place_ball(Vec2::new(-0.6, 0.2), Vec2::new(0.5, 0.0));
        run(&mut p, [WheelSpeeds::STOP; NUM_ROBOTS], 6);
        let rolling = p.ball().vel.x;
        assert!((rolling - 0.5 * 5.0 / 7.0).abs() < 0.01, "rolls at {rolling}");
        let start = p.ball().pos.x;
        let mut frames = 0;
        while p.ball().vel.norm() > 0.0 && frames < 600 {
            p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
            frames += 1;
        }
        let expected = rolling * rolling / (2.0 * PhysicsConfig::default().ball_rolling_decel);
        let rolled = p.ball().pos.x - start;
        assert!((rolled - expected).abs() < 0.03, "rolled {rolled} m, constant deceleration says {expected}");
    }

    /// Whether every corner of robot `r` is on the field or in a goal, within 3 mm.
    fn inside_field(r: &BodyState) -> bool {
        let tol = 0.003;
        let (c, s) = (r.heading.cos() * HALF_ROBOT, r.heading.sin() * HALF_ROBOT);
        [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].into_iter().all(|(a, b)| {
            let p = r.pos + Vec2::new(a * c - b * s, a * s + b * c);
            let (x, y) = (p.x.abs(), p.y.abs());
            let on_field = x <= HALF_LENGTH + tol
                && y <= HALF_WIDTH + tol
                && x + y <= HALF_LENGTH + HALF_WIDTH - CORNER_LEG + tol * 2f32.sqrt();
            let in_goal = x <= HALF_LENGTH + GOAL_DEPTH + tol && y <= GOAL_WIDTH / 2.0 + tol;
            on_field || in_goal
        })
    }

    #[test]
    fn robots_at_full_speed_never_leave_the_field() {
        let mut p = Physics::new(PhysicsConfig::default());
        let commands = [
            wheels(60.0, 60.0),
            wheels(60.0, 55.0),
            wheels(-60.0, -60.0),
            wheels(60.0, 40.0),
            wheels(60.0, 60.0),
            wheels(-50.0, -60.0),
        ];
        for i in 0..NUM_ROBOTS {
            let h = robot(&p, i).heading + 0.6 * i as f32;
            p.place_robot(i, robot(&p, i).pos, h);
        }
        for frame in 0..300 {
            p.step_frame(&commands, DT);
            for i in 0..NUM_ROBOTS {
                let r = robot(&p, i);
                assert!(inside_field(&r), "robot {i} out at frame {frame}: {r:?}");
            }
            let b = p.ball().pos;
            assert!(b.x.abs() < HALF_LENGTH + GOAL_DEPTH && b.y.abs() < HALF_WIDTH, "{b:?}");
        }
    }

    #[test]
    fn robot_pushes_the_ball() {
        let mut p = field_with(Vec2::new(-0.3, 0.0), 0.0);
        p.place_ball(Vec2::new(-0.2, 0.0), Vec2::zeros());
        run(&mut p, only_robot_0(wheels(20.0, 20.0)), 90);
        let b = p.ball();
        assert!(b.pos.x > 0.05 && b.vel.x > 0.2, "ball {b:?}");
        assert!(b.pos.x > robot(&p, 0).pos.x + HALF_ROBOT + BALL_RADIUS - 0.005);
    }

    #[test]
    fn a_robot_at_full_speed_cannot_shove_one_that_brakes() {
        for victim_heading in [0.0, PI / 2.0] {
            let mut p = field_with(Vec2::new(-0.65, 0.0), 0.0);
            p.place_robot(1, Vec2::new(-0.1, 0.0), victim_heading);
            run(&mut p, only_robot_0(wheels(60.0, 60.0)), 150);
            let (pusher, victim) = (robot(&p, 0), robot(&p, 1));
            assert!(victim.pos.x < 0.0, "victim shoved to {:?} in 1.6 s of pushing", victim.pos);
            assert!(victim.pos.x - pusher.pos.x > ROBOT_SIZE - 0.005, "{pusher:?} {victim:?}");
        }
    }

    #[test]
    fn robots_driving_head_on_stall() {
        let mut p = field_with(Vec2::new(-0.2, 0.0), 0.0);
        p.place_robot(3, Vec2::new(0.2, 0.0), PI);
        let mut c = only_robot_0(wheels(60.0, 60.0));
        c[3] = wheels(60.0, 60.0);
        run(&mut p, c, 120);
        let (a, b) = (robot(&p, 0), robot(&p, 3));
        assert!((a.pos.x + HALF_ROBOT).abs() < 0.02 && (b.pos.x - HALF_ROBOT).abs() < 0.02);
        assert!(a.vel.norm() < 0.05 && b.vel.norm() < 0.05, "{a:?} {b:?}");
    }

    #[test]
    fn a_pile_of_robots_against_a_wall_stays_apart() {
        let mut p = field_with(Vec2::new(0.6, 0.4), 0.0);
        for i in 1..4 {
            p.place_robot(i, Vec2::new(0.6 - 0.1 * i as f32, 0.4 + 0.01 * i as f32), 0.0);
        }
        let mut c = [WheelSpeeds::STOP; NUM_ROBOTS];
        c[..4].fill(wheels(60.0, 60.0));
        let mut worst: f32 = 0.0;
        for _ in 0..180 {
            p.step_frame(&c, DT);
            for i in 0..3 {
                let gap = robot(&p, i).pos.x - robot(&p, i + 1).pos.x;
                worst = worst.max(ROBOT_SIZE - gap);
            }
            worst = worst.max(robot(&p, 0).pos.x - (HALF_LENGTH - HALF_ROBOT));
        }
        assert!(worst < 0.004, "overlap {worst}");
        assert!((0..4).all(|i| inside_field(&robot(&p, i))));
    }

    fn lcg(state: &mut u64) -> f32 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 40) as f32 / (1u64 << 24) as f32) * 140.0 - 70.0
    }

    fn bits(s: &BodyState) -> [u32; 6] {
        [s.pos.x, s.pos.y, s.heading, s.vel.x, s.vel.y, s.omega].map(f32::to_bits)
    }

    #[test]
    fn same_commands_give_bit_identical_states() {
        let mut a = Physics::new(PhysicsConfig::default());
        let mut b = Physics::new(PhysicsConfig::default());
        a.place_ball(Vec2::new(0.1, 0.05), Vec2::new(-1.5, 0.7));
        b.place_ball(Vec2::new(0.1, 0.05), Vec2::new(-1.5, 0.7));
        let mut seed = 7u64;
        for frame in 0..600 {
            if frame % 30 == 0 {
                let commands = core::array::from_fn(|_| wheels(lcg(&mut seed), lcg(&mut seed)));
                a.step_frame(&commands, DT);
                b.step_frame(&commands, DT);
            } else {
                let commands = [wheels(40.0, 35.0); NUM_ROBOTS];
                a.step_frame(&commands, DT);
                b.step_frame(&commands, DT);
            }
        }
        assert_eq!(bits(&a.ball()), bits(&b.ball()));
        for i in 0..NUM_ROBOTS {
            assert_eq!(bits(&robot(&a, i)), bits(&robot(&b, i)));
        }
    }

    fn all_finite(p: &Physics) -> bool {
        let finite = |s: BodyState| bits(&s).iter().all(|&b| f32::from_bits(b).is_finite());
        finite(p.ball()) && p.robots().into_iter().all(finite)
    }

    #[test]
    fn non_finite_inputs_leave_states_finite() {
        let mut p = Physics::new(PhysicsConfig::default());
        let weird = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, f32::NAN];
        let commands = core::array::from_fn(|i| wheels(weird[i], weird[(i + 1) % 6]));
        run(&mut p, commands, 120);
        assert!(all_finite(&p));
        p.place_robot(0, Vec2::new(f32::NAN, 0.1), f32::INFINITY);
        p.place_ball(Vec2::new(0.0, f32::NAN), Vec2::new(f32::INFINITY, 0.0));
        p.step_frame(&commands, f32::NAN);
        p.step_frame(&commands, -1.0);
        p.step_frame(&commands, f32::INFINITY);
        p.step_frame(&commands, 0.0);
        run(&mut p, commands, 60);
        assert!(all_finite(&p));
        assert!(p.robot(NUM_ROBOTS).is_none() && p.wheel_speeds(99).is_none());
        p.place_robot(99, Vec2::zeros(), 0.0);
    }

    #[test]
    fn physics_is_send() {
        fn assert_send<T: Send>() {}
        assert_send::<Physics>();
    }

    #[test]
    #[ignore = "timing; run with --release -- --ignored --nocapture"]
    fn physics_cost_per_frame() {
        let mut p = Physics::new(PhysicsConfig::default());
        let mut seed = 3u64;
        let frames = 60 * 60 * 5;
        let start = std::time::Instant::now();
        let mut commands = [WheelSpeeds::STOP; NUM_ROBOTS];
        for frame in 0..frames {
            if frame % 20 == 0 {
                commands = core::array::from_fn(|_| wheels(lcg(&mut seed), lcg(&mut seed)));
            }
            if frame % 600 == 0 {
                p.place_ball(Vec2::zeros(), Vec2::new(lcg(&mut seed) / 40.0, lcg(&mut seed) / 40.0));
            }
            p.step_frame(&commands, DT);
        }
        let per_frame = start.elapsed().as_secs_f64() / frames as f64;
        println!(
            "physics: {:.2} µs per frame ({} substeps), {:.0}x real time",
            per_frame * 1e6,
            p.config().substeps,
            DT as f64 / per_frame
        );
    }
}
