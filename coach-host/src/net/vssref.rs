//! VSSReferee's protobuf messages (proto3, `vssref_command.proto`, `vssref_placement.proto`,
//! `vssref_common.proto`), written by hand as prost structs with VSSReferee's field numbers.
//!
//! The referee multicasts a [`VssRefCommand`] for every call; each team answers a stoppage with a
//! [`VssRefPlacement`], the poses it wants its robots put at. Enumerations are carried as `i32`
//! (proto3 open enums); [`VssRefCommand::known_foul`] and friends give the typed value, `None` for a
//! number this version does not know. Decoding never panics.
//!
//! ```
//! use coach_host::net::vssref::{Color, Foul, VssRefCommand};
//! use prost::Message;
//! let call = VssRefCommand { foul: Foul::GameOn as i32, teamcolor: Color::None as i32, ..Default::default() };
//! let back = VssRefCommand::decode(call.encode_to_vec().as_slice()).unwrap();
//! assert_eq!(back.known_foul(), Some(Foul::GameOn));
//! ```

/// What the referee called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Foul {
    /// A free kick.
    FreeKick = 0,
    /// A penalty kick.
    PenaltyKick = 1,
    /// A goal kick.
    GoalKick = 2,
    /// A free ball at a quadrant's mark.
    FreeBall = 3,
    /// A kick-off from the centre.
    Kickoff = 4,
    /// Play stops; robots must stand still.
    Stop = 5,
    /// Play runs.
    GameOn = 6,
    /// Everything halts.
    Halt = 7,
}

/// A team colour, or none.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Color {
    /// The blue team.
    Blue = 0,
    /// The yellow team.
    Yellow = 1,
    /// Neither team.
    None = 2,
}

/// A quadrant of the field, 1 top-right then anticlockwise (absolute frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Quadrant {
    /// No quadrant.
    NoQuadrant = 0,
    /// x > 0, y > 0.
    Quadrant1 = 1,
    /// x < 0, y > 0.
    Quadrant2 = 2,
    /// x < 0, y < 0.
    Quadrant3 = 3,
    /// x > 0, y < 0.
    Quadrant4 = 4,
}

/// The part of the match being played.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, prost::Enumeration)]
#[repr(i32)]
pub enum Half {
    /// Not known.
    NoHalf = 0,
    /// The first half.
    FirstHalf = 1,
    /// The second half: the teams have changed sides.
    SecondHalf = 2,
    /// First half of overtime.
    OvertimeFirstHalf = 3,
    /// Second half of overtime.
    OvertimeSecondHalf = 4,
    /// Penalty shoot-outs.
    PenaltyShootouts = 5,
}

/// One referee call.
#[derive(Clone, PartialEq, prost::Message)]
pub struct VssRefCommand {
    /// The call ([`Foul`]).
    #[prost(enumeration = "Foul", tag = "1")]
    pub foul: i32,
    /// The team the call favours: the kicker of a kick ([`Color`]).
    #[prost(enumeration = "Color", tag = "2")]
    pub teamcolor: i32,
    /// Where a free ball is taken ([`Quadrant`]).
    #[prost(enumeration = "Quadrant", tag = "3")]
    pub foul_quadrant: i32,
    /// The referee's clock, seconds.
    #[prost(double, tag = "4")]
    pub timestamp: f64,
    /// The half being played ([`Half`]).
    #[prost(enumeration = "Half", tag = "5")]
    pub game_half: i32,
}

impl VssRefCommand {
    /// The call, if this version knows its number.
    pub fn known_foul(&self) -> Option<Foul> {
        Foul::try_from(self.foul).ok()
    }

    /// The favoured team's colour, if known.
    pub fn known_color(&self) -> Option<Color> {
        Color::try_from(self.teamcolor).ok()
    }

    /// The quadrant, if known.
    pub fn known_quadrant(&self) -> Option<Quadrant> {
        Quadrant::try_from(self.foul_quadrant).ok()
    }

    /// The half, if known.
    pub fn known_half(&self) -> Option<Half> {
        Half::try_from(self.game_half).ok()
    }
}

/// A robot's pose in a placement (absolute frame; orientation in degrees, as FIRASim's
/// replacement takes it).
#[derive(Clone, PartialEq, prost::Message)]
pub struct Robot {
    /// Id within the team.
    #[prost(uint32, tag = "1")]
    pub robot_id: u32,
    /// Position x, m.
    #[prost(double, tag = "2")]
    pub x: f64,
    /// Position y, m.
    #[prost(double, tag = "3")]
    pub y: f64,
    /// Heading, degrees counter-clockwise from +x.
    #[prost(double, tag = "4")]
    pub orientation: f64,
}

/// One team's robots.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Frame {
    /// The team ([`Color`]).
    #[prost(enumeration = "Color", tag = "1")]
    pub team_color: i32,
    /// Its robots.
    #[prost(message, repeated, tag = "2")]
    pub robots: Vec<Robot>,
}

/// A team's answer to a stoppage: where its robots should stand.
#[derive(Clone, PartialEq, prost::Message)]
pub struct VssRefPlacement {
    /// The team and its poses.
    #[prost(message, optional, tag = "1")]
    pub world: Option<Frame>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use prost::Message;

    #[test]
    fn a_command_has_these_bytes() {
        let call = VssRefCommand {
            foul: Foul::PenaltyKick as i32,
            teamcolor: Color::Yellow as i32,
            foul_quadrant: Quadrant::NoQuadrant as i32,
            timestamp: 2.0,
            game_half: Half::FirstHalf as i32,
        };
        // foul: field 1 varint; teamcolor: field 2 varint; the zero quadrant is not written;
        // timestamp: field 4 fixed64 (4 << 3 | 1 = 0x21); gameHalf: field 5 varint (0x28).
        let expected = [0x08, 1, 0x10, 1, 0x21, 0, 0, 0, 0, 0, 0, 0, 0x40, 0x28, 1];
        assert_eq!(call.encode_to_vec(), expected);
        let back = VssRefCommand::decode(&expected[..]).unwrap();
        assert_eq!(back, call);
        assert_eq!(
            (back.known_foul(), back.known_color(), back.known_half()),
            (Some(Foul::PenaltyKick), Some(Color::Yellow), Some(Half::FirstHalf))
        );
    }

    #[test]
    fn a_placement_has_these_bytes() {
        let placement = VssRefPlacement {
            world: Some(Frame {
                team_color: Color::Blue as i32,
                robots: vec![Robot { robot_id: 1, x: 0.25, ..Robot::default() }],
            }),
        };
        // robot: id (0x08 1), x: field 2 fixed64 (0x11); the frame: BLUE is 0 and not written,
        // robots: field 2 length-delimited (0x12); the placement: world, field 1 (0x0a).
        let robot = [0x08, 1, 0x11, 0, 0, 0, 0, 0, 0, 0xd0, 0x3f];
        let mut expected = vec![0x0a, 13, 0x12, 11];
        expected.extend(robot);
        assert_eq!(placement.encode_to_vec(), expected);
        assert_eq!(VssRefPlacement::decode(expected.as_slice()).unwrap(), placement);
    }

    #[test]
    fn unknown_enum_numbers_decode_but_are_not_typed() {
        let bytes = [0x08, 42, 0x10, 9];
        let call = VssRefCommand::decode(&bytes[..]).unwrap();
        assert_eq!((call.known_foul(), call.known_color()), (None, None));
    }
}
