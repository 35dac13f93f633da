//! The vision frame the server publishes each frame: FIRASim's `Environment`, with our referee's
//! goal counters (which FIRASim leaves 0), less the objects the simulated camera lost.

use coach_core::field;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

use super::super::fira::{self, Environment};
use super::SimServer;
use crate::sim::dropout;
use crate::sim::physics::NUM_ROBOTS;

impl SimServer {
    /// The frame as it stands now, without the objects `missing` marks (the ball, then the
    /// robots by slot).
    pub(super) fn environment(&self, missing: &[bool; dropout::OBJECTS]) -> Environment {
        let [ball_missing, robots_missing @ ..] = *missing;
        let b = self.physics.ball();
        let seen = |slot: &usize| !robots_missing.get(*slot).copied().unwrap_or(false);
        let robot = |slot: usize| {
            let r = self.physics.robot(slot).unwrap_or_default();
            fira::Robot {
                robot_id: (slot % ROBOTS_PER_TEAM) as u32,
                x: f64::from(r.pos.x),
                y: f64::from(r.pos.y),
                orientation: f64::from(field::wrap_angle(r.heading)),
                vx: f64::from(r.vel.x),
                vy: f64::from(r.vel.y),
                vorientation: f64::from(r.omega),
            }
        };
        let dt = f64::from(self.settings.referee_config.frame_dt);
        Environment {
            step: (self.frame as f64 * dt * 1000.0).round().min(f64::from(u32::MAX)) as u32,
            frame: Some(fira::Frame {
                ball: (!ball_missing).then(|| fira::Ball {
                    x: f64::from(b.pos.x),
                    y: f64::from(b.pos.y),
                    vx: f64::from(b.vel.x),
                    vy: f64::from(b.vel.y),
                    ..fira::Ball::default()
                }),
                robots_yellow: (0..ROBOTS_PER_TEAM).filter(seen).map(robot).collect(),
                robots_blue: (ROBOTS_PER_TEAM..NUM_ROBOTS).filter(seen).map(robot).collect(),
            }),
            field: Some(fira::Field {
                width: f64::from(field::FIELD_WIDTH),
                length: f64::from(field::FIELD_LENGTH),
                goal_width: f64::from(field::GOAL_WIDTH),
                goal_depth: f64::from(field::GOAL_DEPTH),
                center_radius: f64::from(field::CENTER_RADIUS),
                penalty_width: f64::from(field::GOAL_AREA_WIDTH),
                penalty_depth: f64::from(field::GOAL_AREA_DEPTH),
                penalty_point: f64::from(field::PENALTY_MARK_DISTANCE),
            }),
            goals_blue: u32::from(self.referee.goals(TeamColor::Blue)),
            goals_yellow: u32::from(self.referee.goals(TeamColor::Yellow)),
        }
    }
}
