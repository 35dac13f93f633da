//! The command-line flags of simulated vision that `coach play` and `coach eval` share: objects
//! missing from frames ([`Dropout`]) and how long the teams' vision hold bridges them.
//!
//! Left at their defaults they describe the match every committed figure was measured on: no
//! object ever missing, coach-core's hold ([`HOLD_US`]), and [`VisionArgs::is_default`] is true.

use coach_core::vision_hold::HOLD_US;
use serde_json::{Value, json};

use crate::sim::dropout::Dropout;
use crate::sim::game::MatchConfig;

/// Simulated vision: dropout and the hold.
#[derive(Clone, Copy, Debug, PartialEq, clap::Args)]
pub struct VisionArgs {
    /// Fraction of frames each object (the ball, every robot) is missing from vision, in gaps, as
    /// a camera loses them (0: never; at most 0.9).
    #[arg(long, default_value_t = 0.0, value_name = "FRACTION")]
    pub vision_dropout: f32,
    /// Mean length of those gaps, frames (at least 1).
    #[arg(long, default_value_t = Dropout::OFF.mean_gap_frames, value_name = "FRAMES")]
    pub vision_gap_frames: f32,
    /// Longest gap the teams' vision hold bridges, ms (0: none). A recording replays with
    /// coach-core's hold, so --record takes only that one.
    #[arg(long, default_value_t = HOLD_US / 1000)]
    pub vision_hold_ms: u64,
}

impl Default for VisionArgs {
    fn default() -> Self {
        VisionArgs::DEFAULT
    }
}

impl VisionArgs {
    /// The default match's vision: nothing missing, coach-core's hold.
    pub const DEFAULT: VisionArgs = VisionArgs {
        vision_dropout: Dropout::OFF.fraction,
        vision_gap_frames: Dropout::OFF.mean_gap_frames,
        vision_hold_ms: HOLD_US / 1000,
    };

    /// The dropout the flags ask for, refused (with the reason) when it cannot be played.
    pub fn dropout(&self) -> Result<Dropout, String> {
        let dropout = Dropout { fraction: self.vision_dropout, mean_gap_frames: self.vision_gap_frames };
        dropout.check()?;
        Ok(dropout)
    }

    /// The hold in microseconds.
    pub fn hold_us(&self) -> u64 {
        self.vision_hold_ms.saturating_mul(1000)
    }

    /// Whether the flags describe the default match: nothing missing and coach-core's hold.
    pub fn is_default(&self) -> bool {
        Dropout { fraction: self.vision_dropout, mean_gap_frames: self.vision_gap_frames }.is_off()
            && self.hold_us() == HOLD_US
    }

    /// `config` with this dropout and hold, or the reason the dropout cannot be played.
    pub fn apply(&self, config: MatchConfig) -> Result<MatchConfig, String> {
        Ok(MatchConfig { vision_dropout: self.dropout()?, vision_hold_us: self.hold_us(), ..config })
    }

    /// What an evaluation records of the vision: `null` for the default match, else the dropout
    /// and the hold.
    pub fn facts_json(&self) -> Value {
        if self.is_default() {
            return Value::Null;
        }
        json!({
            "dropout_fraction": decimal(self.vision_dropout),
            "mean_gap_frames": decimal(self.vision_gap_frames),
            "hold_ms": self.vision_hold_ms,
        })
    }

    /// One line for tables and reports: empty for the default match.
    pub fn describe(&self) -> String {
        if self.is_default() {
            return String::new();
        }
        format!(
            "each object missing from vision in {:.1} % of frames (gaps of {} frames on average), held for {} ms",
            self.vision_dropout * 100.0,
            self.vision_gap_frames,
            self.vision_hold_ms
        )
    }
}

/// `x` as the decimal it was typed as (0.05, not 0.05000000074505806).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_the_default_match() {
        let args = VisionArgs::default();
        assert!(args.is_default());
        assert_eq!(args.apply(MatchConfig::default()), Ok(MatchConfig::default()));
        assert_eq!(args.facts_json(), Value::Null);
        assert_eq!(args.describe(), "");
    }

    #[test]
    fn dropout_or_another_hold_is_applied_and_recorded() {
        let args = VisionArgs { vision_dropout: 0.05, vision_gap_frames: 4.0, ..VisionArgs::default() };
        let config = args.apply(MatchConfig::default()).expect("a reachable dropout");
        assert_eq!(config.vision_dropout, Dropout { fraction: 0.05, mean_gap_frames: 4.0 });
        assert_eq!(config.vision_hold_us, HOLD_US);
        assert_eq!(args.facts_json()["dropout_fraction"], json!(0.05));
        assert_eq!(args.facts_json()["mean_gap_frames"], json!(4.0));
        assert!(args.describe().contains("5.0 %"), "{}", args.describe());
        let unheld = VisionArgs { vision_hold_ms: 0, ..VisionArgs::default() };
        assert!(!unheld.is_default());
        assert_eq!(unheld.apply(MatchConfig::default()).map(|c| c.vision_hold_us), Ok(0));
        assert_eq!(unheld.facts_json()["hold_ms"], json!(0));
    }

    #[test]
    fn an_unplayable_dropout_is_refused() {
        let args = VisionArgs { vision_dropout: 0.8, vision_gap_frames: 2.0, ..VisionArgs::default() };
        let refusal = args.apply(MatchConfig::default()).expect_err("0.8 cannot be reached in gaps of 2");
        assert!(refusal.contains("cannot be reached"), "{refusal}");
    }
}
