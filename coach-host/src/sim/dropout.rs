//! Objects missing from simulated vision, as a camera loses them: the ball under a robot, a
//! robot whose marker is misread.
//!
//! Each object (the ball and every robot) is seen or missing, and changes between the two at
//! random from one frame to the next: a seen object goes missing with probability `p`, a missing
//! one comes back with probability `q = 1 / mean_gap_frames`. So gaps last `mean_gap_frames` on
//! average (geometrically distributed) and an object is missing in `fraction = p / (p + q)` of the
//! frames in the long run. Off (`fraction` 0, the default) it draws no random numbers, so a
//! match plays exactly as without it.

use rand::Rng;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::physics::NUM_ROBOTS;

/// Objects a frame can lose: the ball, then the robots by physics slot.
pub const OBJECTS: usize = 1 + NUM_ROBOTS;

/// How often, and for how long, objects go missing from vision frames.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

    /// Refuses a fraction outside 0..=[`Dropout::MAX_FRACTION`] or a mean gap under one frame.
    pub fn check(&self) -> Result<(), String> {
        if !(0.0..=Dropout::MAX_FRACTION).contains(&self.fraction) {
            return Err(format!("vision dropout fraction {} is outside 0..={}", self.fraction, Dropout::MAX_FRACTION));
        }
        if !(self.mean_gap_frames >= 1.0 && self.mean_gap_frames.is_finite()) {
            return Err(format!(
                "vision dropout gaps of {} frames: a gap lasts at least 1 frame",
                self.mean_gap_frames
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
        assert!(Dropout { fraction: 0.9, mean_gap_frames: 1.0 }.check().is_ok());
        for bad in [
            Dropout { fraction: -0.1, ..Dropout::OFF },
            Dropout { fraction: 0.95, ..Dropout::OFF },
            Dropout { fraction: f32::NAN, ..Dropout::OFF },
            Dropout { fraction: 0.1, mean_gap_frames: 0.5 },
            Dropout { fraction: 0.1, mean_gap_frames: f32::INFINITY },
        ] {
            assert!(bad.check().is_err(), "{bad:?}");
        }
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let unchecked = Dropout { fraction: 7.0, mean_gap_frames: -3.0 };
        DropoutState::default().next(&unchecked, &mut rng);
    }
}
