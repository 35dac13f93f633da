//! Criterion benchmark of the simulator: one 10-second match (600 frames), both teams' skills
//! and the referee included. `cargo bench -p coach-host --bench sim`.

use coach_core::formation::Formation;
use coach_host::sim::game::{self, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn ten_second_match(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim");
    group.throughput(Throughput::Elements(600));
    group.bench_function("match_10s_600_frames", |b| {
        b.iter(|| {
            let config = MatchConfig {
                referee: RefereeConfig { half_secs: 5.0, ..RefereeConfig::default() },
                ..MatchConfig::default()
            };
            game::play(
                config,
                TeamSpec::Fixed(Formation::BALANCED).build(),
                TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE).build(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, ten_second_match);
criterion_main!(benches);
