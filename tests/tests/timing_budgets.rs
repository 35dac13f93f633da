//! The coach tick fits far inside the 60 Hz frame budget (16.7 ms) and allocates nothing on the
//! no_std path, even in a debug test build: over ≥ 20 000 ticks of recorded match play,
//! decision ticks included, the p99 stays under 1 ms on both inference paths, and the no_std
//! path (`Coach<Mlp>` over a compiled blob) makes zero heap allocations per tick.
//!
//! The allocations are counted by a counting global allocator installed in this test binary,
//! on the measuring thread only and only inside the measured loop, after a warm-up. The p99 is
//! the best of up to [`ROUNDS`] runs, so that a run that shared its core with a training job
//! does not fail the test; a real regression shows in every run.

use std::hint::black_box;
use std::time::{Duration, Instant};

use coach_core::coach::{Coach, CoachConfig};
use coach_core::policy::Policy;
use coach_core::skills::TeamSkills;
use coach_host::bench::alloc::{self, CountingAllocator};
use coach_host::bench::model::BenchModel;
use coach_host::bench::record::{RecordConfig, RecordedPlay, record, replay};
use coach_host::model::spec::Mapping;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// Ticks timed per path.
const TICKS: usize = 20_000;
/// The p99 budget: 6 % of a frame, so that a noisy shared machine never trips it.
const P99_BUDGET: Duration = Duration::from_millis(1);
/// Ticks replayed before measuring.
const WARMUP: usize = 2_000;
/// Most runs measured before the p99 budget counts as missed.
const ROUNDS: usize = 3;

/// What one measured run saw.
struct Run {
    p99: Duration,
    max: Duration,
    decisions: usize,
    allocations: u64,
}

/// Warms `coach` up, then ticks it over the whole recording, timing each tick and counting
/// this thread's allocations inside the loop.
fn run<P: Policy>(coach: &mut Coach<P>, recording: &RecordedPlay) -> Run {
    for frame in recording.frames().iter().take(WARMUP) {
        black_box(replay(coach, frame, 0));
    }
    let offset = recording.duration_us();
    let mut latencies = Vec::with_capacity(recording.len());
    let mut decisions = 0;
    let before = alloc::thread_allocations();
    for frame in recording.frames() {
        if frame.first_of_track {
            coach.reset();
        }
        let start = Instant::now();
        let out = coach.tick(frame.now_us + offset, black_box(frame.world()), &frame.info);
        latencies.push(start.elapsed());
        decisions += usize::from(black_box(out).decided);
    }
    let allocations = alloc::thread_allocations() - before;
    latencies.sort_unstable();
    Run { p99: latencies[latencies.len() * 99 / 100], max: latencies[latencies.len() - 1], decisions, allocations }
}

/// Runs until the p99 is within budget, at most [`ROUNDS`] times; returns the run with the best
/// p99 and the allocations of all runs together.
fn best_run<P: Policy>(coach: &mut Coach<P>, recording: &RecordedPlay) -> (Run, u64) {
    let mut best = run(coach, recording);
    let mut allocations = best.allocations;
    for _ in 1..ROUNDS {
        if best.p99 < P99_BUDGET {
            break;
        }
        let next = run(coach, recording);
        allocations += next.allocations;
        if next.p99 < best.p99 {
            best = next;
        }
    }
    (best, allocations)
}

fn recording() -> RecordedPlay {
    let r = record(&RecordConfig::frames(TICKS));
    assert_eq!(r.len(), TICKS);
    r
}

#[test]
fn the_no_std_tick_is_fast_and_allocates_nothing() {
    assert!(alloc::installed(), "the counting allocator must be this binary's global allocator");
    let recording = recording();
    let model = BenchModel::random(Mapping::QValues, 3).unwrap();
    let mut buffer = model.weight_buffer();
    let mut coach = Coach::new(model.mlp(&mut buffer).unwrap(), TeamSkills::default(), CoachConfig::default());
    let (r, allocations) = best_run(&mut coach, &recording);
    println!(
        "no_std path: {TICKS} ticks, {} decisions, p99 {:?}, max {:?}, {allocations} allocations",
        r.decisions, r.p99, r.max
    );
    assert!(r.decisions >= TICKS / 60, "decision ticks are included: {}", r.decisions);
    assert!(r.p99 < P99_BUDGET, "p99 {:?} is over the {P99_BUDGET:?} budget", r.p99);
    assert_eq!(allocations, 0, "the no_std path allocated {allocations} times");
}

#[test]
fn the_tract_tick_is_fast_and_its_allocations_are_seen() {
    assert!(alloc::installed(), "the counting allocator must be this binary's global allocator");
    let recording = recording();
    let model = BenchModel::random(Mapping::Ddpg, 4).unwrap();
    let mut coach = Coach::new(model.tract().unwrap(), TeamSkills::default(), CoachConfig::default());
    let (r, _) = best_run(&mut coach, &recording);
    println!(
        "tract path: {TICKS} ticks, {} decisions, p99 {:?}, max {:?}, {} allocations",
        r.decisions, r.p99, r.max, r.allocations
    );
    assert!(r.p99 < P99_BUDGET, "p99 {:?} is over the {P99_BUDGET:?} budget", r.p99);
    // tract allocates its output tensors on every run: proof that allocations inside a tick
    // reach the counter, so the zero above means something.
    assert!(r.allocations >= r.decisions as u64, "{} allocations for {} decisions", r.allocations, r.decisions);
}
