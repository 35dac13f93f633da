//! What a [`RadioLink`](super::RadioLink) knows about itself: its [`LinkState`], and a
//! [`LinkStats`] snapshot of its counters, round-trip times and link quality.
//!
//! [`SeqTracker`] is the bookkeeping behind it, kept apart from any port so it can be tested with
//! made-up times: every frame written is *in flight* until a reply acknowledges its sequence
//! number (*acknowledged*, and its round-trip time measured from the write) or it is given up as
//! *lost*: when a later frame is acknowledged first (the base station answers every frame it
//! applies, in order, so an earlier frame still waiting will never be), when no reply came within
//! the acknowledgement timeout, or when the port was lost. Link quality is the share of the last
//! [`QUALITY_WINDOW`] resolved frames that were acknowledged.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use coach_core::wire::DecoderStats;

/// Frames over which [`LinkStats::quality`] is counted.
pub const QUALITY_WINDOW: usize = 100;
/// Frames kept in flight at most; the oldest beyond it is counted lost.
pub const MAX_IN_FLIGHT: usize = 256;

/// Whether the link has a port.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinkState {
    /// The port is open; commands are written as they come.
    #[default]
    Connected,
    /// The port was lost (write or read error, device gone); commands are dropped and counted.
    Disconnected,
    /// At least one reopen attempt failed; retrying with exponential backoff.
    Reconnecting,
    /// The link was closed; nothing is written any more.
    Closed,
}

impl LinkState {
    /// Lower-case name, for logs and JSON.
    pub fn name(self) -> &'static str {
        match self {
            LinkState::Connected => "connected",
            LinkState::Disconnected => "disconnected",
            LinkState::Reconnecting => "reconnecting",
            LinkState::Closed => "closed",
        }
    }
}

/// A snapshot of a link's counters, all since it was opened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LinkStats {
    /// Connected, disconnected, reconnecting or closed.
    pub state: LinkState,
    /// Commands handed to the link.
    pub commands_queued: u64,
    /// Commands dropped, oldest first, because the channel to the I/O thread was full.
    pub dropped_full: u64,
    /// Commands dropped because there was no port to write them to.
    pub dropped_disconnected: u64,
    /// Command frames written to the port.
    pub frames_sent: u64,
    /// Frames a reply acknowledged.
    pub frames_acked: u64,
    /// Frames given up as lost (see the [module docs](self)).
    pub frames_lost: u64,
    /// Frames written but neither acknowledged nor lost yet.
    pub in_flight: u64,
    /// Replies that acknowledged no frame in flight (a late or repeated reply).
    pub unexpected_acks: u64,
    /// Writes that timed out: the port took no bytes (the frame counts as sent and will be lost).
    pub write_timeouts: u64,
    /// The reply decoder's counters, over every connection.
    pub decoder: DecoderStats,
    /// The last acknowledged sequence number.
    pub last_ack: Option<u16>,
    /// The last reply's status bits.
    pub last_status: u8,
    /// The battery voltage in the last reply, mV.
    pub battery_mv: Option<u16>,
    /// The base station's receive-error counter in the last reply.
    pub remote_rx_errors: u16,
    /// Replies reporting a watchdog trip.
    pub watchdog_trips: u64,
    /// The last round-trip time, µs: from writing a frame to reading the reply that acknowledges it.
    pub rtt_last_us: Option<f64>,
    /// Mean round-trip time, µs.
    pub rtt_mean_us: Option<f64>,
    /// Longest round-trip time, µs.
    pub rtt_max_us: Option<f64>,
    /// Share of the last [`QUALITY_WINDOW`] resolved frames that were acknowledged, 0 to 1; 1
    /// before any frame was resolved.
    pub quality: f64,
    /// Times the port was lost.
    pub disconnects: u64,
    /// Times it was reopened after a loss.
    pub reconnects: u64,
    /// Frames that fault injection altered (0 without it).
    pub frames_faulted: u64,
}

