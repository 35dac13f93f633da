//! The policy's input: per-frame features, stacked over time into one fixed-size vector.
//!
//! Each frame becomes [`FRAME_DIM`] floats, all in the team frame and normalised to about
//! [−1, 1]. A policy sees [`STACK_FRAMES`] of them, taken every [`STACK_INTERVAL`] frames from
//! the last [`STACK_CAPACITY`] (the paper's code: 4 of the last 60, every 15th), oldest first:
//! `OBS_DIM = STACK_FRAMES × FRAME_DIM`. Models record [`OBS_VERSION`]; any change to this layout
//! bumps it.
//!
//! | offset | count | feature | scale |
//! |---|---|---|---|
//! | 0 | 2 | ball x, y | ÷ 0.85, ÷ 0.65 |
//! | 2 | 2 | ball vx, vy | ÷ 2 m/s |
//! | 4 + 7i | 2 | own robot i x, y | ÷ 0.85, ÷ 0.65 |
//! | 6 + 7i | 2 | own robot i sin θ, cos θ | — |
//! | 8 + 7i | 2 | own robot i vx, vy | ÷ 1.5 m/s |
//! | 10 + 7i | 1 | own robot i seen (1) or not (0) | — |
//! | 25 + 5j | 2 | opponent j x, y | ÷ 0.85, ÷ 0.65 |
//! | 27 + 5j | 2 | opponent j vx, vy | ÷ 1.5 m/s |
//! | 29 + 5j | 1 | opponent j seen (1) or not (0) | — |
//! | 40 | 1 | goal difference (ours − theirs) | ÷ 10 |
//! | 41 | 1 | match time left | fraction, 1 → 0 |
//! | 42 + i | 1 | own robot i's role in the formation in force | attacker −0.67, defender 0, goalkeeper 0.67 |
//!
//! The roles are the coach's own state, not the camera's: without them a policy cannot tell a
//! decision that keeps the formation from one that swaps the keeper with an attacker (version 1
//! of this layout had no roles).
//! Every value is clamped to ±[`FEATURE_LIMIT`], so any valid world gives finite, bounded
//! features. An unseen robot has all its features 0, its `seen` flag included.
//!
//! ```
//! use coach_core::observation::{self, MatchInfo, FRAME_DIM};
//! use coach_core::world::World;
//! use coach_core::formation::Formation;
//! let f = observation::frame_features(&World::default(), &MatchInfo::KICK_OFF, Formation::BALANCED);
//! assert_eq!(f.len(), FRAME_DIM);
//! assert_eq!((f[41], f[42]), (1.0, 0.67), "time left, then robot 0 keeps goal in GDA");
//! ```

use crate::field::{GOAL_DEPTH, HALF_LENGTH, HALF_WIDTH, Vec2};
use crate::formation::{Formation, Role};
use crate::stack::FrameStack;
use crate::world::{ROBOTS_PER_TEAM, Robot, World};

/// Version of the observation layout; models record it and are refused on a mismatch.
pub const OBS_VERSION: u32 = 2;
/// Floats per frame.
pub const FRAME_DIM: usize = 4 + 7 * ROBOTS_PER_TEAM + 5 * ROBOTS_PER_TEAM + 2 + ROBOTS_PER_TEAM;
/// Frames a policy sees.
pub const STACK_FRAMES: usize = 4;
/// Frames between two sampled frames.
pub const STACK_INTERVAL: usize = 15;
/// Frames the stack keeps.
pub const STACK_CAPACITY: usize = 60;
/// Length of the policy input.
pub const OBS_DIM: usize = STACK_FRAMES * FRAME_DIM;
/// Largest magnitude of any feature.
pub const FEATURE_LIMIT: f32 = 1.5;

const X_SCALE: f32 = HALF_LENGTH + GOAL_DEPTH;
const Y_SCALE: f32 = HALF_WIDTH;
const BALL_SPEED_SCALE: f32 = 2.0;
const ROBOT_SPEED_SCALE: f32 = 1.5;
const GOAL_DIFFERENCE_SCALE: f32 = 10.0;

