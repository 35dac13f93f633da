//! The radio protocol: wheel commands from the strategy computer to the radio base station (over
//! USB serial, 115200 8N1), which forwards them to the robots over nRF24L01, and the robots'
//! replies back.
//!
//! Like smoltcp, the wire structs ([`CommandFrame`], [`ReplyFrame`]) are plain data; turning
//! wheel speeds into them, and bytes into them, are validated conversions.
//!
//! A frame on the wire is built in three steps:
//!
//! 1. postcard-serialize a kind byte, then the message;
//! 2. append a CRC-16/IBM-3740 (CCITT-FALSE) of those bytes, little-endian;
//! 3. COBS-encode the result and append one 0x00 delimiter.
//!
//! Before COBS, a frame reads:
//!
//! | Bytes   | Field                                   | Encoding                                       |
//! |---------|-----------------------------------------|------------------------------------------------|
//! | 1       | kind                                    | `0xC1` command, `0xA1` reply; low nibble = version |
//! | 1–3     | `seq` / `ack_seq`                       | u16 varint: 7 bits a byte, low first, bit 7 = more |
//! | 6 × 1–3 | command: `wheels[i].left`, `.right`     | i16 zigzag varint, centi-rad/s, i = 0, 1, 2    |
//! | 1       | command: `flags`                        | u8: [`FLAG_STOP`]                              |
//! | 1       | reply: `status`                         | u8: [`STATUS_WATCHDOG_TRIPPED`], [`STATUS_LOW_BATTERY`] |
//! | 1–3     | reply: `battery_mv`                     | u16 varint                                     |
//! | 1–3     | reply: `rx_errors`                      | u16 varint                                     |
//! | 2       | crc                                     | CRC-16/IBM-3740 of all bytes above, little-endian |
//!
//! A command is at most 1 + 3 + 18 + 1 + 2 = 25 bytes before COBS, 27 on the wire; a reply at most
//! 13 before COBS, 15 on the wire. Both fit [`MAX_FRAME_LEN`] (one nRF24L01 payload), which `const`
//! asserts check. The kind byte keeps a reply from ever being taken for a command, and a frame of
//! another protocol version from being read as this one.
//!
//! [`decode_command`] and [`decode_reply`] take the bytes between two delimiters, the delimiter
//! excluded; [`FrameDecoder`] splits a byte stream into such runs.
//!
//! No function in this module panics, for any input bytes.
//!
//! ```
//! use coach_core::robot::WheelSpeeds;
//! use coach_core::wire::{CommandFrame, FrameDecoder, WireMessage};
//! let cmd = CommandFrame::from_wheel_speeds(7, &[WheelSpeeds { left: 1.0, right: -1.0 }; 3], 0);
//! let bytes = cmd.encode_vec();
//! let mut dec: FrameDecoder = FrameDecoder::new();
//! let mut got = None;
//! dec.feed::<CommandFrame>(&bytes, |r| got = Some(r));
//! assert_eq!(got, Some(Ok(cmd)));
//! ```

use crate::robot::WheelSpeeds;
use serde::{Deserialize, Serialize, de::DeserializeOwned};

/// Version of this protocol, carried in the low nibble of every kind byte.
pub const WIRE_VERSION: u8 = 1;
/// Longest frame on the wire, COBS overhead and 0x00 delimiter included: one nRF24L01 payload.
pub const MAX_FRAME_LEN: usize = 32;
/// Kind byte of a [`CommandFrame`].
pub const KIND_COMMAND: u8 = 0xC0 | WIRE_VERSION;
/// Kind byte of a [`ReplyFrame`].
pub const KIND_REPLY: u8 = 0xA0 | WIRE_VERSION;
/// [`CommandFrame::flags`] bit: emergency stop, all motors of all robots off.
pub const FLAG_STOP: u8 = 1;
/// [`ReplyFrame::status`] bit: the robot's command watchdog expired and it stopped its motors.
pub const STATUS_WATCHDOG_TRIPPED: u8 = 1;
/// [`ReplyFrame::status`] bit: the battery is below its safe voltage.
pub const STATUS_LOW_BATTERY: u8 = 2;

