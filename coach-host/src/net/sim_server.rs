//! `coach sim-server`: our simulator (physics and referee of [`crate::sim`]) speaking FIRASim and
//! VSSReferee on loopback, so that `coach run` processes, or any FIRASim client, play in it.
//!
//! Every frame (60 a simulated second, `speed` times faster than real time) the server:
//! 1. reads the `Packet`s waiting on its command port: wheel speeds per robot (a robot with no
//!    command for [`SimServerSettings::command_timeout_frames`] frames stops; NaN commands are
//!    dropped), and replacements (orientation in degrees, as FIRASim's);
//! 2. steps the physics and lets our referee judge the frame;
//! 3. publishes the `Environment` (with our referee's goal counters, which FIRASim leaves 0).
//!
//! A restart our referee calls is published as a `VSSRef_Command`; play then stands still for
//! [`SimServerSettings::placement_frames`] frames while the teams send their `VSSRef_Placement`s;
//! each team is put where it asked (or, if it did not answer, where coach-core's placement for
//! a balanced formation puts it), the ball on its spot, and GAME_ON is published. The match clock
//! stands still during the pause. At full time HALT is published and the final result returned.
//! No datagram makes the server panic; bad ones are counted.

use std::io;
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use coach_core::field::{self, Vec2};
use coach_core::formation::Formation;
use coach_core::placement::Situation;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use prost::Message;
use tracing::{debug, info, warn};

use super::fira::{self, Environment, Packet};
use super::referee::{CallKind, RefereeCall, Restart, RestartKind};
use super::socket::{self, MAX_DATAGRAM, parse_endpoint};
use super::vssref::{Half, VssRefPlacement};
use crate::sim::judging::{self, color_index};
use crate::sim::physics::{NUM_ROBOTS, Physics, PhysicsConfig};
use crate::sim::referee::{self as sim_referee, Referee, RefereeConfig};

/// Why the server stopped serving: a socket failed.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {cause}")]
pub struct ServeError {
    /// What the server was doing.
    pub what: &'static str,
    /// The socket's error.
    pub cause: io::Error,
}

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
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// How the server runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimServerSettings {
    /// Where vision goes.
    pub vision: SocketAddrV4,
    /// Where commands are read (port 0: any free port).
    pub commands: SocketAddrV4,
    /// Where referee calls go.
    pub referee: SocketAddrV4,
    /// Where placements are read.
    pub placements: SocketAddrV4,
    /// Multicast interface.
    pub iface: Ipv4Addr,
    /// Times faster than real time.
    pub speed: f32,
    /// The referee's rules and clock.
    pub referee_config: RefereeConfig,
    /// Frames a robot keeps its last command; then it stops.
    pub command_timeout_frames: u64,
    /// Frames play stands still after a restart call, for the placements.
    pub placement_frames: u32,
}

/// How the served match went.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ServerResult {
    /// Goals of yellow.
    pub goals_yellow: u16,
    /// Goals of blue.
    pub goals_blue: u16,
    /// Penalties against yellow.
    pub penalties_yellow: u16,
    /// Penalties against blue.
    pub penalties_blue: u16,
    /// Free balls.
    pub free_balls: u16,
    /// Frames published.
    pub frames: u64,
    /// Match seconds played.
    pub match_seconds: f32,
    /// Wall-clock seconds.
    pub wall_seconds: f64,
    /// Command packets received.
    pub command_packets: u64,
    /// Placements received.
    pub placements: u64,
    /// Restarts at which the teams' placements put two robots closer than VSSReferee allows
    /// (it halts for a person there); both teams were placed at its defaults instead.
    pub placements_refused: u64,
    /// Datagrams that were not usable.
    pub bad_datagrams: u64,
    /// Whether full time was reached (not stopped early).
    pub finished: bool,
}

struct Pause {
    restart: sim_referee::Restart,
    frames_left: u32,
    placed: [Option<VssRefPlacement>; 2],
}

/// The server, its sockets and its match.
pub struct SimServer {
    settings: SimServerSettings,
    physics: Physics,
    referee: Referee,
    commands: UdpSocket,
    placements: UdpSocket,
    tx: UdpSocket,
    wheels: [WheelSpeeds; NUM_ROBOTS],
    last_command: [Option<u64>; NUM_ROBOTS],
    pause: Option<Pause>,
    frame: u64,
    result: ServerResult,
}

fn on_field(x: f64, y: f64) -> Option<Vec2> {
    let p = Vec2::new(x as f32, y as f32);
    (p.x.is_finite() && p.y.is_finite()).then(|| Vec2::new(p.x.clamp(-0.72, 0.72), p.y.clamp(-0.62, 0.62)))
}