const _: () = assert!(FRAME_DIM == 45);
const _: () = assert!((STACK_FRAMES - 1) * STACK_INTERVAL < STACK_CAPACITY, "sampled frames must fit in the stack");

/// One frame's features.
pub type FrameFeatures = [f32; FRAME_DIM];
/// The policy input.
pub type Observation = [f32; OBS_DIM];
/// The frame stack a coach keeps.
pub type ObservationStack = FrameStack<FrameFeatures, STACK_CAPACITY>;

/// Names of the per-frame features, in layout order (for model cards and logs).
#[rustfmt::skip]
pub const FRAME_LAYOUT: [&str; FRAME_DIM] = [
    "ball.x", "ball.y", "ball.vx", "ball.vy",
    "own0.x", "own0.y", "own0.sin", "own0.cos", "own0.vx", "own0.vy", "own0.seen",
    "own1.x", "own1.y", "own1.sin", "own1.cos", "own1.vx", "own1.vy", "own1.seen",
    "own2.x", "own2.y", "own2.sin", "own2.cos", "own2.vx", "own2.vy", "own2.seen",
    "opp0.x", "opp0.y", "opp0.vx", "opp0.vy", "opp0.seen",
    "opp1.x", "opp1.y", "opp1.vx", "opp1.vy", "opp1.seen",
    "opp2.x", "opp2.y", "opp2.vx", "opp2.vy", "opp2.seen",
    "goal_difference", "time_left",
    "own0.role", "own1.role", "own2.role",
];

/// What the coach knows of the match beyond the field: score and clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchInfo {
    /// Goals scored by our team.
    pub goals_for: u16,
    /// Goals scored against us.
    pub goals_against: u16,
    /// Fraction of the match still to play, 1 at kick-off, 0 at the end.
    pub time_left: f32,
}

impl MatchInfo {
    /// 0–0 with the whole match to play.
    pub const KICK_OFF: MatchInfo = MatchInfo { goals_for: 0, goals_against: 0, time_left: 1.0 };

    /// Goals for minus goals against.
    pub fn goal_difference(&self) -> i32 {
        i32::from(self.goals_for) - i32::from(self.goals_against)
    }
}

fn bounded(x: f32) -> f32 {
    if x.is_finite() { x.clamp(-FEATURE_LIMIT, FEATURE_LIMIT) } else { 0.0 }
}

fn write_position(out: &mut [f32], p: Vec2) {
    if let [x, y, ..] = out {
        *x = bounded(p.x / X_SCALE);
        *y = bounded(p.y / Y_SCALE);
    }
}

fn write_velocity(out: &mut [f32], v: Vec2, scale: f32) {
    if let [x, y, ..] = out {
        *x = bounded(v.x / scale);
        *y = bounded(v.y / scale);
    }
}

fn write_own(out: &mut [f32], robot: &Option<Robot>) {
    out.iter_mut().for_each(|v| *v = 0.0);
    if let (Some(r), [pos @ .., sin, cos, vx, vy, seen]) = (robot, &mut *out) {
        write_position(pos, r.pos);
        *sin = bounded(r.heading.y);
        *cos = bounded(r.heading.x);
        *vx = bounded(r.vel.x / ROBOT_SPEED_SCALE);
        *vy = bounded(r.vel.y / ROBOT_SPEED_SCALE);
        *seen = 1.0;
    }
}

fn write_opponent(out: &mut [f32], robot: &Option<Robot>) {
    out.iter_mut().for_each(|v| *v = 0.0);
    if let Some(r) = robot {
        write_position(out, r.pos);
        if let Some(rest) = out.get_mut(2..) {
            write_velocity(rest, r.vel, ROBOT_SPEED_SCALE);
        }
        if let Some(seen) = out.get_mut(4) {
            *seen = 1.0;
        }
    }
}

