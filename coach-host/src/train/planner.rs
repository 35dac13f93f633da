//! A rollout planner: at each of the learner's decisions it tries all 27 formations on copies
//! of the training environment and answers the one whose rollout earned the most reward.
//!
//! A rollout plays the formation tried for one decision interval, then lets a base policy
//! ([`RolloutBase`]) choose for the rest of the horizon: the rollout algorithm of approximate
//! dynamic programming (Bertsekas), truncated. With a perfect model, each answer earns over the
//! horizon at least the training reward the base's own choice would; that is shaped reward over
//! a few seconds, not goals over a match, so it is no promise of a better match. Where no
//! formation earns more than the base's choice (nothing happens within the horizon whatever is
//! played), the planner answers the base's choice ([`best`]).
//!
//! The planner is privileged: a copy of a [`CoachEnv`] is the whole match (physics, referee, the
//! opponent's coach, even the vision noise still to come; `Match` promises that a clone plays on
//! exactly as the original does), so it plans with a perfect model. No deployed coach can, but it
//! shows what the formation choice can win and it can teach a network what to choose. With
//! [`Planner::without_foresight`] its copies draw vision noise of their own (the same for the 27
//! tries of one decision, new at each decision), so it no longer knows the noise to come, only
//! the physics and the opponent. With [`Planner::assuming_opponent`] its copies' opponent plays
//! the policy given instead of its own (the planner's model of the opponent, which may be wrong).
//! With [`Planner::seeing_only_vision`] its copies start from the field as the learner's last
//! vision frame shows it (noise and latency included) rather than as it truly is. With
//! [`Planner::rebuilding`] they know no more of the match than the learner's coach does
//! ([`CoachEnv::rebuilt`]): what it sees, the clock, sides and score, and a guess at the
//! opponent; that is the model a deployed planner could build.
//!
//! Cost: 27 × horizon decision intervals a decision, spread over rayon's threads.

use coach_core::formation::{FORMATION_COUNT, Formation};
use coach_core::policy::Policy;
use rayon::prelude::*;

use super::env::CoachEnv;
use crate::team::{Team, TeamPolicy};

/// Who chooses the formation in a rollout after the one tried.
#[derive(Clone, Debug)]
pub enum RolloutBase {
    /// The formation in force: the one tried, for the whole horizon.
    Hold,
    /// A team's policy, deciding from the learner's observation as it does in a match, and
    /// starting over at each half as a team does.
    Policy(Box<TeamPolicy>),
}

impl RolloutBase {
    /// The base's formation for the environment's next decision: the formation in force where
    /// it holds or its policy fails.
    fn choose(&mut self, env: &CoachEnv) -> Formation {
        let in_force = env.learner_coach().formation();
        match self {
            RolloutBase::Hold => in_force,
            RolloutBase::Policy(policy) => policy.decide(env.observation()).map_or(in_force, |d| d.formation),
        }
    }

    /// A new match or half.
    fn reset(&mut self) {
        if let RolloutBase::Policy(policy) = self {
            policy.reset();
        }
    }
}

/// The planner's answer for one decision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plan {
    /// The formation to play.
    pub formation: Formation,
    /// What the base would have played.
    pub base_formation: Formation,
    /// Each formation's rollout reward, by formation index.
    pub scores: [f32; FORMATION_COUNT],
}

/// The formation with the highest score; `base` unless another scores strictly more, and of
/// several that do, the first by index.
pub fn best(scores: &[f32; FORMATION_COUNT], base: Formation) -> Formation {
    let score = |f: Formation| scores[usize::from(f.index())];
    Formation::all().fold(base, |best, f| if score(f) > score(best) { f } else { best })
}

/// The planner: a base policy and a horizon.
#[derive(Clone, Debug)]
pub struct Planner {
    base: RolloutBase,
    horizon: u32,
    /// The half the base was last asked in, to start it over at a new one.
    half: u8,
    /// Where the copies' own vision noise comes from, and the decisions planned since the last
    /// [`reset`](Planner::reset); `None`: the copies share the match's noise.
    noise: Option<(u64, u64)>,
    /// The policy the copies' opponent plays; `None`: its own.
    opponent: Option<Box<TeamPolicy>>,
    /// Whether the copies start from the field as vision shows it.
    from_vision: bool,
    /// The opponent the copies are rebuilt around; `None`: they copy the match.
    rebuilding: Option<Box<Team>>,
    /// How far a rebuilt copy's frame is carried forward, microseconds.
    lead_us: u64,
}

