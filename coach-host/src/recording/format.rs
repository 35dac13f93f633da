//! The recording file format: what a recording holds, and how each record is framed.
//!
//! A recording is a byte stream:
//!
//! | bytes | what |
//! |---|---|
//! | 8 | [`MAGIC`], `b"COACHREC"` |
//! | 2 | [`FORMAT_VERSION`], u16 little-endian |
//! | record | the [`Header`] |
//! | record … | one [`FrameRecord`] per frame, in order |
//!
//! Every record is framed the same way: its payload length (u32 little-endian), the CRC-32
//! (ISO-HDLC, the zip/PNG one) of the payload (u32 little-endian), then the payload, which is the
//! postcard encoding of the record. A payload longer than [`MAX_RECORD_LEN`] is refused, so a
//! corrupt length cannot make a reader allocate without bound. The file is append-only: a writer
//! that is killed leaves whole records and at most one torn record at the end, which readers
//! detect (length or CRC) and ignore.
//!
//! The structs here are plain data, as postcard needs them; they mirror coach-core's types that
//! have no serde form ([`MatchInfo`], [`Decision`]) and convert both ways. Changing any of them
//! changes the bytes: bump [`FORMAT_VERSION`] knowingly (the golden-bytes test will fail first),
//! and keep a mirror of the old header (`HeaderV1` for format 1) that the reader converts.

use coach_core::field::Side;
use coach_core::formation::Formation;
use coach_core::observation::MatchInfo;
use coach_core::policy::Decision;
use coach_core::robot::WheelSpeeds;
use coach_core::world::{ROBOTS_PER_TEAM, RawFrame, TeamColor};
use serde::{Deserialize, Serialize};

use super::RecordingError;

/// The first bytes of every recording.
pub const MAGIC: [u8; 8] = *b"COACHREC";
/// Version of this format, which writers write. Readers read it and format 1 (written before
/// [`TeamHeader::vision_lead_us`]; read as a lead of 0), and refuse any other.
pub const FORMAT_VERSION: u16 = 2;
/// The oldest format readers read.
pub const OLDEST_FORMAT_VERSION: u16 = 1;
/// Bytes before the header record: magic and format version.
pub const PREAMBLE_LEN: usize = MAGIC.len() + 2;
/// Bytes framing each record: payload length and CRC-32.
pub const RECORD_PREFIX_LEN: usize = 8;
/// Longest payload a record may have (a frame record is about 350 bytes).
pub const MAX_RECORD_LEN: u32 = 1 << 20;

/// The CRC of every record's payload.
pub const RECORD_CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
/// The checksum of model files in [`ModelFingerprint`].
const MODEL_CRC: crc::Crc<u64> = crc::Crc::<u64>::new(&crc::CRC_64_XZ);

/// How the times in a recording were taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Clock {
    /// Simulated time: frame number × frame length (`coach play`).
    Simulated,
    /// Wall-clock time since the recording started (`coach run`).
    Wall,
}

/// The simulated match a recording comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimSetup {
    /// Seed of the match.
    pub seed: u64,
    /// Length of each half, seconds.
    pub half_secs: f32,
    /// Length of one frame, seconds.
    pub frame_dt: f32,
    /// The whole match configuration, as Rust debug text, for people.
    pub config_text: String,
}

/// Identifies the bytes of a model file: a replay with another file is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModelFingerprint {
    /// File length, bytes.
    pub len: u64,
    /// CRC-64/XZ of the file's bytes.
    pub crc64: u64,
}

impl ModelFingerprint {
    /// The fingerprint of these file bytes.
    pub fn of(bytes: &[u8]) -> ModelFingerprint {
        ModelFingerprint { len: bytes.len() as u64, crc64: MODEL_CRC.checksum(bytes) }
    }

    /// The fingerprint of the model file `spec` plays (itself, or as a planner's guess of its
    /// opponent), read from disk; `None` for a team that plays no model.
    pub fn of_team(spec: &crate::team::TeamSpec) -> std::io::Result<Option<ModelFingerprint>> {
        spec.learned_model().map(|l| std::fs::read(&l.path).map(|bytes| ModelFingerprint::of(&bytes))).transpose()
    }
}

