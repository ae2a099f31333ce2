//! The option shield (docs/architecture.md, "Backends"): [`OptionShield`].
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
//! The optional *action* check ([`OptionShieldParams::action`]) runs while an option
//! does, before each world step: the option policy's action is simulated on `k`
//! re-seeded copies for `h` steps (that action, then the option's policy again),
//! and when more than the fraction of them are unsafe, so is braking hard in the
//! lane (the scenario's largest braking, the programmed lane keeper's steering) on
//! the same copies; the brake replaces the action only when it is unsafe in fewer
//! copies (braking in the middle of the intersection is no refuge). Options do not
//! stop to re-check themselves, so this is what catches a leader that brakes
//! after the option started.
//!
//! Cost: at most `options × K × H` simulated world steps (and low-level policy
//! calls) per decision, and `2 × k × h` per step with the action check;
//! [`check_shield`] refuses budgets beyond [`MAX_SIMULATED_STEPS`] per option or
//! step.

use std::collections::BTreeMap;

use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use wisemove_options::observation::observe_into;
use wisemove_options::{
    execute_option_for, ActionShieldParams, Hierarchy, HierarchyError, LowLevelPolicy,
    NotAvailable, OptionKind, OptionMask, OptionObs, OptionShieldParams, ProgrammedLowLevel,
    OPTION_COUNT, OPTION_OBS_LEN,
};
use wisemove_worlds::trace::ShieldRecord;
use wisemove_worlds::{Action, OutcomeKind, PredictionModel, World};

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
    if let Some(a) = &params.action {
        if a.copies == 0 {
            return bad("action.copies", "must be at least 1".into());
        }
        if a.horizon_steps == 0 {
            return bad("action.horizon_steps", "must be at least 1".into());
        }
        let steps = u64::from(a.copies) * u64::from(a.horizon_steps);
        if steps > MAX_SIMULATED_STEPS {
            return bad(
                "action.copies",
                format!(
                    "{} copies × {} horizon steps is {steps} simulated steps per world step, \
                     more than the {MAX_SIMULATED_STEPS} a step may take",
                    a.copies, a.horizon_steps
                ),
            );
        }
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
    /// The prediction model the copies ran on.
    pub model: PredictionModel,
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
            model: Some(self.model),
        })
    }
}

/// Whether `world` ended in what the shield guards against: a collision, a broken
/// traffic rule or leaving the road.
fn is_unsafe(world: &World) -> bool {
    matches!(
        world.outcome().map(|o| o.kind()),
        Some(OutcomeKind::Collision | OutcomeKind::Violation)
    )
}

use crate::prediction::Predictor;

/// The option shield; see the module docs.
#[derive(Clone, Debug)]
pub struct OptionShield {
    params: OptionShieldParams,
    rng: ChaCha8Rng,
    /// The copies' seeds of the current check, reused for every option.
    seeds: Vec<u64>,
    /// The lane keeper that steers while the action check brakes.
    lane_keeper: Option<ProgrammedLowLevel>,
    /// The world copies the checks simulate.
    predictor: Predictor,
}

/// The shield's believed scenario (none: the world's default), or what is wrong
/// with its `believed_scenario` setting.
fn believed(
    params: &OptionShieldParams,
) -> Result<Option<&wisemove_worlds::Scenario>, ShieldError> {
    wisemove_options::config::belief_of(params.model, params.believed_scenario.as_ref()).map_err(
        |message| ShieldError {
            field: "believed_scenario",
            message,
        },
    )
}

impl OptionShield {
    /// Every check [`OptionShield::new`] makes of `params` for a hierarchy with
    /// the `options` (ranges, the fallback, the believed scenario), without
    /// building the shield.
    pub fn check_settings(
        params: &OptionShieldParams,
        options: OptionMask,
    ) -> Result<(), ShieldError> {
        check_shield(params, options)?;
        believed(params)?;
        Ok(())
    }

    /// A shield with `params` (checked by [`check_shield`] against the hierarchy's
    /// `options`), seeded for episode seed 0.
    pub fn new(params: OptionShieldParams, options: OptionMask) -> Result<Self, ShieldError> {
        check_shield(&params, options)?;
        let predictor = Predictor::new(params.model, believed(&params)?.cloned());
        let seeds = Vec::with_capacity(params.copies as usize);
        let mut shield = OptionShield {
            predictor,
            params,
            rng: ChaCha8Rng::seed_from_u64(0),
            seeds,
            lane_keeper: None,
        };
        shield.seed(0);
        Ok(shield)
    }

    /// Its parameters.
    pub fn params(&self) -> &OptionShieldParams {
        &self.params
    }

