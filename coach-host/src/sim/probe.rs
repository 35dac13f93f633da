//! Physics probes: scripted placements and wheel commands played on our physics, and the
//! response figures (top speed, time to 90 % of it, spin rate, ball speeds and rolling distance,
//! shove distance, penalty outcome) computed the same way from our trajectory and from one
//! recorded in FIRASim through its own protocol (`tests/league/firasim_probes.py`).
//!
//! A fixture file holds each probe's set-up, its timed events and one or more recorded runs. The
//! figures of a probe are compared with the median of the recorded runs' figures, each within its
//! own tolerance; [`compare`] reports every figure, in or out.
//!
//! ```
//! use coach_host::sim::probe::{Fixture, compare};
//! use coach_host::sim::physics::PhysicsConfig;
//! let fixture: Fixture = serde_json::from_str(r#"{"probes": []}"#).unwrap();
//! assert!(compare(&fixture, &PhysicsConfig::default()).is_empty());
//! ```

use coach_core::field::Vec2;
use coach_core::robot::WheelSpeeds;
use serde::{Deserialize, Serialize};

use super::physics::{NUM_ROBOTS, Physics, PhysicsConfig};

/// A recorded set of probes.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Fixture {
    /// The simulator recorded ("FIRASim").
    #[serde(default)]
    pub simulator: String,
    /// Its commit.
    #[serde(default)]
    pub commit: String,
    /// The command that recorded the fixture.
    #[serde(default)]
    pub made_by: String,
    /// The probes.
    pub probes: Vec<Probe>,
}

/// One scripted situation and what the recorded simulator did.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct Probe {
    /// Its name; the prefix says which figures apply (`straight_`, `spin_`, `ball_roll_`, ...).
    pub name: String,
    /// One line on what it does.
    #[serde(default)]
    pub description: String,
    /// Where everything stands, still, at the start.
    pub setup: Setup,
    /// What happens when, from t = 0.
    #[serde(default)]
    pub events: Vec<ProbeEvent>,
    /// Seconds recorded after t = 0.
    pub duration: f32,
    /// Recorded runs.
    #[serde(default)]
    pub runs: Vec<Run>,
}

/// The still placement a probe starts from.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct Setup {
    /// The ball.
    pub ball: BallPlacement,
    /// The robots; any not listed stay where [`Physics::new`] puts them.
    pub robots: Vec<RobotPlacement>,
}

/// The ball placed, possibly moving.
#[derive(Clone, Copy, Debug, Deserialize, Serialize)]
pub struct BallPlacement {
    /// Position x, m.
    pub x: f32,
    /// Position y, m.
    pub y: f32,
    /// Velocity x, m/s.
    #[serde(default)]
    pub vx: f32,
    /// Velocity y, m/s.
    #[serde(default)]
    pub vy: f32,
}

/// A robot placed, still.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct RobotPlacement {
    /// "yellow" or "blue".
    pub color: String,
    /// Id within the team, 0..3.
    pub id: usize,
    /// Position x, m.
    pub x: f32,
    /// Position y, m.
    pub y: f32,
    /// Heading, radians.
    pub heading: f32,
}

/// Wheel speeds sent to one robot.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct WheelEvent {
    /// "yellow" or "blue".
    pub color: String,
    /// Id within the team.
    pub id: usize,
    /// Left wheel, rad/s.
    pub left: f32,
    /// Right wheel, rad/s.
    pub right: f32,
}

/// Something that happens at time `t`: new wheel speeds, the ball placed (and launched), or both.
#[derive(Clone, Debug, Deserialize, Serialize)]
pub struct ProbeEvent {
    /// Seconds after t = 0.
    pub t: f32,
    /// Wheel speeds that hold from now on.
    #[serde(default)]
    pub wheels: Vec<WheelEvent>,
    /// The ball put here, moving.
    #[serde(default)]
    pub ball: Option<BallPlacement>,
}

/// One recorded run.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Run {
    /// Frames in time order.
    pub frames: Vec<Frame>,
}

/// One frame of a run: the ball as [x, y, vx, vy], each robot as [x, y, heading, vx, vy, ω] by
/// its name ("yellow0" ... "blue2").
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
pub struct Frame {
    /// Seconds after t = 0.
    pub t: f32,
    /// [x, y, vx, vy].
    pub ball: [f32; 4],
    /// [x, y, heading, vx, vy, ω] by robot name.
    pub robots: std::collections::BTreeMap<String, [f32; 6]>,
}

/// The physics slot of robot `id` of `color`, if both make sense.
fn slot(color: &str, id: usize) -> Option<usize> {
    let base = match color {
        "yellow" => 0,
        "blue" => 3,
        _ => return None,
    };
    (id < 3).then_some(base + id)
}

/// The names of the six physics slots, as fixtures write them.
pub const ROBOT_NAMES: [&str; NUM_ROBOTS] = ["yellow0", "yellow1", "yellow2", "blue0", "blue1", "blue2"];