const CRC16: crc::Crc<u16> = crc::Crc::<u16>::new(&crc::CRC_16_IBM_3740);
const CRC_LEN: usize = 2;

const fn varint_max(bits: u32) -> usize {
    bits.div_ceil(7) as usize
}
const fn wire_len(raw: usize) -> usize {
    cobs::max_encoding_length(raw + CRC_LEN) + 1
}
const COMMAND_RAW_MAX: usize = 1 + varint_max(16) + 6 * varint_max(16) + 1;
const REPLY_RAW_MAX: usize = 1 + varint_max(16) + 1 + 2 * varint_max(16);
const COMMAND_WIRE_MAX: usize = wire_len(COMMAND_RAW_MAX);
const REPLY_WIRE_MAX: usize = wire_len(REPLY_RAW_MAX);
const _: () = assert!(COMMAND_WIRE_MAX <= MAX_FRAME_LEN && REPLY_WIRE_MAX <= MAX_FRAME_LEN);
const _: () = assert!(KIND_COMMAND & 0x0F == WIRE_VERSION && KIND_REPLY & 0x0F == WIRE_VERSION);

/// Why bytes could not be decoded into a frame.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// No bytes at all.
    Empty,
    /// Not valid COBS (including a 0x00 inside the frame).
    Cobs,
    /// Shorter, once COBS-decoded, than a kind byte and a CRC.
    TooShort,
    /// The CRC does not match: the frame was corrupted.
    Crc,
    /// The kind byte is another message's, or of another protocol version.
    WrongKind,
    /// The message fields are not valid postcard (e.g. a varint out of range, or cut short).
    Malformed,
    /// Bytes are left over after the message.
    TrailingBytes,
    /// Longer than any frame this protocol produces.
    Oversize,
    /// A valid frame, but not written the one way this protocol writes it (e.g. a varint padded
    /// with a needless continuation byte): every frame has exactly one encoding.
    NonCanonical,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            DecodeError::Empty => "empty frame",
            DecodeError::Cobs => "invalid COBS encoding",
            DecodeError::TooShort => "frame too short for kind byte and CRC",
            DecodeError::Crc => "CRC mismatch",
            DecodeError::WrongKind => "wrong message kind or protocol version",
            DecodeError::Malformed => "malformed message fields",
            DecodeError::TrailingBytes => "trailing bytes after message",
            DecodeError::Oversize => "frame longer than the protocol allows",
            DecodeError::NonCanonical => "frame not in its one canonical encoding",
        })
    }
}

impl core::error::Error for DecodeError {}

/// Why a frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The output buffer is shorter than the encoded frame ([`MAX_FRAME_LEN`] always suffices).
    BufferTooSmall,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("output buffer too small for the frame")
    }
}

impl core::error::Error for EncodeError {}

/// One robot's wheel speeds in fixed point: centi-rad/s (rad/s × 100).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WireWheels {
    /// Left wheel, centi-rad/s.
    pub left: i16,
    /// Right wheel, centi-rad/s.
    pub right: i16,
}

impl WireWheels {
    /// Wheel speeds rounded to the nearest centi-rad/s, saturated to the i16 range; NaN becomes 0.
    pub fn from_wheel_speeds(w: WheelSpeeds) -> WireWheels {
        WireWheels { left: to_centi(w.left), right: to_centi(w.right) }
    }

    /// The wheel speeds in rad/s.
    pub fn to_wheel_speeds(self) -> WheelSpeeds {
        WheelSpeeds { left: f32::from(self.left) / 100.0, right: f32::from(self.right) / 100.0 }
    }
}

fn to_centi(rad_s: f32) -> i16 {
    // `as` saturates out-of-range values and maps NaN to 0.
    libm::roundf(rad_s * 100.0) as i16
}

