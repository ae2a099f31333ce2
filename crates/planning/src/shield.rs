//! The option shield (docs/architecture.md, Planning): [`OptionShield`].
//!
//! Before an option starts, the shield simulates every available option on `K`
//! re-seeded copies of the world (`K` = [`OptionShieldParams::copies`]) for up to
//! `H` world steps (`H` = [`OptionShieldParams::horizon_steps`]): the option's own
//! low-level policy until it terminates, then, while steps of the horizon remain
//! and the episode is not over, the options the hierarchy's high-level policy
//! chooses. A copy is *unsafe* when, within the horizon, the ego collides, breaks a
//! traffic rule or leaves the road (the world's outcome; an option's own
//! precondition or additional LTL is not a safety failure). An option is *vetoed*
//! when more than [`OptionShieldParams::max_unsafe_fraction`] of its copies are
//! unsafe; the decider then chooses among the others. When every available option
//! is vetoed, the shield runs [`OptionShieldParams::fallback`] if it is available
//! on that state, and otherwise leaves the least unsafe options to the decider; the
//! trace records either case.
//!
//! Every candidate option is simulated on the same `K` copies (common random
//! numbers: options are compared on the same futures). The copies are re-seeded
//! from the shield's own generator, seeded from the episode's seed, so the shield
//! never sees the real world's future random draws (the drivers' hidden
//! intentions are drawn afresh in each copy) and its decisions depend only on the
//! episode's seed, whatever the thread count.
//!
//! Cost: at most `options × K × H` simulated world steps (and low-level policy
//! calls) per decision; [`check_shield`] refuses budgets beyond
//! [`MAX_SIMULATED_STEPS`] per option.

use std::collections::BTreeMap;

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wisemove_options::{
    execute_option_for, Hierarchy, HierarchyError, OptionKind, OptionMask, OptionShieldParams,
    OPTION_COUNT,
};
use wisemove_worlds::trace::ShieldRecord;
use wisemove_worlds::{OutcomeKind, World};

/// The most world steps the shield may simulate per candidate option and
/// decision (`copies × horizon_steps`): about a second of one core per option.
pub const MAX_SIMULATED_STEPS: u64 = 1_000_000;

/// An unusable shield parameter.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("shield.{field}: {message}")]
pub struct ShieldError {
    /// The field.
    pub field: &'static str,
    /// What is wrong with it.
    pub message: String,
}

/// Checks every field of `params` against a hierarchy with the `options`; the
/// error names the field.
pub fn check_shield(params: &OptionShieldParams, options: OptionMask) -> Result<(), ShieldError> {
    let bad = |field: &'static str, message: String| Err(ShieldError { field, message });
    if params.copies == 0 {
        return bad("copies", "must be at least 1".into());
    }
    if params.horizon_steps == 0 {
        return bad("horizon_steps", "must be at least 1".into());
    }
    let steps = u64::from(params.copies) * u64::from(params.horizon_steps);
    if steps > MAX_SIMULATED_STEPS {
        return bad(
            "copies",
            format!(
                "{} copies × {} horizon steps is {steps} simulated steps per option and \
                 decision, more than the {MAX_SIMULATED_STEPS} a decision may take",
                params.copies, params.horizon_steps
            ),
        );
    }
    if !(0.0..=1.0).contains(&params.max_unsafe_fraction) {
        return bad(
            "max_unsafe_fraction",
            format!("must be in [0, 1], got {}", params.max_unsafe_fraction),
        );
    }
    if !options.contains(params.fallback) {
        return bad(
            "fallback",
            format!(
                "{} is not an option of this hierarchy (its \"options\" lack it)",
                params.fallback
            ),
        );
    }
    Ok(())
}

/// What one check found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShieldCheck {
    /// The options checked (the available ones).
    pub checked: OptionMask,
    /// Per option (index order), the fraction of its copies that were unsafe; 0
    /// where unchecked.
    pub unsafe_fraction: [f64; OPTION_COUNT],
    /// The options vetoed.
    pub vetoed: OptionMask,
    /// The options the decider may choose from (never empty).
    pub allowed: OptionMask,
    /// Whether every option was vetoed, so `allowed` is the fallback or the least
    /// unsafe options.
    pub fallback: bool,
}

