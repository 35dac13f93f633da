//! A restart our referee calls: the call published, play paused for the teams' placements, then
//! both teams and the ball placed as VSSReferee would.

use std::io;

use coach_core::formation::Formation;
use coach_core::placement::Situation;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use tracing::warn;

use super::super::referee::{CallKind, Restart, RestartKind};
use super::inbound::on_field;
use super::{Pause, SimServer};
use crate::sim::judging::{self, color_index};
use crate::sim::physics::NUM_ROBOTS;
use crate::sim::referee as sim_referee;

impl SimServer {
    /// Publishes the call, stops every robot and pauses play for the placements.
    pub(super) fn call_restart(&mut self, restart: sim_referee::Restart) -> io::Result<()> {
        let kind = match restart.situation {
            Situation::KickOff => RestartKind::KickOff,
            Situation::PenaltyKick => RestartKind::PenaltyKick,
            Situation::GoalKick => RestartKind::GoalKick,
            Situation::FreeBall(q) => RestartKind::FreeBall(q),
        };
        self.wheels = [WheelSpeeds::STOP; NUM_ROBOTS];
        self.publish_call(CallKind::Restart(Restart { kind, kicker: restart.kicker }))?;
        self.pause = Some(Pause { restart, frames_left: self.settings.placement_frames, placed: [None, None] });
        Ok(())
    }

    /// Places both teams and the ball after a pause: each team where it asked, or coach-core's
    /// balanced placement; when two robots would then stand closer than VSSReferee allows, it
    /// says which in a warning and places both teams at VSSReferee's defaults, as VSSReferee does
    /// once a person accepts its halt.
    pub(super) fn place(&mut self, pause: &Pause) {
        let balanced = [Formation::BALANCED; 2];
        judging::place_for_restart(&mut self.physics, &mut self.referee, pause.restart, balanced, |_| None);
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            let asked = pause.placed.get(color_index(color)).and_then(Option::as_ref).and_then(|p| p.world.as_ref());
            for r in asked.iter().flat_map(|w| &w.robots) {
                if let (true, Some(pos)) = ((r.robot_id as usize) < ROBOTS_PER_TEAM, on_field(r.x, r.y)) {
                    let heading = if r.orientation.is_finite() { r.orientation.to_radians() as f32 } else { 0.0 };
                    self.physics.place_robot(color_index(color) * ROBOTS_PER_TEAM + r.robot_id as usize, pos, heading);
                }
            }
        }
        let positions = self.physics.robots().map(|r| r.pos);
        if let Some((a, b)) = coach_core::placement::first_collision(&positions) {
            let (robot_a, robot_b) = (judging::slot_robot(a), judging::slot_robot(b));
            let gap = match (positions.get(a), positions.get(b)) {
                (Some(pa), Some(pb)) => (pa - pb).norm(),
                _ => 0.0,
            };
            warn!(
                "placements refused: {:?} {} and {:?} {} stand {gap:.3} m apart, within VSSReferee's {:.4} m (it halts the match there); both teams go to its default placement",
                robot_a.0,
                robot_a.1,
                robot_b.0,
                robot_b.1,
                coach_core::placement::MIN_ROBOT_DISTANCE
            );
            self.result.placements_refused += 1;
            self.referee.refuse_placement(robot_a, robot_b);
            let defaults = judging::referee_defaults(&self.referee, pause.restart, balanced, self.physics.ball().pos);
            for (slot, (pos, heading)) in defaults.into_iter().enumerate() {
                self.physics.place_robot(slot, pos, heading);
            }
        }
    }
}
