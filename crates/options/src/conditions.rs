//! Each option's LTL conditions, compiled once into an [`OptionLibrary`] from an
//! options specification ([`crate::spec::OptionsSpec`]; the shipped one is
//! `configs/options.json`): its precondition (the paper's Table 1, exactly), its
//! success conditions, and its *additional LTL* (group [`ADDITIONAL_GROUP`],
//! switched as one for the paper's Table 2 ablation).
//!
//! Preconditions are monitored from the option's start: a fresh monitor is fed the
//! start state and every state after it. An option is *available* on a state when a
//! fresh precondition monitor fed that one state does not answer FALSE (the
//! precondition is not already violated).

use std::path::Path;
use std::sync::Arc;

use wisemove_verifier::{Mode, Monitor, PropertySet, PropertySpec, Valuation, Verdict};
use wisemove_worlds::{ap_registry, World};

use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};
use crate::params::OptionParams;
pub use crate::spec::ADDITIONAL_GROUP;
use crate::spec::{compile_formula, OptionsSpec, Profile, SpecError, StateCondition};

/// The compiled conditions of one option.
#[derive(Clone)]
pub struct OptionDef {
    /// Which option.
    pub kind: OptionKind,
    /// Its precondition monitor (reset).
    pub precondition: Monitor,
    /// Its success monitor (reset; satisfaction mode, fed the states after each
    /// step).
    pub success: Monitor,
    /// Whether reaching its timeout in a state is a success.
    pub success_at_timeout: StateCondition,
    /// Whether the ego reaching the world's goal during its run is its success.
    pub success_at_goal: StateCondition,
    /// Its additional-LTL set (reset), enabled or not as the library was built.
    pub additional: PropertySet,
    /// The cost weight of each additional property, in the set's order.
    pub costs: Arc<[f64]>,
}

/// All five options' compiled conditions and the parameters they were built with.
/// `Clone` is cheap (monitors share their automata).
#[derive(Clone)]
pub struct OptionLibrary {
    spec: Arc<OptionsSpec>,
    params: OptionParams,
    profile: Profile,
    additional_ltl: bool,
    defs: [OptionDef; OPTION_COUNT],
}

/// Why an option library could not be built.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] crate::params::ParamError),
    /// The options specification is unusable.
    #[error(transparent)]
    Spec(#[from] SpecError),
}

impl OptionLibrary {
    /// Compiles every option's conditions from the shipped specification;
    /// `additional_ltl` switches the additional-LTL group of every option.
    pub fn new(params: OptionParams, additional_ltl: bool) -> Result<OptionLibrary, LibraryError> {
        OptionLibrary::with_spec(OptionsSpec::standard().clone(), params, additional_ltl)
    }

    /// Compiles every option's conditions from `spec`; an additional property
    /// without its own reward gets `params.rewards.additional_ltl`.
    pub fn with_spec(
        spec: OptionsSpec,
        params: OptionParams,
        additional_ltl: bool,
    ) -> Result<OptionLibrary, LibraryError> {
        params.validate()?;
        // each formula compiled once: the conditions here, the additional
        // properties by their property set (names and rewards checked first)
        let path = Path::new("options spec");
        let mut defs = Vec::with_capacity(OPTION_COUNT);
        for kind in OptionKind::ALL {
            let c = spec.compile_option(kind, path)?;
            spec.check_additional(kind, path)?;
            let specs: Vec<PropertySpec> = spec
                .options
                .get(kind)
                .additional
                .iter()
                .map(|p| PropertySpec {
                    name: p.name.clone(),
                    formula: p.formula.clone(),
                    mode: Mode::Violation,
                    reward: p.reward.unwrap_or(params.rewards.additional_ltl),
                    terminates: p.terminates,
                    group: ADDITIONAL_GROUP.to_string(),
                    enabled: additional_ltl,
                })
                .collect();
            let additional = PropertySet::new(ap_registry(), &specs).map_err(|_| {
                // name the field: compile the offending formula alone for its error
                let bad = specs.iter().enumerate().find_map(|(i, p)| {
                    let field = format!("options.{kind}.additional[{i}].formula");
                    compile_formula(&p.formula, &field, path).err()
                });
                bad.expect("names and rewards were checked, so a formula failed")
            })?;
            defs.push(OptionDef {
                kind,
                precondition: c.precondition,
                success: c.success,
                success_at_timeout: c.success_at_timeout,
                success_at_goal: c.success_at_goal,
                additional,
                costs: spec
                    .options
                    .get(kind)
                    .additional
                    .iter()
                    .map(|p| p.cost)
                    .collect(),
            });
        }
        let defs: [OptionDef; OPTION_COUNT] = match defs.try_into() {
            Ok(d) => d,
            Err(_) => unreachable!("one definition per option"),
        };
        Ok(OptionLibrary {
            spec: Arc::new(spec),
            params,
            profile: Profile::default(),
            additional_ltl,
            defs,
        })
    }

    /// The same library under the training profile `profile` (the shaping term of
    /// the low-level reward is paid only under [`Profile::Shaped`], the default).
    pub fn with_profile(mut self, profile: Profile) -> OptionLibrary {
        self.profile = profile;
        self
    }

    /// The training profile.
    pub fn profile(&self) -> Profile {
        self.profile
    }

    /// The library an option evaluation scores with, the same for a policy trained
    /// with or without the additional LTL: every additional property monitored
    /// (enabled) but none ending the option, so an episode succeeds by the option's
    /// success condition with no collision, traffic-rule or precondition violation,
    /// and the additional properties' violations are counted on their own.
    pub fn scoring(&self) -> OptionLibrary {
        let mut spec = (*self.spec).clone();
        for kind in OptionKind::ALL {
            for p in &mut spec.options.get_mut(kind).additional {
                p.terminates = false;
            }
        }
        OptionLibrary::with_spec(spec, self.params.clone(), true)
            .expect("a checked library's spec and parameters stay valid")
            .with_profile(self.profile)
    }

    /// The specification the library was compiled from.
    pub fn spec(&self) -> &OptionsSpec {
        &self.spec
    }

    /// The default parameters, additional LTL on.
    pub fn standard() -> OptionLibrary {
        OptionLibrary::new(OptionParams::default(), true)
            .expect("the default parameters and the fixed formulas are valid")
    }

    /// The parameters.
    pub fn params(&self) -> &OptionParams {
        &self.params
    }

    /// Whether the additional LTL is on.
    pub fn additional_ltl(&self) -> bool {
        self.additional_ltl
    }

    /// The compiled conditions of `kind`.
    pub fn def(&self, kind: OptionKind) -> &OptionDef {
        &self.defs[kind.index()]
    }

    /// Whether `kind`'s precondition is not already violated by the valuation `aps`.
    pub fn is_available_on(&self, kind: OptionKind, aps: Valuation) -> bool {
        let mut m = self.defs[kind.index()].precondition.clone();
        m.reset();
        m.step(aps) != Verdict::False
    }

    /// The options whose precondition is not already violated by the world's
    /// current state (none once the episode is over).
    pub fn available(&self, world: &World) -> OptionMask {
        if world.is_over() {
            return OptionMask::NONE;
        }
        OptionKind::ALL
            .into_iter()
            .filter(|k| self.is_available_on(*k, world.aps()))
            .collect()
    }
}