impl LinkStats {
    /// Reply frames the decoder rejected, for any reason.
    pub fn reply_errors(&self) -> u64 {
        let d = &self.decoder;
        [d.rejected_crc, d.rejected_cobs, d.rejected_oversize, d.rejected_other].iter().map(|&n| u64::from(n)).sum()
    }
}

/// Adds decoder counters, saturating.
pub(crate) fn add_decoder_stats(a: DecoderStats, b: DecoderStats) -> DecoderStats {
    DecoderStats {
        frames_ok: a.frames_ok.saturating_add(b.frames_ok),
        rejected_crc: a.rejected_crc.saturating_add(b.rejected_crc),
        rejected_cobs: a.rejected_cobs.saturating_add(b.rejected_cobs),
        rejected_oversize: a.rejected_oversize.saturating_add(b.rejected_oversize),
        rejected_other: a.rejected_other.saturating_add(b.rejected_other),
        bytes: a.bytes.saturating_add(b.bytes),
    }
}

#[derive(Clone, Copy, Debug)]
struct InFlight {
    seq: u16,
    sent_at: Instant,
}

/// Frames in flight, acknowledgements, losses, round-trip times and quality.
#[derive(Clone, Debug)]
pub struct SeqTracker {
    ack_timeout: Duration,
    in_flight: VecDeque<InFlight>,
    window: VecDeque<bool>,
    acked: u64,
    lost: u64,
    unexpected: u64,
    rtt_last: Option<Duration>,
    rtt_sum: Duration,
    rtt_max: Option<Duration>,
}

impl SeqTracker {
    /// A tracker that gives a frame up as lost once no reply came within `ack_timeout`.
    pub fn new(ack_timeout: Duration) -> Self {
        SeqTracker {
            ack_timeout,
            in_flight: VecDeque::with_capacity(MAX_IN_FLIGHT),
            window: VecDeque::with_capacity(QUALITY_WINDOW),
            acked: 0,
            lost: 0,
            unexpected: 0,
            rtt_last: None,
            rtt_sum: Duration::ZERO,
            rtt_max: None,
        }
    }

    /// A frame with `seq` was written at `at`.
    pub fn sent(&mut self, seq: u16, at: Instant) {
        if self.in_flight.len() >= MAX_IN_FLIGHT {
            self.in_flight.pop_front();
            self.resolve(false);
        }
        self.in_flight.push_back(InFlight { seq, sent_at: at });
    }

    /// A reply acknowledging `seq` was read at `at`; returns the frame's round-trip time, or
    /// `None` if no frame with that `seq` was in flight.
    pub fn acked(&mut self, seq: u16, at: Instant) -> Option<Duration> {
        let Some(index) = self.in_flight.iter().position(|f| f.seq == seq) else {
            self.unexpected += 1;
            return None;
        };
        for _ in 0..index {
            self.in_flight.pop_front();
            self.resolve(false);
        }
        let frame = self.in_flight.pop_front()?;
        self.resolve(true);
        let rtt = at.saturating_duration_since(frame.sent_at);
        self.rtt_last = Some(rtt);
        self.rtt_sum += rtt;
        self.rtt_max = Some(self.rtt_max.map_or(rtt, |m| m.max(rtt)));
        Some(rtt)
    }

    /// Gives up, as lost, the frames written before `now` minus the acknowledgement timeout.
    pub fn expire(&mut self, now: Instant) {
        while let Some(front) = self.in_flight.front() {
            if now.saturating_duration_since(front.sent_at) <= self.ack_timeout {
                break;
            }
            self.in_flight.pop_front();
            self.resolve(false);
        }
    }

    /// Gives up every frame in flight (the port was lost: no reply will come).
    pub fn abandon_all(&mut self) {
        while self.in_flight.pop_front().is_some() {
            self.resolve(false);
        }
    }

