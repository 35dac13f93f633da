//! The field's side of refereeing, shared by [`Match`](super::game::Match) and the FIRASim
//! server ([`crate::net::sim_server`]): one judged frame (physics, the referee's look, robots
//! put back inside the walls) and placing both teams and the ball for a restart with coach-core's
//! placements. Both callers decide what to do with a restart; only they differ in that.

use coach_core::field::{Goal, Quadrant, Side, Vec2};
use coach_core::formation::Formation;
use coach_core::placement::{self, Situation};
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

use super::physics::{NUM_ROBOTS, Physics};
use super::referee::{Referee, Restart, Snapshot};
use super::referee_placement;

/// Index of a team's first robot slot divided by [`ROBOTS_PER_TEAM`]: yellow 0, blue 1.
pub(crate) fn color_index(color: TeamColor) -> usize {
    match color {
        TeamColor::Yellow => 0,
        TeamColor::Blue => 1,
    }
}

/// Plays one frame of `dt` seconds with `commands` and shows it to the referee. Returns the
/// restart it called, left for the caller to carry out; without one, robots squeezed out of the
/// field are put back.
pub fn judged_step(
    physics: &mut Physics,
    referee: &mut Referee,
    commands: &[WheelSpeeds; NUM_ROBOTS],
    dt: f32,
) -> Option<Restart> {
    physics.step_frame(commands, dt);
    let robots = physics.robots();
    let ball = physics.ball();
    let snapshot = Snapshot {
        ball: ball.pos,
        ball_vel: ball.vel,
        yellow: [robots[0].pos, robots[1].pos, robots[2].pos],
        blue: [robots[3].pos, robots[4].pos, robots[5].pos],
    };
    let restart = referee.observe(&snapshot);
    if restart.is_none() {
        for (color, id, pos) in referee.put_back_strays(&snapshot) {
            let slot = color_index(color) * ROBOTS_PER_TEAM + id;
            let heading = robots.get(slot).map_or(0.0, |r| r.heading);
            physics.place_robot(slot, pos, heading);
        }
    }
    restart
}

/// The team and id of physics slot `slot`.
pub fn slot_robot(slot: usize) -> (TeamColor, usize) {
    (if slot < ROBOTS_PER_TEAM { TeamColor::Yellow } else { TeamColor::Blue }, slot % ROBOTS_PER_TEAM)
}

/// VSSReferee's default placement of both teams for `restart` (by physics slot), each team's
/// goalkeeper the robot its formation makes one (else robot 0), with the ball at `ball`.
pub fn referee_defaults(
    referee: &Referee,
    restart: Restart,
    formations: [Formation; 2],
    ball: Vec2,
) -> [(Vec2, f32); NUM_ROBOTS] {
    let mut poses = [(Vec2::zeros(), 0.0f32); NUM_ROBOTS];
    for color in [TeamColor::Yellow, TeamColor::Blue] {
        let c = color_index(color);
        let roles = formations[c].roles();
        let goalkeeper = roles.iter().position(|r| *r == coach_core::formation::Role::Goalkeeper).unwrap_or(0);
        let kicking = match restart.situation {
            Situation::FreeBall(q) => referee.side(color).to_team(q.free_ball_mark()).x > 0.0,
            _ => restart.kicker == Some(color),
        };
        let team =
            referee_placement::default_placement(restart.situation, kicking, referee.side(color), goalkeeper, ball);
        poses[c * ROBOTS_PER_TEAM..(c + 1) * ROBOTS_PER_TEAM].copy_from_slice(&team);
    }
    poses
}

/// Places both teams and the ball for `restart`, as VSSReferee does with the teams' own
/// placements: each team where coach-core's placement puts it on its side (moved by
/// `offset(slot)` when that gives one), then the ball on VSSReferee's spot. When two robots would
/// stand closer than [`placement::MIN_ROBOT_DISTANCE`], the referee logs the refusal and places
/// both teams at its own defaults instead, as VSSReferee does once a person accepts.
pub fn place_for_restart(
    physics: &mut Physics,
    referee: &mut Referee,
    restart: Restart,
    formations: [Formation; 2],
    offset: impl Fn(usize) -> Option<Vec2>,
) {
    let mut poses = [(Vec2::zeros(), 0.0f32); NUM_ROBOTS];
    for color in [TeamColor::Yellow, TeamColor::Blue] {
        let side = referee.side(color);
        let situation = match restart.situation {
            Situation::FreeBall(q) => Situation::FreeBall(Quadrant::of(side.to_team(q.free_ball_mark()))),
            other => other,
        };
        let kicking = restart.kicker == Some(color);
        let p = placement::place(situation, kicking, formations[color_index(color)]);
        for (id, pose) in p.robots.iter().enumerate() {
            let slot = color_index(color) * ROBOTS_PER_TEAM + id;
            let mut pos = side.to_absolute(pose.pos);
            if let Some(d) = offset(slot) {
                pos += d;
            }
            let heading = match side {
                Side::Left => pose.heading,
                Side::Right => pose.heading + std::f32::consts::PI,
            };
            poses[slot] = (pos, heading);
        }
    }
    let kicker_side = referee.side(restart.kicker.unwrap_or(TeamColor::Yellow));
    let keeper_y = |poses: &[(Vec2, f32); NUM_ROBOTS]| {
        let base = color_index(restart.kicker.unwrap_or(TeamColor::Yellow)) * ROBOTS_PER_TEAM;
        let own = kicker_side.to_absolute(Goal::Own.center());
        poses[base..base + ROBOTS_PER_TEAM]
            .iter()
            .map(|p| p.0)
            .find(|p| coach_core::field::in_goal_area(kicker_side.to_team(*p), Goal::Own))
            .map_or(own.y, |p| p.y)
    };
    let mut ball = referee_placement::ball_spot(restart.situation, kicker_side, keeper_y(&poses));
    let positions = poses.map(|p| p.0);
    if let Some((a, b)) = placement::first_collision(&positions) {
        referee.refuse_placement(slot_robot(a), slot_robot(b));
        poses = referee_defaults(referee, restart, formations, ball);
        ball = referee_placement::ball_spot(restart.situation, kicker_side, keeper_y(&poses));
    }
    for (slot, (pos, heading)) in poses.into_iter().enumerate() {
        physics.place_robot(slot, pos, heading);
    }
    physics.place_ball(ball, Vec2::zeros());
}
