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
//! Every way in ([`Coach::preview`] too) first carries the world [`CoachConfig::vision_lead_us`]
//! forward ([`crate::vision_lead`]), so all of them observe and act on the same led world.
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
use crate::vision_lead::lead;
use crate::world::{ROBOTS_PER_TEAM, World, WorldError};

/// Longest time without a valid frame before the robots are stopped, microseconds.
pub const VISION_TIMEOUT_US: u64 = 100_000;
/// Frames between two decisions (the paper: one every 60 frames).
pub const DECISION_INTERVAL: usize = 60;
/// Time from one vision frame to the next at the league's 60 frames a second, microseconds.
pub const FRAME_PERIOD_US: u64 = 16_667;

const _: () = assert!(DECISION_INTERVAL <= u32::MAX as usize);
// Nothing older than the timeout is believed: the vision hold's stand-ins included.
const _: () = assert!(crate::vision_hold::HOLD_US == VISION_TIMEOUT_US);

/// How a coach paces its decisions and guards against lost vision.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct CoachConfig {
    /// Valid frames from one decision to the next; 0 counts as 1 (a decision every frame).
    pub decision_interval: u32,
    /// Longest time without a valid frame before the robots are stopped, microseconds.
    pub vision_timeout_us: u64,
    /// The formation in force before the first decision and after a reset.
    pub initial_formation: Formation,
    /// How late frames reach the coach, microseconds: [`Coach::tick`] carries each world this far
    /// forward ([`vision_lead::lead`](crate::vision_lead::lead)) before it observes and acts on it.
    /// 0, the default, acts on the world as seen.
    #[serde(default)]
    pub vision_lead_us: u64,
}

impl Default for CoachConfig {
    fn default() -> Self {
        CoachConfig {
            decision_interval: DECISION_INTERVAL as u32,
            vision_timeout_us: VISION_TIMEOUT_US,
            initial_formation: Formation::BALANCED,
            vision_lead_us: 0,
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
        self.frames_until_decision() == 1
    }

    /// Valid frames up to and including the one that brings the next decision: 1 when the next
    /// valid frame does, 2 when the one after it does, and so on.
    pub fn frames_until_decision(&self) -> u32 {
        let interval = self.config.decision_interval.max(1);
        match self.frames_since_decision {
            Some(n) => interval.saturating_sub(n).max(1),
            None => 1,
        }
    }

    /// The observation the policy would be given if the next valid frame were `world` and
    /// `info`, or `None` when that frame brings no decision. Changes nothing: a training
    /// environment reads it to choose the formation that frame's decision will put in force.
    pub fn preview(&self, world: &World, info: &MatchInfo) -> Option<Observation> {
        if !self.decision_due() {
            return None;
        }
        let mut stack = self.stack.clone();
        stack.push(observation::frame_features(&self.led(world), info, self.formation));
        observation::stacked(&stack)
    }

    /// Pushes the frame's features; returns the stacked observation when a decision is due (the
    /// first frame, then every `decision_interval` frames).
    pub fn observe(&mut self, world: &World, info: &MatchInfo) -> Option<Observation> {
        let led = self.led(world);
        self.observe_led(&led, info)
    }

    /// The world a coach acts on: `world` carried [`CoachConfig::vision_lead_us`] forward.
    pub fn led(&self, world: &World) -> World {
        self.led_ahead(world, 0)
    }

    /// The world as the coach would act on it `ahead_us` after `world`'s frame: carried
    /// [`CoachConfig::vision_lead_us`] and `ahead_us` forward.
    pub fn led_ahead(&self, world: &World, ahead_us: u64) -> World {
        lead(world, self.config.vision_lead_us.saturating_add(ahead_us))
    }

    fn observe_led(&mut self, world: &World, info: &MatchInfo) -> Option<Observation> {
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
        self.act_led(&self.led(world))
    }

    fn act_led(&self, world: &World) -> [WheelSpeeds; ROBOTS_PER_TEAM] {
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
        let world = self.led(world);
        let mut out = self.undecided([WheelSpeeds::STOP; ROBOTS_PER_TEAM], None);
        if let Some(obs) = self.observe_led(&world, info) {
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
        out.wheels = self.act_led(&world);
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
        self.undecided(self.last_wheels, None)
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
        self.undecided(self.last_wheels, Some(reason))
    }

    /// An output with no decision in it: the formation in force, these wheels.
    fn undecided(&self, wheels: [WheelSpeeds; ROBOTS_PER_TEAM], stopped: Option<StopReason>) -> TickOutput {
        TickOutput { formation: self.formation, wheels, decided: false, decision: None, policy_error: None, stopped }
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

    /// Carries every world `lead_us` forward from the next tick on ([`CoachConfig::vision_lead_us`]).
    pub fn set_vision_lead_us(&mut self, lead_us: u64) {
        self.config.vision_lead_us = lead_us;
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
mod tests;
