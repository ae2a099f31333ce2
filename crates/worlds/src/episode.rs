//! Whole episodes: run a world with an ego driver, record a [`Trace`], count outcomes.
//!
//! A trace has one step line per state: states 0..N-1 carry the action applied from
//! them; the final state N (the one the outcome was decided on) carries a zero action,
//! since none was applied from it. The outcome line's `steps` is N.

use std::collections::BTreeMap;
use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::aps::ap_names;
use crate::drivers::{programmed_ego_action, RandomEgo};
use crate::dynamics::{Action, ActionError};
use crate::outcome::{OutcomeKind, PerOutcome};
use crate::stats::InteractionSummary;
use crate::trace::{
    Header, OtherVehicle, OutcomeLine, PerceivedVehicle, PerceptionRecord, StepLine, Trace,
};
use crate::world::World;

/// Who drives the ego.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EgoDriverKind {
    /// The programmed, rule-following driver ([`programmed_ego_action`]). Named
    /// `programmed`; `aggressive`, its name before, is still read (traces written
    /// then, scripts).
    #[serde(alias = "aggressive")]
    Programmed,
    /// Uniformly random inputs ([`RandomEgo`], seeded from the episode seed).
    Random,
}

impl EgoDriverKind {
    /// `programmed` or `random`.
    pub fn as_str(self) -> &'static str {
        match self {
            EgoDriverKind::Programmed => "programmed",
            EgoDriverKind::Random => "random",
        }
    }
}

impl fmt::Display for EgoDriverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// An unknown ego driver name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown ego driver `{0}`: expected `programmed` or `random`")]
pub struct UnknownDriver(pub String);

impl FromStr for EgoDriverKind {
    type Err = UnknownDriver;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "programmed" | "aggressive" => Ok(EgoDriverKind::Programmed),
            "random" => Ok(EgoDriverKind::Random),
            other => Err(UnknownDriver(other.to_string())),
        }
    }
}

/// An ego driver ready to act.
#[derive(Clone, Debug)]
pub enum EgoDriver {
    /// The programmed driver.
    Programmed,
    /// The random driver with its generator.
    Random(Box<RandomEgo>),
}

impl EgoDriver {
    /// A driver of `kind`; the random one is seeded from `seed` (a stream separate
    /// from the world's).
    pub fn new(kind: EgoDriverKind, seed: u64) -> EgoDriver {
        match kind {
            EgoDriverKind::Programmed => EgoDriver::Programmed,
            EgoDriverKind::Random => {
                EgoDriver::Random(Box::new(RandomEgo::new(seed ^ RANDOM_EGO_STREAM)))
            }
        }
    }

    /// The action for the world's current state.
    pub fn act(&mut self, world: &World) -> Action {
        match self {
            EgoDriver::Programmed => programmed_ego_action(world),
            EgoDriver::Random(r) => r.act(&world.scenario().vehicle),
        }
    }
}

/// Mixed into the episode seed for the random ego's generator.
const RANDOM_EGO_STREAM: u64 = 0x9E37_79B9_7F4A_7C15;

/// The header line of a trace of `world`'s current episode.
pub fn trace_header(world: &World) -> Header {
    let sc = world.scenario();
    Header {
        seed: world.seed(),
        dt: sc.dt,
        wheelbase: sc.vehicle.wheelbase,
        aps: ap_names(world.kind()).map(str::to_string).collect(),
        geometry: world.road().trace_geometry(sc),
        scenario: serde_json::to_value(sc).expect("a scenario is plain data"),
    }
}

/// The step line of `world`'s current state, with the `action` applied from it:
/// the true vehicles and APs, and what the ego perceived when perception is not
/// perfect ([`perception_record`]).
pub fn step_line(world: &World, action: Action) -> StepLine {
    let true_aps = world.true_aps();
    StepLine {
        step: u64::from(world.step_count()),
        ego: *world.ego(),
        action,
        vehicles: world
            .true_others()
            .iter()
            .map(|v| OtherVehicle {
                id: v.id,
                state: v.state,
            })
            .collect(),
        aps: world
            .kind()
            .definition()
            .aps
            .iter()
            .map(|a| (a.name().to_string(), true_aps.get(a.bit())))
            .collect(),
        verdicts: world
            .verdicts()
            .map(|(n, v)| (n.to_string(), v))
            .collect::<BTreeMap<_, _>>(),
        option: None,
        decision: None,
        shield_brake: false,
        perception: perception_record(world),
    }
}

