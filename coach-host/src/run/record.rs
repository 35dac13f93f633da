//! `coach run --record FILE`: the live loop's frames, referee calls and commands as a recording,
//! in the same format as `coach play --record` ([`crate::recording`]), checked the same way by
//! `coach replay FILE --check`.
//!
//! [`RunRecorder`] is the loop's [`FrameSink`]. The header has [`Clock::Wall`], source
//! [`RUN_SOURCE`] and our team as its one coached team (colour, spec, model fingerprint). Each
//! frame that became commands is one record, flushed at once: its number (from 0), the time in
//! microseconds since the loop started, the vision frame as received (already validated into the
//! world the coach saw), and our team's [`TeamRecord`](crate::recording::TeamRecord): the match info, the decision, the
//! formation, the wheel commands sent, and the radio frame of that command with its sequence
//! number. With the serial radio and a [`SentLog`] ([`RunRecorder::set_sent_log`]) these are the
//! number the link gave the frame and the frame's bytes as handed to the link (which writes them
//! after a 0x00 delimiter); otherwise (FIRASim output) they are the loop's count and the frame
//! that would have been sent.
//!
//! What the loop does that a replayed coach would not see is in the frame's events, as JSON text
//! ([`RunEvent`], tagged by `"kind"`), on the first frame after it happened:
//!
//! - `referee`: a call obeyed (HALT, STOP, GAME_ON, a restart with the placement sent), and
//!   whether it changed sides, which resets the coach: the check resets its coach there too;
//! - `side_shown`: the referee's ball placement changed our side in this frame, which resets
//!   the coach before it answers the frame: the check resets there too;
//! - `stop`: a stop command sent between frames (a referee call, vision lost, the exit), with its
//!   sequence number and radio bytes: the check rebuilds those bytes and numbers on after them;
//! - `held`: the referee held play in this frame, so the commands sent were stops; the record
//!   keeps the coach's own commands, and the check compares both.
//!
//! The exit stops come after the last frame: a run that ends normally adds one last record with
//! no team, the last vision frame again, and those stops as events. A killed run has no such
//! record, and loses at most the frame being written.

use std::fs::File;
use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};

use coach_core::world::{RawFrame, TeamColor};
use tracing::warn;

use super::frame_sink::{CallApplied, FrameSink, LoopFrame, SideChanged, StopCause, StopSent};
use super::radio_output::{SentFrame, SentLog};
use super::runner::PlayState;
use crate::net::referee::{CallKind, RestartKind};
use crate::recording::{
    Clock, FrameRecord, Header, ModelFingerprint, RecordingError, RecordingWriter, RefereeEventRecord, TeamHeader,
    team_record,
};
use crate::team::{TeamOutput, TeamSpec};

/// The header's source of a `coach run` recording.
pub const RUN_SOURCE: &str = "coach run";

pub use crate::recording::RunEvent;

fn cause_name(cause: StopCause) -> &'static str {
    match cause {
        StopCause::Referee(PlayState::Halted) => "halt",
        StopCause::Referee(PlayState::Stopped) => "stop",
        StopCause::Referee(PlayState::Placing) => "placing",
        StopCause::Referee(PlayState::Running) => "running",
        StopCause::VisionLost => "vision_lost",
        StopCause::Exit => "exit",
    }
}

fn call_event(applied: &CallApplied<'_>) -> RunEvent {
    let (command, kicker, quadrant) = match applied.call.kind {
        CallKind::Halt => ("HALT", None, None),
        CallKind::Stop => ("STOP", None, None),
        CallKind::GameOn => ("GAME_ON", None, None),
        CallKind::Restart(r) => match r.kind {
            RestartKind::KickOff => ("KICKOFF", r.kicker, None),
            RestartKind::PenaltyKick => ("PENALTY_KICK", r.kicker, None),
            RestartKind::GoalKick => ("GOAL_KICK", r.kicker, None),
            RestartKind::FreeBall(q) => ("FREE_BALL", r.kicker, Some(format!("{q:?}"))),
        },
    };
    RunEvent::Referee {
        command: command.to_string(),
        kicker,
        quadrant,
        half: applied.call.half.map(|h| format!("{h:?}")),
        timestamp: applied.call.timestamp,
        play: format!("{:?}", applied.play),
        side: applied.side,
        reset: applied.reset,
        placement: applied.placement.map(|p| p.robots.map(|r| [r.pos.x, r.pos.y, r.heading])),
    }
}

/// The header of a `coach run` recording of team `color` played by `spec`, leading vision by
/// `vision_lead_us`; reads a learned team's model file to fingerprint it.
pub fn run_header(color: TeamColor, spec: &TeamSpec, vision_lead_us: u64) -> Result<Header, RecordingError> {
    let model = ModelFingerprint::of_team(spec)?;
    let team = TeamHeader { color, spec: spec.to_string(), coached: true, model, vision_lead_us };
    Ok(Header::new(RUN_SOURCE, Clock::Wall, None, vec![team]))
}

/// How a recording is going: what the command reports when the loop ends.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RecorderStatus {
    /// Records written, the last one without a team included.
    pub records: u64,
    /// Bytes written, preamble and header included.
    pub bytes: u64,
    /// The first write error; nothing more was recorded after it.
    pub error: Option<String>,
}

