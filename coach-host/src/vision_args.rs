//! The command-line flags of simulated vision: objects missing from frames ([`DropoutArgs`],
//! shared by `coach play`, `coach eval` and `coach sim-server`) and, for the commands whose teams
//! play in-process, how late frames reach the teams, how far the teams lead them to make up for
//! it, and how long the teams' vision hold bridges a gap ([`VisionArgs`]).
//!
//! Left at their defaults they describe the match every committed figure was measured on: no
//! object ever missing, no latency, no lead, coach-core's hold ([`HOLD_US`]), and
//! [`VisionArgs::is_default`] is true. A fraction outside 0..=0.9, a gap under one frame or a
//! latency over [`MAX_LATENCY_FRAMES`] is refused by the parser (exit code 2); a fraction gaps of
//! that length cannot reach, by [`DropoutArgs::dropout`].

use coach_core::vision_hold::HOLD_US;
use serde_json::{Value, json};

use crate::sim::dropout::Dropout;
use crate::sim::game::MatchConfig;
use crate::sim::latency::MAX_LATENCY_FRAMES;
use crate::sim::referee::RefereeConfig;

/// Objects missing from simulated vision, in gaps.
#[derive(Clone, Copy, Debug, PartialEq, clap::Args)]
pub struct DropoutArgs {
    /// Fraction of frames each object (the ball, every robot) is missing from vision, in gaps, as
    /// a camera loses them (0: never; at most 0.9).
    #[arg(long, default_value_t = 0.0, value_name = "FRACTION", value_parser = fraction)]
    pub vision_dropout: f32,
    /// Mean length of those gaps, frames (at least 1).
    #[arg(long, default_value_t = Dropout::OFF.mean_gap_frames, value_name = "FRAMES", value_parser = gap_frames)]
    pub vision_gap_frames: f32,
}

impl DropoutArgs {
    /// No object ever missing.
    pub const OFF: DropoutArgs =
        DropoutArgs { vision_dropout: Dropout::OFF.fraction, vision_gap_frames: Dropout::OFF.mean_gap_frames };

    /// The dropout the flags ask for, refused (with the reason) when it cannot be played.
    pub fn dropout(&self) -> Result<Dropout, String> {
        let dropout = self.unchecked();
        dropout.check()?;
        Ok(dropout)
    }

    /// Whether no object is ever missing.
    pub fn is_off(&self) -> bool {
        self.unchecked().is_off()
    }

    fn unchecked(&self) -> Dropout {
        Dropout { fraction: self.vision_dropout, mean_gap_frames: self.vision_gap_frames }
    }
}

/// Simulated vision for teams that play in-process: dropout, latency and the teams' hold.
#[derive(Clone, Copy, Debug, PartialEq, clap::Args)]
pub struct VisionArgs {
    /// Objects missing from vision.
    #[command(flatten)]
    pub gaps: DropoutArgs,
    /// Frames between the camera taking a frame and the teams receiving it (0: none; a frame is
    /// 1/60 s; at most 60).
    #[arg(long, default_value_t = 0, value_name = "FRAMES", value_parser = latency_frames)]
    pub vision_latency_frames: u32,
    /// How far both teams carry each frame's world forward before acting on it, ms, to make up for
    /// the latency (0: none; at most 200).
    #[arg(long, default_value_t = 0, value_name = "MS", value_parser = lead_ms)]
    pub vision_lead_ms: u64,
    /// Longest gap the teams' vision hold bridges, ms (0: none; default coach-core's, as `coach
    /// run`).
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
        gaps: DropoutArgs::OFF,
        vision_latency_frames: 0,
        vision_lead_ms: 0,
        vision_hold_ms: HOLD_US / 1000,
    };

    /// The hold in microseconds.
    pub fn hold_us(&self) -> u64 {
        self.vision_hold_ms.saturating_mul(1000)
    }

    /// Whether the flags describe the default match: nothing missing, no latency, no lead and
    /// coach-core's hold.
    pub fn is_default(&self) -> bool {
        self.gaps.is_off() && self.vision_latency_frames == 0 && self.vision_lead_ms == 0 && self.hold_us() == HOLD_US
    }

    /// `config` with this dropout, latency, lead and hold, or the reason the dropout cannot be played.
    pub fn apply(&self, config: MatchConfig) -> Result<MatchConfig, String> {
        Ok(MatchConfig {
            vision_dropout: self.gaps.dropout()?,
            vision_latency_frames: self.vision_latency_frames,
            vision_lead_us: [self.vision_lead_ms.saturating_mul(1000); 2],
            vision_hold_us: self.hold_us(),
            ..config
        })
    }

    /// What an evaluation records of the vision: `null` for the default match, else the dropout,
    /// the latency, the lead and the hold.
    pub fn facts_json(&self) -> Value {
        if self.is_default() {
            return Value::Null;
        }
        json!({
            "dropout_fraction": decimal(self.gaps.vision_dropout),
            "mean_gap_frames": decimal(self.gaps.vision_gap_frames),
            "latency_frames": self.vision_latency_frames,
            "lead_ms": self.vision_lead_ms,
            "hold_ms": self.vision_hold_ms,
        })
    }

    /// Adds [`VisionArgs::facts_json`] to `doc` as its `"vision"` field, unless this is the
    /// default match (whose records stay as they always were).
    pub fn record_in(&self, doc: &mut Value) {
        if !self.is_default() {
            doc["vision"] = self.facts_json();
        }
    }

    /// One line for tables and reports: empty for the default match.
    pub fn describe(&self) -> String {
        if self.is_default() {
            return String::new();
        }
        let missing = if self.gaps.is_off() {
            "nothing missing from vision".to_string()
        } else {
            format!(
                "each object missing from vision in {:.1} % of frames (gaps of {} frames on average)",
                self.gaps.vision_dropout * 100.0,
                self.gaps.vision_gap_frames,
            )
        };
        let late = match self.vision_latency_frames {
            0 => String::new(),
            frames => {
                let ms = f64::from(frames) * f64::from(RefereeConfig::default().frame_dt) * 1000.0;
                format!(", frames reaching the teams {frames} frames ({ms:.0} ms) late")
            }
        };
        let lead = match self.vision_lead_ms {
            0 => String::new(),
            ms => format!(", the teams leading each frame by {ms} ms"),
        };
        format!("{missing}{late}{lead}, the teams' vision hold {} ms", self.vision_hold_ms)
    }
}

