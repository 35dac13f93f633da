//! `coach replay FILE --check`: feeds a recording's vision frames through fresh controllers and
//! checks that every decision, formation, wheel command and radio byte comes out the same.
//!
//! The check depends on no physics: each team's coach loop ([`Team`]) is rebuilt from the
//! header's team spec, and frame by frame is given exactly what the recording says it was given
//! (the frame's time, the raw vision frame, validated by coach-core for its colour and side
//! through a vision hold of its own that has seen the frames before, and the score and clock). A
//! frame whose vision coach-core refuses is given to the loop as refused,
//! which stops the team, as in the simulator. Learned teams must use the same model file bytes as
//! when recorded. A simulated match starts its teams over after the frame the referee called half
//! time in; the replay does the same.
//!
//! A live recording ([`Clock::Wall`], `coach run --record`) is replayed the same way, and its
//! events ([`RunEvent`]) say what the loop did that the coach did not see:
//!
//! - a referee call, or a referee's ball placement, that changed sides reset the coach: the
//!   replay resets it there;
//! - a stop sent between frames took a sequence number: its bytes are rebuilt and compared, and
//!   the replay numbers on after it;
//! - a frame in which the referee held play sent stops: the replay checks the stops were sent and
//!   compares the coach's own commands with those the event kept.
//!
//! The summary counts each of these; placements sent at restarts are recorded but not checked,
//! and the summary says how many.

use std::io::Read;
use std::path::Path;

use coach_core::robot::WheelSpeeds;
use coach_core::vision_hold::VisionHold;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};

use super::RecordingError;
use super::format::{Clock, FrameRecord, ModelFingerprint, TeamRecord};
use super::reader::{Damage, Recording, Tail, TailReason};
use super::recorder::team_record;
use super::run_event::RunEvent;
use crate::team::{Team, TeamOutput, TeamSpec};

/// Why a recording could not be checked at all.
#[non_exhaustive]
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The recording could not be opened or read.
    #[error("cannot read the recording: {0}")]
    Recording(RecordingError),
    /// It was recorded with another observation layout.
    #[error("recorded with observation version {recorded}, but this coach uses version {current}")]
    ObservationVersion {
        /// The recording's.
        recorded: u32,
        /// This build's.
        current: u32,
    },
    /// It was recorded with another radio protocol.
    #[error("recorded with radio wire version {recorded}, but this coach uses version {current}")]
    WireVersion {
        /// The recording's.
        recorded: u8,
        /// This build's.
        current: u8,
    },
    /// A team's spec no longer builds a controller (e.g. its model file is missing).
    #[error("cannot rebuild the {color:?} team: {reason}")]
    Team {
        /// The team.
        color: TeamColor,
        /// Why.
        reason: String,
    },
    /// A learned team's model file is not the one recorded.
    #[error(
        "the model of the {color:?} team ({spec}) has changed since it was recorded: recorded {recorded}, now {now}"
    )]
    ModelChanged {
        /// The team.
        color: TeamColor,
        /// Its spec.
        spec: String,
        /// The fingerprint in the recording.
        recorded: ModelFingerprint,
        /// The file's fingerprint now.
        now: ModelFingerprint,
    },
    /// A learned team without a model fingerprint in the header.
    #[error("the {color:?} team ({spec}) is a learned policy, but the recording has no fingerprint of its model")]
    NoFingerprint {
        /// The team.
        color: TeamColor,
        /// Its spec.
        spec: String,
    },
    /// A frame holds a team the header does not describe.
    #[error("frame {frame} holds the {color:?} team, which the header does not describe")]
    UnknownTeam {
        /// The frame number.
        frame: u64,
        /// The team.
        color: TeamColor,
    },
}

impl From<RecordingError> for CheckError {
    fn from(e: RecordingError) -> CheckError {
        CheckError::Recording(e)
    }
}

/// The first thing that came out differently.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Difference {
    /// Position of the frame in the recording, from 0.
    pub index: u64,
    /// The frame's own number.
    pub frame: u64,
    /// The team.
    pub color: TeamColor,
    /// What differed, e.g. `wheel command of robot 1`.
    pub what: String,
    /// The recorded value.
    pub recorded: String,
    /// The replayed value.
    pub replayed: String,
}

impl std::fmt::Display for Difference {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "frame {} (record {}), {:?} team: {} differs: recorded {}, replayed {}",
            self.frame, self.index, self.color, self.what, self.recorded, self.replayed
        )
    }
}

/// What a check went through.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CheckSummary {
    /// Frames replayed.
    pub frames: u64,
    /// Team answers compared (one per coached team per frame).
    pub answers: u64,
    /// Decisions compared.
    pub decisions: u64,
    /// Wheel commands compared (one per robot).
    pub wheel_commands: u64,
    /// Radio bytes compared.
    pub radio_bytes: u64,
    /// Live frames in which the referee held play: stops sent, the coach's own commands
    /// compared with the recorded ones.
    pub held_frames: u64,
    /// Live stop commands sent between frames, numbers and bytes compared.
    pub stops_between_frames: u64,
    /// Live coach resets (a change of sides) replayed.
    pub resets: u64,
    /// Live placements recorded but not checked.
    pub unchecked_placements: u64,
    /// The torn or corrupt tail ignored, if any.
    pub tail: Option<Tail>,
    /// Damaged stretches skipped between whole records.
    pub damage: Damage,
}

