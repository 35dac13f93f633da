//! A recording (`coach play --record FILE`) as a viewer timeline.
//!
//! Each [`FrameRecord`] becomes one [`Frame`]: the vision frame as recorded, the score and the
//! sides from the recorded teams, each team's formation in force (none for a team the recording
//! did not coach), and the referee calls, which a recording keeps as JSON text. A recording that
//! stops before a torn or corrupt record (a writer killed mid-frame) gives the frames before it.

use std::io::Read;
use std::path::Path;

use coach_core::field::Side;
use coach_core::world::TeamColor;
use serde_json::Value;

use super::ViewError;
use super::timeline::{EventView, Formations, Frame, FrameParts, TeamNames, Timeline};
use crate::recording::{FrameRecord, Recording, RecordingError};

/// Frame length of a recording that does not say (a real match's vision runs at 60 Hz).
const DEFAULT_FRAME_DT: f32 = 1.0 / 60.0;
/// Half length of a recording that does not say (VSSS).
const DEFAULT_HALF_SECS: f32 = 300.0;

impl Timeline {
    /// The timeline of the recording at `path`.
    pub fn from_recording_file(path: &Path) -> Result<Timeline, ViewError> {
        let recording =
            Recording::open(path).map_err(|cause| ViewError::Recording { path: path.to_path_buf(), cause })?;
        Timeline::from_recording(recording).map_err(|cause| ViewError::Recording { path: path.to_path_buf(), cause })
    }

    /// The timeline of an open recording, read to its end.
    pub fn from_recording<R: Read>(mut recording: Recording<R>) -> Result<Timeline, RecordingError> {
        let header = recording.header().clone();
        let (frame_dt, half_secs) =
            header.sim.as_ref().map_or((DEFAULT_FRAME_DT, DEFAULT_HALF_SECS), |s| (s.frame_dt, s.half_secs));
        let spec = |color| header.team(color).map_or_else(|| "not recorded".to_string(), |t| t.spec.clone());
        let teams = TeamNames { yellow: spec(TeamColor::Yellow), blue: spec(TeamColor::Blue) };
        let mut timeline = Timeline::new(teams, frame_dt, half_secs);
        let mut state = Carried::default();
        for record in &mut recording {
            let frame = state.frame(&record?, half_secs);
            timeline.frames.push(frame);
        }
        let damage = recording.damage();
        if damage.any() {
            eprintln!(
                "coach view: {} damaged stretch(es) of the recording skipped: {} bytes, {} frames lost",
                damage.stretches, damage.skipped_bytes, damage.frames_lost
            );
        }
        if let Some(t) = recording.tail() {
            eprintln!("coach view: {} bytes at the end ignored ({} at byte {})", t.ignored_bytes, t.reason, t.offset);
        }
        Ok(timeline)
    }
}

/// What a frame takes from earlier frames when its own record does not say.
#[derive(Default)]
struct Carried {
    first_sides: Option<Vec<(TeamColor, Side)>>,
    score: [u16; 2],
    yellow_left: bool,
}

impl Carried {
    fn frame(&mut self, r: &FrameRecord, half_secs: f32) -> Frame {
        let time = (r.time_us as f64 / 1e6) as f32;
        let sides: Vec<(TeamColor, Side)> = r.teams.iter().map(|t| (t.color, t.side)).collect();
        let first = self.first_sides.get_or_insert_with(|| sides.clone());
        let swapped = sides.iter().any(|s| first.iter().any(|f| f.0 == s.0 && f.1 != s.1));
        let half = if swapped || (sides.is_empty() && time >= half_secs) { 2 } else { 1 };
        if let Some((yellow, blue)) = r.score() {
            self.score = [yellow, blue];
        }
        self.yellow_left = match (r.team(TeamColor::Yellow), r.team(TeamColor::Blue)) {
            (Some(y), _) => y.side == Side::Left,
            (None, Some(b)) => b.side == Side::Right,
            (None, None) => self.yellow_left || r.frame == 0,
        };
        let formations = Formations {
            yellow: r.team(TeamColor::Yellow).map(|t| t.formation),
            blue: r.team(TeamColor::Blue).map(|t| t.formation),
        };
        let parts = FrameParts {
            index: r.frame,
            time,
            half,
            score: self.score,
            yellow_left: self.yellow_left,
            vision: &r.raw,
            formations,
        };
        Frame::new(parts, r.events.iter().map(|e| event_from_json(e.time_s, &e.json)).collect())
    }
}

fn team_field(v: &Value) -> Option<TeamColor> {
    ["kicker", "scorer", "against", "to", "team"].iter().find_map(|k| match v.get(*k)?.as_str()? {
        "Yellow" => Some(TeamColor::Yellow),
        "Blue" => Some(TeamColor::Blue),
        _ => None,
    })
}

