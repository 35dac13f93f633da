//! Learning the coach: the training environment, one trainer per algorithm (Double DQN, DDPG),
//! and what they share (networks, replay, logs, checkpoints).

pub mod command;
pub mod ddpg;
pub mod ddqn;
pub mod env;
pub mod error;
pub mod net;
pub mod replay;
pub mod run;
