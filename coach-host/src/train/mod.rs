//! Learning the coach: the training environment, one trainer per algorithm (Double DQN, DDPG),
//! what they share (networks, replay, logs, checkpoints), the trials that pick the network a run
//! ships, and a rollout planner that plans the learner's formations on copies of the match, or a team's
//! on matches rebuilt from what it sees.

#[cfg(feature = "cli")]
pub mod action_values;
#[cfg(feature = "cli")]
pub mod command;
#[cfg(feature = "cli")]
pub mod ddpg;
#[cfg(feature = "cli")]
pub mod ddqn;
pub mod env;
#[cfg(feature = "cli")]
pub mod error;
#[cfg(feature = "cli")]
pub mod net;
pub mod planner;
#[cfg(feature = "cli")]
pub mod replay;
#[cfg(feature = "cli")]
pub mod run;
#[cfg(feature = "cli")]
pub mod selection;
pub mod self_play;
pub mod team_planner;
