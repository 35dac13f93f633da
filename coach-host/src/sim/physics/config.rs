//! [`PhysicsConfig`]: every physical constant of the simulation, FIRASim's by default.

use coach_core::robot::RobotModel;
use serde::{Deserialize, Serialize};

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
    /// Yaw inertia of the wheels' spin and of their mass out at the robot's sides, kg·m²: it
    /// joins the body's (a cube's, 0.00225 for 2.4 kg) in every change of turn rate the motors
    /// make, and contacts do not meet it (as they do not meet
    /// [`wheel_spin_mass`](Self::wheel_spin_mass)). Fitted to FIRASim's robot, which told to
    /// spin from rest gains 2.54 rad/s a 16 ms step whatever its wheel speeds (its motors' force
    /// limit over 0.00294 kg·m² in all).
    pub wheel_spin_inertia: f32,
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
            wheel_spin_inertia: 0.00069,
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
