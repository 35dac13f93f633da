//! The response figures of a physics probe, read off one run's frames: the same function for a
//! run recorded in FIRASim and for one of ours, so both are measured alike.
//!
//! A probe's name prefix chooses its figures; every run of a probe gives the same figures in the
//! same order. A figure that a run cannot show (the ball never stopped, the robot never touched
//! it) is NaN, which no tolerance accepts.

use coach_core::field::{BALL_RADIUS, HALF_LENGTH, Vec2};

use super::probe::{Frame, Probe, Run, Tolerance};

/// The tolerances the league-physics issue sets.
const SPEED: Tolerance = Tolerance::Relative(0.05);
const TIMING: Tolerance = Tolerance::Relative(0.15);
const SHOVE: Tolerance = Tolerance::Absolute(0.05);

/// A named figure with its value and tolerance.
pub type Measured = (&'static str, f32, Tolerance);

fn lerp(a: f32, b: f32, w: f32) -> f32 {
    a + (b - a) * w
}

/// Frames at t ≥ 0, in order.
fn played(run: &Run) -> Vec<&Frame> {
    run.frames.iter().filter(|f| f.t >= -1e-4).collect()
}

/// A robot's [x, y, heading, vx, vy, ω] at time `t`, interpolated (heading is not unwrapped).
fn robot_at(frames: &[&Frame], name: &str, t: f32) -> Option<[f32; 6]> {
    let after = frames.iter().position(|f| f.t >= t)?;
    let b = frames[after].robots.get(name)?;
    if after == 0 {
        return Some(*b);
    }
    let (fa, fb) = (frames[after - 1], frames[after]);
    let a = fa.robots.get(name)?;
    let w = if fb.t > fa.t { (t - fa.t) / (fb.t - fa.t) } else { 1.0 };
    Some(core::array::from_fn(|i| lerp(a[i], b[i], w)))
}

fn ball_at(frames: &[&Frame], t: f32) -> Option<[f32; 4]> {
    let after = frames.iter().position(|f| f.t >= t)?;
    if after == 0 {
        return Some(frames[0].ball);
    }
    let (fa, fb) = (frames[after - 1], frames[after]);
    let w = if fb.t > fa.t { (t - fa.t) / (fb.t - fa.t) } else { 1.0 };
    Some(core::array::from_fn(|i| lerp(fa.ball[i], fb.ball[i], w)))
}

fn speed(v: [f32; 6]) -> f32 {
    Vec2::new(v[3], v[4]).norm()
}

fn ball_speed(b: [f32; 4]) -> f32 {
    Vec2::new(b[2], b[3]).norm()
}

fn pos(v: [f32; 6]) -> Vec2 {
    Vec2::new(v[0], v[1])
}

/// When `yellow0`'s wheels are next set to zero after t = 0, else the probe's end.
fn wheels_off(probe: &Probe) -> f32 {
    probe
        .events
        .iter()
        .filter(|e| e.t > 0.0)
        .filter(|e| e.wheels.iter().any(|w| w.color == "yellow" && w.id == 0 && w.left == 0.0 && w.right == 0.0))
        .map(|e| e.t)
        .fold(probe.duration, f32::min)
}

/// When the ball is launched (the first event that places it), else 0.
fn launch(probe: &Probe) -> f32 {
    probe
        .events
        .iter()
        .filter(|e| e.ball.is_some())
        .map(|e| e.t)
        .fold(f32::INFINITY, f32::min)
        .min(probe.duration)
        .max(0.0)
}

fn straight(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let off = wheels_off(probe);
    let during: Vec<(f32, f32)> =
        f.iter().filter(|x| x.t <= off).filter_map(|x| x.robots.get("yellow0").map(|r| (x.t, speed(*r)))).collect();
    let top = during.iter().map(|x| x.1).fold(0.0, f32::max);
    let t90 = during.iter().find(|x| x.1 >= 0.9 * top).map_or(f32::NAN, |x| x.0);
    let start = robot_at(f, "yellow0", 0.0).map(pos);
    let half = robot_at(f, "yellow0", 0.5).map(pos);
    let d05 = start.zip(half).map_or(f32::NAN, |(a, b)| (b - a).norm());
    let at_off = robot_at(f, "yellow0", off).map(pos);
    let end = f.last().and_then(|x| x.robots.get("yellow0")).map(|r| pos(*r));
    let braking = at_off.zip(end).map_or(f32::NAN, |(a, b)| (b - a).norm());
    vec![
        ("top speed, m/s", top, SPEED),
        ("time to 90 % of top speed, s", t90, TIMING),
        ("distance in the first 0.5 s, m", d05, TIMING),
        ("distance after the wheels stop, m", braking, Tolerance::Absolute(0.02)),
    ]
}

fn turning(f: &[&Frame], from: f32, to: f32) -> Vec<Measured> {
    let window: Vec<[f32; 6]> =
        f.iter().filter(|x| x.t >= from && x.t <= to).filter_map(|x| x.robots.get("yellow0").copied()).collect();
    let n = window.len().max(1) as f32;
    let omega = window.iter().map(|r| r[5]).sum::<f32>() / n;
    let v = window.iter().map(|r| speed(*r)).sum::<f32>() / n;
    vec![("turn rate, rad/s", omega, SPEED), ("speed while turning, m/s", v, Tolerance::Absolute(0.03))]
}

/// How fast a robot told to spin from rest gains turn rate: the rise from the first frame above
/// a tenth of its top rate to the first at four fifths of it, over the time between. It does
/// not depend on when the command took effect.
fn spin_up(f: &[&Frame]) -> f32 {
    let rates: Vec<(f32, f32)> = f.iter().filter_map(|x| x.robots.get("yellow0").map(|r| (x.t, r[5].abs()))).collect();
    let top = rates.iter().map(|r| r.1).fold(0.0, f32::max);
    let first = rates.iter().find(|r| r.1 > 0.1 * top);
    let rose = rates.iter().find(|r| r.1 >= 0.8 * top);
    match (first, rose) {
        (Some(a), Some(b)) if b.0 > a.0 => (b.1 - a.1) / (b.0 - a.0),
        _ => f32::NAN,
    }
}

/// How far a robot started from rest has turned by `t` (its heading read without unwrapping, so
/// for turns under π).
fn heading_at(f: &[&Frame], t: f32) -> f32 {
    let start = robot_at(f, "yellow0", 0.0).map_or(f32::NAN, |r| r[2]);
    robot_at(f, "yellow0", t).map_or(f32::NAN, |r| r[2] - start)
}

/// A turn on unequal wheels from rest: how soon it starts. A wheel held at its command while the
/// other is still speeding up sets the early heading (a robot pivoting on a still wheel turns
/// from the first step).
fn turn_start(f: &[&Frame]) -> Vec<Measured> {
    let moved = match (robot_at(f, "yellow0", 0.0), robot_at(f, "yellow0", 0.3)) {
        (Some(a), Some(b)) => (pos(b) - pos(a)).norm(),
        _ => f32::NAN,
    };
    vec![
        ("heading turned in 0.3 s, rad", heading_at(f, 0.3), TIMING),
        ("heading turned in 0.5 s, rad", heading_at(f, 0.5), TIMING),
        ("distance in the first 0.3 s, m", moved, TIMING),
    ]
}

fn ball_roll(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let t0 = launch(probe);
    let at = |t: f32| ball_at(f, t0 + t).map_or(f32::NAN, ball_speed);
    let moving: Vec<&&Frame> = f.iter().filter(|x| x.t >= t0).collect();
    let stop = moving.iter().find(|x| x.t > t0 + 0.1 && ball_speed(x.ball) < 0.01).map(|x| x.t);
    let mut path = 0.0;
    for w in moving.windows(2) {
        if stop.is_some_and(|s| w[1].t > s) {
            break;
        }
        path += (Vec2::new(w[1].ball[0], w[1].ball[1]) - Vec2::new(w[0].ball[0], w[0].ball[1])).norm();
    }
    let stopped = stop.map_or(f32::NAN, |s| s - t0);
    vec![
        ("ball speed 0.05 s after release, m/s", at(0.05), TIMING),
        ("ball speed 0.5 s after release, m/s", at(0.5), TIMING),
        ("ball distance to stop, m", if stop.is_some() { path } else { f32::NAN }, TIMING),
        ("ball time to stop, s", stopped, TIMING),
    ]
}

fn ball_roll_long(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let t0 = launch(probe);
    let at = |t: f32| ball_at(f, t0 + t).map_or(f32::NAN, ball_speed);
    let after_bounce = bounce(f, t0, 0).and_then(|t| ball_at(f, t + 0.3)).map_or(f32::NAN, ball_speed);
    vec![
        ("ball speed 0.05 s after release, m/s", at(0.05), TIMING),
        ("ball speed 0.5 s after release, m/s", at(0.5), TIMING),
        ("ball speed 0.3 s after the bounce, m/s", after_bounce, TIMING),
    ]
}

/// The first frame after t0 at which the ball's velocity component `axis` has turned against
/// the sign it was launched with: the bounce.
fn bounce(f: &[&Frame], t0: f32, axis: usize) -> Option<f32> {
    let launched = f.iter().find(|x| x.t >= t0 + 0.05)?.ball[axis + 2];
    f.iter().filter(|x| x.t > t0 + 0.05).find(|x| x.ball[axis + 2] * launched < 0.0).map(|x| x.t)
}

fn ball_wall(probe: &Probe, f: &[&Frame], axis: usize) -> Vec<Measured> {
    let t0 = launch(probe);
    let hit = bounce(f, t0, axis);
    let before = hit.and_then(|t| ball_at(f, t - 0.1)).map_or(f32::NAN, ball_speed);
    let after = hit.and_then(|t| ball_at(f, t + 0.2)).map_or(f32::NAN, ball_speed);
    vec![
        ("ball speed 0.1 s before the bounce, m/s", before, TIMING),
        ("ball speed 0.2 s after the bounce, m/s", after, Tolerance::Absolute(0.08)),
    ]
}

fn goal_back(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let mut figures = ball_wall(probe, f, 0);
    let end_x = f.last().map_or(f32::NAN, |x| x.ball[0]);
    let out = if end_x < HALF_LENGTH + BALL_RADIUS { 1.0 } else { 0.0 };
    figures.push(("ball came back out of the goal (1 = yes)", out, Tolerance::Absolute(0.5)));
    figures
}

fn robot_into_ball(f: &[&Frame]) -> Vec<Measured> {
    let top = f.iter().map(|x| ball_speed(x.ball)).fold(0.0, f32::max);
    let contact = f.iter().find(|x| ball_speed(x.ball) > 0.05);
    let robot = contact.and_then(|x| x.robots.get("yellow0")).map_or(f32::NAN, |r| speed(*r));
    vec![("ball top speed, m/s", top, TIMING), ("robot speed at contact, m/s", robot, TIMING)]
}

fn ball_into_robot(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let t0 = launch(probe);
    let hit = bounce(f, t0, 0)
        .or_else(|| f.iter().filter(|x| x.t > t0 + 0.05).find(|x| ball_speed(x.ball) < 0.05).map(|x| x.t));
    let after = hit.and_then(|t| ball_at(f, t + 0.15)).map_or(f32::NAN, |b| -b[2]);
    let pushed = robot_at(f, "yellow0", 0.0)
        .zip(f.last().and_then(|x| x.robots.get("yellow0")))
        .map_or(f32::NAN, |(a, b)| (pos(*b) - pos(a)).norm());
    vec![
        ("ball speed back off the robot, m/s", after.max(0.0), Tolerance::Absolute(0.08)),
        ("robot pushed, m", pushed, SHOVE),
    ]
}

fn shove(f: &[&Frame]) -> Vec<Measured> {
    let start = robot_at(f, "blue0", 0.0).map(pos);
    let contact = start.and_then(|s| {
        f.iter().find(|x| x.robots.get("blue0").is_some_and(|r| (pos(*r) - s).norm() > 0.002)).map(|x| x.t)
    });
    let moved =
        start.zip(contact.and_then(|t| robot_at(f, "blue0", t + 1.0))).map_or(f32::NAN, |(s, e)| (pos(e) - s).norm());
    vec![("robot pushed in 1 s from contact, m", moved, SHOVE)]
}

fn robot_wall(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let off = wheels_off(probe);
    let max_x = f.iter().filter_map(|x| x.robots.get("yellow0")).map(|r| r[0]).fold(f32::MIN, f32::max);
    let end_x = f.last().and_then(|x| x.robots.get("yellow0")).map_or(f32::NAN, |r| r[0]);
    let at_off = robot_at(f, "yellow0", off).map_or(f32::NAN, |r| r[0]);
    vec![
        ("robot's farthest x, m", max_x, Tolerance::Absolute(0.01)),
        ("robot's x when its wheels stop, m", at_off, Tolerance::Absolute(0.02)),
        ("robot's x at the end, m", end_x, Tolerance::Absolute(0.02)),
    ]
}

fn penalty(f: &[&Frame]) -> Vec<Measured> {
    let line = HALF_LENGTH + BALL_RADIUS;
    let goal = f.iter().find(|x| x.ball[0] > line && x.ball[1].abs() < 0.2).map(|x| x.t);
    let keeper = robot_at(f, "blue0", 0.0).map(pos);
    let until = goal.unwrap_or(f.last().map_or(0.0, |x| x.t));
    let pushed = keeper
        .map(|k| {
            f.iter()
                .filter(|x| x.t <= until)
                .filter_map(|x| x.robots.get("blue0"))
                .map(|r| (pos(*r) - k).norm())
                .fold(0.0, f32::max)
        })
        .unwrap_or(f32::NAN);
    vec![
        ("goal scored (1 = yes)", if goal.is_some() { 1.0 } else { 0.0 }, Tolerance::Absolute(0.5)),
        ("keeper pushed before the goal, m", pushed, SHOVE),
    ]
}

/// A robot pins the ball against a wall or a still robot: how fast and far the ball gets out,
/// over the 0.3 s after the pusher stalls (first falls below 80 % of its top speed so far).
fn squeeze(f: &[&Frame]) -> Vec<Measured> {
    let mut top: f32 = 0.0;
    let stall = f.iter().find_map(|x| {
        let v = x.robots.get("yellow0").map_or(0.0, |r| speed(*r));
        top = top.max(v);
        (top > 0.2 && v < 0.8 * top).then_some(x.t)
    });
    let Some(t0) = stall else { return vec![("ball's path in 0.3 s after the stall, m", f32::NAN, TIMING)] };
    let window: Vec<[f32; 4]> = f.iter().filter(|x| x.t >= t0 && x.t <= t0 + 0.3).map(|x| x.ball).collect();
    let path = window.windows(2).map(|w| Vec2::new(w[1][0] - w[0][0], w[1][1] - w[0][1]).norm()).sum();
    let after = ball_at(f, t0 + 0.3).map_or(f32::NAN, ball_speed);
    vec![
        ("ball's path in 0.3 s after the stall, m", path, TIMING),
        ("ball speed 0.3 s after the stall, m/s", after, TIMING),
    ]
}

/// A robot carrying the ball on its front turns into an arc: the ball goes on straight and
/// leaves it.
fn carry_turn(probe: &Probe, f: &[&Frame]) -> Vec<Measured> {
    let arc = probe
        .events
        .iter()
        .filter(|e| e.t > 0.0)
        .find(|e| e.wheels.iter().any(|w| w.color == "yellow" && w.id == 0 && w.left != w.right))
        .map_or(f32::NAN, |e| e.t);
    let speed = ball_at(f, arc + 0.3).map_or(f32::NAN, ball_speed);
    let apart = ball_at(f, arc + 0.5)
        .zip(robot_at(f, "yellow0", arc + 0.5))
        .map_or(f32::NAN, |(b, r)| (Vec2::new(b[0], b[1]) - pos(r)).norm());
    vec![
        ("ball speed 0.3 s into the arc, m/s", speed, TIMING),
        ("ball's distance from the robot 0.5 s into the arc, m", apart, TIMING),
    ]
}

/// A spinning robot's corner strikes a still ball beside it.
fn kick_by_spin(f: &[&Frame]) -> Vec<Measured> {
    let top = f.iter().map(|x| ball_speed(x.ball)).fold(0.0, f32::max);
    let hit = f.iter().find(|x| ball_speed(x.ball) > 0.05).map(|x| x.t);
    let after = hit.and_then(|t| ball_at(f, t + 0.5)).map_or(f32::NAN, ball_speed);
    vec![("ball top speed, m/s", top, TIMING), ("ball speed 0.5 s after the strike, m/s", after, TIMING)]
}

/// The figures of `probe` in `run`, chosen by the probe's name.
pub fn figures(probe: &Probe, run: &Run) -> Vec<Measured> {
    let f = played(run);
    let name = probe.name.as_str();
    if name.starts_with("straight_") {
        straight(probe, &f)
    } else if name.starts_with("spin_") {
        let mut all = turning(&f, 0.5, wheels_off(probe) - 0.1);
        all.push(("turn rate's rise while spinning up, rad/s²", spin_up(&f), TIMING));
        all
    } else if name.starts_with("turn_") {
        let mut all = turning(&f, 0.8, wheels_off(probe) - 0.1);
        all.push(("heading turned in 1.0 s, rad", heading_at(&f, 1.0), TIMING));
        all
    } else if name.starts_with("arc_") {
        turn_start(&f)
    } else if name == "ball_roll_0.5" {
        ball_roll(probe, &f)
    } else if name.starts_with("ball_roll_") {
        ball_roll_long(probe, &f)
    } else if name.starts_with("ball_wall") {
        ball_wall(probe, &f, 1)
    } else if name.starts_with("ball_goal") {
        goal_back(probe, &f)
    } else if name == "robot_into_ball" {
        robot_into_ball(&f)
    } else if name.starts_with("ball_into_robot") {
        ball_into_robot(probe, &f)
    } else if name.starts_with("shove_") {
        shove(&f)
    } else if name == "robot_wall" {
        robot_wall(probe, &f)
    } else if name.starts_with("penalty_") {
        penalty(&f)
    } else if name.starts_with("squeeze_") {
        squeeze(&f)
    } else if name.starts_with("carry_turn") {
        carry_turn(probe, &f)
    } else if name.starts_with("kick_by_spin") {
        kick_by_spin(&f)
    } else {
        Vec::new()
    }
}
