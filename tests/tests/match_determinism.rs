//! Determinism of whole simulated matches: the same seed gives the same trajectory digest, a
//! different seed a different one, and one fixed match matches the digest committed in
//! `tests/expected/match_seed7.digest`. When physics, skills or the referee change on purpose,
//! regenerate it with `COACH_BLESS=1 cargo test -p coach-tests --test match_determinism` and
//! review the change in the diff. A match cloned midway plays on exactly as the original does,
//! which the rollout planner (`coach-host/src/train/planner.rs`) stands on.

use coach_core::formation::Formation;
use coach_host::sim::game::{self, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;

fn short_match_config(seed: u64) -> MatchConfig {
    MatchConfig {
        seed,
        referee: RefereeConfig { half_secs: 20.0, ..RefereeConfig::default() },
        ..MatchConfig::default()
    }
}

fn short_match(seed: u64) -> game::MatchResult {
    game::play(
        short_match_config(seed),
        TeamSpec::Fixed(Formation::BALANCED).build(),
        TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE).build(),
    )
}

#[test]
fn the_same_seed_gives_the_same_match() {
    let a = short_match(3);
    let b = short_match(3);
    assert_eq!(a.digest, b.digest);
    assert_eq!(a.events, b.events);
    assert_ne!(a.digest, short_match(4).digest, "different seeds must give different matches");
}

#[test]
fn a_fixed_match_matches_the_committed_digest() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/expected/match_seed7.digest");
    let r = short_match(7);
    let line = format!("{} {}-{} {} frames\n", r.digest, r.goals_yellow, r.goals_blue, r.frames);
    if std::env::var_os("COACH_BLESS").is_some() {
        std::fs::write(path, &line).expect("write the expected digest");
    }
    let expected =
        std::fs::read_to_string(path).expect("tests/expected/match_seed7.digest exists (COACH_BLESS=1 writes it)");
    assert_eq!(line, expected, "the match of seed 7 changed; if on purpose, regenerate with COACH_BLESS=1");
}

#[test]
fn a_match_cloned_midway_plays_on_as_the_original() {
    let config = short_match_config(5);
    let play = || game::Match::new(config, TeamSpec::Fixed(Formation::BALANCED).build(), TeamSpec::BallCoach.build());
    let mut whole = play();
    whole.run();
    let expected = whole.result();
    assert!(expected.frames > 2000 && !expected.events.is_empty(), "a match with play and events to compare");
    let mut original = play();
    let (mut frame, mut clones) = (0u64, 0);
    while !original.finished() {
        if frame % 101 == 50 {
            let mut clone = original.clone();
            clone.run();
            let got = clone.result();
            assert_eq!(got.digest, expected.digest, "cloned at frame {frame}");
            assert_eq!(got.events, expected.events);
            clones += 1;
        }
        original.step();
        frame += 1;
    }
    assert!(clones > 20);
}