impl CheckSummary {
    /// Why the recording itself is not whole, if it is not: damaged stretches were skipped, or
    /// the frames ended before a damaged record (a torn last record, a killed writer, is whole).
    pub fn damaged(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.damage.any() {
            why.push(format!(
                "{} damaged stretch(es) skipped ({} bytes, {} frames lost)",
                self.damage.stretches, self.damage.skipped_bytes, self.damage.frames_lost
            ));
        }
        if let Some(t) = self.tail.filter(|t| t.reason != TailReason::Torn) {
            why.push(format!(
                "the frames end at byte {} before a {} ({} bytes ignored)",
                t.offset, t.reason, t.ignored_bytes
            ));
        }
        (!why.is_empty()).then(|| why.join("; "))
    }
}

/// How a check came out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CheckOutcome {
    /// Everything replayed identically.
    Identical(CheckSummary),
    /// Something differed; the summary covers the frames before it.
    Differs(Difference, CheckSummary),
    /// Damaged records were skipped: the frames before them replayed identically (the summary,
    /// with the damage), and the check stops there, since what the coach saw in the lost frames
    /// is gone.
    Damaged(CheckSummary),
}

struct Replayer {
    color: TeamColor,
    team: Team,
    /// The vision hold, fed the recorded frames as the recording team's was.
    hold: VisionHold,
    seq: u16,
    /// The coach's own commands of a held live frame, as bits, from its event.
    held: Option<[[u32; 2]; ROBOTS_PER_TEAM]>,
}

impl Replayer {
    fn reset(&mut self) {
        self.team.reset();
    }

    /// The answer to one frame; for a held live frame, checks the coach's own commands first.
    fn answer(&mut self, frame: &FrameRecord, recorded: &TeamRecord) -> Result<TeamOutput, (String, String, String)> {
        let info = recorded.info.into();
        let world = self.hold.world(frame.time_us, &frame.raw, self.color, recorded.side).map(|held| held.world);
        let tick = self.team.tick(frame.time_us, world.as_ref().map_err(|e| *e), &info);
        let mut out = TeamOutput::from(tick);
        if let Some(held) = self.held.take() {
            for (id, (w, bits)) in tick.wheels.iter().zip(held).enumerate() {
                if [w.left.to_bits(), w.right.to_bits()] != bits {
                    let recorded = bits.map(f32::from_bits);
                    return Err((
                        format!("coach's own wheel command of robot {id} (play held)"),
                        format!("{recorded:?}"),
                        format!("{w:?}"),
                    ));
                }
            }
            out.wheels = [WheelSpeeds::STOP; ROBOTS_PER_TEAM];
        }
        Ok(out)
    }

    /// Applies one live event; the first field that differs, if any.
    fn live_event(&mut self, event: &RunEvent, summary: &mut CheckSummary) -> Option<(String, String, String)> {
        match event {
            RunEvent::Referee { reset, placement, .. } => {
                if *reset {
                    self.reset();
                    summary.resets += 1;
                }
                summary.unchecked_placements += u64::from(placement.is_some());
            }
            RunEvent::SideShown { placement, .. } => {
                self.reset();
                summary.resets += 1;
                summary.unchecked_placements += u64::from(placement.is_some());
            }
            RunEvent::Stop { seq, flags, radio, .. } => {
                if *seq != self.seq {
                    let what = "sequence number of a stop sent between frames".to_string();
                    return Some((what, seq.to_string(), self.seq.to_string()));
                }
                let rebuilt = RunEvent::stop_bytes(self.seq, *flags);
                if *radio != rebuilt {
                    let what = "radio bytes of a stop sent between frames".to_string();
                    return Some((what, format!("{radio:02x?}"), format!("{rebuilt:02x?}")));
                }
                self.seq = self.seq.wrapping_add(1);
                summary.stops_between_frames += 1;
                summary.radio_bytes += radio.len() as u64;
            }
            RunEvent::Held { coach_wheel_bits, .. } => {
                self.held = Some(*coach_wheel_bits);
                summary.held_frames += 1;
            }
        }
        None
    }
}

