//! The simulator's referee: the match clock, goals, penalties, goal kicks, free balls and
//! kick-offs, robots put back inside the walls, judged with coach-core's rules on what the physics says each frame.
//!
//! The referee sees a [`Snapshot`] (absolute coordinates) after every frame and answers with the
//! [`Restart`] it calls, if any; the match then places both teams with coach-core's placements.
//! Every call is logged as an [`Event`] with its match time. Yellow defends −x in the first half
//! unless configured otherwise; the teams change sides at half time, and the team that did not
//! kick off the first half kicks off the second.

use coach_core::field::{self, Goal, Quadrant, Side, Vec2};
use coach_core::placement::Situation;
use coach_core::rules;
use coach_core::world::{ROBOTS_PER_TEAM, TeamColor};
use serde::Serialize;

/// How the referee runs a match. Times in seconds, lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct RefereeConfig {
    /// Length of each half (VSSS: 300 s).
    pub half_secs: f32,
    /// Length of one frame (vision runs at 60 Hz).
    pub frame_dt: f32,
    /// A ball that stays within [`stuck_radius`](Self::stuck_radius) of one point this long is
    /// stuck: free ball (or a penalty inside a goal area).
    pub stuck_secs: f32,
    /// How far the ball must move to count as progress.
    pub stuck_radius: f32,
    /// Whether yellow defends −x in the first half.
    pub yellow_starts_left: bool,
}

impl Default for RefereeConfig {
    fn default() -> Self {
        RefereeConfig {
            half_secs: 300.0,
            frame_dt: 1.0 / 60.0,
            stuck_secs: 10.0,
            stuck_radius: 0.05,
            yellow_starts_left: true,
        }
    }
}

/// What the referee called.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EventKind {
    /// Play starts from the centre; `kicker` kicks off.
    KickOff {
        /// The team that kicks off.
        kicker: TeamColor,
    },
    /// `scorer` scored.
    Goal {
        /// The team that scored.
        scorer: TeamColor,
    },
    /// A penalty kick against `against`.
    PenaltyKick {
        /// The team that committed the foul.
        against: TeamColor,
    },
    /// A goal kick for `to` (the other team's attack fault).
    GoalKick {
        /// The team that takes it.
        to: TeamColor,
    },
    /// A free ball at the mark of an absolute quadrant (1–4).
    FreeBall {
        /// VSSReferee's quadrant number, absolute frame.
        quadrant: u8,
    },
    /// The teams change sides.
    HalfTime,
    /// A robot found outside the walls was put back on the field.
    RobotPutBack {
        /// Its team.
        team: TeamColor,
        /// Its id.
        id: u8,
    },
    /// The match is over.
    FullTime,
}

/// One call, with the match time it was made at.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Event {
    /// Seconds since kick-off of the first half.
    pub time: f32,
    /// What was called.
    pub kind: EventKind,
}