/// Wheel commands for the team's three robots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct CommandFrame {
    /// Sequence number, wrapping; echoed in [`ReplyFrame::ack_seq`].
    pub seq: u16,
    /// Wheel speeds of robots 0, 1 and 2.
    pub wheels: [WireWheels; 3],
    /// Flag bits: [`FLAG_STOP`]; the others are reserved and sent as 0.
    pub flags: u8,
}

impl CommandFrame {
    /// A command from wheel speeds in rad/s (see [`WireWheels::from_wheel_speeds`]).
    pub fn from_wheel_speeds(seq: u16, wheels: &[WheelSpeeds; 3], flags: u8) -> CommandFrame {
        CommandFrame { seq, wheels: wheels.map(WireWheels::from_wheel_speeds), flags }
    }

    /// The three robots' wheel speeds in rad/s.
    pub fn wheel_speeds(&self) -> [WheelSpeeds; 3] {
        self.wheels.map(WireWheels::to_wheel_speeds)
    }

    /// Whether [`FLAG_STOP`] is set.
    pub fn is_stop(&self) -> bool {
        self.flags & FLAG_STOP != 0
    }
}

/// A robot's (or the base station's) answer to a command.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReplyFrame {
    /// [`CommandFrame::seq`] of the last command received.
    pub ack_seq: u16,
    /// Status bits: [`STATUS_WATCHDOG_TRIPPED`], [`STATUS_LOW_BATTERY`].
    pub status: u8,
    /// Battery voltage, millivolts.
    pub battery_mv: u16,
    /// Radio receive errors counted so far, wrapping.
    pub rx_errors: u16,
}

/// A message that travels as one frame.
pub trait WireMessage: Sized {
    /// Decodes the bytes between two delimiters (delimiter excluded).
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError>;

    /// Encodes into `out`, delimiter included; returns the number of bytes written.
    fn encode(&self, out: &mut [u8]) -> Result<usize, EncodeError>;

    /// The encoded frame, delimiter included; empty if it does not fit [`MAX_FRAME_LEN`] (never
    /// the case for this module's frames).
    fn encode_vec(&self) -> heapless::Vec<u8, MAX_FRAME_LEN> {
        let mut buf = [0; MAX_FRAME_LEN];
        self.encode(&mut buf)
            .ok()
            .and_then(|n| buf.get(..n))
            .and_then(|b| heapless::Vec::from_slice(b).ok())
            .unwrap_or_default()
    }
}

impl WireMessage for CommandFrame {
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        decode_command(bytes)
    }
    fn encode(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        encode_command(self, out)
    }
}

impl WireMessage for ReplyFrame {
    fn decode(bytes: &[u8]) -> Result<Self, DecodeError> {
        decode_reply(bytes)
    }
    fn encode(&self, out: &mut [u8]) -> Result<usize, EncodeError> {
        encode_reply(self, out)
    }
}

/// Encodes a command into `out`, delimiter included; returns the number of bytes written.
pub fn encode_command(frame: &CommandFrame, out: &mut [u8]) -> Result<usize, EncodeError> {
    encode_frame(KIND_COMMAND, frame, out)
}

/// Encodes a reply into `out`, delimiter included; returns the number of bytes written.
pub fn encode_reply(frame: &ReplyFrame, out: &mut [u8]) -> Result<usize, EncodeError> {
    encode_frame(KIND_REPLY, frame, out)
}

/// Decodes a command from the bytes between two delimiters (delimiter excluded).
pub fn decode_command(frame_bytes: &[u8]) -> Result<CommandFrame, DecodeError> {
    decode_frame(KIND_COMMAND, frame_bytes)
}

/// Decodes a reply from the bytes between two delimiters (delimiter excluded).
pub fn decode_reply(frame_bytes: &[u8]) -> Result<ReplyFrame, DecodeError> {
    decode_frame(KIND_REPLY, frame_bytes)
}

