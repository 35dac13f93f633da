//! What the DDPG critic values an action with.
//!
//! [`CriticKind::Joint`] is the paper's: one network of the observation and the three actor outputs.
//! [`CriticKind::PerRobot`] sees the observation alone and gives each robot's value of playing
//! attacker, defender and goalkeeper, as the per-robot DDQN does; an action's value is the sum over
//! robots of their output's value, read off the straight line through the values of the two roles
//! whose middles (−0.67, 0, 0.67) the output lies between, the outer lines carried on to ±1. At a
//! role's middle that is the role's value, so with snapped actions the critic learns the roles'
//! values exactly; between the middles its slope points each output toward the better
//! neighbouring role, and beyond the outer middles it still points back when the inner role is
//! better. Only the actor ships, so the critic's shape never reaches a model file.

use candle_core::Tensor;
use coach_core::formation::Role;
use coach_core::observation::OBS_DIM;
use coach_core::world::ROBOTS_PER_TEAM;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::ACTION_DIM;
use crate::model::spec::Activation;
use crate::train::action_values::{PER_ROBOT_OUTPUTS, role_output};
use crate::train::error::Result;
use crate::train::net::TrainableMlp;

/// How the critic values an (observation, action) pair.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CriticKind {
    /// One value of the observation and the three outputs together (the paper's).
    #[default]
    Joint,
    /// Robot `i`'s value of role `r` is output `3·i + r.digit()` of a network of the observation,
    /// the per-robot DDQN's layout; an action's value is the sum of its robots', each interpolated
    /// between role middles.
    PerRobot,
}

impl CriticKind {
    /// A fresh critic network with `hidden` layers, drawn from `rng`.
    pub fn network(self, hidden: &[usize], rng: &mut Pcg64Mcg) -> Result<TrainableMlp> {
        let (inputs, outputs) = match self {
            CriticKind::Joint => (OBS_DIM + ACTION_DIM, 1),
            CriticKind::PerRobot => (OBS_DIM, PER_ROBOT_OUTPUTS),
        };
        let mut dims = vec![inputs];
        dims.extend(hidden);
        dims.push(outputs);
        let mut activations = vec![Activation::Relu; hidden.len()];
        activations.push(Activation::Identity);
        TrainableMlp::new(&dims, &activations, rng)
    }

    /// `net`'s value of each row's action: observations `(B, OBS_DIM)` and actions
    /// `(B, ACTION_DIM)` give `(B,)`, differentiable in both the weights and the actions.
    pub fn value(self, net: &TrainableMlp, obs: &Tensor, actions: &Tensor) -> Result<Tensor> {
        match self {
            CriticKind::Joint => Ok(net.forward(&Tensor::cat(&[obs, actions], 1)?)?.squeeze(1)?),
            CriticKind::PerRobot => per_robot_value(&net.forward(obs)?, actions),
        }
    }
}

