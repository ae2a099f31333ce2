//! The one set of allowed discrete choices: [`Mask`], a bitset of at most 64
//! choices, typed by what a choice is ([`Choice`]).
//!
//! A learner's discrete actions are bare indices (`Mask<usize>`, what
//! `wisemove_rl`'s DQN chooses among); a hierarchy's options are their kind
//! (`Mask<OptionKind>`, `wisemove_options::OptionMask`). Both are the same bits:
//! bit `i` set means the choice of index `i` is allowed, so a set of options is
//! the high-level learner's action mask through [`Mask::cast`], bit for bit.

use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;

/// Largest number of choices a [`Mask`] holds (the width of its bits).
pub const MAX_CHOICES: usize = 64;

/// What a [`Mask`] holds: a discrete choice with an index in `0..COUNT`.
pub trait Choice: Copy {
    /// Number of choices (at most [`MAX_CHOICES`]).
    const COUNT: usize;
    /// The choice's index, below [`Choice::COUNT`] (its bit in a [`Mask`]).
    fn index(self) -> usize;
    /// The choice of index `i`; `None` when `i` is not below [`Choice::COUNT`].
    fn from_index(i: usize) -> Option<Self>;
}

/// A bare index: the actions of a learner that knows nothing of what they mean.
impl Choice for usize {
    const COUNT: usize = MAX_CHOICES;
    fn index(self) -> usize {
        self
    }
    fn from_index(i: usize) -> Option<usize> {
        (i < MAX_CHOICES).then_some(i)
    }
}

/// The first `n` bits set (all of them from [`MAX_CHOICES`] on).
const fn low_bits(n: usize) -> u64 {
    if n >= MAX_CHOICES {
        u64::MAX
    } else {
        (1 << n) - 1
    }
}

/// A set of allowed choices of `K` (see the module docs): bit `i` set means the
/// choice of index `i` is in the set. No bit at or beyond `K::COUNT` is ever set.
pub struct Mask<K = usize> {
    bits: u64,
    choice: PhantomData<fn() -> K>,
}

// By hand rather than derived: a derive would ask the same of `K`, which the
// bits do not need.
impl<K> Clone for Mask<K> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<K> Copy for Mask<K> {}
impl<K> PartialEq for Mask<K> {
    fn eq(&self, other: &Self) -> bool {
        self.bits == other.bits
    }
}
impl<K> Eq for Mask<K> {}
impl<K> Hash for Mask<K> {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.bits.hash(state);
    }
}

impl<K: Choice> Default for Mask<K> {
    /// The empty set.
    fn default() -> Self {
        Self::NONE
    }
}

impl<K: Choice + fmt::Debug> fmt::Debug for Mask<K> {
    /// The choices in the set, in index order: `{Stop, Follow}`, `{0, 2}`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set().entries(self.iter()).finish()
    }
}

impl<K: Choice> Mask<K> {
    /// No choice.
    pub const NONE: Self = Self::raw(0);
    /// Every choice of `K`.
    pub const ALL: Self = Self::raw(low_bits(K::COUNT));

    const fn raw(bits: u64) -> Self {
        Mask {
            bits,
            choice: PhantomData,
        }
    }

    /// The set of bits `bits` (bit `i` = the choice of index `i`); bits `K` has
    /// no choice for are dropped.
    pub const fn from_bits(bits: u64) -> Self {
        Self::raw(bits & low_bits(K::COUNT))
    }

    /// The first `n` choices (all of them when `n` is at least `K::COUNT`).
    pub const fn first(n: usize) -> Self {
        Self::from_bits(low_bits(n))
    }

    /// The set's bits (bit `i` = the choice of index `i`).
    pub const fn bits(self) -> u64 {
        self.bits
    }

    /// The same indices as a set of `L`'s choices (those `L` has no choice for
    /// dropped): a set of options as a learner's action mask, and back.
    pub const fn cast<L: Choice>(self) -> Mask<L> {
        Mask::from_bits(self.bits)
    }

    /// Whether `choice` is in the set.
    pub fn contains(self, choice: K) -> bool {
        let i = choice.index();
        i < MAX_CHOICES && self.bits >> i & 1 == 1
    }

    /// The set with `choice` added.
    pub fn with(self, choice: K) -> Self {
        let i = choice.index();
        debug_assert!(i < K::COUNT.min(MAX_CHOICES), "choice {i} beyond the mask");
        Self::from_bits(self.bits | 1u64.checked_shl(i as u32).unwrap_or(0))
    }

