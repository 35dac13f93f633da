//! Reading a recording: the header at once, then the frames one by one as an iterator.
//!
//! The iterator stops cleanly at the end of the file, or before a torn or corrupt record (a cut
//! length prefix or payload, a length over [`MAX_RECORD_LEN`], a CRC mismatch, a payload that is
//! not a frame record); [`Recording::tail`] then says how many bytes were ignored and why. Only
//! I/O failures are iterator errors. No input bytes make a reader panic, and a reader never
//! allocates more than [`MAX_RECORD_LEN`] for one record.

use std::fs::File;
use std::io::{self, BufReader, Read};
use std::path::Path;

use serde::de::DeserializeOwned;

use super::RecordingError;
use super::format::{FORMAT_VERSION, FrameRecord, Header, MAGIC, MAX_RECORD_LEN, RECORD_CRC, RECORD_PREFIX_LEN};

/// Why the frames ended before the end of the file.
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
    /// Bytes ignored, from `offset` to the end of the file.
    pub ignored_bytes: u64,
    /// Why.
    pub reason: TailReason,
}

/// An open recording: its header, and its frames as an iterator.
#[derive(Debug)]
pub struct Recording<R: Read = BufReader<File>> {
    input: R,
    header: Header,
    offset: u64,
    frames: u64,
    tail: Option<Tail>,
    done: bool,
    buf: Vec<u8>,
}

impl Recording<BufReader<File>> {
    /// Opens the recording at `path` and reads its header.
    pub fn open(path: &Path) -> Result<Recording<BufReader<File>>, RecordingError> {
        Recording::from_reader(BufReader::new(File::open(path)?))
    }
}

