//! Each option's LTL conditions, compiled once into an [`OptionLibrary`]:
//! its precondition (the paper's Table 1, exactly), its *additional LTL* (group
//! [`ADDITIONAL_GROUP`], switched as one for the paper's Table 2 ablation) and its
//! success condition.
//!
//! Preconditions are monitored from the option's start: a fresh monitor is fed the
//! start state and every state after it. An option is *available* on a state when a
//! fresh precondition monitor fed that one state does not answer FALSE (the
//! precondition is not already violated).

use wisemove_verifier::{Monitor, PropertySet, PropertySpec, Valuation, Verdict, VerifierError};
use wisemove_worlds::drivers::safe_speed_behind;
use wisemove_worlds::{ap_registry, Ap, World};

use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};
use crate::params::OptionParams;

/// The group name of the additional-LTL properties.
pub const ADDITIONAL_GROUP: &str = "additional";

/// The precondition of `kind`, as a verifier formula (the paper's Table 1).
pub fn precondition(kind: OptionKind) -> &'static str {
    match kind {
        OptionKind::KeepLane => "true",
        OptionKind::Stop => "G(not has_stopped_in_stop_region)",
        OptionKind::Wait => "G((has_stopped_in_stop_region and in_stop_region) U highest_priority)",
        OptionKind::Follow => "G(veh_ahead U (in_stop_region or close_to_stop_region))",
        OptionKind::ChangeLane => "G(not (in_intersection or in_stop_region))",
    }
}

/// The additional LTL of `kind` as `(name, formula, meaning)`; each is a
/// terminating violation-mode property.
pub fn additional_ltl(kind: OptionKind) -> &'static [(&'static str, &'static str, &'static str)] {
    const KEEP_MOVING: (&str, &str, &str) = (
        "keep_moving",
        "X G(not stopped_now)",
        "liveness: after the first state, never come to a stop",
    );
    const KEEP_DISTANCE: (&str, &str, &str) = (
        "keep_distance",
        "G(not veh_ahead_too_close)",
        "safety: never get too close to the vehicle ahead",
    );
    const STAY_IN_LANE: (&str, &str, &str) = (
        "stay_in_lane",
        "G(target_lane)",
        "safety: the centre stays in the target lane",
    );
    match kind {
        OptionKind::KeepLane => &[KEEP_MOVING, KEEP_DISTANCE, STAY_IN_LANE],
        OptionKind::Stop => &[
            KEEP_DISTANCE,
            STAY_IN_LANE,
            (
                "stay_out_of_intersection",
                "G(not in_intersection)",
                "safety: stopping never ends in the intersection",
            ),
        ],
        OptionKind::Wait => &[
            (
                "enter_when_clear",
                "G((not in_intersection and (X in_intersection)) => way_is_clear)",
                "safety: enter the intersection only when the way was clear a step before",
            ),
            (
                "go_when_allowed",
                "G((highest_priority and way_is_clear and stopped_now) => (X not stopped_now))",
                "liveness: start moving as soon as priority is held and the way is clear",
            ),
            STAY_IN_LANE,
        ],
        OptionKind::Follow => &[KEEP_DISTANCE, STAY_IN_LANE],
        OptionKind::ChangeLane => &[KEEP_MOVING, KEEP_DISTANCE],
    }
}

/// Whether `kind` has succeeded on the world's current state (checked after every
/// step, before the precondition):
/// - Stop: stopped in the stop region (`stopped_now and in_stop_region`);
/// - Wait: entered the intersection (`in_intersection`; the traffic rules make sure
///   it had stopped and held priority);
/// - Follow: reached the stop region's approach (`in_stop_region or
///   close_to_stop_region`, the right side of its precondition's until) where Stop
///   takes over;
/// - ChangeLane: `lane_change_done` (centred in the target lane and parallel to it);
/// - KeepLane: never before its timeout (see [`succeeds_at_timeout`]).
pub fn succeeded(kind: OptionKind, world: &World) -> bool {
    match kind {
        OptionKind::KeepLane => false,
        OptionKind::Stop => world.ap(Ap::StoppedNow) && world.ap(Ap::InStopRegion),
        OptionKind::Wait => world.ap(Ap::InIntersection),
        OptionKind::Follow => world.ap(Ap::InStopRegion) || world.ap(Ap::CloseToStopRegion),
        OptionKind::ChangeLane => world.ap(Ap::LaneChangeDone),
    }
}

