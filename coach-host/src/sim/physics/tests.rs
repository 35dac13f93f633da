//! Unit tests of the physics: contacts, drive, ball, and the promises of the module docs.

use coach_core::field::{CORNER_LEG, GOAL_DEPTH, GOAL_WIDTH, HALF_LENGTH, HALF_WIDTH};

use super::drive::wheel_impulses;
use super::*;
use core::f32::consts::PI;

const DT: f32 = 1.0 / 60.0;
const HALF_ROBOT: f32 = ROBOT_SIZE / 2.0;

fn wheels(left: f32, right: f32) -> WheelSpeeds {
    WheelSpeeds { left, right }
}

/// A field with robot 0 at `pos`/`heading`, the ball out of the way and the other robots
/// parked along the side walls.
fn field_with(pos: Vec2, heading: f32) -> Physics {
    let mut p = Physics::new(PhysicsConfig::default());
    for i in 1..NUM_ROBOTS {
        let x = -0.5 + 0.25 * (i - 1) as f32;
        p.place_robot(i, Vec2::new(x, -0.58), 0.0);
    }
    p.place_ball(Vec2::new(0.6, 0.55), Vec2::zeros());
    p.place_robot(0, pos, heading);
    p
}

fn run(p: &mut Physics, commands: [WheelSpeeds; NUM_ROBOTS], frames: usize) {
    for _ in 0..frames {
        p.step_frame(&commands, DT);
    }
}

#[test]
fn the_ball_meets_the_wheels_and_robots_meet_only_bodies() {
    let stop = [WheelSpeeds::STOP; NUM_ROBOTS];
    for (thickness, rests_at) in [(0.005, HALF_ROBOT + 0.005 + BALL_RADIUS), (0.0, HALF_ROBOT + BALL_RADIUS)] {
        let config = PhysicsConfig { wheel_thickness: thickness, ..PhysicsConfig::default() };
        let mut p = Physics::new(config);
        p.place_robot(0, Vec2::zeros(), 0.0);
        p.place_ball(Vec2::new(0.0, 0.25), Vec2::new(0.0, -0.5));
        run(&mut p, stop, 90);
        let y = p.ball().pos.y;
        assert!((y - rests_at).abs() < 0.002, "wheels {thickness}: the ball stopped at {y}, not {rests_at}");
    }
    let mut p = field_with(Vec2::zeros(), 0.0);
    let beside = Vec2::new(0.0, ROBOT_SIZE + 0.003);
    p.place_robot(1, beside, 0.0);
    run(&mut p, stop, 30);
    let moved = (p.robots()[1].pos - beside).norm();
    assert!(moved < 1e-4, "wheels overlapping by 7 mm pushed the robots apart by {moved} m");
}

fn only_robot_0(w: WheelSpeeds) -> [WheelSpeeds; NUM_ROBOTS] {
    let mut c = [WheelSpeeds::STOP; NUM_ROBOTS];
    c[0] = w;
    c
}

fn robot(p: &Physics, i: usize) -> BodyState {
    p.robot(i).expect("index in range")
}

#[test]
fn straight_command_reaches_the_wheel_speed_along_the_heading() {
    for heading in [0.0f32, 0.7, -2.5] {
        let start = Vec2::new(-0.25, 0.1) - 0.25 * Vec2::new(heading.cos(), heading.sin());
        let mut p = field_with(start, heading);
        run(&mut p, only_robot_0(wheels(30.0, 30.0)), 60);
        let r = robot(&p, 0);
        let dir = Vec2::new(heading.cos(), heading.sin());
        assert!((r.vel.norm() - 0.6).abs() < 0.02, "speed {}", r.vel.norm());
        assert!(r.vel.dot(&dir) > 0.59, "velocity {:?} not along {heading}", r.vel);
        let moved = r.pos - start;
        assert!(moved.dot(&dir) > 0.2 && (moved - dir * moved.dot(&dir)).norm() < 0.005);
        assert!((r.heading - heading).abs() < 0.01);
    }
}

