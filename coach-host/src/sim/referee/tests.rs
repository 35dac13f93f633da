//! The referee against VSSReferee's rules: goals and kick-offs, half time, crowding, attack
//! faults, stuck balls, robots outside the walls.

use super::*;

fn config() -> RefereeConfig {
    RefereeConfig { half_secs: 2.0, ..RefereeConfig::default() }
}

fn long() -> RefereeConfig {
    RefereeConfig { half_secs: 100.0, ..RefereeConfig::default() }
}

fn snapshot(ball: Vec2) -> Snapshot {
    Snapshot {
        ball,
        ball_vel: Vec2::new(0.5, 0.0),
        yellow: [Vec2::new(-0.3, 0.3), Vec2::new(-0.3, 0.0), Vec2::new(-0.3, -0.3)],
        blue: [Vec2::new(0.3, 0.3), Vec2::new(0.3, 0.0), Vec2::new(0.3, -0.3)],
    }
}

/// Observes `snap` until a restart or `frames` frames; the restart and the frames it took.
fn hold(r: &mut Referee, snap: &Snapshot, frames: usize) -> (Option<Restart>, usize) {
    for k in 0..frames {
        if let Some(x) = r.observe(snap) {
            return (Some(x), k + 1);
        }
    }
    (None, frames)
}

#[test]
fn a_goal_is_counted_and_the_conceding_team_kicks_off() {
    let mut r = Referee::new(config());
    r.observe(&snapshot(Vec2::new(0.70, 0.0)));
    let restart = r.observe(&snapshot(Vec2::new(0.80, 0.0)));
    assert_eq!(restart, Some(Restart { kicker: Some(TeamColor::Blue), situation: Situation::KickOff }));
    assert_eq!(r.goals(TeamColor::Yellow), 1);
    assert_eq!(r.events()[1].kind, EventKind::Goal { scorer: TeamColor::Yellow });
}

#[test]
fn sides_change_at_half_time_and_the_match_ends() {
    let mut r = Referee::new(config());
    let mut restarts = Vec::new();
    for i in 0..250 {
        let wiggle = Vec2::new(0.1 * (i % 2) as f32, 0.0);
        if let Some(x) = r.observe(&snapshot(wiggle)) {
            restarts.push(x);
        }
    }
    assert_eq!(restarts, vec![Restart { kicker: Some(TeamColor::Blue), situation: Situation::KickOff }]);
    assert!(r.finished());
    assert_eq!(r.side(TeamColor::Yellow), Side::Right);
    assert!(r.events().iter().any(|e| e.kind == EventKind::HalfTime));
    assert_eq!(r.events().last().unwrap().kind, EventKind::FullTime);
    assert_eq!(r.time_left(), 0.0);
    let mut r2 = Referee::new(config());
    for _ in 0..130 {
        r2.observe(&snapshot(Vec2::zeros()));
    }
    assert_eq!(r2.side(TeamColor::Yellow), Side::Right);
    assert_eq!(
        r2.observe(&snapshot(Vec2::new(0.80, 0.0))).unwrap().kicker,
        Some(TeamColor::Yellow),
        "yellow now defends +x and conceded"
    );
    assert_eq!(r2.goals(TeamColor::Blue), 1);
}

#[test]
fn without_the_swap_sides_stay_as_vssreferee_keeps_them() {
    let mut r = Referee::new(RefereeConfig { swap_sides_at_half: false, ..config() });
    hold(&mut r, &snapshot(Vec2::zeros()), 130);
    assert_eq!(r.half(), 2);
    assert_eq!(r.side(TeamColor::Yellow), Side::Left);
}

fn crowded_yellow_area() -> Snapshot {
    let mut s = snapshot(Vec2::new(-0.70, 0.0));
    s.yellow[0] = Vec2::new(-0.72, 0.1);
    s.yellow[1] = Vec2::new(-0.66, -0.1);
    s
}

#[test]
fn two_defenders_in_the_area_with_the_ball_for_three_seconds_is_a_penalty() {
    let mut r = Referee::new(long());
    let (restart, frames) = hold(&mut r, &crowded_yellow_area(), 400);
    assert_eq!(restart, Some(Restart { kicker: Some(TeamColor::Blue), situation: Situation::PenaltyKick }));
    assert!((frames as f32 / 60.0 - 3.0).abs() < 0.05, "after {frames} frames");
    assert_eq!(r.penalties(TeamColor::Yellow), 1);
}

#[test]
fn one_frame_of_crowding_is_a_penalty_when_the_ball_leaves_the_area() {
    let mut r = Referee::new(long());
    assert_eq!(r.observe(&crowded_yellow_area()), None);
    assert_eq!(r.observe(&snapshot(Vec2::new(-0.70, 0.05))), None);
    let restart = r.observe(&snapshot(Vec2::new(-0.40, 0.05)));
    assert_eq!(restart.map(|x| x.situation), Some(Situation::PenaltyKick));
}

#[test]
fn a_goal_scored_in_a_play_marked_for_a_penalty_stands() {
    let mut r = Referee::new(long());
    r.observe(&crowded_yellow_area());
    let restart = r.observe(&snapshot(Vec2::new(-0.80, 0.0)));
    assert_eq!(restart, Some(Restart { kicker: Some(TeamColor::Yellow), situation: Situation::KickOff }));
    assert_eq!((r.goals(TeamColor::Blue), r.penalties(TeamColor::Yellow)), (1, 0));
}

