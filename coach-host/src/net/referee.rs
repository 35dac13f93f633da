//! VSSReferee calls, as a team sees them, and the team's placement answer.
//!
//! [`RefereeCall::decode`] turns a `VSSRef_Command` datagram into what a team must do: halt,
//! stop, play, or place itself for a restart. A restart is kept in the absolute frame
//! ([`Restart`]); [`Restart::for_team`] turns it into coach-core's [`Situation`] in the team
//! frame and whether the team kicks. [`placement_message`] turns coach-core's team-frame
//! [`Placement`] into the absolute `VSSRef_Placement` VSSReferee expects (orientations in degrees,
//! as FIRASim's replacement takes them). The favoured team (`teamcolor`) of a kick is the one
//! that takes it. Decoding never panics.
//!
//! ```
//! use coach_core::field::Side;
//! use coach_core::placement::Situation;
//! use coach_core::world::TeamColor;
//! use coach_host::net::referee::{Restart, RestartKind};
//! let penalty = Restart { kind: RestartKind::PenaltyKick, kicker: Some(TeamColor::Blue) };
//! assert_eq!(penalty.for_team(TeamColor::Yellow, Side::Left), (Situation::PenaltyKick, false));
//! ```

use coach_core::field::{Quadrant, Side};
use coach_core::placement::{Placement, Situation};
use coach_core::world::TeamColor;
use prost::Message;

use super::vssref::{self, Color, Foul, Half, VssRefCommand, VssRefPlacement};

/// A restart, absolute frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestartKind {
    /// From the centre.
    KickOff,
    /// At the goal of the team that does not kick.
    PenaltyKick,
    /// From the kicker's own goal area.
    GoalKick,
    /// At the mark of an absolute quadrant.
    FreeBall(Quadrant),
}

/// A restart the referee called.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Restart {
    /// What kind.
    pub kind: RestartKind,
    /// The team that kicks; none for a free ball.
    pub kicker: Option<TeamColor>,
}

impl Restart {
    /// The situation in the frame of `team`, defending `side`, and whether it kicks.
    pub fn for_team(&self, team: TeamColor, side: Side) -> (Situation, bool) {
        let situation = match self.kind {
            RestartKind::KickOff => Situation::KickOff,
            RestartKind::PenaltyKick => Situation::PenaltyKick,
            RestartKind::GoalKick => Situation::GoalKick,
            RestartKind::FreeBall(q) => Situation::FreeBall(Quadrant::of(side.to_team(q.free_ball_mark()))),
        };
        (situation, self.kicker == Some(team))
    }
}

/// What a call asks of a team.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CallKind {
    /// Everything halts.
    Halt,
    /// Play stops (also a free kick, which VSS does not use).
    Stop,
    /// Play runs.
    GameOn,
    /// Stop and place for this restart.
    Restart(Restart),
}

/// One decoded referee call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefereeCall {
    /// What to do.
    pub kind: CallKind,
    /// The half it was called in, when the referee says.
    pub half: Option<Half>,
    /// The referee's clock, seconds.
    pub timestamp: f64,
}

/// Why a referee datagram was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CallError {
    /// Not a `VSSRef_Command`.
    #[error("not a VSSRef_Command")]
    Malformed,
    /// A foul number this version does not know.
    #[error("unknown foul {0}")]
    UnknownFoul(i32),
    /// A free ball with no quadrant.
    #[error("a free ball without a quadrant")]
    NoQuadrant,
}

fn color(c: Option<Color>) -> Option<TeamColor> {
    match c {
        Some(Color::Yellow) => Some(TeamColor::Yellow),
        Some(Color::Blue) => Some(TeamColor::Blue),
        _ => None,
    }
}

/// The colour's VSSReferee number.
pub fn color_number(team: Option<TeamColor>) -> i32 {
    match team {
        Some(TeamColor::Yellow) => Color::Yellow as i32,
        Some(TeamColor::Blue) => Color::Blue as i32,
        None => Color::None as i32,
    }
}

fn quadrant(q: Option<vssref::Quadrant>) -> Option<Quadrant> {
    match q {
        Some(vssref::Quadrant::Quadrant1) => Some(Quadrant::One),
        Some(vssref::Quadrant::Quadrant2) => Some(Quadrant::Two),
        Some(vssref::Quadrant::Quadrant3) => Some(Quadrant::Three),
        Some(vssref::Quadrant::Quadrant4) => Some(Quadrant::Four),
        _ => None,
    }
}

impl RefereeCall {
    /// Decodes one `VSSRef_Command` datagram.
    pub fn decode(bytes: &[u8]) -> Result<RefereeCall, CallError> {
        let cmd = VssRefCommand::decode(bytes).map_err(|_| CallError::Malformed)?;
        let kicker = color(cmd.known_color());
        let restart = |kind| CallKind::Restart(Restart { kind, kicker });
        let kind = match cmd.known_foul().ok_or(CallError::UnknownFoul(cmd.foul))? {
            Foul::Halt => CallKind::Halt,
            Foul::Stop | Foul::FreeKick => CallKind::Stop,
            Foul::GameOn => CallKind::GameOn,
            Foul::Kickoff => restart(RestartKind::KickOff),
            Foul::PenaltyKick => restart(RestartKind::PenaltyKick),
            Foul::GoalKick => restart(RestartKind::GoalKick),
            Foul::FreeBall => CallKind::Restart(Restart {
                kind: RestartKind::FreeBall(quadrant(cmd.known_quadrant()).ok_or(CallError::NoQuadrant)?),
                kicker: None,
            }),
        };
        // "No half" (0, proto3's absent value) and a value outside the enum both say nothing
        // about the half, so both are `None`, which `to_message` writes back as 0.
        let half = cmd.known_half().filter(|h| *h != Half::NoHalf);
        Ok(RefereeCall { kind, half, timestamp: cmd.timestamp })
    }