fn encode_frame<T: Serialize>(kind: u8, msg: &T, out: &mut [u8]) -> Result<usize, EncodeError> {
    const SMALL: EncodeError = EncodeError::BufferTooSmall;
    let mut raw = [0; MAX_FRAME_LEN];
    let used = postcard::to_slice(&(kind, msg), &mut raw).map_err(|_| SMALL)?.len();
    let (payload, tail) = raw.split_at_mut_checked(used).ok_or(SMALL)?;
    tail.get_mut(..CRC_LEN).ok_or(SMALL)?.copy_from_slice(&CRC16.checksum(payload).to_le_bytes());
    let mut stuffed = [0; MAX_FRAME_LEN];
    let raw = raw.get(..used.saturating_add(CRC_LEN)).ok_or(SMALL)?;
    let n = cobs::try_encode(raw, &mut stuffed).map_err(|_| SMALL)?;
    let len = n.saturating_add(1);
    let (delimiter, body) = out.get_mut(..len).ok_or(SMALL)?.split_last_mut().ok_or(SMALL)?;
    body.copy_from_slice(stuffed.get(..n).ok_or(SMALL)?);
    *delimiter = 0;
    Ok(len)
}

fn decode_frame<T: DeserializeOwned + Serialize>(kind: u8, frame: &[u8]) -> Result<T, DecodeError> {
    if frame.is_empty() {
        return Err(DecodeError::Empty);
    }
    if frame.len() >= MAX_FRAME_LEN {
        return Err(DecodeError::Oversize);
    }
    // cobs::decode stops at a 0x00 and ignores what follows; a delimiter inside is an error here.
    if frame.contains(&0) {
        return Err(DecodeError::Cobs);
    }
    let mut scratch = [0; MAX_FRAME_LEN];
    let n = cobs::decode(frame, &mut scratch).map_err(|_| DecodeError::Cobs)?;
    let decoded = scratch.get(..n).ok_or(DecodeError::Cobs)?;
    let (payload, crc) = n
        .checked_sub(CRC_LEN)
        .and_then(|at| decoded.split_at_checked(at))
        .filter(|(payload, _)| !payload.is_empty())
        .ok_or(DecodeError::TooShort)?;
    if crc != CRC16.checksum(payload).to_le_bytes() {
        return Err(DecodeError::Crc);
    }
    let (&got_kind, body) = payload.split_first().ok_or(DecodeError::TooShort)?;
    if got_kind != kind {
        return Err(DecodeError::WrongKind);
    }
    let msg = match postcard::take_from_bytes::<T>(body) {
        Ok((msg, [])) => msg,
        Ok(_) => return Err(DecodeError::TrailingBytes),
        Err(_) => return Err(DecodeError::Malformed),
    };
    // Postcard reads a varint with needless continuation bytes (`82 82 00` for 258) as the
    // canonical one: re-encoding and comparing leaves each frame exactly one encoding.
    let mut canonical = [0; MAX_FRAME_LEN];
    let len = encode_frame(kind, &msg, &mut canonical).map_err(|_| DecodeError::NonCanonical)?;
    match canonical.get(..len.saturating_sub(1)) {
        Some(bytes) if bytes == frame => Ok(msg),
        _ => Err(DecodeError::NonCanonical),
    }
}

/// Counters of a [`FrameDecoder`], saturating.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames decoded.
    pub frames_ok: u32,
    /// Frames rejected for a CRC mismatch.
    pub rejected_crc: u32,
    /// Frames rejected for invalid COBS.
    pub rejected_cobs: u32,
    /// Runs rejected for being too long.
    pub rejected_oversize: u32,
    /// Frames rejected for any other reason.
    pub rejected_other: u32,
    /// Bytes fed, delimiters included.
    pub bytes: u32,
}

