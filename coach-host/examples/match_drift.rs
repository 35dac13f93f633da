//! How well our physics predicts the next second of a match in play: from frames spread over a
//! recorded match, our simulation is placed as vision shows the field (positions and
//! velocities, [`Physics::place_as_seen`]) and driven with the wheel commands both teams really
//! sent; where its robots and ball are after 0.25, 0.5 and 1 s is compared with the recorded
//! frames. Two predictions without physics stand beside it: everything still, and everything
//! carried along its measured velocity in a straight line (what a coach's vision lead does).
//!
//! ```text
//! cargo run --release -p coach-host --example match_drift -- [--physics FILE] [--every SECONDS] MATCH...
//! ```
//!
//! Each MATCH is a league match's directory, holding the two `coach run --record` files
//! `yellow.rec` and `blue.rec` (as `tests/league/run_league_matches.sh` writes them: `m1/`), to
//! measure against FIRASim, or one `coach play --record` file of our own match, to measure what
//! the method itself costs; the segments of all are pooled. In our own match
//! the physics is the one that played, and what is left is what vision does not show (the
//! ball's spin, contacts under way). A segment starts every `--every` seconds (default 1) of
//! play and counts when the ball stays in play, no call is made, no body jumps and no frame is
//! lost for its whole second. `--command-lag N` drives each step with the commands answered N
//! frames before it instead of the recording's lag; `--physics FILE` plays on other physics (as
//! `coach play --physics` reads it: JSON, or TOML for `.toml`); `--csv FILE` writes one line per
//! segment.
//!
//! Prints, per horizon, the mean distance of the robots and of the ball from where the match
//! had them, for each prediction; then our physics' errors after 1 s by team, and split by whether a robot
//! met another robot or a wall on the way (and the ball a robot) in the recorded match, and for
//! the robots that met nothing how far their heading was off and how far along their recorded
//! path ours went.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Parser;
use coach_core::field::Vec2;
use coach_core::world::RawFrame;
use coach_host::recording::paired::{PairedMatch, robots_by_slot};
use coach_host::sim::physics::NUM_ROBOTS as ROBOTS;
use coach_host::sim::physics::{Physics, PhysicsConfig};

/// Times after a segment's start at which the predictions are compared, seconds.
const HORIZONS_S: [f32; 3] = [0.25, 0.5, 1.0];

/// A body that moves farther than this between two frames was placed by a referee, metres.
const JUMP_M: f32 = 0.1;

/// Two frames further apart than this in a league recording mean frames were lost or the
/// recording process stalled, seconds.
const LOST_FRAME_S: f64 = 0.05;

#[derive(Parser)]
#[command(about = "How far our physics' next second of a recorded match drifts from the match's")]
struct Args {
    /// League match directories (`yellow.rec` and `blue.rec`) or `coach play --record` files.
    #[arg(required = true)]
    matches: Vec<PathBuf>,
    /// Play on the physics in FILE (any `PhysicsConfig` field; the rest FIRASim's defaults).
    #[arg(long)]
    physics: Option<PathBuf>,
    /// Seconds of play between two segments' starts.
    #[arg(long, default_value_t = 1.0)]
    every: f64,
    /// Frames between the vision a command answered and the step it drives, in place of the
    /// recording's (0 in our simulator, 1 in FIRASim).
    #[arg(long)]
    command_lag: Option<usize>,
    /// Write one CSV line per segment to FILE.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// The three predictions, in the order they are printed.
const PREDICTIONS: [&str; 3] = ["still", "straight lines", "our physics"];

/// Where our physics' prediction sits in [`PREDICTIONS`].
const OUR_PHYSICS: usize = 2;

/// Positions of the ball and of robots by slot (`None` where vision lacks one).
#[derive(Clone, Copy)]
struct Bodies {
    ball: Option<Vec2>,
    robots: [Option<Vec2>; ROBOTS],
}

impl Bodies {
    fn seen(raw: &RawFrame) -> Bodies {
        let mut robots = [None; ROBOTS];
        for (slot, r) in robots_by_slot(raw) {
            robots[slot] = Some(Vec2::new(r.x, r.y));
        }
        Bodies { ball: raw.ball.map(|b| Vec2::new(b.x, b.y)), robots }
    }

    fn carried(raw: &RawFrame, t: f32) -> Bodies {
        let mut robots = [None; ROBOTS];
        for (slot, r) in robots_by_slot(raw) {
            robots[slot] = Some(Vec2::new(r.x + r.vx * t, r.y + r.vy * t));
        }
        Bodies { ball: raw.ball.map(|b| Vec2::new(b.x + b.vx * t, b.y + b.vy * t)), robots }
    }

