//! Determinism of whole simulated matches: the same seed gives the same trajectory digest, a
//! different seed a different one, and one fixed match matches the digest committed in
//! `tests/expected/match_seed7.digest`. When physics, skills or the referee change on purpose,
//! regenerate it with `COACH_BLESS=1 cargo test -p coach-tests --test match_determinism` and
//! review the change in the diff.

use coach_core::formation::Formation;
use coach_host::sim::game::{self, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;

fn short_match(seed: u64) -> game::MatchResult {
    let config = MatchConfig {
        seed,
        referee: RefereeConfig { half_secs: 20.0, ..RefereeConfig::default() },
        ..MatchConfig::default()
    };
    game::play(
        config,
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
