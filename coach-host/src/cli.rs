//! The `coach` command line.
//!
//! `coach play` plays matches in the simulator; `coach bench sim` measures how fast, `coach bench
//! tick|infer` the coach tick and inference ([`crate::bench`]); `coach model`
//! inspects, runs and creates ONNX policy models ([`crate::model::command`]). Bad
//! arguments (an unknown team, bad formation letters, a zero or negative duration) get a clear
//! message and exit code 2, never a panic.

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::sim::game::{self, MatchConfig, MatchResult};
use crate::sim::physics::PhysicsConfig;
use crate::sim::realism::RealismSummary;
use crate::sim::referee::RefereeConfig;
use crate::team::TeamSpec;

/// coach-rl: a reinforcement-learned coach for IEEE Very Small Size Soccer.
#[derive(Debug, Parser)]
#[command(name = "coach", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Play matches in the built-in simulator.
    Play(PlayArgs),
    /// Watch a match in the browser, or export it as one HTML file.
    View(crate::view::ViewArgs),
    /// Read a match recording, or check that it replays identically (`--check`).
    Replay(ReplayCli),
    /// Evaluate a policy in full matches against opponents, in the paper's table form.
    Eval(crate::eval::EvalArgs),
    /// Play a real match: FIRASim vision and VSSReferee calls in, wheel commands out.
    Run(crate::run::RunArgs),
    /// Serve our simulator over the FIRASim and VSSReferee protocols on loopback.
    SimServer(crate::net::sim_server::SimServerArgs),
    /// Train a coach with reinforcement learning (Double DQN or DDPG) and export it to ONNX.
    Train(crate::train::command::TrainArgs),
    /// Inspect, run and create ONNX policy models.
    Model {
        #[command(subcommand)]
        what: crate::model::ModelCommand,
    },
    /// Measure performance.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
}

/// `coach replay`: the recording module's arguments, and `--radio` for a replay through the link.
#[derive(Debug, clap::Args)]
struct ReplayCli {
    #[command(flatten)]
    recording: crate::recording::command::ReplayArgs,
    /// Replay in real time through the serial radio link (serial:PATH[@BAUD], e.g. to
    /// `firmware-sim --pty PATH`) and report acknowledgements, losses and round-trip times.
    #[arg(long, conflicts_with = "check")]
    radio: Option<crate::radio::RadioAddress>,
}

#[derive(Debug, clap::Args)]
struct PlayArgs {
    /// The yellow team: balanced, offensive, heavily-offensive, ball-coach, position-coach,
    /// formation:XYZ, onnx:PATH or planner[:TEAM] [default: the shipped DDPG model, onnx:models/ddpg.onnx; ball-coach without it].
    #[arg(long)]
    yellow: Option<TeamSpec>,
    /// The blue team (same choices) [default: ball-coach; balanced without the shipped model].
    #[arg(long)]
    blue: Option<TeamSpec>,
    /// Seed of the first match; match i uses seed + i.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of matches, played in parallel over the cores.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    matches: u32,
    /// Length of each half in seconds (VSSS: 300).
    #[arg(long, default_value_t = 300.0, value_parser = crate::arg_values::positive_seconds, allow_negative_numbers = true)]
    half_secs: f32,
    /// One JSON object per match on standard output instead of text.
    #[arg(long)]
    json: bool,
    /// List every referee call of each match.
    #[arg(long)]
    events: bool,
    /// Record the match to FILE (with several matches, match of seed S goes to FILE-S.EXT). A
    /// recording replays with coach-core's vision hold, so it takes no other --vision-hold-ms.
    #[arg(long, value_name = "FILE")]
    record: Option<std::path::PathBuf>,
    /// Play on the physics in FILE (JSON, or TOML if it ends in .toml): any `PhysicsConfig` field,
    /// the rest FIRASim's defaults.
    #[arg(long, value_name = "FILE")]
    physics: Option<std::path::PathBuf>,
    #[command(flatten)]
    vision: crate::vision_args::VisionArgs,
    #[command(flatten)]
    view: crate::view::LiveArgs,
}

