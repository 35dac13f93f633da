//! FIRASim's protobuf messages (proto3, package `fira_message` and `fira_message.sim_to_ref`),
//! written by hand as prost structs with the field numbers of FIRASim's `msg/*.proto`.
//!
//! Vision arrives as one [`Environment`] a simulation step; commands and replacements go to the
//! simulator as a [`Packet`]. Units are FIRASim's: metres from the centre of the field, radians for
//! vision headings, rad/s for wheel speeds, **degrees** for replacement headings. Decoding never
//! panics: a datagram that is not one of these messages is a [`prost::DecodeError`].
//!
//! ```
//! use coach_host::net::fira::{Command, Commands, Packet};
//! use prost::Message;
//! let cmd = Command { id: 1, yellowteam: true, wheel_left: 3.0, wheel_right: 3.0 };
//! let packet = Packet { cmd: Some(Commands { robot_commands: vec![cmd] }), replace: None };
//! assert_eq!(Packet::decode(packet.encode_to_vec().as_slice()).unwrap(), packet);
//! ```

/// The ball as vision reports it.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Ball {
    /// Position x, m.
    #[prost(double, tag = "1")]
    pub x: f64,
    /// Position y, m.
    #[prost(double, tag = "2")]
    pub y: f64,
    /// Height, m.
    #[prost(double, tag = "3")]
    pub z: f64,
    /// Velocity x, m/s.
    #[prost(double, tag = "4")]
    pub vx: f64,
    /// Velocity y, m/s.
    #[prost(double, tag = "5")]
    pub vy: f64,
    /// Velocity z, m/s.
    #[prost(double, tag = "6")]
    pub vz: f64,
}

/// One robot as vision reports it (or where a replacement puts it).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Robot {
    /// Id within its team, 0..3 in Division B.
    #[prost(uint32, tag = "1")]
    pub robot_id: u32,
    /// Position x, m.
    #[prost(double, tag = "2")]
    pub x: f64,
    /// Position y, m.
    #[prost(double, tag = "3")]
    pub y: f64,
    /// Heading: radians in vision, degrees in a replacement.
    #[prost(double, tag = "4")]
    pub orientation: f64,
    /// Velocity x, m/s.
    #[prost(double, tag = "5")]
    pub vx: f64,
    /// Velocity y, m/s.
    #[prost(double, tag = "6")]
    pub vy: f64,
    /// Turn rate, rad/s.
    #[prost(double, tag = "7")]
    pub vorientation: f64,
}

/// The field's dimensions, m.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Field {
    /// Width (y extent).
    #[prost(double, tag = "1")]
    pub width: f64,
    /// Length (x extent).
    #[prost(double, tag = "2")]
    pub length: f64,
    /// Goal mouth width.
    #[prost(double, tag = "3")]
    pub goal_width: f64,
    /// Goal depth.
    #[prost(double, tag = "4")]
    pub goal_depth: f64,
    /// Centre circle radius.
    #[prost(double, tag = "5")]
    pub center_radius: f64,
    /// Goal area width.
    #[prost(double, tag = "6")]
    pub penalty_width: f64,
    /// Goal area depth.
    #[prost(double, tag = "7")]
    pub penalty_depth: f64,
    /// Penalty mark distance from the goal line.
    #[prost(double, tag = "8")]
    pub penalty_point: f64,
}

/// Everything vision saw in one step.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Frame {
    /// The ball.
    #[prost(message, optional, tag = "1")]
    pub ball: Option<Ball>,
    /// Yellow robots.
    #[prost(message, repeated, tag = "2")]
    pub robots_yellow: Vec<Robot>,
    /// Blue robots.
    #[prost(message, repeated, tag = "3")]
    pub robots_blue: Vec<Robot>,
}

/// One simulation step, as FIRASim multicasts it.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Environment {
    /// Simulated milliseconds since the simulator started.
    #[prost(uint32, tag = "1")]
    pub step: u32,
    /// What vision saw.
    #[prost(message, optional, tag = "2")]
    pub frame: Option<Frame>,
    /// The field's dimensions.
    #[prost(message, optional, tag = "3")]
    pub field: Option<Field>,
    /// Goals of the blue team (FIRASim leaves it 0; our sim-server fills it).
    #[prost(uint32, tag = "4")]
    pub goals_blue: u32,
    /// Goals of the yellow team.
    #[prost(uint32, tag = "5")]
    pub goals_yellow: u32,
}

/// Wheel speeds for one robot.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Command {
    /// Robot id within its team.
    #[prost(uint32, tag = "1")]
    pub id: u32,
    /// Whether the robot is yellow.
    #[prost(bool, tag = "2")]
    pub yellowteam: bool,
    /// Left wheel, rad/s.
    #[prost(double, tag = "6")]
    pub wheel_left: f64,
    /// Right wheel, rad/s.
    #[prost(double, tag = "7")]
    pub wheel_right: f64,
}

/// Wheel speeds for several robots.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Commands {
    /// One command a robot.
    #[prost(message, repeated, tag = "1")]
    pub robot_commands: Vec<Command>,
}