#[test]
fn turning_follows_the_wheel_difference() {
    let mut p = field_with(Vec2::zeros(), 0.0);
    run(&mut p, only_robot_0(wheels(-10.0, 10.0)), 6);
    let r = robot(&p, 0);
    assert!(r.heading > 0.2 && r.omega > 3.0, "{r:?}");
    let mut p = field_with(Vec2::zeros(), 0.0);
    run(&mut p, only_robot_0(wheels(30.0, 20.0)), 40);
    let r = robot(&p, 0);
    assert!(r.heading < -0.2 && r.pos.y < 0.0 && r.pos.x > 0.05, "{r:?}");
}

#[test]
fn the_wheels_yaw_inertia_slows_a_spins_start_and_nothing_else() {
    let first_step = |config: PhysicsConfig, w: WheelSpeeds| {
        let mut p = Physics::new(config);
        p.place_robot(0, Vec2::zeros(), 0.0);
        p.step_frame(&only_robot_0(w), 0.016);
        robot(&p, 0)
    };
    let cube = PhysicsConfig { wheel_spin_inertia: 0.0, ..PhysicsConfig::default() };
    let (spun, spun_as_cube) =
        (first_step(PhysicsConfig::default(), wheels(-30.0, 30.0)), first_step(cube, wheels(-30.0, 30.0)));
    assert!((spun.omega - 2.54).abs() < 0.05, "FIRASim's robot gains 2.54 rad/s in its first 16 ms step: {spun:?}");
    let body = 2.4 * ROBOT_SIZE * ROBOT_SIZE / 6.0;
    let ratio = spun_as_cube.omega / spun.omega;
    assert!((ratio - (body + 0.00069) / body).abs() < 0.01, "the inertia the motors meet: {ratio}");
    let (ran, ran_as_cube) =
        (first_step(PhysicsConfig::default(), wheels(60.0, 60.0)), first_step(cube, wheels(60.0, 60.0)));
    assert_eq!(ran.vel, ran_as_cube.vel, "a straight start does not turn the wheels about the vertical");
}

#[test]
fn a_robot_told_to_turn_on_one_wheel_pivots_on_it_from_the_start() {
    let mut p = field_with(Vec2::zeros(), 0.0);
    run(&mut p, only_robot_0(wheels(0.0, 60.0)), 12);
    let r = robot(&p, 0);
    let half_track = PhysicsConfig::default().robot.wheel_base / 2.0;
    let left_wheel = r.pos + Vec2::new(-r.heading.sin(), r.heading.cos()) * half_track;
    assert!(r.heading > 0.25, "FIRASim has turned 0.34 rad by 0.2 s: {r:?}");
    assert!((left_wheel - Vec2::new(0.0, half_track)).norm() < 0.01, "the held wheel stays put: {left_wheel:?}");
}

#[test]
fn wheel_impulses_are_exact_when_free_and_bounded_when_not() {
    let (m, inertia, half_track) = (2.4, 2.4 * ROBOT_SIZE * ROBOT_SIZE / 6.0, 0.0375);
    let free = wheel_impulses(m, inertia, half_track, [0.01, 0.02], 0.0, 1.0);
    let lever = half_track * half_track / inertia;
    let change = |j: [f32; 2], k: usize| j[k] * (1.0 / m + lever) + j[1 - k] * (1.0 / m - lever);
    assert!((change(free, 0) - 0.01).abs() < 1e-6 && (change(free, 1) - 0.02).abs() < 1e-6, "{free:?}");
    let bound = 0.01;
    let held = wheel_impulses(m, inertia, half_track, [0.0, 1.0], 0.0, bound);
    assert_eq!(held[1], bound, "the far wheel saturates: {held:?}");
    assert!(held[0].abs() < bound && change(held, 0).abs() < 1e-6, "the still wheel holds its speed: {held:?}");
    let both = wheel_impulses(m, inertia, half_track, [1.0, 2.0], 0.0, bound);
    assert_eq!(both, [bound, bound], "both saturated push straight, as FIRASim's 30/60 start does");
}

#[test]
fn heading_stays_in_range_while_spinning() {
    let mut p = field_with(Vec2::zeros(), PI);
    for _ in 0..120 {
        p.step_frame(&only_robot_0(wheels(-60.0, 60.0)), DT);
        let h = robot(&p, 0).heading;
        assert!(h > -PI && h <= PI);
    }
}