impl DecoderStats {
    /// All counters at zero.
    pub const ZERO: DecoderStats = DecoderStats {
        frames_ok: 0,
        rejected_crc: 0,
        rejected_cobs: 0,
        rejected_oversize: 0,
        rejected_other: 0,
        bytes: 0,
    };

    fn record<T>(&mut self, result: &Result<T, DecodeError>) {
        let counter = match result {
            Ok(_) => &mut self.frames_ok,
            Err(DecodeError::Crc) => &mut self.rejected_crc,
            Err(DecodeError::Cobs) => &mut self.rejected_cobs,
            Err(DecodeError::Oversize) => &mut self.rejected_oversize,
            Err(_) => &mut self.rejected_other,
        };
        *counter = counter.saturating_add(1);
    }
}

/// Splits a byte stream into frames at 0x00 delimiters and decodes them, whatever the chunking.
///
/// Every run of bytes up to a 0x00 is one frame, decoded or rejected; empty runs are skipped
/// silently (a sender may send a 0x00 first to flush). A run longer than `N` is rejected as
/// [`DecodeError::Oversize`] as soon as it overflows, and the bytes up to the next 0x00 are
/// dropped. `N` must be at least [`MAX_FRAME_LEN`] (checked at compile time).
///
/// `FrameDecoder::new()` needs the size spelled out or annotated: `let d: FrameDecoder = ...`.
#[derive(Clone, Debug)]
pub struct FrameDecoder<const N: usize = 64> {
    run: heapless::Vec<u8, N>,
    overflowed: bool,
    stats: DecoderStats,
}

impl<const N: usize> Default for FrameDecoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> FrameDecoder<N> {
    /// A decoder waiting for the start of a frame.
    pub const fn new() -> Self {
        const { assert!(N >= MAX_FRAME_LEN, "FrameDecoder<N> needs N >= MAX_FRAME_LEN") };
        FrameDecoder { run: heapless::Vec::new(), overflowed: false, stats: DecoderStats::ZERO }
    }

