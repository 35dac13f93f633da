//! The base station: serial bytes in, replies out, and the wheel speeds the robots should run.

use coach_core::robot::WheelSpeeds;
use coach_core::wire::{
    CommandFrame, DecoderStats, FrameDecoder, MAX_FRAME_LEN, ReplyFrame, STATUS_LOW_BATTERY, STATUS_WATCHDOG_TRIPPED,
    WireMessage,
};

/// How long the robots keep running their last command without a new valid frame, µs (100 ms,
/// six vision frames at 60 Hz).
pub const WATCHDOG_TIMEOUT_US: u64 = 100_000;

/// Settings of a [`BaseStation`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StationConfig {
    /// The robots stop once no valid frame has arrived for more than this long, µs
    /// (default [`WATCHDOG_TIMEOUT_US`]).
    pub watchdog_timeout_us: u64,
    /// The battery voltage reported in every reply, mV, until [`BaseStation::set_battery_mv`]
    /// changes it (default 7400, a charged 2S LiPo at rest).
    pub battery_mv: u16,
    /// Replies carry [`STATUS_LOW_BATTERY`] while the battery is below this, mV (default 7000,
    /// 3.5 V a cell).
    pub low_battery_mv: u16,
}

impl Default for StationConfig {
    fn default() -> Self {
        StationConfig { watchdog_timeout_us: WATCHDOG_TIMEOUT_US, battery_mv: 7400, low_battery_mv: 7000 }
    }
}

/// Counters of a [`BaseStation`], all saturating.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StationStats {
    /// The frame decoder's counters: frames decoded, rejected by kind, bytes received.
    pub decoder: DecoderStats,
    /// Valid command frames applied (each was also acknowledged).
    pub frames_applied: u32,
    /// Applied frames that carried [`coach_core::wire::FLAG_STOP`].
    pub stops: u32,
    /// Frames whose `seq` was neither the last one nor the one after it (wrapping): frames were
    /// lost, reordered, or the host restarted.
    pub seq_gaps: u32,
    /// Frames whose `seq` equalled the last one: resent, acknowledged and applied again.
    pub duplicates: u32,
    /// Times the watchdog stopped the robots, once per silence longer than the timeout.
    pub watchdog_trips: u32,
    /// `seq` of the last frame applied; `None` before the first.
    pub last_seq: Option<u16>,
}

impl StationStats {
    /// Frames the decoder rejected, for any reason.
    pub fn rejected(&self) -> u32 {
        let d = &self.decoder;
        d.rejected_crc
            .saturating_add(d.rejected_cobs)
            .saturating_add(d.rejected_oversize)
            .saturating_add(d.rejected_other)
    }
}

/// The radio base station's firmware logic.
///
/// - [`receive`](Self::receive) takes serial bytes in any chunking, garbage included. Only frames
///   that decode as a [`CommandFrame`] (COBS, CRC, kind and fields all valid) are applied: the
///   three robots' wheel speeds become theirs, or zero if the frame has `FLAG_STOP` (not sticky:
///   the next frame without it drives again). Each applied frame is answered at once with a
///   [`ReplyFrame`] acknowledging its `seq`. A duplicate (`seq` equal to the last) is counted but
///   applied and acknowledged like any other: applying the same command twice is harmless, and
///   the host, which resent it, is alive, so it refreshes the watchdog too.
/// - [`poll`](Self::poll) gives the wheel speeds the robots should run now: the last command, or
///   zeros before the first frame and while the watchdog has tripped.
///
/// Time is the `now_us` argument, in µs from any origin. Only its forward steps count: a step
/// backwards (a clock reset) counts as no time passed, and time counts on from the new value, so
/// a clock that jumps back never delays the watchdog.
#[derive(Clone, Debug)]
pub struct BaseStation {
    config: StationConfig,
    decoder: FrameDecoder,
    command: [WheelSpeeds; 3],
    /// Latest `now_us` seen; only forward steps from it add to `silent_us`.
    clock_us: u64,
    /// Time since the last applied frame, forward steps only; `None` before the first frame.
    silent_us: Option<u64>,
    /// The watchdog has tripped and no frame has arrived since.
    tripped: bool,
    /// A trip has happened that no reply has reported yet.
    trip_unreported: bool,
    stats: StationStats,
}

impl Default for BaseStation {
    fn default() -> Self {
        Self::new(StationConfig::default())
    }
}

