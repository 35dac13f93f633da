//! Reading a recording: the header at once, then the frames one by one as an iterator.
//!
//! A damaged record (a CRC mismatch, a length over [`MAX_RECORD_LEN`], a payload that is not a
//! frame record) does not end the frames: the reader skips forward byte by byte to the next whole
//! record and reads on from there, and [`Recording::damage`] counts the damaged stretches, the
//! bytes skipped and the frames lost (from the frame numbers either side). When no whole record
//! follows, the frames end before the damage and [`Recording::tail`] says how many bytes were
//! ignored and why; a file cut inside its last record (the writer was killed) ends the same way
//! with [`TailReason::Torn`]. A search gives up after [`MAX_RESYNC_BYTES`] without a whole record,
//! so endless input after a bad record is not read forever. Only I/O failures are iterator errors.
//! No input bytes make a reader panic, and a reader never holds more than [`MAX_RECORD_LEN`] plus
//! one read's worth of bytes.

use std::fs::File;
use std::io::{self, BufReader, Read};
use std::path::Path;

use serde::de::DeserializeOwned;

use super::RecordingError;
use super::format::{FORMAT_VERSION, FrameRecord, Header, MAGIC, MAX_RECORD_LEN, RECORD_CRC, RECORD_PREFIX_LEN};

/// Bytes a reader skips looking for a whole record after a damaged one before it gives up.
pub const MAX_RESYNC_BYTES: u64 = 4 * MAX_RECORD_LEN as u64;

/// Why the frames ended before the end of the file, or why a stretch was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TailReason {
    /// The file ends inside a record: the writer was stopped while writing it.
    Torn,
    /// A record's length is beyond what the format allows.
    BadLength,
    /// A record's CRC does not match its payload.
    BadChecksum,
    /// A record's payload is not a frame record.
    Undecodable,
}

impl std::fmt::Display for TailReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TailReason::Torn => "torn last record",
            TailReason::BadLength => "corrupt record length",
            TailReason::BadChecksum => "record checksum mismatch",
            TailReason::Undecodable => "undecodable record",
        })
    }
}

/// What was left unread at the end of a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tail {
    /// Byte offset of the first byte ignored.
    pub offset: u64,
    /// Bytes ignored, from `offset` on (to the end of the file, or to where the search for a whole
    /// record gave up).
    pub ignored_bytes: u64,
    /// Why.
    pub reason: TailReason,
}

/// The damaged stretches a reader skipped between whole records.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Damage {
    /// Stretches skipped.
    pub stretches: u64,
    /// Bytes skipped in them.
    pub skipped_bytes: u64,
    /// Frames missing across them, from the frame numbers on either side.
    pub frames_lost: u64,
    /// Offset and reason of the first stretch.
    pub first: Option<(u64, TailReason)>,
}

impl Damage {
    /// Whether anything was skipped.
    pub fn any(&self) -> bool {
        self.stretches > 0
    }
}

/// Bytes read ahead of the current position, so that a damaged record can be searched past.
#[derive(Debug)]
struct Lookahead<R> {
    input: R,
    buf: Vec<u8>,
    start: usize,
    ended: bool,
}

impl<R: Read> Lookahead<R> {
    /// The next `n` bytes from the current position (fewer only where the input ends). Reads
    /// exactly what is missing, so it never waits on a live stream for bytes it does not need.
    fn peek(&mut self, n: usize) -> io::Result<&[u8]> {
        let available = self.buf.len() - self.start;
        if available < n && !self.ended {
            if self.start > 0 {
                self.buf.drain(..self.start);
                self.start = 0;
            }
            let need = n - available;
            let got = (&mut self.input).take(need as u64).read_to_end(&mut self.buf)?;
            self.ended = got < need;
        }
        let end = self.buf.len().min(self.start.saturating_add(n));
        Ok(self.buf.get(self.start..end).unwrap_or_default())
    }

    /// Moves the current position `n` bytes on (at most to what was read).
    fn consume(&mut self, n: usize) {
        self.start = self.start.saturating_add(n).min(self.buf.len());
    }
}

/// What the bytes at the current position hold.
enum Framed {
    /// Nothing: the input ended exactly here.
    End,
    /// A whole record whose CRC matches, `len` bytes with its prefix; its payload is in the buffer.
    Whole(usize),
    /// Not a whole record.
    Bad(TailReason),
}

fn decode_exact<T: DeserializeOwned>(payload: &[u8]) -> Option<T> {
    match postcard::take_from_bytes::<T>(payload) {
        Ok((value, [])) => Some(value),
        _ => None,
    }
}

/// A damaged stretch being searched past.
#[derive(Clone, Copy, Debug)]
struct Search {
    offset: u64,
    reason: TailReason,
    skipped: u64,
}

/// An open recording: its header, and its frames as an iterator.
#[derive(Debug)]
pub struct Recording<R: Read = BufReader<File>> {
    input: Lookahead<R>,
    header: Header,
    offset: u64,
    frames: u64,
    last_frame: Option<u64>,
    tail: Option<Tail>,
    damage: Damage,
    done: bool,
    buf: Vec<u8>,
}

