//! Recorded match play: the frames a coach sees in real simulated matches, to replay through
//! benchmarks and tests.
//!
//! [`record`] plays matches of balanced (yellow) against heavily-offensive (blue), seeds `seed`,
//! `seed + 1`, …, and keeps, before every simulator step, what each team's coach is handed: the
//! raw vision frame with the team's colour and side, the same frame validated into the team's
//! frame ([`World::from_raw`], refusals kept as the error), and its [`MatchInfo`]. The matches
//! play without vision dropout, so the frames are whole and the teams' vision hold (which
//! `coach bench tick` runs on them) has nothing to stand in for. Each match gives two tracks, yellow's view and blue's; a
//! [`RecordedPlay`] holds exactly the number of frames asked for, tracks one after another, each
//! frame stamped with a 60 Hz clock that runs on across tracks. The same configuration gives the
//! same recording.

use coach_core::coach::Coach;
use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::observation::{self, FRAME_DIM, MatchInfo, Observation, ObservationStack};
use coach_core::policy::Policy;
use coach_core::world::{RawFrame, TeamColor, World, WorldError};
use rayon::prelude::*;

use crate::sim::game::{Match, MatchConfig};
use crate::sim::referee::{Referee, RefereeConfig};
use crate::team::TeamSpec;

/// Microseconds from one frame to the next, rounded down (frames are stamped exactly at 60 Hz).
pub const FRAME_US: u64 = 16_666;

/// The teams of every recorded match, yellow then blue.
pub const TEAMS: [Formation; 2] = [Formation::BALANCED, Formation::HEAVILY_OFFENSIVE];

/// What to record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordConfig {
    /// Frames to keep, all tracks together.
    pub frames: usize,
    /// Seed of the first match; match i uses `seed + i`.
    pub seed: u64,
    /// Length of each half, seconds (a full half is 300).
    pub half_secs: f32,
}

impl RecordConfig {
    /// `frames` frames of full-length matches from seed 0.
    pub fn frames(frames: usize) -> RecordConfig {
        RecordConfig { frames, seed: 0, half_secs: 300.0 }
    }
}

/// One frame as one team's coach sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedFrame {
    /// The frame's time stamp, microseconds; it never runs backwards within a recording.
    pub now_us: u64,
    /// The vision frame as it arrived (absolute frame).
    pub raw: RawFrame,
    /// Whose view.
    pub color: TeamColor,
    /// The side that team defends.
    pub side: Side,
    /// The validated world in the team's frame, or why vision was refused.
    pub world: Result<World, WorldError>,
    /// Score and clock as the team sees them.
    pub info: MatchInfo,
    /// Whether this frame starts a track (a new match, or the other team's view of one).
    pub first_of_track: bool,
}

impl RecordedFrame {
    /// The world as [`Coach::tick`] takes it.
    pub fn world(&self) -> Result<&World, WorldError> {
        self.world.as_ref().map_err(|e| *e)
    }
}

/// Where a track of a recording came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrackInfo {
    /// Seed of the match.
    pub seed: u64,
    /// Whose view.
    pub color: TeamColor,
    /// Index of its first frame in [`RecordedPlay::frames`].
    pub start: usize,
    /// Its number of frames.
    pub len: usize,
}

/// Frames of recorded match play, track after track.
#[derive(Clone, Debug, Default)]
pub struct RecordedPlay {
    frames: Vec<RecordedFrame>,
    tracks: Vec<TrackInfo>,
}

/// Plays the matches `config` asks for, in parallel, and records them.
pub fn record(config: &RecordConfig) -> RecordedPlay {
    let referee = RefereeConfig { half_secs: config.half_secs, ..RefereeConfig::default() };
    let steps_per_match = usize::try_from(2 * Referee::new(referee).frames_per_half()).unwrap_or(usize::MAX);
    let mut recording = RecordedPlay::default();
    let mut seed = config.seed;
    while recording.frames.len() < config.frames {
        let steps_needed = (config.frames - recording.frames.len()).div_ceil(2);
        let plans: Vec<(u64, usize)> = (0..steps_needed.div_ceil(steps_per_match))
            .map(|i| (seed + i as u64, steps_per_match.min(steps_needed - i * steps_per_match)))
            .collect();
        seed += plans.len() as u64;
        let played: Vec<[View; 2]> = plans
            .par_iter()
            .map(|&(seed, steps)| play(MatchConfig { seed, referee, ..MatchConfig::default() }, steps))
            .collect();
        for ((seed, _), views) in plans.iter().zip(played) {
            for (color, view) in [TeamColor::Yellow, TeamColor::Blue].into_iter().zip(views) {
                recording.push_track(*seed, color, view, config.frames);
            }
        }
    }
    recording
}

/// What one team's coach is handed, frame by frame.
type View = Vec<(RawFrame, Side, Result<World, WorldError>, MatchInfo)>;