fn is_timeout(e: &io::Error) -> bool {
    matches!(e.kind(), io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted)
}

impl SimServer {
    /// Opens the sockets; the match starts with [`SimServer::run`].
    pub fn bind(settings: SimServerSettings) -> io::Result<SimServer> {
        let commands = socket::receiver(settings.commands, settings.iface)?;
        commands.set_nonblocking(true)?;
        let placements = socket::receiver(settings.placements, settings.iface)?;
        placements.set_nonblocking(true)?;
        let tx = socket::sender(settings.iface)?;
        Ok(SimServer {
            physics: Physics::new(PhysicsConfig::default()),
            referee: Referee::new(settings.referee_config),
            settings,
            commands,
            placements,
            tx,
            wheels: [WheelSpeeds::STOP; NUM_ROBOTS],
            last_command: [None; NUM_ROBOTS],
            pause: None,
            frame: 0,
            result: ServerResult {
                goals_yellow: 0,
                goals_blue: 0,
                penalties_yellow: 0,
                penalties_blue: 0,
                free_balls: 0,
                frames: 0,
                match_seconds: 0.0,
                wall_seconds: 0.0,
                command_packets: 0,
                placements: 0,
                placements_refused: 0,
                bad_datagrams: 0,
                finished: false,
            },
        })
    }

    /// The port commands are read on.
    pub fn commands_addr(&self) -> io::Result<std::net::SocketAddr> {
        self.commands.local_addr()
    }

    fn half(&self) -> Half {
        if self.referee.half() >= 2 { Half::SecondHalf } else { Half::FirstHalf }
    }

    fn publish_call(&mut self, kind: CallKind) -> io::Result<()> {
        let call = RefereeCall { kind, half: Some(self.half()), timestamp: f64::from(self.referee.time()) };
        self.tx.send_to(&call.to_message().encode_to_vec(), self.settings.referee)?;
        Ok(())
    }

    fn call_restart(&mut self, restart: sim_referee::Restart) -> io::Result<()> {
        let kind = match restart.situation {
            Situation::KickOff => RestartKind::KickOff,
            Situation::PenaltyKick => RestartKind::PenaltyKick,
            Situation::GoalKick => RestartKind::GoalKick,
            Situation::FreeBall(q) => RestartKind::FreeBall(q),
        };
        self.wheels = [WheelSpeeds::STOP; NUM_ROBOTS];
        self.publish_call(CallKind::Restart(Restart { kind, kicker: restart.kicker }))?;
        self.pause = Some(Pause { restart, frames_left: self.settings.placement_frames, placed: [None, None] });
        Ok(())
    }

    fn read_commands(&mut self, buf: &mut [u8]) -> io::Result<()> {
        loop {
            let n = match self.commands.recv(buf) {
                Ok(n) => n,
                Err(e) if is_timeout(&e) => return Ok(()),
                Err(e) => return Err(e),
            };
            let Ok(packet) = Packet::decode(buf.get(..n).unwrap_or(&[])) else {
                self.result.bad_datagrams += 1;
                continue;
            };
            self.result.command_packets += 1;
            for c in packet.cmd.iter().flat_map(|c| &c.robot_commands) {
                let color = if c.yellowteam { TeamColor::Yellow } else { TeamColor::Blue };
                let id = c.id as usize;
                let w = WheelSpeeds { left: c.wheel_left as f32, right: c.wheel_right as f32 };
                if id < ROBOTS_PER_TEAM && w.left.is_finite() && w.right.is_finite() {
                    let slot = color_index(color) * ROBOTS_PER_TEAM + id;
                    if let Some(last) = self.last_command.get_mut(slot) {
                        *last = Some(self.frame);
                    }
                    if let (None, Some(wheels)) = (self.pause.as_ref(), self.wheels.get_mut(slot)) {
                        *wheels = w;
                    }
                }
            }
            if let Some(replace) = packet.replace {
                self.replace(&replace);
            }
        }
    }

    fn replace(&mut self, replace: &fira::Replacement) {
        if let Some(b) = &replace.ball
            && let Some(pos) = on_field(b.x, b.y)
        {
            let vel = Vec2::new(b.vx as f32, b.vy as f32);
            self.physics.place_ball(pos, if vel.iter().all(|v| v.is_finite()) { vel } else { Vec2::zeros() });
        }
        for r in &replace.robots {
            let Some(p) = &r.position else { continue };
            let color = if r.yellowteam { TeamColor::Yellow } else { TeamColor::Blue };
            if let (true, Some(pos)) = ((p.robot_id as usize) < ROBOTS_PER_TEAM, on_field(p.x, p.y)) {
                let slot = color_index(color) * ROBOTS_PER_TEAM + p.robot_id as usize;
                self.physics.place_robot(slot, pos, p.orientation.to_radians() as f32);
            }
        }
    }