    /// The set with `choice` removed.
    pub fn without(self, choice: K) -> Self {
        match choice.index() {
            i if i < MAX_CHOICES => Self::raw(self.bits & !(1 << i)),
            _ => self,
        }
    }

    /// The choices in both sets.
    pub fn intersect(self, other: Self) -> Self {
        Self::raw(self.bits & other.bits)
    }

    /// Whether the set is empty.
    pub fn is_empty(self) -> bool {
        self.bits == 0
    }

    /// Number of choices in the set.
    pub fn len(self) -> usize {
        self.bits.count_ones() as usize
    }

    /// The choices in the set, in index order.
    pub fn iter(self) -> impl Iterator<Item = K> {
        let mut rest = self.bits;
        std::iter::from_fn(move || {
            if rest == 0 {
                return None;
            }
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            Some(i)
        })
        .filter_map(K::from_index)
    }

    /// The choice of the set with the greatest `key` (by `>`; among equal keys, or
    /// keys that do not compare, the first in index order), `None` for the empty set.
    pub fn best_by<V: PartialOrd>(self, key: impl Fn(K) -> V) -> Option<K> {
        let mut best: Option<(K, V)> = None;
        for k in self.iter() {
            let v = key(k);
            if best.as_ref().is_none_or(|(_, b)| v > *b) {
                best = Some((k, v));
            }
        }
        best.map(|(k, _)| k)
    }
}

impl<K: Choice> FromIterator<K> for Mask<K> {
    fn from_iter<I: IntoIterator<Item = K>>(iter: I) -> Self {
        iter.into_iter().fold(Self::NONE, Self::with)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three choices, to check what a small `COUNT` does to the bits.
    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Abc {
        A,
        B,
        C,
    }

    impl Choice for Abc {
        const COUNT: usize = 3;
        fn index(self) -> usize {
            self as usize
        }
        fn from_index(i: usize) -> Option<Abc> {
            [Abc::A, Abc::B, Abc::C].get(i).copied()
        }
    }

    #[test]
    fn a_mask_holds_its_choices_as_bits() {
        let m: Mask<Abc> = [Abc::C, Abc::A].into_iter().collect();
        assert_eq!(m.bits(), 0b101);
        assert!(m.contains(Abc::A) && !m.contains(Abc::B) && m.contains(Abc::C));
        assert_eq!((m.len(), m.is_empty()), (2, false));
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![Abc::A, Abc::C]);
        assert_eq!(m.with(Abc::B), Mask::ALL);
        assert_eq!(m.without(Abc::A).iter().collect::<Vec<_>>(), vec![Abc::C]);
        assert_eq!(m.without(Abc::B), m);
        assert_eq!(m.intersect(Mask::from_bits(0b110)).bits(), 0b100);
        assert_eq!(format!("{m:?}"), "{A, C}");
        assert_eq!(Mask::<Abc>::default(), Mask::NONE);
        assert!(Mask::<Abc>::NONE.is_empty());
        // bits beyond the choices are dropped
        assert_eq!(Mask::<Abc>::from_bits(u64::MAX), Mask::ALL);
        assert_eq!(Mask::<Abc>::ALL.bits(), 0b111);
        assert_eq!(Mask::<Abc>::first(2).bits(), 0b011);
        assert_eq!(Mask::<Abc>::first(9), Mask::ALL);
    }

    #[test]
    fn index_masks_span_64_actions_and_cast_bit_for_bit() {
        assert_eq!(Mask::<usize>::ALL.bits(), u64::MAX);
        assert_eq!(Mask::<usize>::first(64), Mask::ALL);
        assert_eq!(Mask::<usize>::first(2).bits(), 0b11);
        let m = Mask::<usize>::from_bits(1 << 63 | 0b10);
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![1, 63]);
        assert!(m.contains(63) && !m.contains(64) && !m.contains(0));
        assert_eq!(m.without(64), m);
        let typed: Mask<Abc> = m.cast();
        assert_eq!(typed.iter().collect::<Vec<_>>(), vec![Abc::B]);
        assert_eq!(typed.cast::<usize>().bits(), 0b10);
        let all: Mask<Abc> = Mask::ALL;
        assert_eq!(all.cast::<usize>().cast::<Abc>(), all);
    }

    #[test]
    fn best_by_takes_the_first_greatest_and_nothing_from_the_empty_set() {
        let m = Mask::<usize>::from_bits(0b1110);
        let key = |i: usize| if i == 1 { 1 } else { 2 };
        assert_eq!(m.best_by(key), Some(2));
        assert_eq!(m.best_by(|_| f64::NAN), Some(1));
        assert_eq!(Mask::<usize>::NONE.best_by(|i| i), None);
    }
}