impl Planner {
    /// A planner whose rollouts last `horizon` decisions (at least one).
    pub fn new(base: RolloutBase, horizon: u32) -> Planner {
        Planner {
            base,
            horizon: horizon.max(1),
            half: 1,
            noise: None,
            opponent: None,
            from_vision: false,
            rebuilding: None,
            lead_us: 0,
        }
    }

    /// The same planner whose copies do not know the vision noise to come: the copies of the
    /// n-th decision since the last [`reset`](Planner::reset) draw theirs from `seed` and n, so
    /// a match's plans do not depend on the matches planned before it.
    pub fn without_foresight(self, seed: u64) -> Planner {
        Planner { noise: Some((seed, 0)), ..self }
    }

    /// The same planner whose copies' opponent plays `policy` from its next decision on, rather
    /// than its own; each copy is given `policy` as it is here (ball-coach's hysteresis starting
    /// from balanced).
    pub fn assuming_opponent(self, policy: TeamPolicy) -> Planner {
        Planner { opponent: Some(Box::new(policy)), ..self }
    }

    /// The same planner whose copies start from what the learner's team sees, not from the true
    /// field: the ball and every robot put where the team's last vision frame shows them, at the
    /// velocities it shows, the ball rolling ([`Physics::place_as_seen`]). Objects the frame lacks
    /// stay where they truly are, and the rest of the match (the referee's timers, the coaches'
    /// memories, the motors' last commands) is still copied, so this takes away the true
    /// positions and velocities only.
    ///
    /// [`Physics::place_as_seen`]: crate::sim::physics::Physics::place_as_seen
    pub fn seeing_only_vision(self) -> Planner {
        Planner { from_vision: true, ..self }
    }

    /// The same planner whose copies know only what the learner's coach knows: at each decision
    /// they are rebuilt ([`CoachEnv::rebuilt`]) from its last vision frame, the clock, sides and
    /// score, with `opponent` (a team before its match) as the opponent, and draw their vision
    /// noise as [`without_foresight`](Planner::without_foresight) with `seed` does. Nothing else
    /// of the match reaches them: not the true field, the referee's timers, the coaches'
    /// memories, the motors' commands or the ball's spin. It takes the place of
    /// [`assuming_opponent`](Planner::assuming_opponent) and
    /// [`seeing_only_vision`](Planner::seeing_only_vision).
    pub fn rebuilding(self, opponent: Team, seed: u64) -> Planner {
        Planner { rebuilding: Some(Box::new(opponent)), ..self.without_foresight(seed) }
    }

    /// The same planner whose rebuilt copies ([`rebuilding`](Planner::rebuilding)) start from
    /// the vision frame carried `lead_us` forward, for vision known to arrive that late.
    pub fn leading_vision(self, lead_us: u64) -> Planner {
        Planner { lead_us, ..self }
    }

    /// Decisions a rollout lasts.
    pub fn horizon(&self) -> u32 {
        self.horizon
    }

    /// Plans `env`'s next decision. Call it at every decision of a match (and [`reset`] between
    /// matches): a base policy with a state (ball-coach's hysteresis) follows the match through it.
    ///
    /// [`reset`]: Planner::reset
    pub fn plan(&mut self, env: &CoachEnv) -> Plan {
        self.prepare(env).run()
    }

    /// What [`plan`](Planner::plan) does on this thread before the rollouts: the base's choice
    /// (which moves its state on), the noise's count, and the model the rollouts will copy. Run
    /// the answer anywhere, once, to get the plan.
    pub fn prepare(&mut self, env: &CoachEnv) -> PreparedPlan {
        let half = env.game().referee().half();
        if half != self.half {
            self.half = half;
            self.base.reset();
        }
        let base_formation = self.base.choose(env);
        let noise_seed = self.noise.as_mut().map(|(seed, decisions)| {
            *decisions += 1;
            seed.wrapping_add(decisions.wrapping_mul(0x9e37_79b9_7f4a_7c15))
        });
        let model = self.model(env, noise_seed);
        PreparedPlan { model, base: self.base.clone(), horizon: self.horizon, base_formation }
    }

