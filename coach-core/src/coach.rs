//! The coach loop: one vision frame in, three wheel commands out.
//!
//! Each frame a [`Coach`] pushes the frame's features onto its stack; on the first frame, and then
//! every [`CoachConfig::decision_interval`] frames (the paper's 60), it asks its [`Policy`] for a
//! formation; every frame it drives the robots with the role skills of the formation in force.
//!
//! Two ways in, giving the same observations:
//!
//! - [`Coach::tick`], for deployment: observe, decide when due, act, and keep the robots safe.
//!   A frame the vision layer refused stops every robot and changes nothing else; when no valid
//!   frame has come for more than [`CoachConfig::vision_timeout_us`] the robots stay stopped
//!   ([`StopReason::VisionLost`]) until one does. [`Coach::idle`] is for when no frame came at all.
//! - [`Coach::observe`], [`Coach::set_formation`] and [`Coach::act`], for a training environment
//!   that chooses the formation itself.
//!
//! A coach reads no clock and draws no random numbers: time is an input, so the same inputs give
//! bit-identical outputs (provided its policy is deterministic). The work per tick is bounded:
//! one policy call at most, and the skills.
//!
//! ```
//! use coach_core::coach::{Coach, CoachConfig};
//! use coach_core::formation::Formation;
//! use coach_core::observation::MatchInfo;
//! use coach_core::policy::FixedPolicy;
//! use coach_core::skills::TeamSkills;
//! use coach_core::world::World;
//! let mut coach = Coach::new(FixedPolicy(Formation::OFFENSIVE), TeamSkills::default(), CoachConfig::default());
//! let out = coach.tick(0, Ok(&World::default()), &MatchInfo::KICK_OFF);
//! assert!(out.decided && out.stopped.is_none());
//! assert_eq!(coach.formation(), Formation::OFFENSIVE);
//! let out = coach.tick(16_667, Ok(&World::default()), &MatchInfo::KICK_OFF);
//! assert!(!out.decided);
//! ```

use core::fmt;

use serde::{Deserialize, Serialize};

use crate::formation::Formation;
use crate::observation::{self, FRAME_DIM, MatchInfo, Observation, ObservationStack};
use crate::policy::{Decision, Policy, PolicyError};
use crate::robot::WheelSpeeds;
use crate::skills::TeamSkills;
use crate::world::{ROBOTS_PER_TEAM, World, WorldError};

/// Longest time without a valid frame before the robots are stopped, microseconds.
pub const VISION_TIMEOUT_US: u64 = 100_000;
/// Frames between two decisions (the paper: one every 60 frames).
pub const DECISION_INTERVAL: usize = 60;

const _: () = assert!(DECISION_INTERVAL <= u32::MAX as usize);

/// How a coach paces its decisions and guards against lost vision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CoachConfig {
    /// Valid frames from one decision to the next; 0 counts as 1 (a decision every frame).
    pub decision_interval: u32,
    /// Longest time without a valid frame before the robots are stopped, microseconds.
    pub vision_timeout_us: u64,
    /// The formation in force before the first decision and after a reset.
    pub initial_formation: Formation,
}

impl Default for CoachConfig {
    fn default() -> Self {
        CoachConfig {
            decision_interval: DECISION_INTERVAL as u32,
            vision_timeout_us: VISION_TIMEOUT_US,
            initial_formation: Formation::BALANCED,
        }
    }
}

/// Why a tick stopped the robots.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// The vision layer refused this frame.
    InvalidFrame(WorldError),
    /// No valid frame for longer than the vision timeout (or none yet).
    VisionLost,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::InvalidFrame(e) => write!(f, "frame refused: {e}"),
            StopReason::VisionLost => write!(f, "no valid vision frame within the timeout"),
        }
    }
}

/// What one tick did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TickOutput {
    /// The formation in force after this tick.
    pub formation: Formation,
    /// The wheel commands for robots 0, 1 and 2.
    pub wheels: [WheelSpeeds; ROBOTS_PER_TEAM],
    /// Whether a decision was due and the policy was asked.
    pub decided: bool,
    /// The policy's decision, when it was asked and answered.
    pub decision: Option<Decision>,
    /// The policy's error, when it was asked and failed (the formation in force is kept).
    pub policy_error: Option<PolicyError>,
    /// Why the robots were stopped, if they were.
    pub stopped: Option<StopReason>,
}

