//! The targets the retraining issue (#15) sets a shipped model, and whether a set of results
//! meets them: against every fixed formation, a mean goal difference above zero by at least
//! [`STANDARD_ERRORS`] standard errors of the difference; against the ball-position coach, at
//! least [`BALL_COACH_WIN_LOSS`] wins per loss. An opponent of any other kind (a learned policy)
//! has no target.
//!
//! The standard error of the difference of two means of `n` matches each is
//! `√((s_team² + s_opponent²) / n)` ([`standard_error`]), from the standard deviations the tables
//! print, so the paper's rows are judged the same way as ours.

use std::fmt;

/// Wins per loss a model must reach against `ball-coach`.
pub const BALL_COACH_WIN_LOSS: f64 = 3.0;
/// Standard errors by which a mean goal difference must clear zero against a fixed formation.
pub const STANDARD_ERRORS: f64 = 2.0;

/// The standard error of the difference of two means of `matches` matches each, with standard
/// deviations `team_std` and `opp_std`; infinite with no matches.
pub fn standard_error(team_std: f64, opp_std: f64, matches: u32) -> f64 {
    if matches == 0 {
        return f64::INFINITY;
    }
    ((team_std * team_std + opp_std * opp_std) / f64::from(matches)).sqrt()
}

/// What a model must reach against one opponent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Mean goals for less mean goals against above this many standard errors (fixed formations).
    GoalDifferenceBeyond(f64),
    /// Wins per loss at least this (the ball-position coach).
    WinLossAtLeast(f64),
}

impl Target {
    /// The target against the opponent named `opponent` (a `coach eval --opponents` name).
    pub fn for_opponent(opponent: &str) -> Option<Target> {
        match opponent {
            "balanced" | "offensive" | "heavily-offensive" => Some(Target::GoalDifferenceBeyond(STANDARD_ERRORS)),
            _ if opponent.starts_with("formation:") => Some(Target::GoalDifferenceBeyond(STANDARD_ERRORS)),
            "ball-coach" => Some(Target::WinLossAtLeast(BALL_COACH_WIN_LOSS)),
            _ => None,
        }
    }

    /// Checks results: `goal_difference` is mean goals for less mean goals against,
    /// `standard_error` that of the difference, `won_lost` the matches won and lost where known.
    /// `None` when the results cannot tell (W/L unknown).
    pub fn check(self, goal_difference: f64, standard_error: f64, won_lost: Option<(u32, u32)>) -> Option<Verdict> {
        match self {
            Target::GoalDifferenceBeyond(k) => Some(Verdict {
                target: self,
                value: goal_difference,
                standard_error,
                met: goal_difference > k * standard_error,
            }),
            Target::WinLossAtLeast(min) => {
                let (wins, losses) = won_lost?;
                let ratio = match (wins, losses) {
                    (0, 0) => f64::NAN,
                    (_, 0) => f64::INFINITY,
                    _ => f64::from(wins) / f64::from(losses),
                };
                Some(Verdict { target: self, value: ratio, standard_error, met: wins > 0 && ratio >= min })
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
    /// The standard error of the goal difference.
    pub standard_error: f64,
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
    /// `goal difference +1.47 > 2 SE (0.30): met`, `W/L 1.33 < 3.00: **not met**`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let outcome = if self.met { "met" } else { "**not met**" };
        match self.target {
            Target::GoalDifferenceBeyond(k) => {
                let sign = if self.met { ">" } else { "≤" };
                write!(f, "goal difference {:+.2} {sign} {k} SE ({:.2}): {outcome}", self.value, self.standard_error)
            }
            Target::WinLossAtLeast(min) => {
                let sign = if self.met { "≥" } else { "<" };
                write!(f, "W/L {} {sign} {min:.2}: {outcome}", ratio_text(self.value))
            }
        }
    }
}

impl Verdict {
    /// The value and the outcome alone, for a summary table: `+1.47 (SE 0.30), met`,
    /// `W/L 1.33, **not met**`.
    pub fn short(&self) -> String {
        let outcome = if self.met { "met" } else { "**not met**" };
        match self.target {
            Target::GoalDifferenceBeyond(_) => format!("{:+.2} (SE {:.2}), {outcome}", self.value, self.standard_error),
            Target::WinLossAtLeast(_) => format!("W/L {}, {outcome}", ratio_text(self.value)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formations_need_two_standard_errors_and_ball_coach_three_wins_a_loss() {
        for name in ["balanced", "offensive", "heavily-offensive", "formation:DDA"] {
            assert_eq!(Target::for_opponent(name), Some(Target::GoalDifferenceBeyond(2.0)), "{name}");
        }
        assert_eq!(Target::for_opponent("ball-coach"), Some(Target::WinLossAtLeast(3.0)));
        assert_eq!(Target::for_opponent("onnx:models/ddqn.onnx"), None);
        let se = standard_error(1.2, 1.6, 30);
        assert!((se - (4.0f64 / 30.0).sqrt()).abs() < 1e-12);
        let gd = Target::GoalDifferenceBeyond(2.0);
        assert_eq!(gd.check(1.47, 0.3, None).unwrap().to_string(), "goal difference +1.47 > 2 SE (0.30): met");
        assert_eq!(gd.check(0.5, 0.3, None).unwrap().to_string(), "goal difference +0.50 ≤ 2 SE (0.30): **not met**");
        assert!(!gd.check(0.0, 0.0, Some((3, 3))).unwrap().met);
        assert_eq!(gd.check(-0.47, 0.25, None).unwrap().short(), "-0.47 (SE 0.25), **not met**");
        let wl = Target::WinLossAtLeast(3.0);
        assert_eq!(wl.check(3.0, 0.0, Some((21, 7))).unwrap().to_string(), "W/L 3.00 ≥ 3.00: met");
        assert_eq!(wl.check(3.0, 0.0, Some((16, 12))).unwrap().to_string(), "W/L 1.33 < 3.00: **not met**");
        assert_eq!(wl.check(1.0, 0.0, Some((4, 0))).unwrap().to_string(), "W/L ∞ ≥ 3.00: met");
        assert!(!wl.check(0.0, 0.0, Some((0, 0))).unwrap().met, "all draws is no win");
        assert_eq!(wl.check(0.0, 0.0, Some((0, 0))).unwrap().short(), "W/L —, **not met**");
        assert_eq!(wl.check(1.0, 0.0, None), None);
        assert_eq!(wl.check(3.0, 0.0, Some((21, 7))).unwrap().short(), "W/L 3.00, met");
    }
}
