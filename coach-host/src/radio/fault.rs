//! Seeded fault injection on a byte stream: bit flips, dropped and duplicated bytes, and writes
//! split into random chunks, the way a bad cable, a noisy radio or a USB bridge mangles them.
//!
//! [`FaultInjector::transform`] takes the bytes of one write and says what reaches the other end
//! and in which chunks, and whether anything was altered (splitting alone alters nothing).
//! [`FaultyWriter`] wraps any [`Write`] with it. The same seed and the same writes give the same
//! faults, so a failing test can be replayed.
//!
//! ```
//! use coach_host::radio::fault::{FaultConfig, FaultInjector};
//! let mut faults = FaultInjector::new(FaultConfig { max_chunk: 4, ..FaultConfig::clean(7) });
//! let out = faults.transform(b"0123456789");
//! assert!(!out.altered && out.bytes == b"0123456789" && out.chunks().all(|c| c.len() <= 4));
//! ```

use std::io::{self, Write};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// What faults to inject, and how often; probabilities are per byte, from 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaultConfig {
    /// Seed of the generator.
    pub seed: u64,
    /// Chance that a byte has one random bit flipped.
    pub bit_flip: f64,
    /// Chance that a byte is dropped.
    pub drop: f64,
    /// Chance that a byte is sent twice.
    pub duplicate: f64,
    /// Writes are split into chunks of 1 to this many bytes; 0 leaves them whole.
    pub max_chunk: usize,
}

impl FaultConfig {
    /// No faults at all: bytes pass unaltered and unsplit.
    pub fn clean(seed: u64) -> Self {
        FaultConfig { seed, bit_flip: 0.0, drop: 0.0, duplicate: 0.0, max_chunk: 0 }
    }
}

/// One write after the faults: the bytes that arrive, in chunks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Faulted {
    /// Every byte that arrives, in order.
    pub bytes: Vec<u8>,
    /// Lengths of the chunks `bytes` arrive in; they add up to `bytes.len()`.
    pub chunk_lens: Vec<usize>,
    /// A byte was flipped, dropped or duplicated.
    pub altered: bool,
}

impl Faulted {
    /// The chunks, in order.
    pub fn chunks(&self) -> impl Iterator<Item = &[u8]> {
        let mut rest = self.bytes.as_slice();
        self.chunk_lens.iter().map(move |&n| {
            let (chunk, tail) = rest.split_at(n.min(rest.len()));
            rest = tail;
            chunk
        })
    }
}

/// A seeded source of byte faults; see the [module docs](self).
#[derive(Clone, Debug)]
pub struct FaultInjector {
    config: FaultConfig,
    rng: Pcg64Mcg,
}

impl FaultInjector {
    /// An injector seeded with `config.seed`; probabilities are clamped to 0..=1 (NaN to 0).
    pub fn new(config: FaultConfig) -> Self {
        let clamp = |p: f64| if p.is_nan() { 0.0 } else { p.clamp(0.0, 1.0) };
        let config = FaultConfig {
            bit_flip: clamp(config.bit_flip),
            drop: clamp(config.drop),
            duplicate: clamp(config.duplicate),
            ..config
        };
        FaultInjector { config, rng: Pcg64Mcg::seed_from_u64(config.seed) }
    }

    /// What arrives of one write of `bytes`.
    pub fn transform(&mut self, bytes: &[u8]) -> Faulted {
        let c = self.config;
        let mut out = Vec::with_capacity(bytes.len() + 4);
        let mut altered = false;
        for &byte in bytes {
            if self.rng.random_bool(c.drop) {
                altered = true;
                continue;
            }
            let mut byte = byte;
            if self.rng.random_bool(c.bit_flip) {
                byte ^= 1 << self.rng.random_range(0..8u32);
                altered = true;
            }
            out.push(byte);
            if self.rng.random_bool(c.duplicate) {
                out.push(byte);
                altered = true;
            }
        }
        let mut chunk_lens = Vec::new();
        let mut left = out.len();
        while left > 0 {
            let n = if c.max_chunk == 0 { left } else { self.rng.random_range(1..=c.max_chunk).min(left) };
            chunk_lens.push(n);
            left -= n;
        }
        Faulted { bytes: out, chunk_lens, altered }
    }
}