/// A recorded referee call (JSON text, the simulator's `EventKind` tagged by `"kind"`, or any
/// other object with a `"kind"`) as the page lists it; text that is not such an object is shown
/// as it is.
pub fn event_from_json(time: f32, json: &str) -> EventView {
    let v: Value = serde_json::from_str(json).unwrap_or(Value::Null);
    let Some(kind) = v.get("kind").and_then(Value::as_str) else {
        let text: String = json.chars().take(80).collect();
        return EventView { time, kind: "unknown".into(), team: None, text };
    };
    let team = team_field(&v);
    let who = match team {
        Some(TeamColor::Yellow) => "yellow",
        Some(TeamColor::Blue) => "blue",
        None => "?",
    };
    let text = match kind {
        "kick_off" => format!("kick-off {who}"),
        "goal" => format!("goal {who}"),
        "penalty_kick" => format!("penalty kick against {who}"),
        "goal_kick" => format!("goal kick to {who}"),
        "free_ball" => {
            format!("free ball, quadrant {}", v.get("quadrant").map_or_else(|| "?".into(), Value::to_string))
        }
        "half_time" => "half time".into(),
        "robot_put_back" => {
            format!("{who} robot {} put back", v.get("id").map_or_else(|| "?".into(), Value::to_string))
        }
        "full_time" => "full time".into(),
        other => {
            let mut t: String = other.replace('_', " ").chars().take(60).collect();
            if team.is_some() {
                t = format!("{t} {who}");
            }
            t
        }
    };
    let time = if time.is_finite() { (time * 1000.0).round() / 1000.0 } else { 0.0 };
    EventView { time, kind: kind.chars().take(40).collect(), team, text }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{RecordingWriter, match_header, recorder::MatchRecorder};
    use crate::sim::game::{Match, MatchConfig};
    use crate::sim::referee::{Event, EventKind, FoulCause, RefereeConfig};
    use crate::team::TeamSpec;

    #[test]
    fn recorded_calls_read_as_the_simulator_calls_do() {
        use TeamColor::{Blue, Yellow};
        for kind in [
            EventKind::KickOff { kicker: Yellow },
            EventKind::Goal { scorer: Blue },
            EventKind::PenaltyKick { against: Yellow, cause: FoulCause::Crowding },
            EventKind::GoalKick { to: Blue, cause: FoulCause::Crowding },
            EventKind::FreeBall { quadrant: 3 },
            EventKind::HalfTime,
            EventKind::RobotPutBack { team: Blue, id: 2 },
            EventKind::FullTime,
        ] {
            let event = Event { time: 12.5, kind };
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(event_from_json(12.5, &json), EventView::from_event(&event), "{json}");
        }
        assert_eq!(event_from_json(1.0, "not json").kind, "unknown");
        assert_eq!(event_from_json(1.0, r#"{"kind":"stop","team":"Blue"}"#).text, "stop blue");
    }

    #[test]
    fn a_recorded_match_gives_the_frames_the_live_match_gave() {
        let referee = RefereeConfig { half_secs: 0.5, ..RefereeConfig::default() };
        let config = MatchConfig { seed: 4, referee, ..MatchConfig::default() };
        let (yellow, blue) = (TeamSpec::BallCoach, TeamSpec::Fixed(coach_core::formation::Formation::BALANCED));
        let writer = RecordingWriter::new(Vec::new(), &match_header(&config, &yellow, &blue).unwrap()).unwrap();
        let mut recorder = MatchRecorder::new(writer, config.referee.frame_dt);
        let mut m = Match::new(config, yellow.build(), blue.build());
        let mut expected = Vec::new();
        while !m.finished() {
            expected.push(m.raw_frame().clone());
            m.step_observed(|view| recorder.observe(view));
        }
        let bytes = recorder.finish().unwrap().into_inner();
        let t = Timeline::from_recording(Recording::from_reader(&bytes[..]).unwrap()).unwrap();
        assert_eq!(t.frames.len(), expected.len());
        assert_eq!((t.teams.yellow.as_str(), t.teams.blue.as_str()), ("ball-coach", "balanced"));
        assert_eq!(t.half_secs, 0.5);
        for (f, raw) in t.frames.iter().zip(&expected) {
            assert_eq!(f.robots.len(), 6);
            let y2 = f.robot(TeamColor::Yellow, 2).unwrap();
            assert!((y2.x - raw.yellow[2].x).abs() <= 0.0006 && (y2.y - raw.yellow[2].y).abs() <= 0.0006);
            assert_eq!(f.formations.blue, Some(coach_core::formation::Formation::BALANCED));
            assert!(f.robots.iter().all(|r| r.role.is_some()));
        }
        assert_eq!(t.frames[0].half, 1);
        assert_eq!(t.frames.last().unwrap().half, 2, "the teams changed sides at half time");
        assert!(t.frames[0].yellow_left && !t.frames.last().unwrap().yellow_left);
        assert!(t.events().any(|e| e.kind == "half_time"));
    }
}