impl std::fmt::Display for ModelFingerprint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} bytes, crc64 {:016x}", self.len, self.crc64)
    }
}

/// One team in a recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamHeader {
    /// Its colour.
    pub color: TeamColor,
    /// Its controller as `coach` names it ([`crate::team::TeamSpec`] text, e.g. `onnx:PATH`).
    pub spec: String,
    /// Whether the coach under record drives it (false for an opponent only described here).
    pub coached: bool,
    /// For a learned policy, the fingerprint of its model file when it was recorded.
    pub model: Option<ModelFingerprint>,
    /// How far its coach carried each world forward, microseconds
    /// ([`coach_core::coach::CoachConfig::vision_lead_us`]; format 2 on).
    pub vision_lead_us: u64,
}

/// A [`TeamHeader`] of format 1, which had no lead.
#[derive(Deserialize)]
pub(crate) struct TeamHeaderV1 {
    color: TeamColor,
    spec: String,
    coached: bool,
    model: Option<ModelFingerprint>,
}

/// A [`Header`] of format 1.
#[derive(Deserialize)]
pub(crate) struct HeaderV1 {
    obs_version: u32,
    wire_version: u8,
    source: String,
    clock: Clock,
    sim: Option<SimSetup>,
    teams: Vec<TeamHeaderV1>,
}

impl From<HeaderV1> for Header {
    fn from(h: HeaderV1) -> Header {
        let teams = h.teams.into_iter().map(|t| TeamHeader {
            color: t.color,
            spec: t.spec,
            coached: t.coached,
            model: t.model,
            vision_lead_us: 0,
        });
        Header {
            obs_version: h.obs_version,
            wire_version: h.wire_version,
            source: h.source,
            clock: h.clock,
            sim: h.sim,
            teams: teams.collect(),
        }
    }
}

/// The first record: what produced the recording.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// coach-core's observation version ([`coach_core::observation::OBS_VERSION`]).
    pub obs_version: u32,
    /// coach-core's radio protocol version ([`coach_core::wire::WIRE_VERSION`]).
    pub wire_version: u8,
    /// The command that wrote it, e.g. `coach play`.
    pub source: String,
    /// How [`FrameRecord::time_us`] was taken.
    pub clock: Clock,
    /// The simulated match, for a simulated recording.
    pub sim: Option<SimSetup>,
    /// Both teams (yellow first) for a simulated match; the coached team for a live one.
    pub teams: Vec<TeamHeader>,
}

impl Header {
    /// A header stamped with this build's observation and wire versions.
    pub fn new(source: &str, clock: Clock, sim: Option<SimSetup>, teams: Vec<TeamHeader>) -> Header {
        Header {
            obs_version: coach_core::observation::OBS_VERSION,
            wire_version: coach_core::wire::WIRE_VERSION,
            source: source.to_string(),
            clock,
            sim,
            teams,
        }
    }

    /// The team of colour `color`, if the recording has it.
    pub fn team(&self, color: TeamColor) -> Option<&TeamHeader> {
        self.teams.iter().find(|t| t.color == color)
    }
}

/// [`MatchInfo`] as recorded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct InfoRecord {
    /// Goals scored by the team.
    pub goals_for: u16,
    /// Goals scored against it.
    pub goals_against: u16,
    /// Fraction of the match still to play, 1 at kick-off, 0 at the end.
    pub time_left: f32,
}

impl From<MatchInfo> for InfoRecord {
    fn from(i: MatchInfo) -> Self {
        InfoRecord { goals_for: i.goals_for, goals_against: i.goals_against, time_left: i.time_left }
    }
}

impl From<InfoRecord> for MatchInfo {
    fn from(i: InfoRecord) -> Self {
        MatchInfo { goals_for: i.goals_for, goals_against: i.goals_against, time_left: i.time_left }
    }
}