#[derive(Debug, Subcommand)]
enum BenchWhat {
    /// Full matches single-threaded: frames per second and real-time factor, both teams' skills
    /// and the referee included.
    Sim {
        /// Matches to play.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
        matches: u32,
        /// Length of each half in seconds.
        #[arg(long, default_value_t = 300.0, value_parser = crate::arg_values::positive_seconds, allow_negative_numbers = true)]
        half_secs: f32,
        /// Print `{"frames_per_sec": .., "real_time_factor": ..}`.
        #[arg(long)]
        json: bool,
        /// Also time rSim in the same run with this Python (one that imports `robosim`, e.g.
        /// the venv `coach-host/bench/install-rsim.sh` makes) and print our speed over its.
        #[arg(long, value_name = "PYTHON")]
        rsim: Option<std::path::PathBuf>,
    },
    /// The coach tick on recorded match play, no_std MLP and tract paths: latency p50/p99/max,
    /// heap allocations per tick, and inference alone.
    Tick(crate::bench::TickArgs),
    /// Inference alone, no_std MLP against tract, on recorded observations.
    Infer(crate::bench::InferArgs),
    /// The serial radio link through firmware-sim on a pseudo-terminal: command handed → applied
    /// latency at 60 Hz, wire time at the baud rate, frames lost.
    Radio(crate::radio::bench::BenchRadioArgs),
    /// `coach run`'s loop over loopback: vision datagram in → command datagram out.
    Run(crate::run::bench::RunBenchArgs),
}

/// The physics a `--physics` file describes: JSON, or TOML when its name ends in `.toml`.
pub fn physics_file(path: &std::path::Path) -> Result<PhysicsConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading physics file {}", path.display()))?;
    let parsed = if path.extension().is_some_and(|e| e == "toml") {
        toml::from_str(&text).map_err(anyhow::Error::from)
    } else {
        serde_json::from_str(&text).map_err(anyhow::Error::from)
    };
    parsed.with_context(|| format!("physics file {} is not a PhysicsConfig", path.display()))
}

fn describe(r: &MatchResult) -> String {
    let rtf = r.sim_seconds / r.wall_seconds.max(1e-9);
    format!(
        "seed {}: {} (yellow) {} × {} {} (blue) | penalties {}–{} | free balls {} (longest stall {:.1} s) | {} frames, {:.0} s simulated in {:.2} s ({:.0}× real time) | digest {}",
        r.seed,
        r.yellow,
        r.goals_yellow,
        r.goals_blue,
        r.blue,
        r.penalties_yellow,
        r.penalties_blue,
        r.free_balls,
        r.longest_stall_secs,
        r.frames,
        r.sim_seconds,
        r.wall_seconds,
        rtf,
        r.digest
    )
}

/// The shipped DDPG model, looked for from the working directory, then from the source tree.
fn shipped_model() -> Option<std::path::PathBuf> {
    let candidates = [
        std::path::PathBuf::from(SHIPPED_MODEL),
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(SHIPPED_MODEL),
    ];
    candidates.into_iter().find(|p| p.exists())
}

const SHIPPED_MODEL: &str = "models/ddpg.onnx";

/// The teams `coach play` uses when none are named: the shipped model against the ball-position
/// coach, or two built-in teams when the model is missing.
fn default_teams() -> Result<(TeamSpec, TeamSpec)> {
    match shipped_model() {
        Some(path) => {
            let spec: TeamSpec = format!("onnx:{}", path.display()).parse()?;
            Ok((spec, TeamSpec::BallCoach))
        }
        None => Ok((TeamSpec::BallCoach, TeamSpec::Fixed(coach_core::formation::Formation::BALANCED))),
    }
}