/// The features of one frame, seen with `in_force` the formation in force.
pub fn frame_features(world: &World, info: &MatchInfo, in_force: Formation) -> FrameFeatures {
    let mut f = [0.0; FRAME_DIM];
    let (ball, rest) = f.split_at_mut(4);
    write_position(ball, world.ball.pos);
    if let Some(v) = ball.get_mut(2..) {
        write_velocity(v, world.ball.vel, BALL_SPEED_SCALE);
    }
    let (own, rest) = rest.split_at_mut(7 * ROBOTS_PER_TEAM);
    for (chunk, robot) in own.chunks_exact_mut(7).zip(world.ours.iter()) {
        write_own(chunk, robot);
    }
    let (theirs, tail) = rest.split_at_mut(5 * ROBOTS_PER_TEAM);
    for (chunk, robot) in theirs.chunks_exact_mut(5).zip(world.theirs.iter()) {
        write_opponent(chunk, robot);
    }
    let (score, roles) = tail.split_at_mut(2);
    if let [diff, time] = score {
        *diff = bounded(info.goal_difference() as f32 / GOAL_DIFFERENCE_SCALE);
        *time = bounded(info.time_left).clamp(0.0, 1.0);
    }
    for (slot, role) in roles.iter_mut().zip(in_force.0) {
        *slot = role.ddpg_center();
    }
    f
}

/// The ball's position in the newest frame of `obs`, metres in the team frame (as clamped to
/// the feature range; every point of the field and goals is inside it).
pub fn newest_ball_position(obs: &Observation) -> Vec2 {
    let newest = (STACK_FRAMES - 1) * FRAME_DIM;
    match obs.get(newest..newest + 2) {
        Some([x, y]) => Vec2::new(x * X_SCALE, y * Y_SCALE),
        _ => Vec2::zeros(),
    }
}

/// Our robots' positions in the newest frame of `obs` (metres, team frame), `None` for a robot
/// vision did not show.
pub fn newest_own_positions(obs: &Observation) -> [Option<Vec2>; ROBOTS_PER_TEAM] {
    let newest = (STACK_FRAMES - 1) * FRAME_DIM;
    core::array::from_fn(|i| {
        let at = newest + 4 + 7 * i;
        match (obs.get(at..at + 2), obs.get(at + 6)) {
            (Some([x, y]), Some(seen)) if *seen > 0.5 => Some(Vec2::new(x * X_SCALE, y * Y_SCALE)),
            _ => None,
        }
    })
}

/// The formation in force at the newest frame of `obs`, as its role features record it.
pub fn newest_formation(obs: &Observation) -> Formation {
    let roles = (STACK_FRAMES - 1) * FRAME_DIM + FRAME_DIM - ROBOTS_PER_TEAM;
    Formation(core::array::from_fn(|i| Role::from_ddpg(obs.get(roles + i).copied().unwrap_or(0.0))))
}

