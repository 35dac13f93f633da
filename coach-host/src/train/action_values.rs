//! How a DDQN network's outputs become the 27 formations' action values.
//!
//! [`ActionValues::Joint`] is the paper's network: one output per formation. With
//! [`ActionValues::PerRobot`] the network gives each robot's three role values and a formation's
//! value is the sum of its robots' (the action branching of Tavakoli et al., 2018, without the
//! dueling state value): 9 values are learned instead of 27, a robot's role is worth the same
//! whatever the others play, and the greedy formation is each robot's best role. The sum is a
//! fixed linear map from the 9 outputs to the 27, so [`ActionValues::export`] folds it into the
//! last layer and the shipped model is the paper's shape: 27 Q-values, the same card mapping,
//! the same coach-core evaluator.

use candle_core::{Device, Tensor};
use coach_core::formation::{FORMATION_COUNT, Formation, Role};
use coach_core::world::ROBOTS_PER_TEAM;
use serde::{Deserialize, Serialize};

use super::error::Result;
use super::net::TrainableMlp;
use crate::model::spec::{Mapping, MlpSpec};

/// Roles a robot can play.
const ROLES: usize = 3;
/// Outputs of a per-robot network.
pub const PER_ROBOT_OUTPUTS: usize = ROBOTS_PER_TEAM * ROLES;

/// What the Q-network's last layer gives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionValues {
    /// One value per formation (the paper's).
    #[default]
    Joint,
    /// One value per robot and role; a formation's is the sum of its robots'.
    PerRobot,
}

/// The per-robot output that holds `robot`'s value of `role`: `3·robot + role.digit()`.
pub fn role_output(robot: usize, role: Role) -> usize {
    robot * ROLES + usize::from(role.digit())
}

/// The per-robot outputs a formation's value sums, one a robot.
fn role_outputs(formation: Formation) -> [usize; ROBOTS_PER_TEAM] {
    let roles = formation.roles();
    core::array::from_fn(|robot| role_output(robot, roles[robot]))
}

/// The 9 × 27 map from per-robot role values to formation values: column `f` has a 1 in each
/// row formation `f` sums.
fn role_sums() -> Vec<f32> {
    let mut m = vec![0.0f32; PER_ROBOT_OUTPUTS * FORMATION_COUNT];
    for (f, formation) in Formation::all().enumerate() {
        for k in role_outputs(formation) {
            m[k * FORMATION_COUNT + f] = 1.0;
        }
    }
    m
}

impl ActionValues {
    /// Width of the network's last layer.
    pub fn outputs(self) -> usize {
        match self {
            ActionValues::Joint => FORMATION_COUNT,
            ActionValues::PerRobot => PER_ROBOT_OUTPUTS,
        }
    }

    /// The 27 formation values `[batch, 27]` of a batch of observations `[batch, in]`.
    pub fn forward(self, net: &TrainableMlp, x: &Tensor) -> Result<Tensor> {
        let out = net.forward(x)?;
        match self {
            ActionValues::Joint => Ok(out),
            ActionValues::PerRobot => {
                let sums = Tensor::from_vec(role_sums(), (PER_ROBOT_OUTPUTS, FORMATION_COUNT), &Device::Cpu)?;
                Ok(out.matmul(&sums)?)
            }
        }
    }

    /// The 27 formation values of one observation.
    pub fn forward_one(self, net: &TrainableMlp, x: &[f32]) -> Result<Vec<f32>> {
        let t = Tensor::from_slice(x, (1, x.len()), &Device::Cpu)?;
        Ok(self.forward(net, &t)?.flatten_all()?.to_vec1::<f32>()?)
    }

    /// The network as the 27-Q-value model it ships as.
    pub fn export(self, net: &TrainableMlp) -> Result<MlpSpec> {
        let mut spec = net.to_spec(Mapping::QValues)?;
        if self == ActionValues::PerRobot
            && let Some(last) = spec.layers.last_mut()
        {
            let hidden = last.in_dim;
            let mut weights = vec![0.0f32; FORMATION_COUNT * hidden];
            let mut bias = vec![0.0f32; FORMATION_COUNT];
            for (f, formation) in Formation::all().enumerate() {
                for k in role_outputs(formation) {
                    bias[f] += last.bias[k];
                    let row = &last.weights[k * hidden..(k + 1) * hidden];
                    weights[f * hidden..(f + 1) * hidden].iter_mut().zip(row).for_each(|(w, r)| *w += r);
                }
            }
            (last.out_dim, last.weights, last.bias) = (FORMATION_COUNT, weights, bias);
        }
        Ok(spec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::spec::Activation;
    use coach_core::formation::Role;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    fn per_robot_net() -> TrainableMlp {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        TrainableMlp::new(&[5, 8, PER_ROBOT_OUTPUTS], &[Activation::Relu, Activation::Identity], &mut rng).unwrap()
    }

    #[test]
    fn a_formation_is_worth_the_sum_of_its_robots_roles() {
        let net = per_robot_net();
        let x = [0.1, -0.4, 0.9, 0.0, 0.3];
        let roles = net.forward_one(&x).unwrap();
        let q = ActionValues::PerRobot.forward_one(&net, &x).unwrap();
        assert_eq!(q.len(), FORMATION_COUNT);
        for f in Formation::all() {
            let sum: f32 = f.roles().iter().enumerate().map(|(i, r)| roles[i * 3 + usize::from(r.digit())]).sum();
            assert!((q[usize::from(f.index())] - sum).abs() < 1e-5, "{f}");
        }
        let best = (0..FORMATION_COUNT).max_by(|a, b| q[*a].total_cmp(&q[*b])).unwrap();
        let best_roles: Vec<Role> = (0..3)
            .map(|i| {
                Role::from_digit((0..3).max_by(|a, b| roles[i * 3 + a].total_cmp(&roles[i * 3 + b])).unwrap() as u8)
                    .unwrap()
            })
            .collect();
        assert_eq!(
            Formation::from_index(best as u8).unwrap().roles().to_vec(),
            best_roles,
            "greedy is each robot's best"
        );
    }

    #[test]
    fn the_exported_model_gives_the_same_27_values() {
        let net = per_robot_net();
        let spec = ActionValues::PerRobot.export(&net).unwrap();
        assert_eq!(spec.layers.last().unwrap().out_dim, FORMATION_COUNT);
        let x = [0.5, 0.2, -0.7, 0.1, -0.3];
        let trained = ActionValues::PerRobot.forward_one(&net, &x).unwrap();
        let exported = spec.forward(&x);
        for (a, b) in trained.iter().zip(&exported) {
            assert!((a - b).abs() < 1e-5, "{a} vs {b}");
        }
    }

    #[test]
    fn a_joint_network_is_unchanged() {
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        let net =
            TrainableMlp::new(&[5, 8, FORMATION_COUNT], &[Activation::Relu, Activation::Identity], &mut rng).unwrap();
        let x = [0.5, 0.2, -0.7, 0.1, -0.3];
        assert_eq!(ActionValues::Joint.forward_one(&net, &x).unwrap(), net.forward_one(&x).unwrap());
        assert_eq!(ActionValues::Joint.export(&net).unwrap(), net.to_spec(Mapping::QValues).unwrap());
    }
}
