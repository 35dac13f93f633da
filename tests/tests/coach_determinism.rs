//! The coach loop is deterministic: the same recorded frames through two fresh coaches give
//! bit-identical [`TickOutput`]s (formation, wheel command bits, decided flags, the decisions'
//! raw outputs, stop reasons), on the no_std path for a Q-network and a DDPG actor, and on the
//! tract path. Refused frames and missed frames are mixed in so those branches are covered too.

use coach_core::coach::{Coach, CoachConfig, TickOutput};
use coach_core::policy::Policy;
use coach_core::skills::TeamSkills;
use coach_core::world::{Object, TeamColor, WorldError};
use coach_host::bench::model::BenchModel;
use coach_host::bench::record::{RecordConfig, RecordedPlay, record};
use coach_host::model::spec::Mapping;

/// Everything a tick gave, as bits.
#[derive(Debug, PartialEq, Eq)]
struct Bits {
    formation: u8,
    wheels: [u32; 6],
    decided: bool,
    outputs: Option<Vec<u32>>,
    policy_error: Option<String>,
    stopped: Option<String>,
}

fn bits(out: &TickOutput) -> Bits {
    let w = &out.wheels;
    Bits {
        formation: out.formation.index(),
        wheels: [w[0].left, w[0].right, w[1].left, w[1].right, w[2].left, w[2].right].map(f32::to_bits),
        decided: out.decided,
        outputs: out.decision.map(|d| d.outputs().iter().map(|v| v.to_bits()).collect()),
        policy_error: out.policy_error.map(|e| format!("{e:?}")),
        stopped: out.stopped.map(|s| format!("{s:?}")),
    }
}

/// Ticks a fresh coach over the recording: every 97th frame is refused, every 89th is missed
/// (an `idle` tick instead).
fn replay<P: Policy>(policy: P, recording: &RecordedPlay) -> Vec<Bits> {
    let mut coach = Coach::new(policy, TeamSkills::default(), CoachConfig::default());
    let refused = WorldError::NotFinite(Object::Robot(TeamColor::Yellow, 1));
    recording
        .frames()
        .iter()
        .enumerate()
        .map(|(i, frame)| {
            if frame.first_of_track {
                coach.reset();
            }
            let out = if i % 97 == 96 {
                coach.tick(frame.now_us, Err(refused), &frame.info)
            } else if i % 89 == 88 {
                coach.idle(frame.now_us)
            } else {
                coach.tick(frame.now_us, frame.world(), &frame.info)
            };
            bits(&out)
        })
        .collect()
}

fn assert_identical(name: &str, a: &[Bits], b: &[Bits]) {
    assert_eq!(a.len(), b.len());
    if let Some(i) = (0..a.len()).find(|&i| a[i] != b[i]) {
        panic!("{name}: tick {i} differs:\n{:?}\n{:?}", a[i], b[i]);
    }
    let decisions = a.iter().filter(|t| t.outputs.is_some()).count();
    let stopped = a.iter().filter(|t| t.stopped.is_some()).count();
    let moving = a.windows(2).filter(|w| w[0].wheels != w[1].wheels).count();
    println!(
        "{name}: {} ticks bit-identical; {decisions} decisions, {stopped} stopped, {moving} changes of command",
        a.len()
    );
    assert!(decisions >= a.len() / 70 && stopped > 0 && moving > a.len() / 2, "the replay exercised too little");
}

fn recording() -> RecordedPlay {
    record(&RecordConfig { frames: 12_000, seed: 5, half_secs: 60.0 })
}

#[test]
fn the_no_std_path_is_bit_identical() {
    let recording = recording();
    for (mapping, seed) in [(Mapping::QValues, 1), (Mapping::Ddpg, 2)] {
        let model = BenchModel::random(mapping, seed).unwrap();
        let (mut buf_a, mut buf_b) = (model.weight_buffer(), model.weight_buffer());
        let a = replay(model.mlp(&mut buf_a).unwrap(), &recording);
        let b = replay(model.mlp(&mut buf_b).unwrap(), &recording);
        assert_identical(&format!("no_std {mapping}"), &a, &b);
    }
}

#[test]
fn the_tract_path_is_bit_identical() {
    let recording = recording();
    let model = BenchModel::random(Mapping::QValues, 1).unwrap();
    let a = replay(model.tract().unwrap(), &recording);
    let b = replay(model.tract().unwrap(), &recording);
    assert_identical("tract q", &a, &b);
}
