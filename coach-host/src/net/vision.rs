//! FIRASim vision datagrams into coach-core raw frames, with every refusal counted.
//!
//! A [`VisionDecoder`] turns the bytes of one datagram into a [`VisionFrame`] (a
//! [`RawFrame`] in FIRASim's absolute frame, metres from the centre, plus the step counter and
//! the goal counters), or says why it skipped it: bytes that are no protobuf (garbage, truncated),
//! a message with no frame in it (another message, an empty datagram), more robots of a colour
//! than a raw frame holds, or a frame older than the last one accepted. Validation of the numbers
//! (NaN, ids out of range, positions off the field) is coach-core's
//! [`World::from_raw`](coach_core::world::World::from_raw), counted by the caller.
//!
//! The order check counts only frames the caller accepted: [`VisionDecoder::decode_into`] leaves
//! the last step alone and [`VisionDecoder::accept`] takes it once the frame passed validation, so
//! a refused frame (say NaN positions with a step seconds ahead) cannot lock out the genuine
//! frames after it. [`VisionDecoder::decode`] does both, for callers that validate nothing.
//!
//! The decoder reuses one message buffer, so after the first frames decoding allocates nothing.
//! No input makes it panic.
//!
//! ```
//! use coach_host::net::fira::{Ball, Environment, Frame};
//! use coach_host::net::vision::{Skip, VisionDecoder};
//! use prost::Message;
//! let mut decoder = VisionDecoder::new();
//! let env = Environment { step: 32, frame: Some(Frame { ball: Some(Ball::default()), ..Default::default() }), ..Default::default() };
//! assert_eq!(decoder.decode(&env.encode_to_vec()).unwrap().step, 32);
//! assert!(matches!(decoder.decode(&[0xff, 0x01]), Err(Skip::Malformed)));
//! assert!(matches!(decoder.decode(&env.encode_to_vec()), Err(Skip::Stale { .. })));
//! ```

use coach_core::world::{RawBall, RawFrame, RawRobot};
use prost::Message;

use super::fira::{Environment, Robot};

/// How far back (simulated ms) a step counter may jump and still count as a stale frame; a
/// bigger jump back is a restarted simulator, whose frames are taken.
pub const RESTART_GAP_MS: u32 = 5_000;

/// One accepted vision datagram.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VisionFrame {
    /// FIRASim's step counter: simulated milliseconds.
    pub step: u32,
    /// What vision saw, absolute frame, nothing validated.
    pub raw: RawFrame,
    /// Goals of the yellow team, as the simulator counts them.
    pub goals_yellow: u32,
    /// Goals of the blue team.
    pub goals_blue: u32,
}

/// Why a datagram was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Skip {
    /// Not a protobuf message of this shape: garbage or truncated.
    Malformed,
    /// A message with no vision frame in it: an empty datagram or another message.
    Foreign,
    /// More robots of one colour than a raw frame can hold.
    TooManyRobots,
    /// Older than (or the same step as) the last frame accepted.
    Stale {
        /// This datagram's step.
        step: u32,
        /// The last accepted step.
        last: u32,
    },
}

/// Datagrams skipped, by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SkipCounts {
    /// Garbage or truncated.
    pub malformed: u64,
    /// No frame in the message.
    pub foreign: u64,
    /// Refused by coach-core's validation (NaN, ids out of range, off the field, too many robots).
    pub invalid: u64,
    /// Older than the last frame.
    pub stale: u64,
}

impl SkipCounts {
    /// All skipped datagrams.
    pub fn total(&self) -> u64 {
        self.malformed + self.foreign + self.invalid + self.stale
    }

    /// Counts one skip.
    pub fn count(&mut self, skip: Skip) {
        match skip {
            Skip::Malformed => self.malformed += 1,
            Skip::Foreign => self.foreign += 1,
            Skip::TooManyRobots => self.invalid += 1,
            Skip::Stale { .. } => self.stale += 1,
        }
    }
}

/// Decodes vision datagrams, keeping the order of frames.
#[derive(Debug, Default)]
pub struct VisionDecoder {
    env: Environment,
    last_step: Option<u32>,
}

fn raw_robot(r: &Robot) -> RawRobot {
    RawRobot {
        id: r.robot_id,
        x: r.x as f32,
        y: r.y as f32,
        orientation: r.orientation as f32,
        vx: r.vx as f32,
        vy: r.vy as f32,
        vorientation: r.vorientation as f32,
    }
}

impl VisionDecoder {
    /// A decoder that has accepted nothing yet.
    pub fn new() -> VisionDecoder {
        VisionDecoder::default()
    }

    /// The last accepted step, if any.
    pub fn last_step(&self) -> Option<u32> {
        self.last_step
    }

