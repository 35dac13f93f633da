//! Vision latency in simulated matches: a frame reaches the teams the configured number of frames
//! after the camera took it; a late match is as reproducible as one on time and plays
//! differently; a recording of one replays identically, since it holds the frames as the teams
//! received them and each team's lead; coach-core's lead puts the objects of a late frame nearer
//! where they are by then, so a team that leads its late frames outscores its twin that acts on
//! them as seen.

use std::path::{Path, PathBuf};

use coach_core::field::{Side, Vec2};
use coach_core::vision_lead::lead;
use coach_core::world::{RawFrame, Robot, TeamColor, World};
use coach_host::recording::{self, CheckOutcome};
use coach_host::sim::game::{self, Match, MatchConfig};
use coach_host::sim::referee::RefereeConfig;
use coach_host::team::TeamSpec;
use coach_tests::shipped_ddpg;

fn config(vision_latency_frames: u32) -> MatchConfig {
    MatchConfig {
        seed: 9,
        referee: RefereeConfig { half_secs: 20.0, ..RefereeConfig::default() },
        vision_latency_frames,
        ..MatchConfig::default()
    }
}

fn digest(config: MatchConfig) -> String {
    game::play(config, shipped_ddpg().build(), TeamSpec::BallCoach.build()).digest
}

/// Frames the teams are given, after the ball is put far from everyone, before one shows it
/// there.
fn frames_until_the_moved_ball_is_seen(latency: u32) -> usize {
    let moved = Vec2::new(0.55, 0.45);
    let mut game = Match::new(config(latency), TeamSpec::BallCoach.build(), TeamSpec::BallCoach.build());
    for _ in 0..5 {
        game.step();
    }
    game.arrange(|p| p.place_ball(moved, Vec2::zeros()));
    let now = game.world_now(TeamColor::Yellow).expect("the camera sees the ball").ball.pos;
    assert!((now - moved).norm() < 0.02, "the field now, which rewards are judged on, has it at once");
    let mut stale = 0;
    loop {
        let mut seen = false;
        game.step_observed(|view| {
            let ball = view.raw.ball.expect("no dropout: the ball is in every frame");
            seen = (Vec2::new(ball.x, ball.y) - moved).norm() < 0.02;
        });
        if seen {
            return stale;
        }
        stale += 1;
        assert!(stale <= 60, "the moved ball never reached the teams");
    }
}

#[test]
fn a_frame_reaches_the_teams_the_configured_frames_after_it_was_taken() {
    for latency in [0, 1, 3, 10] {
        assert_eq!(frames_until_the_moved_ball_is_seen(latency), latency as usize, "latency {latency}");
    }
}

#[test]
fn a_late_match_is_reproducible_and_plays_differently() {
    let late = digest(config(2));
    assert_eq!(late, digest(config(2)));
    assert_ne!(late, digest(config(0)));
    assert_ne!(late, digest(config(4)));
}

#[test]
fn a_recorded_late_match_with_a_leading_team_replays_identically() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vision_latency");
    std::fs::create_dir_all(&dir).expect("scratch directory");
    let path: PathBuf = dir.join("late.rec");
    let late_and_led = MatchConfig { vision_lead_us: [50_000, 0], ..config(3) };
    let recorded =
        recording::play_recorded(&path, late_and_led, &shipped_ddpg(), &TeamSpec::BallCoach).expect("recorded");
    let header = recording::Recording::open(&path).expect("a recording").header().clone();
    assert_eq!(header.teams.iter().map(|t| t.vision_lead_us).collect::<Vec<_>>(), [50_000, 0]);
    let CheckOutcome::Identical(summary) = recording::check_file(&path).expect("checked") else {
        panic!("the replay of a late match differs");
    };
    assert_eq!(summary.frames, recorded.result.frames);
    assert!(summary.decisions > 0);
}

/// An object of a world, by index: the ball (0), then our robots and theirs.
fn objects(w: &World) -> [Option<(Vec2, Vec2, Option<Robot>)>; 7] {
    let mut all = [Some((w.ball.pos, w.ball.vel, None)); 7];
    for (slot, robot) in all.iter_mut().skip(1).zip(w.ours.iter().chain(&w.theirs)) {
        *slot = robot.map(|r| (r.pos, r.vel, Some(r)));
    }
    all
}

