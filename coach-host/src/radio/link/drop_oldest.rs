//! A bounded queue that, when full, drops its oldest item to take a new one: the channel from
//! the control loop to the radio's I/O thread, where a fresher command always beats a stale one.

use crossbeam_channel::{Receiver, Sender, TrySendError};

/// A bounded queue that, when full, drops its oldest item to take a new one.
#[derive(Clone, Debug)]
pub(super) struct DropOldest<T> {
    tx: Sender<T>,
    rx: Receiver<T>,
}

impl<T> DropOldest<T> {
    pub(super) fn new(capacity: usize) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
        DropOldest { tx, rx }
    }

    /// Queues `item` without blocking; returns how many older items it dropped to make room.
    pub(super) fn push(&self, mut item: T) -> u64 {
        let mut dropped = 0;
        // Only another producer refilling the freed slot can make this loop again.
        for _ in 0..8 {
            match self.tx.try_send(item) {
                Ok(()) | Err(TrySendError::Disconnected(_)) => return dropped,
                Err(TrySendError::Full(back)) => {
                    item = back;
                    if self.rx.try_recv().is_ok() {
                        dropped += 1;
                    }
                }
            }
        }
        dropped + 1
    }

    pub(super) fn receiver(&self) -> Receiver<T> {
        self.rx.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crossbeam_channel::TryRecvError;

    #[test]
    fn a_full_queue_drops_the_oldest_and_says_so() {
        let queue = DropOldest::new(2);
        assert_eq!((queue.push(1), queue.push(2), queue.push(3), queue.push(4)), (0, 0, 1, 1));
        let rx = queue.receiver();
        assert_eq!((rx.try_recv(), rx.try_recv(), rx.try_recv()), (Ok(3), Ok(4), Err(TryRecvError::Empty)));
    }
}