/// The policy input built from the frames held in `stack`, or `None` if it is empty.
pub fn stacked(stack: &ObservationStack) -> Option<Observation> {
    let frames = stack.sample::<STACK_FRAMES>(STACK_INTERVAL)?;
    let mut obs = [0.0; OBS_DIM];
    for (chunk, frame) in obs.chunks_exact_mut(FRAME_DIM).zip(frames.iter()) {
        chunk.copy_from_slice(frame);
    }
    Some(obs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Ball;
    use proptest::prelude::*;

    fn world() -> World {
        World {
            ball: Ball { pos: Vec2::new(0.425, -0.325), vel: Vec2::new(1.0, 0.0) },
            ours: [Some(Robot::at(Vec2::new(-0.6, 0.0), core::f32::consts::FRAC_PI_2)), None, None],
            theirs: [None, None, Some(Robot::at(Vec2::new(0.85, 0.65), 0.0))],
        }
    }

    #[test]
    fn the_newest_ball_position_reads_back_from_a_stack() {
        let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
        let info = MatchInfo::KICK_OFF;
        for x in [-0.7, 0.1, 0.4] {
            let w = World { ball: Ball { pos: Vec2::new(x, -0.2), vel: Vec2::zeros() }, ..world() };
            stack.push(frame_features(&w, &info, Formation::BALANCED));
        }
        let p = newest_ball_position(&stacked(&stack).unwrap());
        assert!((p.x - 0.4).abs() < 1e-6 && (p.y + 0.2).abs() < 1e-6, "{p:?}");
    }

    #[test]
    fn our_positions_and_roles_read_back_from_the_newest_frame() {
        let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
        let info = MatchInfo::KICK_OFF;
        stack.push(frame_features(&World::default(), &info, Formation::HEAVILY_OFFENSIVE));
        stack.push(frame_features(&world(), &info, Formation::OFFENSIVE));
        let obs = stacked(&stack).unwrap();
        let [first, second, third] = newest_own_positions(&obs);
        let first = first.expect("robot 0 is seen");
        assert!((first.x + 0.6).abs() < 1e-6 && first.y.abs() < 1e-6, "{first:?}");
        assert_eq!((second, third), (None, None), "unseen robots have no position");
        assert_eq!(newest_formation(&obs), Formation::OFFENSIVE);
    }

    #[test]
    fn the_layout_is_as_documented() {
        let info = MatchInfo { goals_for: 3, goals_against: 1, time_left: 0.25 };
        let f = frame_features(&world(), &info, Formation::BALANCED);
        assert_eq!(&f[0..4], &[0.5, -0.5, 0.5, 0.0]);
        assert!((f[4] - -0.6 / 0.85).abs() < 1e-6);
        assert!((f[6] - 1.0).abs() < 1e-6 && f[7].abs() < 1e-6);
        assert_eq!(f[10], 1.0);
        assert!(f[11..25].iter().all(|v| *v == 0.0), "unseen robots are all zeros");
        assert_eq!(&f[35..40], &[1.0, 1.0, 0.0, 0.0, 1.0]);
        assert!((f[40] - 0.2).abs() < 1e-6);
        assert_eq!(f[41], 0.25);
        assert_eq!(FRAME_LAYOUT[40], "goal_difference");
        assert_eq!(FRAME_LAYOUT[29], "opp0.seen");
    }

    #[test]
    fn stacking_takes_every_fifteenth_frame_oldest_first() {
        let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
        assert_eq!(stacked(&stack), None);
        for t in 0..60 {
            let mut f = [0.0; FRAME_DIM];
            f[0] = t as f32;
            stack.push(f);
        }
        let obs = stacked(&stack).unwrap();
        let firsts: [f32; 4] = core::array::from_fn(|i| obs[i * FRAME_DIM]);
        assert_eq!(firsts, [14.0, 29.0, 44.0, 59.0]);
    }

    proptest! {
        #[test]
        fn features_are_finite_and_bounded(
            bx in -1.0f32..1.0, by in -0.8f32..0.8, bvx in -10.0f32..10.0, bvy in -10.0f32..10.0,
            rx in -1.0f32..1.0, ry in -0.8f32..0.8, a in -7.0f32..7.0, rv in -10.0f32..10.0,
            gf in 0u16..100, ga in 0u16..100, left in -1.0f32..2.0,
        ) {
            let r = Robot { vel: Vec2::new(rv, -rv), ..Robot::at(Vec2::new(rx, ry), a) };
            let w = World {
                ball: Ball { pos: Vec2::new(bx, by), vel: Vec2::new(bvx, bvy) },
                ours: [Some(r), None, Some(r)],
                theirs: [Some(r), Some(r), None],
            };
            let f = frame_features(&w, &MatchInfo { goals_for: gf, goals_against: ga, time_left: left }, Formation::BALANCED);
            prop_assert!(f.iter().all(|v| v.is_finite() && v.abs() <= FEATURE_LIMIT));
        }
    }
}