#[test]
fn ball_bounces_off_a_wall_and_stays_in() {
    let mut p = field_with(Vec2::new(-0.5, -0.3), 0.0);
    p.place_ball(Vec2::new(0.1, 0.3), Vec2::new(0.0, 1.5));
    let mut max_y: f32 = 0.0;
    for _ in 0..60 {
        p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
        max_y = max_y.max(p.ball().pos.y);
    }
    let b = p.ball();
    assert!(max_y <= HALF_WIDTH - BALL_RADIUS + 0.002, "max y {max_y}");
    assert!(max_y > HALF_WIDTH - BALL_RADIUS - 0.001, "bounced early at {max_y}");
    assert!(b.vel.y < -0.1 && b.vel.y > -0.6, "rebound {:?}", b.vel);
    assert!(b.pos.y < 0.6);
}

#[test]
fn fast_ball_bounces_off_a_robot() {
    for speed in [2.0, 4.0] {
        let mut p = field_with(Vec2::new(0.2, 0.0), 0.3);
        p.place_ball(Vec2::new(-0.4, 0.0), Vec2::new(speed, 0.0));
        for _ in 0..30 {
            p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
            assert!(p.ball().pos.x < 0.2, "ball went through: {:?}", p.ball());
        }
        assert!(p.ball().pos.x < robot(&p, 0).pos.x, "{:?}", p.ball());
    }
}

#[test]
fn ball_shot_into_the_goal_stays_inside_the_goal_box_until_it_bounces_out() {
    for y in [0.0, 0.15, -0.17] {
        let mut p = field_with(Vec2::new(0.3, 0.3), 0.0);
        p.place_ball(Vec2::new(-0.4, y), Vec2::new(-2.0, 0.0));
        let mut entered = false;
        for _ in 0..180 {
            p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
            let b = p.ball().pos;
            if b.x < -HALF_LENGTH {
                entered |= b.x < -HALF_LENGTH - BALL_RADIUS;
                assert!(b.x >= -HALF_LENGTH - GOAL_DEPTH + BALL_RADIUS - 0.002, "{b:?}");
                assert!(b.y.abs() <= GOAL_WIDTH / 2.0 - BALL_RADIUS + 0.002, "{b:?}");
            }
        }
        assert!(entered, "the ball never went wholly into the goal");
        assert!(p.ball().pos.x > -HALF_LENGTH - BALL_RADIUS, "the back wall sends it out: {:?}", p.ball().pos);
    }
}

#[test]
fn a_ball_launched_without_spin_slides_to_five_sevenths_then_rolls_to_a_stop() {
    let mut p = field_with(Vec2::new(0.0, -0.4), 0.0);
    p.place_ball(Vec2::new(-0.6, 0.2), Vec2::new(0.5, 0.0));
    run(&mut p, [WheelSpeeds::STOP; NUM_ROBOTS], 6);
    let rolling = p.ball().vel.x;
    assert!((rolling - 0.5 * 5.0 / 7.0).abs() < 0.01, "rolls at {rolling}");
    let start = p.ball().pos.x;
    let mut frames = 0;
    while p.ball().vel.norm() > 0.0 && frames < 600 {
        p.step_frame(&[WheelSpeeds::STOP; NUM_ROBOTS], DT);
        frames += 1;
    }
    let expected = rolling * rolling / (2.0 * PhysicsConfig::default().ball_rolling_decel);
    let rolled = p.ball().pos.x - start;
    assert!((rolled - expected).abs() < 0.03, "rolled {rolled} m, constant deceleration says {expected}");
}

#[test]
fn a_ball_placed_rolling_keeps_its_speed_but_for_the_rolling_drag() {
    let mut p = field_with(Vec2::new(0.0, -0.4), 0.0);
    p.place_rolling_ball(Vec2::new(-0.6, 0.2), Vec2::new(0.5, 0.0));
    run(&mut p, [WheelSpeeds::STOP; NUM_ROBOTS], 6);
    let drag = 6.0 * DT * PhysicsConfig::default().ball_rolling_decel;
    let speed = p.ball().vel.x;
    assert!((speed - (0.5 - drag)).abs() < 1e-3, "rolls at {speed}, not sliding down to 5/7 of 0.5");
}