    fn simulated(physics: &Physics) -> Bodies {
        Bodies { ball: Some(physics.ball().pos), robots: physics.robots().map(|r| Some(r.pos)) }
    }

    /// (mean robot distance, ball distance) from `truth`, over the bodies both have.
    fn error(&self, truth: &Bodies) -> (f32, f32) {
        let d: Vec<f32> = self
            .robots
            .iter()
            .zip(&truth.robots)
            .filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).norm()))
            .collect();
        let robots = if d.is_empty() { f32::NAN } else { d.iter().sum::<f32>() / d.len() as f32 };
        let ball = match (self.ball, truth.ball) {
            (Some(a), Some(b)) => (a - b).norm(),
            _ => f32::NAN,
        };
        (robots, ball)
    }

    fn largest_move_to(&self, next: &Bodies) -> f32 {
        let pairs = self.robots.iter().zip(&next.robots).chain([(&self.ball, &next.ball)]);
        pairs.filter_map(|(a, b)| Some((a.as_ref()? - b.as_ref()?).norm())).fold(0.0, f32::max)
    }
}

/// Centres closer than this are two robots touching, or nearly (a robot's half diagonal is
/// 0.053 m), metres.
const ROBOTS_TOUCH_M: f32 = 0.11;

/// A ball centre closer than this to a robot's is touching it, or nearly, metres.
const BALL_TOUCHES_ROBOT_M: f32 = 0.075;

/// A centre closer than this to a wall line (or a goal's mouth) is at the wall, metres.
const AT_WALL_M: f32 = 0.06;

/// Reads a league match's directory or a simulated match's recording.
fn open(path: &std::path::Path, command_lag: Option<usize>) -> Result<PairedMatch> {
    let mut m = if path.is_dir() {
        PairedMatch::open(&[&path.join("yellow.rec"), &path.join("blue.rec")])?
    } else {
        PairedMatch::open(&[path])?
    };
    m.command_lag = command_lag.unwrap_or(m.command_lag);
    Ok(m)
}

/// One segment: errors by prediction and horizon, (robots, ball); and, for our physics after
/// the whole second, each robot's error and whether it met another robot or a wall on the way
/// in the recorded match, and whether the ball met a robot.
struct Segment {
    recording: usize,
    start: usize,
    errors: [[(f32, f32); HORIZONS_S.len()]; PREDICTIONS.len()],
    robot_errors: [Option<f32>; ROBOTS],
    robot_met: [bool; ROBOTS],
    robot_heading_errors: [Option<f32>; ROBOTS],
    robot_overshoot: [Option<f32>; ROBOTS],
    ball_met_robot: bool,
}

/// The robots' headings in a vision frame, by slot.
fn headings(raw: &RawFrame) -> [Option<f32>; ROBOTS] {
    let mut out = [None; ROBOTS];
    for (slot, r) in robots_by_slot(raw) {
        out[slot] = Some(r.orientation);
    }
    out
}

/// Whether a centre at `p` is within [`AT_WALL_M`] of a wall line or beyond a goal line.
fn at_wall(p: Vec2) -> bool {
    use coach_core::field::{HALF_LENGTH, HALF_WIDTH};
    HALF_LENGTH - p.x.abs() < AT_WALL_M || HALF_WIDTH - p.y.abs() < AT_WALL_M
}

/// Frames of `m` nearest to `t` seconds (so the horizons are whole frames: 0.256, 0.496 and
/// 0.992 s at FIRASim's 16 ms, 0.25, 0.5 and 1 s at our 1/60 s).
fn frames_to(m: &PairedMatch, t: f32) -> usize {
    (t / m.step_s).round() as usize
}

