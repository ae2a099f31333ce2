//! Atomic propositions: the registry of their names and a valuation as a bit set.

use crate::error::VerifierError;
use crate::syntax::is_keyword;

/// The most atomic propositions a registry holds: one bit each in a [`Valuation`].
pub const MAX_APS: usize = 64;

/// The ordered names of the atomic propositions (APs); an AP's index is its bit
/// position in a [`Valuation`].
///
/// A registry may hide some of its APs ([`ApRegistry::restricted`]): a hidden AP
/// keeps its bit, so the visible ones keep theirs, but no formula may name it.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct ApRegistry {
    names: Vec<String>,
    /// Bit `i` set: AP `i` is hidden.
    hidden: u64,
}

impl ApRegistry {
    /// A registry of `names`, in order. Errors on an invalid name (not
    /// `[A-Za-z][A-Za-z0-9_]*` or a keyword), a duplicate, or more than [`MAX_APS`].
    pub fn new<I, S>(names: I) -> Result<ApRegistry, VerifierError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut reg = ApRegistry::default();
        for name in names {
            reg.push(name.into())?;
        }
        Ok(reg)
    }

    /// Appends one AP; used by [`ApRegistry::new`] and by the open parser.
    pub(crate) fn push(&mut self, name: String) -> Result<usize, VerifierError> {
        if !is_identifier(&name) {
            return Err(VerifierError::InvalidApName {
                name,
                reason: "an AP name is a letter followed by letters, digits or '_'",
            });
        }
        if is_keyword(&name) {
            return Err(VerifierError::InvalidApName {
                name,
                reason: "it is a reserved keyword (F G X U not and or true false)",
            });
        }
        if self.names.contains(&name) {
            return Err(VerifierError::DuplicateAp { name });
        }
        if self.names.len() == MAX_APS {
            return Err(VerifierError::TooManyAps { max: MAX_APS });
        }
        self.names.push(name);
        Ok(self.names.len() - 1)
    }

    /// This registry with only the APs whose bit is set in `visible` left visible:
    /// every AP keeps its index, so a valuation over this registry's bits serves
    /// the restricted one, and a formula naming a hidden AP is refused as naming an
    /// unknown one.
    pub fn restricted(&self, visible: u64) -> ApRegistry {
        ApRegistry {
            names: self.names.clone(),
            hidden: self.hidden | !visible,
        }
    }

    /// Whether AP `i` is registered and not hidden.
    pub fn is_visible(&self, i: usize) -> bool {
        i < self.names.len() && (self.hidden >> i) & 1 == 0
    }

    /// The bit index of the visible AP called `name`.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names
            .iter()
            .position(|n| n == name)
            .filter(|&i| self.is_visible(i))
    }

    /// The name of the visible AP of bit `i`.
    pub fn name(&self, i: usize) -> Option<&str> {
        self.is_visible(i).then(|| self.names[i].as_str())
    }

    /// The visible names, in bit order.
    pub fn visible_names(&self) -> impl Iterator<Item = &str> {
        (0..self.names.len()).filter_map(|i| self.name(i))
    }

    /// All names, in bit order, hidden ones included (each holds its bit).
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of APs, hidden ones included (the bits the registry spans).
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether no AP is registered.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Up to `n` registered names closest to `name`, for "did you mean" hints:
    /// those within an edit distance of a third of the name's length (at least 2),
    /// best first (ties alphabetical), or else the single closest name.
    pub fn closest(&self, name: &str, n: usize) -> Vec<String> {
        let mut scored: Vec<(usize, &str)> = self
            .visible_names()
            .map(|c| (edit_distance(name, c), c))
            .collect();
        scored.sort();
        let near = (name.chars().count() / 3).max(2);
        let keep = scored
            .iter()
            .take_while(|(d, _)| *d <= near)
            .count()
            .clamp(1, n.max(1));
        scored
            .into_iter()
            .take(keep.min(n))
            .map(|(_, c)| c.to_string())
            .collect()
    }
}

/// Whether `s` matches `[A-Za-z][A-Za-z0-9_]*`.
pub(crate) fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let subst = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = subst.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The truth of every AP in one state: bit `i` is AP `i` of the registry.
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash, Debug)]
pub struct Valuation(pub u64);

impl Valuation {
    /// Whether AP `i` holds (false for `i >= 64`).
    #[inline]
    pub fn get(self, i: usize) -> bool {
        i < MAX_APS && (self.0 >> i) & 1 == 1
    }

    /// Sets AP `i` (ignored for `i >= 64`).
    #[inline]
    pub fn set(&mut self, i: usize, on: bool) {
        if i < MAX_APS {
            if on {
                self.0 |= 1 << i;
            } else {
                self.0 &= !(1 << i);
            }
        }
    }

    /// A copy with AP `i` set to `on`.
    #[inline]
    pub fn with(mut self, i: usize, on: bool) -> Valuation {
        self.set(i, on);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_rejects_bad_names_duplicates_and_overflow() {
        assert!(ApRegistry::new(["a", "b_1"]).is_ok());
        assert!(matches!(
            ApRegistry::new(["1a"]),
            Err(VerifierError::InvalidApName { .. })
        ));
        assert!(matches!(
            ApRegistry::new(["and"]),
            Err(VerifierError::InvalidApName { .. })
        ));
        assert!(matches!(
            ApRegistry::new(["a", "a"]),
            Err(VerifierError::DuplicateAp { .. })
        ));
        let many: Vec<String> = (0..65).map(|i| format!("p{i}")).collect();
        assert!(matches!(
            ApRegistry::new(many),
            Err(VerifierError::TooManyAps { .. })
        ));
    }

    #[test]
    fn closest_names_by_edit_distance() {
        let reg = ApRegistry::new(["in_stop_region", "stopped_now", "in_intersection"]).unwrap();
        assert_eq!(reg.closest("in_stop_regoin", 1), vec!["in_stop_region"]);
        assert_eq!(reg.index("stopped_now"), Some(1));
    }

    #[test]
    fn a_restricted_registry_keeps_the_bits_and_refuses_the_hidden_names() {
        let reg = ApRegistry::new(["a", "b", "c"]).unwrap().restricted(0b101);
        assert_eq!(reg.index("a"), Some(0));
        assert_eq!(reg.index("b"), None);
        assert_eq!(reg.index("c"), Some(2));
        assert_eq!(reg.name(1), None);
        assert_eq!(reg.visible_names().collect::<Vec<_>>(), ["a", "c"]);
        assert_eq!(reg.closest("b", 3), vec!["a", "c"]);
        let err = crate::parse("F b", &reg).unwrap_err();
        assert!(
            err.to_string().contains("unknown atomic proposition `b`"),
            "{err}"
        );
        assert!(crate::Monitor::compile("a U c", &reg).is_ok());
    }

    #[test]
    fn valuation_bits() {
        let v = Valuation::default().with(3, true).with(63, true);
        assert!(v.get(3) && v.get(63) && !v.get(2) && !v.get(64));
        assert_eq!(v.with(3, false), Valuation(1 << 63));
    }
}
