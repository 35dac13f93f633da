//! The report's figures: each is written for the data it has, and none for no data.

use super::*;

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("coach-figures-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn entries(n: u32) -> Vec<EpisodeEntry> {
    (0..n)
        .map(|i| EpisodeEntry {
            episode: i,
            opponent: "balanced".into(),
            episode_return: f64::from(i % 7) * 30.0 - 100.0,
            goals_for: i % 4,
            goals_against: 2,
            penalties: i % 3,
            ..EpisodeEntry::default()
        })
        .collect()
}

fn outcome(team: u16, opp: u16, penalties: u16, played: &[(&str, u32)]) -> MatchOutcome {
    let mut formation_frames = vec![0; coach_core::formation::FORMATION_COUNT];
    for (letters, frames) in played {
        let f: coach_core::formation::Formation = letters.parse().unwrap();
        formation_frames[usize::from(f.index())] = *frames;
    }
    MatchOutcome { seed: 0, policy_yellow: true, team_goals: team, opponent_goals: opp, penalties, formation_frames }
}

fn assert_written(files: &[PathBuf]) {
    assert_eq!(files.len(), 2, "{files:?}");
    for f in files {
        let len = std::fs::metadata(f).unwrap().len();
        assert!(len > 1000, "{} has {len} bytes", f.display());
    }
    assert!(std::fs::read(&files[0]).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read_to_string(&files[1]).unwrap().contains("<svg"));
}

#[test]
fn learning_curves_are_written_for_one_or_two_runs_and_not_for_none() {
    let dir = scratch("curves");
    let (a, b) = (entries(120), entries(80));
    assert_written(&learning_curves(&[("ddqn", &a)], &dir.join("one")).unwrap());
    assert_written(&learning_curves(&[("ddqn", &a), ("ddpg", &b)], &dir.join("two")).unwrap());
    assert!(learning_curves(&[("ddqn", &[])], &dir.join("none")).unwrap().is_empty());
    assert!(learning_curves(&[], &dir.join("none")).unwrap().is_empty());
    assert!(!dir.join("none.png").exists() && !dir.join("none.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_action_distribution_is_written_and_not_for_no_frames() {
    let dir = scratch("actions");
    let balanced = [outcome(2, 1, 0, &[("GDA", 300), ("DAA", 200), ("GGA", 50)])];
    let offensive = [outcome(0, 1, 2, &[("AAA", 500), ("GDA", 100)])];
    let data: [(&str, &[MatchOutcome]); 2] = [("balanced", &balanced), ("offensive", &offensive)];
    assert_written(&action_distribution(&data, 5, "formation:DAA", &dir.join("a")).unwrap());
    let empty = [outcome(0, 0, 0, &[])];
    assert!(action_distribution(&[("balanced", &empty)], 5, "x", &dir.join("e")).unwrap().is_empty());
    assert!(action_distribution(&[], 5, "x", &dir.join("e")).unwrap().is_empty());
    assert!(!dir.join("e.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn penalties_goals_is_written_and_not_for_no_matches() {
    let dir = scratch("penalties");
    let balanced = [outcome(2, 1, 0, &[]), outcome(1, 1, 3, &[]), outcome(0, 4, 3, &[])];
    let ball = [outcome(5, 0, 1, &[])];
    let data: [(&str, &[MatchOutcome]); 2] = [("balanced", &balanced), ("ball-coach", &ball)];
    assert_written(&penalties_goals(&data, "formation:DAA", &dir.join("p")).unwrap());
    assert!(penalties_goals(&[("balanced", &[])], "x", &dir.join("e")).unwrap().is_empty());
    assert!(!dir.join("e.svg").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