/// Counts of what a coach has done since it was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CoachStats {
    /// Decisions the policy made.
    pub decisions: u64,
    /// Decisions due on which the policy failed.
    pub policy_errors: u64,
    /// Frames the vision layer refused.
    pub invalid_frames: u64,
    /// Times valid vision was lost for longer than the timeout.
    pub vision_losses: u64,
}

/// The coach: a policy, the role skills, and the frame stack between them.
#[derive(Clone, Debug)]
pub struct Coach<P: Policy> {
    policy: P,
    skills: TeamSkills,
    stack: ObservationStack,
    config: CoachConfig,
    formation: Formation,
    /// Valid frames since the last decision; `None` before the first.
    frames_since_decision: Option<u32>,
    /// Latest time seen; time never runs backwards from it.
    clock_us: Option<u64>,
    last_valid_us: Option<u64>,
    vision_ok: bool,
    last_wheels: [WheelSpeeds; ROBOTS_PER_TEAM],
    stats: CoachStats,
}

impl<P: Policy> Coach<P> {
    /// A coach that has seen nothing yet.
    pub fn new(policy: P, skills: TeamSkills, config: CoachConfig) -> Self {
        Coach {
            policy,
            skills,
            stack: ObservationStack::new([0.0; FRAME_DIM]),
            config,
            formation: config.initial_formation,
            frames_since_decision: None,
            clock_us: None,
            last_valid_us: None,
            vision_ok: false,
            last_wheels: [WheelSpeeds::STOP; ROBOTS_PER_TEAM],
            stats: CoachStats::default(),
        }
    }

    /// A new match or half: forgets the frames, puts back the initial formation, resets the policy,
    /// and decides again on the next frame. The vision clock and the stats carry on.
    pub fn reset(&mut self) {
        self.stack.clear();
        self.formation = self.config.initial_formation;
        self.frames_since_decision = None;
        self.last_wheels = [WheelSpeeds::STOP; ROBOTS_PER_TEAM];
        self.policy.reset();
    }

    /// Whether the next valid frame brings a decision.
    pub fn decision_due(&self) -> bool {
        let interval = self.config.decision_interval.max(1);
        !matches!(self.frames_since_decision, Some(n) if n.saturating_add(1) < interval)
    }

    /// The observation the policy would be given if the next valid frame were `world` and
    /// `info`, or `None` when that frame brings no decision. Changes nothing: a training
    /// environment reads it to choose the formation that frame's decision will put in force.
    pub fn preview(&self, world: &World, info: &MatchInfo) -> Option<Observation> {
        if !self.decision_due() {
            return None;
        }
        let mut stack = self.stack.clone();
        stack.push(observation::frame_features(world, info, self.formation));
        observation::stacked(&stack)
    }

    /// Pushes the frame's features; returns the stacked observation when a decision is due (the
    /// first frame, then every `decision_interval` frames).
    pub fn observe(&mut self, world: &World, info: &MatchInfo) -> Option<Observation> {
        self.stack.push(observation::frame_features(world, info, self.formation));
        let interval = self.config.decision_interval.max(1);
        let since = match self.frames_since_decision {
            Some(n) if n.saturating_add(1) < interval => n + 1,
            _ => 0,
        };
        self.frames_since_decision = Some(since);
        if since == 0 { observation::stacked(&self.stack) } else { None }
    }

    /// Puts `formation` in force.
    pub fn set_formation(&mut self, formation: Formation) {
        self.formation = formation;
    }

    /// The role skills' wheel commands for the formation in force.
    pub fn act(&self, world: &World) -> [WheelSpeeds; ROBOTS_PER_TEAM] {
        self.skills.commands(world, self.formation).map(WheelSpeeds::sanitized)
    }

    /// One frame: `world` is the validated frame, or why the vision layer refused it. Observes,
    /// asks the policy when a decision is due, and acts.
    ///
    /// A refused frame stops every robot and leaves the stack and the formation as they were. A
    /// policy error keeps the formation in force. A `now_us` earlier than one already seen counts
    /// as no time passed.
    pub fn tick(&mut self, now_us: u64, world: Result<&World, WorldError>, info: &MatchInfo) -> TickOutput {
        let now = self.advance_clock(now_us);
        let world = match world {
            Ok(world) => world,
            Err(e) => {
                self.stats.invalid_frames = self.stats.invalid_frames.saturating_add(1);
                let reason = if self.check_vision(now) { StopReason::InvalidFrame(e) } else { StopReason::VisionLost };
                return self.stopped(reason);
            }
        };
        self.last_valid_us = Some(now);
        self.vision_ok = true;
        let mut out = TickOutput {
            formation: self.formation,
            wheels: [WheelSpeeds::STOP; ROBOTS_PER_TEAM],
            decided: false,
            decision: None,
            policy_error: None,
            stopped: None,
        };
        if let Some(obs) = self.observe(world, info) {
            out.decided = true;
            match self.policy.decide(&obs) {
                Ok(decision) => {
                    self.formation = decision.formation;
                    self.stats.decisions = self.stats.decisions.saturating_add(1);
                    out.decision = Some(decision);
                }
                Err(e) => {
                    self.stats.policy_errors = self.stats.policy_errors.saturating_add(1);
                    out.policy_error = Some(e);
                }
            }
        }
        out.formation = self.formation;
        out.wheels = self.act(world);
        self.last_wheels = out.wheels;
        out
    }