fn play(args: &PlayArgs) -> Result<()> {
    if game::last_seed(args.seed, args.matches).is_none() {
        bail!("--seed {} with --matches {} runs past the largest seed, {}", args.seed, args.matches, u64::MAX);
    }
    let (default_yellow, default_blue) = if args.yellow.is_none() || args.blue.is_none() {
        default_teams()?
    } else {
        (TeamSpec::BallCoach, TeamSpec::BallCoach)
    };
    let yellow = args.yellow.clone().unwrap_or(default_yellow);
    let blue = args.blue.clone().unwrap_or(default_blue);
    let physics = args.physics.as_deref().map(physics_file).transpose()?.unwrap_or_default();
    let base = args.vision.apply(MatchConfig { physics, ..MatchConfig::default() }).map_err(crate::run::UsageError)?;
    let match_config =
        |seed, half_secs| MatchConfig { seed, referee: RefereeConfig { half_secs, ..base.referee }, ..base };
    let bar = if args.matches > 1 && !args.json {
        let bar = ProgressBar::new(u64::from(args.matches));
        bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} matches, {elapsed} elapsed, eta {eta}")?);
        bar
    } else {
        ProgressBar::hidden()
    };
    let mut viewer = None;
    let results: Vec<MatchResult> = if args.view.view {
        let live =
            crate::view::play_live(match_config(args.seed, args.half_secs), yellow.build(), blue.build(), &args.view)?;
        viewer = Some(live.server);
        vec![live.result]
    } else {
        (0..args.matches)
            .into_par_iter()
            .map(|i| -> Result<MatchResult> {
                let config = match_config(args.seed + u64::from(i), args.half_secs);
                let r = match &args.record {
                    Some(path) => crate::recording::command::record_match(path, args.matches, config, &yellow, &blue)?,
                    None => game::play(config, yellow.build(), blue.build()),
                };
                bar.inc(1);
                Ok(r)
            })
            .collect::<Result<_>>()?
    };
    bar.finish_and_clear();
    let mut out = std::io::stdout().lock();
    for r in &results {
        if args.json {
            writeln!(out, "{}", serde_json::to_string(r)?)?;
            continue;
        }
        writeln!(out, "{}", describe(r))?;
        if args.events {
            for e in &r.events {
                writeln!(out, "  {:7.2} s  {}", e.time, serde_json::to_string(&e.kind)?)?;
            }
        }
    }
    if results.len() > 1 && !args.json {
        let n = results.len() as f64;
        let sum = |f: fn(&MatchResult) -> u16| results.iter().map(|r| f64::from(f(r))).sum::<f64>();
        let (gy, gb) = (sum(|r| r.goals_yellow), sum(|r| r.goals_blue));
        let wins = results.iter().filter(|r| r.goals_yellow > r.goals_blue).count();
        let losses = results.iter().filter(|r| r.goals_yellow < r.goals_blue).count();
        writeln!(
            out,
            "{} matches: yellow {} {:.2} × {:.2} {} blue; yellow won {}, drew {}, lost {}; penalties per match {:.2}–{:.2}; free balls per match {:.2}, longest stall {:.2} s",
            results.len(),
            yellow,
            gy / n,
            gb / n,
            blue,
            wins,
            results.len() - wins - losses,
            losses,
            sum(|r| r.penalties_yellow) / n,
            sum(|r| r.penalties_blue) / n,
            sum(|r| r.free_balls) / n,
            results.iter().map(|r| r.longest_stall_secs).fold(0.0, f32::max),
        )?;
        let realism: Vec<_> = results.iter().map(|r| (r.goals_yellow, r.goals_blue, r.realism)).collect();
        writeln!(out, "realism: {}", RealismSummary::of(&realism))?;
    }
    if let Some(viewer) = viewer {
        drop(out);
        viewer.wait();
    }
    Ok(())
}

