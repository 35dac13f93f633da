//! The simulator's referee, after VSSReferee (2862742) as it judges a 3 v 3 match: the match
//! clock, goals, the crowding fouls, the stuck ball, kick-offs, and robots put back inside the
//! walls, judged on what the physics says each frame.
//!
//! The referee sees a [`Snapshot`] (absolute coordinates) after every frame and answers with the
//! [`Restart`] it calls, if any; the match then places both teams with coach-core's placements
//! (refused and replaced by the referee's own when two robots would stand too close, see
//! [`super::judging`]). Every call is logged as an [`Event`] with its match time.
//!
//! **As VSSReferee does:**
//! - The clock runs only while the ball is in play: a half is 300 s of play.
//! - Goals and the crowding fouls are judged per play in a goal area ([`super::area_play`]): two
//!   robots of a team in its own area with the ball is a penalty kick, two in the opponent's a
//!   goal kick, called after 3 s of it or when the ball leaves the area; a goal scored in a play
//!   marked for a penalty stands, one marked for a goal kick does not.
//! - A ball slower than 0.1 m/s for 5 s is stuck (the count restarts when it crosses an area's
//!   edge): a free ball at its quadrant's mark, or inside a goal area a penalty kick against the
//!   defenders unless both teams have a robot within 0.1125 m of it.
//! - The team that conceded kicks off.
//!
//! **Deliberate differences** (each a configuration or a fact of a simulator without people):
//! - The teams change sides at half time, as the rules say ([`RefereeConfig::swap_sides_at_half`];
//!   VSSReferee never swaps, and `coach sim-server` turns this off to play like it).
//! - Yellow kicks off the first half and blue the second (VSSReferee draws the first at random).
//! - Play resumes the frame after a restart is placed: VSSReferee's 4 s (8 s after a goal) of
//!   placement and 4 s of STOP pass in no time, which the clock does not count anyway.
//! - A ball that leaves the field (squeezed over a wall) is a free ball at once, and a robot
//!   outside the walls is put back; VSSReferee has neither.
//! - Ball speeds are the physics' own; VSSReferee estimates them from vision with a Kalman filter.
//! - No overtime or shoot-out: a match is two halves.

use coach_core::field::{self, Goal, Quadrant, Side, Vec2};
use coach_core::placement::Situation;
use coach_core::rules;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use serde::Serialize;

use super::area_play::{AreaPlay, AreaSight, Verdict};

mod events;

pub use events::{Event, EventKind, FoulCause};

/// How the referee runs a match. Times in seconds, lengths in metres, speeds in m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
#[serde(default)]
pub struct RefereeConfig {
    /// Length of each half, seconds of play (VSSS: 300 s).
    pub half_secs: f32,
    /// Length of one frame (vision runs at 60 Hz).
    pub frame_dt: f32,
    /// A ball slower than [`stuck_speed`](Self::stuck_speed) this long is stuck (VSSReferee: 5 s).
    pub stuck_secs: f32,
    /// The speed below which the ball counts as stopped (VSSReferee: 0.1 m/s).
    pub stuck_speed: f32,
    /// A ball stuck in a goal area is a free ball, not a penalty, when both teams have a robot
    /// this close to it, centre to centre (VSSReferee: 1.5 robot sizes, 0.1125 m).
    pub stuck_contest_radius: f32,
    /// Whether yellow defends −x in the first half.
    pub yellow_starts_left: bool,
    /// Whether the teams change sides at half time (the rules: yes; VSSReferee: no).
    pub swap_sides_at_half: bool,
}

impl Default for RefereeConfig {
    fn default() -> Self {
        RefereeConfig {
            half_secs: 300.0,
            frame_dt: 1.0 / 60.0,
            stuck_secs: 5.0,
            stuck_speed: 0.1,
            stuck_contest_radius: 1.5 * field::ROBOT_SIZE,
            yellow_starts_left: true,
            swap_sides_at_half: true,
        }
    }
}

