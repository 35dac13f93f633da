//! `coach sim-server`: our simulator (physics and referee of [`crate::sim`]) speaking FIRASim and
//! VSSReferee on loopback, so that `coach run` processes, or any FIRASim client, play in it.
//!
//! Every frame (60 a simulated second, `speed` times faster than real time) the server:
//! 1. reads the `Packet`s waiting on its command port: wheel speeds per robot (a robot with no
//!    command for [`SimServerSettings::command_timeout_frames`] frames stops; NaN commands are
//!    dropped), and replacements (orientation in degrees, as FIRASim's);
//! 2. steps the physics and lets our referee judge the frame;
//! 3. publishes the `Environment` (with our referee's goal counters, which FIRASim leaves 0),
//!    without the objects a simulated camera lost in this frame
//!    ([`SimServerSettings::vision_dropout`]; off by default, as FIRASim sends every object),
//!    and, with a latency ([`SimServerSettings::vision_latency_frames`]; none by default), the frame
//!    taken that many frames before, as a real camera's frames reach the teams late.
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

use coach_core::placement::Situation;
use coach_core::robot::WheelSpeeds;
use coach_core::world::TeamColor;
use prost::Message;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use tracing::info;

use super::referee::{CallKind, RefereeCall};
use super::socket::{self, MAX_DATAGRAM};
use super::vssref::{Half, VssRefPlacement};
use crate::sim::dropout::{Dropout, DropoutState};
use crate::sim::judging;
use crate::sim::latency::DelayLine;
use crate::sim::physics::{NUM_ROBOTS, Physics, PhysicsConfig};
use crate::sim::referee::{self as sim_referee, Referee, RefereeConfig};

mod args;
mod environment;
mod inbound;
mod restart;

pub use args::{SimServerArgs, command, settings};

/// Why the server stopped serving: a socket failed.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {cause}")]
pub struct ServeError {
    /// What the server was doing.
    pub what: &'static str,
    /// The socket's error.
    pub cause: io::Error,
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
    /// Objects left out of the published frames, in gaps, as a camera loses them.
    pub vision_dropout: Dropout,
    /// Seed of the draws that decide which objects are left out.
    pub dropout_seed: u64,
    /// Frames between a frame being taken and its publication (0: the frame it is taken).
    pub vision_latency_frames: u32,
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
    /// Frames played (each published [`SimServerSettings::vision_latency_frames`] later; the last
    /// that many are never published).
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
    /// Frames published without the ball or a robot ([`SimServerSettings::vision_dropout`]).
    pub frames_with_gaps: u64,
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
    dropout: DropoutState,
    rng: Pcg64Mcg,
    /// Encoded vision frames taken but not yet published.
    delay: DelayLine<Vec<u8>>,
    result: ServerResult,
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
            dropout: DropoutState::default(),
            rng: Pcg64Mcg::seed_from_u64(settings.dropout_seed),
            delay: DelayLine::default(),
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
                frames_with_gaps: 0,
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

    /// Takes this frame's vision, without the objects the camera lost, and publishes the frame
    /// due now (this one, unless there is a latency).
    fn publish_vision(&mut self) -> io::Result<()> {
        let missing = self.dropout.next(&self.settings.vision_dropout, &mut self.rng);
        if missing.contains(&true) {
            self.result.frames_with_gaps += 1;
        }
        let taken = self.environment(&missing).encode_to_vec();
        if let Some(due) = self.delay.pass(self.settings.vision_latency_frames, taken) {
            self.tx.send_to(&due, self.settings.vision)?;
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
            self.publish_vision().map_err(failed("publishing vision"))?;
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

#[cfg(test)]
mod tests;
