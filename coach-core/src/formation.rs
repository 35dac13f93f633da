//! Roles, formations, and the 27 actions a coach chooses among.
//!
//! A [`Formation`] gives each of the three robots a [`Role`]. The Coach-RL code numbers the 27
//! formations as three base-3 digits, robot 0 first (most significant), with 0 = attacker,
//! 1 = defender, 2 = goalkeeper: action 0 is `AAA`, action 26 is `GGG`. A DDPG actor has three tanh
//! outputs, one per robot, mapped to roles by thresholds at ±0.34 ([`Formation::from_ddpg`]).
//!
//! ```
//! use coach_core::formation::{Formation, Role};
//! let f: Formation = "GDA".parse().unwrap();
//! assert_eq!(f, Formation::BALANCED);
//! assert_eq!(Formation::from_index(f.index()), Some(f));
//! assert_eq!(Formation::from_ddpg([0.9, 0.0, -0.9]), f);
//! assert_eq!(f.roles()[2], Role::Attacker);
//! ```

use core::fmt;
use core::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::world::ROBOTS_PER_TEAM;

/// Number of distinct formations (3 roles for each of 3 robots).
pub const FORMATION_COUNT: usize = 27;
/// A DDPG output below this is an attacker.
pub const DDPG_ATTACKER_BELOW: f32 = -0.34;
/// A DDPG output below this (and not an attacker) is a defender; otherwise a goalkeeper.
pub const DDPG_DEFENDER_BELOW: f32 = 0.34;

/// What one robot does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Role {
    /// Reach the ball and score.
    Attacker,
    /// Hold a line between the ball and the own goal.
    Defender,
    /// Hold a line just in front of the own goal.
    Goalkeeper,
}

impl Role {
    /// The digit the action numbering uses.
    pub const fn digit(self) -> u8 {
        match self {
            Role::Attacker => 0,
            Role::Defender => 1,
            Role::Goalkeeper => 2,
        }
    }

    /// The role of a digit, if it is 0, 1 or 2.
    pub const fn from_digit(d: u8) -> Option<Role> {
        match d {
            0 => Some(Role::Attacker),
            1 => Some(Role::Defender),
            2 => Some(Role::Goalkeeper),
            _ => None,
        }
    }

    /// `A`, `D` or `G`.
    pub const fn letter(self) -> char {
        match self {
            Role::Attacker => 'A',
            Role::Defender => 'D',
            Role::Goalkeeper => 'G',
        }
    }

    /// The role of a letter `A`, `D` or `G` (either case).
    pub const fn from_letter(c: char) -> Option<Role> {
        match c {
            'A' | 'a' => Some(Role::Attacker),
            'D' | 'd' => Some(Role::Defender),
            'G' | 'g' => Some(Role::Goalkeeper),
            _ => None,
        }
    }

    /// The role a DDPG output selects.
    pub fn from_ddpg(x: f32) -> Role {
        if x < DDPG_ATTACKER_BELOW {
            Role::Attacker
        } else if x < DDPG_DEFENDER_BELOW {
            Role::Defender
        } else {
            // NaN lands here too: the most defensive choice is the safe one.
            Role::Goalkeeper
        }
    }

    /// A DDPG output in the middle of this role's range (for targets and tests).
    pub const fn ddpg_center(self) -> f32 {
        match self {
            Role::Attacker => -0.67,
            Role::Defender => 0.0,
            Role::Goalkeeper => 0.67,
        }
    }
}

/// The paper's four classes of formation, by how many attackers they have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum FormationClass {
    /// Three attackers.
    VeryOffensive,
    /// Two attackers.
    Offensive,
    /// One attacker.
    Defensive,
    /// No attacker.
    VeryDefensive,
}

/// A role for each robot, by robot id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Formation(pub [Role; ROBOTS_PER_TEAM]);

impl Formation {
    /// `AAA`: the paper's "heavily offensive" opponent.
    pub const HEAVILY_OFFENSIVE: Formation = Formation([Role::Attacker; 3]);
    /// `GAA`: the paper's "offensive" opponent.
    pub const OFFENSIVE: Formation = Formation([Role::Goalkeeper, Role::Attacker, Role::Attacker]);
    /// `GDA`: the paper's "balanced" opponent.
    pub const BALANCED: Formation = Formation([Role::Goalkeeper, Role::Defender, Role::Attacker]);

    /// The roles, by robot id.
    pub const fn roles(&self) -> [Role; ROBOTS_PER_TEAM] {
        self.0
    }

    /// The action index, 0..27.
    pub const fn index(&self) -> u8 {
        self.0[0].digit() * 9 + self.0[1].digit() * 3 + self.0[2].digit()
    }

    /// The formation of an action index, if it is below 27.
    pub const fn from_index(index: u8) -> Option<Formation> {
        if index as usize >= FORMATION_COUNT {
            return None;
        }
        match (Role::from_digit(index / 9), Role::from_digit(index / 3 % 3), Role::from_digit(index % 3)) {
            (Some(a), Some(b), Some(c)) => Some(Formation([a, b, c])),
            _ => None,
        }
    }