/// Where everything is after a frame, in absolute coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// The ball's position.
    pub ball: Vec2,
    /// The ball's velocity.
    pub ball_vel: Vec2,
    /// Yellow robots' positions by id.
    pub yellow: [Vec2; ROBOTS_PER_TEAM],
    /// Blue robots' positions by id.
    pub blue: [Vec2; ROBOTS_PER_TEAM],
}

/// A restart the referee calls: each team is placed for `situation` (in its own frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Restart {
    /// The team taking the kick (for a free ball: nobody).
    pub kicker: Option<TeamColor>,
    /// The kind of restart; for a free ball, the quadrant in the absolute frame.
    pub situation: Situation,
}

/// The referee of one match.
#[derive(Clone, Debug)]
pub struct Referee {
    config: RefereeConfig,
    frames: u64,
    time: f32,
    half: u8,
    yellow_side: Side,
    goals: [u16; 2],
    penalties: [u16; 2],
    attack_faults: [u16; 2],
    free_balls: u16,
    /// Play in the goal area in front of the −x goal, then the +x goal.
    areas: [AreaPlay; 2],
    still_for: f32,
    still_in_area: Option<usize>,
    longest_still: f32,
    finished: bool,
    events: Vec<Event>,
}

fn index(color: TeamColor) -> usize {
    match color {
        TeamColor::Yellow => 0,
        TeamColor::Blue => 1,
    }
}

/// The absolute goals, −x first.
const GOALS: [Goal; 2] = [Goal::Own, Goal::Opponent];

impl Referee {
    /// A referee at the first kick-off (yellow kicks off), which it logs.
    pub fn new(config: RefereeConfig) -> Referee {
        let yellow_side = if config.yellow_starts_left { Side::Left } else { Side::Right };
        let mut referee = Referee {
            config,
            frames: 0,
            time: 0.0,
            half: 1,
            yellow_side,
            goals: [0; 2],
            penalties: [0; 2],
            attack_faults: [0; 2],
            free_balls: 0,
            areas: [AreaPlay::default(); 2],
            still_for: 0.0,
            still_in_area: None,
            longest_still: 0.0,
            finished: false,
            events: Vec::new(),
        };
        referee.log(EventKind::KickOff { kicker: TeamColor::Yellow });
        referee
    }

    /// A referee taking over a match in play from what anyone watching it knows: `frames` frames
    /// of play gone (which sets the clock; the half is the one they fall in), yellow defending
    /// `yellow_side`, and `goals` scored by yellow and blue. The foul timers, the counts of
    /// penalties and faults and the log start empty, as if play had just restarted.
    pub fn resumed(config: RefereeConfig, frames: u64, yellow_side: Side, goals: [u16; 2]) -> Referee {
        let mut referee = Referee::new(config);
        let per_half = referee.frames_per_half();
        referee.frames = frames.min(2 * per_half - 1);
        referee.time = (referee.frames as f64 * f64::from(config.frame_dt)) as f32;
        referee.half = if referee.frames >= per_half { 2 } else { 1 };
        referee.yellow_side = yellow_side;
        referee.goals = goals;
        referee.events.clear();
        referee
    }