impl Recording<BufReader<File>> {
    /// Opens the recording at `path` and reads its header.
    pub fn open(path: &Path) -> Result<Recording<BufReader<File>>, RecordingError> {
        Recording::from_reader(BufReader::new(File::open(path)?))
    }
}

impl<R: Read> Recording<R> {
    /// Reads the preamble and the header from `input`.
    pub fn from_reader(input: R) -> Result<Recording<R>, RecordingError> {
        let mut input = Lookahead { input, buf: Vec::new(), start: 0, ended: false };
        let preamble_len = MAGIC.len() + 2;
        let got = input.peek(preamble_len)?;
        let n = got.len();
        let magic_seen = got.get(..MAGIC.len().min(n)).unwrap_or_default();
        if !MAGIC.starts_with(magic_seen) {
            return Err(RecordingError::NotARecording);
        }
        let (Some(&v0), Some(&v1)) = (got.get(MAGIC.len()), got.get(MAGIC.len() + 1)) else {
            return Err(RecordingError::TruncatedHeader { len: n as u64 });
        };
        let found = u16::from_le_bytes([v0, v1]);
        if found != FORMAT_VERSION {
            return Err(RecordingError::UnsupportedVersion { found, supported: FORMAT_VERSION });
        }
        input.consume(preamble_len);
        let mut rec = Recording {
            input,
            header: Header::new("", super::format::Clock::Simulated, None, Vec::new()),
            offset: preamble_len as u64,
            frames: 0,
            last_frame: None,
            tail: None,
            damage: Damage::default(),
            done: false,
            buf: Vec::new(),
        };
        match rec.read_framed()? {
            Framed::Whole(len) => rec.advance(len),
            Framed::End | Framed::Bad(TailReason::Torn) => {
                // The input ended inside the header record, so this peek returns all that is left.
                let rest = rec.input.peek(RECORD_PREFIX_LEN + MAX_RECORD_LEN as usize)?.len();
                return Err(RecordingError::TruncatedHeader { len: rec.offset + rest as u64 });
            }
            Framed::Bad(TailReason::BadLength) => return Err(RecordingError::CorruptHeader("impossible length")),
            Framed::Bad(_) => return Err(RecordingError::CorruptHeader("checksum mismatch")),
        }
        rec.header = decode_exact(&rec.buf).ok_or(RecordingError::CorruptHeader("undecodable header"))?;
        Ok(rec)
    }

    fn advance(&mut self, n: usize) {
        self.input.consume(n);
        self.offset += n as u64;
    }

    /// Reads the record at the current position into `self.buf`, consuming nothing.
    fn read_framed(&mut self) -> io::Result<Framed> {
        let prefix = self.input.peek(RECORD_PREFIX_LEN)?;
        let [l0, l1, l2, l3, c0, c1, c2, c3] = match prefix {
            [] => return Ok(Framed::End),
            [a, b, c, d, e, f, g, h] => [*a, *b, *c, *d, *e, *f, *g, *h],
            _ => return Ok(Framed::Bad(TailReason::Torn)),
        };
        let len = u32::from_le_bytes([l0, l1, l2, l3]);
        let crc = u32::from_le_bytes([c0, c1, c2, c3]);
        if len > MAX_RECORD_LEN {
            return Ok(Framed::Bad(TailReason::BadLength));
        }
        let total = RECORD_PREFIX_LEN + len as usize;
        let record = self.input.peek(total)?;
        let Some(payload) = record.get(RECORD_PREFIX_LEN..total) else {
            return Ok(Framed::Bad(TailReason::Torn));
        };
        if RECORD_CRC.checksum(payload) != crc {
            return Ok(Framed::Bad(TailReason::BadChecksum));
        }
        self.buf.clear();
        self.buf.extend_from_slice(payload);
        Ok(Framed::Whole(total))
    }

    /// The frame record at the current position, if a whole one is there.
    fn frame_here(&mut self) -> io::Result<Result<(FrameRecord, usize), Option<TailReason>>> {
        Ok(match self.read_framed()? {
            Framed::End => Err(None),
            Framed::Bad(reason) => Err(Some(reason)),
            Framed::Whole(len) => match decode_exact::<FrameRecord>(&self.buf) {
                Some(frame) => Ok((frame, len)),
                None => Err(Some(TailReason::Undecodable)),
            },
        })
    }

    fn next_frame(&mut self) -> io::Result<Option<FrameRecord>> {
        let mut search: Option<Search> = None;
        loop {
            match self.frame_here()? {
                Ok((frame, len)) => {
                    if let Some(s) = search {
                        self.note_damage(s, &frame);
                    }
                    self.advance(len);
                    self.frames += 1;
                    self.last_frame = Some(frame.frame);
                    return Ok(Some(frame));
                }
                Err(None) => {
                    if let Some(s) = search {
                        self.tail = Some(Tail { offset: s.offset, ignored_bytes: s.skipped, reason: s.reason });
                    }
                    return Ok(None);
                }
                Err(Some(reason)) => {
                    let s = search.get_or_insert(Search { offset: self.offset, reason, skipped: 0 });
                    if s.skipped >= MAX_RESYNC_BYTES {
                        self.tail = Some(Tail { offset: s.offset, ignored_bytes: s.skipped, reason: s.reason });
                        return Ok(None);
                    }
                    s.skipped += 1;
                    self.advance(1);
                }
            }
        }
    }

