//! Commands out: every command handed to the output takes the next sequence number, a failed
//! send is counted (and logged at powers of two), and while vision is lost the robots are kept
//! stopped.

use std::time::Instant;

use coach_core::coach::StopReason;
use coach_core::robot::WheelSpeeds;
use coach_core::world::ROBOTS_PER_TEAM;
use tracing::warn;

use super::super::frame_sink::{StopCause, StopSent};
use super::{IDLE_EVERY, Runner, STOP_REPEAT};

impl Runner {
    /// The next command's sequence number (from 0, wrapping).
    pub(super) fn take_seq(&mut self) -> u16 {
        let seq = self.next_seq;
        self.next_seq = seq.wrapping_add(1);
        seq
    }

    /// Hands `wheels` to the output; returns the command's sequence number.
    pub(super) fn send(&mut self, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> u16 {
        if let Err(e) = self.output.send(wheels) {
            self.stats.send_errors += 1;
            if self.stats.send_errors.is_power_of_two() {
                warn!(error = %e, count = self.stats.send_errors, "commands not delivered");
            }
        }
        self.take_seq()
    }

    /// Tells every sink of a stop sent outside a frame's answer.
    pub(super) fn report_stop(&mut self, stop: StopSent) {
        for sink in &mut self.sinks {
            sink.stop(&stop);
        }
    }

    /// Sends a stop now and tells the sinks why.
    pub(super) fn send_stop(&mut self, now: Instant, cause: StopCause) {
        let seq = self.send(&[WheelSpeeds::STOP; ROBOTS_PER_TEAM]);
        self.stats.stops += 1;
        self.last_stop = Some(now);
        self.report_stop(StopSent { now_us: self.now_us(now), cause, seq, flags: 0 });
    }

    /// Ticks the coach's idle path every [`IDLE_EVERY`]: once it reports vision lost the robots
    /// are stopped, with a stop repeated every [`STOP_REPEAT`].
    pub(super) fn check_idle(&mut self) {
        let now = Instant::now();
        if now.saturating_duration_since(self.last_tick) < IDLE_EVERY {
            return;
        }
        self.last_tick = now;
        let out = self.coach.idle(self.now_us(now));
        if out.stopped != Some(StopReason::VisionLost) {
            return;
        }
        if !self.vision_seen {
            // Vision has not started yet: nothing was lost, but the robots are still held.
            if self.last_stop.is_none_or(|t| now.saturating_duration_since(t) >= STOP_REPEAT) {
                self.send_stop(now, StopCause::VisionLost);
            }
            return;
        }
        if !self.vision_lost {
            self.vision_lost = true;
            self.stats.vision_losses += 1;
            warn!("no valid vision for 100 ms: the robots are stopped");
            self.send_stop(now, StopCause::VisionLost);
        } else if self.last_stop.is_none_or(|t| now.saturating_duration_since(t) >= STOP_REPEAT) {
            self.send_stop(now, StopCause::VisionLost);
        }
    }
}
