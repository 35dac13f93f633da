//! The policy: what picks a formation from an observation, and how a network's raw outputs
//! become one.
//!
//! A [`Policy`] sees the stacked [`Observation`] and answers with a [`Decision`]: the formation
//! and, for logging, the raw outputs it came from. Networks end in one of two heads
//! ([`OutputMapping`]):
//!
//! - **Q-values** (DQN and friends): 27 outputs, one per action in
//!   [`Formation::from_index`] order; the largest wins, the lowest index on ties. NaN never wins;
//!   if every output is NaN the policy has failed ([`PolicyError::NotFinite`]).
//! - **DDPG**: 3 outputs, one per robot, mapped by [`Formation::from_ddpg`]; any NaN is a failure.
//!
//! [`FixedPolicy`] always answers the same formation: the baseline, and a stand-in in tests.
//! Policies take `&mut self` so that one may keep state (a recurrent network, an exploration
//! schedule); a coach's determinism holds as long as its policy's does.
//!
//! ```
//! use coach_core::formation::Formation;
//! use coach_core::observation::OBS_DIM;
//! use coach_core::policy::{FixedPolicy, OutputMapping, Policy};
//! let mut q = [0.0; 27];
//! q[Formation::BALANCED.index() as usize] = 1.0;
//! assert_eq!(OutputMapping::QValues.formation(&q), Ok(Formation::BALANCED));
//! assert_eq!(OutputMapping::Ddpg.formation(&[0.9, 0.0, -0.9]), Ok(Formation::BALANCED));
//! let mut baseline = FixedPolicy(Formation::OFFENSIVE);
//! assert_eq!(baseline.decide(&[0.0; OBS_DIM]).unwrap().formation, Formation::OFFENSIVE);
//! ```

use core::fmt;

use crate::formation::{FORMATION_COUNT, Formation};
use crate::observation::Observation;
use crate::world::ROBOTS_PER_TEAM;

/// Most outputs any [`OutputMapping`] reads (the Q-value head's 27).
pub const MAX_POLICY_OUTPUTS: usize = FORMATION_COUNT;

/// How a network's outputs become a formation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum OutputMapping {
    /// 27 Q-values in action order; the largest wins (lowest index on ties, NaN never).
    QValues,
    /// 3 DDPG actor outputs, one per robot, mapped by [`Formation::from_ddpg`].
    Ddpg,
}

const _: () = assert!(ROBOTS_PER_TEAM <= MAX_POLICY_OUTPUTS);

impl OutputMapping {
    /// Number of outputs this mapping reads.
    pub const fn outputs(self) -> usize {
        match self {
            OutputMapping::QValues => FORMATION_COUNT,
            OutputMapping::Ddpg => ROBOTS_PER_TEAM,
        }
    }

    /// The formation `outputs` select; `outputs` must have exactly [`outputs`](Self::outputs)
    /// values.
    pub fn formation(self, outputs: &[f32]) -> Result<Formation, PolicyError> {
        let expected = self.outputs();
        if outputs.len() != expected {
            return Err(PolicyError::WrongOutputCount { expected, got: outputs.len() });
        }
        match self {
            OutputMapping::QValues => {
                let mut best: Option<(usize, f32)> = None;
                for (i, &q) in outputs.iter().enumerate() {
                    // Strictly greater: the first of equal values keeps its place; NaN compares false.
                    if !q.is_nan() && best.is_none_or(|(_, b)| q > b) {
                        best = Some((i, q));
                    }
                }
                let (index, _) = best.ok_or(PolicyError::NotFinite)?;
                u8::try_from(index).ok().and_then(Formation::from_index).ok_or(PolicyError::NotFinite)
            }
            OutputMapping::Ddpg => match outputs {
                [a, b, c] if !(a.is_nan() || b.is_nan() || c.is_nan()) => Ok(Formation::from_ddpg([*a, *b, *c])),
                _ => Err(PolicyError::NotFinite),
            },
        }
    }

    /// The code a model blob stores: 0 Q-values, 1 DDPG.
    pub const fn code(self) -> u8 {
        match self {
            OutputMapping::QValues => 0,
            OutputMapping::Ddpg => 1,
        }
    }

    /// The mapping a code names, if any.
    pub const fn from_code(code: u8) -> Option<OutputMapping> {
        match code {
            0 => Some(OutputMapping::QValues),
            1 => Some(OutputMapping::Ddpg),
            _ => None,
        }
    }
}

impl fmt::Display for OutputMapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            OutputMapping::QValues => "q-values",
            OutputMapping::Ddpg => "ddpg",
        })
    }
}

/// A policy's answer: the formation, and the raw outputs it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// The formation chosen.
    pub formation: Formation,
    /// The raw outputs; only the first `len` mean anything.
    pub outputs: [f32; MAX_POLICY_OUTPUTS],
    /// How many of `outputs` were produced (0 for a policy without outputs, such as
    /// [`FixedPolicy`]).
    pub len: usize,
}

impl Decision {
    /// A decision with no raw outputs.
    pub const fn without_outputs(formation: Formation) -> Decision {
        Decision { formation, outputs: [0.0; MAX_POLICY_OUTPUTS], len: 0 }
    }

    /// The decision `mapping` makes from `outputs`, which it keeps.
    pub fn from_outputs(mapping: OutputMapping, outputs: &[f32]) -> Result<Decision, PolicyError> {
        let formation = mapping.formation(outputs)?;
        let mut decision = Decision::without_outputs(formation);
        // `formation` checked the length against the mapping's, which is at most the capacity.
        if let Some(slot) = decision.outputs.get_mut(..outputs.len()) {
            slot.copy_from_slice(outputs);
            decision.len = outputs.len();
        }
        Ok(decision)
    }

