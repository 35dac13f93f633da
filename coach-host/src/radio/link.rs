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
//! thread closes it, logs it, reports [`LinkState::Disconnected`], drops commands while it has no
//! port, and reopens the same path with exponential backoff ([`LinkConfig::backoff_initial`]
//! doubling to [`LinkConfig::backoff_max`]), reporting [`LinkState::Reconnecting`] while attempts
//! fail. The caller keeps running throughout.

use std::io::{self, Read, Write};
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, AtomicU16, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use coach_core::robot::WheelSpeeds;
use coach_core::wire::{
    CommandFrame, DecoderStats, FLAG_STOP, FrameDecoder, MAX_FRAME_LEN, ReplyFrame, STATUS_WATCHDOG_TRIPPED,
    WireMessage,
};
use crossbeam_channel::{Receiver, Sender, TrySendError};
use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort};

use super::address::RadioAddress;
use super::fault::{FaultConfig, FaultInjector};
use super::stats::{LinkState, LinkStats, SeqTracker, add_decoder_stats};

/// How long closing waits for the replies to the frames still in flight.
const CLOSE_SETTLE: Duration = Duration::from_millis(100);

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

/// A bounded queue that, when full, drops its oldest item to take a new one.
#[derive(Clone, Debug)]
pub(crate) struct DropOldest<T> {
    tx: Sender<T>,
    rx: Receiver<T>,
}

