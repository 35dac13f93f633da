//! How the loop obeys the referee: its calls (HALT, STOP, GAME_ON, restarts and their
//! placements, the change of half) and the side its ball placements show.

use std::time::Instant;

use coach_core::placement::{self, Placement, Situation};
use coach_core::side_witness::SideShown;
use coach_core::world::World;
use prost::Message;
use tracing::{debug, info, warn};

use super::{PlayState, RunError, Runner};
use crate::net::referee::{self, CallKind, RefereeCall};
use crate::net::socket;
use crate::run::frame_sink::{CallApplied, SideChanged, StopCause};

impl Runner {
    /// The referee's ball placement showed we defend the other side: take it, start the coach
    /// over, re-send the restart's placement if play has not resumed, and return the frame's world
    /// on the new side (`None` if it does not validate there).
    pub(super) fn follow_side_shown(&mut self, shown: SideShown, now_us: u64) -> Option<World> {
        warn!(side = ?shown.side, situation = ?shown.situation, "the referee's ball placement shows we defend the other side: changing sides");
        self.side = shown.side;
        self.coach.reset();
        self.stats.side_changes += 1;
        let placement = (self.play != PlayState::Running).then(|| self.send_placement(shown.situation, shown.we_kick));
        let change = SideChanged { now_us, shown, placement: placement.as_ref() };
        for sink in &mut self.sinks {
            sink.side_changed(&change);
        }
        match self.hold.world(now_us, &self.frame.raw, self.settings.team, self.side) {
            Ok(held) => Some(held.world),
            Err(e) => {
                debug!(error = %e, "vision frame refused on the side shown");
                self.stats.skipped.invalid += 1;
                None
            }
        }
    }

    /// Sends our placement for a restart on the side we defend now; returns it (team frame).
    pub(super) fn send_placement(&mut self, situation: Situation, kicking: bool) -> Placement {
        let placed = placement::place(situation, kicking, self.coach.formation());
        let message = referee::placement_message(self.settings.team, self.side, &placed);
        if let Some(tx) = self.placement_tx.as_ref() {
            match tx.send_to(&message.encode_to_vec(), self.settings.placements) {
                Ok(_) => self.stats.placements += 1,
                Err(e) => warn!(error = %e, "placement not sent"),
            }
        }
        info!(?situation, kicking, side = ?self.side, "restart: placement sent");
        placed
    }

    pub(super) fn poll_referee(&mut self, buf: &mut [u8]) -> Result<(), RunError> {
        loop {
            let Some(rx) = self.referee.as_ref() else { return Ok(()) };
            let n = match socket::recv_waiting(rx, buf) {
                Ok(Some(n)) => n,
                Ok(None) => return Ok(()),
                Err(cause) => return Err(RunError::Read { what: "referee", cause }),
            };
            match RefereeCall::decode(buf.get(..n).unwrap_or(&[])) {
                Ok(call) => self.on_call(&call),
                Err(e) => {
                    self.stats.referee_skipped += 1;
                    debug!(error = %e, "referee datagram skipped");
                }
            }
        }
    }

    pub(super) fn on_call(&mut self, call: &RefereeCall) {
        self.stats.referee_calls += 1;
        let half = call.half.map(|h| h as u8);
        match call.kind {
            CallKind::Restart(r) if r.kind == referee::RestartKind::KickOff => {
                self.clock.on_kickoff(r.kicker, half, call.timestamp);
            }
            _ => self.clock.on_other_call(half, call.timestamp),
        }
        let mut reset = false;
        if let Some(swapped) = call.half.and_then(referee::sides_swapped).filter(|_| self.settings.swap_at_half) {
            // Only a change of half moves us, so a side the ball placements showed is kept.
            if swapped != self.half_swapped {
                self.half_swapped = swapped;
                self.side = self.side.other();
                info!(side = ?self.side, half = ?call.half, "the teams changed sides");
                self.coach.reset();
                reset = true;
            }
        }
        let before = self.play;
        let mut placement = None;
        self.play = match call.kind {
            CallKind::Halt => {
                self.side_witness.close();
                PlayState::Halted
            }
            CallKind::Stop => PlayState::Stopped,
            CallKind::GameOn => {
                self.side_witness.game_on();
                PlayState::Running
            }
            CallKind::Restart(restart) => {
                let (situation, kicking) = restart.for_team(self.settings.team, self.side);
                self.side_witness.restart(situation, kicking);
                placement = Some(self.send_placement(situation, kicking));
                PlayState::Placing
            }
        };
        if before != self.play {
            info!(play = ?self.play, "referee");
        }
        let now = Instant::now();
        let now_us = self.now_us(now);
        if !self.sinks.is_empty() {
            let applied =
                CallApplied { now_us, call, play: self.play, side: self.side, reset, placement: placement.as_ref() };
            for sink in &mut self.sinks {
                sink.call(&applied);
            }
        }
        if self.play != PlayState::Running {
            self.send_stop(now, StopCause::Referee(self.play));
        }
    }
}