    /// The raw outputs produced.
    pub fn outputs(&self) -> &[f32] {
        self.outputs.get(..self.len).unwrap_or(&self.outputs)
    }
}

/// What picks the formation.
pub trait Policy {
    /// The decision for this observation.
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError>;

    /// Forgets what it kept from earlier decisions; the coach calls it when it starts over (a
    /// new match or half). Stateless policies keep the default, which does nothing.
    fn reset(&mut self) {}
}

impl<P: Policy + ?Sized> Policy for &mut P {
    fn decide(&mut self, obs: &Observation) -> Result<Decision, PolicyError> {
        (**self).decide(obs)
    }

    fn reset(&mut self) {
        (**self).reset();
    }
}

/// Always the same formation, whatever it sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct FixedPolicy(pub Formation);

impl Policy for FixedPolicy {
    fn decide(&mut self, _obs: &Observation) -> Result<Decision, PolicyError> {
        Ok(Decision::without_outputs(self.0))
    }
}

/// Why a policy gave no formation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PolicyError {
    /// The outputs were NaN where a value was needed: every Q-value, or any DDPG output.
    NotFinite,
    /// The network produced a different number of outputs than its mapping reads.
    WrongOutputCount {
        /// Outputs the mapping reads.
        expected: usize,
        /// Outputs produced.
        got: usize,
    },
    /// The network takes a different number of inputs than an observation has.
    WrongInputCount {
        /// Inputs the network takes.
        expected: usize,
        /// Inputs given.
        got: usize,
    },
    /// The policy's own machinery failed (e.g. a host inference runtime).
    Failed,
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolicyError::NotFinite => write!(f, "the policy's outputs are NaN"),
            PolicyError::WrongOutputCount { expected, got } => {
                write!(f, "the policy produced {got} outputs where {expected} are needed")
            }
            PolicyError::WrongInputCount { expected, got } => {
                write!(f, "the network takes {expected} inputs but the observation has {got}")
            }
            PolicyError::Failed => write!(f, "the policy failed to run"),
        }
    }
}

impl core::error::Error for PolicyError {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::Role;
    use crate::observation::OBS_DIM;
    use proptest::prelude::*;

    #[test]
    fn q_values_take_the_first_largest_and_skip_nan() {
        let mut q = [0.0; 27];
        q[5] = 2.0;
        q[9] = 2.0;
        q[0] = f32::NAN;
        assert_eq!(OutputMapping::QValues.formation(&q), Ok(Formation::from_index(5).unwrap()));
        q[20] = f32::INFINITY;
        assert_eq!(OutputMapping::QValues.formation(&q), Ok(Formation::from_index(20).unwrap()));
        assert_eq!(OutputMapping::QValues.formation(&[f32::NAN; 27]), Err(PolicyError::NotFinite));
        assert_eq!(OutputMapping::QValues.formation(&[f32::NEG_INFINITY; 27]), Ok(Formation::HEAVILY_OFFENSIVE));
        assert_eq!(
            OutputMapping::QValues.formation(&q[..26]),
            Err(PolicyError::WrongOutputCount { expected: 27, got: 26 })
        );
    }

    #[test]
    fn ddpg_outputs_map_by_threshold_and_refuse_nan() {
        let centres = [Role::Goalkeeper, Role::Attacker, Role::Defender].map(Role::ddpg_center);
        assert_eq!(OutputMapping::Ddpg.formation(&centres), Ok("GAD".parse().unwrap()));
        assert_eq!(OutputMapping::Ddpg.formation(&[0.0, f32::NAN, 0.0]), Err(PolicyError::NotFinite));
        assert_eq!(
            OutputMapping::Ddpg.formation(&[0.0; 4]),
            Err(PolicyError::WrongOutputCount { expected: 3, got: 4 })
        );
    }

    #[test]
    fn codes_round_trip() {
        for m in [OutputMapping::QValues, OutputMapping::Ddpg] {
            assert_eq!(OutputMapping::from_code(m.code()), Some(m));
            assert!(m.outputs() <= MAX_POLICY_OUTPUTS);
        }
        assert_eq!(OutputMapping::from_code(2), None);
    }

    #[test]
    fn decisions_keep_their_outputs() {
        let d = Decision::from_outputs(OutputMapping::Ddpg, &[-1.0, 0.0, 1.0]).unwrap();
        assert_eq!(d.formation, "ADG".parse().unwrap());
        assert_eq!(d.outputs(), &[-1.0, 0.0, 1.0]);
        let mut fixed = FixedPolicy(Formation::BALANCED);
        let d = Policy::decide(&mut &mut fixed, &[0.0; OBS_DIM]).unwrap();
        assert_eq!((d.formation, d.outputs()), (Formation::BALANCED, &[][..]));
        let broken = Decision { len: 99, ..d };
        assert_eq!(broken.outputs().len(), MAX_POLICY_OUTPUTS);
    }

    proptest! {
        #[test]
        fn the_chosen_q_value_is_a_largest(q in proptest::array::uniform27(any::<f32>())) {
            match OutputMapping::QValues.formation(&q) {
                Ok(f) => {
                    let chosen = q[f.index() as usize];
                    prop_assert!(!chosen.is_nan());
                    prop_assert!(q.iter().all(|v| v.is_nan() || *v <= chosen));
                    prop_assert!(q[..f.index() as usize].iter().all(|v| v.is_nan() || *v < chosen));
                }
                Err(e) => {
                    prop_assert_eq!(e, PolicyError::NotFinite);
                    prop_assert!(q.iter().all(|v| v.is_nan()));
                }
            }
        }
    }
}
