//! Wheel commands out: the [`CommandOutput`] trait and its FIRASim implementation.
//!
//! An output takes the three wheel commands of a frame (rad/s, robots 0, 1, 2) and delivers them:
//! [`FiraSimOutput`] as one FIRASim `Packet` datagram (with the team's `yellowteam` flag and the
//! robot ids), a serial radio as radio frames. Encoding reuses one buffer and allocates nothing
//! after the first frame. Non-finite speeds are sent as 0.
//!
//! ```
//! use coach_core::robot::WheelSpeeds;
//! use coach_core::world::TeamColor;
//! use coach_host::net::command::encode_packet;
//! let bytes = encode_packet(TeamColor::Yellow, &[WheelSpeeds::STOP; 3]);
//! assert!(!bytes.is_empty());
//! ```

use std::io;
use std::net::{SocketAddr, UdpSocket};

use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use prost::Message;

use super::fira::{Command, Commands, Packet};

/// Why commands could not be delivered.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The socket or device refused them.
    #[error("sending commands: {0}")]
    Io(io::Error),
    /// The link is down.
    #[error("the command link is down: {0}")]
    Down(String),
}

impl From<io::Error> for OutputError {
    fn from(e: io::Error) -> OutputError {
        OutputError::Io(e)
    }
}

/// Where wheel commands go.
pub trait CommandOutput: Send {
    /// Delivers one frame's commands for robots 0, 1 and 2.
    fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Result<(), OutputError>;

    /// Stops every robot.
    fn stop(&mut self) -> Result<(), OutputError> {
        self.send(&[WheelSpeeds::STOP; ROBOTS_PER_TEAM])
    }

    /// The link's state in a few words, for the status line.
    fn link_state(&self) -> String;
}

fn fill_packet(packet: &mut Packet, team: TeamColor, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) {
    let commands = packet.cmd.get_or_insert_with(Commands::default);
    commands.robot_commands.resize(ROBOTS_PER_TEAM, Command::default());
    for (id, (cmd, w)) in commands.robot_commands.iter_mut().zip(wheels).enumerate() {
        let w = w.sanitized();
        *cmd = Command {
            id: id as u32,
            yellowteam: team == TeamColor::Yellow,
            wheel_left: f64::from(w.left),
            wheel_right: f64::from(w.right),
        };
    }
}

/// The FIRASim `Packet` carrying `wheels` for `team`'s robots 0, 1 and 2.
pub fn encode_packet(team: TeamColor, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Vec<u8> {
    let mut packet = Packet::default();
    fill_packet(&mut packet, team, wheels);
    packet.encode_to_vec()
}

/// Sends commands to FIRASim (or our sim-server) as `Packet` datagrams.
#[derive(Debug)]
pub struct FiraSimOutput {
    socket: UdpSocket,
    target: SocketAddr,
    team: TeamColor,
    packet: Packet,
    buf: Vec<u8>,
    sent: u64,
    errors: u64,
}

impl FiraSimOutput {
    /// An output sending `team`'s commands to `target` from an ephemeral local port.
    pub fn new(target: SocketAddr, team: TeamColor) -> io::Result<FiraSimOutput> {
        let local: SocketAddr = if target.ip().is_loopback() { "127.0.0.1:0" } else { "0.0.0.0:0" }
            .parse()
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e))?;
        let socket = UdpSocket::bind(local)?;
        Ok(FiraSimOutput {
            socket,
            target,
            team,
            packet: Packet::default(),
            buf: Vec::with_capacity(128),
            sent: 0,
            errors: 0,
        })
    }

    /// Datagrams sent so far.
    pub fn sent(&self) -> u64 {
        self.sent
    }
}

impl CommandOutput for FiraSimOutput {
    fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Result<(), OutputError> {
        fill_packet(&mut self.packet, self.team, wheels);
        self.buf.clear();
        // Encoding into a Vec only fails for lack of capacity, which a Vec grows.
        let _ = self.packet.encode(&mut self.buf);
        match self.socket.send_to(&self.buf, self.target) {
            Ok(_) => {
                self.sent += 1;
                Ok(())
            }
            Err(e) => {
                self.errors += 1;
                Err(e.into())
            }
        }
    }

    fn link_state(&self) -> String {
        format!("firasim {} sent {} errors {}", self.target, self.sent, self.errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn commands_arrive_as_a_packet_with_the_team_flag_and_ids() {
        let rx = UdpSocket::bind("127.0.0.1:0").unwrap();
        rx.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let mut out = FiraSimOutput::new(rx.local_addr().unwrap(), TeamColor::Blue).unwrap();
        let wheels =
            [WheelSpeeds { left: 1.0, right: 2.0 }, WheelSpeeds { left: f32::NAN, right: 0.5 }, WheelSpeeds::STOP];
        out.send(&wheels).unwrap();
        let mut buf = [0u8; 512];
        let n = rx.recv(&mut buf).unwrap();
        let packet = Packet::decode(&buf[..n]).unwrap();
        let cmds = packet.cmd.unwrap().robot_commands;
        assert_eq!(cmds.len(), 3);
        assert!(cmds.iter().all(|c| !c.yellowteam));
        assert_eq!(cmds.iter().map(|c| c.id).collect::<Vec<_>>(), [0, 1, 2]);
        assert_eq!((cmds[0].wheel_left, cmds[0].wheel_right), (1.0, 2.0));
        assert_eq!(cmds[1].wheel_left, 0.0, "NaN goes out as a stop");
        assert_eq!(&buf[..n], encode_packet(TeamColor::Blue, &wheels).as_slice());
        assert_eq!(out.sent(), 1);
    }
}
