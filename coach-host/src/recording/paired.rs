//! One match's frames with all six robots' wheel commands, for tools that drive our physics the
//! way a recorded match was driven.
//!
//! A simulated recording (`coach play --record`) holds both teams in every frame. A league match
//! is two recordings, one per `coach run` process (`tests/league/run_league_matches.sh` writes
//! `m1/yellow.rec` and `m1/blue.rec`): both received the same vision datagrams, so their frames
//! are paired in order by vision content, bit for bit. A yellow frame without a ball, or whose
//! twin is not among the next [`PAIRING_WINDOW`] blue frames, is dropped (its referee calls
//! still count); [`PairedFrame::frame`] keeps yellow's numbering, so a gap shows.
//!
//! [`PairedMatch::command_lag`] says how many frames after the vision that prompted it a command
//! acts: none in our simulator (a frame's commands drive the step that follows it); one in
//! FIRASim, which applies a command on its next step (measured on the replayed restarts of
//! `docs/league.md`).

use std::path::Path;

use anyhow::{Context, Result, bail};
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, RawFrame, RawRobot, TeamColor};

use super::format::{Clock, FrameRecord, Header};
use super::reader::Recording;
use super::run_event::RunEvent;
use crate::sim::physics::NUM_ROBOTS;

/// How many blue frames ahead a yellow frame's twin is looked for.
pub const PAIRING_WINDOW: usize = 600;

/// FIRASim's simulated time per step, seconds: it sends one frame a step, and the arrival times
/// of `coach run`'s frames jitter too much to count steps by.
pub const FIRASIM_STEP_S: f32 = 0.016;

/// One frame of a match with both teams' commands.
#[derive(Clone, Debug)]
pub struct PairedFrame {
    /// Its number in the (yellow) recording: consecutive frames differ by one.
    pub frame: u64,
    /// When it arrived or was played, seconds from the recording's start.
    pub time_s: f64,
    /// The vision frame, absolute coordinates.
    pub raw: RawFrame,
    /// The wheel commands answered to it, by physics slot.
    pub wheels: [WheelSpeeds; NUM_ROBOTS],
    /// Whether the referee called anything in this frame or in frames dropped just before it
    /// (in a league match any command, `GAME_ON`, `STOP` and `HALT` included; in our simulator
    /// any event).
    pub called: bool,
    /// Whether the ball was in play after this frame: in a league match from a `GAME_ON` to the
    /// next call; in our simulator always, since its restarts place the robots at once.
    pub in_play: bool,
    /// The last restart called before it (`KICKOFF`, `FREE_BALL`, ... or our referee's kind;
    /// `STOP`, `HALT` and `GAME_ON` are not restarts).
    pub restart: String,
}

/// A match's frames, in order, and how its simulator stepped them.
#[derive(Clone, Debug)]
pub struct PairedMatch {
    /// The frames.
    pub frames: Vec<PairedFrame>,
    /// Simulated time between two frames, seconds.
    pub step_s: f32,
    /// Frames between the vision a command answered and the step it drives.
    pub command_lag: usize,
}

impl PairedMatch {
    /// Reads one simulated recording, or the two recordings of one league match (either order).
    pub fn open(paths: &[&Path]) -> Result<PairedMatch> {
        let read = |path: &Path| -> Result<(Header, Vec<FrameRecord>)> {
            let (header, frames, _) = Recording::open(path)
                .and_then(|r| r.read_all())
                .with_context(|| format!("reading {}", path.display()))?;
            Ok((header, frames))
        };
        match paths {
            [one] => {
                let (header, frames) = read(one)?;
                PairedMatch::simulated(&header, &frames)
            }
            [a, b] => {
                let (first, first_frames) = read(a)?;
                let (second, second_frames) = read(b)?;
                let color = |h: &Header| h.teams.first().map(|t| t.color);
                if color(&first).is_none() || color(&first) == color(&second) {
                    bail!("{} and {} are not one yellow and one blue team's recording", a.display(), b.display());
                }
                let first_is_yellow = color(&first) == Some(TeamColor::Yellow);
                let (yellow, blue) =
                    if first_is_yellow { (&first_frames, &second_frames) } else { (&second_frames, &first_frames) };
                PairedMatch::league(yellow, blue)
            }
            _ => bail!("give one recording of a simulated match, or the two of a league match"),
        }
    }

