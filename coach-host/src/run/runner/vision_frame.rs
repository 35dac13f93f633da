//! A vision datagram becomes commands: decoded and validated into coach-core's `World` (a ball or
//! robot missing for a few frames stood in for by coach-core's vision hold), the side
//! the referee's ball placement shows followed, the coach ticked, the commands sent at once, and
//! the frame handed to every sink.

use std::time::Instant;

use coach_core::observation::MatchInfo;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use tracing::{debug, info};

use super::super::frame_sink::LoopFrame;
use super::{PlayState, Runner};

impl Runner {
    /// The score and time left the policy sees: the referee's under a referee, else FIRASim's.
    fn match_info(&self) -> MatchInfo {
        if self.settings.referee.is_some() {
            let (goals_for, goals_against) = self.clock.score();
            return MatchInfo { goals_for, goals_against, time_left: self.clock.time_left() };
        }
        let (ours, theirs) = match self.settings.team {
            TeamColor::Yellow => (self.frame.goals_yellow, self.frame.goals_blue),
            TeamColor::Blue => (self.frame.goals_blue, self.frame.goals_yellow),
        };
        let match_ms = 2.0 * f64::from(self.settings.half_secs.max(1.0)) * 1000.0;
        let time_left = (1.0 - f64::from(self.frame.step) / match_ms).clamp(0.0, 1.0) as f32;
        let goals = |g: u32| u16::try_from(g).unwrap_or(u16::MAX);
        MatchInfo { goals_for: goals(ours), goals_against: goals(theirs), time_left }
    }

    /// One vision datagram: decoded, validated, the coach ticked, the commands sent (stops unless
    /// play runs) and the frame handed to the sinks; a datagram that is not a usable frame is
    /// counted and skipped.
    pub(super) fn on_vision(&mut self, bytes: &[u8], received: Instant) {
        if let Err(skip) = self.decoder.decode_into(bytes, &mut self.frame) {
            debug!(?skip, len = bytes.len(), "vision datagram skipped");
            self.stats.skipped.count(skip);
            return;
        }
        let now_us = self.now_us(received);
        let held = match self.hold.world(now_us, &self.frame.raw, self.settings.team, self.side) {
            Ok(held) => held,
            Err(e) => {
                debug!(error = %e, "vision frame refused");
                self.stats.skipped.invalid += 1;
                return;
            }
        };
        self.decoder.accept(self.frame.step);
        let ball = self.frame.raw.ball.map(|b| coach_core::field::Vec2::new(b.x, b.y));
        // The witness watches where the camera sees the ball; a frame without it shows nothing.
        let shown = if ball.is_some() { self.side_witness.frame(ball) } else { None };
        let world = match shown.filter(|_| self.settings.side_from_referee) {
            Some(shown) if shown.side != self.side => match self.follow_side_shown(shown, now_us) {
                Some(world) => world,
                None => return,
            },
            Some(shown) => {
                info!(side = ?shown.side, situation = ?shown.situation, "the referee's ball placement confirms our side");
                held.world
            }
            None => held.world,
        };
        self.stats.held_frames += u64::from(held.stood_in > 0);
        self.clock.on_frame(self.frame.step, ball, self.side, self.play == PlayState::Running);
        let info = self.match_info();
        let tick = self.coach.tick(now_us, Ok(&world), &info);
        self.last_tick = received;
        self.vision_seen = true;
        if self.vision_lost {
            self.vision_lost = false;
            info!("vision is back: the robots resume");
        }
        let sent = if self.play == PlayState::Running && tick.stopped.is_none() {
            tick.wheels
        } else {
            [WheelSpeeds::STOP; ROBOTS_PER_TEAM]
        };
        let seq = self.send(&sent);
        self.stats.frames += 1;
        let latency = received.elapsed();
        self.window.record(latency);
        if let Some(all) = self.latencies_ns.as_mut() {
            all.push(u32::try_from(latency.as_nanos()).unwrap_or(u32::MAX));
        }
        // The sinks' place in the loop: every frame that became commands, after sending.
        if !self.sinks.is_empty() {
            let record = LoopFrame {
                now_us,
                step: self.frame.step,
                raw: &self.frame.raw,
                world: &world,
                info: &info,
                tick: &tick,
                sent: &sent,
                play: self.play,
                side: self.side,
                seq,
            };
            for sink in &mut self.sinks {
                sink.frame(&record);
            }
        }
    }
}
