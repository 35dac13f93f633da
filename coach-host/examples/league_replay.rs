//! Replays a FIRASim league match's restarts on our physics, open loop, and says how far our
//! robots and ball end up from where FIRASim's went.
//!
//! ```text
//! cargo run --release -p coach-host --example league_replay -- YELLOW.rec BLUE.rec [SECONDS [PHYSICS]]
//! ```
//!
//! The two recordings are the two `coach run --record` files of one match played in FIRASim
//! (`tests/league/run_league_matches.sh` writes them as `m1/yellow.rec` and `m1/blue.rec`). Both
//! processes received the same vision datagrams, so frames are paired by their vision content
//! (`coach_host::recording::paired`); each frame then carries both teams' wheel commands. Every `GAME_ON` starts a segment from
//! still robots and a still ball (the referee held play for seconds before): our simulation is
//! placed as FIRASim's vision shows it and driven with the recorded commands for `SECONDS`
//! (default 1.5), a command acting one FIRASim step after the vision that prompted it, on the
//! physics of the file `PHYSICS` (as `coach play --physics` reads it: JSON, or TOML for `.toml`;
//! default FIRASim's). FIRASim
//! advances 16 ms a step and sends one frame a step (a match's recording holds about one frame
//! per 17 ms of its wall-clock timer), so each recorded frame is stepped as 16 ms; the arrival
//! times jitter too much to count steps by.
//!
//! One CSV line per segment on standard output (the restart, when, the mean robot position
//! error and the ball error after 0.5 / 1.0 / 1.5 s, both balls' top speeds and how far each
//! ball went), and the means over all segments on standard error.

use std::path::Path;

use anyhow::{Context, Result, bail};
use coach_core::field::Vec2;
use coach_core::robot::WheelSpeeds;
use coach_core::world::RawFrame;
use coach_host::recording::paired::{PairedMatch, robots_by_slot};
use coach_host::sim::physics::{NUM_ROBOTS, Physics, PhysicsConfig};

/// The robots a frame shows, by physics slot (yellow 0..3, blue 3..6).
fn robots_of(raw: &RawFrame) -> impl Iterator<Item = (usize, Vec2, f32)> + '_ {
    robots_by_slot(raw).map(|(slot, r)| (slot, Vec2::new(r.x, r.y), r.orientation))
}

/// What one segment's replay showed.
struct Segment {
    robot_error_1s: f32,
    ball_error: [f32; 3],
    top_speed: [f32; 2],
    ball_travel: [f32; 2],
}

fn replay(m: &PairedMatch, start: usize, seconds: f64, config: &PhysicsConfig) -> Option<Segment> {
    let frames = &m.frames;
    let first = &frames[start];
    let ball0 = first.raw.ball?;
    let ball0 = Vec2::new(ball0.x, ball0.y);
    let mut physics = Physics::new(*config);
    for (slot, pos, heading) in robots_of(&first.raw) {
        physics.place_robot(slot, pos, heading);
    }
    physics.place_ball(ball0, Vec2::zeros());
    let mut seg =
        Segment { robot_error_1s: f32::NAN, ball_error: [f32::NAN; 3], top_speed: [0.0; 2], ball_travel: [0.0; 2] };
    let mut k = start;
    while k + 1 < frames.len() && frames[k + 1].time_s - first.time_s < seconds {
        let commands = m.commands_after(k).filter(|_| k > start).unwrap_or(&[WheelSpeeds::STOP; NUM_ROBOTS]);
        physics.step_frame(commands, m.step_s);
        k += 1;
        let elapsed = frames[k].time_s - first.time_s;
        let Some(theirs) = frames[k].raw.ball else { continue };
        let ours = physics.ball();
        let theirs_pos = Vec2::new(theirs.x, theirs.y);
        for (i, at) in [0.5, 1.0, 1.5].iter().enumerate() {
            if elapsed <= *at {
                seg.ball_error[i] = (ours.pos - theirs_pos).norm();
            }
        }
        seg.top_speed[0] = seg.top_speed[0].max(Vec2::new(theirs.vx, theirs.vy).norm());
        seg.top_speed[1] = seg.top_speed[1].max(ours.vel.norm());
        seg.ball_travel = [(theirs_pos - ball0).norm(), (ours.pos - ball0).norm()];
        if elapsed <= 1.0 {
            let errors: Vec<f32> = robots_of(&frames[k].raw)
                .filter_map(|(slot, pos, _)| Some((physics.robot(slot)?.pos - pos).norm()))
                .collect();
            seg.robot_error_1s = errors.iter().sum::<f32>() / errors.len().max(1) as f32;
        }
    }
    Some(seg)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(yellow), Some(blue)) = (args.first(), args.get(1)) else {
        bail!("usage: league_replay YELLOW.rec BLUE.rec [SECONDS [PHYSICS]]");
    };
    let seconds: f64 = match args.get(2) {
        Some(s) => s.parse().with_context(|| format!("SECONDS: {s:?} is not a number"))?,
        None => 1.5,
    };
    let config = match args.get(3) {
        Some(path) => coach_host::cli::physics_file(std::path::Path::new(path))?,
        None => PhysicsConfig::default(),
    };
    let paired = PairedMatch::open(&[Path::new(yellow), Path::new(blue)])?;
    let frames = &paired.frames;
    println!(
        "restart,t_s,robot_error_1s_m,ball_error_0.5s_m,ball_error_1.0s_m,ball_error_1.5s_m,top_speed_firasim,top_speed_ours,travel_firasim_m,travel_ours_m"
    );
    let mut all = Vec::new();
    for start in (0..frames.len()).filter(|&i| frames[i].called && frames[i].in_play) {
        let Some(s) = replay(&paired, start, seconds, &config) else { continue };
        println!(
            "{},{:.1},{:.3},{:.3},{:.3},{:.3},{:.2},{:.2},{:.3},{:.3}",
            frames[start].restart,
            frames[start].time_s - frames[0].time_s,
            s.robot_error_1s,
            s.ball_error[0],
            s.ball_error[1],
            s.ball_error[2],
            s.top_speed[0],
            s.top_speed[1],
            s.ball_travel[0],
            s.ball_travel[1]
        );
        all.push(s);
    }
    let mean = |f: &dyn Fn(&Segment) -> f32| {
        let v: Vec<f32> = all.iter().map(f).filter(|x| x.is_finite()).collect();
        v.iter().sum::<f32>() / v.len().max(1) as f32
    };
    eprintln!(
        "{} restarts from {} paired frames: robot error after 1 s {:.3} m; ball error after 0.5 / 1.0 / 1.5 s {:.3} / {:.3} / {:.3} m; ball top speed FIRASim {:.2}, ours {:.2} m/s; ball travel FIRASim {:.3}, ours {:.3} m",
        all.len(),
        frames.len(),
        mean(&|s| s.robot_error_1s),
        mean(&|s| s.ball_error[0]),
        mean(&|s| s.ball_error[1]),
        mean(&|s| s.ball_error[2]),
        mean(&|s| s.top_speed[0]),
        mean(&|s| s.top_speed[1]),
        mean(&|s| s.ball_travel[0]),
        mean(&|s| s.ball_travel[1]),
    );
    Ok(())
}
