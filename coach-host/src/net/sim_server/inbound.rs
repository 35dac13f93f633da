//! The datagrams the server reads between frames: teams' wheel commands and replacements, and
//! their placements during a stoppage. A datagram that does not decode is counted, never fatal.

use std::io;

use coach_core::field::Vec2;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use prost::Message;
use tracing::debug;

use super::super::fira::{self, Packet};
use super::super::socket;
use super::super::vssref::{self, VssRefPlacement};
use super::SimServer;
use crate::sim::judging::color_index;

/// A position from a datagram, clamped onto the field; `None` when it is not finite.
pub(super) fn on_field(x: f64, y: f64) -> Option<Vec2> {
    let p = Vec2::new(x as f32, y as f32);
    (p.x.is_finite() && p.y.is_finite()).then(|| Vec2::new(p.x.clamp(-0.72, 0.72), p.y.clamp(-0.62, 0.62)))
}

impl SimServer {
    /// Applies every command datagram waiting: wheel speeds (not applied during a pause) and
    /// replacements.
    pub(super) fn read_commands(&mut self, buf: &mut [u8]) -> io::Result<()> {
        loop {
            let Some(n) = socket::recv_waiting(&self.commands, buf)? else { return Ok(()) };
            let Ok(packet) = Packet::decode(buf.get(..n).unwrap_or(&[])) else {
                self.result.bad_datagrams += 1;
                continue;
            };
            self.result.command_packets += 1;
            for c in packet.cmd.iter().flat_map(|c| &c.robot_commands) {
                let color = if c.yellowteam { TeamColor::Yellow } else { TeamColor::Blue };
                let id = c.id as usize;
                let w = WheelSpeeds { left: c.wheel_left as f32, right: c.wheel_right as f32 };
                if id < ROBOTS_PER_TEAM && w.left.is_finite() && w.right.is_finite() {
                    let slot = color_index(color) * ROBOTS_PER_TEAM + id;
                    if let Some(last) = self.last_command.get_mut(slot) {
                        *last = Some(self.frame);
                    }
                    if let (None, Some(wheels)) = (self.pause.as_ref(), self.wheels.get_mut(slot)) {
                        *wheels = w;
                    }
                }
            }
            if let Some(replace) = packet.replace {
                self.replace(&replace);
            }
        }
    }

    fn replace(&mut self, replace: &fira::Replacement) {
        if let Some(b) = &replace.ball
            && let Some(pos) = on_field(b.x, b.y)
        {
            let vel = Vec2::new(b.vx as f32, b.vy as f32);
            self.physics.place_ball(pos, if vel.iter().all(|v| v.is_finite()) { vel } else { Vec2::zeros() });
        }
        for r in &replace.robots {
            let Some(p) = &r.position else { continue };
            let color = if r.yellowteam { TeamColor::Yellow } else { TeamColor::Blue };
            if let (true, Some(pos)) = ((p.robot_id as usize) < ROBOTS_PER_TEAM, on_field(p.x, p.y)) {
                let slot = color_index(color) * ROBOTS_PER_TEAM + p.robot_id as usize;
                self.physics.place_robot(slot, pos, p.orientation.to_radians() as f32);
            }
        }
    }

    /// Keeps each team's latest placement during a pause; one outside a pause is ignored.
    pub(super) fn read_placements(&mut self, buf: &mut [u8]) -> io::Result<()> {
        loop {
            let Some(n) = socket::recv_waiting(&self.placements, buf)? else { return Ok(()) };
            let color = match VssRefPlacement::decode(buf.get(..n).unwrap_or(&[])) {
                Ok(p) => p.world.as_ref().and_then(|w| match vssref::Color::try_from(w.team_color) {
                    Ok(vssref::Color::Yellow) => Some((TeamColor::Yellow, p.clone())),
                    Ok(vssref::Color::Blue) => Some((TeamColor::Blue, p.clone())),
                    _ => None,
                }),
                Err(_) => None,
            };
            match (color, self.pause.as_mut()) {
                (Some((color, p)), Some(pause)) => {
                    self.result.placements += 1;
                    if let Some(placed) = pause.placed.get_mut(color_index(color)) {
                        *placed = Some(p);
                    }
                }
                (Some(_), None) => debug!("a placement outside a stoppage, ignored"),
                (None, _) => self.result.bad_datagrams += 1,
            }
        }
    }
}