/// Whether a segment may start at `start`: the whole second in play and uncalled, every robot
/// and the ball seen at its start, and from the frame whose commands drive its first step to its
/// end no frame lost (consecutive numbers, no gap in time) and no body jumping.
fn clean(m: &PairedMatch, start: usize) -> bool {
    let end = start + frames_to(m, HORIZONS_S[HORIZONS_S.len() - 1]);
    let Some(first_command) = start.checked_sub(m.command_lag) else { return false };
    if end >= m.frames.len()
        || m.frames[start].raw.ball.is_none()
        || robots_by_slot(&m.frames[start].raw).count() < ROBOTS
    {
        return false;
    }
    let span = &m.frames[start..=end];
    let driven = &m.frames[first_command..=end];
    span.iter().all(|f| f.in_play)
        && span[1..].iter().all(|f| !f.called)
        && driven.windows(2).all(|w| {
            w[1].frame == w[0].frame + 1
                && w[1].time_s - w[0].time_s < LOST_FRAME_S.max(3.0 * f64::from(m.step_s))
                && Bodies::seen(&w[0].raw).largest_move_to(&Bodies::seen(&w[1].raw)) < JUMP_M
        })
}

/// Plays the segment of recording `recording` that starts at frame `start` on `config`.
fn segment(m: &PairedMatch, recording: usize, start: usize, config: &PhysicsConfig) -> Segment {
    let first = &m.frames[start].raw;
    let mut physics = Physics::new(*config);
    physics.place_as_seen(first);
    let mut errors = [[(f32::NAN, f32::NAN); HORIZONS_S.len()]; PREDICTIONS.len()];
    let mut k = start;
    for (h, t) in HORIZONS_S.iter().enumerate() {
        let at = start + frames_to(m, *t);
        while k < at {
            let commands = m.commands_after(k).expect("segments start after the first command");
            physics.step_frame(commands, m.step_s);
            k += 1;
        }
        let truth = Bodies::seen(&m.frames[at].raw);
        let elapsed = (at - start) as f32 * m.step_s;
        let predictions = [Bodies::seen(first), Bodies::carried(first, elapsed), Bodies::simulated(&physics)];
        for (p, prediction) in predictions.iter().enumerate() {
            errors[p][h] = prediction.error(&truth);
        }
    }
    let end = start + frames_to(m, HORIZONS_S[HORIZONS_S.len() - 1]);
    let mut robot_met = [false; ROBOTS];
    let mut ball_met_robot = false;
    for f in &m.frames[start..=end] {
        let seen = Bodies::seen(&f.raw);
        for (i, a) in seen.robots.iter().enumerate() {
            let Some(a) = a else { continue };
            let near_robot = seen
                .robots
                .iter()
                .enumerate()
                .any(|(j, b)| j != i && b.is_some_and(|b| (b - a).norm() < ROBOTS_TOUCH_M));
            robot_met[i] |= near_robot || at_wall(*a);
            ball_met_robot |= seen.ball.is_some_and(|b| (b - a).norm() < BALL_TOUCHES_ROBOT_M);
        }
    }
    let (truth, ours) = (Bodies::seen(&m.frames[end].raw), Bodies::simulated(&physics));
    let robot_errors: [Option<f32>; ROBOTS] =
        std::array::from_fn(|i| Some((ours.robots[i]? - truth.robots[i]?).norm()));
    let truth_headings = headings(&m.frames[end].raw);
    let robot_heading_errors: [Option<f32>; ROBOTS] = std::array::from_fn(|i| {
        let d = physics.robot(i)?.heading - truth_headings[i]?;
        Some(d.sin().atan2(d.cos()).abs())
    });
    let began = Bodies::seen(first);
    let robot_overshoot: [Option<f32>; ROBOTS] = std::array::from_fn(|i| {
        let path = truth.robots[i]? - began.robots[i]?;
        let len = path.norm();
        let went = ours.robots[i]? - began.robots[i]?;
        (len > 0.05).then(|| went.dot(&path) / len - len)
    });
    Segment { recording, start, errors, robot_errors, robot_met, robot_heading_errors, robot_overshoot, ball_met_robot }
}

fn mean(values: impl Iterator<Item = f32>) -> f32 {
    let v: Vec<f32> = values.filter(|x| x.is_finite()).collect();
    v.iter().sum::<f32>() / v.len().max(1) as f32
}