    /// The `VSSRef_Command` of this call.
    pub fn to_message(&self) -> VssRefCommand {
        let (foul, kicker, q) = match self.kind {
            CallKind::Halt => (Foul::Halt, None, None),
            CallKind::Stop => (Foul::Stop, None, None),
            CallKind::GameOn => (Foul::GameOn, None, None),
            CallKind::Restart(r) => {
                let (foul, q) = match r.kind {
                    RestartKind::KickOff => (Foul::Kickoff, None),
                    RestartKind::PenaltyKick => (Foul::PenaltyKick, None),
                    RestartKind::GoalKick => (Foul::GoalKick, None),
                    RestartKind::FreeBall(q) => (Foul::FreeBall, Some(q)),
                };
                (foul, r.kicker, q)
            }
        };
        VssRefCommand {
            foul: foul as i32,
            teamcolor: color_number(kicker),
            foul_quadrant: q.map_or(0, |q| i32::from(q.number())),
            timestamp: self.timestamp,
            game_half: self.half.map_or(0, |h| h as i32),
        }
    }
}

/// Whether `half` is one in which the teams play on the sides they did not start on.
pub fn sides_swapped(half: Half) -> Option<bool> {
    match half {
        Half::FirstHalf | Half::OvertimeFirstHalf => Some(false),
        Half::SecondHalf | Half::OvertimeSecondHalf => Some(true),
        Half::NoHalf | Half::PenaltyShootouts => None,
    }
}

/// The absolute `VSSRef_Placement` of `team`, defending `side`, for coach-core's team-frame
/// `placement`.
pub fn placement_message(team: TeamColor, side: Side, placement: &Placement) -> VssRefPlacement {
    let robots = placement
        .robots
        .iter()
        .enumerate()
        .map(|(id, pose)| {
            let pos = side.to_absolute(pose.pos);
            let heading = match side {
                Side::Left => pose.heading,
                Side::Right => pose.heading + core::f32::consts::PI,
            };
            vssref::Robot {
                robot_id: id as u32,
                x: f64::from(pos.x),
                y: f64::from(pos.y),
                orientation: f64::from(coach_core::field::wrap_angle(heading)).to_degrees(),
            }
        })
        .collect();
    VssRefPlacement { world: Some(vssref::Frame { team_color: color_number(Some(team)), robots }) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coach_core::formation::Formation;
    use coach_core::placement::place;

    #[test]
    fn calls_round_trip_through_their_messages() {
        let calls = [
            CallKind::Halt,
            CallKind::Stop,
            CallKind::GameOn,
            CallKind::Restart(Restart { kind: RestartKind::KickOff, kicker: Some(TeamColor::Blue) }),
            CallKind::Restart(Restart { kind: RestartKind::PenaltyKick, kicker: Some(TeamColor::Yellow) }),
            CallKind::Restart(Restart { kind: RestartKind::GoalKick, kicker: Some(TeamColor::Yellow) }),
            CallKind::Restart(Restart { kind: RestartKind::FreeBall(Quadrant::Three), kicker: None }),
        ];
        for kind in calls {
            let call = RefereeCall { kind, half: Some(Half::SecondHalf), timestamp: 12.5 };
            assert_eq!(RefereeCall::decode(&call.to_message().encode_to_vec()), Ok(call));
        }
    }

    #[test]
    fn bad_calls_are_refused() {
        assert_eq!(RefereeCall::decode(&[0x08]), Err(CallError::Malformed));
        assert_eq!(RefereeCall::decode(&[0x08, 40]), Err(CallError::UnknownFoul(40)));
        assert_eq!(RefereeCall::decode(&[0x08, 3]), Err(CallError::NoQuadrant));
    }

    #[test]
    fn a_free_ball_quadrant_is_turned_into_the_team_frame() {
        let r = Restart { kind: RestartKind::FreeBall(Quadrant::One), kicker: None };
        assert_eq!(r.for_team(TeamColor::Blue, Side::Left), (Situation::FreeBall(Quadrant::One), false));
        assert_eq!(r.for_team(TeamColor::Blue, Side::Right), (Situation::FreeBall(Quadrant::Three), false));
    }

    #[test]
    fn a_placement_is_sent_in_the_absolute_frame() {
        let p = place(Situation::KickOff, true, Formation::BALANCED);
        let msg = placement_message(TeamColor::Blue, Side::Right, &p);
        let frame = msg.world.unwrap();
        assert_eq!(frame.team_color, Color::Blue as i32);
        assert_eq!(frame.robots.len(), 3);
        for (r, pose) in frame.robots.iter().zip(p.robots) {
            assert_eq!((r.x as f32, r.y as f32), (-pose.pos.x, -pose.pos.y));
            let expected = coach_core::field::wrap_angle(pose.heading + std::f32::consts::PI).to_degrees();
            let diff = (r.orientation as f32 - expected + 540.0).rem_euclid(360.0) - 180.0;
            assert!(diff.abs() < 1e-3, "turned by π, in degrees: {} for {}", r.orientation, pose.heading);
        }
    }
}
