//! `coach bench run`: the latency of `coach run`'s loop over loopback, a fake vision sender
//! against the real loop and a command receiver, all in one process.
//!
//! Two figures: **in the loop**, from the moment a vision datagram is read to the moment its
//! command datagram is sent (what the status line shows; target p99 ≤ 200 µs), and the **round
//! trip**, from the fake sender's `send` to the command's arrival at the receiver (two kernel
//! hops more). The sender waits for each command before the next frame, one frame every
//! `--interval-us`.

use std::net::UdpSocket;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use coach_core::world::TeamColor;
use prost::Message;

use super::runner::{RunSettings, Runner};
use super::status::quantile;
use crate::net::command::FiraSimOutput;
use crate::net::fira::{Ball, Environment, Frame, Robot};
use crate::team::TeamSpec;

/// `coach bench run` flags.
#[derive(Debug, clap::Args)]
pub struct RunBenchArgs {
    /// Vision frames to send.
    #[arg(long, default_value_t = 10_000, value_parser = clap::value_parser!(u32).range(10..))]
    pub frames: u32,
    /// Microseconds between frames (16 667 is the camera's 60 Hz).
    #[arg(long, default_value_t = 500)]
    pub interval_us: u64,
    /// The team [default: the shipped DDPG model if present, else balanced].
    #[arg(long)]
    pub policy: Option<TeamSpec>,
    /// Print the figures as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// p50, p99 and max of a set of latencies, µs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Latency {
    /// Median.
    pub p50_us: f64,
    /// 99th percentile.
    pub p99_us: f64,
    /// Worst.
    pub max_us: f64,
}

fn latency(mut ns: Vec<u64>) -> Latency {
    ns.sort_unstable();
    let us = |v: u64| v as f64 / 1000.0;
    Latency {
        p50_us: us(quantile(&ns, 0.5)),
        p99_us: us(quantile(&ns, 0.99)),
        max_us: us(ns.last().copied().unwrap_or(0)),
    }
}

/// A plausible FIRASim frame at step `i`: the ball circling, six robots moving.
pub fn fake_environment(i: u32) -> Environment {
    let t = f64::from(i) * 0.016;
    let robot = |id: u32, sign: f64| Robot {
        robot_id: id,
        x: sign * (0.2 + 0.15 * f64::from(id)) + 0.05 * (t + f64::from(id)).sin(),
        y: 0.3 * (t * 0.7 + f64::from(id)).cos(),
        orientation: (t + f64::from(id)).sin() * 3.0,
        ..Robot::default()
    };
    Environment {
        step: i.saturating_mul(16),
        frame: Some(Frame {
            ball: Some(Ball {
                x: 0.5 * t.sin(),
                y: 0.4 * t.cos(),
                vx: 0.5 * t.cos(),
                vy: -0.4 * t.sin(),
                ..Ball::default()
            }),
            robots_yellow: (0..3).map(|id| robot(id, -1.0)).collect(),
            robots_blue: (0..3).map(|id| robot(id, 1.0)).collect(),
        }),
        ..Environment::default()
    }
}

fn default_policy() -> TeamSpec {
    let shipped = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ddpg.onnx");
    for path in [std::path::PathBuf::from("models/ddpg.onnx"), shipped] {
        if let Ok(spec) = format!("onnx:{}", path.display()).parse() {
            return spec;
        }
    }
    TeamSpec::Fixed(coach_core::formation::Formation::BALANCED)
}

/// The figures of one run: in the loop, and round trip.
pub fn measure(args: &RunBenchArgs) -> Result<(TeamSpec, Latency, Latency)> {
    let policy = args.policy.clone().unwrap_or_else(default_policy);
    let commands = UdpSocket::bind("127.0.0.1:0")?;
    commands.set_read_timeout(Some(Duration::from_secs(1)))?;
    let output = FiraSimOutput::new(commands.local_addr()?, TeamColor::Yellow)?;
    let settings = RunSettings {
        team: TeamColor::Yellow,
        first_half_side: coach_core::field::Side::Left,
        vision: "127.0.0.1:0".parse()?,
        iface: std::net::Ipv4Addr::LOCALHOST,
        referee: None,
        placements: crate::net::socket::VSSREF_PLACEMENTS,
        half_secs: 300.0,
        swap_at_half: false,
        side_from_referee: true,
        duration: Some(Duration::from_secs(600)),
        status_every: None,
    };
    let mut runner = Runner::bind(settings, policy.build(), Box::new(output))?;
    runner.keep_latencies();
    let vision = runner.vision_addr()?;
    let stop = Arc::new(AtomicBool::new(false));
    let loop_stop = Arc::clone(&stop);
    let handle = std::thread::spawn(move || {
        let outcome = runner.run(&loop_stop);
        (runner, outcome)
    });
    let sender = UdpSocket::bind("127.0.0.1:0")?;
    let frames: Vec<Vec<u8>> = (0..args.frames).map(|i| fake_environment(i + 1).encode_to_vec()).collect();
    let mut round_trips = Vec::with_capacity(frames.len());
    let mut buf = [0u8; 512];
    let mut lost = 0u32;
    for bytes in &frames {
        let sent = Instant::now();
        sender.send_to(bytes, vision)?;
        match commands.recv(&mut buf) {
            Ok(_) => round_trips.push(u64::try_from(sent.elapsed().as_nanos()).unwrap_or(u64::MAX)),
            Err(_) => lost += 1,
        }
        std::thread::sleep(Duration::from_micros(args.interval_us));
    }
    stop.store(true, Ordering::Relaxed);
    let (runner, outcome) = handle.join().map_err(|_| anyhow::anyhow!("the run loop panicked"))?;
    outcome.context("the run loop failed")?;
    if lost > 0 {
        tracing::warn!(lost, "frames without a command");
    }
    let in_loop = latency(runner.latencies_ns().iter().map(|&v| u64::from(v)).collect());
    Ok((policy, in_loop, latency(round_trips)))
}

/// `coach bench run`.
pub fn run(args: &RunBenchArgs) -> Result<()> {
    let (policy, in_loop, round_trip) = measure(args)?;
    if args.json {
        println!(
            "{}",
            serde_json::json!({ "frames": args.frames, "policy": policy.to_string(), "in_loop": in_loop, "round_trip": round_trip })
        );
    } else {
        println!(
            "bench run: {} frames, {policy}: in the loop (datagram read → commands sent) p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (target p99 ≤ 200 µs); round trip (vision sent → command received) p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            args.frames,
            in_loop.p50_us,
            in_loop.p99_us,
            in_loop.max_us,
            round_trip.p50_us,
            round_trip.p99_us,
            round_trip.max_us
        );
    }
    Ok(())
}