fn fraction(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|_| format!("'{text}' is not a fraction"))?;
    if (0.0..=Dropout::MAX_FRACTION).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{text} is outside 0..={}", Dropout::MAX_FRACTION))
    }
}

fn gap_frames(text: &str) -> Result<f32, String> {
    let v: f32 = text.parse().map_err(|_| format!("'{text}' is not a number of frames"))?;
    if v.is_finite() && v >= 1.0 { Ok(v) } else { Err(format!("{text} frames: a gap lasts at least 1 frame")) }
}

/// Parses a vision latency, frames: a whole number up to [`MAX_LATENCY_FRAMES`].
pub fn latency_frames(text: &str) -> Result<u32, String> {
    let v: u32 = text.parse().map_err(|_| format!("'{text}' is not a whole number of frames"))?;
    if v <= MAX_LATENCY_FRAMES {
        Ok(v)
    } else {
        Err(format!("{text} frames is more than the longest latency, {MAX_LATENCY_FRAMES} frames"))
    }
}

fn lead_ms(text: &str) -> Result<u64, String> {
    let v: u64 = text.parse().map_err(|_| format!("'{text}' is not a whole number of milliseconds"))?;
    let most = coach_core::vision_lead::MAX_LEAD_US / 1000;
    if v <= most { Ok(v) } else { Err(format!("{text} ms is more than the longest lead, {most} ms")) }
}

/// `x` as the decimal it was typed as (0.05, not 0.05000000074505806).
fn decimal(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(f64::from(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lossy(fraction: f32, gap: f32) -> VisionArgs {
        VisionArgs { gaps: DropoutArgs { vision_dropout: fraction, vision_gap_frames: gap }, ..VisionArgs::DEFAULT }
    }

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
        let args = lossy(0.05, 4.0);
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
        assert_eq!(unheld.describe(), "nothing missing from vision, the teams' vision hold 0 ms");
    }

    #[test]
    fn a_latency_and_a_lead_are_applied_recorded_and_described() {
        let late = VisionArgs { vision_latency_frames: 2, ..VisionArgs::DEFAULT };
        assert!(!late.is_default());
        assert_eq!(late.apply(MatchConfig::default()).map(|c| c.vision_latency_frames), Ok(2));
        assert_eq!(late.facts_json()["latency_frames"], json!(2));
        assert_eq!(late.facts_json()["dropout_fraction"], json!(0.0));
        assert_eq!(
            late.describe(),
            "nothing missing from vision, frames reaching the teams 2 frames (33 ms) late, the teams' vision hold 100 ms"
        );
        let led = VisionArgs { vision_lead_ms: 33, ..late };
        assert_eq!(led.apply(MatchConfig::default()).map(|c| c.vision_lead_us), Ok([33_000; 2]));
        assert_eq!(led.facts_json()["lead_ms"], json!(33));
        assert!(led.describe().ends_with("late, the teams leading each frame by 33 ms, the teams' vision hold 100 ms"));
        assert_eq!(lead_ms("200"), Ok(200));
        for bad in ["201", "-1", "2.5"] {
            assert!(lead_ms(bad).is_err(), "{bad}");
        }
        assert_eq!(latency_frames("0"), Ok(0));
        assert_eq!(latency_frames("60"), Ok(60));
        for bad in ["61", "-1", "1.5", "some"] {
            assert!(latency_frames(bad).unwrap_err().contains("frames"), "{bad}");
        }
    }

    #[test]
    fn an_unplayable_dropout_is_refused() {
        let refusal = lossy(0.8, 2.0).apply(MatchConfig::default()).expect_err("0.8 cannot be reached in gaps of 2");
        assert!(refusal.contains("cannot be reached"), "{refusal}");
        assert_eq!(fraction("0.9"), Ok(0.9));
        for bad in ["0.95", "-0.1", "NaN", "some"] {
            assert!(fraction(bad).is_err(), "{bad}");
        }
        assert_eq!(gap_frames("1"), Ok(1.0));
        for bad in ["0.5", "inf", "NaN"] {
            assert!(gap_frames(bad).unwrap_err().contains("frame"), "{bad}");
        }
    }
}