fn main() -> Result<()> {
    let args = Args::parse();
    if !args.every.is_finite() || args.every <= 0.0 {
        bail!("--every must be a positive number of seconds");
    }
    let config = match &args.physics {
        Some(path) => coach_host::cli::physics_file(path)?,
        None => PhysicsConfig::default(),
    };
    let mut segments = Vec::new();
    let (mut frames, mut step_s, mut command_lag) = (0, Vec::new(), Vec::new());
    for (i, path) in args.matches.iter().enumerate() {
        let m = open(path, args.command_lag)?;
        let mut next_start = 0.0;
        let mut played = 0.0;
        for k in 1..m.frames.len() {
            if m.frames[k].in_play {
                played += f64::from(m.step_s);
            }
            if played >= next_start && clean(&m, k) {
                segments.push(segment(&m, i, k, &config));
                next_start = played + args.every;
            }
        }
        frames += m.frames.len();
        step_s.push(m.step_s);
        command_lag.push(m.command_lag);
    }
    if segments.is_empty() {
        bail!("no second of uninterrupted play in {frames} frames");
    }
    if let Some(path) = &args.csv {
        let mut out = std::io::BufWriter::new(
            std::fs::File::create(path).with_context(|| format!("creating {}", path.display()))?,
        );
        write!(out, "match,frame")?;
        for p in PREDICTIONS {
            for t in HORIZONS_S {
                write!(out, ",{p} robots {t} s,{p} ball {t} s")?;
            }
        }
        writeln!(out)?;
        for s in &segments {
            write!(out, "{},{}", args.matches[s.recording].display(), s.start)?;
            for row in &s.errors {
                for (robots, ball) in row {
                    write!(out, ",{robots:.4},{ball:.4}")?;
                }
            }
            writeln!(out)?;
        }
    }
    println!(
        "{} segments of 1 s from {} matches, {frames} frames ({:?} s a frame, commands {:?} frame(s) late); mean distance from the recorded match, m:",
        segments.len(),
        args.matches.len(),
        dedup(step_s),
        dedup(command_lag),
    );
    println!("| prediction | robots after {} s | ball after {} s |", fmt_list(&HORIZONS_S), fmt_list(&HORIZONS_S));
    println!("|---|---|---|");
    for (p, name) in PREDICTIONS.iter().enumerate() {
        let robots: Vec<String> =
            (0..HORIZONS_S.len()).map(|h| format!("{:.3}", mean(segments.iter().map(|s| s.errors[p][h].0)))).collect();
        let ball: Vec<String> =
            (0..HORIZONS_S.len()).map(|h| format!("{:.3}", mean(segments.iter().map(|s| s.errors[p][h].1)))).collect();
        println!("| {name} | {} | {} |", robots.join(" / "), ball.join(" / "));
    }
    let robots_where = |met: bool| {
        let e = segments
            .iter()
            .flat_map(|s| (0..ROBOTS).filter(move |&i| s.robot_met[i] == met).filter_map(|i| s.robot_errors[i]));
        let v: Vec<f32> = e.collect();
        (mean(v.iter().copied()), v.len())
    };
    let ball_where = |met: bool| {
        let v: Vec<f32> = segments
            .iter()
            .filter(|s| s.ball_met_robot == met)
            .map(|s| s.errors[OUR_PHYSICS][HORIZONS_S.len() - 1].1)
            .collect();
        (mean(v.iter().copied()), v.len())
    };
    let free_robots = |field: &dyn Fn(&Segment, usize) -> Option<f32>| {
        mean(
            segments
                .iter()
                .flat_map(|s| (0..ROBOTS).filter(|&i| !s.robot_met[i]).filter_map(|i| field(s, i)).collect::<Vec<_>>()),
        )
    };
    println!(
        "robots that met nothing, after 1 s: heading off by {:.3} rad; along the recorded path ours went {:+.3} m farther",
        free_robots(&|s, i| s.robot_heading_errors[i]),
        free_robots(&|s, i| s.robot_overshoot[i]),
    );
    let team_error = |slots: std::ops::Range<usize>| {
        mean(segments.iter().flat_map(|s| slots.clone().filter_map(|i| s.robot_errors[i]).collect::<Vec<_>>()))
    };
    println!(
        "our physics after 1 s: yellow's robots {:.3} m, blue's {:.3} m",
        team_error(0..ROBOTS / 2),
        team_error(ROBOTS / 2..ROBOTS)
    );
    let ((free, n_free), (met, n_met)) = (robots_where(false), robots_where(true));
    let ((ball_free, nb_free), (ball_met, nb_met)) = (ball_where(false), ball_where(true));
    println!(
        "our physics after 1 s: robots that met no robot or wall {free:.3} m ({n_free}), that did {met:.3} m ({n_met}); \
         a ball no robot touched {ball_free:.3} m ({nb_free}), one touched {ball_met:.3} m ({nb_met})"
    );
    Ok(())
}

fn dedup<T: PartialEq>(mut values: Vec<T>) -> Vec<T> {
    values.dedup();
    values
}

fn fmt_list(values: &[f32]) -> String {
    values.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(" / ")
}