/// The loop's recorder: one record per frame, events on the next frame.
pub struct RunRecorder<W: Write + Send> {
    writer: Option<RecordingWriter<W>>,
    color: TeamColor,
    frames: u64,
    pending: Vec<RefereeEventRecord>,
    last_raw: RawFrame,
    status: Arc<Mutex<RecorderStatus>>,
    sent: Option<SentLog>,
    seq_mismatches: u64,
}

impl RunRecorder<File> {
    /// Creates (or truncates) the recording at `path` for team `color` played by `spec`, leading
    /// vision by `vision_lead_us`.
    pub fn create(
        path: &Path,
        color: TeamColor,
        spec: &TeamSpec,
        vision_lead_us: u64,
    ) -> Result<RunRecorder<File>, RecordingError> {
        let header = run_header(color, spec, vision_lead_us)?;
        Ok(RunRecorder::new(RecordingWriter::create(path, &header)?, color))
    }
}

impl<W: Write + Send> RunRecorder<W> {
    /// A recorder appending to `writer` (whose header is written) for team `color`.
    pub fn new(writer: RecordingWriter<W>, color: TeamColor) -> RunRecorder<W> {
        let status = RecorderStatus { records: 0, bytes: writer.bytes(), error: None };
        RunRecorder {
            writer: Some(writer),
            color,
            frames: 0,
            pending: Vec::new(),
            last_raw: RawFrame::default(),
            status: Arc::new(Mutex::new(status)),
            sent: None,
            seq_mismatches: 0,
        }
    }

    /// Records the sequence numbers and bytes of the frames the radio output handed its link
    /// (see [`super::radio_output::RadioOutput::log`]) instead of the loop's own count.
    pub fn set_sent_log(&mut self, log: SentLog) {
        self.sent = Some(log);
    }

    /// The frame the output just sent, if it logs them; warns when its number is not the loop's.
    fn take_sent(&mut self, loop_seq: u16) -> Option<SentFrame> {
        let sent = self.sent.as_ref()?.take()?;
        if sent.seq != loop_seq {
            self.seq_mismatches += 1;
            if self.seq_mismatches.is_power_of_two() {
                warn!(
                    link = sent.seq,
                    counted = loop_seq,
                    times = self.seq_mismatches,
                    "the radio link numbered a frame otherwise than the loop: recording the link's"
                );
            }
        }
        Some(sent)
    }

    /// A handle on the recording's status, to read once the recorder is in the loop.
    pub fn status(&self) -> Arc<Mutex<RecorderStatus>> {
        Arc::clone(&self.status)
    }

    fn event(&mut self, now_us: u64, event: &RunEvent) {
        // Serialising these plain structs to a String cannot fail.
        let json = serde_json::to_string(event).unwrap_or_else(|_| "{}".to_string());
        self.pending.push(RefereeEventRecord { time_s: (now_us as f64 / 1e6) as f32, json });
    }

    fn write(&mut self, record: &FrameRecord) {
        let Some(writer) = self.writer.as_mut() else { return };
        let result = writer.write_frame(record);
        let mut status = self.status.lock().unwrap_or_else(PoisonError::into_inner);
        status.bytes = writer.bytes();
        match result {
            Ok(()) => status.records += 1,
            Err(e) => {
                warn!(error = %e, "the recording failed: nothing more is recorded");
                status.error = Some(e.to_string());
                self.writer = None;
            }
        }
    }
}

impl<W: Write + Send> FrameSink for RunRecorder<W> {
    fn frame(&mut self, r: &LoopFrame<'_>) {
        if r.play != PlayState::Running {
            self.event(r.now_us, &RunEvent::held(&format!("{:?}", r.play), &r.tick.wheels));
        }
        let out = TeamOutput { formation: r.tick.formation, wheels: *r.sent, decision: r.tick.decision };
        let mut team = team_record(self.color, r.side, *r.info, &out, r.seq);
        if let Some(sent) = self.take_sent(r.seq) {
            team.seq = sent.seq;
            team.radio = sent.bytes;
        }
        let record = FrameRecord {
            frame: self.frames,
            time_us: r.now_us,
            raw: r.raw.clone(),
            events: std::mem::take(&mut self.pending),
            teams: vec![team],
        };
        self.frames += 1;
        self.write(&record);
        self.last_raw = record.raw;
    }

    fn call(&mut self, call: &CallApplied<'_>) {
        self.event(call.now_us, &call_event(call));
    }

    fn side_changed(&mut self, change: &SideChanged<'_>) {
        let event = RunEvent::SideShown {
            side: change.shown.side,
            situation: format!("{:?}", change.shown.situation),
            we_kick: change.shown.we_kick,
            placement: change.placement.map(|p| p.robots.map(|r| [r.pos.x, r.pos.y, r.heading])),
        };
        self.event(change.now_us, &event);
    }

    fn stop(&mut self, stop: &StopSent) {
        let (seq, flags, radio) = match self.take_sent(stop.seq) {
            Some(sent) => (sent.seq, sent.flags, sent.bytes),
            None => (stop.seq, stop.flags, RunEvent::stop_bytes(stop.seq, stop.flags)),
        };
        let event = RunEvent::Stop { cause: cause_name(stop.cause).to_string(), seq, flags, radio };
        self.event(stop.now_us, &event);
    }

    fn finish(&mut self, now_us: u64) {
        if self.pending.is_empty() {
            return;
        }
        let record = FrameRecord {
            frame: self.frames,
            time_us: now_us,
            raw: std::mem::take(&mut self.last_raw),
            events: std::mem::take(&mut self.pending),
            teams: Vec::new(),
        };
        self.write(&record);
    }
}