/// Plays `steps` frames of one match; returns what yellow's and blue's controllers were handed.
fn play(config: MatchConfig, steps: usize) -> [View; 2] {
    let [yellow, blue] = TEAMS.map(|f| TeamSpec::Fixed(f).build());
    let mut game = Match::new(config, yellow, blue);
    let mut views = [Vec::with_capacity(steps), Vec::with_capacity(steps)];
    for _ in 0..steps {
        for (color, view) in [TeamColor::Yellow, TeamColor::Blue].into_iter().zip(views.iter_mut()) {
            let side: Side = game.referee().side(color);
            let raw = game.raw_frame();
            view.push((raw.clone(), side, World::from_raw(raw, color, side), game.info(color)));
        }
        if game.finished() {
            break;
        }
        game.step();
    }
    views
}

impl RecordedPlay {
    /// Appends `view` as a track, cut so that the recording holds at most `limit` frames.
    fn push_track(&mut self, seed: u64, color: TeamColor, view: View, limit: usize) {
        let start = self.frames.len();
        let len = view.len().min(limit.saturating_sub(start));
        if len == 0 {
            return;
        }
        self.tracks.push(TrackInfo { seed, color, start, len });
        for (i, (raw, side, world, info)) in view.into_iter().take(len).enumerate() {
            let now_us = (start + i) as u64 * 1_000_000 / 60;
            self.frames.push(RecordedFrame { now_us, raw, color, side, world, info, first_of_track: i == 0 });
        }
    }

    /// Every frame, tracks one after another.
    pub fn frames(&self) -> &[RecordedFrame] {
        &self.frames
    }

    /// Where each track came from.
    pub fn tracks(&self) -> &[TrackInfo] {
        &self.tracks
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The time stamp one frame after the last, microseconds: add it to replay the recording
    /// again with a clock that keeps running forwards.
    pub fn duration_us(&self) -> u64 {
        self.frames.last().map_or(0, |f| f.now_us + FRAME_US + 1)
    }

    /// Frames the vision layer refused.
    pub fn refused(&self) -> usize {
        self.frames.iter().filter(|f| f.world.is_err()).count()
    }

    /// The stacked observation a coach would build at every `every`-th valid frame (1 for all),
    /// the stack cleared at each track start, as [`Coach::observe`] builds them.
    pub fn observations(&self, every: usize) -> Vec<Observation> {
        let every = every.max(1);
        let mut stack = ObservationStack::new([0.0; FRAME_DIM]);
        let mut out = Vec::with_capacity(self.frames.len() / every + 1);
        let mut valid = 0usize;
        for frame in &self.frames {
            if frame.first_of_track {
                stack.clear();
            }
            let Ok(world) = &frame.world else { continue };
            stack.push(observation::frame_features(
                world,
                &frame.info,
                TEAMS[usize::from(frame.color == TeamColor::Blue)],
            ));
            if valid.is_multiple_of(every)
                && let Some(obs) = observation::stacked(&stack)
            {
                out.push(obs);
            }
            valid += 1;
        }
        out
    }
}

/// Replays one recorded frame through `coach`, `offset_us` added to its time stamp: resets the
/// coach at a track start, then ticks.
pub fn replay<P: Policy>(coach: &mut Coach<P>, frame: &RecordedFrame, offset_us: u64) -> coach_core::coach::TickOutput {
    if frame.first_of_track {
        coach.reset();
    }
    coach.tick(frame.now_us + offset_us, frame.world(), &frame.info)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recordings_have_the_frames_asked_for_in_tracks() {
        let config = RecordConfig { frames: 1_001, seed: 3, half_secs: 2.0 };
        let r = record(&config);
        assert_eq!(r.len(), 1_001);
        // 2 × 2 s at 60 Hz is 240 steps a match; 501 steps are needed, so the third match plays
        // 21 and blue's view of it is cut to the last 20 frames.
        let lens: Vec<usize> = r.tracks().iter().map(|t| t.len).collect();
        assert_eq!(lens, [240, 240, 240, 240, 21, 20]);
        assert_eq!((r.tracks()[2].seed, r.tracks()[3].color), (4, TeamColor::Blue));
        assert!(r.frames().windows(2).all(|w| w[0].now_us < w[1].now_us));
        let starts: Vec<usize> =
            r.frames().iter().enumerate().filter(|(_, f)| f.first_of_track).map(|(i, _)| i).collect();
        assert_eq!(starts, r.tracks().iter().map(|t| t.start).collect::<Vec<_>>());
        assert_eq!(r.refused(), 0, "simulated vision is always valid");
        assert!(r.duration_us() > r.frames().last().unwrap().now_us);
    }

    #[test]
    fn the_same_config_gives_the_same_recording() {
        let config = RecordConfig { frames: 300, seed: 1, half_secs: 1.0 };
        assert_eq!(record(&config).frames(), record(&config).frames());
        let other = RecordConfig { seed: 2, ..config };
        assert_ne!(record(&config).frames(), record(&other).frames());
    }

    #[test]
    fn observations_are_those_of_real_play() {
        let r = record(&RecordConfig { frames: 600, seed: 0, half_secs: 5.0 });
        let all = r.observations(1);
        assert_eq!(all.len(), 600);
        assert_eq!(r.observations(7).len(), 600usize.div_ceil(7));
        assert!(all.iter().all(|o| o.iter().all(|v| v.is_finite())));
        let moving = all.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(moving > 590, "consecutive observations differ: {moving}");
    }
}
