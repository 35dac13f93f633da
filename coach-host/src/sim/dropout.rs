//! Objects missing from simulated vision, as a camera loses them: the ball under a robot, a
//! robot whose marker is misread.
//!
//! Each object (the ball and every robot) is seen or missing, and changes between the two at
//! random from one frame to the next: a seen object goes missing with probability `p`, a missing
//! one comes back with probability `q = 1 / mean_gap_frames`. So gaps last `mean_gap_frames` on
//! average (geometrically distributed) and an object is missing in `fraction = p / (p + q)` of the
//! frames in the long run. A fraction above `g / (1 + g)` for gaps of `g` frames would need
//! `p > 1` and is refused. Off (`fraction` 0, the default) it draws no random numbers, so a
//! match plays exactly as without it.

use rand::Rng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use coach_core::world::{ROBOTS_PER_TEAM, RawFrame};

use super::physics::NUM_ROBOTS;

/// Objects a frame can lose: the ball, then the robots by physics slot.
pub const OBJECTS: usize = 1 + NUM_ROBOTS;

/// How often, and for how long, objects go missing from vision frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dropout {
    /// Fraction of frames, in the long run, each object is missing from (0: none; at most
    /// [`Dropout::MAX_FRACTION`]).
    pub fraction: f32,
    /// Mean length of a gap, frames (at least 1).
    pub mean_gap_frames: f32,
}

impl Default for Dropout {
    fn default() -> Self {
        Dropout::OFF
    }
}

impl Dropout {
    /// No object ever missing.
    pub const OFF: Dropout = Dropout { fraction: 0.0, mean_gap_frames: 3.0 };
    /// The largest fraction accepted.
    pub const MAX_FRACTION: f32 = 0.9;

    /// Whether no object is ever missing (a fraction of 0, or not a number).
    pub fn is_off(&self) -> bool {
        self.fraction.is_nan() || self.fraction <= 0.0
    }

    /// Refuses a fraction outside 0..=[`Dropout::MAX_FRACTION`], a mean gap under one frame, and
    /// a fraction gaps of that length cannot reach (above `g / (1 + g)`: objects would have to go
    /// missing again in the frame they come back).
    pub fn check(&self) -> Result<(), String> {
        if !(0.0..=Dropout::MAX_FRACTION).contains(&self.fraction) {
            return Err(format!("vision dropout fraction {} is outside 0..={}", self.fraction, Dropout::MAX_FRACTION));
        }
        let gap = self.mean_gap_frames;
        if !(gap >= 1.0 && gap.is_finite()) {
            return Err(format!("vision dropout gaps of {gap} frames: a gap lasts at least 1 frame"));
        }
        let reachable = gap / (1.0 + gap);
        if self.fraction > reachable {
            return Err(format!(
                "vision dropout fraction {} cannot be reached in gaps of {gap} frames: at most {reachable:.3}",
                self.fraction
            ));
        }
        Ok(())
    }

    /// The chance a seen object goes missing and the chance a missing one comes back, per frame.
    fn rates(&self) -> (f64, f64) {
        let fraction = f64::from(self.fraction.clamp(0.0, Dropout::MAX_FRACTION));
        let back = 1.0 / f64::from(self.mean_gap_frames.max(1.0));
        ((fraction * back / (1.0 - fraction)).min(1.0), back)
    }
}

/// Which objects are missing now.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DropoutState {
    missing: [bool; OBJECTS],
}

impl DropoutState {
    /// Leaves out of `raw` the objects missing from the next frame ([`DropoutState::next`]);
    /// robots are matched by colour (yellow is slots 0..3) and id.
    pub fn apply(&mut self, dropout: &Dropout, rng: &mut Pcg64Mcg, raw: &mut RawFrame) {
        if dropout.is_off() {
            return;
        }
        let [ball_missing, robots_missing @ ..] = self.next(dropout, rng);
        if ball_missing {
            raw.ball = None;
        }
        for (slot, missing) in robots_missing.into_iter().enumerate() {
            let team = if slot < ROBOTS_PER_TEAM { &mut raw.yellow } else { &mut raw.blue };
            if missing {
                team.retain(|r| usize::try_from(r.id).ok() != Some(slot % ROBOTS_PER_TEAM));
            }
        }
    }

