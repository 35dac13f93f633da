//! Splitting a byte stream into frames at their 0x00 delimiters, with counters of what was
//! decoded and rejected.

use super::{DecodeError, MAX_FRAME_LEN, WireMessage};

/// Counters of a [`FrameDecoder`], saturating.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Frames decoded.
    pub frames_ok: u32,
    /// Frames rejected for a CRC mismatch.
    pub rejected_crc: u32,
    /// Frames rejected for invalid COBS.
    pub rejected_cobs: u32,
    /// Runs rejected for being too long.
    pub rejected_oversize: u32,
    /// Frames rejected for any other reason.
    pub rejected_other: u32,
    /// Bytes fed, delimiters included.
    pub bytes: u32,
}

impl DecoderStats {
    /// All counters at zero.
    pub const ZERO: DecoderStats = DecoderStats {
        frames_ok: 0,
        rejected_crc: 0,
        rejected_cobs: 0,
        rejected_oversize: 0,
        rejected_other: 0,
        bytes: 0,
    };

    fn record<T>(&mut self, result: &Result<T, DecodeError>) {
        let counter = match result {
            Ok(_) => &mut self.frames_ok,
            Err(DecodeError::Crc) => &mut self.rejected_crc,
            Err(DecodeError::Cobs) => &mut self.rejected_cobs,
            Err(DecodeError::Oversize) => &mut self.rejected_oversize,
            Err(_) => &mut self.rejected_other,
        };
        *counter = counter.saturating_add(1);
    }
}

/// Splits a byte stream into frames at 0x00 delimiters and decodes them, whatever the chunking.
///
/// Every run of bytes up to a 0x00 is one frame, decoded or rejected; empty runs are skipped
/// silently (a sender may send a 0x00 first to flush). A run longer than `N` is rejected as
/// [`DecodeError::Oversize`] as soon as it overflows, and the bytes up to the next 0x00 are
/// dropped. `N` must be at least [`MAX_FRAME_LEN`] (checked at compile time).
///
/// `FrameDecoder::new()` needs the size spelled out or annotated: `let d: FrameDecoder = ...`.
#[derive(Clone, Debug)]
pub struct FrameDecoder<const N: usize = 64> {
    run: heapless::Vec<u8, N>,
    overflowed: bool,
    stats: DecoderStats,
}

impl<const N: usize> Default for FrameDecoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> FrameDecoder<N> {
    /// A decoder waiting for the start of a frame.
    pub const fn new() -> Self {
        const { assert!(N >= MAX_FRAME_LEN, "FrameDecoder<N> needs N >= MAX_FRAME_LEN") };
        FrameDecoder { run: heapless::Vec::new(), overflowed: false, stats: DecoderStats::ZERO }
    }

    /// Feeds a chunk of the stream, calling `on_frame` with each frame it completes or rejects.
    pub fn feed<T: WireMessage>(&mut self, chunk: &[u8], mut on_frame: impl FnMut(Result<T, DecodeError>)) {
        for &byte in chunk {
            self.stats.bytes = self.stats.bytes.saturating_add(1);
            if byte == 0 {
                if !self.overflowed && !self.run.is_empty() {
                    let result = T::decode(&self.run);
                    self.stats.record(&result);
                    on_frame(result);
                }
                self.run.clear();
                self.overflowed = false;
            } else if !self.overflowed && self.run.push(byte).is_err() {
                self.run.clear();
                self.overflowed = true;
                let result = Err(DecodeError::Oversize);
                self.stats.record(&result);
                on_frame(result);
            }
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> DecoderStats {
        self.stats
    }
}
