//! The targets issue #7 sets a shipped model, and whether a set of results meets them: a mean
//! goal difference above zero against every fixed formation, and at least [`BALL_COACH_WIN_LOSS`]
//! wins per loss against the ball-position coach. An opponent of any other kind (a learned
//! policy) has no target.

use std::fmt;

/// Wins per loss a model must reach against `ball-coach`.
pub const BALL_COACH_WIN_LOSS: f64 = 2.0;

/// What a model must reach against one opponent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Mean goals for less mean goals against above zero (fixed formations).
    PositiveGoalDifference,
    /// Wins per loss at least this (the ball-position coach).
    WinLossAtLeast(f64),
}

impl Target {
    /// The target against the opponent named `opponent` (a `coach eval --opponents` name).
    pub fn for_opponent(opponent: &str) -> Option<Target> {
        match opponent {
            "balanced" | "offensive" | "heavily-offensive" => Some(Target::PositiveGoalDifference),
            _ if opponent.starts_with("formation:") => Some(Target::PositiveGoalDifference),
            "ball-coach" => Some(Target::WinLossAtLeast(BALL_COACH_WIN_LOSS)),
            _ => None,
        }
    }

    /// Checks results: `goal_difference` is mean goals for less mean goals against, `won_lost`
    /// the matches won and lost where known. `None` when the results cannot tell (W/L unknown).
    pub fn check(self, goal_difference: f64, won_lost: Option<(u32, u32)>) -> Option<Verdict> {
        match self {
            Target::PositiveGoalDifference => {
                Some(Verdict { target: self, value: goal_difference, met: goal_difference > 0.0 })
            }
            Target::WinLossAtLeast(min) => {
                let (wins, losses) = won_lost?;
                let ratio = match (wins, losses) {
                    (0, 0) => f64::NAN,
                    (_, 0) => f64::INFINITY,
                    _ => f64::from(wins) / f64::from(losses),
                };
                Some(Verdict { target: self, value: ratio, met: wins > 0 && ratio >= min })
            }
        }
    }
}

/// A target checked against results.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Verdict {
    /// The target.
    pub target: Target,
    /// The goal difference or the win/loss ratio (infinite when nothing was lost, NaN when
    /// nothing was won or lost).
    pub value: f64,
    /// Whether the target is met.
    pub met: bool,
}

/// A win/loss ratio as text: two decimals, `∞` for no loss, `—` for no win and no loss.
fn ratio_text(ratio: f64) -> String {
    if ratio.is_nan() {
        "—".to_string()
    } else if ratio.is_infinite() {
        "∞".to_string()
    } else {
        format!("{ratio:.2}")
    }
}

impl fmt::Display for Verdict {
    /// `goal difference +1.47 > 0: met`, `W/L 1.33 < 2.00: **not met**`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let outcome = if self.met { "met" } else { "**not met**" };
        match self.target {
            Target::PositiveGoalDifference => {
                let sign = if self.met { ">" } else { "≤" };
                write!(f, "goal difference {:+.2} {sign} 0: {outcome}", self.value)
            }
            Target::WinLossAtLeast(min) => {
                let sign = if self.met { "≥" } else { "<" };
                write!(f, "W/L {} {sign} {min:.2}: {outcome}", ratio_text(self.value))
            }
        }
    }
}

impl Verdict {
    /// The value and the outcome alone, for a summary table: `+1.47, met`, `W/L 1.33, **not met**`.
    pub fn short(&self) -> String {
        let outcome = if self.met { "met" } else { "**not met**" };
        match self.target {
            Target::PositiveGoalDifference => format!("{:+.2}, {outcome}", self.value),
            Target::WinLossAtLeast(_) => format!("W/L {}, {outcome}", ratio_text(self.value)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formations_need_a_positive_goal_difference_and_ball_coach_two_wins_a_loss() {
        for name in ["balanced", "offensive", "heavily-offensive", "formation:DDA"] {
            assert_eq!(Target::for_opponent(name), Some(Target::PositiveGoalDifference), "{name}");
        }
        assert_eq!(Target::for_opponent("ball-coach"), Some(Target::WinLossAtLeast(2.0)));
        assert_eq!(Target::for_opponent("onnx:models/ddqn.onnx"), None);
        let gd = Target::PositiveGoalDifference;
        assert_eq!(gd.check(1.47, None).unwrap().to_string(), "goal difference +1.47 > 0: met");
        assert_eq!(gd.check(-0.47, None).unwrap().to_string(), "goal difference -0.47 ≤ 0: **not met**");
        assert!(!gd.check(0.0, Some((3, 3))).unwrap().met);
        let wl = Target::WinLossAtLeast(2.0);
        assert_eq!(wl.check(3.0, Some((21, 7))).unwrap().to_string(), "W/L 3.00 ≥ 2.00: met");
        assert_eq!(wl.check(3.0, Some((16, 12))).unwrap().to_string(), "W/L 1.33 < 2.00: **not met**");
        assert_eq!(wl.check(1.0, Some((4, 0))).unwrap().to_string(), "W/L ∞ ≥ 2.00: met");
        assert!(!wl.check(0.0, Some((0, 0))).unwrap().met, "all draws is no win");
        assert_eq!(wl.check(0.0, Some((0, 0))).unwrap().short(), "W/L —, **not met**");
        assert_eq!(wl.check(1.0, None), None);
        assert_eq!(gd.check(-0.47, None).unwrap().short(), "-0.47, **not met**");
        assert_eq!(wl.check(3.0, Some((21, 7))).unwrap().short(), "W/L 3.00, met");
    }
}