    /// Frames of play so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    fn log(&mut self, kind: EventKind) {
        self.events.push(Event { time: self.time, kind });
    }

    /// The side `color` defends now.
    pub fn side(&self, color: TeamColor) -> Side {
        match color {
            TeamColor::Yellow => self.yellow_side,
            TeamColor::Blue => self.yellow_side.other(),
        }
    }

    /// The team defending the goal at −x (`area` 0) or +x (`area` 1).
    fn defender_of(&self, area: usize) -> TeamColor {
        let left = if area == 0 { Side::Left } else { Side::Right };
        if self.yellow_side == left { TeamColor::Yellow } else { TeamColor::Blue }
    }

    /// Match time: seconds of play since the first kick-off.
    pub fn time(&self) -> f32 {
        self.time
    }

    /// Seconds the ball has been in play: the match clock, which stops while play is stopped.
    pub fn play_seconds(&self) -> f32 {
        self.time
    }

    /// Frames in one half (at least one).
    pub fn frames_per_half(&self) -> u64 {
        ((f64::from(self.config.half_secs) / f64::from(self.config.frame_dt)).round() as u64).max(1)
    }

    /// The half being played: 1 or 2.
    pub fn half(&self) -> u8 {
        self.half
    }

    /// Fraction of the whole match still to play.
    pub fn time_left(&self) -> f32 {
        (1.0 - self.time / (2.0 * self.config.half_secs)).clamp(0.0, 1.0)
    }

    /// Goals scored by `color`.
    pub fn goals(&self, color: TeamColor) -> u16 {
        self.goals[index(color)]
    }

    /// Penalties called against `color`.
    pub fn penalties(&self, color: TeamColor) -> u16 {
        self.penalties[index(color)]
    }

    /// Attack faults (goal kicks against) called against `color`.
    pub fn attack_faults(&self, color: TeamColor) -> u16 {
        self.attack_faults[index(color)]
    }

    /// Free balls called.
    pub fn free_balls(&self) -> u16 {
        self.free_balls
    }

    /// The longest time so far that the ball stayed slower than [`RefereeConfig::stuck_speed`]
    /// without a restart, seconds: at most [`RefereeConfig::stuck_secs`] plus one frame.
    pub fn longest_stall_secs(&self) -> f32 {
        self.longest_still
    }

    /// Whether full time has been called.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// Every call so far.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The configuration.
    pub fn config(&self) -> &RefereeConfig {
        &self.config
    }

    /// Logs that a restart's placements were refused for the robots `a` and `b` (team, id).
    pub fn refuse_placement(&mut self, a: (TeamColor, usize), b: (TeamColor, usize)) {
        self.log(EventKind::PlacementRefused { team_a: a.0, id_a: a.1 as u8, team_b: b.0, id_b: b.1 as u8 });
    }

    fn restart(&mut self, kicker: Option<TeamColor>, situation: Situation) -> Option<Restart> {
        self.still_for = 0.0;
        self.still_in_area = None;
        self.areas.iter_mut().for_each(AreaPlay::reset);
        Some(Restart { kicker, situation })
    }

    /// Judges the frame that just ended and says what restart, if any, play resumes with.
    pub fn observe(&mut self, snap: &Snapshot) -> Option<Restart> {
        if self.finished {
            return None;
        }
        self.frames += 1;
        self.time = (self.frames as f64 * f64::from(self.config.frame_dt)) as f32;
        if self.frames >= self.frames_per_half() * u64::from(self.half) {
            if self.half >= 2 {
                self.finished = true;
                self.log(EventKind::FullTime);
                return None;
            }
            self.half = 2;
            if self.config.swap_sides_at_half {
                self.yellow_side = self.yellow_side.other();
            }
            self.log(EventKind::HalfTime);
            self.log(EventKind::KickOff { kicker: TeamColor::Blue });
            return self.restart(Some(TeamColor::Blue), Situation::KickOff);
        }
        for area in 0..2 {
            if let Some(restart) = self.judge_area(area, snap) {
                return Some(restart);
            }
        }
        let escaped = !field::in_playing_field(snap.ball)
            && !field::in_goal(snap.ball, Goal::Own)
            && !field::in_goal(snap.ball, Goal::Opponent);
        if escaped {
            return self.free_ball(snap.ball);
        }
        self.judge_stuck(snap)
    }

    fn judge_area(&mut self, area: usize, snap: &Snapshot) -> Option<Restart> {
        let goal = GOALS[area];
        let defender = self.defender_of(area);
        let (own, other) = match defender {
            TeamColor::Yellow => (snap.yellow, snap.blue),
            TeamColor::Blue => (snap.blue, snap.yellow),
        };
        let ball_in_goal = rules::goal_entered(snap.ball) == Some(goal);
        let sight = AreaSight {
            ball_in_area: field::in_goal_area(snap.ball, goal) && !ball_in_goal,
            ball_in_goal,
            defenders: rules::robots_in_area(&own, goal),
            attackers: rules::robots_in_area(&other, goal),
        };
        match self.areas[area].observe(sight, self.config.frame_dt)? {
            Verdict::Goal => {
                let scorer = defender.other();
                self.goals[index(scorer)] += 1;
                self.log(EventKind::Goal { scorer });
                self.log(EventKind::KickOff { kicker: defender });
                self.restart(Some(defender), Situation::KickOff)
            }
            Verdict::PenaltyKick(called) => self.call_penalty(defender, called.into()),
            Verdict::GoalKick(called) => {
                self.attack_faults[index(defender.other())] += 1;
                self.log(EventKind::GoalKick { to: defender, cause: called.into() });
                self.restart(Some(defender), Situation::GoalKick)
            }
        }
    }

    fn judge_stuck(&mut self, snap: &Snapshot) -> Option<Restart> {
        let in_area = (0..2).find(|&a| field::in_goal_area(snap.ball, GOALS[a]));
        let slow = snap.ball_vel.norm() <= self.config.stuck_speed;
        if !slow || in_area != self.still_in_area {
            self.still_for = 0.0;
            self.still_in_area = in_area;
            return None;
        }
        self.still_for += self.config.frame_dt;
        self.longest_still = self.longest_still.max(self.still_for);
        if self.still_for < self.config.stuck_secs {
            return None;
        }
        if let Some(area) = in_area {
            let radius = self.config.stuck_contest_radius;
            let near = |team: &[Vec2; ROBOTS_PER_TEAM]| team.iter().any(|p| (*p - snap.ball).norm() <= radius);
            if !(near(&snap.yellow) && near(&snap.blue)) {
                return self.call_penalty(self.defender_of(area), FoulCause::StuckBall);
            }
        }
        self.free_ball(snap.ball)
    }

    fn free_ball(&mut self, ball: Vec2) -> Option<Restart> {
        let quadrant = Quadrant::of(ball);
        self.free_balls += 1;
        self.log(EventKind::FreeBall { quadrant: quadrant.number() });
        self.restart(None, Situation::FreeBall(quadrant))
    }

    /// Robots outside the walls (squeezed through by a collision), each with the point inside
    /// the field it is put back at; every one is logged.
    pub fn put_back_strays(&mut self, snap: &Snapshot) -> Vec<(TeamColor, usize, Vec2)> {
        const SLACK: f32 = 0.02;
        let outside = |p: Vec2| {
            let (ax, ay) = (p.x.abs(), p.y.abs());
            ax > field::HALF_LENGTH + field::GOAL_DEPTH + SLACK
                || ay > field::HALF_WIDTH + SLACK
                || (ax > field::HALF_LENGTH + SLACK && ay > field::GOAL_WIDTH / 2.0 + SLACK)
        };
        let mut strays = Vec::new();
        for (color, robots) in [(TeamColor::Yellow, snap.yellow), (TeamColor::Blue, snap.blue)] {
            for (id, p) in robots.iter().enumerate() {
                if outside(*p) || !p.x.is_finite() || !p.y.is_finite() {
                    let back = Vec2::new(p.x.clamp(-0.65, 0.65), p.y.clamp(-0.55, 0.55));
                    let back = if back.x.is_finite() && back.y.is_finite() { back } else { Vec2::zeros() };
                    self.log(EventKind::RobotPutBack { team: color, id: id as u8 });
                    strays.push((color, id, back));
                }
            }
        }
        strays
    }

    fn call_penalty(&mut self, against: TeamColor, cause: FoulCause) -> Option<Restart> {
        self.penalties[index(against)] += 1;
        self.log(EventKind::PenaltyKick { against, cause });
        self.restart(Some(against.other()), Situation::PenaltyKick)
    }
}

#[cfg(test)]
mod tests;
