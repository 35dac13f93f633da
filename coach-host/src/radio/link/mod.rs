//! [`RadioLink`]: the serial port to the radio base station, driven by its own I/O thread.
//!
//! The control loop hands commands to [`RadioLink::send`], which never blocks: they go through a
//! bounded crossbeam channel, and when it is full the oldest command waiting is dropped (and
//! counted) to make room, since a fresher command always beats a stale one. The I/O thread writes
//! each command as one frame (a leading 0x00, then coach-core's wire frame: a corrupted frame can
//! then never swallow the next one), reads the replies with coach-core's `FrameDecoder`, and keeps
//! the [`LinkStats`].
//!
//! If the port fails (a write or read error, a hang-up, the device gone: an unplugged radio), the
//! thread closes it, logs it, reports [`Disconnected`](super::LinkState::Disconnected), drops
//! commands while it has no port, and reopens the same path with exponential backoff
//! ([`LinkConfig::backoff_initial`] doubling to [`LinkConfig::backoff_max`]), reporting
//! [`Reconnecting`](super::LinkState::Reconnecting) while attempts fail. The caller keeps running
//! throughout.

mod drop_oldest;
mod io_thread;

use std::io;
use std::sync::atomic::{AtomicBool, AtomicU16, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, FLAG_STOP};

use super::address::RadioAddress;
use super::fault::FaultConfig;
use super::stats::LinkStats;
use drop_oldest::DropOldest;
use io_thread::{IoThread, open_port};

/// Settings of a [`RadioLink`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkConfig {
    /// Commands the channel to the I/O thread holds before the oldest is dropped (at least 1).
    pub channel_capacity: usize,
    /// A frame with no reply within this long is counted lost.
    pub ack_timeout: Duration,
    /// How long a write may wait for the port to take the bytes.
    pub write_timeout: Duration,
    /// How often the I/O thread looks for replies while no command comes.
    pub poll_interval: Duration,
    /// First wait before reopening a lost port.
    pub backoff_initial: Duration,
    /// Longest wait between reopen attempts.
    pub backoff_max: Duration,
    /// Faults injected into the bytes written (tests and benches only).
    pub write_faults: Option<FaultConfig>,
    /// Faults injected into the bytes read.
    pub read_faults: Option<FaultConfig>,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            channel_capacity: 4,
            ack_timeout: Duration::from_millis(250),
            write_timeout: Duration::from_millis(20),
            poll_interval: Duration::from_millis(1),
            backoff_initial: Duration::from_millis(50),
            backoff_max: Duration::from_secs(1),
            write_faults: None,
            read_faults: None,
        }
    }
}

/// Why a link could not be opened or closed cleanly.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// The port could not be opened or set up (8N1 at the address's baud rate).
    #[error("cannot open the radio port {address}: {cause}")]
    Open {
        /// The address it was opened at.
        address: RadioAddress,
        /// What the serial layer said.
        cause: serialport::Error,
    },
    /// The I/O thread could not be started.
    #[error("cannot start the radio I/O thread: {0}")]
    Thread(io::Error),
    /// The I/O thread panicked.
    #[error("the radio I/O thread panicked")]
    ThreadPanicked,
}

struct Shared {
    stats: Mutex<LinkStats>,
    queued: AtomicU64,
    dropped_full: AtomicU64,
    closing: AtomicBool,
    faulted_seqs: Mutex<Vec<u16>>,
}

/// The serial link to the radio base station; see the [module docs](self).
pub struct RadioLink {
    queue: DropOldest<CommandFrame>,
    shared: Arc<Shared>,
    next_seq: AtomicU16,
    address: RadioAddress,
    thread: Option<JoinHandle<()>>,
}

impl RadioLink {
    /// Opens the port at `address` (8N1) and starts the I/O thread. Fails if the port cannot be
    /// opened now; once open, losing it is survived (see the [module docs](self)).
    pub fn open(address: &RadioAddress, config: LinkConfig) -> Result<RadioLink, LinkError> {
        let port = open_port(address, &config).map_err(|cause| LinkError::Open { address: address.clone(), cause })?;
        tracing::info!(%address, "radio link connected");
        let queue = DropOldest::new(config.channel_capacity);
        let shared = Arc::new(Shared {
            stats: Mutex::new(LinkStats { quality: 1.0, ..LinkStats::default() }),
            queued: AtomicU64::new(0),
            dropped_full: AtomicU64::new(0),
            closing: AtomicBool::new(false),
            faulted_seqs: Mutex::new(Vec::new()),
        });
        let mut io = IoThread::new(address.clone(), config, port, queue.receiver(), Arc::clone(&shared));
        let thread =
            std::thread::Builder::new().name("radio-io".into()).spawn(move || io.run()).map_err(LinkError::Thread)?;
        Ok(RadioLink { queue, shared, next_seq: AtomicU16::new(0), address: address.clone(), thread: Some(thread) })
    }

    /// The address it was opened at.
    pub fn address(&self) -> &RadioAddress {
        &self.address
    }

    /// Queues the three robots' wheel speeds as the next command frame; returns its sequence
    /// number. Never blocks.
    pub fn send(&self, wheels: &[WheelSpeeds; 3]) -> u16 {
        let seq = self.next_seq.fetch_add(1, Ordering::Relaxed);
        self.send_frame(CommandFrame::from_wheel_speeds(seq, wheels, 0));
        seq
    }

    /// Queues a ready-made frame, its own `seq` kept (a replayed recording). Never blocks; later
    /// [`send`](Self::send)s number on from the frame's `seq`.
    pub fn send_frame(&self, frame: CommandFrame) {
        self.next_seq.store(frame.seq.wrapping_add(1), Ordering::Relaxed);
        self.shared.queued.fetch_add(1, Ordering::Relaxed);
        let dropped = self.queue.push(frame);
        if dropped > 0 {
            self.shared.dropped_full.fetch_add(dropped, Ordering::Relaxed);
        }
    }

    /// Queues a stop frame ([`FLAG_STOP`]: every robot's motors off until the next command);
    /// returns its sequence number.
    pub fn stop(&self) -> u16 {
        let seq = self.next_seq.load(Ordering::Relaxed);
        self.send_frame(CommandFrame::from_wheel_speeds(seq, &[WheelSpeeds::STOP; 3], FLAG_STOP));
        seq
    }

    /// A snapshot of the counters and the state.
    pub fn stats(&self) -> LinkStats {
        let mut stats = *self.shared.stats.lock().unwrap_or_else(PoisonError::into_inner);
        stats.commands_queued = self.shared.queued.load(Ordering::Relaxed);
        stats.dropped_full = self.shared.dropped_full.load(Ordering::Relaxed);
        stats
    }

    /// Sequence numbers of the frames that write fault injection altered, in order.
    pub fn faulted_seqs(&self) -> Vec<u16> {
        self.shared.faulted_seqs.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }

    /// Sends a stop frame, lets the I/O thread write what is queued, and closes the port; returns
    /// the final counters. (Without a port the stop frame cannot go out; the robots' watchdog
    /// stops them 100 ms later.)
    pub fn close(mut self) -> Result<LinkStats, LinkError> {
        self.shutdown()?;
        Ok(self.stats())
    }

    fn shutdown(&mut self) -> Result<(), LinkError> {
        let Some(thread) = self.thread.take() else { return Ok(()) };
        self.stop();
        self.shared.closing.store(true, Ordering::Relaxed);
        thread.join().map_err(|_| LinkError::ThreadPanicked)
    }
}

impl Drop for RadioLink {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

#[cfg(test)]
mod tests;