    /// No frame came: nothing is pushed and nothing decided. Until the vision timeout the robots
    /// keep the last commands; after it they are stopped ([`StopReason::VisionLost`]).
    pub fn idle(&mut self, now_us: u64) -> TickOutput {
        let now = self.advance_clock(now_us);
        if !self.check_vision(now) {
            return self.stopped(StopReason::VisionLost);
        }
        TickOutput {
            formation: self.formation,
            wheels: self.last_wheels,
            decided: false,
            decision: None,
            policy_error: None,
            stopped: None,
        }
    }

    fn advance_clock(&mut self, now_us: u64) -> u64 {
        let now = self.clock_us.map_or(now_us, |t| t.max(now_us));
        self.clock_us = Some(now);
        now
    }

    /// Whether valid vision is still fresh at `now`; counts a loss when it has just gone stale.
    fn check_vision(&mut self, now: u64) -> bool {
        let fresh = self.last_valid_us.is_some_and(|t| now.saturating_sub(t) <= self.config.vision_timeout_us);
        if !fresh && self.vision_ok {
            self.vision_ok = false;
            self.stats.vision_losses = self.stats.vision_losses.saturating_add(1);
        }
        fresh
    }

    fn stopped(&mut self, reason: StopReason) -> TickOutput {
        self.last_wheels = [WheelSpeeds::STOP; ROBOTS_PER_TEAM];
        TickOutput {
            formation: self.formation,
            wheels: self.last_wheels,
            decided: false,
            decision: None,
            policy_error: None,
            stopped: Some(reason),
        }
    }

    /// The formation in force.
    pub fn formation(&self) -> Formation {
        self.formation
    }

    /// The policy.
    pub fn policy(&self) -> &P {
        &self.policy
    }

    /// The policy, to change it between ticks.
    pub fn policy_mut(&mut self) -> &mut P {
        &mut self.policy
    }

    /// The role skills.
    pub fn skills(&self) -> &TeamSkills {
        &self.skills
    }

    /// The configuration.
    pub fn config(&self) -> &CoachConfig {
        &self.config
    }

    /// The frames held.
    pub fn stack(&self) -> &ObservationStack {
        &self.stack
    }

    /// Counts of what the coach has done.
    pub fn stats(&self) -> CoachStats {
        self.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Vec2;
    use crate::policy::FixedPolicy;
    use crate::world::{Ball, Robot};
    use proptest::prelude::*;

    const FRAME_US: u64 = 16_667;
    const STOP: [WheelSpeeds; ROBOTS_PER_TEAM] = [WheelSpeeds::STOP; ROBOTS_PER_TEAM];

    fn world_at(t: usize) -> World {
        let s = t as f32 * 0.02;
        let (sin, cos) = (libm::sinf(s), libm::cosf(s));
        World {
            ball: Ball { pos: Vec2::new(0.5 * sin, 0.4 * cos), vel: Vec2::new(0.5 * cos, -0.4 * sin) },
            ours: [
                Some(Robot::at(Vec2::new(-0.6, 0.1 * sin), 0.0)),
                Some(Robot::at(Vec2::new(-0.3 + 0.2 * cos, 0.2), s)),
                if t % 50 < 45 { Some(Robot::at(Vec2::new(0.1, -0.2 + 0.1 * sin), -s)) } else { None },
            ],
            theirs: [Some(Robot::at(Vec2::new(0.6, 0.0), 3.0)), None, Some(Robot::at(Vec2::new(0.3 * sin, 0.3), 1.0))],
        }
    }

    fn info_at(t: usize) -> MatchInfo {
        MatchInfo { goals_for: (t / 200) as u16, goals_against: 1, time_left: 1.0 - t as f32 / 1000.0 }
    }

    /// Picks a formation from the observation's bits, so that any change to it shows; fails on
    /// call number `fail_on`.
    #[derive(Default)]
    struct Hashing {
        calls: u32,
        fail_on: Option<u32>,
        last: Option<Observation>,
    }

    impl Policy for Hashing {
        fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
            self.calls += 1;
            self.last = Some(*obs);
            if self.fail_on == Some(self.calls) {
                return Err(PolicyError::Failed);
            }
            let h = obs.iter().fold(17u32, |h, v| h.wrapping_mul(31) ^ v.to_bits());
            Ok(Decision::without_outputs(Formation::from_index((h % 27) as u8).ok_or(PolicyError::Failed)?))
        }
    }

