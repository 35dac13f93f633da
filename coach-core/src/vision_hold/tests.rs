extern crate std;

use super::*;
use proptest::prelude::*;
use std::vec::Vec;

const MS: u64 = 1_000;

fn ball(x: f32, vx: f32) -> RawBall {
    RawBall { x, y: 0.2, vx, vy: 0.0 }
}

fn robot(id: u32, x: f32) -> RawRobot {
    RawRobot { id, x, y: -0.3, orientation: 0.5, vx: 0.4, vy: -0.2, vorientation: 2.0 }
}

fn full() -> RawFrame {
    let mut raw = RawFrame { ball: Some(ball(0.1, 1.0)), ..RawFrame::default() };
    for id in 0..3 {
        raw.yellow.push(robot(id, -0.5 + 0.1 * id as f32)).unwrap();
        raw.blue.push(robot(id, 0.5 - 0.1 * id as f32)).unwrap();
    }
    raw
}

fn yellow(hold: &mut VisionHold, now_us: u64, raw: &RawFrame) -> Result<HeldWorld, WorldError> {
    hold.world(now_us, raw, TeamColor::Yellow, Side::Left)
}

#[test]
fn a_whole_frame_is_the_world_of_from_raw_and_nothing_is_copied() {
    let mut hold = VisionHold::default();
    let raw = full();
    assert_eq!(hold.fill(0, &raw), None);
    let held = hold.world(0, &raw, TeamColor::Blue, Side::Right).unwrap();
    assert_eq!(held, HeldWorld { world: World::from_raw(&raw, TeamColor::Blue, Side::Right).unwrap(), stood_in: 0 });
    assert_eq!(hold.fill(16 * MS, &raw), None, "nothing missing, nothing put in");
}

#[test]
fn a_missing_ball_is_its_last_sighting_moved_on_at_its_velocity() {
    let mut hold = VisionHold::default();
    yellow(&mut hold, 0, &full()).unwrap();
    let mut raw = full();
    raw.ball = None;
    let held = yellow(&mut hold, 50 * MS, &raw).unwrap();
    assert_eq!(held.stood_in, 1);
    assert!((held.world.ball.pos.x - 0.15).abs() < 1e-6 && (held.world.ball.pos.y - 0.2).abs() < 1e-6);
    assert_eq!(held.world.ball.vel.x, 1.0);
    assert_eq!(held.world.ours, World::from_raw(&full(), TeamColor::Yellow, Side::Left).unwrap().ours);
}

#[test]
fn a_gap_is_bridged_for_the_hold_after_the_last_real_sighting_and_no_longer() {
    let mut hold = VisionHold::default();
    yellow(&mut hold, 0, &full()).unwrap();
    let mut raw = full();
    raw.ball = None;
    for t in [16, 50, 100] {
        assert_eq!(yellow(&mut hold, t * MS, &raw).unwrap().stood_in, 1, "{t} ms after the ball was seen");
    }
    assert_eq!(yellow(&mut hold, 101 * MS, &raw), Err(WorldError::BallMissing), "stand-ins are not remembered");
    yellow(&mut hold, 120 * MS, &full()).unwrap();
    assert_eq!(yellow(&mut hold, 200 * MS, &raw).unwrap().stood_in, 1, "a new sighting starts a new hold");
}

#[test]
fn a_missing_robot_is_stood_in_for_moving_and_turning_on() {
    let mut hold = VisionHold::default();
    yellow(&mut hold, 0, &full()).unwrap();
    let mut raw = full();
    raw.yellow.retain(|r| r.id != 1);
    raw.blue.retain(|r| r.id != 2);
    let held = yellow(&mut hold, 100 * MS, &raw).unwrap();
    assert_eq!(held.stood_in, 2);
    let expected = |r: RawRobot| {
        let mut moved = full();
        let team = if r.x < 0.0 { &mut moved.yellow } else { &mut moved.blue };
        for m in team.iter_mut().filter(|m| m.id == r.id) {
            (m.x, m.y, m.orientation) = (r.x + 0.04, r.y - 0.02, r.orientation + 0.2);
        }
        World::from_raw(&moved, TeamColor::Yellow, Side::Left).unwrap()
    };
    let close = |a: Option<crate::world::Robot>, b: Option<crate::world::Robot>| {
        let (a, b) = (a.unwrap(), b.unwrap());
        (a.pos - b.pos).norm() < 1e-5 && (a.heading - b.heading).norm() < 1e-5 && a.vel == b.vel && a.omega == b.omega
    };
    assert!(close(held.world.ours[1], expected(robot(1, -0.4)).ours[1]));
    assert!(close(held.world.theirs[2], expected(robot(2, 0.3)).theirs[2]));
    assert_eq!(held.world.ours[0], World::from_raw(&full(), TeamColor::Yellow, Side::Left).unwrap().ours[0]);
}