#[test]
fn a_robot_moved_into_motion_carries_on_under_its_motors() {
    let start = Vec2::new(-0.3, -0.4);
    let mut p = field_with(start, PI / 2.0);
    run(&mut p, only_robot_0(wheels(20.0, 20.0)), 45);
    let cruising = robot(&p, 0);
    let mut moved = field_with(start, PI / 2.0);
    run(&mut moved, only_robot_0(wheels(20.0, 20.0)), 1);
    moved.move_robot(0, &cruising);
    let placed = robot(&moved, 0);
    let near = |a: &BodyState, b: &BodyState| {
        (a.pos - b.pos).norm() < 1e-4 && (a.vel - b.vel).norm() < 1e-4 && (a.heading - b.heading).abs() < 1e-4
    };
    assert!(near(&placed, &cruising), "put where it was asked, at the speeds asked: {placed:?}");
    assert!(cruising.vel.norm() > 0.2, "it was moving: {cruising:?}");
    run(&mut p, only_robot_0(wheels(20.0, 20.0)), 30);
    run(&mut moved, only_robot_0(wheels(20.0, 20.0)), 30);
    let (a, b) = (robot(&p, 0), robot(&moved, 0));
    assert!(near(&a, &b), "{a:?} against {b:?}");
    moved.move_robot(0, &BodyState { pos: Vec2::new(f32::NAN, 0.1), heading: f32::INFINITY, ..cruising });
    let placed = robot(&moved, 0);
    assert!(placed.pos.x == 0.0 && placed.heading == 0.0 && placed.vel == cruising.vel, "{placed:?}");
}

#[test]
fn a_field_placed_as_a_frame_shows_it_holds_what_the_frame_shows_and_keeps_what_it_lacks() {
    use coach_core::world::{RawBall, RawFrame, RawRobot};
    let mut p = field_with(Vec2::new(0.0, -0.4), 0.0);
    let before = p.robots();
    let seen = |id, x| RawRobot { id, x, y: 0.1, orientation: 0.5, vx: 0.2, vy: -0.1, vorientation: 1.0 };
    let mut frame = RawFrame { ball: Some(RawBall { x: 0.1, y: 0.2, vx: 0.3, vy: 0.0 }), ..RawFrame::default() };
    frame.yellow.push(seen(1, -0.2)).unwrap();
    frame.blue.push(seen(2, 0.4)).unwrap();
    frame.blue.push(seen(7, 0.6)).unwrap();
    p.place_as_seen(&frame);
    let ball = p.ball();
    assert!((ball.pos - Vec2::new(0.1, 0.2)).norm() < 1e-6 && (ball.vel - Vec2::new(0.3, 0.0)).norm() < 1e-6);
    for (i, x) in [(1, -0.2), (5, 0.4)] {
        let r = robot(&p, i);
        assert!((r.pos - Vec2::new(x, 0.1)).norm() < 1e-6, "robot {i} at {r:?}");
        assert!((r.heading - 0.5).abs() < 1e-5 && (r.vel - Vec2::new(0.2, -0.1)).norm() < 1e-6 && r.omega == 1.0);
    }
    for i in [0, 2, 3, 4] {
        assert_eq!(robot(&p, i), before[i], "robot {i} is not in the frame");
    }
}

/// Whether every corner of robot `r` is on the field or in a goal, within 3 mm.
fn inside_field(r: &BodyState) -> bool {
    let tol = 0.003;
    let (c, s) = (r.heading.cos() * HALF_ROBOT, r.heading.sin() * HALF_ROBOT);
    [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].into_iter().all(|(a, b)| {
        let p = r.pos + Vec2::new(a * c - b * s, a * s + b * c);
        let (x, y) = (p.x.abs(), p.y.abs());
        let on_field = x <= HALF_LENGTH + tol
            && y <= HALF_WIDTH + tol
            && x + y <= HALF_LENGTH + HALF_WIDTH - CORNER_LEG + tol * 2f32.sqrt();
        let in_goal = x <= HALF_LENGTH + GOAL_DEPTH + tol && y <= GOAL_WIDTH / 2.0 + tol;
        on_field || in_goal
    })
}