impl ShieldCheck {
    /// The trace's record of it, when it vetoed anything (`None` otherwise).
    pub fn record(&self) -> Option<ShieldRecord> {
        (!self.vetoed.is_empty()).then(|| ShieldRecord {
            unsafe_fraction: self
                .checked
                .iter()
                .map(|k| (k.name().to_string(), self.unsafe_fraction[k.index()]))
                .collect::<BTreeMap<_, _>>(),
            vetoed: self.vetoed.iter().map(|k| k.name().to_string()).collect(),
            fallback: self.fallback,
        })
    }
}

/// The option shield; see the module docs.
#[derive(Clone, Debug)]
pub struct OptionShield {
    params: OptionShieldParams,
    rng: ChaCha8Rng,
    /// The copies' seeds of the current check, reused for every option.
    seeds: Vec<u64>,
}

impl OptionShield {
    /// A shield with `params` (checked by [`check_shield`] against the hierarchy's
    /// `options`), seeded for episode seed 0.
    pub fn new(params: OptionShieldParams, options: OptionMask) -> Result<Self, ShieldError> {
        check_shield(&params, options)?;
        let seeds = Vec::with_capacity(params.copies as usize);
        let mut shield = OptionShield {
            params,
            rng: ChaCha8Rng::seed_from_u64(0),
            seeds,
        };
        shield.seed(0);
        Ok(shield)
    }

    /// Its parameters.
    pub fn params(&self) -> &OptionShieldParams {
        &self.params
    }

    /// Seeds the shield's generator from the episode's `seed` (a stream apart from
    /// the search's, so a shielded search does not replay the shield's copies).
    pub fn seed(&mut self, seed: u64) {
        const STREAM: u64 = 0x5348_4945_4c44; // "SHIELD"
        self.rng = ChaCha8Rng::seed_from_u64(crate::mcts::splitmix64(seed ^ STREAM));
    }

    /// Checks the `available` options (non-empty) on `world` (which is not
    /// changed); see the module docs.
    pub fn check(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        available: OptionMask,
    ) -> Result<ShieldCheck, HierarchyError> {
        if available.is_empty() {
            return Err(HierarchyError::NoOption {
                step: world.step_count(),
            });
        }
        self.seeds.clear();
        for _ in 0..self.params.copies {
            self.seeds.push(self.rng.next_u64());
        }
        let mut unsafe_fraction = [0.0; OPTION_COUNT];
        let mut vetoed = OptionMask::NONE;
        for kind in available.iter() {
            let mut unsafe_copies = 0u32;
            for &seed in &self.seeds {
                let mut copy = world.clone();
                copy.reseed(seed);
                if !self.copy_is_safe(hierarchy, &mut copy, kind)? {
                    unsafe_copies += 1;
                }
            }
            let fraction = f64::from(unsafe_copies) / f64::from(self.params.copies);
            unsafe_fraction[kind.index()] = fraction;
            if fraction > self.params.max_unsafe_fraction {
                vetoed = vetoed.with(kind);
            }
        }
        let safe = OptionMask(available.0 & !vetoed.0);
        let (allowed, fallback) = if !safe.is_empty() {
            (safe, false)
        } else if available.contains(self.params.fallback) {
            (OptionMask::NONE.with(self.params.fallback), true)
        } else {
            let least = available
                .iter()
                .map(|k| unsafe_fraction[k.index()])
                .fold(f64::INFINITY, f64::min);
            let allowed = available
                .iter()
                .filter(|k| unsafe_fraction[k.index()] == least)
                .collect();
            (allowed, true)
        };
        Ok(ShieldCheck {
            checked: available,
            unsafe_fraction,
            vetoed,
            allowed,
            fallback,
        })
    }

    /// Runs `kind`, then the high-level policy's options, on `copy` for at most the
    /// horizon; whether no collision, rule violation or leaving the road happened.
    fn copy_is_safe(
        &self,
        hierarchy: &Hierarchy,
        copy: &mut World,
        kind: OptionKind,
    ) -> Result<bool, HierarchyError> {
        let mut left = self.params.horizon_steps;
        let mut next = kind;
        loop {
            let (_, steps) = execute_option_for(hierarchy, copy, next, left)?;
            left = left.saturating_sub(steps);
            if copy.is_over() || left == 0 {
                break;
            }
            let available = hierarchy.available(copy);
            if available.is_empty() {
                break;
            }
            next = hierarchy
                .high
                .choose(copy, available, copy.observation().as_slice());
            if !available.contains(next) {
                return Err(wisemove_options::NotAvailable(next).into());
            }
        }
        Ok(!matches!(
            copy.outcome().map(|o| o.kind),
            Some(OutcomeKind::Collision | OutcomeKind::Violation)
        ))
    }
}
