//! One simulated match: physics, referee and two teams, frame by frame.
//!
//! Each frame runs the deployment path: the physics state becomes a raw vision frame, each team
//! validates it into its own team-relative [`World`] (exactly as `coach run` does with FIRASim
//! vision), its coach loop ([`Team`]) is given it with the frame's time and answers with wheel
//! speeds, the physics advances one frame, and the referee judges the result. A restart places
//! both teams with coach-core's placements; a new half starts both coach loops over, as
//! `coach run` does at the referee's second-half call. Vision
//! carries seeded Gaussian noise, as a camera does, so matches with different seeds differ, and
//! may lose objects for a few frames ([`Dropout`]) and reach the teams some frames late
//! ([`DelayLine`]); the teams see it through coach-core's [`VisionHold`], as `coach run` does. The
//! whole trajectory is folded into a 64-bit FNV-1a digest: the same seed and the same binary give
//! the same digest.

use std::time::Instant;

use coach_core::field::{Side, Vec2};
use coach_core::formation::Formation;
use coach_core::observation::MatchInfo;
use coach_core::placement::Situation;
use coach_core::robot::WheelSpeeds;
use coach_core::vision_hold::{HOLD_US, VisionHold};
use coach_core::world::{ROBOTS_PER_TEAM, RawBall, RawFrame, RawRobot, TeamColor, World, WorldError};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use serde::Serialize;

use super::dropout::{Dropout, DropoutState};
use super::judging::{self, color_index};
use super::latency::DelayLine;
use super::physics::{NUM_ROBOTS, Physics, PhysicsConfig};
use super::realism::{Realism, RealismTracker};
use super::referee::{Event, Referee, RefereeConfig, Restart};
use crate::team::{Team, TeamOutput};

/// How a match is played.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchConfig {
    /// The physics of the field, ball and robots.
    pub physics: PhysicsConfig,
    /// The referee's clock and rules.
    pub referee: RefereeConfig,
    /// Seed of the match: it decides the initial offsets of the robots and the vision noise.
    pub seed: u64,
    /// Standard deviation of the vision noise on positions, metres (0 for perfect vision).
    pub vision_position_sd: f32,
    /// Standard deviation of the vision noise on headings, radians.
    pub vision_heading_sd: f32,
    /// Objects missing from vision frames (off by default).
    pub vision_dropout: Dropout,
    /// How long the teams' vision hold stands in for a missing object, microseconds (coach-core's
    /// [`HOLD_US`], as `coach run`; 0 for none).
    pub vision_hold_us: u64,
    /// How far each team (yellow, blue) carries each world forward before it acts on it,
    /// microseconds ([`coach_core::vision_lead`]; 0, the default: as seen), to make up for the
    /// latency.
    pub vision_lead_us: [u64; 2],
    /// Frames between the camera taking a frame and the teams receiving it (0, the default: the
    /// frame it is taken; at most [`MAX_LATENCY_FRAMES`](super::latency::MAX_LATENCY_FRAMES)).
    pub vision_latency_frames: u32,
}

impl Default for MatchConfig {
    fn default() -> Self {
        MatchConfig {
            physics: PhysicsConfig::default(),
            referee: RefereeConfig::default(),
            seed: 0,
            vision_position_sd: 0.002,
            vision_heading_sd: 0.01,
            vision_dropout: Dropout::OFF,
            vision_hold_us: HOLD_US,
            vision_lead_us: [0; 2],
            vision_latency_frames: 0,
        }
    }
}

impl MatchConfig {
    /// The default match with seed `seed` and halves of `half_secs`.
    pub fn timed(seed: u64, half_secs: f32) -> MatchConfig {
        MatchConfig { seed, referee: RefereeConfig { half_secs, ..RefereeConfig::default() }, ..MatchConfig::default() }
    }
}

