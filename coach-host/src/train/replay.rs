//! Experience replay: a fixed-capacity ring of transitions, sampled uniformly into batches.
//!
//! Observations are stored flat (`capacity × obs_dim` floats, allocated once), actions as
//! `action_dim` floats (a formation index for DDQN, three tanh values for DDPG). When full, the
//! oldest transition is overwritten.

use super::error::Result;
use candle_core::{Device, Tensor};
use rand::Rng;
use rand_pcg::Pcg64Mcg;

/// A batch of transitions as tensors: `obs [B, obs_dim]`, `actions [B, action_dim]`,
/// `rewards [B]`, `next_obs [B, obs_dim]`, `dones [B]` (1.0 when the episode ended).
pub struct Batch {
    /// Observations.
    pub obs: Tensor,
    /// Actions taken.
    pub actions: Tensor,
    /// Rewards earned.
    pub rewards: Tensor,
    /// Observations after the action.
    pub next_obs: Tensor,
    /// 1.0 where the episode ended, else 0.0.
    pub dones: Tensor,
}

/// The replay buffer.
pub struct Replay {
    obs_dim: usize,
    action_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<f32>,
    rewards: Vec<f32>,
    dones: Vec<f32>,
}

impl Replay {
    /// An empty buffer for `capacity` transitions.
    pub fn new(capacity: usize, obs_dim: usize, action_dim: usize) -> Replay {
        let capacity = capacity.max(1);
        Replay {
            obs_dim,
            action_dim,
            capacity,
            len: 0,
            next: 0,
            obs: vec![0.0; capacity * obs_dim],
            next_obs: vec![0.0; capacity * obs_dim],
            actions: vec![0.0; capacity * action_dim],
            rewards: vec![0.0; capacity],
            dones: vec![0.0; capacity],
        }
    }

    /// Transitions held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when nothing has been stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Stores one transition, overwriting the oldest when full.
    pub fn push(&mut self, obs: &[f32], action: &[f32], reward: f32, next_obs: &[f32], done: bool) {
        let i = self.next;
        let (o, a) = (self.obs_dim, self.action_dim);
        self.obs[i * o..(i + 1) * o].copy_from_slice(&obs[..o]);
        self.next_obs[i * o..(i + 1) * o].copy_from_slice(&next_obs[..o]);
        self.actions[i * a..(i + 1) * a].copy_from_slice(&action[..a]);
        self.rewards[i] = reward;
        self.dones[i] = if done { 1.0 } else { 0.0 };
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// `batch` transitions drawn uniformly with replacement.
    pub fn sample(&self, batch: usize, rng: &mut Pcg64Mcg) -> Result<Batch> {
        let (o, a) = (self.obs_dim, self.action_dim);
        let mut obs = Vec::with_capacity(batch * o);
        let mut next_obs = Vec::with_capacity(batch * o);
        let mut actions = Vec::with_capacity(batch * a);
        let mut rewards = Vec::with_capacity(batch);
        let mut dones = Vec::with_capacity(batch);
        for _ in 0..batch {
            let i = rng.random_range(0..self.len.max(1));
            obs.extend_from_slice(&self.obs[i * o..(i + 1) * o]);
            next_obs.extend_from_slice(&self.next_obs[i * o..(i + 1) * o]);
            actions.extend_from_slice(&self.actions[i * a..(i + 1) * a]);
            rewards.push(self.rewards[i]);
            dones.push(self.dones[i]);
        }
        let dev = &Device::Cpu;
        Ok(Batch {
            obs: Tensor::from_vec(obs, (batch, o), dev)?,
            actions: Tensor::from_vec(actions, (batch, a), dev)?,
            rewards: Tensor::from_vec(rewards, batch, dev)?,
            next_obs: Tensor::from_vec(next_obs, (batch, o), dev)?,
            dones: Tensor::from_vec(dones, batch, dev)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_ring_overwrites_the_oldest_and_samples_what_it_holds() {
        let mut r = Replay::new(3, 2, 1);
        for i in 0..5 {
            let x = i as f32;
            r.push(&[x, x], &[x], x, &[x + 1.0, x + 1.0], i == 4);
        }
        assert_eq!(r.len(), 3);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let b = r.sample(50, &mut rng).unwrap();
        let rewards = b.rewards.to_vec1::<f32>().unwrap();
        assert!(rewards.iter().all(|x| [2.0, 3.0, 4.0].contains(x)), "{rewards:?}");
        let obs = b.obs.to_vec2::<f32>().unwrap();
        let next = b.next_obs.to_vec2::<f32>().unwrap();
        let dones = b.dones.to_vec1::<f32>().unwrap();
        for k in 0..50 {
            assert_eq!(obs[k][0], rewards[k]);
            assert_eq!(next[k][0], rewards[k] + 1.0);
            assert_eq!(dones[k] == 1.0, rewards[k] == 4.0);
        }
    }
}
