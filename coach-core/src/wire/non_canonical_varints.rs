//! Regression (hardening issue, defect 5): postcard decodes a varint with needless continuation
//! bytes to the same value, so `seq` 258 written `82 82 00` instead of `82 02` decoded to the
//! same command frame (the CRC being computed over the padded bytes). A frame must have exactly
//! one encoding: the decoder re-encodes what it read and refuses any other bytes.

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