    fn read_placements(&mut self, buf: &mut [u8]) -> io::Result<()> {
        loop {
            let n = match self.placements.recv(buf) {
                Ok(n) => n,
                Err(e) if is_timeout(&e) => return Ok(()),
                Err(e) => return Err(e),
            };
            let color = match VssRefPlacement::decode(buf.get(..n).unwrap_or(&[])) {
                Ok(p) => p.world.as_ref().and_then(|w| match super::vssref::Color::try_from(w.team_color) {
                    Ok(super::vssref::Color::Yellow) => Some((TeamColor::Yellow, p.clone())),
                    Ok(super::vssref::Color::Blue) => Some((TeamColor::Blue, p.clone())),
                    _ => None,
                }),
                Err(_) => None,
            };
            match (color, self.pause.as_mut()) {
                (Some((color, p)), Some(pause)) => {
                    self.result.placements += 1;
                    if let Some(placed) = pause.placed.get_mut(color_index(color)) {
                        *placed = Some(p);
                    }
                }
                (Some(_), None) => debug!("a placement outside a stoppage, ignored"),
                (None, _) => self.result.bad_datagrams += 1,
            }
        }
    }

    /// Places both teams and the ball after a pause: each team where it asked, or coach-core's
    /// balanced placement; when two robots would then stand closer than VSSReferee allows, it
    /// says which in a warning and places both teams at VSSReferee's defaults, as VSSReferee does
    /// once a person accepts its halt.
    fn place(&mut self, pause: &Pause) {
        let balanced = [Formation::BALANCED; 2];
        judging::place_for_restart(&mut self.physics, &mut self.referee, pause.restart, balanced, |_| None);
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            let asked = pause.placed.get(color_index(color)).and_then(Option::as_ref).and_then(|p| p.world.as_ref());
            for r in asked.iter().flat_map(|w| &w.robots) {
                if let (true, Some(pos)) = ((r.robot_id as usize) < ROBOTS_PER_TEAM, on_field(r.x, r.y)) {
                    let heading = if r.orientation.is_finite() { r.orientation.to_radians() as f32 } else { 0.0 };
                    self.physics.place_robot(color_index(color) * ROBOTS_PER_TEAM + r.robot_id as usize, pos, heading);
                }
            }
        }
        let positions = self.physics.robots().map(|r| r.pos);
        if let Some((a, b)) = coach_core::placement::first_collision(&positions) {
            let (robot_a, robot_b) = (judging::slot_robot(a), judging::slot_robot(b));
            let gap = match (positions.get(a), positions.get(b)) {
                (Some(pa), Some(pb)) => (pa - pb).norm(),
                _ => 0.0,
            };
            warn!(
                "placements refused: {:?} {} and {:?} {} stand {gap:.3} m apart, within VSSReferee's {:.4} m (it halts the match there); both teams go to its default placement",
                robot_a.0,
                robot_a.1,
                robot_b.0,
                robot_b.1,
                coach_core::placement::MIN_ROBOT_DISTANCE
            );
            self.result.placements_refused += 1;
            self.referee.refuse_placement(robot_a, robot_b);
            let defaults = judging::referee_defaults(&self.referee, pause.restart, balanced, self.physics.ball().pos);
            for (slot, (pos, heading)) in defaults.into_iter().enumerate() {
                self.physics.place_robot(slot, pos, heading);
            }
        }
    }

    fn environment(&self) -> Environment {
        let b = self.physics.ball();
        let robot = |slot: usize| {
            let r = self.physics.robot(slot).unwrap_or_default();
            fira::Robot {
                robot_id: (slot % ROBOTS_PER_TEAM) as u32,
                x: f64::from(r.pos.x),
                y: f64::from(r.pos.y),
                orientation: f64::from(field::wrap_angle(r.heading)),
                vx: f64::from(r.vel.x),
                vy: f64::from(r.vel.y),
                vorientation: f64::from(r.omega),
            }
        };
        let dt = f64::from(self.settings.referee_config.frame_dt);
        Environment {
            step: (self.frame as f64 * dt * 1000.0).round().min(f64::from(u32::MAX)) as u32,
            frame: Some(fira::Frame {
                ball: Some(fira::Ball {
                    x: f64::from(b.pos.x),
                    y: f64::from(b.pos.y),
                    vx: f64::from(b.vel.x),
                    vy: f64::from(b.vel.y),
                    ..fira::Ball::default()
                }),
                robots_yellow: (0..ROBOTS_PER_TEAM).map(robot).collect(),
                robots_blue: (ROBOTS_PER_TEAM..NUM_ROBOTS).map(robot).collect(),
            }),
            field: Some(fira::Field {
                width: f64::from(field::FIELD_WIDTH),
                length: f64::from(field::FIELD_LENGTH),
                goal_width: f64::from(field::GOAL_WIDTH),
                goal_depth: f64::from(field::GOAL_DEPTH),
                center_radius: f64::from(field::CENTER_RADIUS),
                penalty_width: f64::from(field::GOAL_AREA_WIDTH),
                penalty_depth: f64::from(field::GOAL_AREA_DEPTH),
                penalty_point: f64::from(field::PENALTY_MARK_DISTANCE),
            }),
            goals_blue: u32::from(self.referee.goals(TeamColor::Blue)),
            goals_yellow: u32::from(self.referee.goals(TeamColor::Yellow)),
        }
    }

    fn step(&mut self) -> io::Result<()> {
        if let Some(mut pause) = self.pause.take() {
            if pause.frames_left > 0 {
                pause.frames_left -= 1;
                self.pause = Some(pause);
                return Ok(());
            }
            self.place(&pause);
            self.last_command = [None; NUM_ROBOTS];
            return self.publish_call(CallKind::GameOn);
        }
        for (w, last) in self.wheels.iter_mut().zip(&self.last_command) {
            let fresh = last.is_some_and(|f| self.frame.saturating_sub(f) <= self.settings.command_timeout_frames);
            if !fresh {
                *w = WheelSpeeds::STOP;
            }
        }
        let dt = self.settings.referee_config.frame_dt;
        if let Some(restart) = judging::judged_step(&mut self.physics, &mut self.referee, &self.wheels, dt) {
            info!(?restart, time = self.referee.time(), "referee");
            return self.call_restart(restart);
        }
        Ok(())
    }

    /// Serves the match until full time or until `stop` is set.
    pub fn run(&mut self, stop: &AtomicBool) -> Result<ServerResult, ServeError> {
        let failed = |what: &'static str| move |cause| ServeError { what, cause };
        let started = Instant::now();
        let frame_wall = Duration::from_secs_f64(
            f64::from(self.settings.referee_config.frame_dt) / f64::from(self.settings.speed.max(1e-3)),
        );
        let mut buf = [0u8; MAX_DATAGRAM];
        self.call_restart(sim_referee::Restart { kicker: Some(TeamColor::Yellow), situation: Situation::KickOff })
            .map_err(failed("publishing the first kick-off"))?;
        while !self.referee.finished() && !stop.load(Ordering::Relaxed) {
            self.read_commands(&mut buf).map_err(failed("reading commands"))?;
            self.read_placements(&mut buf).map_err(failed("reading placements"))?;
            self.step().map_err(failed("publishing a referee call"))?;
            self.frame += 1;
            let vision = self.environment().encode_to_vec();
            self.tx.send_to(&vision, self.settings.vision).map_err(failed("publishing vision"))?;
            let due = started + frame_wall.mul_f64(self.frame as f64);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
        }
        let finished = self.referee.finished();
        if finished {
            self.publish_call(CallKind::Halt).map_err(failed("publishing HALT"))?;
        }
        let r = &self.referee;
        self.result = ServerResult {
            goals_yellow: r.goals(TeamColor::Yellow),
            goals_blue: r.goals(TeamColor::Blue),
            penalties_yellow: r.penalties(TeamColor::Yellow),
            penalties_blue: r.penalties(TeamColor::Blue),
            free_balls: r.free_balls(),
            frames: self.frame,
            match_seconds: r.time(),
            wall_seconds: started.elapsed().as_secs_f64(),
            finished,
            ..self.result.clone()
        };
        Ok(self.result.clone())
    }
}

/// Settings from the command line.
pub fn settings(args: &SimServerArgs) -> Result<SimServerSettings, crate::run::UsageError> {
    let endpoint = |text: &str, scheme: &str, default| {
        parse_endpoint(text, scheme, default).map_err(|e| crate::run::UsageError(e.to_string()))
    };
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
            "sim-server: yellow {} × {} blue | penalties {}–{} | free balls {} | {} frames, {:.0} s of match in {:.1} s | {} command packets, {} placements, {} bad datagrams{}",
            r.goals_yellow,
            r.goals_blue,
            r.penalties_yellow,
            r.penalties_blue,
            r.free_balls,
            r.frames,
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

#[cfg(test)]
mod tests;