fn bench_sim(matches: u32, half_secs: f32, json: bool, rsim: Option<&std::path::Path>) -> Result<()> {
    let start = Instant::now();
    let mut frames = 0u64;
    let mut sim_seconds = 0.0;
    for i in 0..matches {
        let yellow = TeamSpec::Fixed(coach_core::formation::Formation::BALANCED);
        let blue = TeamSpec::Fixed(coach_core::formation::Formation::HEAVILY_OFFENSIVE);
        let r = game::play(MatchConfig::timed(u64::from(i), half_secs), yellow.build(), blue.build());
        frames += r.frames;
        sim_seconds += r.sim_seconds;
    }
    let wall = start.elapsed().as_secs_f64();
    let fps = frames as f64 / wall;
    let rtf = sim_seconds / wall;
    let rsim_rtf = rsim.map(rsim_real_time_factor).transpose()?;
    if json {
        let mut out = serde_json::json!({ "frames_per_sec": fps, "real_time_factor": rtf });
        if let Some(r) = rsim_rtf {
            out["rsim_real_time_factor"] = r.into();
            out["times_rsim"] = (rtf / r).into();
        }
        println!("{out}");
    } else {
        println!(
            "bench sim: {matches} matches of 2 × {half_secs} s (balanced v heavily-offensive), {frames} frames in {wall:.2} s: {fps:.0} frames/s, {rtf:.0}× real time (one core)"
        );
        if let Some(r) = rsim_rtf {
            println!(
                "rSim (physics only, 16 ms steps, median of 3 runs of 60 s): {r:.1}× real time; ours is {:.0}× rSim's",
                rtf / r
            );
        }
    }
    Ok(())
}

/// rSim's real-time factor, timed now by `coach-host/bench/rsim_speed.py` under `python`.
fn rsim_real_time_factor(python: &std::path::Path) -> Result<f64> {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("bench").join("rsim_speed.py");
    let out = std::process::Command::new(python)
        .arg(&script)
        .args(["--step-ms", "16", "--seconds", "60", "--runs", "3"])
        .output()
        .with_context(|| format!("running {} {}", python.display(), script.display()))?;
    if !out.status.success() {
        bail!("rSim's benchmark failed ({}): {}", out.status, String::from_utf8_lossy(&out.stderr).trim());
    }
    let line: serde_json::Value = serde_json::from_slice(&out.stdout).context("rSim's benchmark printed no JSON")?;
    line["real_time_factor"].as_f64().context("rSim's benchmark gave no real_time_factor")
}

/// Runs the command line; the process exit code follows the outcome.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(2) } else { ExitCode::SUCCESS };
        }
    };
    let outcome = match &cli.command {
        Command::Play(args) => play(args),
        Command::View(args) => crate::view::run(args),
        Command::Replay(ReplayCli { recording, radio: Some(address) }) => {
            crate::radio::replay::run(&recording.file, address)
        }
        Command::Replay(ReplayCli { recording, radio: None }) => return crate::recording::command::run(recording),
        Command::Model { what } => crate::model::command::run(what),
        Command::Train(args) => crate::train::command::run(args),
        Command::Eval(args) => crate::eval::run(args),
        Command::Bench { what: BenchWhat::Sim { matches, half_secs, json, rsim } } => {
            bench_sim(*matches, *half_secs, *json, rsim.as_deref())
        }
        Command::Bench { what: BenchWhat::Tick(args) } => crate::bench::run_tick(args),
        Command::Bench { what: BenchWhat::Infer(args) } => crate::bench::run_infer(args),
        Command::Bench { what: BenchWhat::Radio(args) } => crate::radio::bench::run(args),
        Command::Bench { what: BenchWhat::Run(args) } => crate::run::bench::run(args),
        Command::Run(args) => crate::run::command(args),
        Command::SimServer(args) => crate::net::sim_server::command(args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<crate::run::UsageError>().is_some() => {
            eprintln!("coach: {e:#}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("coach: {e:#}");
            ExitCode::FAILURE
        }
    }
}
