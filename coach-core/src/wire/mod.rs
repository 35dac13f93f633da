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

mod decoder;
mod error;
#[cfg(test)]
mod non_canonical_varints;
#[cfg(test)]
mod tests;

pub use decoder::{DecoderStats, FrameDecoder};
pub use error::{DecodeError, EncodeError};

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
