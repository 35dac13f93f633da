//! A fixed-capacity frame stack: the last `CAP` frames, and the `N` of them sampled every `K`
//! frames that a policy sees.
//!
//! The Coach-RL code keeps the last 60 frames and feeds every 15th to the network (N = 4). A
//! [`FrameStack`] holds the frames in a ring, overwriting the oldest; [`FrameStack::sample`] gives
//! the frames of ages 0, K, 2K, … (N−1)·K, oldest first. Until enough frames have been pushed, the
//! oldest frame held stands in for the ones not yet seen, so the first decision of a match is made
//! on a still picture rather than on zeros. Nothing here allocates or panics.
//!
//! ```
//! use coach_core::stack::FrameStack;
//! let mut s: FrameStack<u32, 60> = FrameStack::new(0);
//! for t in 0..100 { s.push(t); }
//! assert_eq!(s.sample::<4>(15), Some([54, 69, 84, 99]));
//! ```

/// The last `CAP` frames pushed, newest last.
#[derive(Clone, Debug)]
pub struct FrameStack<T: Copy, const CAP: usize> {
    frames: [T; CAP],
    /// Index the next push writes to.
    next: usize,
    len: usize,
}

impl<T: Copy, const CAP: usize> FrameStack<T, CAP> {
    const CAP_IS_POSITIVE: () = assert!(CAP > 0, "a frame stack needs room for a frame");

    /// An empty stack; `fill` only initialises the storage and is never returned.
    pub fn new(fill: T) -> Self {
        let () = Self::CAP_IS_POSITIVE;
        FrameStack { frames: [fill; CAP], next: 0, len: 0 }
    }

    /// Pushes the newest frame, dropping the oldest when full.
    pub fn push(&mut self, frame: T) {
        if let Some(slot) = self.frames.get_mut(self.next) {
            *slot = frame;
        }
        self.next = (self.next + 1) % CAP;
        self.len = (self.len + 1).min(CAP);
    }

    /// Frames held (at most `CAP`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when no frame has been pushed since creation or [`clear`](Self::clear).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Forgets every frame (a new half, a new match).
    pub fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
    }

    /// The frame pushed `age` pushes ago (0 = newest), if still held.
    pub fn get(&self, age: usize) -> Option<T> {
        if age >= self.len {
            return None;
        }
        let index = (self.next + CAP - 1 - age) % CAP;
        self.frames.get(index).copied()
    }

    /// The newest frame.
    pub fn latest(&self) -> Option<T> {
        self.get(0)
    }

    /// `N` frames of ages (N−1)·K, …, K, 0, oldest first. Ages older than the oldest frame held
    /// give the oldest frame held. `None` only when the stack is empty.
    pub fn sample<const N: usize>(&self, interval: usize) -> Option<[T; N]> {
        let newest = self.latest()?;
        let mut out = [newest; N];
        for (i, slot) in out.iter_mut().enumerate() {
            let age = (N - 1 - i).saturating_mul(interval).min(self.len - 1);
            if let Some(frame) = self.get(age) {
                *slot = frame;
            }
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn an_empty_stack_samples_nothing() {
        let s: FrameStack<u8, 4> = FrameStack::new(9);
        assert!(s.is_empty());
        assert_eq!(s.sample::<2>(1), None);
        assert_eq!(s.latest(), None);
    }

    #[test]
    fn a_young_stack_repeats_its_oldest_frame() {
        let mut s: FrameStack<u32, 60> = FrameStack::new(0);
        for t in 10..30 {
            s.push(t);
        }
        assert_eq!(s.sample::<4>(15), Some([10, 10, 14, 29]));
    }

    #[test]
    fn clearing_forgets_everything() {
        let mut s: FrameStack<u32, 3> = FrameStack::new(0);
        s.push(1);
        s.push(2);
        s.clear();
        assert_eq!(s.latest(), None);
        s.push(5);
        assert_eq!(s.sample::<3>(1), Some([5, 5, 5]));
    }

    proptest! {
        #[test]
        fn the_ring_keeps_the_last_frames(pushes in 0usize..300, age in 0usize..80) {
            let mut s: FrameStack<usize, 60> = FrameStack::new(0);
            for t in 0..pushes {
                s.push(t);
            }
            prop_assert_eq!(s.len(), pushes.min(60));
            let expected = if age < pushes.min(60) { Some(pushes - 1 - age) } else { None };
            prop_assert_eq!(s.get(age), expected);
        }

        #[test]
        fn samples_are_oldest_first(pushes in 1usize..300, interval in 0usize..100) {
            let mut s: FrameStack<usize, 60> = FrameStack::new(0);
            for t in 0..pushes {
                s.push(t);
            }
            let frames = s.sample::<4>(interval).unwrap();
            prop_assert!(frames.windows(2).all(|w| w[0] <= w[1]));
            prop_assert_eq!(frames[3], pushes - 1);
        }
    }
}