#[test]
fn robots_at_full_speed_never_leave_the_field() {
    let mut p = Physics::new(PhysicsConfig::default());
    let commands = [
        wheels(60.0, 60.0),
        wheels(60.0, 55.0),
        wheels(-60.0, -60.0),
        wheels(60.0, 40.0),
        wheels(60.0, 60.0),
        wheels(-50.0, -60.0),
    ];
    for i in 0..NUM_ROBOTS {
        let h = robot(&p, i).heading + 0.6 * i as f32;
        p.place_robot(i, robot(&p, i).pos, h);
    }
    for frame in 0..300 {
        p.step_frame(&commands, DT);
        for i in 0..NUM_ROBOTS {
            let r = robot(&p, i);
            assert!(inside_field(&r), "robot {i} out at frame {frame}: {r:?}");
        }
        let b = p.ball().pos;
        assert!(b.x.abs() < HALF_LENGTH + GOAL_DEPTH && b.y.abs() < HALF_WIDTH, "{b:?}");
    }
}

#[test]
fn robot_pushes_the_ball() {
    let mut p = field_with(Vec2::new(-0.3, 0.0), 0.0);
    p.place_ball(Vec2::new(-0.2, 0.0), Vec2::zeros());
    run(&mut p, only_robot_0(wheels(20.0, 20.0)), 90);
    let b = p.ball();
    assert!(b.pos.x > 0.05 && b.vel.x > 0.2, "ball {b:?}");
    assert!(b.pos.x > robot(&p, 0).pos.x + HALF_ROBOT + BALL_RADIUS - 0.005);
}

#[test]
fn a_robot_at_full_speed_cannot_shove_one_that_brakes() {
    for victim_heading in [0.0, PI / 2.0] {
        let mut p = field_with(Vec2::new(-0.65, 0.0), 0.0);
        p.place_robot(1, Vec2::new(-0.1, 0.0), victim_heading);
        run(&mut p, only_robot_0(wheels(60.0, 60.0)), 150);
        let (pusher, victim) = (robot(&p, 0), robot(&p, 1));
        assert!(victim.pos.x < 0.0, "victim shoved to {:?} in 1.6 s of pushing", victim.pos);
        assert!(victim.pos.x - pusher.pos.x > ROBOT_SIZE - 0.005, "{pusher:?} {victim:?}");
    }
}

#[test]
fn robots_driving_head_on_stall() {
    let mut p = field_with(Vec2::new(-0.2, 0.0), 0.0);
    p.place_robot(3, Vec2::new(0.2, 0.0), PI);
    let mut c = only_robot_0(wheels(60.0, 60.0));
    c[3] = wheels(60.0, 60.0);
    run(&mut p, c, 120);
    let (a, b) = (robot(&p, 0), robot(&p, 3));
    assert!((a.pos.x + HALF_ROBOT).abs() < 0.02 && (b.pos.x - HALF_ROBOT).abs() < 0.02);
    assert!(a.vel.norm() < 0.05 && b.vel.norm() < 0.05, "{a:?} {b:?}");
}

#[test]
fn a_pile_of_robots_against_a_wall_stays_apart() {
    let mut p = field_with(Vec2::new(0.6, 0.4), 0.0);
    for i in 1..4 {
        p.place_robot(i, Vec2::new(0.6 - 0.1 * i as f32, 0.4 + 0.01 * i as f32), 0.0);
    }
    let mut c = [WheelSpeeds::STOP; NUM_ROBOTS];
    c[..4].fill(wheels(60.0, 60.0));
    let mut worst: f32 = 0.0;
    for _ in 0..180 {
        p.step_frame(&c, DT);
        for i in 0..3 {
            let gap = robot(&p, i).pos.x - robot(&p, i + 1).pos.x;
            worst = worst.max(ROBOT_SIZE - gap);
        }
        worst = worst.max(robot(&p, 0).pos.x - (HALF_LENGTH - HALF_ROBOT));
    }
    assert!(worst < 0.004, "overlap {worst}");
    assert!((0..4).all(|i| inside_field(&robot(&p, i))));
}

