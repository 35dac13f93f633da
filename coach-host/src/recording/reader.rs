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
use super::format::{
    FORMAT_VERSION, FrameRecord, Header, HeaderV1, MAGIC, MAX_RECORD_LEN, OLDEST_FORMAT_VERSION, RECORD_CRC,
    RECORD_PREFIX_LEN,
};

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
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&found) {
            return Err(RecordingError::UnsupportedVersion {
                found,
                oldest: OLDEST_FORMAT_VERSION,
                supported: FORMAT_VERSION,
            });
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
        let header = if found == OLDEST_FORMAT_VERSION {
            decode_exact::<HeaderV1>(&rec.buf).map(Header::from)
        } else {
            decode_exact(&rec.buf)
        };
        rec.header = header.ok_or(RecordingError::CorruptHeader("undecodable header"))?;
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
mod damaged_records;
#[cfg(test)]
mod tests;