/// Where to put one robot.
#[derive(Clone, PartialEq, prost::Message)]
pub struct RobotReplacement {
    /// The pose (orientation in degrees).
    #[prost(message, optional, tag = "1")]
    pub position: Option<Robot>,
    /// Whether the robot is yellow.
    #[prost(bool, tag = "5")]
    pub yellowteam: bool,
    /// Must be true, or FIRASim switches the robot off.
    #[prost(bool, tag = "6")]
    pub turnon: bool,
}

/// Where to put the ball.
#[derive(Clone, PartialEq, prost::Message)]
pub struct BallReplacement {
    /// Position x, m.
    #[prost(double, tag = "1")]
    pub x: f64,
    /// Position y, m.
    #[prost(double, tag = "2")]
    pub y: f64,
    /// Velocity x, m/s.
    #[prost(double, tag = "3")]
    pub vx: f64,
    /// Velocity y, m/s.
    #[prost(double, tag = "4")]
    pub vy: f64,
}

/// Moves the ball and robots.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Replacement {
    /// The ball, if it moves.
    #[prost(message, optional, tag = "1")]
    pub ball: Option<BallReplacement>,
    /// Robots that move.
    #[prost(message, repeated, tag = "2")]
    pub robots: Vec<RobotReplacement>,
}

/// What a client sends the simulator.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Packet {
    /// Wheel commands.
    #[prost(message, optional, tag = "1")]
    pub cmd: Option<Commands>,
    /// Replacements.
    #[prost(message, optional, tag = "2")]
    pub replace: Option<Replacement>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    /// A double's little-endian bytes, after its key byte.
    fn double(key: u8, v: f64) -> Vec<u8> {
        let mut b = vec![key];
        b.extend_from_slice(&v.to_le_bytes());
        b
    }

    #[test]
    fn a_packet_of_one_command_has_these_bytes() {
        let command = Command { id: 2, yellowteam: true, wheel_left: 1.5, wheel_right: -2.0 };
        // id: field 1 varint (0x08); yellowteam: field 2 varint (0x10); wheel_left: field 6
        // fixed64 (6 << 3 | 1 = 0x31); wheel_right: field 7 fixed64 (0x39).
        let mut cmd = vec![0x08, 0x02, 0x10, 0x01];
        cmd.extend([0x31, 0, 0, 0, 0, 0, 0, 0xf8, 0x3f]);
        cmd.extend([0x39, 0, 0, 0, 0, 0, 0, 0x00, 0xc0]);
        assert_eq!(command.encode_to_vec(), cmd);
        let commands = Commands { robot_commands: vec![command] };
        let mut expected = vec![0x0a, 24, 0x0a, 22];
        expected.extend(&cmd);
        let packet = Packet { cmd: Some(commands), replace: None };
        assert_eq!(packet.encode_to_vec(), expected);
        assert_eq!(Packet::decode(expected.as_slice()).unwrap(), packet);
    }

    #[test]
    fn an_environment_has_these_bytes() {
        let env = Environment {
            step: 16,
            frame: Some(Frame {
                ball: Some(Ball { x: 0.5, ..Ball::default() }),
                robots_yellow: vec![Robot { robot_id: 1, y: -0.25, ..Robot::default() }],
                robots_blue: vec![],
            }),
            field: None,
            goals_blue: 0,
            goals_yellow: 3,
        };
        let ball = double(0x09, 0.5);
        let mut robot = vec![0x08, 0x01];
        robot.extend(double(0x19, -0.25)); // y: field 3 fixed64
        let mut frame = vec![0x0a, ball.len() as u8];
        frame.extend(&ball);
        frame.extend([0x12, robot.len() as u8]);
        frame.extend(&robot);
        let mut expected = vec![0x08, 16, 0x12, frame.len() as u8];
        expected.extend(&frame);
        expected.extend([0x28, 3]); // goals_yellow: field 5 varint
        assert_eq!(env.encode_to_vec(), expected);
        assert_eq!(Environment::decode(expected.as_slice()).unwrap(), env);
    }

    #[test]
    fn a_replacement_has_these_bytes() {
        let replace = Replacement {
            ball: Some(BallReplacement { x: 0.25, ..BallReplacement::default() }),
            robots: vec![RobotReplacement { position: None, yellowteam: false, turnon: true }],
        };
        let mut expected = vec![0x0a, 9];
        expected.extend(double(0x09, 0.25));
        expected.extend([0x12, 2, 0x30, 0x01]); // turnon: field 6 varint
        assert_eq!(replace.encode_to_vec(), expected);
        assert_eq!(Replacement::decode(expected.as_slice()).unwrap(), replace);
    }

    #[test]
    fn bytes_that_are_not_a_message_are_an_error() {
        assert!(Environment::decode(&[0x12, 0x40, 0x00][..]).is_err(), "truncated");
        assert!(Environment::decode(&[0x0a, 0x01][..]).is_err(), "step with the wrong wire type");
        assert_eq!(Environment::decode(&[][..]).unwrap(), Environment::default());
    }
}
