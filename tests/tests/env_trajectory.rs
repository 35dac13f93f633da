//! The training environment's trajectory for one seed and one action sequence, against the
//! digest committed in `tests/expected/env_trajectory.digest`. The Python package's test
//! (`coach-host/python/tests/test_trajectory.py`) plays the same episode through
//! `gymnasium.make("CoachRL-v0", ...)` and checks the same file, so a Python trajectory is the Rust
//! one bit for bit. Regenerate after a deliberate change with
//! `COACH_BLESS=1 cargo test -p coach-tests --test env_trajectory`.
//!
//! The episode: opponent `ball-coach`, one half of 20 s, a decision each 60 frames, seed 12345;
//! action `k` is formation index `(7k + 3) mod 27`. The digest is FNV-1a 64 over the first
//! observation, then each step's observation, reward (each f32's bits, little-endian) and
//! truncated flag (one byte).

use coach_core::formation::Formation;
use coach_host::sim::game::Digest;
use coach_host::team::TeamSpec;
use coach_host::train::env::{CoachEnv, EnvConfig, EpisodeLength};

fn trajectory() -> (u64, u32) {
    let config =
        EnvConfig { half_secs: 20.0, episode: EpisodeLength::Half, decision_frames: 60, ..EnvConfig::default() };
    let opponent: TeamSpec = "ball-coach".parse().expect("a team");
    let (mut env, first) = CoachEnv::new(config, 12345, &opponent);
    let mut digest = Digest::new();
    first.iter().for_each(|&x| digest.write_f32(x));
    for k in 0u32.. {
        let action = u8::try_from((7 * k + 3) % 27).expect("an index");
        let step = env.step(Formation::from_index(action).expect("a formation"));
        step.obs.iter().for_each(|&x| digest.write_f32(x));
        digest.write_f32(step.reward);
        digest.write(&[u8::from(step.truncated)]);
        if step.truncated {
            return (digest.value(), k + 1);
        }
    }
    unreachable!("a half ends by the clock")
}

#[test]
fn the_trajectory_of_seed_12345_matches_the_committed_digest() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/expected/env_trajectory.digest");
    let (digest, steps) = trajectory();
    let line = format!("{digest:016x} {steps} steps\n");
    if std::env::var_os("COACH_BLESS").is_some() {
        std::fs::write(path, &line).expect("write the expected digest");
    }
    let expected =
        std::fs::read_to_string(path).expect("tests/expected/env_trajectory.digest exists (COACH_BLESS=1 writes it)");
    assert_eq!(line, expected, "the environment's trajectory changed; if on purpose, regenerate with COACH_BLESS=1");
    assert_eq!(trajectory().0, digest, "the same seed and actions give the same trajectory");
}
