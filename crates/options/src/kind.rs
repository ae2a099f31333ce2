//! The five options of the paper's Table 1 and sets of them.

use std::fmt;
use std::str::FromStr;

use wisemove_policy::{Choice, Mask};

/// One of the five manoeuvres (options). In JSON, its name (`"Stop"`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(try_from = "String", into = "&'static str")]
pub enum OptionKind {
    /// Keep the lane while driving.
    KeepLane,
    /// Stop in the stop region.
    Stop,
    /// Wait in the stop region, then drive into the intersection.
    Wait,
    /// Follow the vehicle ahead.
    Follow,
    /// Change to the other lane.
    ChangeLane,
}

/// Number of options.
pub const OPTION_COUNT: usize = 5;

impl OptionKind {
    /// Every option, in index order.
    pub const ALL: [OptionKind; OPTION_COUNT] = [
        OptionKind::KeepLane,
        OptionKind::Stop,
        OptionKind::Wait,
        OptionKind::Follow,
        OptionKind::ChangeLane,
    ];

    /// The option's name as written in configurations and traces (`KeepLane`, ...).
    pub fn name(self) -> &'static str {
        match self {
            OptionKind::KeepLane => "KeepLane",
            OptionKind::Stop => "Stop",
            OptionKind::Wait => "Wait",
            OptionKind::Follow => "Follow",
            OptionKind::ChangeLane => "ChangeLane",
        }
    }

    /// The option's index (its bit in an [`OptionMask`], its slot in arrays).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The option of index `i`.
    pub fn from_index(i: usize) -> Option<OptionKind> {
        OptionKind::ALL.get(i).copied()
    }

    /// The option called `name`; the error lists the valid names.
    pub fn from_name(name: &str) -> Result<OptionKind, UnknownOption> {
        OptionKind::ALL
            .iter()
            .copied()
            .find(|k| k.name() == name)
            .ok_or_else(|| UnknownOption(name.to_string()))
    }
}

impl fmt::Display for OptionKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl TryFrom<String> for OptionKind {
    type Error = UnknownOption;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        OptionKind::from_name(&s)
    }
}

impl From<OptionKind> for &'static str {
    fn from(k: OptionKind) -> &'static str {
        k.name()
    }
}

impl FromStr for OptionKind {
    type Err = UnknownOption;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        OptionKind::from_name(s)
    }
}

/// An unknown option name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown option `{0}`: expected one of KeepLane, Stop, Wait, Follow, ChangeLane")]
pub struct UnknownOption(pub String);

/// A set of options: the one mask type ([`Mask`]) of [`OptionKind`]s, bit `i` =
/// [`OptionKind::from_index`]`(i)`, the same bits as the high-level learner's
/// action mask ([`Mask::cast`]).
pub type OptionMask = Mask<OptionKind>;

impl Choice for OptionKind {
    const COUNT: usize = OPTION_COUNT;
    fn index(self) -> usize {
        OptionKind::index(self)
    }
    fn from_index(i: usize) -> Option<OptionKind> {
        OptionKind::from_index(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_valid_ones() {
        for k in OptionKind::ALL {
            assert_eq!(OptionKind::from_name(k.name()), Ok(k));
            assert_eq!(OptionKind::from_index(k.index()), Some(k));
        }
        let err = OptionKind::from_name("Park").unwrap_err().to_string();
        assert!(err.contains("Park") && err.contains("ChangeLane"), "{err}");
    }

    #[test]
    fn masks() {
        let m: OptionMask = [OptionKind::Stop, OptionKind::Follow].into_iter().collect();
        assert!(m.contains(OptionKind::Stop) && !m.contains(OptionKind::Wait));
        assert_eq!(m.len(), 2);
        assert_eq!(
            m.iter().collect::<Vec<_>>(),
            vec![OptionKind::Stop, OptionKind::Follow]
        );
        assert_eq!(OptionMask::ALL.len(), 5);
        assert!(OptionMask::NONE.is_empty());
        assert_eq!(
            m.without(OptionKind::Stop).iter().collect::<Vec<_>>(),
            vec![OptionKind::Follow]
        );
        assert_eq!(m.without(OptionKind::Wait), m);
        // an option's bit is its index, the high-level learner's action
        assert_eq!(m.bits(), 0b01010);
        assert_eq!(m.cast::<usize>().iter().collect::<Vec<_>>(), vec![1, 3]);
        assert_eq!(OptionMask::from_bits(u64::MAX), OptionMask::ALL);
    }

    #[test]
    fn an_option_is_its_name_in_json() {
        assert_eq!(
            serde_json::to_string(&OptionKind::ChangeLane).unwrap(),
            "\"ChangeLane\""
        );
        let k: OptionKind = serde_json::from_str("\"Wait\"").unwrap();
        assert_eq!(k, OptionKind::Wait);
        let e = serde_json::from_str::<OptionKind>("\"Park\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown option `Park`"), "{e}");
    }

    #[test]
    fn best_by_takes_the_first_greatest_and_nothing_from_the_empty_set() {
        let m: OptionMask = [OptionKind::Stop, OptionKind::Wait, OptionKind::Follow]
            .into_iter()
            .collect();
        let key = |k: OptionKind| if k == OptionKind::Stop { 1 } else { 2 };
        assert_eq!(m.best_by(key), Some(OptionKind::Wait));
        assert_eq!(m.best_by(|_| f64::NAN), Some(OptionKind::Stop));
        assert_eq!(OptionMask::NONE.best_by(|k| k.index()), None);
    }
}