/// A [`Write`] whose every write goes through a [`FaultInjector`], one inner write and flush per
/// chunk. A write reports all its bytes taken, whatever the faults dropped.
#[derive(Debug)]
pub struct FaultyWriter<W> {
    inner: W,
    faults: FaultInjector,
    altered_writes: u64,
}

impl<W: Write> FaultyWriter<W> {
    /// Wraps `inner`.
    pub fn new(inner: W, config: FaultConfig) -> Self {
        FaultyWriter { inner, faults: FaultInjector::new(config), altered_writes: 0 }
    }

    /// Writes that had a byte flipped, dropped or duplicated.
    pub fn altered_writes(&self) -> u64 {
        self.altered_writes
    }

    /// The wrapped writer.
    pub fn into_inner(self) -> W {
        self.inner
    }
}

impl<W: Write> Write for FaultyWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let faulted = self.faults.transform(buf);
        self.altered_writes += u64::from(faulted.altered);
        for chunk in faulted.chunks() {
            self.inner.write_all(chunk)?;
            self.inner.flush()?;
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn noisy(seed: u64) -> FaultConfig {
        FaultConfig { seed, bit_flip: 0.02, drop: 0.02, duplicate: 0.02, max_chunk: 5 }
    }

    #[test]
    fn the_same_seed_gives_the_same_faults() {
        let data: Vec<u8> = (0..=255).collect();
        let (mut a, mut b) = (FaultInjector::new(noisy(3)), FaultInjector::new(noisy(3)));
        for _ in 0..10 {
            assert_eq!(a.transform(&data), b.transform(&data));
        }
        assert_ne!(FaultInjector::new(noisy(4)).transform(&data), FaultInjector::new(noisy(3)).transform(&data));
    }

    #[test]
    fn chunks_cover_the_bytes_and_respect_the_bound() {
        let mut f = FaultInjector::new(noisy(1));
        let data = [0x55u8; 300];
        let mut altered = 0;
        for _ in 0..50 {
            let out = f.transform(&data);
            assert_eq!(out.chunk_lens.iter().sum::<usize>(), out.bytes.len());
            assert!(out.chunks().all(|c| (1..=5).contains(&c.len())));
            assert_eq!(out.chunks().flatten().copied().collect::<Vec<_>>(), out.bytes);
            altered += usize::from(out.altered);
            if !out.altered {
                assert_eq!(out.bytes, data);
            }
        }
        assert!(altered > 40, "300 bytes at 6 % each are nearly always altered: {altered}");
    }

    #[test]
    fn each_fault_kind_does_what_it_says() {
        let data = [0u8; 1000];
        let only = |c: FaultConfig| FaultInjector::new(c).transform(&data);
        let drops = only(FaultConfig { drop: 1.0, ..FaultConfig::clean(0) });
        assert!(drops.bytes.is_empty() && drops.altered && drops.chunk_lens.is_empty());
        let dups = only(FaultConfig { duplicate: 1.0, ..FaultConfig::clean(0) });
        assert_eq!(dups.bytes.len(), 2000);
        let flips = only(FaultConfig { bit_flip: 1.0, ..FaultConfig::clean(0) });
        assert!(flips.bytes.iter().all(|b| b.count_ones() == 1));
        let nan = only(FaultConfig { drop: f64::NAN, bit_flip: -1.0, duplicate: 0.0, ..FaultConfig::clean(0) });
        assert!(!nan.altered && nan.chunk_lens == [1000]);
    }

    #[test]
    fn the_writer_reports_whole_writes_and_counts_altered_ones() {
        let mut w = FaultyWriter::new(Vec::new(), FaultConfig { max_chunk: 3, ..FaultConfig::clean(9) });
        assert_eq!(w.write(b"abcdefgh").unwrap(), 8);
        assert_eq!(w.altered_writes(), 0);
        assert_eq!(w.into_inner(), b"abcdefgh");
        let mut w = FaultyWriter::new(Vec::new(), FaultConfig { drop: 1.0, ..FaultConfig::clean(9) });
        assert_eq!(w.write(b"abc").unwrap(), 3);
        assert_eq!((w.altered_writes(), w.into_inner().len()), (1, 0));
    }
}
