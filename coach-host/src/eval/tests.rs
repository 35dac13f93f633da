//! The evaluation: its paper-style summary, its JSON, reproducible seeds with alternating colours,
//! and naming policies and their logs.

use super::*;
use coach_core::formation::Formation;

use crate::vision_args::DropoutArgs;

fn outcome(team: u16, opp: u16, penalties: u16) -> MatchOutcome {
    MatchOutcome {
        seed: 0,
        policy_yellow: true,
        team_goals: team,
        opponent_goals: opp,
        penalties,
        formation_frames: vec![0; 27],
    }
}

#[test]
fn the_summary_is_the_papers_table_row() {
    let outcomes = [outcome(3, 1, 0), outcome(1, 1, 2), outcome(0, 2, 1), outcome(4, 0, 1)];
    let s = summarize("balanced", &outcomes);
    assert_eq!((s.wins, s.draws, s.losses), (2, 1, 1));
    assert_eq!(s.team_mean, 2.0);
    assert!((s.team_std - (10.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!(s.opp_mean, 1.0);
    assert!((s.opp_std - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert_eq!(s.win_loss_ratio, Some(2.0));
    assert_eq!(s.penalties_mean, 1.0);
    assert_eq!(summarize("x", &[outcome(1, 0, 0)]).win_loss_ratio, None);
}

#[test]
fn the_json_has_the_documented_fields() {
    let v = serde_json::to_value(summarize("offensive", &[outcome(2, 1, 0)])).unwrap();
    for field in [
        "opponent",
        "matches",
        "team_mean",
        "team_std",
        "opp_mean",
        "opp_std",
        "wins",
        "draws",
        "losses",
        "penalties_mean",
    ] {
        assert!(v.get(field).is_some(), "{field} missing in {v}");
    }
}

#[test]
fn evaluation_is_reproducible_and_alternates_colours() {
    let bar = ProgressBar::hidden();
    let policy = TeamSpec::Fixed("DAA".parse().unwrap());
    let a = play_against(&policy, &TeamSpec::BallCoach, 4, MatchConfig::timed(5, 5.0), &bar);
    let b = play_against(&policy, &TeamSpec::BallCoach, 4, MatchConfig::timed(5, 5.0), &bar);
    assert_eq!(summarize("ball-coach", &a), summarize("ball-coach", &b));
    assert_eq!(a.iter().map(|o| o.policy_yellow).collect::<Vec<_>>(), vec![true, false, true, false]);
    let frames: u32 = a[0].formation_frames.iter().sum();
    assert_eq!(a[0].formation_frames[usize::from("DAA".parse::<Formation>().unwrap().index())], frames);
    let top = top_formations(&a, 3);
    assert_eq!(top, vec![("DAA".to_string(), 1.0)]);
}

#[test]
fn every_match_plays_the_first_matchs_vision() {
    let bar = ProgressBar::hidden();
    let play = |vision: VisionArgs| {
        let first = vision.apply(MatchConfig::timed(8, 20.0)).expect("a reachable dropout");
        let outcomes = play_against(&TeamSpec::BallCoach, &TeamSpec::Fixed(Formation::BALANCED), 3, first, &bar);
        outcomes.iter().map(|o| serde_json::to_string(o).expect("an outcome serialises")).collect::<Vec<_>>()
    };
    let gaps = DropoutArgs { vision_dropout: 0.3, vision_gap_frames: 5.0 };
    let lossy = VisionArgs { gaps, vision_hold_ms: 0, ..VisionArgs::DEFAULT };
    let (whole, unheld) = (play(VisionArgs::DEFAULT), play(lossy));
    for (i, (w, u)) in whole.iter().zip(&unheld).enumerate() {
        assert_ne!(w, u, "match {i}: unbridged gaps change what the ball coach plays");
    }
    assert_eq!(play(lossy), unheld, "the same dropout plays the same matches");
}

#[test]
fn every_policy_gets_its_own_name() {
    let specs: Vec<TeamSpec> =
        ["formation:DAA", "balanced", "formation:DAA", "ball-coach"].iter().map(|s| s.parse().unwrap()).collect();
    assert_eq!(policy_names(&specs), ["formation-DAA", "balanced", "formation-DAA-2", "ball-coach"]);
}

#[test]
fn logs_go_to_their_policies_in_order() {
    let p = |s: &str| PathBuf::from(s);
    assert_eq!(pair_logs(1, &[p("a"), p("b")]).unwrap(), vec![vec![p("a"), p("b")]]);
    assert_eq!(pair_logs(2, &[]).unwrap(), vec![Vec::<PathBuf>::new(), Vec::new()]);
    assert_eq!(pair_logs(2, &[p("a"), p("")]).unwrap(), vec![vec![p("a")], Vec::new()]);
    let err = pair_logs(2, &[p("a")]).unwrap_err().to_string();
    assert!(err.contains("1 --log entries for 2 policies"), "{err}");
}
