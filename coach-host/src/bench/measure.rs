//! Timing the coach tick and inference on recorded match play.
//!
//! [`measure_ticks`] replays a [`RecordedPlay`] through a coach and times, with [`Instant`], what
//! one vision frame costs on the way to the robots: the vision hold and [`World::from_raw`] on the
//! raw frame ([`VisionHold::world`]), the
//! coach's tick (decision ticks included, as they come), and the radio frame's encoding. It
//! counts the heap allocations the calling thread makes over the timed loop. The latencies go into a buffer reserved before
//! the loop, so the measurement itself allocates nothing. [`measure_inference`] times a policy's
//! `decide` alone over recorded observations.

use std::hint::black_box;
use std::time::{Duration, Instant};

use coach_core::coach::{Coach, TickOutput};
use coach_core::observation::{MatchInfo, Observation};
use coach_core::policy::Policy;
use coach_core::vision_hold::VisionHold;
use coach_core::wire::{CommandFrame, MAX_FRAME_LEN, WireMessage};
use coach_core::world::{World, WorldError};
use serde::Serialize;

use crate::team::Team;

use super::alloc;
use super::record::RecordedPlay;

/// Frames replayed untimed before the timed loop, at most.
pub const TICK_WARMUP_FRAMES: usize = 5_000;
/// Calls made untimed before timing inference.
pub const INFER_WARMUP_CALLS: usize = 2_000;

/// Latency of the ticks of one run through a recording, microseconds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TickStats {
    /// Ticks timed.
    pub ticks: usize,
    /// Of which the policy was asked for a decision.
    pub decisions: usize,
    /// Median tick.
    pub p50_us: f64,
    /// 99th percentile tick.
    pub p99_us: f64,
    /// Slowest tick.
    pub max_us: f64,
    /// Mean tick.
    pub mean_us: f64,
    /// Slowest decision tick.
    pub decision_max_us: f64,
    /// Heap allocations the calling thread made per tick over the timed loop; `None` when
    /// [`alloc::CountingAllocator`] is not the global allocator.
    pub allocs_per_tick: Option<f64>,
}

/// The value at quantile `q` (0 to 1) of sorted `values`, by the nearest-rank method; 0 if empty.
pub fn quantile(sorted: &[Duration], q: f64) -> Duration {
    let rank = (q.clamp(0.0, 1.0) * sorted.len() as f64).ceil() as usize;
    sorted.get(rank.saturating_sub(1)).copied().unwrap_or_default()
}

fn micros(d: Duration) -> f64 {
    d.as_secs_f64() * 1e6
}

/// A coach loop the benchmark can drive: coach-core's [`Coach`] over any policy, or the
/// [`Team`] `coach run` deploys.
pub trait Ticker {
    /// One frame.
    fn tick(&mut self, now_us: u64, world: Result<&World, WorldError>, info: &MatchInfo) -> TickOutput;
    /// Starts over.
    fn reset(&mut self);
}

impl<P: Policy> Ticker for Coach<P> {
    fn tick(&mut self, now_us: u64, world: Result<&World, WorldError>, info: &MatchInfo) -> TickOutput {
        Coach::tick(self, now_us, world, info)
    }

    fn reset(&mut self) {
        Coach::reset(self);
    }
}

impl Ticker for Team {
    fn tick(&mut self, now_us: u64, world: Result<&World, WorldError>, info: &MatchInfo) -> TickOutput {
        Team::tick(self, now_us, world, info)
    }

    fn reset(&mut self) {
        Team::reset(self);
    }
}

/// One frame on the deployed path: validate the raw frame through the hold, tick, encode the
/// radio frame.
fn deployed_tick<T: Ticker>(
    coach: &mut T,
    hold: &mut VisionHold,
    frame: &super::record::RecordedFrame,
    now_us: u64,
    seq: u16,
) -> bool {
    let world = hold.world(now_us, black_box(&frame.raw), frame.color, frame.side).map(|held| held.world);
    let out = coach.tick(now_us, world.as_ref().map_err(|e| *e), &frame.info);
    let mut radio = [0u8; MAX_FRAME_LEN];
    let encoded = CommandFrame::from_wheel_speeds(seq, &out.wheels, 0).encode(&mut radio);
    let _ = black_box((encoded, radio));
    out.decided
}

