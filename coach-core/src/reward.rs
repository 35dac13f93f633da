//! The coach's reward: the ball-potential gradient that shapes it, and the event terms that
//! matter (goals and penalties).
//!
//! The ball potential (Bassani et al., used by Coach-RL) is
//! `bp = ((d(g_own, b) − d(g_opp, b)) / d(g_own, g_opp) − 1) / 2`: −1 with the ball on the own goal,
//! 0 on the opponent's. Its shaped reward is its rate of change, `(bp_t − bp_{t−dt}) / dt`, scaled
//! and clipped as the paper's code does per frame (`0.08 · clip(4 · Δbp/dt, −1, 1)` in those units).
//! Event terms are per event: +100 for a goal scored, −100 for a goal conceded, −35 for each
//! penalty committed: the paper's values. [`RewardWeights::default`] holds them, plus one term the
//! paper does not have: −10 for each attack fault (a goal kick given away), after the paper's code,
//! which charges −10 a frame for it. A last term, off by default, charges each robot whose role a
//! decision changes ([`role_change_reward`]): a switch such as AAG → GAA sends the keeper up the
//! field and another robot back to an empty goal, a cost the goals show only seconds later.
//!
//! ```
//! use coach_core::field::Vec2;
//! use coach_core::reward::{self, FrameEvents, RewardWeights};
//! let w = RewardWeights::default();
//! let forward = reward::frame_reward(&w, Vec2::new(0.0, 0.0), Vec2::new(0.01, 0.0), 1.0 / 60.0, FrameEvents::NONE);
//! assert!(forward.potential > 0.0);
//! let goal = FrameEvents { goals_scored: 1, ..FrameEvents::NONE };
//! assert_eq!(reward::frame_reward(&w, Vec2::zeros(), Vec2::zeros(), 1.0 / 60.0, goal).total(), 100.0);
//! ```

use serde::{Deserialize, Serialize};

use crate::field::{FIELD_LENGTH, Goal, Vec2, distance_to_goal};
use crate::formation::Formation;

/// Weights of the reward terms. Defaults are the paper's, plus the attack-fault term of its code.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights {
    /// Weight of the clipped ball-potential gradient, per frame.
    pub potential: f32,
    /// Gain on the potential's rate of change (per second) before clipping.
    pub potential_gain: f32,
    /// The gained rate is clipped to ±this.
    pub potential_clip: f32,
    /// Reward for each goal scored.
    pub goal_scored: f32,
    /// Reward for each goal conceded (negative).
    pub goal_conceded: f32,
    /// Reward for each penalty committed (negative).
    pub penalty_committed: f32,
    /// Reward for each attack fault committed (a goal kick for the opponent; negative).
    pub attack_fault: f32,
    /// Reward for each robot whose role a decision changes (negative; 0, the paper's, by default).
    #[serde(default)]
    pub role_change: f32,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            potential: 0.08,
            potential_gain: 4.0,
            potential_clip: 1.0,
            goal_scored: 100.0,
            goal_conceded: -100.0,
            penalty_committed: -35.0,
            attack_fault: -10.0,
            role_change: 0.0,
        }
    }
}

/// What happened to the judged team in one frame, as the referee called it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct FrameEvents {
    /// Goals the team scored.
    pub goals_scored: u8,
    /// Goals the team conceded.
    pub goals_conceded: u8,
    /// Penalties called against the team.
    pub penalties_committed: u8,
    /// Attack faults called against the team.
    pub attack_faults: u8,
}

impl FrameEvents {
    /// Nothing happened.
    pub const NONE: FrameEvents =
        FrameEvents { goals_scored: 0, goals_conceded: 0, penalties_committed: 0, attack_faults: 0 };
}

/// The reward of one frame, term by term (for logging).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RewardTerms {
    /// The shaped ball-potential term.
    pub potential: f32,
    /// Goals scored and conceded.
    pub goals: f32,
    /// Penalties committed.
    pub penalties: f32,
    /// Attack faults committed.
    pub faults: f32,
    /// Robots whose role a decision changed.
    #[serde(default)]
    pub role_changes: f32,
}

impl RewardTerms {
    /// The sum of the terms.
    pub fn total(&self) -> f32 {
        self.potential + self.goals + self.penalties + self.faults + self.role_changes
    }

    /// Term-by-term sum (to add up the frames between two decisions).
    pub fn add(&mut self, other: &RewardTerms) {
        self.potential += other.potential;
        self.goals += other.goals;
        self.penalties += other.penalties;
        self.faults += other.faults;
        self.role_changes += other.role_changes;
    }
}

/// The ball potential of a ball at `ball` (team frame): −1 on the own goal, 0 on the opponent's.
pub fn ball_potential(ball: Vec2) -> f32 {
    let to_own = distance_to_goal(ball, Goal::Own);
    let to_opponent = distance_to_goal(ball, Goal::Opponent);
    ((to_own - to_opponent) / FIELD_LENGTH - 1.0) / 2.0
}