impl BaseStation {
    /// A station that has received nothing yet: the robots stand still.
    pub const fn new(config: StationConfig) -> Self {
        BaseStation {
            config,
            decoder: FrameDecoder::new(),
            command: [WheelSpeeds::STOP; 3],
            clock_us: 0,
            silent_us: None,
            tripped: false,
            trip_unreported: false,
            stats: StationStats {
                decoder: DecoderStats::ZERO,
                frames_applied: 0,
                stops: 0,
                seq_gaps: 0,
                duplicates: 0,
                watchdog_trips: 0,
                last_seq: None,
            },
        }
    }

    /// The settings it was made with, the battery voltage as last set.
    pub fn config(&self) -> &StationConfig {
        &self.config
    }

    /// Sets the battery voltage reported from the next reply on, mV (a new ADC reading).
    pub fn set_battery_mv(&mut self, battery_mv: u16) {
        self.config.battery_mv = battery_mv;
    }

    /// Takes bytes received on the serial line at `now_us`, applying every valid command frame
    /// they complete and calling `out` with each reply's encoded bytes (delimiter included), to be
    /// sent back on the serial line in order.
    pub fn receive(&mut self, now_us: u64, bytes: &[u8], out: &mut impl FnMut(&[u8])) {
        // One byte at a time, so that at most one frame completes per feed and it is applied
        // outside the decoder's callback, with the decoder's counters already updated.
        for byte in bytes {
            let mut decoded = None;
            self.decoder.feed::<CommandFrame>(core::slice::from_ref(byte), |result| decoded = result.ok());
            if let Some(frame) = decoded {
                self.apply(now_us, &frame, out);
            }
        }
    }

    /// The wheel speeds of robots 0, 1 and 2 to run at `now_us`: the last command, or zeros
    /// before the first frame and once no valid frame has arrived for more than the timeout.
    pub fn poll(&mut self, now_us: u64) -> [WheelSpeeds; 3] {
        self.advance(now_us);
        if self.silent_us.is_none() || self.tripped { [WheelSpeeds::STOP; 3] } else { self.command }
    }

    /// The counters so far.
    pub fn stats(&self) -> StationStats {
        StationStats { decoder: self.decoder.stats(), ..self.stats }
    }

    /// Moves the clock to `now_us` and trips the watchdog if the silence has grown too long.
    fn advance(&mut self, now_us: u64) {
        let step = now_us.saturating_sub(self.clock_us);
        self.clock_us = now_us;
        let Some(silent) = self.silent_us.as_mut() else { return };
        *silent = silent.saturating_add(step);
        if *silent > self.config.watchdog_timeout_us && !self.tripped {
            self.tripped = true;
            self.trip_unreported = true;
            self.stats.watchdog_trips = self.stats.watchdog_trips.saturating_add(1);
        }
    }

    fn apply(&mut self, now_us: u64, frame: &CommandFrame, out: &mut impl FnMut(&[u8])) {
        // A silence longer than the timeout is a trip even if no poll happened during it.
        self.advance(now_us);
        let stats = &mut self.stats;
        if let Some(last) = stats.last_seq {
            if frame.seq == last {
                stats.duplicates = stats.duplicates.saturating_add(1);
            } else if frame.seq != last.wrapping_add(1) {
                stats.seq_gaps = stats.seq_gaps.saturating_add(1);
            }
        }
        stats.last_seq = Some(frame.seq);
        stats.frames_applied = stats.frames_applied.saturating_add(1);
        if frame.is_stop() {
            stats.stops = stats.stops.saturating_add(1);
            self.command = [WheelSpeeds::STOP; 3];
        } else {
            self.command = frame.wheel_speeds();
        }
        self.silent_us = Some(0);
        self.tripped = false;
        let reply = self.reply(frame.seq);
        let mut buf = [0; MAX_FRAME_LEN];
        // Cannot fail: coach-core asserts at compile time that every reply fits MAX_FRAME_LEN.
        if let Some(bytes) = reply.encode(&mut buf).ok().and_then(|n| buf.get(..n)) {
            out(bytes);
        }
    }