/// How a finished (or stopped) match went.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MatchResult {
    /// Seed of the match.
    pub seed: u64,
    /// Name of the yellow team's controller.
    pub yellow: String,
    /// Name of the blue team's controller.
    pub blue: String,
    /// Goals scored by yellow.
    pub goals_yellow: u16,
    /// Goals scored by blue.
    pub goals_blue: u16,
    /// Penalties called against yellow.
    pub penalties_yellow: u16,
    /// Penalties called against blue.
    pub penalties_blue: u16,
    /// Free balls called.
    pub free_balls: u16,
    /// The longest stretch with the ball stuck in one place before a restart, seconds.
    pub longest_stall_secs: f32,
    /// Frames simulated.
    pub frames: u64,
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Wall-clock seconds it took.
    pub wall_seconds: f64,
    /// FNV-1a digest of the whole trajectory, as 16 hex digits.
    pub digest: String,
    /// Frames in which each of the 27 formations was in force, per team (yellow, blue).
    #[serde(skip)]
    pub formation_frames: [[u32; 27]; 2],
    /// How much the match played like the league's (flattened into the JSON line).
    #[serde(flatten)]
    pub realism: Realism,
    /// Every referee call.
    pub events: Vec<Event>,
}

/// A 64-bit FNV-1a hash, fed frame by frame.
#[derive(Clone, Copy, Debug)]
pub struct Digest(u64);

impl Digest {
    /// The FNV-1a offset basis.
    pub fn new() -> Digest {
        Digest(0xcbf2_9ce4_8422_2325)
    }

    /// Folds bytes in.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Folds the bits of a float in.
    pub fn write_f32(&mut self, x: f32) {
        self.write(&x.to_bits().to_le_bytes());
    }

    /// The hash so far.
    pub fn value(&self) -> u64 {
        self.0
    }
}

impl Default for Digest {
    fn default() -> Self {
        Digest::new()
    }
}

/// One team's part of a frame, as [`Match::step_observed`] shows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeamFrameView {
    /// The team.
    pub color: TeamColor,
    /// The side it defended this frame.
    pub side: Side,
    /// The match situation it was given.
    pub info: MatchInfo,
    /// Its controller's answer; when vision was refused, the formation in force and stopped
    /// wheels.
    pub output: TeamOutput,
    /// Whether its controller was asked (false when its vision frame was refused).
    pub controlled: bool,
}

/// One frame of a match: what both coaches were given and answered, and what the referee called.
#[derive(Clone, Copy, Debug)]
pub struct FrameView<'a> {
    /// Number of the frame, from 0.
    pub frame: u64,
    /// The vision frame (absolute frame) as it reached the teams (taken
    /// [`MatchConfig::vision_latency_frames`] earlier); they saw it through their vision hold,
    /// which stands in for what it lacks.
    pub raw: &'a RawFrame,
    /// Yellow, then blue.
    pub teams: [TeamFrameView; 2],
    /// The referee's calls after this frame.
    pub events: &'a [Event],
}

/// A match in progress. A clone plays on exactly as the original would (the same frames, events
/// and digest), which is what a planner's rollouts stand on.
#[derive(Clone)]
pub struct Match {
    config: MatchConfig,
    physics: Physics,
    referee: Referee,
    teams: [Team; 2],
    frames: u64,
    digest: Digest,
    formation_frames: [[u32; 27]; 2],
    started: Instant,
    /// The frame the teams were given this frame.
    last_raw: RawFrame,
    /// The frames taken but not yet given to the teams; with a latency, the newest is the
    /// camera's frame of now.
    delay: DelayLine<RawFrame>,
    /// `last_raw` with the hold's stand-ins, when it lacks something the hold has.
    given: Option<RawFrame>,
    hold: VisionHold,
    dropout: DropoutState,
    rng: Pcg64Mcg,
    realism: RealismTracker,
}