    /// The frames of a simulated match's recording, which holds both teams.
    pub fn simulated(header: &Header, frames: &[FrameRecord]) -> Result<PairedMatch> {
        let Some(sim) = header.sim.as_ref().filter(|_| header.clock == Clock::Simulated) else {
            bail!(
                "{} wrote this recording, not a simulated match with both teams (a league match is its two recordings)",
                header.source
            );
        };
        if !(sim.frame_dt.is_finite() && sim.frame_dt > 0.0) {
            bail!("the recording's frame length {} s is not a positive time", sim.frame_dt);
        }
        let mut restart = String::from("KickOff");
        let mut out = Vec::with_capacity(frames.len());
        for f in frames {
            let (Some(yellow), Some(blue)) = (f.team(TeamColor::Yellow), f.team(TeamColor::Blue)) else {
                bail!("frame {} lacks a team: record a match with `coach play --record`", f.frame);
            };
            for e in &f.events {
                if let Some(kind) = serde_json::from_str::<serde_json::Value>(&e.json)
                    .ok()
                    .and_then(|v| v.get("kind").and_then(|k| k.as_str()).map(str::to_string))
                {
                    restart = kind;
                }
            }
            out.push(PairedFrame {
                frame: f.frame,
                time_s: f.time_us as f64 * 1e-6,
                raw: f.raw.clone(),
                wheels: both(yellow.wheels, blue.wheels),
                called: !f.events.is_empty(),
                in_play: true,
                restart: restart.clone(),
            });
        }
        Ok(PairedMatch { frames: out, step_s: sim.frame_dt, command_lag: 0 })
    }

    /// The frames of a league match from its yellow and its blue `coach run` recordings.
    pub fn league(yellow: &[FrameRecord], blue: &[FrameRecord]) -> Result<PairedMatch> {
        let blue_keys: Vec<Option<Vec<u32>>> = blue.iter().map(|f| vision_key(&f.raw)).collect();
        let mut next_blue = 0;
        let mut restart = String::new();
        let mut in_play = false;
        let mut called = false;
        let mut out = Vec::new();
        for f in yellow {
            for event in f.events.iter().filter_map(|e| serde_json::from_str::<RunEvent>(&e.json).ok()) {
                let RunEvent::Referee { command, .. } = event else { continue };
                called = true;
                in_play = command == "GAME_ON";
                if !matches!(command.as_str(), "GAME_ON" | "STOP" | "HALT") {
                    restart = command;
                }
            }
            let (Some(team), Some(key)) = (f.teams.first(), vision_key(&f.raw)) else { continue };
            let ahead = blue_keys.iter().enumerate().skip(next_blue).take(PAIRING_WINDOW);
            let Some((twin, _)) = ahead.into_iter().find(|(_, k)| k.as_ref() == Some(&key)) else { continue };
            let Some(b) = blue.get(twin).and_then(|f| f.teams.first()) else { continue };
            next_blue = twin + 1;
            out.push(PairedFrame {
                frame: f.frame,
                time_s: f.time_us as f64 * 1e-6,
                raw: f.raw.clone(),
                wheels: both(team.wheels, b.wheels),
                called: std::mem::take(&mut called),
                in_play,
                restart: restart.clone(),
            });
        }
        if out.is_empty() {
            bail!("no yellow frame has its twin among the blue ones: not the two sides of one match?");
        }
        Ok(PairedMatch { frames: out, step_s: FIRASIM_STEP_S, command_lag: 1 })
    }

    /// The commands that drive the step from frame `k` to frame `k + 1`, or `None` before the
    /// first command or where no frame `k + 1` follows.
    pub fn commands_after(&self, k: usize) -> Option<&[WheelSpeeds; NUM_ROBOTS]> {
        if k + 1 >= self.frames.len() {
            return None;
        }
        let answered = self.frames.get(k.checked_sub(self.command_lag)?)?;
        Some(&answered.wheels)
    }
}

/// The robots of a vision frame by physics slot (yellow 0..3, blue 3..6); ids of 3 and more are
/// left out.
pub fn robots_by_slot(raw: &RawFrame) -> impl Iterator<Item = (usize, &RawRobot)> {
    let yellow = raw.yellow.iter().map(|r| (r.id as usize, r));
    let blue = raw.blue.iter().map(|r| (ROBOTS_PER_TEAM + r.id as usize, r));
    yellow.chain(blue).filter(|(_, r)| (r.id as usize) < ROBOTS_PER_TEAM)
}

