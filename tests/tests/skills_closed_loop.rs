//! Closed-loop tests of coach-core's role skills in the rapier simulator: the same code that
//! drives the robots at a competition, driving simulated robots until they do their job.

use coach_core::field::{HALF_LENGTH, Side, Vec2};
use coach_core::formation::Formation;
use coach_core::motion::{MotionController, Target};
use coach_core::robot::WheelSpeeds;
use coach_core::rules;
use coach_core::skills::TeamSkills;
use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor, World};
use coach_host::sim::physics::{NUM_ROBOTS, Physics, PhysicsConfig};

const DT: f32 = 1.0 / 60.0;

/// Vision of the physics with only the listed yellow robots seen, as yellow (defending −x) sees it.
fn yellow_world(physics: &Physics, seen: &[usize]) -> World {
    let b = physics.ball();
    let mut raw =
        RawFrame { ball: Some(RawBall { x: b.pos.x, y: b.pos.y, vx: b.vel.x, vy: b.vel.y }), ..RawFrame::default() };
    for &i in seen {
        let r = physics.robot(i).expect("robot index in range");
        let robot = RawRobot {
            id: i as u32,
            x: r.pos.x,
            y: r.pos.y,
            orientation: r.heading,
            vx: r.vel.x,
            vy: r.vel.y,
            vorientation: r.omega,
        };
        raw.yellow.push(robot).expect("room for three robots");
    }
    World::from_raw(&raw, TeamColor::Yellow, Side::Left).expect("simulated vision is valid")
}

/// A field with every robot parked out of play, side by side against a side wall in the own
/// half. The skills do not see them, so they stand close enough together that the ball cannot
/// roll into a gap between them where no robot could reach it.
fn empty_field() -> Physics {
    let mut p = Physics::new(PhysicsConfig::default());
    for i in 0..NUM_ROBOTS {
        let x = -0.58 + 0.078 * i as f32;
        p.place_robot(i, Vec2::new(x, -0.60), 0.0);
    }
    p
}

fn run_until(
    physics: &mut Physics,
    frames: usize,
    mut control: impl FnMut(&Physics) -> [WheelSpeeds; 3],
    mut done: impl FnMut(&Physics) -> bool,
) -> Option<usize> {
    for frame in 0..frames {
        let wheels = control(physics);
        let mut commands = [WheelSpeeds::STOP; NUM_ROBOTS];
        commands[..3].copy_from_slice(&wheels);
        physics.step_frame(&commands, DT);
        if done(physics) {
            return Some(frame);
        }
    }
    None
}

/// From 100 starts over the field (robot and ball anywhere, any heading), a lone attacker
/// scores within 20 s from at least 80: it gets behind the ball and pushes it in from wherever
/// it starts. It does not from all: a ball it pushes into a corner can stay there (9 of these
/// 100, with box wheels as with polyline wheels).
#[test]
fn a_lone_attacker_scores_into_an_empty_goal_from_most_starts() {
    let skills = TeamSkills::default();
    let mut missed = Vec::new();
    for i in 0..20 {
        for j in 0..5 {
            let robot = Vec2::new(0.2 + 0.012 * i as f32, -0.4 + 0.2 * j as f32);
            let ball = Vec2::new(0.3 - 0.3 * (i % 3) as f32, 0.25 - 0.1 * j as f32);
            let heading = 0.4 * i as f32;
            let mut p = empty_field();
            p.place_robot(0, robot, heading);
            p.place_ball(ball, Vec2::zeros());
            let formation: Formation = "ADD".parse().unwrap();
            let scored = run_until(
                &mut p,
                60 * 20,
                |p| skills.commands(&yellow_world(p, &[0]), formation),
                |p| rules::goal_entered(p.ball().pos) == Some(coach_core::field::Goal::Opponent),
            );
            if scored.is_none() {
                missed.push((robot, heading, ball, p.ball().pos));
            }
        }
    }
    assert!(
        missed.len() <= 20,
        "no goal within 20 s from {} of 100 starts (robot, heading, ball, ball at the end): {missed:?}",
        missed.len()
    );
}

#[test]
fn the_goalkeeper_stops_straight_shots() {
    let skills = TeamSkills::default();
    let mut saved = 0;
    let shots = [-0.15f32, -0.08, 0.0, 0.08, 0.15];
    for aim_y in shots {
        let mut p = empty_field();
        p.place_robot(0, Vec2::new(-0.70, 0.0), std::f32::consts::FRAC_PI_2);
        let from = Vec2::new(-0.1, 0.2);
        let to = Vec2::new(-HALF_LENGTH - 0.05, aim_y);
        p.place_ball(from, (to - from).normalize() * 0.8);
        let formation: Formation = "GDD".parse().unwrap();
        let conceded = run_until(
            &mut p,
            90,
            |p| skills.commands(&yellow_world(p, &[0]), formation),
            |p| rules::goal_entered(p.ball().pos) == Some(coach_core::field::Goal::Own),
        );
        if conceded.is_none() {
            saved += 1;
        }
    }
    assert!(saved >= 4, "the goalkeeper saved only {saved} of {} shots", shots.len());
}

#[test]
fn a_robot_reaches_a_target_pose() {
    let motion = MotionController::default();
    for (start, heading, goal) in [
        (Vec2::new(-0.5, -0.3), 0.0, Vec2::new(0.4, 0.3)),
        (Vec2::new(0.3, 0.3), 1.0, Vec2::new(-0.2, -0.1)),
        (Vec2::new(0.0, 0.0), -2.0, Vec2::new(0.0, 0.4)),
    ] {
        let mut p = empty_field();
        p.place_ball(Vec2::new(0.7, 0.6), Vec2::zeros());
        p.place_robot(0, start, heading);
        let target = Target { final_heading: Some(1.0), allow_reverse: true, ..Target::point(goal) };
        let reached = run_until(
            &mut p,
            60 * 6,
            |p| {
                let w = yellow_world(p, &[0]);
                let robot = w.ours[0].expect("robot 0 is seen");
                [motion.drive_to(&robot, &target, &[]), WheelSpeeds::STOP, WheelSpeeds::STOP]
            },
            |p| {
                let r = p.robot(0).unwrap();
                let facing = (r.heading - 1.0).sin().abs() < 0.1;
                (r.pos - goal).norm() < 0.02 && facing && r.vel.norm() < 0.05
            },
        );
        assert!(reached.is_some(), "did not reach {goal:?} from {start:?}: ended at {:?}", p.robot(0).unwrap());
    }
}
