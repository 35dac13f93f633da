//! The timeline the viewer page plays: field geometry, then one [`Frame`] per vision frame.
//!
//! A timeline is what the page is sent as JSON (`/timeline.json`, the live stream, the exported
//! file). Positions are in the absolute frame, metres from the centre of the field, x along its
//! length, y across it (up on the page); headings are radians anticlockwise from +x. Values are
//! rounded to a millimetre (and a milliradian), which the page cannot show anyway and which keeps
//! a whole match to a few megabytes. A frame carries everything the page draws for it, including
//! the referee calls made on it, so a live stream is nothing but frames.

use coach_core::field;
use coach_core::formation::{Formation, Role};
use coach_core::world::{RawFrame, TeamColor};
use serde::{Deserialize, Serialize};

use crate::sim::game::Match;
use crate::sim::referee::{Event, EventKind};

/// Version of the JSON layout; the page refuses any other.
pub const TIMELINE_VERSION: u32 = 1;

/// The field's dimensions, metres (VSSS Division B, from coach-core's `field`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FieldGeometry {
    /// Goal line to goal line.
    pub length: f32,
    /// Wall to wall.
    pub width: f32,
    /// Width of the goal mouth.
    pub goal_width: f32,
    /// Depth of the goal behind the goal line.
    pub goal_depth: f32,
    /// Depth of the goal area from the goal line.
    pub goal_area_depth: f32,
    /// Width of the goal area.
    pub goal_area_width: f32,
    /// Distance of the penalty marks from the goal lines.
    pub penalty_mark_distance: f32,
    /// Radius of the centre circle.
    pub center_radius: f32,
    /// Leg of the 45° corner triangles.
    pub corner_leg: f32,
    /// Thickness of the walls.
    pub wall_thickness: f32,
    /// |x| and |y| of the free-ball marks.
    pub free_ball_mark: [f32; 2],
    /// Radius of the ball.
    pub ball_radius: f32,
    /// Side of a robot's square.
    pub robot_size: f32,
}

impl FieldGeometry {
    /// The VSSS field coach-core plays on.
    pub fn vsss() -> FieldGeometry {
        FieldGeometry {
            length: field::FIELD_LENGTH,
            width: field::FIELD_WIDTH,
            goal_width: field::GOAL_WIDTH,
            goal_depth: field::GOAL_DEPTH,
            goal_area_depth: field::GOAL_AREA_DEPTH,
            goal_area_width: field::GOAL_AREA_WIDTH,
            penalty_mark_distance: field::PENALTY_MARK_DISTANCE,
            center_radius: field::CENTER_RADIUS,
            corner_leg: field::CORNER_LEG,
            wall_thickness: field::WALL_THICKNESS,
            free_ball_mark: [field::FREE_BALL_MARK.0, field::FREE_BALL_MARK.1],
            ball_radius: field::BALL_RADIUS,
            robot_size: field::ROBOT_SIZE,
        }
    }
}

/// The names of the two teams' controllers.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TeamNames {
    /// Yellow's controller.
    pub yellow: String,
    /// Blue's controller.
    pub blue: String,
}

/// One robot as vision saw it, with the role its team's formation gives it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotView {
    /// Its team.
    pub team: TeamColor,
    /// Its id (0, 1, 2 in a simulated match).
    pub id: u32,
    /// Position, metres, absolute frame.
    pub x: f32,
    /// Position, metres, absolute frame.
    pub y: f32,
    /// Heading, radians anticlockwise from +x.
    pub heading: f32,
    /// The role its team's formation gives it (none for an id the formation does not cover).
    pub role: Option<Role>,
}

/// One referee call, as the page lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventView {
    /// Match seconds.
    pub time: f32,
    /// `kick_off`, `goal`, `penalty_kick`, `goal_kick`, `free_ball`, `half_time`,
    /// `robot_put_back`, `placement_refused` or `full_time`.
    pub kind: String,
    /// The team the call is about (kicker, scorer, offender, ...), if any.
    pub team: Option<TeamColor>,
    /// A short description.
    pub text: String,
}

