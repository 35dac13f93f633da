//! The viewer's timeline of a match: frames, formation changes, JSON round trips, bad numbers.

use super::*;
use crate::sim::game::MatchConfig;
use crate::team::TeamSpec;

fn short_match() -> Match {
    Match::new(
        MatchConfig { seed: 3, ..MatchConfig::default() },
        TeamSpec::BallCoach.build(),
        TeamSpec::Fixed(Formation::BALANCED).build(),
    )
}

#[test]
fn a_match_gives_one_frame_per_step_with_six_robots_and_their_roles() {
    let mut m = short_match();
    let t = Timeline::from_match(&mut m, 120);
    assert_eq!(t.frames.len(), 121);
    assert!(t.frames.iter().enumerate().all(|(i, f)| f.index == i as u64));
    let last = t.frames.last().unwrap();
    assert_eq!(last.robots.len(), 6);
    assert!((last.time - 2.0).abs() < 0.02, "120 frames at 60 Hz are 2 s, not {}", last.time);
    for r in &last.robots {
        assert_eq!(r.role, Some(last.formations.of(r.team).unwrap().roles()[r.id as usize]));
    }
    let raw = m.raw_frame();
    let y0 = last.robot(TeamColor::Yellow, 0).unwrap();
    assert!((y0.x - raw.yellow[0].x).abs() <= 0.0006 && (y0.y - raw.yellow[0].y).abs() <= 0.0006);
    assert_eq!(t.frames[0].events.first().map(|e| e.kind.as_str()), Some("kick_off"));
    assert_eq!(t.teams.blue, "balanced");
}

#[test]
fn formation_changes_start_with_each_team_and_follow_the_frames() {
    let mut m = short_match();
    let mut t = Timeline::from_match(&mut m, 10);
    t.frames[5].formations.yellow = Some(Formation::HEAVILY_OFFENSIVE);
    let changes = t.formation_changes();
    assert_eq!(changes[0].frame, 0);
    assert_eq!(changes[1].frame, 0);
    let later: Vec<_> = changes.iter().filter(|c| c.frame > 0).collect();
    assert_eq!(later.len(), 2, "to AAA on frame 5 and back on frame 6: {later:?}");
    assert_eq!((later[0].frame, later[0].formation), (5, Formation::HEAVILY_OFFENSIVE));
}

#[test]
fn the_json_round_trips_and_writes_formations_as_letters() {
    let mut m = short_match();
    let t = Timeline::from_match(&mut m, 3);
    let json = serde_json::to_string(&t).unwrap();
    assert!(json.contains("\"blue\":\"GDA\""), "{}", &json[..json.len().min(400)]);
    let back: Timeline = serde_json::from_str(&json).unwrap();
    assert_eq!(back, t);
}

#[test]
fn bad_numbers_become_zero() {
    assert_eq!(round(f32::NAN), 0.0);
    assert_eq!(round(f32::INFINITY), 0.0);
    assert_eq!(round(0.12345), 0.123);
}
