//! Criterion benchmark of inference alone: one `Policy::decide` per iteration on recorded
//! observations, coach-core's no_std MLP against tract, for a seeded random 168-128-128-27
//! Q-network and a 168-128-128-3 DDPG actor (no files needed).
//! `cargo bench -p coach-host --bench infer`.

use std::hint::black_box;

use coach_core::observation::Observation;
use coach_core::policy::Policy;
use coach_host::bench::model::BenchModel;
use coach_host::bench::record::{RecordConfig, record};
use coach_host::model::spec::Mapping;
use criterion::{Criterion, criterion_group, criterion_main};

fn bench_policy(c: &mut Criterion, name: &str, policy: &mut impl Policy, observations: &[Observation]) {
    let mut next = 0usize;
    c.bench_function(name, |b| {
        b.iter(|| {
            let decision = policy.decide(black_box(&observations[next]));
            next = (next + 1) % observations.len();
            black_box(decision)
        })
    });
}

fn infer(c: &mut Criterion) {
    let observations = record(&RecordConfig::frames(8_000)).observations(4);
    for (mapping, name) in [(Mapping::QValues, "q"), (Mapping::Ddpg, "ddpg")] {
        let model = BenchModel::random(mapping, 0).expect("random model");
        let mut buffer = model.weight_buffer();
        let mut mlp = model.mlp(&mut buffer).expect("the blob opens");
        bench_policy(c, &format!("infer/{name}/nostd_mlp"), &mut mlp, &observations);
        let mut tract = model.tract().expect("tract loads the model");
        bench_policy(c, &format!("infer/{name}/tract"), &mut tract, &observations);
    }
}

criterion_group!(benches, infer);
criterion_main!(benches);
