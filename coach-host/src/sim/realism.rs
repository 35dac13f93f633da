//! How much a match plays like the league's: the figures that tell our simulator apart from
//! FIRASim + VSSReferee when they drift (penalties scored, goals straight after restarts, a ball
//! faster than any robot), gathered while a match runs and summarised over many.
//!
//! Times are the referee's match time, which runs only while the ball is in play, so goal rates
//! per 300 s of play compare with the league's halves. Speeds are the physics' own (no vision
//! noise), taken after every frame.
//!
//! ```
//! use coach_host::sim::realism::{Realism, RealismTracker};
//! let mut t = RealismTracker::default();
//! t.observe_speeds(0.8, [0.5, 1.1, 0.0, 0.0, 0.0, 0.0]);
//! let r: Realism = t.finish(&[], 300.0);
//! assert_eq!(r.robot_speed_max, 1.1);
//! assert_eq!(r.penalty_kicks, 0);
//! ```

use serde::{Deserialize, Serialize};

use super::referee::{Event, EventKind};

/// A goal this soon after a penalty kick (s of play) counts as the penalty's.
pub const PENALTY_GOAL_WINDOW: f32 = 10.0;

/// A goal this soon after any restart (s of play) counts as a restart goal.
pub const RESTART_GOAL_WINDOW: f32 = 5.0;

/// The realism figures of one match.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Realism {
    /// Penalty kicks called, both teams.
    pub penalty_kicks: u16,
    /// Goals scored within [`PENALTY_GOAL_WINDOW`] of a penalty kick, by the kicking team.
    pub penalty_goals: u16,
    /// Goals scored within [`RESTART_GOAL_WINDOW`] of any restart (kick-off, penalty, goal kick,
    /// free ball).
    pub restart_goals_5s: u16,
    /// The ball's highest speed, m/s.
    pub ball_speed_max: f32,
    /// The highest speed of any robot, m/s.
    pub robot_speed_max: f32,
    /// Seconds the ball was in play.
    pub play_seconds: f32,
}

/// Gathers a match's speeds frame by frame; the rest comes from the referee's log at the end.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RealismTracker {
    ball_speed_max: f32,
    robot_speed_max: f32,
}

impl RealismTracker {
    /// Takes one frame's ball speed and robot speeds (m/s); non-finite values are ignored.
    pub fn observe_speeds(&mut self, ball: f32, robots: [f32; 6]) {
        if ball.is_finite() {
            self.ball_speed_max = self.ball_speed_max.max(ball);
        }
        for s in robots.into_iter().filter(|s| s.is_finite()) {
            self.robot_speed_max = self.robot_speed_max.max(s);
        }
    }

    /// The match's figures from the referee's `events` and the seconds of play.
    pub fn finish(&self, events: &[Event], play_seconds: f32) -> Realism {
        let mut r = Realism {
            ball_speed_max: self.ball_speed_max,
            robot_speed_max: self.robot_speed_max,
            play_seconds,
            ..Realism::default()
        };
        let mut last_restart: Option<f32> = None;
        let mut last_penalty: Option<(f32, coach_core::world::TeamColor)> = None;
        for e in events {
            match e.kind {
                EventKind::PenaltyKick { against, .. } => {
                    r.penalty_kicks += 1;
                    last_penalty = Some((e.time, against.other()));
                    last_restart = Some(e.time);
                }
                EventKind::KickOff { .. } | EventKind::GoalKick { .. } | EventKind::FreeBall { .. } => {
                    last_restart = Some(e.time);
                }
                EventKind::Goal { scorer } => {
                    if last_restart.is_some_and(|t| e.time - t <= RESTART_GOAL_WINDOW) {
                        r.restart_goals_5s += 1;
                    }
                    if last_penalty.is_some_and(|(t, kicker)| kicker == scorer && e.time - t <= PENALTY_GOAL_WINDOW) {
                        r.penalty_goals += 1;
                    }
                    last_penalty = None;
                }
                EventKind::HalfTime => last_penalty = None,
                EventKind::RobotPutBack { .. } | EventKind::PlacementRefused { .. } | EventKind::FullTime => {}
            }
        }
        r
    }
}

/// Realism figures over several matches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RealismSummary {
    /// Matches summarised.
    pub matches: usize,
    /// Goals, both teams, per 300 s of play.
    pub goals_per_300s: f64,
    /// The larger team's goals per 300 s of play.
    pub top_team_goals_per_300s: f64,
    /// Penalty kicks per match, both teams.
    pub penalty_kicks_per_match: f64,
    /// Share of penalty kicks that were scored within [`PENALTY_GOAL_WINDOW`].
    pub penalty_scored_share: f64,
    /// Share of goals that came within [`RESTART_GOAL_WINDOW`] of a restart.
    pub restart_goal_share: f64,
    /// The highest ball speed in any match, m/s.
    pub ball_speed_max: f32,
    /// The highest robot speed in any match, m/s.
    pub robot_speed_max: f32,
    /// Mean seconds of play per match.
    pub play_seconds: f64,
}