fn rebuild(recording: &Recording<impl Read>) -> Result<Vec<Replayer>, CheckError> {
    let header = recording.header();
    if header.obs_version != coach_core::observation::OBS_VERSION {
        let current = coach_core::observation::OBS_VERSION;
        return Err(CheckError::ObservationVersion { recorded: header.obs_version, current });
    }
    if header.wire_version != coach_core::wire::WIRE_VERSION {
        let current = coach_core::wire::WIRE_VERSION;
        return Err(CheckError::WireVersion { recorded: header.wire_version, current });
    }
    let mut replayers = Vec::new();
    for team in header.teams.iter().filter(|t| t.coached) {
        let color = team.color;
        let spec: TeamSpec = team.spec.parse().map_err(|e| CheckError::Team { color, reason: format!("{e}") })?;
        if let Some(l) = spec.learned_model() {
            let recorded = team.model.ok_or_else(|| CheckError::NoFingerprint { color, spec: team.spec.clone() })?;
            let bytes = std::fs::read(&l.path)
                .map_err(|e| CheckError::Team { color, reason: format!("reading {}: {e}", l.path.display()) })?;
            let now = ModelFingerprint::of(&bytes);
            if now != recorded {
                return Err(CheckError::ModelChanged { color, spec: team.spec.clone(), recorded, now });
            }
        }
        let mut rebuilt = spec.build();
        rebuilt.set_vision_lead_us(team.vision_lead_us);
        replayers.push(Replayer { color, team: rebuilt, hold: VisionHold::default(), seq: 0, held: None });
    }
    Ok(replayers)
}

/// How a simulated match records the referee's half-time call.
const HALF_TIME_JSON: &str = r#"{"kind":"half_time"}"#;

fn bits(w: &WheelSpeeds) -> (u32, u32) {
    (w.left.to_bits(), w.right.to_bits())
}

/// The first field in which `replayed` differs from `recorded`: (what, recorded, replayed).
fn compare(recorded: &TeamRecord, replayed: &TeamRecord) -> Option<(String, String, String)> {
    let same_decision = match (&recorded.decision, &replayed.decision) {
        (Some(a), Some(b)) => a.same_bits(b),
        (None, None) => true,
        _ => false,
    };
    if !same_decision {
        return Some(("decision".into(), format!("{:?}", recorded.decision), format!("{:?}", replayed.decision)));
    }
    if recorded.formation != replayed.formation {
        return Some(("formation".into(), recorded.formation.to_string(), replayed.formation.to_string()));
    }
    for (id, (a, b)) in recorded.wheels.iter().zip(&replayed.wheels).enumerate() {
        if bits(a) != bits(b) {
            return Some((format!("wheel command of robot {id}"), format!("{a:?}"), format!("{b:?}")));
        }
    }
    if recorded.seq != replayed.seq {
        return Some(("radio sequence number".into(), recorded.seq.to_string(), replayed.seq.to_string()));
    }
    if recorded.radio != replayed.radio {
        return Some(("radio bytes".into(), format!("{:02x?}", recorded.radio), format!("{:02x?}", replayed.radio)));
    }
    None
}

/// Checks an open recording frame by frame.
pub fn check<R: Read>(mut recording: Recording<R>) -> Result<CheckOutcome, CheckError> {
    let live = recording.header().clock == Clock::Wall;
    let mut replayers = rebuild(&recording)?;
    let mut summary = CheckSummary::default();
    let mut index = 0u64;
    while let Some(frame) = recording.next() {
        let frame = frame?;
        if recording.damage().any() {
            summary.damage = recording.damage();
            return Ok(CheckOutcome::Damaged(summary));
        }
        let differs = |color, (what, recorded, replayed): (String, String, String), summary: CheckSummary| {
            let difference = Difference { index, frame: frame.frame, color, what, recorded, replayed };
            Ok(CheckOutcome::Differs(difference, summary))
        };
        for event in frame.events.iter().filter(|_| live) {
            let parsed = serde_json::from_str::<RunEvent>(&event.json);
            for r in &mut replayers {
                let found = match &parsed {
                    Ok(event) => r.live_event(event, &mut summary),
                    Err(e) => Some(("event".to_string(), event.json.clone(), format!("not a coach run event: {e}"))),
                };
                if let Some(found) = found {
                    return differs(r.color, found, summary);
                }
            }
        }
        for recorded in &frame.teams {
            let color = recorded.color;
            let r = replayers
                .iter_mut()
                .find(|r| r.color == color)
                .ok_or(CheckError::UnknownTeam { frame: frame.frame, color })?;
            let out = match r.answer(&frame, recorded) {
                Ok(out) => out,
                Err(found) => return differs(color, found, summary),
            };
            let replayed = team_record(color, recorded.side, recorded.info.into(), &out, r.seq);
            r.seq = r.seq.wrapping_add(1);
            if let Some(found) = compare(recorded, &replayed) {
                return differs(color, found, summary);
            }
            summary.answers += 1;
            summary.decisions += u64::from(recorded.decision.is_some());
            summary.wheel_commands += ROBOTS_PER_TEAM as u64;
            summary.radio_bytes += recorded.radio.len() as u64;
        }
        if !live && frame.events.iter().any(|e| e.json == HALF_TIME_JSON) {
            for r in &mut replayers {
                r.reset();
            }
        }
        summary.frames += 1;
        index += 1;
    }
    summary.tail = recording.tail();
    summary.damage = recording.damage();
    Ok(CheckOutcome::Identical(summary))
}

/// Opens the recording at `path` and checks it.
pub fn check_file(path: &Path) -> Result<CheckOutcome, CheckError> {
    check(Recording::open(path)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_half_time_call_is_recognised_as_recorded() {
        let json = serde_json::to_string(&crate::sim::referee::EventKind::HalfTime).unwrap();
        assert_eq!(json, HALF_TIME_JSON);
    }
}
