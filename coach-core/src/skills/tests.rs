//! Unit tests of the role skills and of the team coordination.

use super::*;
use crate::world::Ball;

fn world_with(ball: Vec2, ours: [Option<Vec2>; 3]) -> World {
    World {
        ball: Ball { pos: ball, vel: Vec2::zeros() },
        ours: ours.map(|p| p.map(|p| Robot::at(p, 0.0))),
        theirs: [None; 3],
    }
}

fn target_of(a: Action) -> Vec2 {
    match a {
        Action::Drive { target, .. } => target.pos,
        other => panic!("expected a drive, got {other:?}"),
    }
}

#[test]
fn the_defender_stands_on_the_ball_goal_segment() {
    let s = TeamSkills::default();
    let ball = Vec2::new(0.2, 0.3);
    let w = world_with(ball, [None, Some(Vec2::new(-0.3, -0.3)), None]);
    let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
    let goal = Goal::Own.center();
    let along = (t - goal).normalize().dot(&(ball - goal).normalize());
    assert!(along > 0.9999, "on the segment: {t:?}");
    assert!((t.x - s.params.defender_line_x).abs() < 1e-6);
}

#[test]
fn the_defender_never_targets_its_own_area() {
    let s = TeamSkills::default();
    for y in [-0.3f32, 0.0, 0.3] {
        let w = world_with(Vec2::new(-0.68, y), [None, Some(Vec2::new(-0.3, 0.0)), None]);
        let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
        assert!(!field::in_goal_area(t, Goal::Own), "{t:?}");
    }
}

#[test]
fn a_defender_behind_a_ball_on_the_side_wall_runs_it_along_the_wall() {
    let s = TeamSkills::default();
    let ball = Vec2::new(-0.3, 0.6);
    let w = world_with(ball, [None, Some(ball - along_wall(ball) * 0.08), None]);
    let t = target_of(s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1));
    assert!(t.x > ball.x + 0.15 && t.y < ball.y - 0.03, "along the wall and off it, not into it: {t:?}");
}

#[test]
fn a_defender_beside_a_ball_pinned_on_the_wall_sweeps_it_off() {
    let s = TeamSkills::default();
    let ball = Vec2::new(-0.5, 0.6);
    let w = world_with(ball, [None, Some(Vec2::new(-0.52, 0.535)), None]);
    match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
        Action::Spin(rate) => assert!(rate.abs() > 0.0),
        other => panic!("pushing it from the goal side pins it on the wall: {other:?}"),
    }
}

