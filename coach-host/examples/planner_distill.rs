//! Whether a network can learn the rollout planner's choices ([`coach_host::train::planner`]):
//! DAgger (Ross et al., 2011) with the planner as the expert. Round 0 lets the planner play and
//! records its answers; each later round lets the network of the round before play, still
//! recording what the planner would have answered, and retrains on everything recorded. The
//! network is the shipped DDQN's shape with per-robot outputs: each robot's three role logits,
//! learned by cross-entropy against the planner's roles, so its greedy formation is each robot's
//! likeliest role and it ships, folded, as 27 values (`coach eval --policy onnx:PATH`). With
//! `values` it learns instead each formation's rollout reward (less the mean of the 27, in goals),
//! as a sum of its robots' role values, by least squares: what a formation is worth on average
//! over what the planner foresaw, rather than the one the planner picked.
//!
//! ```text
//! cargo run --release -p coach-host --example planner_distill -- \
//!     OUT_DIR [MATCHES [ROUNDS [HORIZON [roles|values [NOISE]]]]]
//! ```
//!
//! Defaults: 20 matches a round (2 × 300 s; round r plays seeds 7 000 000 + 20 r + i, with
//! MATCHES for 20, against balanced, offensive, heavily-offensive, ball-coach and
//! position-coach in turn by seed), 3 rounds, a planner horizon of 3 decisions with ball-coach as
//! its base, `roles`, and a NOISE of `unknown`: the planner's copies do not know the vision noise
//! to come (`Planner::without_foresight`), so its choices are ones a network seeing only the
//! match could learn; `known` lets them share the match's. Writes `OUT_DIR/round-N.onnx` and
//! prints each round's goals and agreement with the planner.