#[test]
fn a_stand_in_stays_inside_the_walls() {
    let mut hold = VisionHold::default();
    let mut raw = full();
    raw.ball = Some(RawBall { x: 0.7, y: 0.6, vx: 6.0, vy: 6.0 });
    yellow(&mut hold, 0, &raw).unwrap();
    raw.ball = None;
    let held = yellow(&mut hold, 100 * MS, &raw).unwrap();
    assert_eq!(held.world.ball.pos.x, HALF_LENGTH + GOAL_DEPTH);
    assert_eq!(held.world.ball.pos.y, HALF_WIDTH);
}

#[test]
fn a_refused_frame_leaves_the_sightings_as_they_were() {
    let mut hold = VisionHold::default();
    yellow(&mut hold, 0, &full()).unwrap();
    let mut bad = full();
    bad.ball = Some(ball(-0.4, 0.0));
    bad.blue[0].x = f32::NAN;
    assert!(yellow(&mut hold, 16 * MS, &bad).is_err());
    let mut raw = full();
    raw.ball = None;
    let held = yellow(&mut hold, 32 * MS, &raw).unwrap();
    assert!((held.world.ball.pos.x - 0.132).abs() < 1e-6, "the ball of the frame that validated, moved on");
}

#[test]
fn remember_keeps_only_finite_sightings_with_ids_in_range() {
    let mut hold = VisionHold::default();
    let mut raw = RawFrame { ball: Some(RawBall { x: f32::NAN, ..ball(0.0, 0.0) }), ..RawFrame::default() };
    raw.yellow.push(robot(3, 0.0)).unwrap();
    raw.blue.push(RawRobot { vorientation: f32::INFINITY, ..robot(0, 0.2) }).unwrap();
    hold.remember(0, &raw);
    assert_eq!(hold, VisionHold::default());
}

#[test]
fn a_zero_hold_bridges_nothing_and_clear_forgets() {
    let mut raw = full();
    let mut none = VisionHold::new(0);
    yellow(&mut none, 0, &raw).unwrap();
    raw.ball = None;
    assert_eq!(yellow(&mut none, 0, &raw), Err(WorldError::BallMissing));
    let mut hold = VisionHold::default();
    yellow(&mut hold, 0, &full()).unwrap();
    hold.clear();
    assert_eq!(hold.hold_us(), HOLD_US);
    assert_eq!(yellow(&mut hold, 16 * MS, &raw), Err(WorldError::BallMissing));
}

#[test]
fn time_that_runs_back_holds_the_last_sighting_where_it_was() {
    let mut hold = VisionHold::default();
    yellow(&mut hold, 500 * MS, &full()).unwrap();
    let mut raw = full();
    raw.ball = None;
    let held = yellow(&mut hold, 400 * MS, &raw).unwrap();
    assert!((held.world.ball.pos.x - 0.1).abs() < 1e-6);
}

