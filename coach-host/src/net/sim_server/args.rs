//! The command line of `coach sim-server`: its flags, the settings they make, and the command.

use std::net::Ipv4Addr;

use anyhow::{Context, Result};
use tracing::info;

use super::super::socket::{self, parse_endpoint};
use super::{SimServer, SimServerSettings};
use crate::sim::referee::RefereeConfig;
use crate::vision_args::DropoutArgs;

/// `coach sim-server` flags.
#[derive(Debug, clap::Args)]
pub struct SimServerArgs {
    /// Where vision goes: firasim (224.0.0.1:10002) or firasim://ADDR:PORT.
    #[arg(long, default_value = "firasim")]
    pub vision: String,
    /// Where commands are read: firasim (127.0.0.1:20011) or firasim://ADDR:PORT.
    #[arg(long, default_value = "firasim")]
    pub commands: String,
    /// Where referee calls go: vssref (224.5.23.2:10003) or vssref://ADDR:PORT.
    #[arg(long, default_value = "vssref")]
    pub referee: String,
    /// Where placements are read: vssref (224.5.23.2:10004) or vssref://ADDR:PORT.
    #[arg(long, default_value = "vssref")]
    pub placements: String,
    /// Interface multicast is sent from and joined on.
    #[arg(long, default_value = "127.0.0.1")]
    pub iface: Ipv4Addr,
    /// How many times faster than real time.
    #[arg(long, default_value_t = 1.0, value_parser = crate::arg_values::positive_seconds, allow_negative_numbers = true)]
    pub speed: f32,
    /// Length of each half, simulated seconds.
    #[arg(long, default_value_t = 300.0, value_parser = crate::arg_values::positive_seconds, allow_negative_numbers = true)]
    pub half_secs: f32,
    /// Change the teams' sides at half time, as the rules say; VSSReferee (which this server
    /// plays like by default) never does.
    #[arg(long)]
    pub swap_at_half: bool,
    /// Objects left out of the published vision (none by default, as FIRASim).
    #[command(flatten)]
    pub gaps: DropoutArgs,
    /// Seed of the draws that decide which objects are left out (with --vision-dropout only).
    #[arg(long, default_value_t = 0, requires = "vision_dropout")]
    pub vision_seed: u64,
    /// Frames between the server taking a vision frame and publishing it (0: none, as FIRASim;
    /// a frame is 1/60 s of match; at most 60).
    #[arg(long, default_value_t = 0, value_name = "FRAMES", value_parser = crate::vision_args::latency_frames)]
    pub vision_latency_frames: u32,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Settings from the command line.
pub fn settings(args: &SimServerArgs) -> Result<SimServerSettings, crate::run::UsageError> {
    let endpoint = |text: &str, scheme: &str, default| {
        parse_endpoint(text, scheme, default).map_err(|e| crate::run::UsageError(e.to_string()))
    };
    let vision_dropout = args.gaps.dropout().map_err(crate::run::UsageError)?;
    Ok(SimServerSettings {
        vision: endpoint(&args.vision, "firasim", socket::FIRASIM_VISION)?,
        commands: endpoint(&args.commands, "firasim", socket::FIRASIM_COMMANDS)?,
        referee: endpoint(&args.referee, "vssref", socket::VSSREF_COMMANDS)?,
        placements: endpoint(&args.placements, "vssref", socket::VSSREF_PLACEMENTS)?,
        iface: args.iface,
        speed: args.speed,
        referee_config: RefereeConfig {
            half_secs: args.half_secs,
            swap_sides_at_half: args.swap_at_half,
            ..RefereeConfig::default()
        },
        command_timeout_frames: 30,
        placement_frames: 30,
        vision_dropout,
        dropout_seed: args.vision_seed,
        vision_latency_frames: args.vision_latency_frames,
    })
}

/// `coach sim-server`.
pub fn command(args: &SimServerArgs) -> Result<()> {
    let settings = settings(args)?;
    crate::run::init_logging();
    let mut server = SimServer::bind(settings).context("opening the sim-server's sockets")?;
    info!(vision = %settings.vision, commands = %settings.commands, referee = %settings.referee,
        placements = %settings.placements, speed = settings.speed, "sim-server serving");
    let r = server.run(&crate::run::stop_flag())?;
    if args.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "sim-server: yellow {} × {} blue | penalties {}–{} | free balls {} | {} frames{}{}, {:.0} s of match in {:.1} s | {} command packets, {} placements, {} bad datagrams{}",
            r.goals_yellow,
            r.goals_blue,
            r.penalties_yellow,
            r.penalties_blue,
            r.free_balls,
            r.frames,
            if settings.vision_dropout.is_off() {
                String::new()
            } else {
                format!(" ({} with objects left out)", r.frames_with_gaps)
            },
            match settings.vision_latency_frames {
                0 => String::new(),
                late => format!(" published {late} frames late"),
            },
            r.match_seconds,
            r.wall_seconds,
            r.command_packets,
            r.placements,
            r.bad_datagrams,
            if r.finished { "" } else { " (stopped before full time)" }
        );
    }
    Ok(())
}
