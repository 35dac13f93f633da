//! Golden frames, round trips and rejections of the wire format, by example and by property.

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
fn feed_split<T: WireMessage>(dec: &mut FrameDecoder, stream: &[u8], sizes: &[usize]) -> Vec<Result<T, DecodeError>> {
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
