//! Reading recordings: fixed bytes, every field back as written, cut and corrupt files, other
//! formats and versions refused.

use super::*;
use crate::recording::format::{Clock, DecisionRecord, InfoRecord, RefereeEventRecord, TeamHeader, TeamRecord};
use crate::recording::writer::RecordingWriter;
use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor};

fn header() -> Header {
    let team = TeamHeader {
        color: TeamColor::Yellow,
        spec: "ball-coach".into(),
        coached: true,
        model: None,
        vision_lead_us: 0,
    };
    Header::new("test", Clock::Simulated, None, vec![team])
}

fn frame(n: u64) -> FrameRecord {
    let x = n as f32 * 0.01;
    let mut raw = RawFrame { ball: Some(RawBall { x, y: -x, vx: 0.5, vy: 0.0 }), ..RawFrame::default() };
    raw.yellow.push(RawRobot { id: 1, x: -x, y: 0.2, orientation: 0.3, ..RawRobot::default() }).unwrap();
    let wheels = [WheelSpeeds { left: x, right: -x }; 3];
    let team = TeamRecord {
        color: TeamColor::Yellow,
        side: Side::Left,
        info: InfoRecord { goals_for: 1, goals_against: 2, time_left: 0.5 },
        decision: n
            .is_multiple_of(2)
            .then(|| DecisionRecord { formation: Formation::OFFENSIVE, outputs: vec![0.1, -0.2, x] }),
        formation: Formation::OFFENSIVE,
        wheels,
        seq: n as u16,
        radio: crate::recording::radio_bytes(n as u16, &wheels),
    };
    let events = vec![RefereeEventRecord { time_s: x, json: "{\"kind\":\"half_time\"}".into() }; (n % 3) as usize];
    FrameRecord { frame: n, time_us: n * 16_667, raw, events, teams: vec![team] }
}

/// The bytes of a recording of `frames` frames, and where each record ends.
fn recording(frames: u64) -> (Vec<u8>, Vec<usize>) {
    let mut w = RecordingWriter::new(Vec::new(), &header()).unwrap();
    let mut ends = vec![w.bytes() as usize];
    for n in 0..frames {
        w.write_frame(&frame(n)).unwrap();
        ends.push(w.bytes() as usize);
    }
    (w.into_inner(), ends)
}

#[test]
fn the_preamble_and_a_header_have_fixed_bytes() {
    let w = RecordingWriter::new(Vec::new(), &Header::new("t", Clock::Wall, None, Vec::new())).unwrap();
    let expected: &[u8] = &[
        b'C', b'O', b'A', b'C', b'H', b'R', b'E', b'C', 2, 0, // magic, format version 2
        7, 0, 0, 0, 190, 105, 80, 25, // payload length, CRC-32
        2, 1, 1, b't', 1, 0, 0, // obs version, wire version, "t", Wall, no sim, no teams
    ];
    assert_eq!(w.into_inner(), expected);
}

#[test]
fn every_field_reads_back_as_written() {
    let (bytes, ends) = recording(6);
    assert_eq!(ends.last(), Some(&bytes.len()));
    let (h, frames, tail) = Recording::from_reader(&bytes[..]).unwrap().read_all().unwrap();
    assert_eq!(h, header());
    assert_eq!(frames, (0..6).map(frame).collect::<Vec<_>>());
    assert_eq!(tail, None);
    assert_eq!(frames[3].score(), Some((1, 2)));
}

#[test]
fn a_recording_cut_anywhere_reads_its_whole_records_before_the_cut() {
    let (bytes, ends) = recording(5);
    for cut in 0..=bytes.len() {
        let opened = Recording::from_reader(&bytes[..cut]);
        if cut < ends[0] {
            let e = opened.unwrap_err();
            assert!(matches!(e, RecordingError::TruncatedHeader { len } if len == cut as u64), "cut {cut}: {e}");
            continue;
        }
        let (_, frames, tail) = opened.unwrap().read_all().unwrap();
        let whole = ends.iter().filter(|&&e| e <= cut).count() - 1;
        assert_eq!(frames, (0..whole as u64).map(frame).collect::<Vec<_>>(), "cut {cut}");
        let ignored = (cut - ends[whole]) as u64;
        let expected = (ignored > 0).then_some(Tail {
            offset: ends[whole] as u64,
            ignored_bytes: ignored,
            reason: TailReason::Torn,
        });
        assert_eq!(tail, expected, "cut {cut}");
    }
}

