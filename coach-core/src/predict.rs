//! Where a rolling ball goes: its path with a constant rolling deceleration and bounces off the
//! side walls, as the league's simulator rolls it, and where that path crosses a line of constant
//! x. The goalkeeper meets the ball there.
//!
//! The path is stepped a fixed number of times (no allocation, bounded work), so a ball that
//! takes longer than the horizon to arrive counts as not arriving.
//!
//! ```
//! use coach_core::field::Vec2;
//! use coach_core::predict::{BallModel, crossing};
//! let model = BallModel::default();
//! let c = crossing(&model, Vec2::new(0.0, 0.0), Vec2::new(-1.0, -0.2), -0.70).unwrap();
//! assert!((c.pos.y - -0.14).abs() < 0.01 && c.time > 0.7);
//! assert!(crossing(&model, Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), -0.70).is_none());
//! ```

use serde::{Deserialize, Serialize};

use crate::field::{BALL_RADIUS, HALF_WIDTH, Vec2};

/// How the ball rolls, for prediction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BallModel {
    /// Rolling deceleration, m/s² (FIRASim: 0.0756).
    pub decel: f32,
    /// Share of its speed across a wall the ball keeps bouncing off it (FIRASim: 0.5).
    pub wall_restitution: f32,
    /// Prediction step, s.
    pub step: f32,
    /// Steps predicted at most.
    pub steps: u16,
}

impl Default for BallModel {
    fn default() -> Self {
        BallModel { decel: 0.0756, wall_restitution: 0.5, step: 1.0 / 30.0, steps: 90 }
    }
}

/// Where and when the ball crosses a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The crossing point.
    pub pos: Vec2,
    /// Seconds from now.
    pub time: f32,
    /// The ball's speed there, m/s.
    pub speed: f32,
}

/// Where the ball at `pos` moving at `vel` first crosses the line x = `line_x`, moving toward
/// it, within the model's horizon; `None` if it stops, turns away, or takes longer. Non-finite
/// inputs give `None`.
pub fn crossing(model: &BallModel, pos: Vec2, vel: Vec2, line_x: f32) -> Option<Crossing> {
    if !(pos.x.is_finite() && pos.y.is_finite() && vel.x.is_finite() && vel.y.is_finite() && line_x.is_finite()) {
        return None;
    }
    let side = if pos.x > line_x { -1.0 } else { 1.0 };
    let wall = HALF_WIDTH - BALL_RADIUS;
    let (mut p, mut v) = (pos, vel);
    let h = model.step.max(1e-3);
    for k in 0..model.steps {
        let speed = v.norm();
        if speed < 1e-3 || v.x * side <= 0.0 {
            return None;
        }
        let next = p + v * h;
        if (next.x - line_x) * side >= 0.0 {
            let w = ((line_x - p.x) / (next.x - p.x)).clamp(0.0, 1.0);
            let at = p + (next - p) * w;
            return Some(Crossing { pos: at, time: (f32::from(k) + w) * h, speed });
        }
        p = next;
        if libm::fabsf(p.y) > wall {
            p.y = p.y.signum() * (2.0 * wall - libm::fabsf(p.y));
            v.y = -v.y * model.wall_restitution;
        }
        let slowed = (speed - model.decel * h).max(0.0);
        v *= slowed / speed;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_shot_crosses_where_a_ruler_says() {
        let c = crossing(&BallModel::default(), Vec2::new(0.2, 0.1), Vec2::new(-0.9, 0.0), -0.7).unwrap();
        assert!((c.pos.x + 0.7).abs() < 1e-5 && (c.pos.y - 0.1).abs() < 1e-5);
        assert!((c.time - 1.0).abs() < 0.06, "0.9 m at ≈ 0.9 m/s: {}", c.time);
    }

    #[test]
    fn a_bank_shot_comes_off_the_side_wall() {
        let c = crossing(&BallModel::default(), Vec2::new(0.0, 0.4), Vec2::new(-1.0, 1.0), -0.7).unwrap();
        // Straight on it would cross at y = 1.1, off the field; off the wall at half the speed
        // across, it comes back to about 0.39.
        assert!((c.pos.y - 0.39).abs() < 0.03, "{c:?}");
    }

    #[test]
    fn a_slow_ball_stops_short() {
        assert!(crossing(&BallModel::default(), Vec2::new(0.5, 0.0), Vec2::new(-0.1, 0.0), -0.7).is_none());
        assert!(
            crossing(&BallModel::default(), Vec2::new(0.5, 0.0), Vec2::new(-0.4, 0.0), -0.7).is_none(),
            "0.4 m/s rolls 1.06 m, short of the line 1.2 m away"
        );
        let far = crossing(&BallModel::default(), Vec2::new(0.5, 0.0), Vec2::new(-0.6, 0.0), -0.7).unwrap();
        assert!((far.speed - 0.42).abs() < 0.03, "arrives at about 0.42 m/s: {far:?}");
    }

    #[test]
    fn nonsense_in_gives_nothing() {
        let m = BallModel::default();
        assert!(crossing(&m, Vec2::new(f32::NAN, 0.0), Vec2::new(-1.0, 0.0), -0.7).is_none());
        assert!(crossing(&m, Vec2::zeros(), Vec2::new(-1.0, f32::INFINITY), -0.7).is_none());
    }
}