#[test]
fn two_attackers_in_the_opponent_area_annul_their_goal_for_a_goal_kick() {
    let mut r = Referee::new(long());
    let mut s = snapshot(Vec2::new(0.70, 0.0));
    s.yellow[0] = Vec2::new(0.66, 0.1);
    s.yellow[1] = Vec2::new(0.66, -0.1);
    s.blue = [Vec2::new(0.2, 0.0), Vec2::new(0.2, 0.3), Vec2::new(0.2, -0.3)];
    assert_eq!(r.observe(&s), None);
    s.ball = Vec2::new(0.80, 0.0);
    let restart = r.observe(&s).unwrap();
    assert_eq!(restart, Restart { kicker: Some(TeamColor::Blue), situation: Situation::GoalKick });
    assert_eq!((r.attack_faults(TeamColor::Yellow), r.goals(TeamColor::Yellow)), (1, 0));
}

#[test]
fn a_ball_slower_than_a_tenth_for_five_seconds_is_a_free_ball_at_its_quadrant_mark() {
    let mut r = Referee::new(long());
    let mut s = snapshot(Vec2::new(-0.2, -0.5));
    s.ball_vel = Vec2::new(0.09, 0.0);
    let (restart, frames) = hold(&mut r, &s, 2000);
    assert_eq!(restart.unwrap().situation, Situation::FreeBall(Quadrant::Three));
    assert!((frames as f32 / 60.0 - 5.0).abs() < 0.05, "after {frames} frames");
    assert_eq!(r.free_balls(), 1);
    assert!((r.longest_stall_secs() - 5.0).abs() < 0.05, "stalled {} s", r.longest_stall_secs());
    s.ball_vel = Vec2::new(0.11, 0.0);
    assert_eq!(hold(&mut r, &s, 600).0, None, "a ball rolling at 0.11 m/s is not stuck");
}

#[test]
fn robots_outside_the_walls_are_put_back() {
    let mut r = Referee::new(config());
    let mut s = snapshot(Vec2::zeros());
    assert!(r.put_back_strays(&s).is_empty());
    s.blue[2] = Vec2::new(0.2, 0.75);
    s.yellow[0] = Vec2::new(-0.80, 0.0);
    let strays = r.put_back_strays(&s);
    assert_eq!(strays, vec![(TeamColor::Blue, 2, Vec2::new(0.2, 0.55))], "a robot in its goal is not a stray");
    assert_eq!(r.events().last().unwrap().kind, EventKind::RobotPutBack { team: TeamColor::Blue, id: 2 });
}

#[test]
fn a_ball_stuck_in_a_goal_area_is_a_penalty_unless_both_teams_contest_it() {
    let mut r = Referee::new(long());
    let mut s = snapshot(Vec2::new(0.70, 0.3));
    s.ball_vel = Vec2::zeros();
    let (restart, _) = hold(&mut r, &s, 700);
    assert_eq!(restart.unwrap(), Restart { kicker: Some(TeamColor::Yellow), situation: Situation::PenaltyKick });
    let mut r = Referee::new(long());
    s.yellow[0] = Vec2::new(0.62, 0.3);
    s.blue[0] = Vec2::new(0.70, 0.22);
    let (restart, _) = hold(&mut r, &s, 700);
    assert_eq!(restart.unwrap().situation, Situation::FreeBall(Quadrant::One));
}

#[test]
fn the_stuck_count_restarts_when_the_ball_crosses_an_area_edge() {
    let mut r = Referee::new(long());
    let mut s = snapshot(Vec2::new(0.55, 0.3));
    s.ball_vel = Vec2::zeros();
    assert_eq!(hold(&mut r, &s, 240).0, None);
    s.ball = Vec2::new(0.62, 0.3);
    assert_eq!(hold(&mut r, &s, 240).0, None, "4 s outside then 4 s inside is no stuck ball");
}

#[test]
fn a_resumed_referee_keeps_the_clock_score_and_sides_it_was_given_and_nothing_else() {
    let per_half = Referee::new(config()).frames_per_half();
    let mut r = Referee::resumed(config(), per_half - 2, Side::Right, [2, 1]);
    assert_eq!((r.half(), r.frames(), r.side(TeamColor::Yellow)), (1, per_half - 2, Side::Right));
    assert!((r.time() - (per_half - 2) as f32 / 60.0).abs() < 1e-4 && r.events().is_empty());
    assert_eq!((r.goals(TeamColor::Yellow), r.goals(TeamColor::Blue), r.penalties(TeamColor::Blue)), (2, 1, 0));
    let play = snapshot(Vec2::new(0.0, 0.2));
    assert_eq!(r.observe(&play), None);
    let restart = r.observe(&play);
    assert_eq!(restart, Some(Restart { kicker: Some(TeamColor::Blue), situation: Situation::KickOff }));
    assert_eq!((r.half(), r.side(TeamColor::Yellow)), (2, Side::Left), "half time on the clock given, sides swapped");
    r.observe(&snapshot(Vec2::new(0.70, 0.0)));
    r.observe(&snapshot(Vec2::new(0.80, 0.0)));
    assert_eq!(r.goals(TeamColor::Yellow), 3, "yellow, now defending the left, scores into the right goal");
    let late = Referee::resumed(config(), 10 * per_half, Side::Left, [0, 0]);
    assert_eq!((late.half(), late.frames(), late.finished()), (2, 2 * per_half - 1, false));
}