    fn note_damage(&mut self, search: Search, found: &FrameRecord) {
        let d = &mut self.damage;
        d.stretches += 1;
        d.skipped_bytes += search.skipped;
        let expected = self.last_frame.map_or(0, |f| f.saturating_add(1));
        d.frames_lost += found.frame.saturating_sub(expected);
        d.first.get_or_insert((search.offset, search.reason));
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Frames read so far.
    pub fn frames_read(&self) -> u64 {
        self.frames
    }

    /// Bytes read so far, up to the end of the last frame or stretch skipped.
    pub fn bytes_read(&self) -> u64 {
        self.offset
    }

    /// Once the frames are exhausted: the torn or damaged tail they stopped before, if any.
    pub fn tail(&self) -> Option<Tail> {
        self.tail
    }

    /// The damaged stretches skipped so far between whole records.
    pub fn damage(&self) -> Damage {
        self.damage
    }

    /// Reads every remaining frame; returns them with the tail they stopped before.
    pub fn read_all(self) -> Result<(Header, Vec<FrameRecord>, Option<Tail>), RecordingError> {
        let (header, frames, tail, _) = self.read_all_with_damage()?;
        Ok((header, frames, tail))
    }

    /// Reads every remaining frame; returns them with the tail and the damage skipped.
    pub fn read_all_with_damage(mut self) -> Result<(Header, Vec<FrameRecord>, Option<Tail>, Damage), RecordingError> {
        let mut frames = Vec::new();
        for frame in &mut self {
            frames.push(frame?);
        }
        Ok((self.header, frames, self.tail, self.damage))
    }
}

impl<R: Read> Iterator for Recording<R> {
    type Item = Result<FrameRecord, RecordingError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.next_frame() {
            Ok(Some(frame)) => Some(Ok(frame)),
            Ok(None) => {
                self.done = true;
                None
            }
            Err(e) => {
                self.done = true;
                Some(Err(e.into()))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::format::{Clock, DecisionRecord, InfoRecord, RefereeEventRecord, TeamHeader, TeamRecord};
    use crate::recording::writer::RecordingWriter;
    use coach_core::field::Side;
    use coach_core::formation::Formation;
    use coach_core::robot::WheelSpeeds;
    use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor};

    fn header() -> Header {
        let team = TeamHeader { color: TeamColor::Yellow, spec: "ball-coach".into(), coached: true, model: None };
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
            b'C', b'O', b'A', b'C', b'H', b'R', b'E', b'C', 1, 0, // magic, format version 1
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
        assert_eq!(
            tail,
            Some(Tail { offset: ends[3] as u64, ignored_bytes: ignored, reason: TailReason::BadChecksum })
        );
    }

    #[test]
    fn not_a_recording_and_another_version_are_refused() {
        let e = Recording::from_reader(&b"hello, this is not a recording"[..]).unwrap_err();
        assert!(matches!(e, RecordingError::NotARecording), "{e}");
        let (mut bytes, _) = recording(1);
        bytes[8] = 9;
        let e = Recording::from_reader(&bytes[..]).unwrap_err();
        assert!(matches!(e, RecordingError::UnsupportedVersion { found: 9, supported: 1 }), "{e}");
        assert!(e.to_string().contains("version 9"), "{e}");
        let (mut bytes, _) = recording(1);
        bytes[20] ^= 1;
        assert!(matches!(Recording::from_reader(&bytes[..]), Err(RecordingError::CorruptHeader(_))));
    }
}

/// Regression (hardening issue, defects 7 and 8): one flipped bit ended the frames at the
/// damaged record (a median 1 098 of 2 400 frames lost) and the tools still exited 0; and after a
/// bad record the reader copied the rest of its input to nowhere, so `cat m.log /dev/zero |
/// coach replay /dev/stdin` never ended.
#[cfg(test)]
mod damaged_records {
    use super::*;
    use crate::recording::format::Clock;
    use crate::recording::writer::RecordingWriter;

    fn bytes(frames: u64) -> (Vec<u8>, Vec<usize>) {
        let header = Header::new("test", Clock::Simulated, None, Vec::new());
        let mut w = RecordingWriter::new(Vec::new(), &header).unwrap();
        let mut ends = vec![w.bytes() as usize];
        for n in 0..frames {
            let f =
                FrameRecord { frame: n, time_us: n * 16_667, raw: Default::default(), events: vec![], teams: vec![] };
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
            let (_, frames, tail, damage) =
                Recording::from_reader(&damaged[..]).unwrap().read_all_with_damage().unwrap();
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
}