fn both(yellow: [WheelSpeeds; ROBOTS_PER_TEAM], blue: [WheelSpeeds; ROBOTS_PER_TEAM]) -> [WheelSpeeds; NUM_ROBOTS] {
    [yellow[0], yellow[1], yellow[2], blue[0], blue[1], blue[2]]
}

/// The vision content of a frame, bit for bit; `None` without a ball.
fn vision_key(raw: &RawFrame) -> Option<Vec<u32>> {
    let ball = raw.ball?;
    let mut key = vec![ball.x.to_bits(), ball.y.to_bits()];
    for r in raw.yellow.iter().chain(raw.blue.iter()) {
        key.extend([r.x.to_bits(), r.y.to_bits(), r.orientation.to_bits()]);
    }
    Some(key)
}

#[cfg(test)]
mod tests {
    use coach_core::robot::WheelSpeeds;
    use coach_core::world::{RawBall, RawFrame, RawRobot, TeamColor};

    use super::PairedMatch;
    use crate::recording::RunEvent;
    use crate::recording::format::{FrameRecord, InfoRecord, RefereeEventRecord, TeamRecord};

    fn frame(n: u64, ball_x: f32, color: TeamColor, wheel: f32, events: &[&str]) -> FrameRecord {
        let mut raw = RawFrame { ball: Some(RawBall { x: ball_x, ..RawBall::default() }), ..RawFrame::default() };
        raw.yellow.push(RawRobot { id: 0, x: -0.3, ..RawRobot::default() }).unwrap();
        let team = TeamRecord {
            color,
            side: coach_core::field::Side::Left,
            info: InfoRecord { goals_for: 0, goals_against: 0, time_left: 1.0 },
            decision: None,
            formation: coach_core::formation::Formation::BALANCED,
            wheels: [WheelSpeeds { left: wheel, right: wheel }; 3],
            seq: 0,
            radio: Vec::new(),
        };
        let command = |c: &&str| {
            let event = RunEvent::Referee {
                command: c.to_string(),
                kicker: None,
                quadrant: None,
                half: None,
                timestamp: 0.0,
                play: "Running".into(),
                side: coach_core::field::Side::Left,
                reset: false,
                placement: None,
            };
            RefereeEventRecord { time_s: 0.0, json: serde_json::to_string(&event).unwrap() }
        };
        FrameRecord {
            frame: n,
            time_us: n * 16_000,
            raw,
            events: events.iter().map(command).collect(),
            teams: vec![team],
        }
    }

    #[test]
    fn a_league_match_pairs_frames_in_order_by_vision_and_knows_when_the_ball_is_in_play() {
        let yellow = [
            frame(0, 0.0, TeamColor::Yellow, 1.0, &["KICKOFF"]),
            frame(1, 0.1, TeamColor::Yellow, 2.0, &["GAME_ON"]),
            frame(2, 0.1, TeamColor::Yellow, 3.0, &[]),
            frame(3, 0.2, TeamColor::Yellow, 4.0, &[]),
            frame(4, 0.3, TeamColor::Yellow, 5.0, &["STOP"]),
        ];
        let blue = [
            frame(7, 0.1, TeamColor::Blue, -2.0, &[]),
            frame(8, 0.1, TeamColor::Blue, -3.0, &[]),
            frame(9, 0.9, TeamColor::Blue, -9.0, &[]),
            frame(10, 0.2, TeamColor::Blue, -4.0, &[]),
            frame(11, 0.3, TeamColor::Blue, -5.0, &[]),
        ];
        let m = PairedMatch::league(&yellow, &blue).unwrap();
        let seen: Vec<(u64, f32, f32, bool, bool)> =
            m.frames.iter().map(|f| (f.frame, f.wheels[0].left, f.wheels[5].left, f.called, f.in_play)).collect();
        let expected = [
            (1, 2.0, -2.0, true, true),
            (2, 3.0, -3.0, false, true),
            (3, 4.0, -4.0, false, true),
            (4, 5.0, -5.0, true, false),
        ];
        assert_eq!(seen, expected, "a frame seen twice pairs with its own twin, in order");
        assert!(m.frames.iter().all(|f| f.restart == "KICKOFF"), "the call of a frame without its twin counts");
        assert_eq!(m.commands_after(0), None, "FIRASim applies a command on its next step");
        assert_eq!(m.commands_after(2).map(|w| w[0].left), Some(3.0));
        assert_eq!(m.commands_after(3), None, "no frame follows the last");
        assert!(PairedMatch::league(&yellow, &[]).is_err(), "no twin at all is an error");
    }
}