fn lcg(state: &mut u64) -> f32 {
    *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*state >> 40) as f32 / (1u64 << 24) as f32) * 140.0 - 70.0
}

fn bits(s: &BodyState) -> [u32; 6] {
    [s.pos.x, s.pos.y, s.heading, s.vel.x, s.vel.y, s.omega].map(f32::to_bits)
}

#[test]
fn same_commands_give_bit_identical_states() {
    let mut a = Physics::new(PhysicsConfig::default());
    let mut b = Physics::new(PhysicsConfig::default());
    a.place_ball(Vec2::new(0.1, 0.05), Vec2::new(-1.5, 0.7));
    b.place_ball(Vec2::new(0.1, 0.05), Vec2::new(-1.5, 0.7));
    let mut seed = 7u64;
    for frame in 0..600 {
        if frame % 30 == 0 {
            let commands = core::array::from_fn(|_| wheels(lcg(&mut seed), lcg(&mut seed)));
            a.step_frame(&commands, DT);
            b.step_frame(&commands, DT);
        } else {
            let commands = [wheels(40.0, 35.0); NUM_ROBOTS];
            a.step_frame(&commands, DT);
            b.step_frame(&commands, DT);
        }
    }
    assert_eq!(bits(&a.ball()), bits(&b.ball()));
    for i in 0..NUM_ROBOTS {
        assert_eq!(bits(&robot(&a, i)), bits(&robot(&b, i)));
    }
}

fn all_finite(p: &Physics) -> bool {
    let finite = |s: BodyState| bits(&s).iter().all(|&b| f32::from_bits(b).is_finite());
    finite(p.ball()) && p.robots().into_iter().all(finite)
}

#[test]
fn non_finite_inputs_leave_states_finite() {
    let mut p = Physics::new(PhysicsConfig::default());
    let weird = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, f32::NAN];
    let commands = core::array::from_fn(|i| wheels(weird[i], weird[(i + 1) % 6]));
    run(&mut p, commands, 120);
    assert!(all_finite(&p));
    p.place_robot(0, Vec2::new(f32::NAN, 0.1), f32::INFINITY);
    p.place_ball(Vec2::new(0.0, f32::NAN), Vec2::new(f32::INFINITY, 0.0));
    p.step_frame(&commands, f32::NAN);
    p.step_frame(&commands, -1.0);
    p.step_frame(&commands, f32::INFINITY);
    p.step_frame(&commands, 0.0);
    run(&mut p, commands, 60);
    assert!(all_finite(&p));
    assert!(p.robot(NUM_ROBOTS).is_none() && p.wheel_speeds(99).is_none());
    p.place_robot(99, Vec2::zeros(), 0.0);
}

#[test]
fn physics_is_send() {
    fn assert_send<T: Send>() {}
    assert_send::<Physics>();
}

#[test]
#[ignore = "timing; run with --release -- --ignored --nocapture"]
fn physics_cost_per_frame() {
    let mut p = Physics::new(PhysicsConfig::default());
    let mut seed = 3u64;
    let frames = 60 * 60 * 5;
    let start = std::time::Instant::now();
    let mut commands = [WheelSpeeds::STOP; NUM_ROBOTS];
    for frame in 0..frames {
        if frame % 20 == 0 {
            commands = core::array::from_fn(|_| wheels(lcg(&mut seed), lcg(&mut seed)));
        }
        if frame % 600 == 0 {
            p.place_ball(Vec2::zeros(), Vec2::new(lcg(&mut seed) / 40.0, lcg(&mut seed) / 40.0));
        }
        p.step_frame(&commands, DT);
    }
    let per_frame = start.elapsed().as_secs_f64() / frames as f64;
    println!(
        "physics: {:.2} µs per frame ({} substeps), {:.0}x real time",
        per_frame * 1e6,
        p.config().substeps,
        DT as f64 / per_frame
    );
}
