//! Writing a recording: the preamble and header once, then one record per frame, each written
//! with a single `write` call and flushed at once, so a killed process loses at most the frame
//! it was writing (which readers then detect as a torn tail).

use std::fs::File;
use std::io::Write;
use std::path::Path;

use super::RecordingError;
use super::format::{FORMAT_VERSION, FrameRecord, Header, MAGIC, encode_record};

/// Appends records to a recording.
#[derive(Debug)]
pub struct RecordingWriter<W: Write> {
    out: W,
    payload: Vec<u8>,
    framed: Vec<u8>,
    frames: u64,
    bytes: u64,
}

impl RecordingWriter<File> {
    /// Creates (or truncates) the file at `path` and writes the header.
    pub fn create(path: &Path, header: &Header) -> Result<RecordingWriter<File>, RecordingError> {
        RecordingWriter::new(File::create(path)?, header)
    }
}

impl<W: Write> RecordingWriter<W> {
    /// Writes the preamble and `header` to `out`.
    pub fn new(out: W, header: &Header) -> Result<RecordingWriter<W>, RecordingError> {
        let mut w = RecordingWriter { out, payload: Vec::new(), framed: Vec::new(), frames: 0, bytes: 0 };
        w.framed.extend_from_slice(&MAGIC);
        w.framed.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        encode_record(header, &mut w.payload, &mut w.framed)?;
        w.emit()?;
        Ok(w)
    }

    /// Appends one frame and flushes it.
    pub fn write_frame(&mut self, frame: &FrameRecord) -> Result<(), RecordingError> {
        encode_record(frame, &mut self.payload, &mut self.framed)?;
        self.emit()?;
        self.frames += 1;
        Ok(())
    }

    fn emit(&mut self) -> Result<(), RecordingError> {
        self.out.write_all(&self.framed)?;
        self.out.flush()?;
        self.bytes += self.framed.len() as u64;
        self.framed.clear();
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Bytes written so far, preamble and header included.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// The destination.
    pub fn into_inner(self) -> W {
        self.out
    }
}