impl RealismSummary {
    /// Summarises matches given as (goals yellow, goals blue, realism).
    pub fn of(matches: &[(u16, u16, Realism)]) -> RealismSummary {
        let n = matches.len();
        if n == 0 {
            return RealismSummary::default();
        }
        let sum = |f: &dyn Fn(&(u16, u16, Realism)) -> f64| matches.iter().map(f).sum::<f64>();
        let play = sum(&|m| f64::from(m.2.play_seconds)).max(1e-9);
        let goals = sum(&|m| f64::from(m.0) + f64::from(m.1));
        let (yellow, blue) = (sum(&|m| f64::from(m.0)), sum(&|m| f64::from(m.1)));
        let kicks = sum(&|m| f64::from(m.2.penalty_kicks));
        RealismSummary {
            matches: n,
            goals_per_300s: goals * 300.0 / play,
            top_team_goals_per_300s: yellow.max(blue) * 300.0 / play,
            penalty_kicks_per_match: kicks / n as f64,
            penalty_scored_share: if kicks > 0.0 { sum(&|m| f64::from(m.2.penalty_goals)) / kicks } else { 0.0 },
            restart_goal_share: if goals > 0.0 { sum(&|m| f64::from(m.2.restart_goals_5s)) / goals } else { 0.0 },
            ball_speed_max: matches.iter().map(|m| m.2.ball_speed_max).fold(0.0, f32::max),
            robot_speed_max: matches.iter().map(|m| m.2.robot_speed_max).fold(0.0, f32::max),
            play_seconds: play / n as f64,
        }
    }
}

impl core::fmt::Display for RealismSummary {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "goals per 300 s of play {:.2} (top team {:.2}); penalty kicks per match {:.2}, {:.0} % scored; goals within 5 s of a restart {:.0} %; top speeds ball {:.2} m/s, robots {:.2} m/s; play {:.0} s a match",
            self.goals_per_300s,
            self.top_team_goals_per_300s,
            self.penalty_kicks_per_match,
            100.0 * self.penalty_scored_share,
            100.0 * self.restart_goal_share,
            self.ball_speed_max,
            self.robot_speed_max,
            self.play_seconds,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::referee::FoulCause;
    use coach_core::world::TeamColor::{Blue, Yellow};

    fn at(time: f32, kind: EventKind) -> Event {
        Event { time, kind }
    }

    #[test]
    fn goals_are_attributed_to_the_restart_and_penalty_before_them() {
        let events = [
            at(0.0, EventKind::KickOff { kicker: Yellow }),
            at(3.0, EventKind::Goal { scorer: Yellow }),
            at(3.0, EventKind::KickOff { kicker: Blue }),
            at(20.0, EventKind::PenaltyKick { against: Blue, cause: FoulCause::Crowding }),
            at(27.0, EventKind::Goal { scorer: Yellow }),
            at(27.0, EventKind::KickOff { kicker: Blue }),
            at(40.0, EventKind::PenaltyKick { against: Yellow, cause: FoulCause::StuckBall }),
            at(41.0, EventKind::Goal { scorer: Yellow }),
            at(41.0, EventKind::KickOff { kicker: Blue }),
            at(60.0, EventKind::Goal { scorer: Blue }),
        ];
        let r = RealismTracker::default().finish(&events, 70.0);
        assert_eq!(r.penalty_kicks, 2);
        assert_eq!(r.penalty_goals, 1, "the 41 s goal was scored against the penalty's kicker");
        assert_eq!(r.restart_goals_5s, 2, "3 s after the kick-off and 1 s after the penalty");
        assert_eq!(r.play_seconds, 70.0);
    }

    #[test]
    fn non_finite_speeds_are_ignored() {
        let mut t = RealismTracker::default();
        t.observe_speeds(f32::NAN, [f32::INFINITY, 0.3, 0.0, 0.0, 0.0, 0.0]);
        t.observe_speeds(0.4, [0.0; 6]);
        let r = t.finish(&[], 1.0);
        assert_eq!((r.ball_speed_max, r.robot_speed_max), (0.4, 0.3));
    }

    #[test]
    fn the_summary_rates_goals_per_300_seconds_of_play() {
        let r = Realism {
            penalty_kicks: 4,
            penalty_goals: 1,
            restart_goals_5s: 2,
            play_seconds: 600.0,
            ..Realism::default()
        };
        let s = RealismSummary::of(&[(6, 2, r), (2, 2, r)]);
        assert_eq!(s.matches, 2);
        assert!((s.goals_per_300s - 3.0).abs() < 1e-9, "12 goals in 1200 s of play");
        assert!((s.top_team_goals_per_300s - 2.0).abs() < 1e-9, "yellow's 8");
        assert!((s.penalty_scored_share - 0.25).abs() < 1e-9);
        assert!((s.restart_goal_share - 4.0 / 12.0).abs() < 1e-9);
        assert_eq!(RealismSummary::of(&[]), RealismSummary::default());
    }
}