/// Where everything is after a frame, in absolute coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// The ball's position.
    pub ball: Vec2,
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
    anchor: Vec2,
    still_for: f32,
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
            anchor: Vec2::zeros(),
            still_for: 0.0,
            longest_still: 0.0,
            finished: false,
            events: Vec::new(),
        };
        referee.log(EventKind::KickOff { kicker: TeamColor::Yellow });
        referee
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

    /// Match time, seconds.
    pub fn time(&self) -> f32 {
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

    /// Attack faults called against `color`.
    pub fn attack_faults(&self, color: TeamColor) -> u16 {
        self.attack_faults[index(color)]
    }

    /// Free balls called.
    pub fn free_balls(&self) -> u16 {
        self.free_balls
    }

    /// The longest time so far that the ball stayed within [`RefereeConfig::stuck_radius`] of one
    /// point without a restart, seconds: at most [`RefereeConfig::stuck_secs`] plus one frame.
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

    fn team_positions(&self, snap: &Snapshot, color: TeamColor) -> (Vec2, [Vec2; ROBOTS_PER_TEAM]) {
        let side = self.side(color);
        let robots = match color {
            TeamColor::Yellow => snap.yellow,
            TeamColor::Blue => snap.blue,
        };
        (side.to_team(snap.ball), robots.map(|p| side.to_team(p)))
    }

    fn restart(&mut self, kicker: Option<TeamColor>, situation: Situation, ball: Vec2) -> Option<Restart> {
        self.anchor = ball;
        self.still_for = 0.0;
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
            self.yellow_side = self.yellow_side.other();
            self.log(EventKind::HalfTime);
            self.log(EventKind::KickOff { kicker: TeamColor::Blue });
            return self.restart(Some(TeamColor::Blue), Situation::KickOff, Vec2::zeros());
        }
        let (yellow_ball, _) = self.team_positions(snap, TeamColor::Yellow);
        if let Some(goal) = rules::goal_entered(yellow_ball) {
            let scorer = if goal == Goal::Opponent { TeamColor::Yellow } else { TeamColor::Blue };
            self.goals[index(scorer)] += 1;
            self.log(EventKind::Goal { scorer });
            self.log(EventKind::KickOff { kicker: scorer.other() });
            return self.restart(Some(scorer.other()), Situation::KickOff, Vec2::zeros());
        }
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            let (ball, robots) = self.team_positions(snap, color);
            if rules::penalty_condition(ball, &robots) {
                return self.call_penalty(color, snap.ball);
            }
            if rules::attack_fault_condition(ball, &robots) {
                self.attack_faults[index(color)] += 1;
                self.log(EventKind::GoalKick { to: color.other() });
                return self.restart(Some(color.other()), Situation::GoalKick, snap.ball);
            }
        }
        let escaped = !field::in_playing_field(snap.ball)
            && !field::in_goal(snap.ball, Goal::Own)
            && !field::in_goal(snap.ball, Goal::Opponent);
        if (snap.ball - self.anchor).norm() > self.config.stuck_radius && !escaped {
            self.anchor = snap.ball;
            self.still_for = 0.0;
            return None;
        }
        self.still_for += self.config.frame_dt;
        self.longest_still = self.longest_still.max(self.still_for);
        if self.still_for < self.config.stuck_secs && !escaped {
            return None;
        }
        for color in [TeamColor::Yellow, TeamColor::Blue] {
            let (ball, _) = self.team_positions(snap, color);
            let (_, attackers) = self.team_positions(snap, color.other());
            let attackers_in_area =
                rules::robots_in_area(&attackers.map(|p| -p), Goal::Own) > 0 && field::in_goal_area(ball, Goal::Own);
            if field::in_goal_area(ball, Goal::Own) && !attackers_in_area {
                return self.call_penalty(color, snap.ball);
            }
        }
        let quadrant = Quadrant::of(snap.ball);
        self.free_balls += 1;
        self.log(EventKind::FreeBall { quadrant: quadrant.number() });
        self.restart(None, Situation::FreeBall(quadrant), quadrant.free_ball_mark())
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

    fn call_penalty(&mut self, against: TeamColor, ball: Vec2) -> Option<Restart> {
        self.penalties[index(against)] += 1;
        self.log(EventKind::PenaltyKick { against });
        self.restart(Some(against.other()), Situation::PenaltyKick, ball)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> RefereeConfig {
        RefereeConfig { half_secs: 2.0, ..RefereeConfig::default() }
    }

    fn snapshot(ball: Vec2) -> Snapshot {
        Snapshot {
            ball,
            yellow: [Vec2::new(-0.3, 0.3), Vec2::new(-0.3, 0.0), Vec2::new(-0.3, -0.3)],
            blue: [Vec2::new(0.3, 0.3), Vec2::new(0.3, 0.0), Vec2::new(0.3, -0.3)],
        }
    }

    #[test]
    fn a_goal_is_counted_and_the_conceding_team_kicks_off() {
        let mut r = Referee::new(config());
        let restart = r.observe(&snapshot(Vec2::new(0.80, 0.0)));
        assert_eq!(restart, Some(Restart { kicker: Some(TeamColor::Blue), situation: Situation::KickOff }));
        assert_eq!(r.goals(TeamColor::Yellow), 1);
        assert_eq!(r.events()[1].kind, EventKind::Goal { scorer: TeamColor::Yellow });
    }

    #[test]
    fn sides_change_at_half_time_and_the_match_ends() {
        let mut r = Referee::new(config());
        let mut restarts = Vec::new();
        for i in 0..250 {
            let wiggle = Vec2::new(0.1 * (i % 2) as f32, 0.0);
            if let Some(x) = r.observe(&snapshot(wiggle)) {
                restarts.push(x);
            }
        }
        assert_eq!(restarts, vec![Restart { kicker: Some(TeamColor::Blue), situation: Situation::KickOff }]);
        assert!(r.finished());
        assert_eq!(r.side(TeamColor::Yellow), Side::Right);
        assert!(r.events().iter().any(|e| e.kind == EventKind::HalfTime));
        assert_eq!(r.events().last().unwrap().kind, EventKind::FullTime);
        assert_eq!(r.time_left(), 0.0);
        let mut r2 = Referee::new(config());
        for _ in 0..130 {
            r2.observe(&snapshot(Vec2::zeros()));
        }
        assert_eq!(r2.side(TeamColor::Yellow), Side::Right);
        assert_eq!(
            r2.observe(&snapshot(Vec2::new(0.80, 0.0))).unwrap().kicker,
            Some(TeamColor::Yellow),
            "yellow now defends +x and conceded"
        );
        assert_eq!(r2.goals(TeamColor::Blue), 1);
    }

    #[test]
    fn two_defenders_in_the_area_with_the_ball_is_a_penalty() {
        let mut r = Referee::new(config());
        let mut s = snapshot(Vec2::new(-0.70, 0.0));
        s.yellow[0] = Vec2::new(-0.72, 0.1);
        s.yellow[1] = Vec2::new(-0.66, -0.1);
        let restart = r.observe(&s).unwrap();
        assert_eq!(restart, Restart { kicker: Some(TeamColor::Blue), situation: Situation::PenaltyKick });
        assert_eq!(r.penalties(TeamColor::Yellow), 1);
    }

    #[test]
    fn two_attackers_in_the_opponent_area_give_a_goal_kick() {
        let mut r = Referee::new(config());
        let mut s = snapshot(Vec2::new(0.70, 0.0));
        s.yellow[0] = Vec2::new(0.66, 0.1);
        s.yellow[1] = Vec2::new(0.66, -0.1);
        s.blue = [Vec2::new(0.2, 0.0), Vec2::new(0.2, 0.3), Vec2::new(0.2, -0.3)];
        let restart = r.observe(&s).unwrap();
        assert_eq!(restart, Restart { kicker: Some(TeamColor::Blue), situation: Situation::GoalKick });
        assert_eq!(r.attack_faults(TeamColor::Yellow), 1);
    }

    #[test]
    fn a_stuck_ball_is_a_free_ball_at_its_quadrant_mark() {
        let mut r = Referee::new(RefereeConfig { half_secs: 100.0, ..RefereeConfig::default() });
        let s = snapshot(Vec2::new(-0.2, -0.5));
        r.observe(&s);
        let mut restart = None;
        let mut frames = 0;
        while restart.is_none() && frames < 2000 {
            restart = r.observe(&s);
            frames += 1;
        }
        assert_eq!(restart.unwrap().situation, Situation::FreeBall(Quadrant::Three));
        assert!((frames as f32 / 60.0 - 10.0).abs() < 0.1, "after 10 s: {frames}");
        assert_eq!(r.free_balls(), 1);
        assert!((r.longest_stall_secs() - 10.0).abs() < 0.05, "stalled {} s", r.longest_stall_secs());
    }

    #[test]
    fn robots_outside_the_walls_are_put_back() {
        let mut r = Referee::new(config());
        let mut s = snapshot(Vec2::zeros());
        assert!(r.put_back_strays(&s).is_empty());
        s.blue[2] = Vec2::new(0.2, 0.75);
        s.yellow[0] = Vec2::new(-0.80, 0.0);
        let strays = r.put_back_strays(&s);
        assert_eq!(strays, vec![(TeamColor::Blue, 2, Vec2::new(0.2, 0.55))], "a robot in its goal is not a stray");
        assert_eq!(r.events().last().unwrap().kind, EventKind::RobotPutBack { team: TeamColor::Blue, id: 2 });
    }

    #[test]
    fn a_ball_stuck_in_a_goal_area_is_a_penalty_against_its_defenders() {
        let mut r = Referee::new(RefereeConfig { half_secs: 100.0, ..RefereeConfig::default() });
        let s = snapshot(Vec2::new(0.70, 0.3));
        let mut restart = None;
        for _ in 0..700 {
            restart = restart.or(r.observe(&s));
        }
        assert_eq!(restart.unwrap(), Restart { kicker: Some(TeamColor::Yellow), situation: Situation::PenaltyKick });
    }
}
