//! The ball-position coach as a policy: the formation follows where the ball is, as a LARC team's
//! hand-written coach does.
//!
//! With the ball in the team's own third it plays [`BallPolicy::DEFENSIVE`] (goalkeeper and two
//! defenders), in the middle third [`Formation::BALANCED`], in the opponent's third
//! [`Formation::OFFENSIVE`]. A boundary must be crossed by [`BallPolicy::hysteresis`] to leave
//! the formation in force, so a ball resting on a boundary does not make it flicker. It reads only
//! the observation (the newest frame's ball), so a strategy computer runs it exactly as the
//! simulator does, at the coach loop's decision interval.
//!
//! ```
//! use coach_core::ball_policy::BallPolicy;
//! use coach_core::formation::Formation;
//! use coach_core::observation::{OBS_DIM, FRAME_DIM, STACK_FRAMES};
//! use coach_core::policy::Policy;
//! let mut obs = [0.0; OBS_DIM];
//! obs[(STACK_FRAMES - 1) * FRAME_DIM] = 0.5; // the newest ball x, a fraction of 0.85 m
//! let mut coach = BallPolicy::default();
//! assert_eq!(coach.decide(&obs).unwrap().formation, Formation::OFFENSIVE);
//! ```

use crate::formation::{Formation, Role};
use crate::observation::{self, Observation};
use crate::policy::{Decision, Policy, PolicyError};

/// Picks the formation from the ball's x in the team frame (own goal at −x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BallPolicy {
    /// Ball x, metres, below which the team defends.
    pub defend_below: f32,
    /// Ball x, metres, above which the team attacks.
    pub attack_above: f32,
    /// How far past a boundary, metres, the ball must go to change formation.
    pub hysteresis: f32,
    current: Formation,
}

impl BallPolicy {
    /// The formation with the ball in the own third: goalkeeper and two defenders.
    pub const DEFENSIVE: Formation = Formation([Role::Goalkeeper, Role::Defender, Role::Defender]);

    /// A coach with thirds of the field (boundaries at ±0.25 m) as its zones and 5 cm of
    /// hysteresis, starting balanced.
    pub const fn new() -> BallPolicy {
        BallPolicy { defend_below: -0.25, attack_above: 0.25, hysteresis: 0.05, current: Formation::BALANCED }
    }

    /// The formation in force after the last decision.
    pub fn current(&self) -> Formation {
        self.current
    }

    /// The formation for a ball at `ball_x`, given the formation in force.
    pub fn choose(&self, ball_x: f32) -> Formation {
        let h = self.hysteresis;
        let (low, high) = match self.current {
            f if f == Self::DEFENSIVE => (self.defend_below + h, self.attack_above),
            f if f == Formation::OFFENSIVE => (self.defend_below, self.attack_above - h),
            _ => (self.defend_below - h, self.attack_above + h),
        };
        if ball_x < low {
            Self::DEFENSIVE
        } else if ball_x > high {
            Formation::OFFENSIVE
        } else {
            Formation::BALANCED
        }
    }
}

impl Default for BallPolicy {
    fn default() -> Self {
        BallPolicy::new()
    }
}

impl Policy for BallPolicy {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        let x = observation::newest_ball_position(obs).x;
        if !x.is_finite() {
            return Err(PolicyError::NotFinite);
        }
        self.current = self.choose(x);
        Ok(Decision::without_outputs(self.current))
    }

    fn reset(&mut self) {
        self.current = Formation::BALANCED;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observation::{FRAME_DIM, OBS_DIM, STACK_FRAMES};

    fn ball_at(x: f32) -> Observation {
        let mut obs = [0.0; OBS_DIM];
        // Older frames elsewhere, to show only the newest counts.
        obs[0] = -1.0;
        obs[(STACK_FRAMES - 1) * FRAME_DIM] = x / 0.85;
        obs
    }

    #[test]
    fn it_follows_the_ball_with_hysteresis() {
        let mut coach = BallPolicy::new();
        let mut at = |x: f32| coach.decide(&ball_at(x)).unwrap().formation;
        assert_eq!(at(0.0), Formation::BALANCED);
        assert_eq!(at(0.28), Formation::BALANCED, "inside the hysteresis band");
        assert_eq!(at(0.31), Formation::OFFENSIVE);
        assert_eq!(at(0.22), Formation::OFFENSIVE, "holds until the ball is clearly back");
        assert_eq!(at(0.19), Formation::BALANCED);
        assert_eq!(at(-0.5), BallPolicy::DEFENSIVE);
        assert_eq!(at(-0.22), BallPolicy::DEFENSIVE);
        assert_eq!(at(-0.1), Formation::BALANCED);
    }

    #[test]
    fn reset_goes_back_to_balanced() {
        let mut coach = BallPolicy::new();
        coach.decide(&ball_at(0.6)).unwrap();
        assert_eq!(coach.current(), Formation::OFFENSIVE);
        coach.reset();
        assert_eq!(coach.current(), Formation::BALANCED);
        assert_eq!(coach.decide(&ball_at(0.28)).unwrap().formation, Formation::BALANCED);
    }

    #[test]
    fn a_nan_ball_is_a_policy_error_and_changes_nothing() {
        let mut coach = BallPolicy::new();
        coach.decide(&ball_at(0.6)).unwrap();
        assert_eq!(coach.decide(&ball_at(f32::NAN)), Err(PolicyError::NotFinite));
        assert_eq!(coach.current(), Formation::OFFENSIVE);
    }
}
