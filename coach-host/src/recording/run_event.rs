//! The events a live run (`coach run --record`) writes beside its frames, one JSON object each:
//! the referee calls it obeyed, the changes of side the referee's ball placements showed, the
//! stops it sent between frames, and the frames in which the referee held play. They belong to the recording format: `coach run` writes them and
//! `coach replay --check` reads them.

use coach_core::field::Side;
use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, WireMessage};
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use serde::{Deserialize, Serialize};

/// What a live run records beyond the frames, one JSON event each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunEvent {
    /// A referee call the loop obeyed.
    Referee {
        /// The command, as VSSReferee names it: `HALT`, `STOP`, `GAME_ON`, `KICKOFF`,
        /// `PENALTY_KICK`, `GOAL_KICK`, `FREE_BALL`.
        command: String,
        /// The team that kicks, for a restart.
        kicker: Option<TeamColor>,
        /// The absolute quadrant of a free ball.
        quadrant: Option<String>,
        /// The half the referee named.
        half: Option<String>,
        /// The referee's clock, seconds.
        timestamp: f64,
        /// The loop's play state after it (`Running`, `Halted`, `Stopped`, `Placing`).
        play: String,
        /// The side we defend after it.
        side: Side,
        /// Whether it changed sides and so reset the coach.
        reset: bool,
        /// For a restart, the placement sent: (x, y, heading) of robots 0, 1, 2, team frame.
        placement: Option<[[f32; 3]; ROBOTS_PER_TEAM]>,
    },
    /// The referee's ball placement for a goal kick or a penalty showed we defend the other
    /// side: from this frame on we do, and the coach started over.
    SideShown {
        /// The side we defend from this frame on.
        side: Side,
        /// The restart whose ball showed it: `GoalKick` or `PenaltyKick`.
        situation: String,
        /// Whether we kick in it.
        we_kick: bool,
        /// The placement re-sent for the new side, if play had not resumed: (x, y, heading) of
        /// robots 0, 1, 2, team frame.
        placement: Option<[[f32; 3]; ROBOTS_PER_TEAM]>,
    },
    /// A stop command sent between frames.
    Stop {
        /// Why: `halt`, `stop`, `placing`, `vision_lost` or `exit`.
        cause: String,
        /// Its sequence number.
        seq: u16,
        /// Its radio flags.
        flags: u8,
        /// Its radio frame, 0x00 delimiter included.
        radio: Vec<u8>,
    },
    /// The referee held play in this frame: the commands sent were stops, not these.
    Held {
        /// The play state (`Halted`, `Stopped`, `Placing`).
        play: String,
        /// The coach's own wheel commands (left, right) for robots 0, 1, 2, rad/s.
        coach_wheels: [[f32; 2]; ROBOTS_PER_TEAM],
        /// The same, as `f32` bits, for a bit-exact check.
        coach_wheel_bits: [[u32; 2]; ROBOTS_PER_TEAM],
    },
}

impl RunEvent {
    /// The held event for the coach's own `wheels` in play state `play` (`Halted`, `Stopped`,
    /// `Placing`).
    pub fn held(play: &str, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> RunEvent {
        RunEvent::Held {
            play: play.to_string(),
            coach_wheels: wheels.map(|w| [w.left, w.right]),
            coach_wheel_bits: wheels.map(|w| [w.left.to_bits(), w.right.to_bits()]),
        }
    }

    /// The radio frame of a stop command: its bytes, 0x00 delimiter included.
    pub fn stop_bytes(seq: u16, flags: u8) -> Vec<u8> {
        CommandFrame::from_wheel_speeds(seq, &[WheelSpeeds::STOP; ROBOTS_PER_TEAM], flags).encode_vec().to_vec()
    }
}