    fn coach<P: Policy>(policy: P) -> Coach<P> {
        Coach::new(policy, TeamSkills::default(), CoachConfig::default())
    }

    fn run<P: Policy>(c: &mut Coach<P>, frames: core::ops::Range<usize>) -> heapless::Vec<usize, 64> {
        let mut decided = heapless::Vec::new();
        for t in frames {
            let before = c.formation();
            let out = c.tick(t as u64 * FRAME_US, Ok(&world_at(t)), &info_at(t));
            assert_eq!(out.stopped, None);
            if out.decided {
                decided.push(t).unwrap();
            } else {
                assert_eq!(out.formation, before, "the formation holds between decisions");
            }
        }
        decided
    }

    #[test]
    fn decides_on_the_first_frame_then_every_sixtieth() {
        let mut c = coach(Hashing::default());
        assert_eq!(c.formation(), Formation::BALANCED);
        assert_eq!(&run(&mut c, 0..200)[..], &[0, 60, 120, 180]);
        assert_eq!(c.policy().calls, 4);
        assert_eq!(c.stats(), CoachStats { decisions: 4, ..CoachStats::default() });
        let config = CoachConfig { decision_interval: 0, ..CoachConfig::default() };
        let mut every = Coach::new(Hashing::default(), TeamSkills::default(), config);
        assert_eq!(run(&mut every, 0..5).len(), 5);
    }