/// Replays `recording` through `coach` and times every frame's vision hold and
/// [`World::from_raw`], tick and radio encoding together.
///
/// The first [`TICK_WARMUP_FRAMES`] frames are replayed untimed first (the clock then runs on,
/// so time never goes back); the coach is reset at every track start, outside the timing.
pub fn measure_ticks<T: Ticker>(coach: &mut T, recording: &RecordedPlay) -> TickStats {
    let frames = recording.frames();
    let mut hold = VisionHold::default();
    for (seq, frame) in (0u16..).zip(frames.iter().take(TICK_WARMUP_FRAMES)) {
        black_box(deployed_tick(coach, &mut hold, frame, frame.now_us, seq));
    }
    let offset = recording.duration_us();
    let mut latencies: Vec<Duration> = Vec::with_capacity(frames.len());
    let mut decision_max = Duration::ZERO;
    let mut decisions = 0usize;
    let counted = alloc::installed();
    let before = alloc::thread_allocations();
    for (seq, frame) in (0..=u16::MAX).cycle().zip(frames) {
        if frame.first_of_track {
            coach.reset();
            hold.clear();
        }
        let start = Instant::now();
        let decided = deployed_tick(coach, &mut hold, frame, frame.now_us + offset, seq);
        let elapsed = start.elapsed();
        if decided {
            decisions += 1;
            decision_max = decision_max.max(elapsed);
        }
        latencies.push(elapsed);
    }
    let allocations = alloc::thread_allocations() - before;
    let ticks = latencies.len();
    let total: Duration = latencies.iter().sum();
    latencies.sort_unstable();
    TickStats {
        ticks,
        decisions,
        p50_us: micros(quantile(&latencies, 0.50)),
        p99_us: micros(quantile(&latencies, 0.99)),
        max_us: micros(latencies.last().copied().unwrap_or_default()),
        mean_us: micros(total) / ticks.max(1) as f64,
        decision_max_us: micros(decision_max),
        allocs_per_tick: counted.then(|| allocations as f64 / ticks.max(1) as f64),
    }
}

/// Mean microseconds per `policy.decide` over `calls` calls, cycling through `observations`,
/// after [`INFER_WARMUP_CALLS`] untimed ones; 0 with no observations. Fails if any call fails.
pub fn measure_inference<P: Policy>(
    policy: &mut P,
    observations: &[Observation],
    calls: usize,
) -> Result<f64, coach_core::policy::PolicyError> {
    if observations.is_empty() {
        return Ok(0.0);
    }
    for obs in observations.iter().cycle().take(INFER_WARMUP_CALLS) {
        black_box(policy.decide(black_box(obs))?);
    }
    let start = Instant::now();
    for obs in observations.iter().cycle().take(calls) {
        black_box(policy.decide(black_box(obs))?);
    }
    Ok(micros(start.elapsed()) / calls.max(1) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::model::BenchModel;
    use crate::bench::record::{RecordConfig, record};
    use crate::model::spec::Mapping;
    use coach_core::coach::CoachConfig;
    use coach_core::skills::TeamSkills;

    #[test]
    fn quantiles_take_the_nearest_rank() {
        let d: Vec<Duration> = (1..=100).map(Duration::from_micros).collect();
        assert_eq!(quantile(&d, 0.5), Duration::from_micros(50));
        assert_eq!(quantile(&d, 0.99), Duration::from_micros(99));
        assert_eq!(quantile(&d, 1.0), Duration::from_micros(100));
        assert_eq!(quantile(&d, 0.0), Duration::from_micros(1));
        assert_eq!(quantile(&[], 0.5), Duration::ZERO);
    }

    #[test]
    fn ticks_and_inference_are_measured_on_the_recording() {
        let recording = record(&RecordConfig { frames: 1_200, seed: 0, half_secs: 5.0 });
        let model = BenchModel::random(Mapping::QValues, 1).unwrap();
        let mut buffer = model.weight_buffer();
        let mut coach = Coach::new(model.mlp(&mut buffer).unwrap(), TeamSkills::default(), CoachConfig::default());
        let stats = measure_ticks(&mut coach, &recording);
        assert_eq!(stats.ticks, 1_200);
        // Two tracks of 600 frames: a decision on frames 0, 60, …, 540 of each.
        assert_eq!(stats.decisions, 20);
        assert!(stats.p50_us <= stats.p99_us && stats.p99_us <= stats.max_us && stats.max_us > 0.0);
        assert_eq!(stats.allocs_per_tick, None, "unit tests run without the counting allocator");
        let observations = recording.observations(10);
        let mut tract = model.tract().unwrap();
        let us = measure_inference(&mut tract, &observations, 100).unwrap();
        assert!(us > 0.0 && us.is_finite());
        assert_eq!(measure_inference(&mut tract, &[], 100), Ok(0.0));
    }
}