impl EventView {
    /// The page's view of a simulator referee call.
    pub fn from_event(event: &Event) -> EventView {
        let (kind, team, text) = match event.kind {
            EventKind::KickOff { kicker } => ("kick_off", Some(kicker), format!("kick-off {}", name(kicker))),
            EventKind::Goal { scorer } => ("goal", Some(scorer), format!("goal {}", name(scorer))),
            EventKind::PenaltyKick { against, .. } => {
                ("penalty_kick", Some(against), format!("penalty kick against {}", name(against)))
            }
            EventKind::GoalKick { to, .. } => ("goal_kick", Some(to), format!("goal kick to {}", name(to))),
            EventKind::FreeBall { quadrant } => ("free_ball", None, format!("free ball, quadrant {quadrant}")),
            EventKind::HalfTime => ("half_time", None, "half time".to_string()),
            EventKind::RobotPutBack { team, id } => {
                ("robot_put_back", Some(team), format!("{} robot {id} put back", name(team)))
            }
            EventKind::PlacementRefused { team_a, id_a, team_b, id_b } => (
                "placement_refused",
                None,
                format!("placements refused: {} {id_a} and {} {id_b} too close", name(team_a), name(team_b)),
            ),
            EventKind::FullTime => ("full_time", None, "full time".to_string()),
        };
        EventView { time: round(event.time), kind: kind.to_string(), team, text }
    }
}

fn name(color: TeamColor) -> &'static str {
    match color {
        TeamColor::Yellow => "yellow",
        TeamColor::Blue => "blue",
    }
}

/// The formation each team plays, written as letters (`GDA`); none for a team whose coach was
/// not recorded (the opponent in a real match).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Formations {
    /// Yellow's formation.
    #[serde(with = "letters_or_none")]
    pub yellow: Option<Formation>,
    /// Blue's formation.
    #[serde(with = "letters_or_none")]
    pub blue: Option<Formation>,
}

impl Formations {
    /// The formation of `color`, if known.
    pub fn of(&self, color: TeamColor) -> Option<Formation> {
        match color {
            TeamColor::Yellow => self.yellow,
            TeamColor::Blue => self.blue,
        }
    }
}

mod letters {
    use coach_core::formation::Formation;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(f: &Formation, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(f)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Formation, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

mod letters_or_none {
    use coach_core::formation::Formation;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(f: &Option<Formation>, s: S) -> Result<S::Ok, S::Error> {
        match f {
            Some(f) => s.collect_str(f),
            None => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Formation>, D::Error> {
        Option::<String>::deserialize(d)?.map(|s| s.parse().map_err(serde::de::Error::custom)).transpose()
    }
}

/// Everything the page draws for one vision frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Frame number from the first kick-off (0 is the kick-off placement).
    pub index: u64,
    /// Match seconds since the first kick-off.
    pub time: f32,
    /// The half: 1 or 2.
    pub half: u8,
    /// Goals: yellow, blue.
    pub score: [u16; 2],
    /// Whether yellow defends the goal at −x.
    pub yellow_left: bool,
    /// The ball, if vision saw it.
    pub ball: Option<[f32; 2]>,
    /// Every robot vision saw.
    pub robots: Vec<RobotView>,
    /// The formation each team's coach has chosen.
    pub formations: Formations,
    /// The referee calls made on this frame.
    pub events: Vec<EventView>,
}

/// What one frame is made from; [`Frame::new`] turns it into the page's view.
#[derive(Clone, Copy, Debug)]
pub struct FrameParts<'a> {
    /// Frame number.
    pub index: u64,
    /// Match seconds.
    pub time: f32,
    /// The half: 1 or 2.
    pub half: u8,
    /// Goals: yellow, blue.
    pub score: [u16; 2],
    /// Whether yellow defends −x.
    pub yellow_left: bool,
    /// The vision frame, absolute coordinates.
    pub vision: &'a RawFrame,
    /// The formations in force.
    pub formations: Formations,
}

/// Rounds to a thousandth; NaN and infinities become 0 (JSON has no such numbers).
fn round(x: f32) -> f32 {
    if x.is_finite() { (x * 1000.0).round() / 1000.0 } else { 0.0 }
}

impl Frame {
    /// The page's view of one frame; every robot gets the role its team's formation gives its id.
    pub fn new(parts: FrameParts<'_>, events: Vec<EventView>) -> Frame {
        let mut robots = Vec::with_capacity(parts.vision.yellow.len() + parts.vision.blue.len());
        for team in [TeamColor::Yellow, TeamColor::Blue] {
            let roles = parts.formations.of(team).map(|f| f.roles());
            for r in parts.vision.team(team) {
                robots.push(RobotView {
                    team,
                    id: r.id,
                    x: round(r.x),
                    y: round(r.y),
                    heading: round(field::wrap_angle(r.orientation)),
                    role: roles.and_then(|roles| usize::try_from(r.id).ok().and_then(|i| roles.get(i).copied())),
                });
            }
        }
        Frame {
            index: parts.index,
            time: round(parts.time),
            half: parts.half,
            score: parts.score,
            yellow_left: parts.yellow_left,
            ball: parts.vision.ball.map(|b| [round(b.x), round(b.y)]),
            robots,
            formations: parts.formations,
            events,
        }
    }

    /// The robot `id` of `team`, if vision saw it this frame.
    pub fn robot(&self, team: TeamColor, id: u32) -> Option<&RobotView> {
        self.robots.iter().find(|r| r.team == team && r.id == id)
    }
}

/// A formation a team's coach switched to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FormationChange {
    /// The frame it first appears on.
    pub frame: u64,
    /// The team.
    pub team: TeamColor,
    /// The new formation.
    #[serde(with = "letters")]
    pub formation: Formation,
}

/// A whole match (or as much of it as has been played) for the page.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Timeline {
    /// [`TIMELINE_VERSION`].
    pub version: u32,
    /// The field.
    pub field: FieldGeometry,
    /// Seconds between frames.
    pub frame_dt: f32,
    /// Length of a half, seconds.
    pub half_secs: f32,
    /// The teams' controllers.
    pub teams: TeamNames,
    /// Whether more frames are coming over the live stream (`/live`).
    pub live: bool,
    /// The frames, in order.
    pub frames: Vec<Frame>,
}

