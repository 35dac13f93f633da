//! The ball's contact with the floor: sliding to rolling, rolling deceleration and the stop,
//! and the spin a bounce takes away.

use coach_core::field::Vec2;

use super::{Physics, from_rapier, to_rapier};

impl Physics {
    /// Advances the ball's contact with the floor by `h` seconds: sliding friction brings its
    /// velocity and its rolling speed together (a solid sphere: the velocity loses 2/7 of the
    /// slip, the spin gains 5/7), then a rolling ball slows by the constant deceleration and stops
    /// dead below the stop speed.
    pub(super) fn roll_ball(&mut self, h: f32) {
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
    pub(super) fn bounce_spin(&mut self, before: Vec2) {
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
}
