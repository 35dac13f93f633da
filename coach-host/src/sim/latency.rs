//! Vision latency: frames reach the teams a fixed number of frames after the camera took them.
//!
//! A real camera, its vision software and the network take time, so a coach always acts on a
//! field that has since moved on, and a robot it steers with a stale picture of itself
//! overshoots. [`DelayLine`] holds the frames taken but not yet delivered: with a latency of `n`
//! frames, at frame `k` the frame taken at frame `k − n` is due, and nothing is due before
//! frame `n`. A simulated match ([`crate::sim::game`]) gives the teams its first frame until
//! then, and its teams read a due frame at their own clock's time (the time it arrived, as in
//! `coach run`); `coach sim-server` publishes nothing until then. At 0, the default, each frame is
//! due as it is taken, and a match plays exactly as without the line.

use std::collections::VecDeque;

/// The longest latency accepted, frames (one second at 60 Hz).
pub const MAX_LATENCY_FRAMES: u32 = 60;

/// The frames (or their encodings) taken but not yet delivered, oldest first.
#[derive(Clone, Debug, PartialEq)]
pub struct DelayLine<T> {
    pending: VecDeque<T>,
}

impl<T> Default for DelayLine<T> {
    fn default() -> Self {
        DelayLine { pending: VecDeque::new() }
    }
}

impl<T> DelayLine<T> {
    /// Takes the camera's newest frame and hands back the one due now: the frame taken
    /// `latency_frames` frames ago (at most [`MAX_LATENCY_FRAMES`]), or `None` while no frame is
    /// that old yet.
    pub fn pass(&mut self, latency_frames: u32, taken: T) -> Option<T> {
        let held = latency_frames.min(MAX_LATENCY_FRAMES) as usize;
        self.pending.push_back(taken);
        while self.pending.len() > held + 1 {
            self.pending.pop_front();
        }
        if self.pending.len() == held + 1 { self.pending.pop_front() } else { None }
    }

    /// The oldest frame not yet delivered.
    pub fn oldest(&self) -> Option<&T> {
        self.pending.front()
    }

    /// The newest frame not yet delivered: the one taken last, unless it was due at once.
    pub fn newest(&self) -> Option<&T> {
        self.pending.back()
    }

    /// Takes `retaken` in place of the newest frame not yet delivered (the camera looked again
    /// at the same instant), or, when every frame has been delivered, hands it back: it is due
    /// now.
    pub fn replace_newest(&mut self, retaken: T) -> Option<T> {
        match self.pending.back_mut() {
            Some(newest) => {
                *newest = retaken;
                None
            }
            None => Some(retaken),
        }
    }

    /// Frames taken and not yet delivered.
    pub fn in_flight(&self) -> usize {
        self.pending.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_latency_delivers_each_frame_as_it_is_taken() {
        let mut line = DelayLine::default();
        for k in 0..10 {
            assert_eq!(line.pass(0, k), Some(k));
            assert_eq!(line.in_flight(), 0);
        }
    }

    #[test]
    fn a_latency_of_n_delivers_the_frame_taken_n_frames_ago() {
        let mut line = DelayLine::default();
        let delivered: Vec<Option<u32>> = (0..8).map(|k| line.pass(3, k)).collect();
        assert_eq!(delivered, [None, None, None, Some(0), Some(1), Some(2), Some(3), Some(4)]);
        assert_eq!(line.in_flight(), 3);
    }

    #[test]
    fn a_retaken_frame_replaces_the_newest_or_is_due_at_once() {
        let mut line = DelayLine::default();
        assert_eq!(line.replace_newest(7), Some(7), "nothing in flight: due now");
        for k in 0..4 {
            line.pass(2, k);
        }
        assert_eq!(line.replace_newest(30), None);
        assert_eq!((line.in_flight(), line.pass(2, 4), line.pass(2, 5)), (2, Some(2), Some(30)));
    }

    #[test]
    fn a_shorter_latency_drops_what_it_no_longer_holds_and_the_longest_is_capped() {
        let mut line = DelayLine::default();
        for k in 0..5 {
            line.pass(4, k);
        }
        assert_eq!((line.oldest(), line.newest()), (Some(&1), Some(&4)));
        assert_eq!(line.pass(1, 5), Some(4));
        assert_eq!(line.in_flight(), 1);
        let mut capped = DelayLine::default();
        for k in 0..200 {
            capped.pass(u32::MAX, k);
        }
        assert_eq!(capped.in_flight(), MAX_LATENCY_FRAMES as usize);
        assert_eq!(capped.pass(u32::MAX, 200), Some(200 - MAX_LATENCY_FRAMES));
    }
}