impl Timeline {
    /// An empty timeline for a match between `teams`.
    pub fn new(teams: TeamNames, frame_dt: f32, half_secs: f32) -> Timeline {
        Timeline {
            version: TIMELINE_VERSION,
            field: FieldGeometry::vsss(),
            frame_dt,
            half_secs,
            teams,
            live: false,
            frames: Vec::new(),
        }
    }

    /// An empty timeline with the teams and clock of `m`.
    pub fn for_match(m: &mut Match) -> Timeline {
        let teams = TeamNames {
            yellow: m.team(TeamColor::Yellow).name().to_string(),
            blue: m.team(TeamColor::Blue).name().to_string(),
        };
        let config = *m.referee().config();
        Timeline::new(teams, config.frame_dt, config.half_secs)
    }

    /// The frame `m` is at, then up to `steps` more as the match plays on (fewer if full time
    /// comes first).
    pub fn from_match(m: &mut Match, steps: u64) -> Timeline {
        let mut timeline = Timeline::for_match(m);
        let mut sampler = MatchSampler::new();
        timeline.frames.push(sampler.sample(m));
        for _ in 0..steps {
            if m.finished() {
                break;
            }
            m.step();
            timeline.frames.push(sampler.sample(m));
        }
        timeline
    }

    /// Every change of formation, the first formation of each team included.
    pub fn formation_changes(&self) -> Vec<FormationChange> {
        let mut changes = Vec::new();
        let mut last: Option<Formations> = None;
        for f in &self.frames {
            for team in [TeamColor::Yellow, TeamColor::Blue] {
                let Some(now) = f.formations.of(team) else {
                    continue;
                };
                if last.is_none_or(|l| l.of(team) != Some(now)) {
                    changes.push(FormationChange { frame: f.index, team, formation: now });
                }
            }
            last = Some(f.formations);
        }
        changes
    }

    /// Every referee call, in order.
    pub fn events(&self) -> impl Iterator<Item = &EventView> {
        self.frames.iter().flat_map(|f| f.events.iter())
    }
}

/// Turns a live match into frames, one call per frame played.
#[derive(Clone, Debug, Default)]
pub struct MatchSampler {
    frames: u64,
    events_seen: usize,
}

impl MatchSampler {
    /// A sampler for a match at its first frame.
    pub fn new() -> MatchSampler {
        MatchSampler::default()
    }

    /// The frame `m` is at now, with the referee calls made since the last call.
    pub fn sample(&mut self, m: &mut Match) -> Frame {
        let formations = Formations {
            yellow: Some(m.team_mut(TeamColor::Yellow).formation()),
            blue: Some(m.team_mut(TeamColor::Blue).formation()),
        };
        let referee = m.referee();
        let all = referee.events();
        let events = all.get(self.events_seen..).unwrap_or(&[]).iter().map(EventView::from_event).collect();
        self.events_seen = all.len();
        let parts = FrameParts {
            index: self.frames,
            time: referee.time(),
            half: referee.half(),
            score: [referee.goals(TeamColor::Yellow), referee.goals(TeamColor::Blue)],
            yellow_left: referee.side(TeamColor::Yellow) == field::Side::Left,
            vision: m.raw_frame(),
            formations,
        };
        self.frames += 1;
        Frame::new(parts, events)
    }
}

#[cfg(test)]
mod tests;