    #[test]
    fn an_invalid_frame_stops_the_robots_and_changes_nothing() {
        let mut c = coach(FixedPolicy(Formation::OFFENSIVE));
        run(&mut c, 0..10);
        let (len, latest) = (c.stack().len(), c.stack().latest());
        let out = c.tick(10 * FRAME_US, Err(WorldError::BallMissing), &info_at(10));
        assert_eq!(out.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)));
        assert_eq!((out.wheels, out.formation, out.decided), (STOP, Formation::OFFENSIVE, false));
        assert_eq!((c.stack().len(), c.stack().latest()), (len, latest));
        assert_eq!(c.idle(10 * FRAME_US + 1).wheels, STOP, "idle repeats the stop");
        assert_eq!(&run(&mut c, 11..61)[..], &[], "a refused frame does not count toward the next decision");
        assert_eq!(&run(&mut c, 61..62)[..], &[61]);
        assert_eq!(c.stats().invalid_frames, 1);
    }

    #[test]
    fn lost_vision_stops_the_robots_until_frames_return() {
        let mut c = coach(FixedPolicy(Formation::BALANCED));
        assert_eq!(c.idle(0).stopped, Some(StopReason::VisionLost), "no frame yet");
        run(&mut c, 0..10);
        let last_valid = 9 * FRAME_US;
        let moving = c.idle(last_valid + 50_000);
        assert_eq!((moving.stopped, moving.wheels), (None, c.act(&world_at(9))));
        let soon = c.tick(last_valid + VISION_TIMEOUT_US, Err(WorldError::BallMissing), &info_at(10));
        assert_eq!(soon.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)));
        for k in 1..5 {
            let late = c.tick(last_valid + VISION_TIMEOUT_US + k, Err(WorldError::BallMissing), &info_at(10));
            assert_eq!((late.stopped, late.wheels), (Some(StopReason::VisionLost), STOP));
        }
        assert_eq!(c.idle(last_valid + 1_000_000).stopped, Some(StopReason::VisionLost));
        assert_eq!(c.stats().vision_losses, 1);
        let back = c.tick(last_valid + 1_000_001, Ok(&world_at(10)), &info_at(10));
        assert_eq!((back.stopped, back.wheels), (None, c.act(&world_at(10))));
        let backwards = c.tick(0, Err(WorldError::BallMissing), &info_at(11));
        assert_eq!(backwards.stopped, Some(StopReason::InvalidFrame(WorldError::BallMissing)), "no time passed");
        assert_eq!(c.stats().vision_losses, 1);
    }

    #[test]
    fn a_policy_error_keeps_the_formation() {
        let mut c = coach(Hashing { fail_on: Some(2), ..Hashing::default() });
        run(&mut c, 0..60);
        let before = c.formation();
        let out = c.tick(60 * FRAME_US, Ok(&world_at(60)), &info_at(60));
        assert!(out.decided);
        assert_eq!((out.decision, out.policy_error, out.formation), (None, Some(PolicyError::Failed), before));
        assert_eq!(out.wheels, c.act(&world_at(60)));
        assert_eq!((c.stats().decisions, c.stats().policy_errors), (1, 1));
    }

    #[test]
    fn reset_starts_over() {
        let mut c = coach(FixedPolicy(Formation::HEAVILY_OFFENSIVE));
        run(&mut c, 0..30);
        c.reset();
        assert_eq!((c.formation(), c.stack().len()), (Formation::BALANCED, 0));
        assert_eq!(&run(&mut c, 30..31)[..], &[30]);
    }

    #[test]
    fn the_same_frames_give_bit_identical_outputs() {
        let (mut a, mut b) = (coach(Hashing::default()), coach(Hashing::default()));
        for t in 0..500 {
            let w = world_at(t);
            let frame = if t % 37 == 5 { Err(WorldError::BallMissing) } else { Ok(&w) };
            let now = t as u64 * FRAME_US + if (200..210).contains(&t) { 10 * VISION_TIMEOUT_US } else { 0 };
            let (x, y) = (a.tick(now, frame, &info_at(t)), b.tick(now, frame, &info_at(t)));
            assert_eq!(x, y);
            let bits = |o: &TickOutput| o.wheels.map(|w| (w.left.to_bits(), w.right.to_bits()));
            assert_eq!(bits(&x), bits(&y));
        }
        assert_eq!(a.stats(), b.stats());
        assert!(a.stats().decisions >= 8 && a.stats().invalid_frames > 10);
    }

    #[test]
    fn a_fixed_policy_drives_with_that_formations_skills() {
        let skills = TeamSkills::default();
        for f in [Formation::BALANCED, Formation::OFFENSIVE, Formation::HEAVILY_OFFENSIVE, "DDG".parse().unwrap()] {
            let mut c = coach(FixedPolicy(f));
            for t in 0..120 {
                let out = c.tick(t as u64 * FRAME_US, Ok(&world_at(t)), &info_at(t));
                assert_eq!((out.formation, out.wheels), (f, skills.commands(&world_at(t), f)));
            }
        }
    }

    #[test]
    fn observe_and_act_see_what_tick_sees() {
        let (mut deployed, mut trained) = (coach(Hashing::default()), coach(Hashing::default()));
        for t in 0..300 {
            let (w, info) = (world_at(t), info_at(t));
            let out = deployed.tick(t as u64 * FRAME_US, Ok(&w), &info);
            let obs = trained.observe(&w, &info);
            assert_eq!(obs.is_some(), out.decided);
            if let Some(obs) = obs {
                assert_eq!(Some(obs), deployed.policy().last);
                let d = trained.policy_mut().decide(&obs).unwrap();
                trained.set_formation(d.formation);
            }
            assert_eq!((trained.formation(), trained.act(&w)), (out.formation, out.wheels));
        }
    }

    proptest! {
        #[test]
        fn any_sequence_is_safe(steps in proptest::collection::vec((0u8..3, any::<u64>(), 0usize..400), 1..80)) {
            let mut c = coach(Hashing::default());
            for (kind, now, t) in steps {
                let w = world_at(t);
                let out = match kind {
                    0 => c.tick(now, Ok(&w), &info_at(t)),
                    1 => c.tick(now, Err(WorldError::BallMissing), &info_at(t)),
                    _ => c.idle(now),
                };
                prop_assert!(out.wheels.iter().all(|w| w.left.is_finite() && w.right.is_finite()));
                prop_assert!(out.stopped.is_none() || out.wheels == STOP);
                let expected = match kind {
                    0 => out.stopped.is_none(),
                    1 => out.stopped.is_some(),
                    _ => true,
                };
                prop_assert!(expected, "tick kind {} gave {:?}", kind, out.stopped);
            }
        }
    }
}