/// A small deterministic offset in [−0.01, 0.01) from the seed and a slot number.
fn jitter(seed: u64, slot: u64) -> f32 {
    let mut x = seed ^ slot.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    ((x >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 0.02
}

impl Match {
    /// A match at its first kick-off, yellow kicking off.
    pub fn new(config: MatchConfig, yellow: Team, blue: Team) -> Match {
        let mut m = Match {
            config,
            physics: Physics::new(config.physics),
            referee: Referee::new(config.referee),
            teams: [yellow, blue],
            frames: 0,
            digest: Digest::new(),
            formation_frames: [[0; 27]; 2],
            started: Instant::now(),
            last_raw: RawFrame::default(),
            delay: DelayLine::default(),
            given: None,
            hold: VisionHold::new(config.vision_hold_us),
            dropout: DropoutState::default(),
            rng: Pcg64Mcg::seed_from_u64(config.seed),
            realism: RealismTracker::default(),
        };
        for (team, lead_us) in m.teams.iter_mut().zip(config.vision_lead_us) {
            team.set_vision_lead_us(lead_us);
            team.reset();
        }
        m.apply(Restart { kicker: Some(TeamColor::Yellow), situation: Situation::KickOff }, true);
        m.last_raw = m.delivered();
        m.fill_gaps();
        m
    }

    /// A match taken over in play from what anyone watching it knows: the field as `frame`
    /// shows it ([`Physics::place_as_seen`]; the robots and ball it lacks stand where a kick-off
    /// on the referee's sides puts them) and `referee` ([`Referee::resumed`]). The teams start
    /// fresh, as at a kick-off, and are shown the field through the match's vision from here.
    pub fn resumed(config: MatchConfig, yellow: Team, blue: Team, frame: &RawFrame, referee: Referee) -> Match {
        let yellow_starts_left = referee.side(TeamColor::Yellow) == Side::Left;
        let sides = RefereeConfig { yellow_starts_left, ..*referee.config() };
        let mut m = Match::new(MatchConfig { referee: sides, ..config }, yellow, blue);
        m.referee = referee;
        m.arrange(|physics| physics.place_as_seen(frame));
        m
    }

    /// Places both teams and the ball for a restart.
    fn apply(&mut self, restart: Restart, jittered: bool) {
        let formations = self.teams.each_ref().map(|t| t.formation());
        let seed = self.config.seed;
        let offset =
            |slot: usize| jittered.then(|| Vec2::new(jitter(seed, 2 * slot as u64), jitter(seed, 2 * slot as u64 + 1)));
        judging::place_for_restart(&mut self.physics, &mut self.referee, restart, formations, offset);
    }

    /// The physics state as a vision system would report it: absolute frame, positions and
    /// headings with the configured noise, the objects the dropout lost left out.
    fn vision(&mut self) -> RawFrame {
        let position = Normal::new(0.0, self.config.vision_position_sd.max(0.0)).ok();
        let heading = Normal::new(0.0, self.config.vision_heading_sd.max(0.0)).ok();
        let rng = &mut self.rng;
        let mut noise = |d: &Option<Normal<f32>>| d.as_ref().map_or(0.0, |d| d.sample(rng));
        let b = self.physics.ball();
        let ball = RawBall { x: b.pos.x + noise(&position), y: b.pos.y + noise(&position), vx: b.vel.x, vy: b.vel.y };
        let mut raw = RawFrame { ball: Some(ball), ..RawFrame::default() };
        for (slot, r) in self.physics.robots().iter().enumerate() {
            let robot = RawRobot {
                id: (slot % ROBOTS_PER_TEAM) as u32,
                x: r.pos.x + noise(&position),
                y: r.pos.y + noise(&position),
                orientation: r.heading + noise(&heading),
                vx: r.vel.x,
                vy: r.vel.y,
                vorientation: r.omega,
            };
            let team = if slot < ROBOTS_PER_TEAM { &mut raw.yellow } else { &mut raw.blue };
            // At most six robots in capacity-eight lists.
            let _ = team.push(robot);
        }
        self.dropout.apply(&self.config.vision_dropout, &mut self.rng, &mut raw);
        raw
    }

    /// The camera's frame of now, passed through the delay line: the frame the teams receive (the
    /// first one taken, until one is due).
    fn delivered(&mut self) -> RawFrame {
        let taken = self.vision();
        match self.delay.pass(self.config.vision_latency_frames, taken) {
            Some(due) => due,
            None => self.delay.oldest().cloned().unwrap_or_default(),
        }
    }

    /// The frame the teams are given for `last_raw`: the hold's stand-ins put in.
    fn fill_gaps(&mut self) {
        let now_us = frame_time_us(self.frames, self.config.referee.frame_dt);
        self.given = self.hold.fill(now_us, &self.last_raw).map(|f| f.frame);
    }

    /// The last vision frame (absolute frame), as it reached the teams.
    pub fn raw_frame(&self) -> &RawFrame {
        &self.last_raw
    }

    /// The last vision frame as the teams' vision hold gave it to them: [`Match::raw_frame`]
    /// with the hold's stand-ins for what it lacks.
    pub fn given_frame(&self) -> &RawFrame {
        self.given.as_ref().unwrap_or(&self.last_raw)
    }

    /// The simulated field as it truly is.
    pub fn physics(&self) -> &Physics {
        &self.physics
    }

    /// The referee.
    pub fn referee(&self) -> &Referee {
        &self.referee
    }

    /// Whether full time has been called.
    pub fn finished(&self) -> bool {
        self.referee.finished()
    }

    /// The match situation as `color` sees it.
    pub fn info(&self, color: TeamColor) -> MatchInfo {
        MatchInfo {
            goals_for: self.referee.goals(color),
            goals_against: self.referee.goals(color.other()),
            time_left: self.referee.time_left(),
        }
    }

    /// The world as `color` sees it this frame (through the vision hold), or `None` if vision
    /// would be refused.
    pub fn world(&self, color: TeamColor) -> Option<World> {
        self.validated(color).ok()
    }

    /// The world as the camera shows it to `color` this frame, before any latency: with none,
    /// [`Match::world`]; with one, the frame just taken, which the teams receive later (objects it
    /// lacks are not stood in for). What the field did, for judging rewards by.
    pub fn world_now(&self, color: TeamColor) -> Option<World> {
        match self.delay.newest() {
            Some(raw) => World::from_raw(raw, color, self.referee.side(color)).ok(),
            None => self.world(color),
        }
    }

    fn validated(&self, color: TeamColor) -> Result<World, WorldError> {
        World::from_raw(self.given.as_ref().unwrap_or(&self.last_raw), color, self.referee.side(color))
    }

    /// Rearranges the field by hand (tests and scripted situations), then has the camera look
    /// again: with a latency the teams receive the new frame as late as any other, in place of
    /// the one taken at this instant.
    pub fn arrange(&mut self, place: impl FnOnce(&mut Physics)) {
        place(&mut self.physics);
        let retaken = self.vision();
        match self.delay.replace_newest(retaken) {
            Some(now) => self.last_raw = now,
            None if self.frames < u64::from(self.config.vision_latency_frames) => {
                self.last_raw = self.delay.oldest().cloned().unwrap_or_default();
            }
            None => {}
        }
        self.fill_gaps();
    }

    /// Draws the vision noise and dropout from `seed` from here on: a copy reseeded plays on
    /// with a future the original does not share (a planner that does not know the noise to come).
    pub fn reseed_vision(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
    }

    /// A team.
    pub fn team(&self, color: TeamColor) -> &Team {
        &self.teams[color_index(color)]
    }

    /// A team, to change it between frames.
    pub fn team_mut(&mut self, color: TeamColor) -> &mut Team {
        &mut self.teams[color_index(color)]
    }

    /// Plays one frame and returns the restart the referee called, if any.
    pub fn step(&mut self) -> Option<Restart> {
        self.step_observed(|_| {})
    }

    /// Plays one frame like [`Match::step`], and shows `observe` what the coaches were given and
    /// answered, and what the referee called (a recorder).
    pub fn step_observed(&mut self, observe: impl FnOnce(&FrameView<'_>)) -> Option<Restart> {
        let mut commands = [WheelSpeeds::STOP; NUM_ROBOTS];
        let mut teams = [TeamColor::Yellow, TeamColor::Blue].map(|color| TeamFrameView {
            color,
            side: self.referee.side(color),
            info: self.info(color),
            output: TeamOutput {
                formation: self.teams[color_index(color)].formation(),
                wheels: [WheelSpeeds::STOP; ROBOTS_PER_TEAM],
                decision: None,
            },
            controlled: false,
        });
        let now_us = frame_time_us(self.frames, self.config.referee.frame_dt);
        for view in teams.iter_mut() {
            let c = color_index(view.color);
            let world = self.validated(view.color);
            view.controlled = world.is_ok();
            let out = TeamOutput::from(self.teams[c].tick(now_us, world.as_ref().map_err(|e| *e), &view.info));
            if view.controlled {
                self.formation_frames[c][usize::from(out.formation.index())] += 1;
            }
            commands[c * ROBOTS_PER_TEAM..(c + 1) * ROBOTS_PER_TEAM].copy_from_slice(&out.wheels);
            view.output = out;
        }
        // One hold serves both teams: whether a frame validates does not depend on the colour or
        // side it is read for, so each team's own hold would remember the same frames.
        if teams.iter().any(|t| t.controlled) {
            self.hold.remember(now_us, &self.last_raw);
        }
        let events_before = self.referee.events().len();
        let half_before = self.referee.half();
        let restart =
            judging::judged_step(&mut self.physics, &mut self.referee, &commands, self.config.referee.frame_dt);
        self.frames += 1;
        if self.referee.half() != half_before {
            for team in self.teams.iter_mut() {
                team.reset();
            }
        }
        let robots = self.physics.robots();
        self.realism.observe_speeds(self.physics.ball().vel.norm(), robots.map(|r| r.vel.norm()));
        if let Some(r) = restart {
            self.apply(r, false);
        }
        let next = self.delivered();
        let seen = std::mem::replace(&mut self.last_raw, next);
        self.fill_gaps();
        self.fold_digest();
        let events = self.referee.events().get(events_before..).unwrap_or_default();
        observe(&FrameView { frame: self.frames - 1, raw: &seen, teams, events });
        restart
    }

    fn fold_digest(&mut self) {
        let b = self.physics.ball();
        self.digest.write_f32(b.pos.x);
        self.digest.write_f32(b.pos.y);
        for r in self.physics.robots() {
            self.digest.write_f32(r.pos.x);
            self.digest.write_f32(r.pos.y);
            self.digest.write_f32(r.heading);
        }
    }

    /// Plays to full time.
    pub fn run(&mut self) {
        while !self.finished() {
            self.step();
        }
    }

    /// The result so far.
    pub fn result(&self) -> MatchResult {
        let r = &self.referee;
        MatchResult {
            seed: self.config.seed,
            yellow: self.teams[0].name().to_string(),
            blue: self.teams[1].name().to_string(),
            goals_yellow: r.goals(TeamColor::Yellow),
            goals_blue: r.goals(TeamColor::Blue),
            penalties_yellow: r.penalties(TeamColor::Yellow),
            penalties_blue: r.penalties(TeamColor::Blue),
            free_balls: r.free_balls(),
            longest_stall_secs: r.longest_stall_secs(),
            frames: self.frames,
            sim_seconds: self.frames as f64 * f64::from(self.config.referee.frame_dt),
            wall_seconds: self.started.elapsed().as_secs_f64(),
            digest: format!("{:016x}", self.digest.value()),
            formation_frames: self.formation_frames,
            realism: self.realism.finish(r.events(), r.play_seconds()),
            events: r.events().to_vec(),
        }
    }

    /// The formation most played by `color` so far.
    pub fn main_formation(&self, color: TeamColor) -> Formation {
        let counts = &self.formation_frames[color_index(color)];
        let best = (0..27u8).max_by_key(|i| (counts[usize::from(*i)], std::cmp::Reverse(*i))).unwrap_or(0);
        Formation::from_index(best).unwrap_or(Formation::BALANCED)
    }
}

/// Microseconds from the first frame to frame number `frame`: the time a match gives its teams.
pub fn frame_time_us(frame: u64, frame_dt: f32) -> u64 {
    (frame as f64 * f64::from(frame_dt) * 1e6).round() as u64
}

/// The seed of the last of `matches` matches seeded from `first` on (match `i` plays seed
/// `first + i`), or `None` when that runs past `u64::MAX`.
pub fn last_seed(first: u64, matches: u32) -> Option<u64> {
    first.checked_add(u64::from(matches.saturating_sub(1)))
}

/// Plays one whole match.
pub fn play(config: MatchConfig, yellow: Team, blue: Team) -> MatchResult {
    let mut m = Match::new(config, yellow, blue);
    m.run();
    m.result()
}