fn angle_between(a: f32, b: f32) -> f64 {
    let turn = (a - b).rem_euclid(std::f32::consts::TAU);
    f64::from(turn.min(std::f32::consts::TAU - turn))
}

#[test]
fn the_lead_puts_a_late_frames_objects_nearer_where_they_are_by_then() {
    let latency = 4;
    let lead_us = 66_667;
    let mut game = Match::new(config(latency), shipped_ddpg().build(), TeamSpec::BallCoach.build());
    let mut seen: Vec<RawFrame> = Vec::new();
    while !game.finished() {
        game.step_observed(|view| seen.push(view.raw.clone()));
    }
    let world = |raw: &RawFrame| World::from_raw(raw, TeamColor::Yellow, Side::Left).ok();
    let (mut moved, mut turned) = ([0.0f64; 2], [0.0f64; 2]);
    let (mut moving, mut turning) = (0usize, 0usize);
    // The frame seen `latency` frames on is the one taken when this one was seen. The first
    // `latency` frames seen are all the first one taken.
    let n = latency as usize;
    for (then, now) in seen[n..].iter().zip(&seen[2 * n..]) {
        let (Some(then), Some(now)) = (world(then), world(now)) else { continue };
        let ahead = lead(&then, lead_us);
        for ((t, a), n) in objects(&then).into_iter().zip(objects(&ahead)).zip(objects(&now)) {
            let (Some((seen_at, vel, robot)), Some((led_at, _, led)), Some((at, _, now))) = (t, a, n) else { continue };
            if vel.norm() >= 0.3 {
                moved[0] += f64::from((seen_at - at).norm());
                moved[1] += f64::from((led_at - at).norm());
                moving += 1;
            }
            if let (Some(robot), Some(led), Some(now)) = (robot, led, now)
                && robot.omega.abs() >= 2.0
            {
                turned[0] += angle_between(robot.angle(), now.angle());
                turned[1] += angle_between(led.angle(), now.angle());
                turning += 1;
            }
        }
    }
    let [late, led] = moved.map(|d| d / moving as f64);
    let [late_turn, led_turn] = turned.map(|d| d / turning as f64);
    println!("{moving} objects moving at 0.3 m/s or more, 4 frames late: {late:.4} m off as seen, {led:.4} m led");
    println!("{turning} robots turning at 2 rad/s or more: {late_turn:.3} rad off as seen, {led_turn:.3} rad led");
    assert!(moving > 300 && turning > 3000, "{moving} moving objects, {turning} turning robots");
    assert!(led < 0.5 * late, "mean distance to where objects are by then: {led:.4} m led, {late:.4} m as seen");
    assert!(led_turn < 0.6 * late_turn, "mean heading error: {led_turn:.3} rad led, {late_turn:.3} rad as seen");
}

#[test]
fn a_team_leading_its_late_frames_outscores_its_twin_acting_on_them_as_seen() {
    let (mut leading, mut as_seen) = (0u32, 0u32);
    for i in 0..20u64 {
        let lead_yellow = i % 2 == 0;
        let config = MatchConfig {
            vision_latency_frames: 4,
            vision_lead_us: if lead_yellow { [66_667, 0] } else { [0, 66_667] },
            ..MatchConfig::timed(5_000_000 + i, 300.0)
        };
        let r = game::play(config, TeamSpec::BallCoach.build(), TeamSpec::BallCoach.build());
        let (yellow, blue) = (u32::from(r.goals_yellow), u32::from(r.goals_blue));
        let (ours, theirs) = if lead_yellow { (yellow, blue) } else { (blue, yellow) };
        leading += ours;
        as_seen += theirs;
    }
    println!("20 matches, 4 frames late: {leading} goals leading, {as_seen} as seen");
    assert!(leading > 2 * as_seen, "{leading} goals by the team leading its frames, {as_seen} by its twin");
}
