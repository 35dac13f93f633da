//! `coach bench radio`: latency from a command handed to the [`RadioLink`] to the firmware
//! applying it, through a pseudo-terminal, with firmware-sim's harness served in-process.
//!
//! One command a tick at 60 Hz (wheel speeds that vary like a match's), timed from just before
//! [`RadioLink::send`] to the harness reporting the frame applied (both read the same monotonic
//! clock). A pseudo-terminal moves bytes as fast as the kernel copies them, whatever the baud rate
//! set on it, so the report also gives the time the frame's bytes take on a real wire at that rate
//! (bytes × 10 bits / baud, 8N1) and adds it to the p99.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use anyhow::Result;
use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, WireMessage};
use firmware_sim::StationConfig;
use firmware_sim::harness::{self, Harness, HarnessEvent, MonotonicClock, PtyEndpoint};
use serde::Serialize;

use super::address::{MAX_BAUD, RadioAddress};
use super::link::{LinkConfig, RadioLink};
use super::run_error::RadioRunError;
use crate::bench::measure::quantile;

/// Arguments of `coach bench radio`.
#[derive(Debug, clap::Args)]
pub struct BenchRadioArgs {
    /// Baud rate set on the pseudo-terminal, and used for the wire-time figure.
    #[arg(long, default_value_t = 115_200, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_BAUD)))]
    pub baud: u32,
    /// Commands to send, one a tick (36 000 is 10 minutes).
    #[arg(long, default_value_t = 3_600, value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: u64,
    /// Ticks per second.
    #[arg(long, default_value_t = 60, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub rate_hz: u32,
    /// Print the report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// What `coach bench radio` measured; times in µs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RadioBenchReport {
    /// Baud rate.
    pub baud: u32,
    /// Commands handed to the link.
    pub frames: u64,
    /// Of those, applied by the firmware.
    pub applied: u64,
    /// Handed to the link and never applied.
    pub lost: u64,
    /// Acknowledged back to the link.
    pub acked: u64,
    /// Dropped because the link's channel was full.
    pub dropped_full: u64,
    /// Frames the firmware rejected (CRC and the like).
    pub rejected: u32,
    /// Mean bytes a frame on the wire, leading delimiter included.
    pub bytes_per_frame: f64,
    /// Time a mean frame's bytes take on a real wire at `baud`, 8N1.
    pub wire_us: f64,
    /// Handed → applied over the pseudo-terminal: median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Slowest.
    pub max_us: f64,
    /// p99 plus the wire time: the figure a real radio at this rate would give.
    pub p99_plus_wire_us: f64,
    /// Mean round-trip time (write → reply read), from the link.
    pub rtt_mean_us: Option<f64>,
    /// Wall-clock length of the run, s.
    pub seconds: f64,
}

/// Runs the benchmark: see the [module docs](self).
pub fn measure(baud: u32, frames: u64, rate_hz: u32) -> Result<RadioBenchReport, RadioRunError> {
    let harness_failed = |what: &'static str| move |cause| RadioRunError::Harness { what, cause };
    let endpoint = PtyEndpoint::open().map_err(harness_failed("cannot make a pseudo-terminal pair"))?;
    let address = RadioAddress::new(endpoint.device(), baud);
    let mut harness = Harness::new(StationConfig::default(), MonotonicClock::new());
    let (applied_tx, applied_rx) = crossbeam_channel::unbounded();
    harness.on_event(move |event| {
        if let HarnessEvent::Applied(a) = event {
            let _ = applied_tx.send((a.seq, Instant::now()));
        }
    });
    let served = harness::spawn(endpoint, harness).map_err(RadioRunError::Spawn)?;
    let link = RadioLink::open(&address, LinkConfig::default())?;
    let period = Duration::from_secs_f64(1.0 / f64::from(rate_hz.max(1)));
    let mut handed: HashMap<u16, Instant> = HashMap::new();
    let mut latencies = Vec::with_capacity(usize::try_from(frames).unwrap_or(0));
    let mut bytes = 0u64;
    let mut take = |seq: u16, at: Instant, handed: &mut HashMap<u16, Instant>| {
        if let Some(t) = handed.remove(&seq) {
            latencies.push(at.saturating_duration_since(t));
        }
    };
    let start = Instant::now();
    for i in 0..frames {
        let next = start + period.mul_f64(i as f64);
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
        let wheels = match_like_wheels(i);
        let t = Instant::now();
        let seq = link.send(&wheels);
        handed.insert(seq, t);
        bytes += CommandFrame::from_wheel_speeds(seq, &wheels, 0).encode_vec().len() as u64 + 1;
        while let Ok((seq, at)) = applied_rx.try_recv() {
            take(seq, at, &mut handed);
        }
    }
    let deadline = Instant::now() + Duration::from_millis(500);
    while !handed.is_empty() {
        let Ok((seq, at)) = applied_rx.recv_deadline(deadline) else { break };
        take(seq, at, &mut handed);
    }
    let seconds = start.elapsed().as_secs_f64();
    let stats = link.close()?;
    let station = served.close().map_err(harness_failed("the firmware-sim harness failed"))?;
    latencies.sort_unstable();
    let us = |d: Duration| d.as_secs_f64() * 1e6;
    let bytes_per_frame = bytes as f64 / frames.max(1) as f64;
    let wire_us = address.wire_time_us(bytes_per_frame);
    let p99_us = us(quantile(&latencies, 0.99));
    Ok(RadioBenchReport {
        baud,
        frames,
        applied: latencies.len() as u64,
        lost: frames - latencies.len() as u64,
        // The stop frame close() sends is acknowledged too.
        acked: stats.frames_acked.min(frames),
        dropped_full: stats.dropped_full,
        rejected: station.rejected(),
        bytes_per_frame,
        wire_us,
        p50_us: us(quantile(&latencies, 0.5)),
        p99_us,
        max_us: us(latencies.last().copied().unwrap_or_default()),
        p99_plus_wire_us: p99_us + wire_us,
        rtt_mean_us: stats.rtt_mean_us,
        seconds,
    })
}

/// Wheel speeds that sweep the range a match uses (±30 rad/s), so frames have a match's length.
fn match_like_wheels(i: u64) -> [WheelSpeeds; 3] {
    let t = i as f32 / 60.0;
    let w = |phase: f32| WheelSpeeds { left: 30.0 * (t + phase).sin(), right: 30.0 * (0.7 * t + phase).cos() };
    [w(0.0), w(2.1), w(4.2)]
}

/// `coach bench radio`.
pub fn run(args: &BenchRadioArgs) -> Result<()> {
    let r = measure(args.baud, args.frames, args.rate_hz)?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
        return Ok(());
    }
    println!(
        "bench radio: {} frames at {} Hz in {:.1} s, {} baud over a pseudo-terminal, firmware-sim in-process",
        r.frames, args.rate_hz, r.seconds, r.baud
    );
    println!(
        "  handed → applied: p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs; round trip mean {}",
        r.p50_us,
        r.p99_us,
        r.max_us,
        r.rtt_mean_us.map_or("-".into(), |v| format!("{v:.0} µs"))
    );
    println!(
        "  wire time at {} baud: {:.1} bytes a frame × 10 bits = {:.0} µs; p99 + wire = {:.0} µs",
        r.baud, r.bytes_per_frame, r.wire_us, r.p99_plus_wire_us
    );
    println!(
        "  applied {}, lost {}, acknowledged {}, dropped (channel full) {}, rejected by the firmware {}",
        r.applied, r.lost, r.acked, r.dropped_full, r.rejected
    );
    Ok(())
}