#[test]
fn a_corrupt_record_is_skipped_and_counted() {
    let (bytes, ends) = recording(4);
    let mut flipped = bytes.clone();
    flipped[ends[2] + 10] ^= 0x40;
    let (_, frames, tail, damage) = Recording::from_reader(&flipped[..]).unwrap().read_all_with_damage().unwrap();
    assert_eq!(frames, [0, 1, 3].map(frame).to_vec());
    assert_eq!(tail, None);
    let skipped = (ends[3] - ends[2]) as u64;
    assert_eq!(
        damage,
        Damage {
            stretches: 1,
            skipped_bytes: skipped,
            frames_lost: 1,
            first: Some((ends[2] as u64, TailReason::BadChecksum))
        }
    );
    let mut long = bytes.clone();
    long[ends[1] + 3] = 0xff;
    let (_, frames, _, damage) = Recording::from_reader(&long[..]).unwrap().read_all_with_damage().unwrap();
    assert_eq!(frames, [0, 2, 3].map(frame).to_vec());
    assert_eq!((damage.frames_lost, damage.first.map(|f| f.1)), (1, Some(TailReason::BadLength)));
    let mut last = bytes.clone();
    last[ends[3] + 12] ^= 1;
    let (_, frames, tail, damage) = Recording::from_reader(&last[..]).unwrap().read_all_with_damage().unwrap();
    assert_eq!((frames.len(), damage.any()), (3, false));
    let ignored = (bytes.len() - ends[3]) as u64;
    assert_eq!(tail, Some(Tail { offset: ends[3] as u64, ignored_bytes: ignored, reason: TailReason::BadChecksum }));
}

#[test]
fn not_a_recording_and_another_version_are_refused() {
    let e = Recording::from_reader(&b"hello, this is not a recording"[..]).unwrap_err();
    assert!(matches!(e, RecordingError::NotARecording), "{e}");
    let (mut bytes, _) = recording(1);
    bytes[8] = 9;
    let e = Recording::from_reader(&bytes[..]).unwrap_err();
    assert!(matches!(e, RecordingError::UnsupportedVersion { found: 9, oldest: 1, supported: 2 }), "{e}");
    assert!(e.to_string().contains("version 9, but this coach reads only versions 1 to 2"), "{e}");
    bytes[8] = 0;
    assert!(matches!(Recording::from_reader(&bytes[..]), Err(RecordingError::UnsupportedVersion { found: 0, .. })));
    let (mut bytes, _) = recording(1);
    bytes[20] ^= 1;
    assert!(matches!(Recording::from_reader(&bytes[..]), Err(RecordingError::CorruptHeader(_))));
}

#[test]
fn a_format_1_recording_is_read_with_no_lead_and_format_2_keeps_the_lead() {
    use crate::recording::format::{MAGIC, RECORD_CRC, encode_record};
    // `header()` in format 1: obs version 2, wire version 1, "test", Simulated, no sim, one team:
    // Yellow, "ball-coach", coached, no model.
    let v1: &[u8] = &[
        2, 1, 4, b't', b'e', b's', b't', 0, 0, 1, 0, 10, b'b', b'a', b'l', b'l', b'-', b'c', b'o', b'a', b'c', b'h', 1,
        0,
    ];
    let led = Header { teams: vec![TeamHeader { vision_lead_us: 33_000, ..header().teams[0].clone() }], ..header() };
    let v2 = [v1, &[0xe8, 0x81, 0x02]].concat();
    assert_eq!(postcard::to_allocvec(&led).unwrap(), v2, "format 2: the same, then the lead (varint 33 000)");
    let (mut old, mut payload) = (MAGIC.to_vec(), Vec::new());
    old.extend_from_slice(&1u16.to_le_bytes());
    old.extend_from_slice(&(v1.len() as u32).to_le_bytes());
    old.extend_from_slice(&RECORD_CRC.checksum(v1).to_le_bytes());
    old.extend_from_slice(v1);
    for n in 0..3 {
        encode_record(&frame(n), &mut payload, &mut old).unwrap();
    }
    let (header_read, frames, tail, damage) = Recording::from_reader(&old[..]).unwrap().read_all_with_damage().unwrap();
    assert_eq!(header_read, header(), "everything but the lead, which format 1 lacks");
    assert_eq!(frames, (0..3).map(frame).collect::<Vec<_>>());
    assert_eq!((tail, damage.any()), (None, false));
    let mut new = RecordingWriter::new(Vec::new(), &led).unwrap();
    new.write_frame(&frame(0)).unwrap();
    let bytes = new.into_inner();
    let read = Recording::from_reader(&bytes[..]).unwrap();
    assert_eq!(read.header().teams[0].vision_lead_us, 33_000, "format 2 keeps it");
}
