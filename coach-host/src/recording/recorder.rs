//! Recording a simulated match: `coach play --record FILE`.
//!
//! [`MatchRecorder`] turns each [`FrameView`] of a match into a [`FrameRecord`] and appends it;
//! [`team_record`] is the one place where a team's answer becomes a record (radio bytes
//! included), used by the recorder and by the replay check alike, so both encode identically.

use std::io::Write;
use std::path::{Path, PathBuf};

use coach_core::field::Side;
use coach_core::observation::MatchInfo;
use coach_core::robot::WheelSpeeds;
use coach_core::wire::{CommandFrame, WireMessage};
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

use super::RecordingError;
use super::format::{
    Clock, DecisionRecord, FrameRecord, Header, ModelFingerprint, RefereeEventRecord, SimSetup, TeamHeader, TeamRecord,
};
use super::writer::RecordingWriter;
use crate::sim::game::{FrameView, Match, MatchConfig, MatchResult};
use crate::team::{TeamOutput, TeamSpec};

/// The radio bytes a team emits for one tick: its wheel commands as one command frame.
pub fn radio_bytes(seq: u16, wheels: &[WheelSpeeds; ROBOTS_PER_TEAM]) -> Vec<u8> {
    CommandFrame::from_wheel_speeds(seq, wheels, 0).encode_vec().to_vec()
}

/// One team's answer for one frame, as recorded, with the radio bytes for sequence number `seq`.
pub fn team_record(color: TeamColor, side: Side, info: MatchInfo, out: &TeamOutput, seq: u16) -> TeamRecord {
    TeamRecord {
        color,
        side,
        info: info.into(),
        decision: out.decision.as_ref().map(DecisionRecord::from),
        formation: out.formation,
        wheels: out.wheels,
        seq,
        radio: radio_bytes(seq, &out.wheels),
    }
}

pub use crate::sim::game::frame_time_us;

/// The header of a recording of the match `config` between `yellow` and `blue`; reads the
/// model files of learned teams to fingerprint them. Refuses a match whose vision hold is not
/// coach-core's, which a replay could not rebuild.
pub fn match_header(config: &MatchConfig, yellow: &TeamSpec, blue: &TeamSpec) -> Result<Header, RecordingError> {
    if config.vision_hold_us != coach_core::vision_hold::HOLD_US {
        return Err(RecordingError::UnreplayableHold { hold_us: config.vision_hold_us });
    }
    let team = |color, spec: &TeamSpec| -> Result<TeamHeader, RecordingError> {
        let model = ModelFingerprint::of_team(spec)?;
        let [yellow_lead, blue_lead] = config.vision_lead_us;
        let vision_lead_us = if color == TeamColor::Blue { blue_lead } else { yellow_lead };
        Ok(TeamHeader { color, spec: spec.to_string(), coached: true, model, vision_lead_us })
    };
    let sim = SimSetup {
        seed: config.seed,
        half_secs: config.referee.half_secs,
        frame_dt: config.referee.frame_dt,
        config_text: format!("{config:?}"),
    };
    let teams = vec![team(TeamColor::Yellow, yellow)?, team(TeamColor::Blue, blue)?];
    Ok(Header::new("coach play", Clock::Simulated, Some(sim), teams))
}

/// Appends every frame of a simulated match to a recording.
#[derive(Debug)]
pub struct MatchRecorder<W: Write> {
    writer: RecordingWriter<W>,
    frame_dt: f32,
    seq: [u16; 2],
    error: Option<RecordingError>,
}

impl<W: Write> MatchRecorder<W> {
    /// A recorder writing to `writer`, for frames `frame_dt` seconds long.
    pub fn new(writer: RecordingWriter<W>, frame_dt: f32) -> MatchRecorder<W> {
        MatchRecorder { writer, frame_dt, seq: [0; 2], error: None }
    }

    /// The record of one frame (advances the radio sequence numbers).
    pub fn frame_record(&mut self, view: &FrameView<'_>) -> FrameRecord {
        let teams = view
            .teams
            .iter()
            .zip(self.seq.iter_mut())
            .map(|(t, seq)| {
                let record = team_record(t.color, t.side, t.info, &t.output, *seq);
                *seq = seq.wrapping_add(1);
                record
            })
            .collect();
        let events = view
            .events
            .iter()
            .map(|e| RefereeEventRecord {
                time_s: e.time,
                json: serde_json::to_string(&e.kind).unwrap_or_else(|_| "{}".to_string()),
            })
            .collect();
        FrameRecord {
            frame: view.frame,
            time_us: frame_time_us(view.frame, self.frame_dt),
            raw: view.raw.clone(),
            events,
            teams,
        }
    }

    /// Records one frame; after a write error, records nothing more (see [`MatchRecorder::finish`]).
    pub fn observe(&mut self, view: &FrameView<'_>) {
        if self.error.is_some() {
            return;
        }
        let record = self.frame_record(view);
        if let Err(e) = self.writer.write_frame(&record) {
            self.error = Some(e);
        }
    }

    /// The writer, or the first error met while writing.
    pub fn finish(self) -> Result<RecordingWriter<W>, RecordingError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.writer),
        }
    }
}

/// What a recorded match wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedMatch {
    /// The match.
    pub result: MatchResult,
    /// Where the recording is.
    pub path: PathBuf,
    /// Frames recorded.
    pub frames: u64,
    /// Bytes written.
    pub bytes: u64,
}

/// Plays one whole match and records it to `path`.
pub fn play_recorded(
    path: &Path,
    config: MatchConfig,
    yellow: &TeamSpec,
    blue: &TeamSpec,
) -> Result<RecordedMatch, RecordingError> {
    let header = match_header(&config, yellow, blue)?;
    let writer = RecordingWriter::create(path, &header)?;
    let mut recorder = MatchRecorder::new(writer, config.referee.frame_dt);
    let mut game = Match::new(config, yellow.build(), blue.build());
    while !game.finished() {
        game.step_observed(|view| recorder.observe(view));
    }
    let writer = recorder.finish()?;
    Ok(RecordedMatch {
        result: game.result(),
        path: path.to_path_buf(),
        frames: writer.frames(),
        bytes: writer.bytes(),
    })
}

/// Where match `index` of `count` is recorded: `path` itself for a single match, otherwise
/// `path` with `-SEED` before its extension (`game.rec` → `game-7.rec`).
pub fn match_path(path: &Path, count: u32, seed: u64) -> PathBuf {
    if count <= 1 {
        return path.to_path_buf();
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match path.extension() {
        Some(ext) => format!("{stem}-{seed}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{seed}"),
    };
    path.with_file_name(name)
}
