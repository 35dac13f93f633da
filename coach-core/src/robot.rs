//! The differential-drive robot model: its constants in one place, and the map between body
//! speeds (v, ω) and wheel speeds.
//!
//! Defaults follow FIRASim's robot (wheel radius 0.02 m, wheel speeds in rad/s, both positive =
//! forward, right faster than left turns counter-clockwise), so skills tuned in our simulator drive
//! FIRASim's robots, and real ones, the same way. Teams whose robots differ change the model, not
//! the skills.
//!
//! ```
//! use coach_core::robot::{RobotModel, WheelSpeeds};
//! let m = RobotModel::FIRASIM;
//! let w = m.wheels_from_body(0.5, 0.0);
//! assert_eq!(w.left, w.right);
//! let (v, omega) = m.body_from_wheels(w);
//! assert!((v - 0.5).abs() < 1e-6 && omega.abs() < 1e-6);
//! ```

use serde::{Deserialize, Serialize};

/// Wheel angular speeds of one robot, rad/s. Positive turns the wheel forward.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// Left wheel, rad/s.
    pub left: f32,
    /// Right wheel, rad/s.
    pub right: f32,
}

impl WheelSpeeds {
    /// Both wheels stopped.
    pub const STOP: WheelSpeeds = WheelSpeeds { left: 0.0, right: 0.0 };

    /// Both wheel speeds, with anything not finite replaced by 0 (stopped).
    pub fn sanitized(self) -> WheelSpeeds {
        let fix = |w: f32| if w.is_finite() { w } else { 0.0 };
        WheelSpeeds { left: fix(self.left), right: fix(self.right) }
    }
}

/// The physical constants of one kind of robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotModel {
    /// Wheel radius, metres.
    pub wheel_radius: f32,
    /// Effective distance between the two wheels, metres: the one that gives the measured turn
    /// rate for a wheel-speed difference (FIRASim's wheels sit 0.08 m apart and turn it as 0.085).
    pub wheel_base: f32,
    /// Largest wheel speed the coach commands, rad/s (commands are saturated to it).
    pub max_wheel_speed: f32,
    /// Wheel angular acceleration the robot reaches from rest driving straight, rad/s² (its
    /// linear acceleration over the wheel radius; FIRASim's robot: about 1.2 m/s²).
    pub max_wheel_accel: f32,
    /// Mass of the robot, kilograms.
    pub mass: f32,
}

impl RobotModel {
    /// FIRASim's robot: 0.02 m wheels, a 0.075 m cube of 2.4 kg (a 2 kg body and two 0.2 kg
    /// wheels); commanded up to 60 rad/s ≈ 1.2 m/s.
    pub const FIRASIM: RobotModel =
        RobotModel { wheel_radius: 0.02, wheel_base: 0.085, max_wheel_speed: 60.0, max_wheel_accel: 61.0, mass: 2.4 };

    /// Top linear speed, m/s.
    pub fn max_speed(&self) -> f32 {
        self.max_wheel_speed * self.wheel_radius
    }

    /// Wheel speeds for a forward speed `v` (m/s) and a turn rate `omega` (rad/s,
    /// counter-clockwise), saturated so that the turn is kept and the speed gives way.
    pub fn wheels_from_body(&self, v: f32, omega: f32) -> WheelSpeeds {
        let r = self.wheel_radius;
        let half = self.wheel_base / 2.0;
        let raw = WheelSpeeds { left: (v - omega * half) / r, right: (v + omega * half) / r };
        self.saturate(raw)
    }

    /// Forward speed (m/s) and turn rate (rad/s) produced by the given wheel speeds.
    pub fn body_from_wheels(&self, w: WheelSpeeds) -> (f32, f32) {
        let r = self.wheel_radius;
        ((w.left + w.right) * r / 2.0, (w.right - w.left) * r / self.wheel_base)
    }

    /// Scales both wheels down together so that neither exceeds `max_wheel_speed`, which keeps
    /// the curvature of the path; non-finite speeds become 0.
    pub fn saturate(&self, w: WheelSpeeds) -> WheelSpeeds {
        let w = w.sanitized();
        let biggest = libm::fmaxf(libm::fabsf(w.left), libm::fabsf(w.right));
        if biggest <= self.max_wheel_speed || biggest == 0.0 {
            return w;
        }
        let k = self.max_wheel_speed / biggest;
        WheelSpeeds { left: w.left * k, right: w.right * k }
    }
}

impl Default for RobotModel {
    fn default() -> Self {
        RobotModel::FIRASIM
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn turning_left_spins_the_right_wheel_faster() {
        let w = RobotModel::FIRASIM.wheels_from_body(0.0, 2.0);
        assert!(w.right > 0.0 && w.left < 0.0);
    }

    #[test]
    fn saturation_keeps_the_curvature() {
        let m = RobotModel::FIRASIM;
        let w = m.saturate(WheelSpeeds { left: 120.0, right: 60.0 });
        assert_eq!(w, WheelSpeeds { left: 60.0, right: 30.0 });
        assert_eq!(m.saturate(WheelSpeeds { left: f32::NAN, right: 1.0 }), WheelSpeeds { left: 0.0, right: 1.0 });
    }

    proptest! {
        #[test]
        fn commands_never_exceed_the_motors(v in -10.0f32..10.0, omega in -100.0f32..100.0) {
            let m = RobotModel::FIRASIM;
            let w = m.wheels_from_body(v, omega);
            prop_assert!(w.left.abs() <= m.max_wheel_speed + 1e-3 && w.right.abs() <= m.max_wheel_speed + 1e-3);
        }
    }
}
