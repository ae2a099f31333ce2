//! The five options of the paper's Table 1 and sets of them.

use std::fmt;
use std::str::FromStr;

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

/// A set of options as bits (bit i = [`OptionKind::from_index`]`(i)`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct OptionMask(pub u8);

impl OptionMask {
    /// No option.
    pub const NONE: OptionMask = OptionMask(0);
    /// All five options.
    pub const ALL: OptionMask = OptionMask((1 << OPTION_COUNT) - 1);

    /// Whether `kind` is in the set.
    pub fn contains(self, kind: OptionKind) -> bool {
        self.0 >> kind.index() & 1 == 1
    }

    /// The set with `kind` added.
    pub fn with(self, kind: OptionKind) -> OptionMask {
        OptionMask(self.0 | 1 << kind.index())
    }

    /// The set with `kind` removed.
    pub fn without(self, kind: OptionKind) -> OptionMask {
        OptionMask(self.0 & !(1 << kind.index()))
    }

    /// The options in both sets.
    pub fn intersect(self, other: OptionMask) -> OptionMask {
        OptionMask(self.0 & other.0)
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Number of options in the set.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The option of the set with the greatest `key` (by `>`; among equal keys, or
    /// keys that do not compare, the first in index order), `None` for the empty set.
    pub fn best_by<K: PartialOrd>(self, key: impl Fn(OptionKind) -> K) -> Option<OptionKind> {
        let mut best: Option<(OptionKind, K)> = None;
        for k in self.iter() {
            let v = key(k);
            if best.as_ref().is_none_or(|(_, b)| v > *b) {
                best = Some((k, v));
            }
        }
        best.map(|(k, _)| k)
    }

    /// The options in the set, in index order.
    pub fn iter(self) -> impl Iterator<Item = OptionKind> {
        OptionKind::ALL
            .into_iter()
            .filter(move |k| self.contains(*k))
    }
}

impl FromIterator<OptionKind> for OptionMask {
    fn from_iter<I: IntoIterator<Item = OptionKind>>(iter: I) -> Self {
        iter.into_iter().fold(OptionMask::NONE, OptionMask::with)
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