    /// A new match: the base policy and the noise's decision count start over.
    pub fn reset(&mut self) {
        self.base.reset();
        self.half = 1;
        if let Some((_, decisions)) = &mut self.noise {
            *decisions = 0;
        }
    }

    /// The match as this planner models it, for the rollouts to copy: `env` itself, or what it
    /// knows of `env`, drawing its vision noise from `noise_seed` if given.
    fn model(&self, env: &CoachEnv, noise_seed: Option<u64>) -> CoachEnv {
        if let (Some(opponent), Some(seed)) = (&self.rebuilding, noise_seed) {
            return env.rebuilt(opponent, seed, self.lead_us);
        }
        let mut env = env.clone();
        if let Some(seed) = noise_seed {
            env.reseed_vision(seed);
        }
        if let Some(policy) = &self.opponent {
            env.replace_opponent_policy(policy.as_ref().clone());
        }
        if self.from_vision {
            let seen = env.game().given_frame().clone();
            env.arrange(|physics| physics.place_as_seen(&seen));
        }
        env
    }
}

/// One decision's rollouts, ready to run: the model, the base as it stands, the horizon.
#[derive(Clone)]
pub struct PreparedPlan {
    model: CoachEnv,
    base: RolloutBase,
    horizon: u32,
    base_formation: Formation,
}

