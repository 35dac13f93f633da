//! Why bytes could not be decoded into a frame, or a frame encoded: flat enums, one variant a
//! cause.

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
    /// The output buffer is shorter than the encoded frame ([`MAX_FRAME_LEN`](super::MAX_FRAME_LEN) always suffices).
    BufferTooSmall,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("output buffer too small for the frame")
    }
}

impl core::error::Error for EncodeError {}
