//! The robots' drive: two wheel motors (velocity servos with a force limit, solved together)
//! and the casters' drag, applied as impulses before each physics step.

use coach_core::field::ROBOT_SIZE;
use rapier2d::prelude::Vector;

use super::Physics;

impl Physics {
    /// Applies robot `i`'s wheel and caster forces for one step of `h` seconds, as impulses. Each
    /// wheel's servo pulls its ground speed toward its command, within the motor's force and the
    /// tyre's friction ellipse, and cancels sideways sliding within the same ellipse; the casters
    /// then drag against forward motion without reversing it.
    pub(super) fn drive(&mut self, i: usize, h: f32, drive_gain: f32) {
        let c = &self.config;
        let model = c.robot;
        let body = &mut self.world.bodies[self.robots[i]];
        let (cos, sin) = (body.rotation().cos(), body.rotation().sin());
        let (forward, left) = (Vector::new(cos, sin), Vector::new(-sin, cos));
        let vel = body.linvel();
        let (v_forward, v_side, omega) = (vel.dot(forward), vel.dot(left), body.angvel());
        let m = model.mass;
        let body_inertia = m * ROBOT_SIZE * ROBOT_SIZE / 6.0;
        let inertia = body_inertia + c.wheel_spin_inertia.max(0.0);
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
            body.apply_torque_impulse(torque * body_inertia / inertia, true);
        }
    }
}

/// The forward impulses of the left and right wheels of a robot of mass `m` and moment of inertia
/// `inertia` with wheels `half_track` from its centre line, that change each wheel's ground speed
/// by `gaps` (m/s) while pushing `extra` (N·s, split evenly) against the casters, each within
/// `±bound`. Each wheel is its own motor, a velocity constraint with a force limit, as ODE's are:
/// when one saturates the other still holds its own speed, so a robot told to turn on one wheel
/// pivots on it from the start rather than lurching forward first.
pub(super) fn wheel_impulses(
    m: f32,
    inertia: f32,
    half_track: f32,
    gaps: [f32; 2],
    extra: f32,
    bound: f32,
) -> [f32; 2] {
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
pub(super) fn lag_gain(h: f32, tau: f32) -> f32 {
    if tau > 0.0 { 1.0 - (-h / tau).exp() } else { 1.0 }
}