    /// Decodes one datagram into `out`, refusing one older than the last accepted frame; on a
    /// skip, `out` may hold part of the datagram. It does not take the frame's step: call
    /// [`accept`](Self::accept) once the frame is validated.
    pub fn decode_into(&mut self, bytes: &[u8], out: &mut VisionFrame) -> Result<(), Skip> {
        self.env.clear();
        self.env.merge(bytes).map_err(|_| Skip::Malformed)?;
        let frame = self.env.frame.as_ref().ok_or(Skip::Foreign)?;
        let step = self.env.step;
        if let Some(last) = self.last_step
            && step <= last
            && last - step <= RESTART_GAP_MS
        {
            return Err(Skip::Stale { step, last });
        }
        out.step = step;
        out.goals_yellow = self.env.goals_yellow;
        out.goals_blue = self.env.goals_blue;
        out.raw.ball =
            frame.ball.as_ref().map(|b| RawBall { x: b.x as f32, y: b.y as f32, vx: b.vx as f32, vy: b.vy as f32 });
        out.raw.yellow.clear();
        for r in &frame.robots_yellow {
            out.raw.yellow.push(raw_robot(r)).map_err(|_| Skip::TooManyRobots)?;
        }
        out.raw.blue.clear();
        for r in &frame.robots_blue {
            out.raw.blue.push(raw_robot(r)).map_err(|_| Skip::TooManyRobots)?;
        }
        Ok(())
    }

    /// Takes `step` as the last accepted frame's: later datagrams must be newer.
    pub fn accept(&mut self, step: u32) {
        self.last_step = Some(step);
    }

    /// Decodes one datagram and accepts it.
    pub fn decode(&mut self, bytes: &[u8]) -> Result<VisionFrame, Skip> {
        let mut out = VisionFrame::default();
        self.decode_into(bytes, &mut out)?;
        self.accept(out.step);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::fira::{Ball, Frame};
    use crate::net::vssref::VssRefCommand;

    fn env(step: u32, yellow: usize) -> Environment {
        let robot = |id| Robot { robot_id: id, x: -0.3, y: 0.1, orientation: 1.0, ..Robot::default() };
        Environment {
            step,
            frame: Some(Frame {
                ball: Some(Ball { x: 0.2, y: -0.1, vx: 0.5, ..Ball::default() }),
                robots_yellow: (0..yellow as u32).map(robot).collect(),
                robots_blue: vec![robot(2)],
            }),
            goals_yellow: 2,
            ..Environment::default()
        }
    }

    #[test]
    fn a_frame_becomes_a_raw_frame_in_absolute_metres() {
        let mut d = VisionDecoder::new();
        let f = d.decode(&env(16, 3).encode_to_vec()).unwrap();
        assert_eq!((f.step, f.goals_yellow, f.raw.yellow.len(), f.raw.blue.len()), (16, 2, 3, 1));
        assert_eq!(f.raw.ball, Some(RawBall { x: 0.2, y: -0.1, vx: 0.5, vy: 0.0 }));
        assert_eq!(f.raw.blue[0].id, 2);
        assert_eq!(f.raw.yellow[1].orientation, 1.0);
    }

    #[test]
    fn every_kind_of_bad_datagram_is_skipped_with_its_reason() {
        let mut d = VisionDecoder::new();
        let good = env(100, 3).encode_to_vec();
        assert_eq!(d.decode(&[]), Err(Skip::Foreign), "empty");
        assert_eq!(d.decode(&good[..good.len() - 3]), Err(Skip::Malformed), "truncated");
        assert_eq!(d.decode(&[0x0f, 0xff, 0xff, 0x13, 0x99]), Err(Skip::Malformed), "garbage");
        let call = VssRefCommand { foul: 6, teamcolor: 1, timestamp: 3.0, ..VssRefCommand::default() };
        assert!(d.decode(&call.encode_to_vec()).is_err(), "a referee command");
        assert_eq!(d.decode(&env(100, 9).encode_to_vec()), Err(Skip::TooManyRobots));
        assert!(d.decode(&good).is_ok());
        assert_eq!(d.decode(&env(84, 3).encode_to_vec()), Err(Skip::Stale { step: 84, last: 100 }));
        assert_eq!(d.decode(&good), Err(Skip::Stale { step: 100, last: 100 }), "a duplicate");
        assert!(d.decode(&env(116, 3).encode_to_vec()).is_ok());
        assert!(d.decode(&env(60_000, 3).encode_to_vec()).is_ok());
        assert!(d.decode(&env(0, 3).encode_to_vec()).is_ok(), "a restarted simulator");
        let mut counts = SkipCounts::default();
        for s in [Skip::Malformed, Skip::Foreign, Skip::TooManyRobots, Skip::Stale { step: 0, last: 1 }] {
            counts.count(s);
        }
        assert_eq!(counts.total(), 4);
    }

    #[test]
    fn random_bytes_never_panic() {
        let mut d = VisionDecoder::new();
        let mut x = 0x1234_5678_u32;
        for len in 0..400 {
            let bytes: Vec<u8> = (0..len % 97)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 17;
                    x ^= x << 5;
                    x as u8
                })
                .collect();
            let _ = d.decode(&bytes);
        }
    }
}