    /// The reply acknowledging `seq`; reports, and so clears, an unreported watchdog trip.
    fn reply(&mut self, seq: u16) -> ReplyFrame {
        let mut status = 0;
        if core::mem::take(&mut self.trip_unreported) {
            status |= STATUS_WATCHDOG_TRIPPED;
        }
        if self.config.battery_mv < self.config.low_battery_mv {
            status |= STATUS_LOW_BATTERY;
        }
        let rx_errors = u16::try_from(self.stats().rejected()).unwrap_or(u16::MAX);
        ReplyFrame { ack_seq: seq, status, battery_mv: self.config.battery_mv, rx_errors }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use coach_core::wire::{FLAG_STOP, decode_reply};
    use proptest::prelude::*;
    use std::vec::Vec;

    const STOP: [WheelSpeeds; 3] = [WheelSpeeds::STOP; 3];

    fn speeds(k: f32) -> [WheelSpeeds; 3] {
        [
            WheelSpeeds { left: k, right: -k },
            WheelSpeeds { left: 0.5 * k, right: k },
            WheelSpeeds { left: -k, right: 0.0 },
        ]
    }

    fn frame(seq: u16, k: f32, flags: u8) -> Vec<u8> {
        Vec::from(CommandFrame::from_wheel_speeds(seq, &speeds(k), flags).encode_vec().as_slice())
    }

    /// Feeds `bytes` at `now_us`, returning the decoded replies.
    fn send(station: &mut BaseStation, now_us: u64, bytes: &[u8]) -> Vec<ReplyFrame> {
        let mut replies = Vec::new();
        station.receive(now_us, bytes, &mut |b: &[u8]| {
            let (&delimiter, body) = b.split_last().expect("a reply is never empty");
            assert_eq!(delimiter, 0);
            replies.push(decode_reply(body).expect("replies decode"));
        });
        replies
    }

    #[test]
    fn a_frame_fed_byte_by_byte_is_applied_and_acknowledged() {
        let mut station = BaseStation::default();
        assert_eq!(station.poll(0), STOP);
        let mut replies = Vec::new();
        for &byte in &frame(513, 3.0, 0) {
            replies.extend(send(&mut station, 10, &[byte]));
        }
        assert_eq!(replies, [ReplyFrame { ack_seq: 513, status: 0, battery_mv: 7400, rx_errors: 0 }]);
        assert_eq!(station.poll(20), speeds(3.0));
        let stats = station.stats();
        assert_eq!((stats.frames_applied, stats.decoder.frames_ok, stats.last_seq), (1, 1, Some(513)));
    }

    #[test]
    fn corrupted_frames_are_never_applied_and_are_counted() {
        let mut corrupted = frame(2, 9.0, 0);
        corrupted[4] ^= 0x10;
        let mut interrupted = frame(3, 9.0, 0);
        interrupted.insert(5, 0x42);
        let mut stream = Vec::from([0x13u8, 0x37, 0xFF, 0]);
        stream.extend(frame(1, 1.0, 0));
        stream.extend([0xAA, 0x55, 0]);
        stream.extend(corrupted);
        stream.extend(interrupted);
        stream.extend(frame(4, 2.0, 0));
        let mut station = BaseStation::default();
        let mut acked = Vec::new();
        for (t, &byte) in (0..).zip(&stream) {
            acked.extend(send(&mut station, t, &[byte]).iter().map(|r| (r.ack_seq, r.rx_errors)));
            let now = station.poll(t);
            assert!(now == STOP || now == speeds(1.0) || now == speeds(2.0), "applied a bad frame: {now:?}");
        }
        assert_eq!(acked, [(1, 1), (4, 4)]);
        assert_eq!(station.poll(stream.len() as u64), speeds(2.0));
        let stats = station.stats();
        assert_eq!((stats.frames_applied, stats.rejected()), (2, 4));
        assert_eq!(stats.seq_gaps, 1);
    }

    #[test]
    fn the_watchdog_stops_the_robots_once_per_silence() {
        let mut station = BaseStation::default();
        assert_eq!(send(&mut station, 0, &frame(1, 4.0, 0))[0].status, 0);
        assert_eq!(station.poll(99_000), speeds(4.0));
        assert_eq!(station.poll(100_000), speeds(4.0));
        assert_eq!(station.poll(101_000), STOP);
        assert_eq!(station.poll(150_000), STOP);
        assert_eq!(station.stats().watchdog_trips, 1);
        let replies = send(&mut station, 160_000, &frame(2, 5.0, 0));
        assert_eq!(replies[0].status, STATUS_WATCHDOG_TRIPPED);
        assert_eq!(station.poll(160_000), speeds(5.0));
        assert_eq!(send(&mut station, 170_000, &frame(3, 5.0, 0))[0].status, 0);
        assert_eq!(station.stats().watchdog_trips, 1);
    }

    #[test]
    fn a_silence_trips_the_watchdog_even_without_a_poll() {
        let mut station = BaseStation::default();
        send(&mut station, 0, &frame(1, 4.0, 0));
        let replies = send(&mut station, 500_000, &frame(2, 4.0, 0));
        assert_eq!(replies[0].status, STATUS_WATCHDOG_TRIPPED);
        assert_eq!(station.stats().watchdog_trips, 1);
        assert_eq!(station.poll(500_000), speeds(4.0));
    }

    #[test]
    fn stop_flag_stops_until_the_next_command() {
        let mut station = BaseStation::default();
        send(&mut station, 0, &frame(1, 4.0, 0));
        send(&mut station, 10, &frame(2, 4.0, FLAG_STOP));
        assert_eq!(station.poll(20), STOP);
        send(&mut station, 30, &frame(3, 6.0, 0));
        assert_eq!(station.poll(40), speeds(6.0));
        assert_eq!(station.stats().stops, 1);
    }

    #[test]
    fn seq_gaps_and_duplicates_are_counted() {
        let mut station = BaseStation::default();
        let mut acked = Vec::new();
        for (t, seq) in (0..).zip([u16::MAX, 0, 0, 1, 5, 6, 6, 2]) {
            acked.extend(send(&mut station, t * 10, &frame(seq, f32::from(seq), 0)).iter().map(|r| r.ack_seq));
        }
        assert_eq!(acked, [u16::MAX, 0, 0, 1, 5, 6, 6, 2]);
        let stats = station.stats();
        assert_eq!((stats.seq_gaps, stats.duplicates, stats.frames_applied), (2, 2, 8));
        assert_eq!(stats.last_seq, Some(2));
        assert_eq!(station.poll(100), speeds(2.0));
    }

    #[test]
    fn time_going_backwards_counts_as_no_time_passed() {
        let mut station = BaseStation::default();
        send(&mut station, 1_000_000, &frame(1, 4.0, 0));
        assert_eq!(station.poll(0), speeds(4.0));
        assert_eq!(station.poll(99_000), speeds(4.0));
        assert_eq!(station.poll(101_000), STOP);
        send(&mut station, 5, &frame(2, 4.0, 0));
        assert_eq!(station.poll(u64::MAX), STOP);
        assert_eq!(station.poll(0), STOP);
        assert_eq!(station.stats().watchdog_trips, 2);
    }

    #[test]
    fn low_battery_is_reported() {
        let config = StationConfig { battery_mv: 6900, ..StationConfig::default() };
        let mut station = BaseStation::new(config);
        let reply = send(&mut station, 0, &frame(1, 1.0, 0))[0];
        assert_eq!((reply.status, reply.battery_mv), (STATUS_LOW_BATTERY, 6900));
        station.set_battery_mv(7100);
        assert_eq!(send(&mut station, 10, &frame(2, 1.0, 0))[0].status, 0);
    }

    proptest! {
        #[test]
        fn arbitrary_bytes_never_panic_nor_move_robots_unbidden(
            chunks in proptest::collection::vec(
                (any::<u64>(), proptest::collection::vec(any::<u8>(), 0..80)), 0..12),
        ) {
            let mut station = BaseStation::default();
            let mut replies = 0u32;
            for (now, chunk) in &chunks {
                station.receive(*now, chunk, &mut |_: &[u8]| replies += 1);
                let wheels = station.poll(*now);
                let stats = station.stats();
                prop_assert!(stats.frames_applied <= stats.decoder.frames_ok);
                prop_assert_eq!(replies, stats.frames_applied);
                prop_assert!(stats.frames_applied > 0 || wheels == STOP);
            }
        }

        #[test]
        fn every_valid_frame_amid_garbage_is_acknowledged(
            items in proptest::collection::vec(
                (proptest::collection::vec(any::<u8>(), 0..40), any::<u16>()), 1..8),
            split in 1usize..30,
        ) {
            let mut stream = Vec::new();
            for (garbage, seq) in &items {
                stream.extend_from_slice(garbage);
                stream.push(0);
                stream.extend(frame(*seq, 1.0, 0));
            }
            let mut station = BaseStation::default();
            let mut acked = Vec::new();
            for chunk in stream.chunks(split) {
                acked.extend(send(&mut station, 0, chunk).iter().map(|r| r.ack_seq));
            }
            let mut acked = acked.iter();
            for (_, seq) in &items {
                prop_assert!(acked.any(|a| a == seq), "seq {} not acknowledged", seq);
            }
            prop_assert_eq!(station.poll(0), speeds(1.0));
        }
    }
}
