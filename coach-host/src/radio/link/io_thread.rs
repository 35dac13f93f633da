//! The radio's I/O thread: writes each command as a frame, reads and matches the replies, keeps
//! the link's statistics, and, when the port fails, closes it and reopens it with backoff.

use std::io::{self, Read, Write};
use std::os::fd::AsRawFd;
use std::sync::atomic::Ordering;
use std::sync::{Arc, PoisonError};
use std::time::{Duration, Instant};

use coach_core::wire::{
    CommandFrame, DecoderStats, FrameDecoder, MAX_FRAME_LEN, ReplyFrame, STATUS_WATCHDOG_TRIPPED, WireMessage,
};
use crossbeam_channel::Receiver;
use serialport::{ClearBuffer, DataBits, FlowControl, Parity, SerialPort, StopBits, TTYPort};

use super::super::address::RadioAddress;
use super::super::fault::FaultInjector;
use super::super::stats::{LinkState, LinkStats, SeqTracker, add_decoder_stats};
use super::{LinkConfig, Shared};

/// How long closing waits for the replies to the frames still in flight.
const CLOSE_SETTLE: Duration = Duration::from_millis(100);

pub(super) fn open_port(address: &RadioAddress, config: &LinkConfig) -> serialport::Result<TTYPort> {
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
pub(super) struct IoThread {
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
    pub(super) fn new(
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

    pub(super) fn run(&mut self) {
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