#[test]
fn a_defender_goes_behind_a_ball_on_the_wall_before_clearing_it() {
    let s = TeamSkills::default();
    let ball = Vec2::new(-0.5, 0.6);
    let w = world_with(ball, [None, Some(Vec2::new(-0.45, 0.5)), None]);
    match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
        Action::Drive { target, avoid_ball } => {
            assert!(avoid_ball, "it goes round the ball");
            assert!(target.pos.x < ball.x, "to the ball's own-goal side along the wall: {:?}", target.pos);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_robot_but_the_goalkeeper_stays_on_the_edge_of_its_area() {
    let s = TeamSkills::default();
    let edge = Vec2::new(-(HALF_LENGTH - GOAL_AREA_DEPTH) + 0.02, 0.1);
    let w = world_with(Vec2::new(-0.2, 0.3), [Some(Vec2::new(-0.7, 0.0)), Some(edge), Some(Vec2::new(0.0, 0.0))]);
    let actions = s.actions(&w, Formation::BALANCED);
    let t = target_of(actions[1]);
    assert_eq!(t, keep_out_of_area(edge, Goal::Own), "it steps straight back out");
    assert!(!near_own_area(t, AREA_GUARD));
}

#[test]
fn the_goalkeeper_clears_a_slow_ball_off_the_edge_of_its_area() {
    let s = TeamSkills::default();
    let ball = Vec2::new(-(HALF_LENGTH - GOAL_AREA_DEPTH) + 0.01, 0.06);
    let w = world_with(ball, [Some(Vec2::new(-0.7, -0.02)), Some(Vec2::new(-0.49, 0.03)), None]);
    let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
    assert!((t - ball).norm() < 0.1, "it goes to the ball, not to its line: {t:?}");
    let far = world_with(Vec2::new(-0.3, 0.06), [Some(Vec2::new(-0.7, -0.02)), None, None]);
    let t = target_of(s.keep_goal(&far, far.ours[0].as_ref().unwrap(), 0, 1));
    assert!((t.x - s.params.goalkeeper_line_x).abs() < 1e-6, "a ball farther out is not its: {t:?}");
}

#[test]
fn a_defender_whose_spot_behind_a_ball_on_the_wall_is_clamped_pushes_from_there() {
    let s = TeamSkills::default();
    let ball = Vec2::new(-0.52, -0.626);
    let spot = keep_out_of_area(clamp_to_field(ball - along_wall(ball) * s.params.approach_distance), Goal::Own);
    let w = world_with(ball, [None, Some(spot), None]);
    match s.defend(&w, w.ours[1].as_ref().unwrap(), 0, 1) {
        Action::Drive { target, avoid_ball: false } => assert!(target.pos.x > ball.x + 0.15, "{:?}", target.pos),
        other => panic!("standing on the clamped spot for ever: {other:?}"),
    }
}

#[test]
fn the_goalkeeper_stays_in_the_goal_mouth() {
    let s = TeamSkills::default();
    for y in [-0.6f32, -0.1, 0.0, 0.4, 0.6] {
        let w = world_with(Vec2::new(0.0, y), [Some(Vec2::new(-0.7, 0.0)), None, None]);
        let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
        assert!(t.y.abs() <= GOAL_WIDTH / 2.0, "{t:?}");
        assert!((t.x - s.params.goalkeeper_line_x).abs() < 1e-6);
    }
}

#[test]
fn the_goalkeeper_moves_to_where_a_shot_will_cross() {
    let s = TeamSkills::default();
    let mut w = world_with(Vec2::new(0.0, 0.0), [Some(Vec2::new(-0.7, 0.0)), None, None]);
    w.ball.vel = Vec2::new(-1.0, -0.1);
    let t = target_of(s.keep_goal(&w, w.ours[0].as_ref().unwrap(), 0, 1));
    assert!((t.y - -0.07).abs() < 1e-3, "{t:?}");
}

#[test]
fn the_attacker_approaches_from_behind_the_ball() {
    let s = TeamSkills::default();
    let ball = Vec2::new(0.2, 0.2);
    let w = world_with(ball, [Some(Vec2::new(0.5, 0.4)), None, None]);
    let a = s.attack(&w, w.ours[0].as_ref().unwrap());
    let Action::Drive { target, avoid_ball } = a else { panic!("{a:?}") };
    assert!(avoid_ball, "it is in front of the ball and must go round it");
    let aim = s.aim(ball);
    let offset = target.pos - ball;
    assert!(offset.dot(&aim) < 0.0, "not past the ball: {:?}", target.pos);
    assert!(cross(aim, offset).abs() > 0.1, "beside the ball, to go round it: {:?}", target.pos);
    let behind = world_with(ball, [Some(Vec2::new(-0.3, 0.5)), None, None]);
    let t = target_of(s.attack(&behind, behind.ours[0].as_ref().unwrap()));
    assert!((t - ball).dot(&aim) < -0.05, "lines up behind the ball: {t:?}");
}

#[test]
fn an_aligned_attacker_pushes_toward_the_goal() {
    let s = TeamSkills::default();
    let w = world_with(Vec2::new(0.3, 0.0), [Some(Vec2::new(0.2, 0.0)), None, None]);
    let t = target_of(s.attack(&w, w.ours[0].as_ref().unwrap()));
    assert!(t.x > 0.4);
}

#[test]
fn attackers_do_not_pile_up() {
    let s = TeamSkills::default();
    let w = world_with(
        Vec2::new(0.5, 0.1),
        [Some(Vec2::new(0.1, 0.0)), Some(Vec2::new(0.2, 0.1)), Some(Vec2::new(0.0, -0.2))],
    );
    let actions = s.actions(&w, Formation::HEAVILY_OFFENSIVE);
    let targets = actions.map(target_of);
    for i in 0..3 {
        for j in i + 1..3 {
            assert!((targets[i] - targets[j]).norm() > 0.15, "{targets:?}");
        }
        assert!(!field::in_goal_area(targets[i], Goal::Opponent) || i == 1, "{targets:?}");
    }
}

#[test]
fn unseen_robots_stop_and_wheels_are_finite() {
    let s = TeamSkills::default();
    let w = world_with(Vec2::new(0.0, 0.0), [Some(Vec2::new(-0.2, 0.0)), None, Some(Vec2::new(-0.6, 0.1))]);
    for f in Formation::all() {
        let wheels = s.commands(&w, f);
        assert_eq!(wheels[1], WheelSpeeds::STOP);
        assert!(wheels.iter().all(|w| w.left.is_finite() && w.right.is_finite()));
    }
}