/// What the ego perceives in `world`'s current state: its perceived object list,
/// the true vehicles missing from it and the decision APs that differ from the
/// true ones; `None` under perfect perception (the trace is then as before).
pub fn perception_record(world: &World) -> Option<PerceptionRecord> {
    if world.perceives_perfectly() {
        return None;
    }
    let step = world.step_count();
    let perceived: Vec<PerceivedVehicle> = world
        .tracks()
        .iter()
        .map(|t| PerceivedVehicle {
            id: t.id,
            x: t.state.x,
            y: t.state.y,
            theta: t.state.theta,
            v: t.state.v,
            detected: t.seen_step == step,
        })
        .collect();
    let unperceived = world
        .true_others()
        .iter()
        .map(|v| v.id)
        .filter(|id| !perceived.iter().any(|p| p.id == *id))
        .collect();
    Some(PerceptionRecord {
        perceived,
        unperceived,
        aps: differing_aps(world),
    })
}

/// The decision APs whose value differs from the true one, with the decision value.
fn differing_aps(world: &World) -> BTreeMap<String, bool> {
    let (decided, truth) = (world.aps(), world.true_aps());
    world
        .kind()
        .definition()
        .aps
        .iter()
        .filter(|a| decided.get(a.bit()) != truth.get(a.bit()))
        .map(|a| (a.name().to_string(), decided.get(a.bit())))
        .collect()
}

/// Runs one episode from `world.reset(seed)` with `driver` and returns its trace.
pub fn record_episode(
    world: &mut World,
    kind: EgoDriverKind,
    seed: u64,
) -> Result<Trace, ActionError> {
    world.reset(seed);
    let mut driver = EgoDriver::new(kind, seed);
    let header = trace_header(world);
    let mut steps = Vec::new();
    while !world.is_over() {
        let action = driver.act(world);
        let before = step_line(
            world,
            Action {
                acc: 0.0,
                psi_dot: 0.0,
            },
        );
        let step = world.step(action)?;
        let applied = world.last_action();
        steps.push(StepLine {
            action: applied,
            ..before
        });
        if step.terminated || step.truncated {
            break;
        }
    }
    steps.push(step_line(
        world,
        Action {
            acc: 0.0,
            psi_dot: 0.0,
        },
    ));
    let outcome = world.outcome().map(|o| OutcomeLine {
        outcome: o.kind(),
        steps: u64::from(world.step_count()),
        reason: o.reason.clone(),
    });
    Ok(Trace {
        header,
        steps,
        outcome,
    })
}

/// Runs one episode without recording; returns the outcome kind and the step count.
pub fn run_episode(
    world: &mut World,
    kind: EgoDriverKind,
    seed: u64,
) -> Result<(OutcomeKind, u32), ActionError> {
    world.reset(seed);
    let mut driver = EgoDriver::new(kind, seed);
    while !world.is_over() {
        let action = driver.act(world);
        world.step(action)?;
    }
    let kind = world.outcome().map_or(OutcomeKind::Timeout, |o| o.kind());
    Ok((kind, world.step_count()))
}

/// Outcome counts over many episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OutcomeCounts {
    /// Episodes run.
    pub episodes: u64,
    /// Episodes by outcome.
    #[serde(flatten)]
    pub outcomes: PerOutcome<u64>,
    /// Steps over all episodes.
    pub steps: u64,
    /// What happened around the ego.
    pub interaction: InteractionSummary,
}

impl OutcomeCounts {
    /// Adds one episode.
    pub fn add(&mut self, kind: OutcomeKind, steps: u32) {
        self.episodes += 1;
        self.steps += u64::from(steps);
        *self.outcomes.get_mut(kind) += 1;
    }
}

/// Runs `episodes` episodes with seeds `seed, seed + 1, ...` and counts outcomes.
pub fn outcome_counts(
    world: &mut World,
    kind: EgoDriverKind,
    seed: u64,
    episodes: u64,
) -> Result<OutcomeCounts, ActionError> {
    let mut counts = OutcomeCounts::default();
    for k in 0..episodes {
        let (outcome, steps) = run_episode(world, kind, seed.wrapping_add(k))?;
        counts.add(outcome, steps);
        counts.interaction.add(world.interaction_stats());
    }
    Ok(counts)
}