    /// Feeds a chunk of the stream, calling `on_frame` with each frame it completes or rejects.
    pub fn feed<T: WireMessage>(&mut self, chunk: &[u8], mut on_frame: impl FnMut(Result<T, DecodeError>)) {
        for &byte in chunk {
            self.stats.bytes = self.stats.bytes.saturating_add(1);
            if byte == 0 {
                if !self.overflowed && !self.run.is_empty() {
                    let result = T::decode(&self.run);
                    self.stats.record(&result);
                    on_frame(result);
                }
                self.run.clear();
                self.overflowed = false;
            } else if !self.overflowed && self.run.push(byte).is_err() {
                self.run.clear();
                self.overflowed = true;
                let result = Err(DecodeError::Oversize);
                self.stats.record(&result);
                on_frame(result);
            }
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use proptest::prelude::*;
    use std::vec::Vec;

    fn golden_command() -> CommandFrame {
        let w = |left, right| WheelSpeeds { left, right };
        CommandFrame::from_wheel_speeds(258, &[w(10.0, -10.0), w(0.5, 60.0), w(0.0, 0.0)], 0)
    }

    fn golden_reply() -> ReplyFrame {
        ReplyFrame { ack_seq: 258, status: STATUS_LOW_BATTERY, battery_mv: 7400, rx_errors: 3 }
    }

    const GOLDEN_COMMAND: [u8; 17] =
        [0x0B, 0xC1, 0x82, 0x02, 0xD0, 0x0F, 0xCF, 0x0F, 0x64, 0xE0, 0x5D, 0x01, 0x01, 0x03, 0x79, 0x62, 0x00];
    const GOLDEN_REPLY: [u8; 11] = [0x0A, 0xA1, 0x82, 0x02, 0x02, 0xE8, 0x39, 0x03, 0xD5, 0xFC, 0x00];

    fn arb_command() -> impl Strategy<Value = CommandFrame> {
        (any::<u16>(), any::<[(i16, i16); 3]>(), any::<u8>()).prop_map(|(seq, w, flags)| CommandFrame {
            seq,
            wheels: w.map(|(left, right)| WireWheels { left, right }),
            flags,
        })
    }

    fn arb_reply() -> impl Strategy<Value = ReplyFrame> {
        any::<(u16, u8, u16, u16)>().prop_map(|(ack_seq, status, battery_mv, rx_errors)| ReplyFrame {
            ack_seq,
            status,
            battery_mv,
            rx_errors,
        })
    }

    /// Feeds `stream` in chunks of the given sizes (cycled), collecting every callback.
    fn feed_split<T: WireMessage>(
        dec: &mut FrameDecoder,
        stream: &[u8],
        sizes: &[usize],
    ) -> Vec<Result<T, DecodeError>> {
        let mut out = Vec::new();
        let mut rest = stream;
        for &size in sizes.iter().cycle() {
            if rest.is_empty() {
                break;
            }
            let (chunk, tail) = rest.split_at(size.clamp(1, rest.len()));
            dec.feed(chunk, |r| out.push(r));
            rest = tail;
        }
        out
    }

    #[test]
    fn golden_bytes_match_the_layout() {
        // Command before COBS: C1 | 82 02 (258) | D0 0F (1000) CF 0F (−1000) | 64 (50) E0 5D (6000)
        // | 00 00 | 00 (flags) | 79 62 (CRC 0x6279); reply: A1 | 82 02 | 02 | E8 39 (7400) | 03.
        assert_eq!(golden_command().encode_vec().as_slice(), &GOLDEN_COMMAND);
        assert_eq!(golden_reply().encode_vec().as_slice(), &GOLDEN_REPLY);
        let body = &GOLDEN_COMMAND[..GOLDEN_COMMAND.len() - 1];
        assert_eq!(decode_command(body), Ok(golden_command()));
        assert_eq!(decode_reply(&GOLDEN_REPLY[..GOLDEN_REPLY.len() - 1]), Ok(golden_reply()));
    }

    #[test]
    fn every_single_bit_flip_is_rejected() {
        let body = &GOLDEN_COMMAND[..GOLDEN_COMMAND.len() - 1];
        for bit in 0..body.len() * 8 {
            let mut bad = Vec::from(body);
            bad[bit / 8] ^= 1 << (bit % 8);
            let err = decode_command(&bad).expect_err("a flipped bit must not decode");
            assert!(matches!(err, DecodeError::Crc | DecodeError::Cobs | DecodeError::Malformed));
            bad.push(0);
            let mut dec: FrameDecoder = FrameDecoder::new();
            assert!(feed_split::<CommandFrame>(&mut dec, &bad, &[64]).iter().all(Result::is_err));
        }
    }

    #[test]
    fn extreme_frames_fit_one_payload() {
        let wheels = [WireWheels { left: i16::MIN, right: i16::MAX }; 3];
        let cmd = CommandFrame { seq: u16::MAX, wheels, flags: u8::MAX };
        // Equal, not just ≤: the hand-computed bounds behind the const asserts are tight.
        assert_eq!(cmd.encode_vec().len(), COMMAND_WIRE_MAX);
        let reply = ReplyFrame { ack_seq: u16::MAX, status: 0xFF, battery_mv: u16::MAX, rx_errors: u16::MAX };
        assert_eq!(reply.encode_vec().len(), REPLY_WIRE_MAX);
        let mut short = [0; COMMAND_WIRE_MAX - 1];
        assert_eq!(encode_command(&cmd, &mut short), Err(EncodeError::BufferTooSmall));
    }

    #[test]
    fn kinds_are_not_confused() {
        let reply = &GOLDEN_REPLY[..GOLDEN_REPLY.len() - 1];
        assert_eq!(decode_command(reply), Err(DecodeError::WrongKind));
        assert_eq!(decode_reply(&GOLDEN_COMMAND[..GOLDEN_COMMAND.len() - 1]), Err(DecodeError::WrongKind));
        let mut dec: FrameDecoder = FrameDecoder::new();
        let got = feed_split::<CommandFrame>(&mut dec, &GOLDEN_REPLY, &[3]);
        assert_eq!(got, [Err(DecodeError::WrongKind)]);
        assert_eq!(dec.stats().rejected_other, 1);
    }

    #[test]
    fn bad_inputs_give_their_errors() {
        assert_eq!(decode_command(&[]), Err(DecodeError::Empty));
        assert_eq!(decode_command(&[0x01]), Err(DecodeError::TooShort));
        assert_eq!(decode_command(&[0x05, 0x01]), Err(DecodeError::Cobs));
        assert_eq!(decode_command(&[0x02, 0x00, 0x01]), Err(DecodeError::Cobs));
        assert_eq!(decode_command(&[0x01; MAX_FRAME_LEN]), Err(DecodeError::Oversize));
    }

    #[test]
    fn decoder_skips_empty_runs_and_drops_overlong_ones() {
        let mut stream = Vec::from([0u8, 0, 0]);
        stream.extend_from_slice(&[0x55; 100]);
        stream.push(0);
        stream.extend_from_slice(&GOLDEN_COMMAND);
        let mut dec: FrameDecoder = FrameDecoder::new();
        let got = feed_split::<CommandFrame>(&mut dec, &stream, &[7]);
        assert_eq!(got, [Err(DecodeError::Oversize), Ok(golden_command())]);
        let stats = dec.stats();
        assert_eq!((stats.frames_ok, stats.rejected_oversize, stats.rejected_other), (1, 1, 0));
        assert_eq!(stats.bytes as usize, stream.len());
    }

    #[test]
    fn fixed_point_saturates_and_rounds() {
        let wire = |left, right| WireWheels::from_wheel_speeds(WheelSpeeds { left, right });
        assert_eq!(wire(1000.0, -1000.0), WireWheels { left: i16::MAX, right: i16::MIN });
        assert_eq!(wire(f32::NAN, -0.004), WireWheels { left: 0, right: 0 });
        assert_eq!(wire(f32::INFINITY, 0.005), WireWheels { left: i16::MAX, right: 1 });
        assert_eq!(wire(12.34, -0.5).to_wheel_speeds(), WheelSpeeds { left: 12.34, right: -0.5 });
    }

    proptest! {
        #[test]
        fn frames_round_trip(cmd in arb_command(), reply in arb_reply()) {
            let bytes = cmd.encode_vec();
            prop_assert!(bytes.len() <= MAX_FRAME_LEN && bytes.last() == Some(&0));
            prop_assert_eq!(decode_command(&bytes[..bytes.len() - 1]), Ok(cmd));
            let bytes = reply.encode_vec();
            prop_assert_eq!(decode_reply(&bytes[..bytes.len() - 1]), Ok(reply));
        }

        #[test]
        fn feeding_anything_never_panics(
            bytes in proptest::collection::vec(any::<u8>(), 0..400),
            sizes in proptest::collection::vec(1usize..50, 1..8),
        ) {
            let mut dec: FrameDecoder = FrameDecoder::new();
            let n = feed_split::<CommandFrame>(&mut dec, &bytes, &sizes).len();
            let s = dec.stats();
            let counted = s.frames_ok + s.rejected_crc + s.rejected_cobs + s.rejected_oversize
                + s.rejected_other;
            prop_assert_eq!((counted as usize, s.bytes as usize), (n, bytes.len()));
            let mut dec: FrameDecoder<32> = FrameDecoder::new();
            dec.feed::<ReplyFrame>(&bytes, |_| {});
            let _ = decode_command(&bytes);
        }

        #[test]
        fn frames_survive_garbage_and_any_split(
            items in proptest::collection::vec(
                (proptest::collection::vec(any::<u8>(), 0..100), arb_command()), 1..8),
            sizes in proptest::collection::vec(1usize..40, 1..8),
        ) {
            let mut stream = Vec::new();
            for (garbage, cmd) in &items {
                stream.extend_from_slice(garbage);
                stream.push(0);
                stream.extend_from_slice(&cmd.encode_vec());
            }
            let mut dec: FrameDecoder = FrameDecoder::new();
            let got: Vec<CommandFrame> = feed_split::<CommandFrame>(&mut dec, &stream, &sizes)
                .into_iter()
                .filter_map(Result::ok)
                .collect();
            let mut got = got.iter();
            for (_, cmd) in &items {
                prop_assert!(got.any(|g| g == cmd), "frame {:?} lost", cmd);
            }
        }
    }
}

/// Regression (hardening issue, defect 5): postcard decodes a varint with needless continuation
/// bytes to the same value, so `seq` 258 written `82 82 00` instead of `82 02` decoded to the
/// same command frame (the CRC being computed over the padded bytes). A frame must have exactly
/// one encoding: the decoder re-encodes what it read and refuses any other bytes.
#[cfg(test)]
mod non_canonical_varints {
    use super::*;

    /// `raw` (kind byte and fields) with its CRC, COBS-stuffed, without the delimiter.
    fn frame_of(raw: &[u8]) -> heapless::Vec<u8, MAX_FRAME_LEN> {
        let mut with_crc: heapless::Vec<u8, MAX_FRAME_LEN> = heapless::Vec::from_slice(raw).unwrap();
        with_crc.extend_from_slice(&CRC16.checksum(raw).to_le_bytes()).unwrap();
        let mut stuffed = [0; MAX_FRAME_LEN];
        let n = cobs::try_encode(&with_crc, &mut stuffed).unwrap();
        heapless::Vec::from_slice(&stuffed[..n]).unwrap()
    }

    #[test]
    fn a_padded_varint_is_refused_and_the_canonical_one_accepted() {
        let frame = CommandFrame::from_wheel_speeds(258, &[crate::robot::WheelSpeeds::STOP; 3], 0);
        let mut raw = [0; MAX_FRAME_LEN];
        let used = postcard::to_slice(&(KIND_COMMAND, &frame), &mut raw).unwrap().len();
        let canonical = &raw[..used];
        assert_eq!(&canonical[1..3], &[0x82, 0x02], "258 is 82 02");
        assert_eq!(decode_command(&frame_of(canonical)), Ok(frame));
        let mut padded: heapless::Vec<u8, MAX_FRAME_LEN> = heapless::Vec::new();
        padded.extend_from_slice(&[KIND_COMMAND, 0x82, 0x82, 0x00]).unwrap();
        padded.extend_from_slice(&canonical[3..]).unwrap();
        let padded_frame = frame_of(&padded);
        assert!(postcard::from_bytes::<CommandFrame>(&padded[1..]).is_ok(), "postcard alone accepts it");
        assert_eq!(decode_command(&padded_frame), Err(DecodeError::NonCanonical));
    }

    #[test]
    fn a_padded_zigzag_wheel_speed_is_refused_too() {
        let frame = CommandFrame::from_wheel_speeds(1, &[crate::robot::WheelSpeeds::STOP; 3], 0);
        let mut raw = [0; MAX_FRAME_LEN];
        let used = postcard::to_slice(&(KIND_COMMAND, &frame), &mut raw).unwrap().len();
        // Byte 2 is the first wheel speed, 0 (one byte); write it 80 00 instead.
        let mut padded: heapless::Vec<u8, MAX_FRAME_LEN> = heapless::Vec::new();
        padded.extend_from_slice(&raw[..2]).unwrap();
        padded.extend_from_slice(&[0x80, 0x00]).unwrap();
        padded.extend_from_slice(&raw[3..used]).unwrap();
        assert_eq!(decode_command(&frame_of(&padded)), Err(DecodeError::NonCanonical));
    }
}