    /// All 27 formations in action order.
    pub fn all() -> impl Iterator<Item = Formation> {
        (0..FORMATION_COUNT as u8).filter_map(Formation::from_index)
    }

    /// The formation three DDPG outputs select.
    pub fn from_ddpg(outputs: [f32; ROBOTS_PER_TEAM]) -> Formation {
        Formation(outputs.map(Role::from_ddpg))
    }

    /// How many robots play `role`.
    pub fn count(&self, role: Role) -> usize {
        self.0.iter().filter(|r| **r == role).count()
    }

    /// The paper's class of this formation.
    pub fn class(&self) -> FormationClass {
        match self.count(Role::Attacker) {
            3 => FormationClass::VeryOffensive,
            2 => FormationClass::Offensive,
            1 => FormationClass::Defensive,
            _ => FormationClass::VeryDefensive,
        }
    }

    /// The three letters, e.g. `*b"GDA"`.
    pub fn letters(&self) -> [u8; ROBOTS_PER_TEAM] {
        // Role letters are ASCII.
        self.0.map(|r| r.letter() as u8)
    }
}

/// Why text did not name a formation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParseFormationError {
    /// Not exactly three letters.
    WrongLength,
    /// A letter other than A, D or G.
    BadLetter(char),
}

impl fmt::Display for ParseFormationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseFormationError::WrongLength => write!(f, "a formation is three letters, one per robot (e.g. GDA)"),
            ParseFormationError::BadLetter(c) => {
                write!(f, "'{c}' is not a role: use A (attacker), D (defender) or G (goalkeeper)")
            }
        }
    }
}

impl core::error::Error for ParseFormationError {}

impl FromStr for Formation {
    type Err = ParseFormationError;

    fn from_str(s: &str) -> Result<Formation, ParseFormationError> {
        let mut roles = [Role::Attacker; ROBOTS_PER_TEAM];
        let mut chars = s.chars();
        for slot in roles.iter_mut() {
            let c = chars.next().ok_or(ParseFormationError::WrongLength)?;
            *slot = Role::from_letter(c).ok_or(ParseFormationError::BadLetter(c))?;
        }
        if chars.next().is_some() {
            return Err(ParseFormationError::WrongLength);
        }
        Ok(Formation(roles))
    }
}

impl fmt::Display for Formation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for r in self.0 {
            write!(f, "{}", r.letter())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_numbering_is_the_papers() {
        assert_eq!(Formation::from_index(0), Some(Formation::HEAVILY_OFFENSIVE));
        assert_eq!(Formation::from_index(26), Some(Formation([Role::Goalkeeper; 3])));
        assert_eq!(Formation::BALANCED.index(), 2 * 9 + 3);
        assert_eq!(Formation::OFFENSIVE.index(), 18);
        assert_eq!(Formation::from_index(27), None);
        assert_eq!(Formation::all().count(), 27);
    }

    #[test]
    fn ddpg_thresholds() {
        assert_eq!(Role::from_ddpg(-0.35), Role::Attacker);
        assert_eq!(Role::from_ddpg(-0.34), Role::Defender);
        assert_eq!(Role::from_ddpg(0.3399), Role::Defender);
        assert_eq!(Role::from_ddpg(0.34), Role::Goalkeeper);
        assert_eq!(Role::from_ddpg(f32::NAN), Role::Goalkeeper);
        for r in [Role::Attacker, Role::Defender, Role::Goalkeeper] {
            assert_eq!(Role::from_ddpg(r.ddpg_center()), r);
        }
    }

    #[test]
    fn classes_count_attackers() {
        assert_eq!(Formation::HEAVILY_OFFENSIVE.class(), FormationClass::VeryOffensive);
        assert_eq!(Formation::OFFENSIVE.class(), FormationClass::Offensive);
        assert_eq!(Formation::BALANCED.class(), FormationClass::Defensive);
        assert_eq!("GGD".parse::<Formation>().unwrap().class(), FormationClass::VeryDefensive);
    }

    #[test]
    fn parsing_refuses_bad_text() {
        assert_eq!("GD".parse::<Formation>(), Err(ParseFormationError::WrongLength));
        assert_eq!("GDAA".parse::<Formation>(), Err(ParseFormationError::WrongLength));
        assert_eq!("GXA".parse::<Formation>(), Err(ParseFormationError::BadLetter('X')));
        assert_eq!("gda".parse::<Formation>(), Ok(Formation::BALANCED));
        assert_eq!(&Formation::BALANCED.letters(), b"GDA");
    }

    proptest! {
        #[test]
        fn index_and_formation_are_a_bijection(i in 0u8..27) {
            let f = Formation::from_index(i).unwrap();
            prop_assert_eq!(f.index(), i);
        }

        #[test]
        fn any_ddpg_output_gives_a_formation(a in any::<f32>(), b in any::<f32>(), c in any::<f32>()) {
            let f = Formation::from_ddpg([a, b, c]);
            prop_assert!((f.index() as usize) < FORMATION_COUNT);
        }
    }
}