/// Reads until `buf` is full or the input ends; returns the bytes read.
fn read_up_to<R: Read>(input: &mut R, buf: &mut [u8]) -> io::Result<usize> {
    let mut n = 0;
    while let Some(rest) = buf.get_mut(n..).filter(|r| !r.is_empty()) {
        match input.read(rest) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// What reading one framed record gave.
enum Framed {
    /// The input ended exactly at a record boundary.
    End,
    /// A whole record whose CRC matches; its payload is in the buffer.
    Whole,
    /// A torn or corrupt record: why, and the bytes of it already consumed.
    Bad(TailReason, u64),
}

fn decode_exact<T: DeserializeOwned>(payload: &[u8]) -> Option<T> {
    match postcard::take_from_bytes::<T>(payload) {
        Ok((value, [])) => Some(value),
        _ => None,
    }
}

impl<R: Read> Recording<R> {
    /// Reads the preamble and the header from `input`.
    pub fn from_reader(mut input: R) -> Result<Recording<R>, RecordingError> {
        let mut preamble = [0u8; MAGIC.len() + 2];
        let n = read_up_to(&mut input, &mut preamble)?;
        let got = preamble.get(..n).unwrap_or_default();
        let magic_seen = got.get(..MAGIC.len().min(n)).unwrap_or_default();
        if !MAGIC.starts_with(magic_seen) {
            return Err(RecordingError::NotARecording);
        }
        let [.., v0, v1] = preamble;
        if n < preamble.len() {
            return Err(RecordingError::TruncatedHeader { len: n as u64 });
        }
        let found = u16::from_le_bytes([v0, v1]);
        if found != FORMAT_VERSION {
            return Err(RecordingError::UnsupportedVersion { found, supported: FORMAT_VERSION });
        }
        let mut rec = Recording {
            input,
            header: Header::new("", super::format::Clock::Simulated, None, Vec::new()),
            offset: preamble.len() as u64,
            frames: 0,
            tail: None,
            done: false,
            buf: Vec::new(),
        };
        match rec.read_framed()? {
            Framed::Whole => {}
            Framed::End | Framed::Bad(TailReason::Torn, _) => {
                return Err(RecordingError::TruncatedHeader { len: rec.offset });
            }
            Framed::Bad(TailReason::BadLength, _) => return Err(RecordingError::CorruptHeader("impossible length")),
            Framed::Bad(_, _) => return Err(RecordingError::CorruptHeader("checksum mismatch")),
        }
        rec.header = decode_exact(&rec.buf).ok_or(RecordingError::CorruptHeader("undecodable header"))?;
        Ok(rec)
    }

    /// Reads one framed record into `self.buf`, advancing `self.offset` past what it consumed.
    fn read_framed(&mut self) -> io::Result<Framed> {
        let mut prefix = [0u8; RECORD_PREFIX_LEN];
        let n = read_up_to(&mut self.input, &mut prefix)?;
        self.offset += n as u64;
        if n == 0 {
            return Ok(Framed::End);
        }
        if n < RECORD_PREFIX_LEN {
            return Ok(Framed::Bad(TailReason::Torn, n as u64));
        }
        let [l0, l1, l2, l3, c0, c1, c2, c3] = prefix;
        let len = u32::from_le_bytes([l0, l1, l2, l3]);
        let crc = u32::from_le_bytes([c0, c1, c2, c3]);
        if len > MAX_RECORD_LEN {
            return Ok(Framed::Bad(TailReason::BadLength, n as u64));
        }
        self.buf.resize(len as usize, 0);
        let got = read_up_to(&mut self.input, &mut self.buf)?;
        self.offset += got as u64;
        let consumed = (n + got) as u64;
        if got < self.buf.len() {
            return Ok(Framed::Bad(TailReason::Torn, consumed));
        }
        if RECORD_CRC.checksum(&self.buf) != crc {
            return Ok(Framed::Bad(TailReason::BadChecksum, consumed));
        }
        Ok(Framed::Whole)
    }

    /// Ends the frames at a bad record that started `consumed` bytes back.
    fn stop_at(&mut self, reason: TailReason, consumed: u64) -> io::Result<()> {
        let rest = io::copy(&mut self.input, &mut io::sink())?;
        let offset = self.offset - consumed;
        self.offset += rest;
        self.tail = Some(Tail { offset, ignored_bytes: consumed + rest, reason });
        Ok(())
    }

    fn next_frame(&mut self) -> io::Result<Option<FrameRecord>> {
        match self.read_framed()? {
            Framed::End => Ok(None),
            Framed::Bad(reason, consumed) => {
                self.stop_at(reason, consumed)?;
                Ok(None)
            }
            Framed::Whole => match decode_exact::<FrameRecord>(&self.buf) {
                Some(frame) => {
                    self.frames += 1;
                    Ok(Some(frame))
                }
                None => {
                    let consumed = (RECORD_PREFIX_LEN + self.buf.len()) as u64;
                    self.stop_at(TailReason::Undecodable, consumed)?;
                    Ok(None)
                }
            },
        }
    }

    /// The header.
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// Frames read so far.
    pub fn frames_read(&self) -> u64 {
        self.frames
    }

    /// Bytes read so far (all of them once the frames are exhausted).
    pub fn bytes_read(&self) -> u64 {
        self.offset
    }

    /// Once the frames are exhausted: the torn or corrupt tail they stopped before, if any.
    pub fn tail(&self) -> Option<Tail> {
        self.tail
    }

    /// Reads every remaining frame; returns them with the tail they stopped before.
    pub fn read_all(mut self) -> Result<(Header, Vec<FrameRecord>, Option<Tail>), RecordingError> {
        let mut frames = Vec::new();
        for frame in &mut self {
            frames.push(frame?);
        }
        Ok((self.header, frames, self.tail))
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
            7, 0, 0, 0, 0x23, 0x73, 0xb8, 0x28, // payload length, CRC-32
            1, 1, 1, b't', 1, 0, 0, // obs version, wire version, "t", Wall, no sim, no teams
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
    fn a_corrupt_record_ends_the_frames_and_is_reported() {
        let (bytes, ends) = recording(4);
        let mut flipped = bytes.clone();
        flipped[ends[2] + 10] ^= 0x40;
        let (_, frames, tail) = Recording::from_reader(&flipped[..]).unwrap().read_all().unwrap();
        assert_eq!(frames.len(), 2);
        let ignored = (bytes.len() - ends[2]) as u64;
        assert_eq!(
            tail,
            Some(Tail { offset: ends[2] as u64, ignored_bytes: ignored, reason: TailReason::BadChecksum })
        );
        let mut long = bytes.clone();
        long[ends[1] + 3] = 0xff;
        let (_, frames, tail) = Recording::from_reader(&long[..]).unwrap().read_all().unwrap();
        assert_eq!((frames.len(), tail.map(|t| t.reason)), (1, Some(TailReason::BadLength)));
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