/// A policy's [`Decision`] as recorded: the formation and the raw outputs it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DecisionRecord {
    /// The formation chosen.
    pub formation: Formation,
    /// The policy's raw outputs (empty for a policy without outputs).
    pub outputs: Vec<f32>,
}

impl From<&Decision> for DecisionRecord {
    fn from(d: &Decision) -> Self {
        DecisionRecord { formation: d.formation, outputs: d.outputs().to_vec() }
    }
}

impl DecisionRecord {
    /// Whether `other` is bit for bit the same decision (NaN outputs compare by their bits).
    pub fn same_bits(&self, other: &DecisionRecord) -> bool {
        self.formation == other.formation
            && self.outputs.len() == other.outputs.len()
            && self.outputs.iter().zip(&other.outputs).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// A referee call as recorded: when, and what, as JSON text (the simulator's
/// [`crate::sim::referee::EventKind`], tagged by `"kind"`, or a live referee's command).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RefereeEventRecord {
    /// Match time of the call, seconds since the first kick-off.
    pub time_s: f32,
    /// The call as a JSON object, e.g. `{"kind":"goal","scorer":"Yellow"}`.
    pub json: String,
}

/// One coached team's part of a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TeamRecord {
    /// Its colour.
    pub color: TeamColor,
    /// The side it defended.
    pub side: Side,
    /// The score and clock it was given.
    pub info: InfoRecord,
    /// The policy's decision, if one was made this frame.
    pub decision: Option<DecisionRecord>,
    /// The formation in force after this frame: roles by robot id.
    pub formation: Formation,
    /// Wheel commands of robots 0, 1 and 2, rad/s.
    pub wheels: [WheelSpeeds; ROBOTS_PER_TEAM],
    /// Sequence number of the radio command ([`coach_core::wire::CommandFrame::seq`]).
    pub seq: u16,
    /// The radio bytes for this tick: the encoded command frame, 0x00 delimiter included.
    pub radio: Vec<u8>,
}

/// One frame: what the coach received and what each coached team answered.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameRecord {
    /// Number of the frame, from 0.
    pub frame: u64,
    /// Time of the frame, microseconds (see [`Header::clock`]).
    pub time_us: u64,
    /// The vision frame as the coach received it, absolute frame.
    pub raw: RawFrame,
    /// The referee's calls in this frame.
    pub events: Vec<RefereeEventRecord>,
    /// Each coached team's answer (yellow first in a simulated match).
    pub teams: Vec<TeamRecord>,
}

impl FrameRecord {
    /// The part of the team of colour `color`, if it was coached.
    pub fn team(&self, color: TeamColor) -> Option<&TeamRecord> {
        self.teams.iter().find(|t| t.color == color)
    }

    /// The score as (yellow, blue), from whichever team was recorded.
    pub fn score(&self) -> Option<(u16, u16)> {
        let t = self.teams.first()?;
        Some(match t.color {
            TeamColor::Yellow => (t.info.goals_for, t.info.goals_against),
            TeamColor::Blue => (t.info.goals_against, t.info.goals_for),
        })
    }

    /// The fraction of the match still to play, from whichever team was recorded.
    pub fn time_left(&self) -> Option<f32> {
        self.teams.first().map(|t| t.info.time_left)
    }
}

/// Appends `value` to `out` as one framed record (length, CRC-32, postcard payload); `payload`
/// is scratch space, reused between calls.
pub(crate) fn encode_record<T: Serialize>(
    value: &T,
    payload: &mut Vec<u8>,
    out: &mut Vec<u8>,
) -> Result<(), RecordingError> {
    payload.clear();
    *payload = postcard::to_extend(value, std::mem::take(payload)).map_err(RecordingError::Encode)?;
    let len = u32::try_from(payload.len())
        .ok()
        .filter(|n| *n <= MAX_RECORD_LEN)
        .ok_or(RecordingError::RecordTooLong { len: payload.len() })?;
    out.extend_from_slice(&len.to_le_bytes());
    out.extend_from_slice(&RECORD_CRC.checksum(payload).to_le_bytes());
    out.extend_from_slice(payload);
    Ok(())
}
