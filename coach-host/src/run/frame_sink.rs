//! What the deployment loop shows its observers ([`FrameSink`]): each frame that became commands,
//! each referee call obeyed, each stop sent outside a frame's answer and each change of side the
//! referee showed. The recorder of `coach run --record` and the viewer of `coach run --view` are
//! sinks.

use coach_core::coach::TickOutput;
use coach_core::field::Side;
use coach_core::observation::MatchInfo;
use coach_core::placement::Placement;
use coach_core::robot::WheelSpeeds;
use coach_core::side_witness::SideShown;
use coach_core::world::{ROBOTS_PER_TEAM, RawFrame, World};

use super::runner::PlayState;
use crate::net::referee::RefereeCall;

/// What one frame did, as a recorder sees it.
#[derive(Clone, Copy, Debug)]
pub struct LoopFrame<'a> {
    /// Microseconds since the loop started, when the datagram was read.
    pub now_us: u64,
    /// FIRASim's step counter.
    pub step: u32,
    /// The frame as it arrived (absolute).
    pub raw: &'a RawFrame,
    /// The validated world, team frame.
    pub world: &'a World,
    /// The match situation the coach saw.
    pub info: &'a MatchInfo,
    /// What the coach loop did.
    pub tick: &'a TickOutput,
    /// The commands actually sent (stops while the referee holds play).
    pub sent: &'a [WheelSpeeds; ROBOTS_PER_TEAM],
    /// The referee's state.
    pub play: PlayState,
    /// The side we defended in this frame.
    pub side: Side,
    /// Sequence number of the command sent for this frame.
    pub seq: u16,
}

/// Why the loop sent a stop command outside a frame's answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopCause {
    /// The referee's call put play in this state (HALT, STOP or a restart).
    Referee(PlayState),
    /// No valid vision within the timeout (sent once, then every
    /// [`STOP_REPEAT`](super::runner::STOP_REPEAT)).
    VisionLost,
    /// The loop is ending.
    Exit,
}

/// A stop command sent outside a frame's answer, as a recorder sees it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StopSent {
    /// Microseconds since the loop started.
    pub now_us: u64,
    /// Why.
    pub cause: StopCause,
    /// Its sequence number.
    pub seq: u16,
    /// Its radio flags: [`coach_core::wire::FLAG_STOP`] for the exit stops, 0 otherwise.
    pub flags: u8,
}

/// A referee call the loop obeyed, as a recorder sees it.
#[derive(Clone, Copy, Debug)]
pub struct CallApplied<'a> {
    /// Microseconds since the loop started.
    pub now_us: u64,
    /// The call.
    pub call: &'a RefereeCall,
    /// The referee's state after it.
    pub play: PlayState,
    /// The side we defend after it.
    pub side: Side,
    /// Whether it changed sides, and so reset the coach (frame stack and formation).
    pub reset: bool,
    /// The placement sent for a restart, in our team frame.
    pub placement: Option<&'a Placement>,
}

/// A change of sides the referee's ball placement showed, as a recorder sees it.
#[derive(Clone, Copy, Debug)]
pub struct SideChanged<'a> {
    /// Microseconds since the loop started.
    pub now_us: u64,
    /// What showed it; its side is the one we defend from this frame on.
    pub shown: SideShown,
    /// The restart's placement re-sent for the new side (team frame), if play had not resumed.
    pub placement: Option<&'a Placement>,
}

/// Takes each frame's data: where a recorder plugs into the loop.
pub trait FrameSink: Send {
    /// Called once for every frame that became commands, after they were sent.
    fn frame(&mut self, record: &LoopFrame<'_>);
    /// Called for every referee call obeyed, after it took effect.
    fn call(&mut self, _call: &CallApplied<'_>) {}
    /// Called for every stop command sent outside a frame's answer, after it was sent.
    fn stop(&mut self, _stop: &StopSent) {}
    /// Called when the referee's ball placement changed our side, before the frame that showed it.
    fn side_changed(&mut self, _change: &SideChanged<'_>) {}
    /// Called once when the loop ends, after the exit stops.
    fn finish(&mut self, _now_us: u64) {}
}