proptest! {
    #[test]
    fn any_frames_at_any_times_are_bridged_or_refused_without_panic(
        vals in proptest::collection::vec(any::<f32>(), 3 * 36),
        present in proptest::collection::vec(any::<bool>(), 3 * 7),
        times in proptest::collection::vec(any::<u64>(), 3),
    ) {
        let mut hold = VisionHold::default();
        for (k, now) in times.iter().enumerate() {
            let v = &vals[36 * k..];
            let p = &present[7 * k..];
            let mut raw = RawFrame::default();
            if p[0] {
                raw.ball = Some(RawBall { x: v[0], y: v[1], vx: v[2], vy: v[3] });
            }
            for i in 0..6 {
                if p[1 + i] {
                    let w = &v[4 + 5 * i..];
                    let r = RawRobot { id: (i / 2) as u32, x: w[0], y: w[1], orientation: w[2], vx: w[3], vy: w[4], vorientation: 0.0 };
                    let team = if i % 2 == 0 { &mut raw.yellow } else { &mut raw.blue };
                    team.push(r).unwrap();
                }
            }
            let whole = hold.fill(*now, &raw).is_none();
            let held = hold.world(*now, &raw, TeamColor::Blue, Side::Right);
            if whole {
                prop_assert_eq!(held.map(|h| h.world), World::from_raw(&raw, TeamColor::Blue, Side::Right));
            } else if let Ok(h) = held {
                prop_assert!(h.stood_in > 0 && h.world.ball.pos.iter().all(|x| x.is_finite()));
            }
        }
    }
}

type RobotDraw = (u32, f32, f32, f32);

/// Robot detections of one colour, on the field: ids 0..4 (3 is refused), positions, headings.
fn in_field_robots() -> impl Strategy<Value = Vec<RobotDraw>> {
    proptest::collection::vec((0u32..4, -0.8f32..0.8, -0.7f32..0.7, -4.0f32..4.0), 0..4)
}

proptest! {
    #[test]
    fn stand_ins_are_exactly_the_missing_objects_seen_within_the_hold(
        frames in proptest::collection::vec((
            proptest::option::of((-0.8f32..0.8, -0.7f32..0.7, -3.0f32..3.0, -3.0f32..3.0)),
            in_field_robots(),
            in_field_robots(),
            0u64..60_000,
        ), 1..16),
    ) {
        let mut hold = VisionHold::default();
        let (mut now, mut ball_seen, mut robots_seen) = (0u64, None::<u64>, [[None::<u64>; 3]; 2]);
        let fresh = |seen: Option<u64>, now: u64| seen.is_some_and(|t| now - t <= HOLD_US);
        for (ball, yellow_robots, blue_robots, step) in frames {
            now += step;
            let mut raw = RawFrame { ball: ball.map(|(x, y, vx, vy)| RawBall { x, y, vx, vy }), ..RawFrame::default() };
            for (team, draws) in [(&mut raw.yellow, &yellow_robots), (&mut raw.blue, &blue_robots)] {
                for &(id, x, y, orientation) in draws {
                    team.push(RawRobot { id, x, y, orientation, vx: 0.5, vy: -0.5, vorientation: 1.0 }).unwrap();
                }
            }
            let has = |c: usize, id: u32| [&raw.yellow, &raw.blue][c].iter().any(|r| r.id == id);
            let mut expected = u8::from(raw.ball.is_none() && fresh(ball_seen, now));
            for (c, seen) in robots_seen.iter().enumerate() {
                for (id, at) in (0u32..).zip(seen) {
                    expected += u8::from(!has(c, id) && fresh(*at, now));
                }
            }
            match hold.world(now, &raw, TeamColor::Yellow, Side::Left) {
                Ok(held) => {
                    prop_assert_eq!(held.stood_in, expected);
                    if raw.ball.is_none() {
                        prop_assert!(held.world.ball.pos.x.abs() <= HALF_LENGTH + GOAL_DEPTH);
                        prop_assert!(held.world.ball.pos.y.abs() <= HALF_WIDTH, "a stand-in stays inside the walls");
                    }
                    if raw.ball.is_some() {
                        ball_seen = Some(now);
                    }
                    for (c, seen) in robots_seen.iter_mut().enumerate() {
                        for (id, at) in (0u32..).zip(seen.iter_mut()) {
                            if has(c, id) {
                                *at = Some(now);
                            }
                        }
                    }
                }
                Err(e) => {
                    let ids_bad = [&raw.yellow, &raw.blue].iter().any(|t| {
                        t.iter().any(|r| r.id >= 3) || (0..3).any(|id| t.iter().filter(|r| r.id == id).count() > 1)
                    });
                    prop_assert!(ids_bad || (raw.ball.is_none() && !fresh(ball_seen, now)), "refused: {:?}", e);
                }
            }
        }
    }
}