/// Whether the ego reaching the world's goal (the road's end) during `kind`'s run
/// counts as the option's success: for every option but ChangeLane, whose
/// manoeuvre is the lane change, so it succeeds there only with the change done
/// (`lane_change_done`). ChangeLane's starts after the intersection leave less room
/// than its timeout, and a ChangeLane that drove on in its start lane to the road's
/// end used to count as a success: a fifth of Table 2's ChangeLane figure was that.
pub fn succeeds_at_goal(kind: OptionKind, world: &World) -> bool {
    match kind {
        OptionKind::ChangeLane => world.ap(Ap::LaneChangeDone),
        _ => true,
    }
}

/// Whether reaching its timeout counts as success for `kind`: KeepLane and Follow
/// succeed when they end their run centred in their lane and parallel to it
/// (`lane_change_done`, the target lane being the start lane), moving, and (Follow)
/// not too close to the vehicle ahead and slow enough to stop behind it (the speed
/// cap of Follow's starts, so a run ends where the next one could start: closing
/// in fast at the end of one second is not a success). The others fail on a
/// timeout.
pub fn succeeds_at_timeout(kind: OptionKind, world: &World) -> bool {
    let kept = world.ap(Ap::LaneChangeDone) && !world.ap(Ap::StoppedNow);
    match kind {
        OptionKind::KeepLane => kept,
        OptionKind::Follow => {
            kept && !world.ap(Ap::VehAheadTooClose) && can_stop_behind_leader(world)
        }
        OptionKind::Stop | OptionKind::Wait | OptionKind::ChangeLane => false,
    }
}

/// Whether the ego could stop behind the vehicle ahead with the programmed ego's
/// planned braking, keeping its minimum gap (true with no vehicle ahead).
fn can_stop_behind_leader(world: &World) -> bool {
    let Some((_, leader)) = world.ego_leader() else {
        return true;
    };
    let sc = world.scenario();
    let f = &sc.drivers.ego.follower;
    world.ego().v <= safe_speed_behind(leader, f, &sc.vehicle)
}

/// The compiled conditions of one option.
#[derive(Clone)]
pub struct OptionDef {
    /// Which option.
    pub kind: OptionKind,
    /// Its precondition monitor (reset).
    pub precondition: Monitor,
    /// Its additional-LTL set (reset), enabled or not as the library was built.
    pub additional: PropertySet,
}

/// All five options' compiled conditions and the parameters they were built with.
/// `Clone` is cheap (monitors share their automata).
#[derive(Clone)]
pub struct OptionLibrary {
    params: OptionParams,
    additional_ltl: bool,
    defs: [OptionDef; OPTION_COUNT],
}

/// Why an option library could not be built.
#[derive(Debug, thiserror::Error)]
pub enum LibraryError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] crate::params::ParamError),
    /// A condition does not compile (a bug: the formulas are fixed).
    #[error("option {option}: {source}")]
    Formula {
        /// The option.
        option: OptionKind,
        /// The verifier's error.
        source: VerifierError,
    },
}

impl OptionLibrary {
    /// Compiles every option's conditions; `additional_ltl` switches the
    /// additional-LTL group of every option.
    pub fn new(params: OptionParams, additional_ltl: bool) -> Result<OptionLibrary, LibraryError> {
        params.validate()?;
        let reg = ap_registry();
        let build = |kind: OptionKind| -> Result<OptionDef, VerifierError> {
            let precondition = Monitor::compile(precondition(kind), reg)?;
            let specs = PropertySpec::violations(
                self::additional_ltl(kind),
                params.rewards.additional_ltl,
                ADDITIONAL_GROUP,
                additional_ltl,
            );
            let additional = PropertySet::new(reg, &specs)?;
            Ok(OptionDef {
                kind,
                precondition,
                additional,
            })
        };
        let mut defs = Vec::with_capacity(OPTION_COUNT);
        for kind in OptionKind::ALL {
            defs.push(build(kind).map_err(|source| LibraryError::Formula {
                option: kind,
                source,
            })?);
        }
        let defs: [OptionDef; OPTION_COUNT] = match defs.try_into() {
            Ok(d) => d,
            Err(_) => unreachable!("one definition per option"),
        };
        Ok(OptionLibrary {
            params,
            additional_ltl,
            defs,
        })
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