    fn resolve(&mut self, acked: bool) {
        if acked {
            self.acked += 1;
        } else {
            self.lost += 1;
        }
        if self.window.len() >= QUALITY_WINDOW {
            self.window.pop_front();
        }
        self.window.push_back(acked);
    }

    /// Frames written and neither acknowledged nor lost yet.
    pub fn in_flight(&self) -> usize {
        self.in_flight.len()
    }

    /// Writes this tracker's figures into `stats`.
    pub fn fill(&self, stats: &mut LinkStats) {
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        stats.frames_acked = self.acked;
        stats.frames_lost = self.lost;
        stats.in_flight = self.in_flight.len() as u64;
        stats.unexpected_acks = self.unexpected;
        stats.rtt_last_us = self.rtt_last.map(us);
        stats.rtt_max_us = self.rtt_max.map(us);
        stats.rtt_mean_us = (self.acked > 0).then(|| us(self.rtt_sum) / self.acked as f64);
        let good = self.window.iter().filter(|&&a| a).count();
        stats.quality = if self.window.is_empty() { 1.0 } else { good as f64 / self.window.len() as f64 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    fn figures(t: &SeqTracker) -> LinkStats {
        let mut s = LinkStats::default();
        t.fill(&mut s);
        s
    }

    #[test]
    fn acks_measure_round_trips_and_skipped_frames_are_lost() {
        let t0 = Instant::now();
        let mut t = SeqTracker::new(ms(250));
        for seq in 0..4u16 {
            t.sent(seq, t0 + ms(u64::from(seq) * 16));
        }
        assert_eq!(t.acked(0, t0 + ms(2)), Some(ms(2)));
        assert_eq!(t.acked(2, t0 + ms(35)), Some(ms(3)));
        assert_eq!(t.acked(1, t0 + ms(36)), None);
        let s = figures(&t);
        assert_eq!((s.frames_acked, s.frames_lost, s.in_flight, s.unexpected_acks), (2, 1, 1, 1));
        assert_eq!((s.rtt_last_us, s.rtt_max_us), (Some(3000.0), Some(3000.0)));
        assert!((s.rtt_mean_us.unwrap() - 2500.0).abs() < 1e-6);
        assert!((s.quality - 2.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn unanswered_frames_expire_and_a_lost_port_abandons_the_rest() {
        let t0 = Instant::now();
        let mut t = SeqTracker::new(ms(100));
        t.sent(7, t0);
        t.sent(8, t0 + ms(90));
        t.expire(t0 + ms(100));
        assert_eq!(figures(&t).frames_lost, 0);
        t.expire(t0 + ms(101));
        assert_eq!((figures(&t).frames_lost, figures(&t).in_flight), (1, 1));
        t.abandon_all();
        let s = figures(&t);
        assert_eq!((s.frames_lost, s.in_flight, s.quality), (2, 0, 0.0));
    }

    #[test]
    fn quality_counts_only_the_recent_window() {
        let t0 = Instant::now();
        let mut t = SeqTracker::new(ms(100));
        assert_eq!(figures(&t).quality, 1.0);
        for seq in 0..50u16 {
            t.sent(seq, t0);
        }
        t.abandon_all();
        for seq in 50..(50 + QUALITY_WINDOW as u16) {
            t.sent(seq, t0);
            t.acked(seq, t0);
        }
        assert_eq!(figures(&t).quality, 1.0);
        assert_eq!(figures(&t).frames_lost, 50);
    }

    #[test]
    fn in_flight_is_bounded() {
        let t0 = Instant::now();
        let mut t = SeqTracker::new(ms(100));
        for seq in 0..(MAX_IN_FLIGHT as u16 + 10) {
            t.sent(seq, t0);
        }
        let s = figures(&t);
        assert_eq!((s.in_flight, s.frames_lost), (MAX_IN_FLIGHT as u64, 10));
    }
}