impl PreparedPlan {
    /// Tries the 27 formations on copies of the model (in parallel, on rayon's pool) and answers
    /// the best.
    pub fn run(self) -> Plan {
        let mut scores = [0.0f32; FORMATION_COUNT];
        let tried: Vec<(usize, f32)> = Formation::all()
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|f| (usize::from(f.index()), self.rollout(f)))
            .collect();
        for (i, score) in tried {
            scores[i] = score;
        }
        Plan { formation: best(&scores, self.base_formation), base_formation: self.base_formation, scores }
    }

    /// The reward of playing `tried` now and the base after it, over the horizon, on a copy of
    /// the model.
    fn rollout(&self, tried: Formation) -> f32 {
        let (mut env, mut base) = (self.model.clone(), self.base.clone());
        let mut half = env.game().referee().half();
        let mut step = env.step(tried);
        let mut total = step.reward;
        for _ in 1..self.horizon {
            if step.truncated {
                break;
            }
            if env.game().referee().half() != half {
                half = env.game().referee().half();
                base.reset();
            }
            let next = base.choose(&env);
            step = env.step(next);
            total += step.reward;
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::team::TeamSpec;
    use crate::train::env::EnvConfig;
    use coach_core::ball_policy::BallPolicy;
    use coach_core::field::Vec2;
    use coach_core::policy::FixedPolicy;
    use coach_core::world::ROBOTS_PER_TEAM;

    fn short_env(seed: u64, opponent: &TeamSpec) -> CoachEnv {
        timed_env(seed, opponent, 10.0)
    }

    fn timed_env(seed: u64, opponent: &TeamSpec, half_secs: f32) -> CoachEnv {
        CoachEnv::new(EnvConfig { half_secs, ..EnvConfig::default() }, seed, opponent).0
    }

    #[test]
    fn the_plan_is_the_best_rollout_and_its_score_is_what_playing_it_earns() {
        let mut env = short_env(8, &TeamSpec::Fixed(Formation::OFFENSIVE));
        for _ in 0..3 {
            env.step(Formation::BALANCED);
        }
        let mut planner = Planner::new(RolloutBase::Hold, 2);
        let plan = planner.plan(&env);
        let best = plan.scores[usize::from(plan.formation.index())];
        assert!(plan.scores.iter().all(|s| *s <= best));
        assert_eq!(plan.base_formation, Formation::BALANCED, "a held base keeps the formation in force");
        let earned: f32 = (0..2).map(|_| env.step(plan.formation).reward).sum();
        assert_eq!(earned, best, "a copy plays on as the environment does");
    }

    #[test]
    fn without_foresight_its_copies_draw_their_own_noise() {
        let mut env = short_env(8, &TeamSpec::Fixed(Formation::OFFENSIVE));
        for _ in 0..3 {
            env.step(Formation::BALANCED);
        }
        let seeing = Planner::new(RolloutBase::Hold, 2).plan(&env);
        let mut reused = Planner::new(RolloutBase::Hold, 2).without_foresight(7);
        reused.plan(&env);
        reused.reset();
        let blind = || Planner::new(RolloutBase::Hold, 2).without_foresight(7);
        let plan = blind().plan(&env);
        assert_eq!(plan, blind().plan(&env), "the same seed, the same plan");
        assert_eq!(plan, reused.plan(&env), "a reset planner plans as a new one");
        assert_ne!(plan.scores, seeing.scores, "its copies' noise is not the match's");
    }

    #[test]
    fn assuming_the_opponent_it_plans_against_that_policy() {
        let mut env = short_env(8, &TeamSpec::Fixed(Formation::OFFENSIVE));
        for _ in 0..3 {
            env.step(Formation::BALANCED);
        }
        let scores = |mut p: Planner| p.plan(&env).scores;
        let own = scores(Planner::new(RolloutBase::Hold, 3));
        let same = scores(
            Planner::new(RolloutBase::Hold, 3).assuming_opponent(TeamPolicy::Fixed(FixedPolicy(Formation::OFFENSIVE))),
        );
        let other = TeamPolicy::Fixed(FixedPolicy(Formation::HEAVILY_OFFENSIVE));
        assert_eq!(own, same, "the opponent's own policy, assumed, changes nothing");
        assert_ne!(own, scores(Planner::new(RolloutBase::Hold, 3).assuming_opponent(other)));
    }

    #[test]
    fn seeing_only_vision_it_plans_from_the_noisy_field() {
        let mut env = short_env(8, &TeamSpec::Fixed(Formation::OFFENSIVE));
        for _ in 0..3 {
            env.step(Formation::BALANCED);
        }
        let blind = || Planner::new(RolloutBase::Hold, 2).without_foresight(7);
        let truth = blind().plan(&env);
        let seen = blind().seeing_only_vision().plan(&env);
        assert_eq!(seen, blind().seeing_only_vision().plan(&env), "the same seed, the same plan");
        assert_ne!(seen.scores, truth.scores, "vision's 2 mm of noise moves its rollouts");
    }

    #[test]
    fn seeing_only_vision_its_copies_start_where_the_late_frame_shows_the_field() {
        let config = EnvConfig { half_secs: 10.0, vision_latency_frames: 6, ..EnvConfig::default() };
        let (mut env, _) = CoachEnv::new(config, 3, &TeamSpec::BallCoach);
        for _ in 0..3 {
            env.step(Formation::OFFENSIVE);
        }
        let planner = Planner::new(RolloutBase::Hold, 1).seeing_only_vision();
        let copy = planner.model(&env, Some(1));
        let seen = env.game().raw_frame().clone();
        let ball = seen.ball.expect("no dropout");
        let placed = copy.game().physics().ball();
        assert!((placed.pos - Vec2::new(ball.x, ball.y)).norm() < 1e-6, "{placed:?} for {ball:?}");
        assert!((placed.vel - Vec2::new(ball.vx, ball.vy)).norm() < 1e-6);
        for robot in &seen.blue {
            let placed = copy.game().physics().robot(ROBOTS_PER_TEAM + robot.id as usize).unwrap();
            assert!((placed.pos - Vec2::new(robot.x, robot.y)).norm() < 1e-6, "{placed:?} for {robot:?}");
        }
        let moved = |physics: &crate::sim::physics::Physics| physics.robots().map(|r| r.pos);
        let truth = moved(env.game().physics());
        assert_ne!(moved(copy.game().physics()), truth, "the robots moved on in six frames");
        let unchanged = Planner::new(RolloutBase::Hold, 1).model(&env, Some(1));
        assert_eq!(moved(unchanged.game().physics()), truth, "the others copy the true field");
    }

    #[test]
    fn rebuilding_its_copies_know_only_what_the_learner_knows() {
        let mut env = short_env(8, &TeamSpec::Fixed(Formation::OFFENSIVE));
        for _ in 0..3 {
            env.step(Formation::BALANCED);
        }
        let rebuilding = |spec: TeamSpec| Planner::new(RolloutBase::Hold, 3).rebuilding(spec.build(), 7);
        let plan = rebuilding(TeamSpec::Fixed(Formation::OFFENSIVE)).plan(&env);
        assert_eq!(plan, rebuilding(TeamSpec::Fixed(Formation::OFFENSIVE)).plan(&env), "the same seed, the same plan");
        let model = rebuilding(TeamSpec::Fixed(Formation::OFFENSIVE)).model(&env, Some(3));
        assert!(model.game().referee().events().is_empty(), "a model rebuilt, not a copy");
        let other = rebuilding(TeamSpec::Fixed(Formation::HEAVILY_OFFENSIVE)).plan(&env);
        assert_ne!(plan.scores, other.scores, "the opponent guessed is the one its copies play: {:?}", plan.scores);
        let seen = Planner::new(RolloutBase::Hold, 3).without_foresight(7).seeing_only_vision().plan(&env);
        assert_ne!(plan.scores, seen.scores, "the hidden state is gone too");
    }

    #[test]
    fn where_nothing_scores_more_it_answers_the_base() {
        let base = Formation::HEAVILY_OFFENSIVE;
        assert_eq!(best(&[0.5; FORMATION_COUNT], base), base, "all equal");
        let mut scores = [0.0; FORMATION_COUNT];
        for f in [Formation::BALANCED, base, Formation::OFFENSIVE] {
            scores[usize::from(f.index())] = 2.0;
        }
        assert_eq!(best(&scores, base), base, "the base among those tied at the top");
        scores[usize::from(base.index())] = 1.0;
        let first = Formation::all().find(|f| scores[usize::from(f.index())] == 2.0).unwrap();
        assert_eq!(best(&scores, base), first, "of those above the base, the first by index");
        scores[usize::from(Formation::OFFENSIVE.index())] = 3.0;
        assert_eq!(best(&scores, base), Formation::OFFENSIVE, "the highest");
    }

    #[test]
    fn a_held_base_chooses_the_formation_in_force() {
        let mut env = short_env(2, &TeamSpec::BallCoach);
        env.step(Formation::OFFENSIVE);
        let plan = Planner::new(RolloutBase::Hold, 1).plan(&env);
        assert_eq!(plan.base_formation, Formation::OFFENSIVE);
        let fixed = TeamPolicy::Fixed(FixedPolicy(Formation::HEAVILY_OFFENSIVE));
        let plan = Planner::new(RolloutBase::Policy(Box::new(fixed)), 1).plan(&env);
        assert_eq!(plan.base_formation, Formation::HEAVILY_OFFENSIVE);
    }

    /// Goal difference of the learner over a match of two 30 s halves against ball-coach, each
    /// decision answered by `choose`.
    fn goal_difference(seed: u64, mut choose: impl FnMut(&CoachEnv) -> Formation) -> i32 {
        let mut env = timed_env(seed, &TeamSpec::BallCoach, 30.0);
        let mut difference = 0;
        loop {
            let step = env.step(choose(&env));
            difference += i32::from(step.info.goals_for) - i32::from(step.info.goals_against);
            if step.truncated {
                return difference;
            }
        }
    }

    #[test]
    fn it_outscores_its_base_against_the_same_opponent() {
        let (mut planned, mut based) = (0, 0);
        for seed in 0..2 {
            let mut planner = Planner::new(RolloutBase::Policy(Box::new(TeamPolicy::Ball(Default::default()))), 2);
            planned += goal_difference(seed, |env| planner.plan(env).formation);
            let mut base = BallPolicy::new();
            based += goal_difference(seed, |env| {
                base.decide(env.observation()).map_or(Formation::BALANCED, |d| d.formation)
            });
        }
        assert!(planned >= based + 4, "planner {planned:+}, its base {based:+}");
    }
}