    /// Which objects the next frame lacks (the ball first, then the robots by slot); draws from
    /// `rng` only when `dropout` is on.
    pub fn next(&mut self, dropout: &Dropout, rng: &mut Pcg64Mcg) -> [bool; OBJECTS] {
        if dropout.is_off() {
            self.missing = [false; OBJECTS];
            return self.missing;
        }
        let (vanish, back) = dropout.rates();
        for missing in self.missing.iter_mut() {
            let change = if *missing { back } else { vanish };
            if rng.random_bool(change) {
                *missing = !*missing;
            }
        }
        self.missing
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::world::{RawBall, RawRobot};
    use rand::SeedableRng;

    fn run(dropout: Dropout, frames: usize) -> (f64, f64) {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let mut state = DropoutState::default();
        let (mut missing, mut gaps) = (0usize, 0usize);
        let mut before = [false; OBJECTS];
        for _ in 0..frames {
            let now = state.next(&dropout, &mut rng);
            missing += now.iter().filter(|m| **m).count();
            gaps += now.iter().zip(before).filter(|(m, b)| **m && !*b).count();
            before = now;
        }
        (missing as f64 / (frames * OBJECTS) as f64, missing as f64 / gaps.max(1) as f64)
    }

    #[test]
    fn objects_go_missing_for_the_fraction_and_in_gaps_of_the_mean_length() {
        let (fraction, gap) = run(Dropout { fraction: 0.1, mean_gap_frames: 4.0 }, 100_000);
        assert!((fraction - 0.1).abs() < 0.01, "missing in {fraction} of frames");
        assert!((gap - 4.0).abs() < 0.2, "gaps of {gap} frames");
        let (fraction, gap) = run(Dropout { fraction: 0.5, mean_gap_frames: 1.0 }, 100_000);
        assert!((fraction - 0.5).abs() < 0.02 && (gap - 1.0).abs() < 1e-9, "{fraction} {gap}");
        let (fraction, gap) = run(Dropout { fraction: 0.75, mean_gap_frames: 3.0 }, 100_000);
        assert!(
            (fraction - 0.75).abs() < 0.02 && (gap - 3.0).abs() < 0.2,
            "the most gaps of 3 reach: {fraction} {gap}"
        );
    }

    #[test]
    fn off_draws_nothing_and_loses_nothing() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let untouched = rng.clone();
        let mut state = DropoutState::default();
        for _ in 0..100 {
            assert_eq!(state.next(&Dropout::OFF, &mut rng), [false; OBJECTS]);
        }
        assert_eq!(rng, untouched);
    }

    #[test]
    fn check_refuses_what_cannot_be_played() {
        assert!(Dropout::OFF.check().is_ok());
        assert!(Dropout { fraction: 0.5, mean_gap_frames: 1.0 }.check().is_ok());
        assert!(Dropout { fraction: 0.9, mean_gap_frames: 9.0 }.check().is_ok());
        for (bad, says) in [
            (Dropout { fraction: -0.1, ..Dropout::OFF }, "outside"),
            (Dropout { fraction: 0.95, mean_gap_frames: 100.0 }, "outside"),
            (Dropout { fraction: f32::NAN, ..Dropout::OFF }, "outside"),
            (Dropout { fraction: 0.1, mean_gap_frames: 0.5 }, "at least 1 frame"),
            (Dropout { fraction: 0.1, mean_gap_frames: f32::INFINITY }, "at least 1 frame"),
            (Dropout { fraction: 0.9, mean_gap_frames: 1.0 }, "at most 0.500"),
        ] {
            let err = bad.check().unwrap_err();
            assert!(err.contains(says), "{bad:?}: {err}");
        }
    }

    #[test]
    fn an_unchecked_dropout_is_played_at_the_nearest_rates_it_can_be() {
        let (fraction, gap) = run(Dropout { fraction: 7.0, mean_gap_frames: -3.0 }, 10_000);
        assert!((fraction - 0.5).abs() < 0.03 && (gap - 1.0).abs() < 1e-9, "{fraction} {gap}");
    }

    #[test]
    fn a_config_may_give_the_fraction_alone() {
        let parsed: Dropout = serde_json::from_str(r#"{"fraction": 0.1}"#).unwrap();
        assert_eq!(parsed, Dropout { fraction: 0.1, ..Dropout::OFF });
    }

    #[test]
    fn apply_leaves_out_exactly_the_missing_objects() {
        let mut raw = RawFrame { ball: Some(RawBall::default()), ..RawFrame::default() };
        for id in 0..3 {
            raw.yellow.push(RawRobot { id, ..RawRobot::default() }).unwrap();
            raw.blue.push(RawRobot { id, ..RawRobot::default() }).unwrap();
        }
        let dropout = Dropout { fraction: 0.5, mean_gap_frames: 1.0 };
        let (mut rng, mut state) = (Pcg64Mcg::seed_from_u64(3), DropoutState::default());
        let (mut twin_rng, mut twin) = (rng.clone(), state);
        for _ in 0..50 {
            let mut frame = raw.clone();
            state.apply(&dropout, &mut rng, &mut frame);
            let missing = twin.next(&dropout, &mut twin_rng);
            assert_eq!(frame.ball.is_none(), missing[0]);
            for (slot, missing) in missing[1..].iter().enumerate() {
                let team = if slot < ROBOTS_PER_TEAM { &frame.yellow } else { &frame.blue };
                let id = (slot % ROBOTS_PER_TEAM) as u32;
                assert_eq!(!team.iter().any(|r| r.id == id), *missing, "slot {slot}");
            }
        }
        let mut untouched = raw.clone();
        state.apply(&Dropout::OFF, &mut rng, &mut untouched);
        assert_eq!(untouched, raw);
    }
}