/// The shaped potential term for the ball moving from `before` to `after` in `dt` seconds.
/// A non-positive or non-finite `dt` gives 0.
pub fn potential_term(weights: &RewardWeights, before: Vec2, after: Vec2, dt: f32) -> f32 {
    if !(dt > 0.0 && dt.is_finite()) {
        return 0.0;
    }
    let rate = (ball_potential(after) - ball_potential(before)) / dt;
    let clip = libm::fabsf(weights.potential_clip);
    let shaped = (weights.potential_gain * rate).clamp(-clip, clip);
    if shaped.is_finite() { weights.potential * shaped } else { 0.0 }
}

/// The reward of one frame: the ball moved from `before` to `after` (team frame) in `dt`
/// seconds, and `events` were called.
pub fn frame_reward(weights: &RewardWeights, before: Vec2, after: Vec2, dt: f32, events: FrameEvents) -> RewardTerms {
    RewardTerms {
        potential: potential_term(weights, before, after, dt),
        goals: weights.goal_scored * f32::from(events.goals_scored)
            + weights.goal_conceded * f32::from(events.goals_conceded),
        penalties: weights.penalty_committed * f32::from(events.penalties_committed),
        faults: weights.attack_fault * f32::from(events.attack_faults),
        role_changes: 0.0,
    }
}

/// The reward of a decision that replaces formation `before` by `after`: the role-change weight
/// for each robot whose role differs.
pub fn role_change_reward(weights: &RewardWeights, before: Formation, after: Formation) -> RewardTerms {
    let changed = before.0.iter().zip(after.0.iter()).filter(|(a, b)| a != b).count();
    RewardTerms { role_changes: weights.role_change * changed as f32, ..RewardTerms::default() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_role_change_costs_its_weight_for_each_robot_that_changes() {
        let w = RewardWeights { role_change: -0.01, ..RewardWeights::default() };
        let swap = role_change_reward(&w, "AAG".parse().unwrap(), "GAA".parse().unwrap());
        assert!((swap.role_changes + 0.02).abs() < 1e-7 && (swap.total() + 0.02).abs() < 1e-7, "{swap:?}");
        assert_eq!(role_change_reward(&w, Formation::BALANCED, Formation::BALANCED).total(), 0.0);
        let all = role_change_reward(&w, "GGG".parse().unwrap(), "AAA".parse().unwrap());
        assert!((all.role_changes + 0.03).abs() < 1e-7);
        assert_eq!(
            role_change_reward(&RewardWeights::default(), "GGG".parse().unwrap(), "AAA".parse().unwrap()).total(),
            0.0,
            "off by default"
        );
    }
    use proptest::prelude::*;

    const DT: f32 = 1.0 / 60.0;

    #[test]
    fn the_potential_runs_from_own_goal_to_opponent_goal() {
        assert!((ball_potential(Goal::Own.center()) + 1.0).abs() < 1e-6);
        assert!(ball_potential(Goal::Opponent.center()).abs() < 1e-6);
        assert!((ball_potential(Vec2::zeros()) + 0.5).abs() < 1e-6);
    }

    #[test]
    fn moving_the_ball_forward_is_rewarded_and_back_is_punished() {
        let w = RewardWeights::default();
        let fwd = potential_term(&w, Vec2::new(0.0, 0.1), Vec2::new(0.005, 0.1), DT);
        let back = potential_term(&w, Vec2::new(0.0, 0.1), Vec2::new(-0.005, 0.1), DT);
        assert!(fwd > 0.0 && back < 0.0);
        assert!((fwd + back).abs() < 1e-3);
    }

    #[test]
    fn a_fast_ball_is_clipped_to_the_weight() {
        let w = RewardWeights::default();
        let kick = potential_term(&w, Vec2::zeros(), Vec2::new(0.2, 0.0), DT);
        assert!((kick - w.potential).abs() < 1e-6);
    }

    #[test]
    fn events_are_weighted_per_event() {
        let w = RewardWeights::default();
        let e = FrameEvents { goals_scored: 1, goals_conceded: 1, penalties_committed: 2, attack_faults: 0 };
        let r = frame_reward(&w, Vec2::zeros(), Vec2::zeros(), DT, e);
        assert_eq!(r.goals, 0.0);
        assert_eq!(r.penalties, -70.0);
        assert_eq!(r.total(), -70.0);
        let mut sum = RewardTerms::default();
        sum.add(&r);
        sum.add(&r);
        assert_eq!(sum.total(), -140.0);
    }

    #[test]
    fn a_bad_time_step_gives_no_shaping() {
        let w = RewardWeights::default();
        assert_eq!(potential_term(&w, Vec2::zeros(), Vec2::new(0.1, 0.0), 0.0), 0.0);
        assert_eq!(potential_term(&w, Vec2::zeros(), Vec2::new(0.1, 0.0), f32::NAN), 0.0);
    }

    proptest! {
        #[test]
        fn the_shaping_term_is_bounded(ax in -0.9f32..0.9, ay in -0.7f32..0.7, bx in -0.9f32..0.9, by in -0.7f32..0.7) {
            let w = RewardWeights::default();
            let r = potential_term(&w, Vec2::new(ax, ay), Vec2::new(bx, by), DT);
            prop_assert!(r.abs() <= w.potential + 1e-6);
        }
    }
}