impl<T> DropOldest<T> {
    pub(crate) fn new(capacity: usize) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(capacity.max(1));
        DropOldest { tx, rx }
    }

    /// Queues `item` without blocking; returns how many older items it dropped to make room.
    pub(crate) fn push(&self, mut item: T) -> u64 {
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

    pub(crate) fn receiver(&self) -> Receiver<T> {
        self.rx.clone()
    }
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

fn open_port(address: &RadioAddress, config: &LinkConfig) -> serialport::Result<TTYPort> {
    let port = serialport::new(address.path.to_string_lossy(), address.baud)
        .data_bits(DataBits::Eight)
        .parity(Parity::None)
        .stop_bits(StopBits::One)
        .flow_control(FlowControl::None)
        .timeout(config.write_timeout)
        .open_native()?;
    set_nonblocking(&port)?;
    // Replies left from before (or garbage from the settings change) would be misread.
    port.clear(ClearBuffer::Input)?;
    Ok(port)
}

/// Puts the port's file descriptor in non-blocking mode. serialport polls before each read and
/// write, so they still wait up to the port's timeout, but a write to a device that stops draining
/// (a wedged radio, a pseudo-terminal nobody reads) can no longer block the I/O thread for ever.
fn set_nonblocking(port: &TTYPort) -> io::Result<()> {
    use nix::fcntl::{FcntlArg, OFlag, fcntl};
    let fd = port.as_raw_fd();
    let flags = fcntl(fd, FcntlArg::F_GETFL)?;
    fcntl(fd, FcntlArg::F_SETFL(OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK))?;
    Ok(())
}

/// Writes all of `bytes` within `limit`, or fails with [`io::ErrorKind::TimedOut`] (some of them
/// may have gone out: the next frame's leading delimiter cuts the torn one off).
fn write_within(port: &mut TTYPort, mut bytes: &[u8], limit: Duration) -> io::Result<()> {
    let deadline = Instant::now() + limit;
    while !bytes.is_empty() {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(io::ErrorKind::TimedOut.into());
        }
        port.set_timeout(left)?;
        match port.write(bytes) {
            Ok(0) => return Err(io::ErrorKind::WriteZero.into()),
            Ok(n) => bytes = bytes.get(n..).unwrap_or_default(),
            Err(e) if matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted) => {
                std::thread::yield_now();
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// The I/O thread's state: the port, if any, and everything counted about it.
struct IoThread {
    address: RadioAddress,
    config: LinkConfig,
    port: Option<TTYPort>,
    commands: Receiver<CommandFrame>,
    shared: Arc<Shared>,
    tracker: SeqTracker,
    decoder: FrameDecoder,
    earlier_decoders: DecoderStats,
    stats: LinkStats,
    backoff: Duration,
    next_attempt: Instant,
    write_faults: Option<FaultInjector>,
    read_faults: Option<FaultInjector>,
}

impl IoThread {
    fn new(
        address: RadioAddress,
        config: LinkConfig,
        port: TTYPort,
        commands: Receiver<CommandFrame>,
        shared: Arc<Shared>,
    ) -> Self {
        IoThread {
            address,
            config,
            port: Some(port),
            commands,
            shared,
            tracker: SeqTracker::new(config.ack_timeout),
            decoder: FrameDecoder::new(),
            earlier_decoders: DecoderStats::ZERO,
            stats: LinkStats { quality: 1.0, ..LinkStats::default() },
            backoff: config.backoff_initial,
            next_attempt: Instant::now(),
            write_faults: config.write_faults.map(FaultInjector::new),
            read_faults: config.read_faults.map(FaultInjector::new),
        }
    }

    fn run(&mut self) {
        loop {
            let closing = self.shared.closing.load(Ordering::Relaxed);
            if closing && self.commands.is_empty() {
                break;
            }
            let wait = if closing { Duration::ZERO } else { self.wait() };
            let command = self.commands.recv_timeout(wait).ok();
            if self.port.is_some() {
                if let Some(frame) = command {
                    self.write(&frame);
                }
                self.read();
            } else {
                self.stats.dropped_disconnected += u64::from(command.is_some());
                if Instant::now() >= self.next_attempt {
                    self.reopen();
                }
            }
            self.tracker.expire(Instant::now());
            self.publish();
        }
        // Let the replies to the last frames (close's stop frame among them) come in, briefly.
        let settle = Instant::now() + CLOSE_SETTLE;
        while self.port.is_some() && self.tracker.in_flight() > 0 && Instant::now() < settle {
            std::thread::sleep(self.config.poll_interval);
            self.read();
        }
        self.port = None;
        self.stats.state = LinkState::Closed;
        self.publish();
        tracing::info!(address = %self.address, "radio link closed");
    }

    /// How long to wait for a command before looking at the port again.
    fn wait(&self) -> Duration {
        match self.port {
            Some(_) => self.config.poll_interval,
            None => self.next_attempt.saturating_duration_since(Instant::now()).min(self.config.poll_interval * 10),
        }
    }

    fn write(&mut self, frame: &CommandFrame) {
        let mut buf = [0u8; MAX_FRAME_LEN + 1];
        let Some(body) = buf.get_mut(1..) else { return };
        let Some(len) = frame.encode(body).ok().map(|n| n + 1) else { return };
        let bytes = buf.get(..len).unwrap_or_default();
        let limit = self.config.write_timeout;
        let result = match self.write_faults.as_mut() {
            None => self.port.as_mut().map_or(Ok(()), |p| write_within(p, bytes, limit)),
            Some(faults) => {
                let faulted = faults.transform(bytes);
                if faulted.altered {
                    self.stats.frames_faulted += 1;
                    self.shared.faulted_seqs.lock().unwrap_or_else(PoisonError::into_inner).push(frame.seq);
                }
                let port = self.port.as_mut();
                port.map_or(Ok(()), |p| faulted.chunks().try_for_each(|chunk| write_within(p, chunk, limit)))
            }
        };
        match result {
            Ok(()) => {}
            Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                self.stats.write_timeouts += 1;
                tracing::debug!(address = %self.address, seq = frame.seq, "radio write timed out");
            }
            Err(e) => return self.lose_port(&e),
        }
        self.stats.frames_sent += 1;
        self.tracker.sent(frame.seq, Instant::now());
    }

    fn read(&mut self) {
        let mut buf = [0u8; 256];
        loop {
            let Some(port) = self.port.as_mut() else { return };
            if port.set_timeout(Duration::ZERO).is_err() {
                return self.lose_port(&io::Error::other("cannot set the port's timeout"));
            }
            let result = port.read(&mut buf);
            let _ = port.set_timeout(self.config.write_timeout);
            match result {
                Ok(0) => return self.lose_port(&io::Error::from(io::ErrorKind::UnexpectedEof)),
                Ok(n) => self.take_replies(buf.get(..n).unwrap_or_default()),
                Err(e) if matches!(e.kind(), io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock) => return,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return self.lose_port(&e),
            }
        }
    }

    fn take_replies(&mut self, bytes: &[u8]) {
        let mut replies = Vec::new();
        match self.read_faults.as_mut() {
            None => self.decoder.feed::<ReplyFrame>(bytes, |r| replies.extend(r.ok())),
            Some(faults) => {
                let faulted = faults.transform(bytes);
                for chunk in faulted.chunks() {
                    self.decoder.feed::<ReplyFrame>(chunk, |r| replies.extend(r.ok()));
                }
            }
        }
        let now = Instant::now();
        for reply in replies {
            self.tracker.acked(reply.ack_seq, now);
            self.stats.last_ack = Some(reply.ack_seq);
            self.stats.last_status = reply.status;
            self.stats.battery_mv = Some(reply.battery_mv);
            self.stats.remote_rx_errors = reply.rx_errors;
            if reply.status & STATUS_WATCHDOG_TRIPPED != 0 {
                self.stats.watchdog_trips += 1;
                tracing::warn!(address = %self.address, ack = reply.ack_seq, "the base station's watchdog had tripped");
            }
        }
    }

    fn lose_port(&mut self, error: &io::Error) {
        self.port = None;
        self.stats.state = LinkState::Disconnected;
        self.stats.disconnects += 1;
        self.tracker.abandon_all();
        self.earlier_decoders = add_decoder_stats(self.earlier_decoders, self.decoder.stats());
        self.decoder = FrameDecoder::new();
        self.backoff = self.config.backoff_initial;
        self.next_attempt = Instant::now() + self.backoff;
        tracing::warn!(address = %self.address, %error, "radio port lost; the coach keeps running, reconnecting");
    }

    fn reopen(&mut self) {
        match open_port(&self.address, &self.config) {
            Ok(port) => {
                self.port = Some(port);
                self.stats.state = LinkState::Connected;
                self.stats.reconnects += 1;
                self.backoff = self.config.backoff_initial;
                tracing::info!(address = %self.address, "radio link reconnected");
            }
            Err(error) => {
                self.stats.state = LinkState::Reconnecting;
                self.backoff = (self.backoff * 2).min(self.config.backoff_max);
                self.next_attempt = Instant::now() + self.backoff;
                tracing::debug!(address = %self.address, %error, retry_in = ?self.backoff, "radio reopen failed");
            }
        }
    }

    fn publish(&mut self) {
        self.tracker.fill(&mut self.stats);
        self.stats.decoder = add_decoder_stats(self.earlier_decoders, self.decoder.stats());
        *self.shared.stats.lock().unwrap_or_else(PoisonError::into_inner) = self.stats;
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

    #[test]
    fn a_missing_port_is_a_clear_error() {
        let address = RadioAddress::new("/nonexistent/radio", 115_200);
        let err = RadioLink::open(&address, LinkConfig::default()).err().expect("no such device");
        assert!(err.to_string().starts_with("cannot open the radio port serial:/nonexistent/radio@115200"), "{err}");
    }
}
