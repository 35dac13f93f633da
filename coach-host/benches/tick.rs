//! Criterion benchmark of the coach tick on recorded match play: one [`Coach::tick`] per
//! iteration, frame after frame of a recording (decision ticks, one every 60 frames, included),
//! on the no_std path (`Coach<Mlp>` over a compiled blob) and the tract path
//! (`Coach<TractPolicy>`), with a seeded random 168-128-128-27 Q-network so that it needs no
//! files. `cargo bench -p coach-host --bench tick`.

use std::hint::black_box;

use coach_core::coach::{Coach, CoachConfig};
use coach_core::policy::Policy;
use coach_core::skills::TeamSkills;
use coach_host::bench::model::BenchModel;
use coach_host::bench::record::{RecordConfig, RecordedPlay, record};
use coach_host::model::spec::Mapping;
use criterion::{Criterion, criterion_group, criterion_main};

/// Ticks `coach` over `recording` one frame per call, round and round, the clock running on.
fn bench_path<P: Policy>(c: &mut Criterion, name: &str, mut coach: Coach<P>, recording: &RecordedPlay) {
    let frames = recording.frames();
    let (mut next, mut offset) = (0usize, 0u64);
    c.bench_function(name, |b| {
        b.iter(|| {
            let frame = &frames[next];
            if frame.first_of_track {
                coach.reset();
            }
            let out = coach.tick(frame.now_us + offset, black_box(frame.world()), &frame.info);
            next += 1;
            if next == frames.len() {
                next = 0;
                offset += recording.duration_us();
            }
            black_box(out)
        })
    });
}

fn tick(c: &mut Criterion) {
    let recording = record(&RecordConfig::frames(20_000));
    let model = BenchModel::random(Mapping::QValues, 0).expect("random model");
    let mut buffer = model.weight_buffer();
    let mlp = model.mlp(&mut buffer).expect("the blob opens");
    bench_path(c, "tick/nostd_mlp", Coach::new(mlp, TeamSkills::default(), CoachConfig::default()), &recording);
    let tract = model.tract().expect("tract loads the model");
    bench_path(c, "tick/tract", Coach::new(tract, TeamSkills::default(), CoachConfig::default()), &recording);
}

criterion_group!(benches, tick);
criterion_main!(benches);
