//! Regression (hardening issue, defects 7 and 8): one flipped bit ended the frames at the
//! damaged record (a median 1 098 of 2 400 frames lost) and the tools still exited 0; and after a
//! bad record the reader copied the rest of its input to nowhere, so `cat m.log /dev/zero |
//! coach replay /dev/stdin` never ended.

use super::*;
use crate::recording::format::Clock;
use crate::recording::writer::RecordingWriter;

fn bytes(frames: u64) -> (Vec<u8>, Vec<usize>) {
    let header = Header::new("test", Clock::Simulated, None, Vec::new());
    let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
    let mut ends = vec![w.bytes() as usize];
    for n in 0..frames {
        let f = FrameRecord { frame: n, time_us: n * 16_667, raw: Default::default(), events: vec![], teams: vec![] };
        w.write_frame(&f).unwrap();
        ends.push(w.bytes() as usize);
    }
    (w.into_inner(), ends)
}

#[test]
fn a_flipped_bit_loses_one_frame_not_the_rest() {
    let (clean, ends) = bytes(200);
    for record in [0usize, 57, 199] {
        let mut damaged = clean.clone();
        damaged[(ends[record] + ends[record + 1]) / 2] ^= 0x10;
        let (_, frames, tail, damage) = Recording::from_reader(&damaged[..]).unwrap().read_all_with_damage().unwrap();
        assert_eq!(frames.len(), 199, "record {record}");
        assert!(frames.iter().all(|f| f.frame != record as u64));
        if record == 199 {
            assert_eq!(tail.map(|t| t.reason), Some(TailReason::BadChecksum));
        } else {
            assert_eq!((damage.stretches, damage.frames_lost, tail), (1, 1, None), "record {record}");
        }
    }
}

#[test]
fn endless_input_after_a_bad_record_is_not_read_forever() {
    let (clean, _) = bytes(10);
    let endless = (&clean[..]).chain(std::io::repeat(0));
    let mut recording = Recording::from_reader(endless).unwrap();
    let frames = recording.by_ref().count();
    assert_eq!(frames, 10);
    let tail = recording.tail().unwrap();
    assert_eq!((tail.offset, tail.ignored_bytes), (clean.len() as u64, MAX_RESYNC_BYTES));
    assert_eq!(tail.reason, TailReason::Undecodable);
}
