//! What the referee logs: every call it makes, with the match time it was made at, and why a
//! foul was called.

use coach_core::world::TeamColor;
use serde::Serialize;

use super::super::area_play::Called;

/// What the referee called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// Play starts from the centre; `kicker` kicks off.
    KickOff {
        /// The team that kicks off.
        kicker: TeamColor,
    },
    /// `scorer` scored.
    Goal {
        /// The team that scored.
        scorer: TeamColor,
    },
    /// A penalty kick against `against`.
    PenaltyKick {
        /// The team that committed the foul.
        against: TeamColor,
        /// Why.
        cause: FoulCause,
    },
    /// A goal kick for `to` (the other team's attack fault).
    GoalKick {
        /// The team that takes it.
        to: TeamColor,
        /// Why.
        cause: FoulCause,
    },
    /// A free ball at the mark of an absolute quadrant (1–4).
    FreeBall {
        /// VSSReferee's quadrant number, absolute frame.
        quadrant: u8,
    },
    /// The teams change sides.
    HalfTime,
    /// A robot found outside the walls was put back on the field.
    RobotPutBack {
        /// Its team.
        team: TeamColor,
        /// Its id.
        id: u8,
    },
    /// The teams' placements for a restart put two robots closer than VSSReferee allows; both
    /// teams were placed at the referee's defaults instead (VSSReferee halts for a person).
    PlacementRefused {
        /// The first robot's team.
        team_a: TeamColor,
        /// The first robot's id.
        id_a: u8,
        /// The second robot's team.
        team_b: TeamColor,
        /// The second robot's id.
        id_b: u8,
    },
    /// The match is over.
    FullTime,
}

/// Why a penalty kick or a goal kick was called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FoulCause {
    /// Two robots of a team crowded an area with the ball for 3 s.
    CrowdingHeld,
    /// Two robots of a team crowded an area during a play that has now ended.
    Crowding,
    /// The ball stayed stuck in a goal area with only one team near it.
    StuckBall,
}

impl From<Called> for FoulCause {
    fn from(c: Called) -> FoulCause {
        match c {
            Called::Held => FoulCause::CrowdingHeld,
            Called::PlayEnded => FoulCause::Crowding,
        }
    }
}

/// One call, with the match time it was made at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Seconds of play since kick-off of the first half.
    pub time: f32,
    /// What was called.
    pub kind: EventKind,
}