use anyhow::{Context, Result, bail};
use candle_core::{DType, Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use coach_core::formation::{FORMATION_COUNT, Formation};
use coach_core::observation::{OBS_DIM, Observation};
use coach_host::model::onnx;
use coach_host::model::spec::{Activation, MlpSpec};
use coach_host::team::{TeamPolicy, TeamSpec};
use coach_host::train::action_values::{ActionValues, PER_ROBOT_OUTPUTS};
use coach_host::train::env::{CoachEnv, EnvConfig};
use coach_host::train::net::TrainableMlp;
use coach_host::train::planner::{Plan, Planner, RolloutBase};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64Mcg;

const OPPONENTS: [&str; 5] = ["balanced", "offensive", "heavily-offensive", "ball-coach", "position-coach"];

/// The planner's answers: observations and the roles of the formation it chose.
#[derive(Default)]
struct Labels {
    obs: Vec<f32>,
    roles: Vec<u32>,
    /// Each formation's rollout reward less the mean of the 27, per goal (÷ 100).
    advantages: Vec<f32>,
}

impl Labels {
    fn push(&mut self, obs: &Observation, plan: &Plan) {
        self.obs.extend_from_slice(obs);
        self.roles.extend(plan.formation.roles().iter().map(|r| u32::from(r.digit())));
        let mean = plan.scores.iter().sum::<f32>() / FORMATION_COUNT as f32;
        self.advantages.extend(plan.scores.iter().map(|s| (s - mean) / 100.0));
    }

    fn len(&self) -> usize {
        self.roles.len() / 3
    }
}

fn greedy(net: &TrainableMlp, obs: &Observation) -> Result<Formation> {
    let q = ActionValues::PerRobot.forward_one(net, obs)?;
    let best = (0..q.len()).max_by(|a, b| q[*a].total_cmp(&q[*b])).unwrap_or(0);
    Formation::from_index(best as u8).context("an index below 27")
}

/// One match: the planner labels every decision; the student (if any) plays them.
fn play(
    seed: u64,
    planner: &mut Planner,
    student: Option<&TrainableMlp>,
    labels: &mut Labels,
) -> Result<(u16, u16, u32, u32)> {
    let opponent: TeamSpec = OPPONENTS[(seed % OPPONENTS.len() as u64) as usize].parse().map_err(anyhow::Error::msg)?;
    let (mut env, _) = CoachEnv::new(EnvConfig::default(), seed, &opponent);
    planner.reset();
    let (mut goals_for, mut goals_against, mut agreed, mut decisions) = (0, 0, 0, 0);
    loop {
        let plan = planner.plan(&env);
        labels.push(env.observation(), &plan);
        let played = match student {
            Some(net) => greedy(net, env.observation())?,
            None => plan.formation,
        };
        agreed += u32::from(played == plan.formation);
        decisions += 1;
        let step = env.step(played);
        goals_for += step.info.goals_for;
        goals_against += step.info.goals_against;
        if step.truncated {
            return Ok((goals_for, goals_against, agreed, decisions));
        }
    }
}

fn train(labels: &Labels, seed: u64, values: bool) -> Result<TrainableMlp> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let net = TrainableMlp::new(
        &[OBS_DIM, 128, 128, PER_ROBOT_OUTPUTS],
        &[Activation::Relu, Activation::Relu, Activation::Identity],
        &mut rng,
    )?;
    let mut optimizer = AdamW::new(net.vars(), ParamsAdamW { lr: 1e-3, weight_decay: 0.0, ..ParamsAdamW::default() })?;
    let n = labels.len();
    let mut order: Vec<usize> = (0..n).collect();
    for epoch in 0..40 {
        order.shuffle(&mut rng);
        let mut losses = Vec::new();
        for batch in order.chunks(256) {
            let x: Vec<f32> =
                batch.iter().flat_map(|i| labels.obs[i * OBS_DIM..(i + 1) * OBS_DIM].iter().copied()).collect();
            let x = Tensor::from_vec(x, (batch.len(), OBS_DIM), &Device::Cpu)?;
            let loss = if values {
                let y: Vec<f32> = batch
                    .iter()
                    .flat_map(|i| labels.advantages[i * FORMATION_COUNT..(i + 1) * FORMATION_COUNT].iter().copied())
                    .collect();
                let y = Tensor::from_vec(y, (batch.len(), FORMATION_COUNT), &Device::Cpu)?;
                let q = ActionValues::PerRobot.forward(&net, &x)?;
                let q = q.broadcast_sub(&q.mean_keepdim(1)?)?;
                (q - y)?.sqr()?.mean_all()?
            } else {
                let y: Vec<u32> = batch.iter().flat_map(|i| labels.roles[i * 3..i * 3 + 3].iter().copied()).collect();
                let y = Tensor::from_vec(y, batch.len() * 3, &Device::Cpu)?;
                let logits = net.forward(&x)?.reshape((batch.len() * 3, 3))?;
                candle_nn::loss::cross_entropy(&logits, &y)?
            };
            optimizer.backward_step(&loss)?;
            losses.push(loss.to_dtype(DType::F32)?.to_scalar::<f32>()?);
        }
        if epoch % 10 == 9 {
            eprintln!("  epoch {}: loss {:.3}", epoch + 1, losses.iter().sum::<f32>() / losses.len().max(1) as f32);
        }
    }
    Ok(net)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() || args.len() > 6 {
        bail!("usage: planner_distill OUT_DIR [MATCHES [ROUNDS [HORIZON [roles|values [NOISE]]]]]");
    }
    let values = match args.get(4).map(String::as_str) {
        None | Some("roles") => false,
        Some("values") => true,
        Some(other) => bail!("learn roles or values, not {other}"),
    };
    let out = std::path::PathBuf::from(&args[0]);
    let number =
        |i: usize, default: u64| args.get(i).map_or(Ok(default), |a| a.parse::<u64>().context("a whole number"));
    let (matches, rounds, horizon) = (number(1, 20)?, number(2, 3)?, number(3, 3)?);
    std::fs::create_dir_all(&out)?;
    let base = RolloutBase::Policy(Box::new(TeamPolicy::Ball(Default::default())));
    let mut planner = match args.get(5).map(String::as_str) {
        None | Some("unknown") => Planner::new(base, horizon as u32).without_foresight(0x5eed),
        Some("known") => Planner::new(base, horizon as u32),
        Some(other) => bail!("NOISE is known or unknown, not {other}"),
    };
    let mut labels = Labels::default();
    let mut student: Option<TrainableMlp> = None;
    for round in 0..rounds {
        let started = std::time::Instant::now();
        let (mut goals_for, mut goals_against, mut agreed, mut decisions) = (0u32, 0u32, 0u32, 0u32);
        for i in 0..matches {
            let seed = 7_000_000 + round * matches + i;
            let (f, a, g, d) = play(seed, &mut planner, student.as_ref(), &mut labels)?;
            (goals_for, goals_against, agreed, decisions) =
                (goals_for + u32::from(f), goals_against + u32::from(a), agreed + g, decisions + d);
        }
        eprintln!(
            "round {round}: {} played, {:.2} × {:.2} goals a match, agreed with the planner {:.1} %, {} labels ({:.0} s)",
            if student.is_some() { "student" } else { "planner" },
            f64::from(goals_for) / matches as f64,
            f64::from(goals_against) / matches as f64,
            100.0 * f64::from(agreed) / f64::from(decisions.max(1)),
            labels.len(),
            started.elapsed().as_secs_f64()
        );
        let net = train(&labels, 31 + round, values)?;
        let spec: MlpSpec = ActionValues::PerRobot.export(&net)?;
        let path = out.join(format!("round-{round}.onnx"));
        onnx::export(&spec, &path, &[("coach.algorithm", "planner-distill")])?;
        eprintln!("  wrote {}", path.display());
        student = Some(net);
    }
    Ok(())
}
