//! Rigid-body physics of a VSSS Division B match: the walled field with its goals and corner
//! triangles, the ball and six differential-drive robots, simulated top-down in 2D with rapier.
//!
//! **Models**: walls, goals (0.10 m deep boxes) and the four 45° corner triangles as static
//! colliders; the ball as a disc with restitution, rolling friction (linear damping plus a constant
//! deceleration) and continuous collision detection; each robot as a square box driven through
//! its two wheels. The motors are a first-order lag (time constant [`PhysicsConfig::motor_tau`])
//! with an acceleration limit toward the saturated command; the wheels then pull the body toward
//! the speed and turn rate they imply with forces bounded by tyre grip, and resist sliding
//! sideways up to the same grip. Contacts are solved by rapier, so robots push the ball and each
//! other physically: a stopped robot can be shoved, two robots driving head-on stall.
//!
//! **Does not model**: the third dimension (ball bouncing over robots, lifting), ball spin effects
//! on the ground, wheel slip dynamics beyond the grip limit, battery sag, vision noise or latency.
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
    CoefficientCombineRule, ColliderBuilder, PhysicsWorld, Pose, RigidBodyBuilder, RigidBodyHandle, Vector,
};

/// Number of robots on the field: 3 yellow (indices 0..3), then 3 blue (3..6).
pub const NUM_ROBOTS: usize = 6;

/// Standard gravity, m/s²: only the tyres' and the ball's friction with the floor use it.
const GRAVITY: f32 = 9.81;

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

/// Longest `dt` one [`Physics::step_frame`] accepts, s; longer frames are cut to it.
const MAX_FRAME_DT: f32 = 0.1;

