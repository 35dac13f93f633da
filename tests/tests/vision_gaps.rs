//! Objects missing from vision in simulated matches: the teams play on through short gaps on
//! coach-core's vision hold, as `coach run` does, and are stopped without it; a match with gaps
//! is as reproducible as one without, and the hold changes nothing when nothing is missing; a
//! recording of a match with gaps replays identically, its replay's hold rebuilt from the frames.

use std::path::{Path, PathBuf};

use coach_core::vision_hold::HOLD_US;
use coach_host::recording::{self, CheckOutcome};
use coach_host::sim::dropout::Dropout;
use coach_host::sim::game::{self, Match, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;
use coach_tests::shipped_ddpg;

const GAPS: Dropout = Dropout { fraction: 0.1, mean_gap_frames: 3.0 };

fn config(vision_dropout: Dropout, vision_hold_us: u64) -> MatchConfig {
    MatchConfig {
        seed: 9,
        referee: RefereeConfig { half_secs: 20.0, ..RefereeConfig::default() },
        vision_dropout,
        vision_hold_us,
        ..MatchConfig::default()
    }
}

fn digest(config: MatchConfig) -> String {
    game::play(config, shipped_ddpg().build(), TeamSpec::BallCoach.build()).digest
}

/// Frames without the ball, and how many of them each team was driven in (not stopped).
fn ballless_frames(config: MatchConfig) -> (usize, usize, [usize; 2]) {
    let mut game = Match::new(config, shipped_ddpg().build(), TeamSpec::BallCoach.build());
    let (mut frames, mut ballless, mut driven) = (0, 0, [0; 2]);
    while !game.finished() {
        game.step_observed(|view| {
            frames += 1;
            if view.raw.ball.is_none() {
                ballless += 1;
                for (count, team) in driven.iter_mut().zip(&view.teams) {
                    *count += usize::from(team.controlled);
                }
            }
        });
    }
    (frames, ballless, driven)
}

#[test]
fn the_hold_changes_nothing_when_nothing_is_missing() {
    assert_eq!(digest(config(Dropout::OFF, HOLD_US)), digest(config(Dropout::OFF, 0)));
}

#[test]
fn short_gaps_are_bridged_by_the_hold_and_stop_the_teams_without_it() {
    let (frames, ballless, driven) = ballless_frames(config(GAPS, HOLD_US));
    let fraction = ballless as f64 / frames as f64;
    assert!((0.06..0.14).contains(&fraction), "the ball is missing from {fraction:.3} of the frames");
    for driven in driven {
        // Gaps of 3 frames on average; one in about eleven lasts past the hold's 6.
        assert!(driven as f64 > 0.8 * ballless as f64, "{driven} of {ballless} frames without the ball driven");
        assert!(driven < ballless, "a gap longer than the hold is not bridged");
    }
    let (_, ballless, driven) = ballless_frames(config(GAPS, 0));
    assert!(ballless > 0);
    assert_eq!(driven, [0, 0], "without a hold a frame without the ball stops the team");
}

#[test]
fn a_match_with_gaps_is_reproducible_and_plays_differently() {
    let with_gaps = digest(config(GAPS, HOLD_US));
    assert_eq!(with_gaps, digest(config(GAPS, HOLD_US)));
    assert_ne!(with_gaps, digest(config(Dropout::OFF, HOLD_US)));
}

#[test]
fn a_recorded_match_with_gaps_replays_identically() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vision_gaps");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let path: PathBuf = dir.join("gaps.rec");
    let recorded = recording::play_recorded(&path, config(GAPS, HOLD_US), &shipped_ddpg(), &TeamSpec::BallCoach)
        .expect("recorded");
    let CheckOutcome::Identical(summary) = recording::check_file(&path).expect("checked") else {
        panic!("the replay of a match with gaps differs");
    };
    assert_eq!(summary.frames, recorded.result.frames);
    assert!(summary.decisions > 0);
}
