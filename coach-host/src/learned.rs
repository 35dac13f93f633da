//! Learned policies as team controllers: `onnx:PATH` on the command line.
//!
//! A model file is translated once into coach-core's no_std MLP blob and run by coach-core's
//! evaluator inside coach-core's [`Coach`] loop, the same code a strategy computer or a
//! microcontroller runs; tract cross-checks it in the tests.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use coach_core::coach::{Coach, CoachConfig};
use coach_core::formation::Formation;
use coach_core::mlp::{self, Mlp, MlpHeader};
use coach_core::observation::{MatchInfo, Observation};
use coach_core::policy::{Decision, Policy, PolicyError};
use coach_core::skills::TeamSkills;
use coach_core::world::World;

use crate::model::onnx;
use crate::model::spec::MlpSpec;
use crate::team::{TeamController, TeamOutput};

/// A compiled MLP that owns its weights.
#[derive(Clone, Debug)]
pub struct OwnedMlp {
    header: MlpHeader,
    weights: Vec<f32>,
}

impl OwnedMlp {
    /// Opens a compiled blob, checking it fits coach-core's observation.
    pub fn from_blob(blob: &[u8]) -> Result<OwnedMlp> {
        let header = mlp::parse_coach_header(blob).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut weights = vec![0.0; header.weight_count()];
        mlp::copy_weights(blob, &header, &mut weights).map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(OwnedMlp { header, weights })
    }

    /// Compiles a network into a blob and opens it.
    pub fn from_spec(spec: &MlpSpec) -> Result<OwnedMlp> {
        OwnedMlp::from_blob(&spec.to_blob()?)
    }

    /// Loads an ONNX model (or a compiled `.mlp` blob, by its extension).
    pub fn load(path: &Path) -> Result<OwnedMlp> {
        if path.extension().is_some_and(|e| e == "mlp") {
            let blob = crate::model::read_model_file(path)?;
            return OwnedMlp::from_blob(&blob)
                .with_context(|| format!("{} is not a usable compiled model", path.display()));
        }
        let spec = onnx::read_spec(path)?;
        OwnedMlp::from_spec(&spec).with_context(|| format!("compiling {}", path.display()))
    }

    /// The blob's header.
    pub fn header(&self) -> &MlpHeader {
        &self.header
    }

    /// The network's raw outputs for one observation.
    pub fn outputs(&self, obs: &[f32], out: &mut [f32]) -> Result<()> {
        let net = Mlp::new(self.header, &self.weights).map_err(|e| anyhow::anyhow!("{e}"))?;
        net.forward(obs, out).map_err(|e| anyhow::anyhow!("{e}"))
    }
}

impl Policy for OwnedMlp {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        match Mlp::new(self.header, &self.weights) {
            Ok(mut net) => net.decide(obs),
            Err(_) => Err(PolicyError::NotFinite),
        }
    }
}

/// A team coached by a learned policy through coach-core's coach loop.
pub struct LearnedTeam {
    name: String,
    coach: Coach<OwnedMlp>,
    frame_us: u64,
    now_us: u64,
}

impl LearnedTeam {
    /// A team coached by `policy`.
    pub fn new(name: String, policy: OwnedMlp) -> LearnedTeam {
        let coach = Coach::new(policy, TeamSkills::default(), CoachConfig::default());
        LearnedTeam { name, coach, frame_us: 16_667, now_us: 0 }
    }

    /// A team coached by the model at `path`.
    pub fn load(path: &Path) -> Result<LearnedTeam> {
        Ok(LearnedTeam::new(format!("onnx:{}", path.display()), OwnedMlp::load(path)?))
    }
}

impl TeamController for LearnedTeam {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn reset(&mut self) {
        self.coach.reset();
        self.now_us = 0;
    }

    fn formation(&self) -> Formation {
        self.coach.formation()
    }

    fn control(&mut self, world: &World, info: &MatchInfo) -> TeamOutput {
        self.now_us += self.frame_us;
        let out = self.coach.tick(self.now_us, Ok(world), info);
        TeamOutput { formation: out.formation, wheels: out.wheels, decision: out.decision }
    }
}

/// A model path named on the command line, checked to exist.
pub fn model_path(text: &str) -> Result<PathBuf> {
    let path = PathBuf::from(text);
    if !path.exists() {
        anyhow::bail!("no model at {}", path.display());
    }
    Ok(path)
}
