//! The field's side of refereeing, shared by [`Match`](super::game::Match) and the FIRASim
//! server ([`crate::net::sim_server`]): one judged frame (physics, the referee's look, robots
//! put back inside the walls) and placing both teams and the ball for a restart with coach-core's
//! placements. Both callers decide what to do with a restart; only they differ in that.

use coach_core::field::{Quadrant, Side, Vec2};
use coach_core::formation::Formation;
use coach_core::placement::{self, Situation};
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

use super::physics::{NUM_ROBOTS, Physics};
use super::referee::{Referee, Restart, Snapshot};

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
    let snapshot = Snapshot {
        ball: physics.ball().pos,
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

/// Places both teams (yellow's formation first) and the ball for `restart`, each team where
/// coach-core's placement puts it on its side, moved by `offset(slot)` when that gives one.
pub fn place_for_restart(
    physics: &mut Physics,
    referee: &Referee,
    restart: Restart,
    formations: [Formation; 2],
    offset: impl Fn(usize) -> Option<Vec2>,
) {
    let mut ball = Vec2::zeros();
    for color in [TeamColor::Yellow, TeamColor::Blue] {
        let side = referee.side(color);
        let situation = match restart.situation {
            Situation::FreeBall(q) => Situation::FreeBall(Quadrant::of(side.to_team(q.free_ball_mark()))),
            other => other,
        };
        let kicking = restart.kicker == Some(color);
        let p = placement::place(situation, kicking, formations[color_index(color)]);
        if kicking || restart.kicker.is_none() {
            ball = side.to_absolute(p.ball);
        }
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
            physics.place_robot(slot, pos, heading);
        }
    }
    if let (None, Situation::FreeBall(q)) = (restart.kicker, restart.situation) {
        ball = q.free_ball_mark();
    }
    physics.place_ball(ball, Vec2::zeros());
}