/// Tunable constants of the simulation. Field geometry comes from [`coach_core::field`]. Values
/// are used as given: masses, coefficients and time constants should be positive and finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsConfig {
    /// The robots' wheels, motors and mass.
    pub robot: RobotModel,
    /// Physics steps per frame (0 counts as 1), about 3.5 µs each; the wheel forces are refreshed
    /// at each. One step a frame with two solver iterations (rapier's internal substeps) keeps
    /// robots squeezed in a pile within 4 mm of each other and costs a third less than two steps
    /// of one iteration.
    pub substeps: u32,
    /// Rapier solver iterations per step (0 counts as 1): its internal substeps, which re-solve
    /// the contacts without running collision detection again.
    pub solver_iterations: usize,
    /// Mass of the ball, kg (a golf ball: 0.046).
    pub ball_mass: f32,
    /// Coefficient of restitution of the ball with walls and robots (the larger of this and the
    /// other body's own restitution is used).
    pub ball_restitution: f32,
    /// Friction of the ball with walls and robots (the smaller of this and the other body's own).
    pub ball_friction: f32,
    /// Ball linear damping, 1/s: the speed-proportional part of rolling resistance.
    pub ball_linear_damping: f32,
    /// Ball rolling deceleration, m/s²: the constant part of rolling resistance, which makes a
    /// slow ball actually stop. With the damping, a ball kicked at 1 m/s rolls about 1.5 m.
    pub ball_rolling_decel: f32,
    /// Ball angular damping, 1/s (spin about the vertical axis, picked up from glancing contacts).
    pub ball_angular_damping: f32,
    /// Friction coefficient between two robots.
    pub robot_robot_friction: f32,
    /// Restitution between two robots.
    pub robot_robot_restitution: f32,
    /// Friction coefficient between a robot and a wall.
    pub robot_wall_friction: f32,
    /// Restitution between a robot and a wall.
    pub robot_wall_restitution: f32,
    /// Restitution of the goals' back walls, combined with the other body's by geometric mean.
    /// 0 keeps a scored ball in the goal, which is what the referee expects; real goals are
    /// bouncier, but play stops at a goal anyway.
    pub goal_restitution: f32,
    /// Time constant of the motors' first-order response to a new wheel command, s.
    pub motor_tau: f32,
    /// Time constant with which the wheels pull the body toward the speed they imply, s. Like a
    /// DC motor's torque–speed slope it sets how hard a robot resists being pushed: with force
    /// `mass · (wheel speed − body speed) / drive_tau`, up to the grip, so a robot at full power
    /// shoves a stopped one at about half its top speed, and two head-on stall.
    pub drive_tau: f32,
    /// Tyre–floor friction coefficient: bounds each wheel's force (driving and sideways) by
    /// `tyre_grip · g · mass / 2`.
    pub tyre_grip: f32,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig {
            robot: RobotModel::FIRASIM,
            substeps: 1,
            solver_iterations: 2,
            ball_mass: 0.046,
            ball_restitution: 0.5,
            ball_friction: 0.1,
            ball_linear_damping: 0.3,
            ball_rolling_decel: 0.15,
            ball_angular_damping: 2.0,
            robot_robot_friction: 0.3,
            robot_robot_restitution: 0.2,
            robot_wall_friction: 0.2,
            robot_wall_restitution: 0.1,
            goal_restitution: 0.0,
            motor_tau: 0.04,
            drive_tau: 0.03,
            tyre_grip: 0.8,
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
    /// The motors' actual wheel speeds, rad/s, always finite and within the model's maximum.
    wheels: [WheelSpeeds; NUM_ROBOTS],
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
            .linear_damping(finite_or(config.ball_linear_damping, 0.0).max(0.0))
            .angular_damping(finite_or(config.ball_angular_damping, 0.0).max(0.0));
        let ball_collider = ColliderBuilder::ball(BALL_RADIUS)
            .mass(config.ball_mass)
            .restitution(config.ball_restitution)
            .restitution_combine_rule(CoefficientCombineRule::Max)
            .friction(config.ball_friction)
            .friction_combine_rule(CoefficientCombineRule::Min);
        let (ball, _) = world.insert(ball_body, ball_collider);
        let robots = core::array::from_fn(|_| {
            let body = RigidBodyBuilder::dynamic().can_sleep(false).soft_ccd_prediction(ROBOT_SOFT_CCD);
            let collider = ColliderBuilder::cuboid(ROBOT_SIZE / 2.0, ROBOT_SIZE / 2.0)
                .mass(config.robot.mass)
                .friction(config.robot_robot_friction)
                .restitution(config.robot_robot_restitution);
            world.insert(body, collider).0
        });
        let mut physics = Physics { config, world, ball, robots, wheels: [WheelSpeeds::STOP; NUM_ROBOTS] };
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
    /// with `commands[i]` the wheel speeds sent to robot `i`. Commands are saturated to the
    /// motors; non-finite ones count as 0. A non-finite or non-positive `dt` does nothing; `dt`
    /// above 0.1 s is cut to 0.1 s.
    pub fn step_frame(&mut self, commands: &[WheelSpeeds; NUM_ROBOTS], dt: f32) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let n = self.config.substeps.max(1);
        let h = dt.min(MAX_FRAME_DT) / n as f32;
        let model = self.config.robot;
        let motor_gain = lag_gain(h, self.config.motor_tau);
        let drive_gain = lag_gain(h, self.config.drive_tau);
        let max_dw = finite_or(model.max_wheel_accel, 0.0).abs() * h;
        let targets = commands.map(|c| model.saturate(c));
        self.world.integration_parameters.dt = h;
        for _ in 0..n {
            for (i, target) in targets.iter().enumerate() {
                let w = &mut self.wheels[i];
                w.left += ((target.left - w.left) * motor_gain).clamp(-max_dw, max_dw);
                w.right += ((target.right - w.right) * motor_gain).clamp(-max_dw, max_dw);
                self.drive(i, h, drive_gain);
            }
            self.roll_ball(h);
            self.world.step();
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

    /// Robot `i`'s actual wheel speeds (the motors' state, lagging the commands), or `None`.
    pub fn wheel_speeds(&self, i: usize) -> Option<WheelSpeeds> {
        self.wheels.get(i).copied()
    }

    /// Puts the ball at `pos` moving at `vel`, without spin. Non-finite components count as 0.
    pub fn place_ball(&mut self, pos: Vec2, vel: Vec2) {
        let body = &mut self.world.bodies[self.ball];
        body.set_enabled(true);
        body.set_position(Pose::new(to_rapier(pos), 0.0), true);
        body.set_linvel(to_rapier(vel), true);
        body.set_angvel(0.0, true);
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

    /// Applies robot `i`'s wheel forces for one step of `h` seconds, as impulses: each wheel pulls
    /// the body toward the wheel-implied speed and turn rate and cancels sideways sliding, within
    /// the tyre's friction circle.
    fn drive(&mut self, i: usize, h: f32, drive_gain: f32) {
        let model = self.config.robot;
        let (v_target, omega_target) = model.body_from_wheels(self.wheels[i]);
        let body = &mut self.world.bodies[self.robots[i]];
        let (c, s) = (body.rotation().cos(), body.rotation().sin());
        let (forward, left) = (Vector::new(c, s), Vector::new(-s, c));
        let vel = body.linvel();
        let m = model.mass;
        let inertia = m * ROBOT_SIZE * ROBOT_SIZE / 6.0;
        let half_base = model.wheel_base / 2.0;
        let push = m * (v_target - vel.dot(forward)) * drive_gain;
        let twist = inertia * (omega_target - body.angvel()) * drive_gain / half_base;
        let slide = -m * vel.dot(left) / 2.0;
        let limit = self.config.tyre_grip.max(0.0) * GRAVITY * m / 2.0 * h;
        let mut long = 0.0;
        let mut lateral = 0.0;
        let mut torque = 0.0;
        for (sign, wheel_long) in [(-1.0, push / 2.0 - twist / 2.0), (1.0, push / 2.0 + twist / 2.0)] {
            let norm = (wheel_long * wheel_long + slide * slide).sqrt();
            let scale = if norm > limit { limit / norm } else { 1.0 };
            long += wheel_long * scale;
            lateral += slide * scale;
            torque += sign * wheel_long * scale * half_base;
        }
        if long.is_finite() && lateral.is_finite() && torque.is_finite() {
            body.apply_impulse(forward * long + left * lateral, true);
            body.apply_torque_impulse(torque, true);
        }
    }

    /// Slows the ball by the constant rolling deceleration over `h` seconds, never reversing it.
    fn roll_ball(&mut self, h: f32) {
        let body = &mut self.world.bodies[self.ball];
        let vel = body.linvel();
        let speed = vel.length();
        let dv = (self.config.ball_rolling_decel.max(0.0) * h).min(speed);
        if speed > 0.0 && dv > 0.0 {
            body.set_linvel(vel * (1.0 - dv / speed), true);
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

/// Adds the static colliders: side walls, end walls beside the goal mouths (which also form the
/// goals' side walls), goal back walls and corner triangles. Their material is chosen so that
/// rapier's averaging with a robot's gives exactly `robot_wall_*` (exact while
/// `2 · robot_wall ≥ robot_robot`, else the wall's own value is clamped to 0).
fn build_walls(world: &mut PhysicsWorld, config: &PhysicsConfig) {
    let friction = (2.0 * config.robot_wall_friction - config.robot_robot_friction).max(0.0);
    let restitution = (2.0 * config.robot_wall_restitution - config.robot_robot_restitution).max(0.0);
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
        world.insert_collider(
            ColliderBuilder::cuboid(t / 2.0, mouth)
                .translation(back)
                .friction(friction)
                .restitution(config.goal_restitution.max(0.0))
                .restitution_combine_rule(CoefficientCombineRule::GeometricMean),
            None,
        );
    }
    for wall in walls {
        world.insert_collider(wall.friction(friction).restitution(restitution), None);
    }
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
            run(&mut p, only_robot_0(wheels(30.0, 30.0)), 30);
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
        run(&mut p, only_robot_0(wheels(30.0, 20.0)), 12);
        let r = robot(&p, 0);
        assert!(r.heading < -0.2 && r.pos.y < 0.0 && r.pos.x > 0.05, "{r:?}");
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
        assert!(b.vel.y < -0.4 && b.vel.y > -1.0, "rebound {:?}", b.vel);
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
            assert!(p.ball().vel.x < 0.0 && robot(&p, 0).pos.x > 0.2);
        }
    }

    #[test]
    fn ball_shot_into_the_goal_stays_in_the_goal_box() {
        for y in [0.0, 0.15, -0.17] {
            let mut p = field_with(Vec2::new(0.3, 0.3), 0.0);
            p.place_ball(Vec2::new(-0.4, y), Vec2::new(-2.0, 0.0));
            for _ in 0..180 {
                p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
                let b = p.ball().pos;
                if b.x < -HALF_LENGTH {
                    assert!(b.x >= -HALF_LENGTH - GOAL_DEPTH + BALL_RADIUS - 0.002, "{b:?}");
                    assert!(b.y.abs() <= GOAL_WIDTH / 2.0 - BALL_RADIUS + 0.002, "{b:?}");
                }
            }
            assert!(p.ball().pos.x < -HALF_LENGTH, "ended at {:?}", p.ball().pos);
        }
    }

    #[test]
    fn ball_kicked_at_one_metre_per_second_rolls_one_to_two_metres() {
        let mut p = field_with(Vec2::new(0.0, -0.4), 0.0);
        p.place_ball(Vec2::new(-0.5, 0.2), Vec2::new(1.0, 0.0));
        let mut distance = 0.0;
        for _ in 0..600 {
            let before = p.ball().pos;
            p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
            let b = p.ball();
            distance += (b.pos - before).norm();
            if b.pos.x > 0.5 {
                p.place_ball(b.pos - Vec2::new(1.0, 0.0), b.vel);
            }
        }
        assert!(p.ball().vel.norm() == 0.0, "still rolling {:?}", p.ball().vel);
        assert!((1.0..2.0).contains(&distance), "rolled {distance} m");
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
        run(&mut p, only_robot_0(wheels(20.0, 20.0)), 60);
        let b = p.ball();
        assert!(b.pos.x > 0.1 && b.vel.x > 0.2, "ball {b:?}");
        assert!(b.pos.x > robot(&p, 0).pos.x + HALF_ROBOT + BALL_RADIUS - 0.005);
    }

    #[test]
    fn robot_driven_into_a_stopped_robot_shoves_it() {
        for victim_heading in [0.0, PI / 2.0] {
            let mut p = field_with(Vec2::new(-0.3, 0.0), 0.0);
            p.place_robot(1, Vec2::new(0.0, 0.0), victim_heading);
            run(&mut p, only_robot_0(wheels(60.0, 60.0)), 45);
            let (pusher, victim) = (robot(&p, 0), robot(&p, 1));
            assert!(victim.pos.x > 0.05, "victim at {:?}", victim.pos);
            assert!(victim.vel.x < 0.75 * PhysicsConfig::default().robot.max_speed());
            assert!(victim.pos.x - pusher.pos.x > ROBOT_SIZE - 0.005);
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