/// Frame length of our simulation, s.
const DT: f32 = 1.0 / 60.0;

/// FIRASim hands wheel commands to its motors at the end of a step, so a command acts one 16 ms
/// step after it arrives; ball placements act at once. [`compare`] plays our probes with the same
/// delay, so that only the physics differs.
pub const FIRASIM_WHEEL_LATENCY: f32 = 0.016;

/// Plays `probe` on a fresh simulation with `config` and records it as a run, one frame every
/// 1/60 s from t = 0; wheel events act `wheel_latency` seconds after their time.
pub fn simulate(probe: &Probe, config: &PhysicsConfig, wheel_latency: f32) -> Run {
    let mut physics = Physics::new(*config);
    for r in &probe.setup.robots {
        if let Some(i) = slot(&r.color, r.id) {
            physics.place_robot(i, Vec2::new(r.x, r.y), r.heading);
        }
    }
    let b = probe.setup.ball;
    physics.place_ball(Vec2::new(b.x, b.y), Vec2::new(b.vx, b.vy));
    let mut commands = [WheelSpeeds::STOP; NUM_ROBOTS];
    let mut events: Vec<ProbeEvent> = Vec::new();
    for e in &probe.events {
        if !e.wheels.is_empty() {
            events.push(ProbeEvent { t: e.t + wheel_latency, wheels: e.wheels.clone(), ball: None });
        }
        if e.ball.is_some() {
            events.push(ProbeEvent { t: e.t, wheels: Vec::new(), ball: e.ball });
        }
    }
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut next = 0;
    let frames = (probe.duration / DT).round() as usize;
    let mut run = Run::default();
    for k in 0..=frames {
        let t = k as f32 * DT;
        while let Some(e) = events.get(next).filter(|e| e.t <= t + 1e-4) {
            for w in &e.wheels {
                if let Some(i) = slot(&w.color, w.id) {
                    commands[i] = WheelSpeeds { left: w.left, right: w.right };
                }
            }
            if let Some(b) = e.ball {
                physics.place_ball(Vec2::new(b.x, b.y), Vec2::new(b.vx, b.vy));
            }
            next += 1;
        }
        let ball = physics.ball();
        let mut frame = Frame { t, ball: [ball.pos.x, ball.pos.y, ball.vel.x, ball.vel.y], ..Frame::default() };
        for (name, r) in ROBOT_NAMES.iter().zip(physics.robots()) {
            frame.robots.insert((*name).to_owned(), [r.pos.x, r.pos.y, r.heading, r.vel.x, r.vel.y, r.omega]);
        }
        run.frames.push(frame);
        physics.step_frame(&commands, DT);
    }
    run
}

/// One response figure of a probe.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Figure {
    /// The probe.
    pub probe: String,
    /// What is measured, with its unit.
    pub what: &'static str,
    /// The recorded simulator's value (median over its runs).
    pub reference: f32,
    /// Ours.
    pub ours: f32,
    /// The largest difference allowed.
    pub tolerance: Tolerance,
}

/// How close a figure must be.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Tolerance {
    /// Within this fraction of the reference.
    Relative(f32),
    /// Within this many units of the reference.
    Absolute(f32),
}

impl Figure {
    /// Whether ours is within the tolerance of the reference.
    pub fn holds(&self) -> bool {
        let diff = (self.ours - self.reference).abs();
        match self.tolerance {
            Tolerance::Relative(f) => diff <= f * self.reference.abs(),
            Tolerance::Absolute(a) => diff <= a,
        }
    }
}

impl core::fmt::Display for Figure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let tol = match self.tolerance {
            Tolerance::Relative(r) => format!("±{:.0} %", r * 100.0),
            Tolerance::Absolute(a) => format!("±{a}"),
        };
        write!(
            f,
            "{:<22} {:<34} reference {:>8.3}  ours {:>8.3}  ({tol}) {}",
            self.probe,
            self.what,
            self.reference,
            self.ours,
            if self.holds() { "ok" } else { "OUT" }
        )
    }
}

/// The figures of every probe of `fixture` on our physics with `config`.
pub fn compare(fixture: &Fixture, config: &PhysicsConfig) -> Vec<Figure> {
    let mut out = Vec::new();
    for probe in &fixture.probes {
        let ours = super::probe_figures::figures(probe, &simulate(probe, config, FIRASIM_WHEEL_LATENCY));
        let recorded: Vec<Vec<(&'static str, f32, Tolerance)>> =
            probe.runs.iter().map(|run| super::probe_figures::figures(probe, run)).collect();
        for (k, (what, value, tolerance)) in ours.into_iter().enumerate() {
            let mut values: Vec<f32> = recorded.iter().filter_map(|f| f.get(k).map(|x| x.1)).collect();
            if values.is_empty() {
                continue;
            }
            values.sort_by(f32::total_cmp);
            let reference = values[values.len() / 2];
            out.push(Figure { probe: probe.name.clone(), what, reference, ours: value, tolerance });
        }
    }
    out
}