    /// The world copies its checks run on.
    pub fn predictor(&self) -> &Predictor {
        &self.predictor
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
            for i in 0..self.seeds.len() {
                let mut copy = self.predictor.copy(world, self.seeds[i]);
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
        let safe: OptionMask = available.iter().filter(|k| !vetoed.contains(*k)).collect();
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
            model: self.predictor.model(),
        })
    }

    /// The action check (see the module docs): the action to apply before the
    /// next world step of the running option `kind` and whether it replaced the
    /// policy's `action`. Without an action check, `action` unchanged.
    pub fn guard_action(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        action: Action,
    ) -> Result<(Action, bool), HierarchyError> {
        let Some(check) = self.params.action.clone() else {
            return Ok((action, false));
        };
        self.seeds.clear();
        for _ in 0..check.copies {
            self.seeds.push(self.rng.next_u64());
        }
        let p = self.params.max_unsafe_fraction;
        let policy_unsafe = self.action_unsafe(hierarchy, world, kind, Some(action), &check)?;
        if policy_unsafe <= p {
            return Ok((action, false));
        }
        let brake_unsafe = self.action_unsafe(hierarchy, world, kind, None, &check)?;
        if brake_unsafe < policy_unsafe {
            Ok((self.brake(hierarchy, world), true))
        } else {
            Ok((action, false))
        }
    }

    /// Full braking in the lane: the scenario's largest braking, the programmed
    /// lane keeper's steering.
    fn brake(&mut self, hierarchy: &Hierarchy, world: &World) -> Action {
        let keeper = self.lane_keeper.get_or_insert_with(|| {
            ProgrammedLowLevel::new(
                OptionKind::KeepLane,
                hierarchy.library.params().programmed.clone(),
            )
        });
        let mut obs: OptionObs = [0.0; OPTION_OBS_LEN];
        observe_into(OptionKind::KeepLane, world, &mut obs);
        Action {
            acc: -world.scenario().vehicle.max_braking,
            ..keeper.act(world, &obs)
        }
    }

    /// The fraction of the check's copies that are unsafe within its horizon when
    /// the ego applies `first` and then `kind`'s policy (`Some`), or brakes
    /// throughout (`None`).
    fn action_unsafe(
        &mut self,
        hierarchy: &Hierarchy,
        world: &World,
        kind: OptionKind,
        first: Option<Action>,
        check: &ActionShieldParams,
    ) -> Result<f64, HierarchyError> {
        let low = hierarchy.low[kind.index()]
            .as_deref()
            .ok_or(NotAvailable(kind))?;
        let mut obs: OptionObs = [0.0; OPTION_OBS_LEN];
        let mut unsafe_copies = 0u32;
        for i in 0..self.seeds.len() {
            let mut copy = self.predictor.copy(world, self.seeds[i]);
            for t in 0..check.horizon_steps {
                if copy.is_over() {
                    break;
                }
                let action = match first {
                    Some(a) if t == 0 => a,
                    Some(_) => {
                        observe_into(kind, &copy, &mut obs);
                        low.act(&copy, &obs)
                    }
                    None => self.brake(hierarchy, &copy),
                };
                copy.step(action)?;
            }
            if is_unsafe(&copy) {
                unsafe_copies += 1;
            }
        }
        Ok(f64::from(unsafe_copies) / self.seeds.len() as f64)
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
        Ok(!is_unsafe(copy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(params: OptionShieldParams, options: OptionMask) -> &'static str {
        check_shield(&params, options).unwrap_err().field
    }

    #[test]
    fn every_field_is_checked_by_name() {
        let ok = OptionShieldParams::default();
        let all = OptionMask::ALL;
        assert!(check_shield(&ok, all).is_ok());
        let with = |f: fn(&mut OptionShieldParams)| {
            let mut p = ok.clone();
            f(&mut p);
            p
        };
        assert_eq!(field(with(|p| p.copies = 0), all), "copies");
        assert_eq!(field(with(|p| p.horizon_steps = 0), all), "horizon_steps");
        assert_eq!(field(with(|p| p.copies = u32::MAX), all), "copies");
        assert_eq!(
            field(with(|p| p.max_unsafe_fraction = 1.5), all),
            "max_unsafe_fraction"
        );
        assert_eq!(
            field(with(|p| p.max_unsafe_fraction = f64::NAN), all),
            "max_unsafe_fraction"
        );
        assert_eq!(field(ok.clone(), all.without(OptionKind::Stop)), "fallback");
        let action = |copies, horizon_steps| OptionShieldParams {
            action: Some(ActionShieldParams {
                copies,
                horizon_steps,
            }),
            ..ok.clone()
        };
        assert_eq!(field(action(0, 10), all), "action.copies");
        assert_eq!(field(action(4, 0), all), "action.horizon_steps");
        assert_eq!(field(action(u32::MAX, 2), all), "action.copies");
        let e = check_shield(&with(|p| p.horizon_steps = 2_000_000), all).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("shield.copies: 8 copies × 2000000"),
            "{e}"
        );
    }
}