/// The sum over robots of each output's value on the line through its neighbouring roles' values;
/// `role_values` is `(B, 9)`, `actions` `(B, 3)`.
fn per_robot_value(role_values: &Tensor, actions: &Tensor) -> Result<Tensor> {
    let centre = |r: Role| f64::from(r.ddpg_center());
    let defender_centre = centre(Role::Defender);
    let keeper_side = 1.0 / (centre(Role::Goalkeeper) - defender_centre);
    let attacker_side = 1.0 / (defender_centre - centre(Role::Attacker));
    let mut per_robot = Vec::with_capacity(ROBOTS_PER_TEAM);
    for robot in 0..ROBOTS_PER_TEAM {
        let role = |r: Role| role_values.narrow(1, role_output(robot, r), 1);
        let (attacker, defender, keeper) = (role(Role::Attacker)?, role(Role::Defender)?, role(Role::Goalkeeper)?);
        let output = actions.narrow(1, robot, 1)?;
        let toward_keeper = output.affine(keeper_side, -defender_centre * keeper_side)?.relu()?;
        let toward_attacker = output.affine(-attacker_side, defender_centre * attacker_side)?.relu()?;
        let on_keeper_side = (&defender + ((keeper - &defender)? * toward_keeper)?)?;
        per_robot.push((on_keeper_side + ((attacker - &defender)? * toward_attacker)?)?);
    }
    Ok(Tensor::cat(&per_robot, 1)?.sum(1)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::{Device, Var};
    use rand::SeedableRng;

    /// Role values `[A, D, G]` per robot: robot 0 `[1, 2, 4]`, robot 1 `[0, -1, 3]`, robot 2
    /// `[5, 5, 5]`.
    fn role_values(rows: usize) -> Tensor {
        let row = [1f32, 2.0, 4.0, 0.0, -1.0, 3.0, 5.0, 5.0, 5.0];
        Tensor::new(vec![row.to_vec(); rows], &Device::Cpu).unwrap()
    }

    #[test]
    fn at_a_roles_middle_the_value_is_the_roles() {
        let centre = Role::ddpg_center;
        let actions = [
            [centre(Role::Attacker), centre(Role::Defender), centre(Role::Goalkeeper)],
            [centre(Role::Goalkeeper), centre(Role::Attacker), centre(Role::Defender)],
        ];
        let value = per_robot_value(&role_values(2), &Tensor::new(&actions, &Device::Cpu).unwrap()).unwrap();
        let value = value.to_vec1::<f32>().unwrap();
        assert!((value[0] - (1.0 - 1.0 + 5.0)).abs() < 1e-6, "A, D, G: {value:?}");
        assert!((value[1] - (4.0 + 0.0 + 5.0)).abs() < 1e-6, "G, A, D: {value:?}");
    }

    #[test]
    fn between_middles_the_value_is_on_the_line_and_its_slope_points_to_the_better_role() {
        let actions = Var::new(&[[-0.335f32, 0.335, -0.9]], &Device::Cpu).unwrap();
        let value = per_robot_value(&role_values(1), actions.as_tensor()).unwrap();
        // Robot 0 halfway from D (2) to A (1); robot 1 halfway from D (−1) to G (3); robot 2 flat.
        let expected = 1.5 + 1.0 + 5.0;
        assert!((value.to_vec1::<f32>().unwrap()[0] - expected).abs() < 1e-5, "{value}");
        let slopes = value.sum_all().unwrap().backward().unwrap();
        let slopes = slopes.get(actions.as_tensor()).unwrap().to_vec2::<f32>().unwrap()[0].clone();
        assert!((slopes[0] - 1.0 / 0.67).abs() < 1e-4, "toward D, the better of A and D: {slopes:?}");
        assert!((slopes[1] - 4.0 / 0.67).abs() < 1e-4, "toward G: {slopes:?}");
        assert_eq!(slopes[2], 0.0, "all roles alike: {slopes:?}");
    }

    #[test]
    fn beyond_the_outer_middles_the_lines_carry_on_and_point_back_to_a_better_inner_role() {
        let actions = Var::new(&[[-0.95f32, 0.95, 0.0]], &Device::Cpu).unwrap();
        let value = per_robot_value(&role_values(1), actions.as_tensor()).unwrap();
        // Robot 0 on the A–D line carried past A, robot 1 on the D–G line past G, robot 2 at D.
        let expected = (2.0 - 0.95 / 0.67) + (-1.0 + 4.0 * 0.95 / 0.67) + 5.0;
        assert!((value.to_vec1::<f32>().unwrap()[0] - expected).abs() < 1e-4, "{value}, expected {expected}");
        let slopes = value.sum_all().unwrap().backward().unwrap();
        let slopes = slopes.get(actions.as_tensor()).unwrap().to_vec2::<f32>().unwrap()[0].clone();
        assert!(slopes[0] > 0.0, "A (1) is worse than D (2): up, {slopes:?}");
        assert!(slopes[1] > 0.0, "G (3) is better than D (−1): further up, toward the clamp, {slopes:?}");
    }

    #[test]
    fn the_joint_critic_sees_observation_and_action_and_the_per_robot_one_the_observation_alone() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let net = CriticKind::Joint.network(&[8], &mut rng).unwrap();
        let (obs, action) = ([0.1f32; OBS_DIM], [0.5f32, -0.5, 0.0]);
        let pair: Vec<f32> = obs.iter().chain(&action).copied().collect();
        let value = CriticKind::Joint
            .value(&net, &Tensor::new(&[obs], &Device::Cpu).unwrap(), &Tensor::new(&[action], &Device::Cpu).unwrap())
            .unwrap();
        assert_eq!(value.to_vec1::<f32>().unwrap(), net.forward_one(&pair).unwrap());
        let per_robot = CriticKind::PerRobot.network(&[8], &mut rng).unwrap();
        assert_eq!(per_robot.dims(), &[OBS_DIM, 8, 9]);
    }
}
