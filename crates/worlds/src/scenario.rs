//! The [`Scenario`]: every constant of a world in one serde struct.
//!
//! Each field's doc comment gives its meaning, unit and default; [`Scenario::default`]
//! (the `simple_intersection` world) and [`Scenario::for_world`] are the one place
//! where the defaults live. A scenario file is JSON with any subset of the fields;
//! its `world` field picks the world (absent: `simple_intersection`) and with it the
//! defaults of the fields it leaves out. An unknown field, or a block of another
//! world's (such as `gap` in a `simple_intersection` scenario), is an error that
//! names it.
//!
//! Positions along a road use the road's own coordinate `s` (m): `s = x` on the
//! horizontal road (driven towards +x) and `s = -y` on the vertical road (driven
//! towards -y), so `s = 0` is the intersection's centre on both and vehicles always
//! drive towards larger `s`.
//!
//! Reading a file ([`Scenario::from_json`], module `load`) and the range checks
//! ([`Scenario::validate`], module `validate`) are in modules of their own.

mod load;
pub use load::as_overrides;
mod validate;

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::kind::WorldKind;
use crate::perception::PerceptionParams;

/// The most other (non-ego) vehicles a world holds (the paper: "up to six").
pub const MAX_OTHERS: usize = 6;

/// Every constant of a world.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// The world: `simple_intersection` (the all-way stop) or `two_way_stop` (a
    /// stop-controlled road crossing a major road). Default `simple_intersection`.
    pub world: WorldKind,
    /// Simulation step, s. Default 0.1.
    pub dt: f64,
    /// Step limit: an episode that has not ended after this many steps times out.
    /// Default 600 (60 s).
    pub max_steps: u32,
    /// Road geometry.
    pub road: RoadParams,
    /// Vehicle body, dynamics bounds and speed limit (shared by all vehicles).
    pub vehicle: VehicleParams,
    /// How many other vehicles there are and where they start.
    pub traffic: TrafficParams,
    /// Where the ego starts.
    pub ego: EgoParams,
    /// The driver models.
    pub drivers: DriverParams,
    /// Thresholds of the atomic propositions.
    pub aps: ApParams,
    /// The traffic rules the verifier checks on the ego.
    pub rules: RuleParams,
    /// Rewards of the episode outcomes.
    pub rewards: RewardParams,
    /// The `two_way_stop` world's gap acceptance and major-road traffic; present
    /// exactly when `world` is `two_way_stop` (its defaults when the file leaves it
    /// out), refused for any other world.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gap: Option<GapParams>,
    /// What ends an episode besides its goal and its step limit: `violation` (the
    /// default, WiseMove's and the paper's semantics: a collision, a traffic rule
    /// or an option's additional property becoming FALSE, or the ego leaving the
    /// road) or `collision` (a collision only; every violation is then carried by
    /// the step's cost, [`CostParams`]). Written only when not the default.
    #[serde(default, skip_serializing_if = "TerminateOn::is_default")]
    pub terminate_on: TerminateOn,
    /// The weights of the per-step cost (the constrained-RL signal): each traffic
    /// rule's own is its `cost` (`rules.properties[i].cost`), a collision's is
    /// here. Written only when not the default.
    #[serde(default, skip_serializing_if = "CostParams::is_default")]
    pub costs: CostParams,
    /// What the ego's sensor perceives (range, occluders, noise, misses, track
    /// memory; see `perception`). Default: perfect perception. Written only when
    /// not the default.
    #[serde(default, skip_serializing_if = "PerceptionParams::is_default")]
    pub perception: PerceptionParams,
}

/// What ends an episode (and an option) besides its goal and its time limit
/// ([`Scenario::terminate_on`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminateOn {
    /// A collision, a traffic rule or additional property becoming FALSE, or the
    /// ego leaving the road (the paper's semantics).
    #[default]
    Violation,
    /// A collision only: rules and additional properties are still monitored,
    /// rewarded and costed when they become FALSE, but the episode goes on.
    Collision,
}

impl TerminateOn {
    /// Every setting, in order.
    pub const ALL: [TerminateOn; 2] = [TerminateOn::Violation, TerminateOn::Collision];

    /// `violation` or `collision`.
    pub fn as_str(self) -> &'static str {
        match self {
            TerminateOn::Violation => "violation",
            TerminateOn::Collision => "collision",
        }
    }

    /// The setting named `name`, if any.
    pub fn from_name(name: &str) -> Option<TerminateOn> {
        TerminateOn::ALL.into_iter().find(|t| t.as_str() == name)
    }

    /// The names, comma-separated (for error messages).
    pub fn names() -> String {
        TerminateOn::ALL.map(TerminateOn::as_str).join(", ")
    }

    /// Whether a traffic rule or an additional property becoming FALSE ends the
    /// episode (or the option).
    pub fn violation_terminates(self) -> bool {
        self == TerminateOn::Violation
    }

    fn is_default(&self) -> bool {
        *self == TerminateOn::default()
    }
}

impl std::fmt::Display for TerminateOn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The weights of the per-step cost besides the traffic rules' own (each rule's
/// is its `cost`, `rules.properties[i].cost`).
///
/// The cost of a step is the weighted count of what was violated at that step:
/// the rules and additional properties whose verdict became FALSE on it (each at
/// most once per monitored trace, as verdicts are final) and a collision.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CostParams {
    /// The cost of a collision, 1 (finite, ≥ 0). Default 1.0.
    pub collision: f64,
}

impl CostParams {
    fn is_default(&self) -> bool {
        *self == CostParams::default()
    }
}

/// The `two_way_stop` world's gap acceptance (see `gap`) and major-road traffic.
///
/// A minor-road vehicle (the ego or an other) *accepts a gap* when every major-road
/// vehicle that has not yet passed the conflict zone (the intersection square) would
/// reach it later than the minor-road vehicle needs to clear it, plus a margin.
/// Both times are worst cases: the major-road vehicle accelerating at
/// `vehicle.max_acceleration` up to the limit plus `aps.speed_tolerance`, the
/// minor-road vehicle accelerating at its own rate up to the limit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GapParams {
    /// The margin of `gap_is_safe` and of a patient minor-road driver, s.
    /// Default 1.0.
    pub time_margin: f64,
    /// The margin an impatient minor-road driver accepts (one drawn impatient with
    /// `drivers.uncertainty.priority_jump_probability`), s; positive, so that other
    /// drivers still never collide. Default 0.4.
    pub impatient_time_margin: f64,
    /// The ego's acceleration that `gap_is_safe` assumes once it goes, m/s²; at
    /// most `vehicle.max_acceleration`. Default 2.0.
    pub ego_acceleration: f64,
    /// Arrivals on the major road, vehicles per second (a Bernoulli draw per step,
    /// as `traffic.arrival_rate` is for the minor road), 1/s. Default 0.2.
    pub major_arrival_rate: f64,
}

/// Road geometry: two two-lane one-way roads crossing (at an all-way stop, or in
/// `two_way_stop` a stop on the ego's road only).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoadParams {
    /// Width of one lane, m. Each road has two lanes. Default 4.0.
    pub lane_width: f64,
    /// How far each road runs on each side of the intersection's centre, m.
    /// Default 50.0.
    pub half_length: f64,
    /// Length of the stop region, the box across both lanes right before the
    /// intersection, m. Default 5.0.
    pub stop_region_length: f64,
}

/// Vehicle body, bicycle-model bounds and speed limit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VehicleParams {
    /// Distance between the axles, m. Default 1.7.
    pub wheelbase: f64,
    /// Body length, m. The body is centred midway between the axles. Default 2.5.
    pub length: f64,
    /// Body width, m. Default 1.7.
    pub width: f64,
    /// Speed limit, m/s. Default 11.176 (40 km/h).
    pub speed_limit: f64,
    /// Largest acceleration input, m/s². Default 2.0.
    pub max_acceleration: f64,
    /// Largest braking (the acceleration input is at least its negative), m/s².
    /// Default 2.0.
    pub max_braking: f64,
    /// Largest steering-angle rate magnitude, rad/s. Default 1.0.
    pub max_steering_rate: f64,
    /// Largest steering-angle magnitude, rad. Default π/3.
    pub max_steering: f64,
}

/// Other vehicles: how many, where, how fast, and who drives them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrafficParams {
    /// Fewest other vehicles per episode. Default 0.
    pub min_others: usize,
    /// Most other vehicles per episode (at most 6). Default 6.
    pub max_others: usize,
    /// The driver of every other vehicle. Default `aggressive`.
    pub driver: DriverKind,
    /// Probability that an other vehicle starts on the horizontal road (else on the
    /// vertical one). Default 0.5.
    pub horizontal_probability: f64,
    /// Smallest front-bumper position `s` where an other vehicle starts, m.
    /// Default -45.0.
    pub front_min: f64,
    /// Largest front-bumper position `s` where an other vehicle starts, m; at most the
    /// stop region's start, so every vehicle approaches its stop. Default -9.0.
    pub front_max: f64,
    /// Smallest bumper-to-bumper gap between two vehicles in one lane at the start, m.
    /// Default 2.0.
    pub min_start_gap: f64,
    /// Attempts to place one vehicle without overlap before giving up on it (the
    /// episode then has fewer vehicles). Default 50.
    pub placement_attempts: u32,
    /// Arrivals during the episode: vehicles per second entering at the start of
    /// each road (a Bernoulli draw per road and step with probability
    /// `arrival_rate × dt`), in a random lane, when fewer than `max_others` others
    /// are present and the lane's start has room. 0 switches the flow off, 1/s.
    /// Default 0.1.
    pub arrival_rate: f64,
    /// Probability that an episode starts with a slow vehicle ahead of the ego in
    /// its lane (so that following or changing lanes matters), 1. It counts
    /// towards `max_others`. Default 0.3.
    pub slow_leader_probability: f64,
    /// The slow vehicle's desired speed as a fraction of the limit is drawn
    /// uniformly from `[slow_speed_min, slow_speed_max]`, 1. Default 0.15.
    pub slow_speed_min: f64,
    /// ... upper end, 1. Default 0.4.
    pub slow_speed_max: f64,
    /// Smallest bumper-to-bumper gap from the ego's front to the slow vehicle's rear
    /// at the start, m. Default 8.0.
    pub slow_leader_min_gap: f64,
}

/// Where and how fast the ego starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EgoParams {
    /// Smallest front-bumper x of the ego at the start, m. Default -40.0.
    pub front_min: f64,
    /// Largest front-bumper x of the ego at the start, m. Default -20.0.
    pub front_max: f64,
    /// Probability that the ego starts in the left (upper, y > 0) lane. Default 0.5.
    pub left_lane_probability: f64,
}

/// Which model drives the other vehicles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DriverKind {
    /// Speed limit, short gap, full stop, first come first served ([`DriverParams::aggressive`]).
    Aggressive,
    /// Slower, longer gaps, waits at the stop ([`DriverParams::passive`]).
    Passive,
    /// The aggressive rules with randomly drawn desired speeds and waits
    /// ([`DriverParams::random`]).
    Random,
    /// Keeps its lane and its speed, braking only for what is ahead in its lane
    /// (the aggressive driver's gaps and braking): it neither stops at its line nor
    /// waits for priority. The `constant_velocity` prediction model's driver
    /// (`belief`); as traffic, a driver that runs every stop.
    #[serde(rename = "constant_velocity")]
    ConstantVelocity,
}

/// The parameters of the driver models.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriverParams {
    /// The aggressive driver (the default for other vehicles).
    pub aggressive: FollowerParams,
    /// The passive driver.
    pub passive: FollowerParams,
    /// The random driver: the aggressive parameters plus random draws.
    pub random: RandomDriverParams,
    /// The programmed ego driver.
    pub ego: EgoDriverParams,
    /// What varies from one other driver to the next (all kinds).
    pub uncertainty: DriverUncertainty,
}

/// The uncertainty of the other drivers: per-vehicle draws (reaction delay, stop
/// duration, preferred speed, whether it jumps the priority) made when the vehicle
/// appears or stops, and a small acceleration noise on every step, all from the
/// world's seeded generator. Intervals are drawn uniformly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DriverUncertainty {
    /// Shortest delay between being cleared to go at the stop and starting off, s.
    /// Default 0.5 (a driver's start-up reaction at a stop is about a second).
    pub reaction_delay_min: f64,
    /// Longest such delay, s. Default 1.5.
    pub reaction_delay_max: f64,
    /// Shortest time a driver stays stopped at the stop line beyond its kind's
    /// `stop_wait`, s. Default 0.0 (aggressive: only as long as the rule needs).
    pub stop_duration_min: f64,
    /// Longest such time, s. Default 0.5.
    pub stop_duration_max: f64,
    /// The preferred speed is the kind's `speed_fraction` × the limit × a factor drawn
    /// from `[1 − speed_spread, 1]`, 1. Default 0.1.
    pub speed_spread: f64,
    /// Standard deviation of the noise added to the acceleration while a driver
    /// tracks its preferred speed (never where it brakes for safety), m/s².
    /// Default 0.1.
    pub acceleration_noise: f64,
    /// Probability, drawn once per stop, that a driver who has stopped and sees the
    /// intersection empty goes without holding priority (it still never enters
    /// while another non-ego vehicle is in or cleared for the intersection), 1.
    /// Default 0.1.
    pub priority_jump_probability: f64,
}

/// One rule-following longitudinal driver: speed tracking, safe following and the
/// all-way stop. See `drivers` for the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FollowerParams {
    /// Desired speed as a fraction of the speed limit, 1. Default 1.0 (aggressive).
    pub speed_fraction: f64,
    /// Bumper-to-bumper gap kept to the vehicle ahead at standstill, m.
    /// Default 1.0 (aggressive).
    pub min_gap: f64,
    /// Braking the driver plans with when it keeps a safe distance, m/s²; at most
    /// the vehicle's `max_braking` (the bound it assumes of the vehicle ahead), so it
    /// keeps a little braking in reserve. Default 1.8 (aggressive: hard braking).
    pub planned_braking: f64,
    /// Largest acceleration the driver uses, m/s². Default 2.0 (aggressive).
    pub max_acceleration: f64,
    /// Time headway kept to the vehicle ahead on top of the safe distance, s.
    /// Default 0.0 (aggressive).
    pub headway: f64,
    /// Where it stops: this far before the intersection's entry line, m; must lie
    /// inside the stop region. Default 0.5.
    pub stop_margin: f64,
    /// How long it stays stopped in its stop region before it may go, s.
    /// Default 0.0 (aggressive).
    pub stop_wait: f64,
    /// A safe target speed below this is treated as "stop now", so the driver comes
    /// to a full stop instead of creeping, m/s. Default 0.2.
    pub creep_speed: f64,
}

/// The random driver: aggressive rules, random desired speed and random waits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomDriverParams {
    /// The rule-following model it uses between random draws.
    pub base: FollowerParams,
    /// Smallest desired-speed fraction it draws, 1. Default 0.4.
    pub min_speed_fraction: f64,
    /// Probability per step of drawing a new desired speed, 1. Default 0.02.
    pub redraw_probability: f64,
    /// Longest extra wait at the stop it draws (uniformly, once per stop), s.
    /// Default 2.0.
    pub max_extra_wait: f64,
}

/// The programmed ego driver: the rule-following longitudinal model plus a lane
/// keeper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EgoDriverParams {
    /// Its longitudinal model. Defaults: speed fraction 1.0, min gap 3.0 m, planned
    /// braking 1.5 m/s², acceleration 2.0 m/s², headway 0.5 s, stop margin 0.5 m,
    /// no wait, creep speed 0.2 m/s.
    pub follower: FollowerParams,
    /// Steering-angle demand per metre of lateral offset from the target lane's
    /// centre, rad/m. Default 0.15.
    pub lateral_gain: f64,
    /// Steering-angle demand per radian of heading error, 1. Default 1.0.
    pub heading_gain: f64,
}

/// Thresholds of the atomic propositions (see `aps` for each one's geometry).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ApParams {
    /// At or below this speed a vehicle is stopped, m/s. Default 0.01.
    pub stopped_speed: f64,
    /// `close_to_stop_region`: braking assumed for the braking distance, m/s².
    /// Default 1.5.
    pub close_braking: f64,
    /// `close_to_stop_region`: distance added to the braking distance, m. Default 1.0.
    pub close_margin: f64,
    /// `veh_ahead`: how far ahead (bumper to bumper) a vehicle counts, m.
    /// Default 30.0.
    pub ahead_horizon: f64,
    /// `veh_ahead_too_close`: gap below which the vehicle ahead is too close at
    /// standstill, m. Default 1.0.
    pub too_close_gap: f64,
    /// `veh_ahead_too_close`: time headway added to that gap at speed, s.
    /// Default 0.3.
    pub too_close_headway: f64,
    /// `over_speed_limit`: tolerance above the speed limit, m/s. Default 0.2.
    pub speed_tolerance: f64,
    /// `parallel_to_lane`: largest heading error, rad. Default 0.05.
    pub parallel_tolerance: f64,
    /// `lane_change_done`: largest lateral offset from the target lane's centre, m.
    /// Default 0.25.
    pub centre_tolerance: f64,
    /// `wrong_way`: a heading error above this drives against the lane, rad.
    /// Default π/2.
    pub wrong_way_angle: f64,
}

/// The traffic rules: their formulas, one switch and their reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RuleParams {
    /// Whether the traffic rules are checked (and end the episode). Default true.
    pub enabled: bool,
    /// Reward when a rule is violated, 1. Default -1.0.
    pub violation_reward: f64,
    /// The rules, each an LTL formula over the world's APs checked on every step
    /// (violation mode: a rule that becomes FALSE ends the episode as a
    /// violation, named by the rule). Default the world's
    /// ([`crate::rules::rule_rows`]: the six of [`crate::rules::TRAFFIC_RULES`] for
    /// `simple_intersection`); a scenario file that gives the list replaces it whole.
    pub properties: Vec<crate::rules::RuleProperty>,
}

/// Rewards of the world's episode (the options crate defines its own).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardParams {
    /// Reward on success, 1. Default 1.0.
    pub success: f64,
    /// Reward on a collision, 1. Default -1.0.
    pub collision: f64,
    /// Reward on a timeout, 1. Default 0.0.
    pub timeout: f64,
    /// Reward on every step, 1. Default 0.0.
    pub per_step: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        let aggressive = FollowerParams {
            speed_fraction: 1.0,
            min_gap: 1.0,
            planned_braking: 1.8,
            max_acceleration: 2.0,
            headway: 0.0,
            stop_margin: 0.5,
            stop_wait: 0.0,
            creep_speed: 0.2,
        };
        Scenario {
            world: WorldKind::default(),
            dt: 0.1,
            max_steps: 600,
            road: RoadParams {
                lane_width: 4.0,
                half_length: 50.0,
                stop_region_length: 5.0,
            },
            vehicle: VehicleParams {
                wheelbase: 1.7,
                length: 2.5,
                width: 1.7,
                speed_limit: 11.176,
                max_acceleration: 2.0,
                max_braking: 2.0,
                max_steering_rate: 1.0,
                max_steering: PI / 3.0,
            },
            traffic: TrafficParams {
                min_others: 0,
                max_others: MAX_OTHERS,
                driver: DriverKind::Aggressive,
                horizontal_probability: 0.5,
                front_min: -45.0,
                front_max: -9.0,
                min_start_gap: 2.0,
                placement_attempts: 50,
                arrival_rate: 0.1,
                slow_leader_probability: 0.3,
                slow_speed_min: 0.15,
                slow_speed_max: 0.4,
                slow_leader_min_gap: 8.0,
            },
            ego: EgoParams {
                front_min: -40.0,
                front_max: -20.0,
                left_lane_probability: 0.5,
            },
            drivers: DriverParams {
                passive: FollowerParams {
                    speed_fraction: 0.8,
                    min_gap: 3.0,
                    planned_braking: 1.0,
                    max_acceleration: 1.0,
                    headway: 1.0,
                    stop_margin: 1.0,
                    stop_wait: 1.0,
                    creep_speed: 0.2,
                },
                random: RandomDriverParams {
                    base: aggressive.clone(),
                    min_speed_fraction: 0.4,
                    redraw_probability: 0.02,
                    max_extra_wait: 2.0,
                },
                ego: EgoDriverParams {
                    follower: FollowerParams {
                        min_gap: 3.0,
                        planned_braking: 1.5,
                        headway: 0.5,
                        ..aggressive.clone()
                    },
                    lateral_gain: 0.15,
                    heading_gain: 1.0,
                },
                aggressive,
                uncertainty: DriverUncertainty {
                    reaction_delay_min: 0.5,
                    reaction_delay_max: 1.5,
                    stop_duration_min: 0.0,
                    stop_duration_max: 0.5,
                    speed_spread: 0.1,
                    acceleration_noise: 0.1,
                    priority_jump_probability: 0.1,
                },
            },
            aps: ApParams {
                stopped_speed: 0.01,
                close_braking: 1.5,
                close_margin: 1.0,
                ahead_horizon: 30.0,
                too_close_gap: 1.0,
                too_close_headway: 0.3,
                speed_tolerance: 0.2,
                parallel_tolerance: 0.05,
                centre_tolerance: 0.25,
                wrong_way_angle: PI / 2.0,
            },
            rules: RuleParams {
                enabled: true,
                violation_reward: -1.0,
                properties: crate::rules::default_rule_properties(WorldKind::default()),
            },
            rewards: RewardParams {
                success: 1.0,
                collision: -1.0,
                timeout: 0.0,
                per_step: 0.0,
            },
            gap: None,
            terminate_on: TerminateOn::Violation,
            costs: CostParams { collision: 1.0 },
            perception: PerceptionParams::default(),
        }
    }
}

impl Default for GapParams {
    fn default() -> Self {
        GapParams {
            time_margin: 1.0,
            impatient_time_margin: 0.4,
            ego_acceleration: 2.0,
            major_arrival_rate: 0.2,
        }
    }
}

macro_rules! nested_defaults {
    ($($ty:ident => $($field:ident).+;)*) => {
        $(impl Default for $ty {
            fn default() -> Self {
                Scenario::default().$($field).+
            }
        })*
    };
}

// The nested structs take their defaults from `Scenario::default`, the one place
// where the numbers live; `#[serde(default)]` needs them for partial files.
nested_defaults! {
    RoadParams => road;
    VehicleParams => vehicle;
    TrafficParams => traffic;
    EgoParams => ego;
    DriverParams => drivers;
    FollowerParams => drivers.aggressive;
    RandomDriverParams => drivers.random;
    EgoDriverParams => drivers.ego;
    DriverUncertainty => drivers.uncertainty;
    ApParams => aps;
    RuleParams => rules;
    RewardParams => rewards;
    CostParams => costs;
}

/// A block of a scenario that belongs to some worlds only
/// ([`crate::kind::WorldDefinition::blocks`]): present in theirs (its defaults when
/// the file leaves it out), refused in any other world's scenario.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioBlock {
    /// `gap` ([`GapParams`]): gap acceptance and major-road traffic.
    Gap,
}

impl ScenarioBlock {
    /// Its field in a scenario.
    pub const fn field(self) -> &'static str {
        match self {
            ScenarioBlock::Gap => "gap",
        }
    }

    /// Whether `scenario` has it.
    fn is_in(self, scenario: &Scenario) -> bool {
        match self {
            ScenarioBlock::Gap => scenario.gap.is_some(),
        }
    }

    /// Gives `scenario` the block with its defaults.
    fn add_defaults(self, scenario: &mut Scenario) {
        match self {
            ScenarioBlock::Gap => scenario.gap = Some(GapParams::default()),
        }
    }

    /// The blocks of the worlds other than `world` that `world` does not have.
    fn of_other_worlds(world: WorldKind) -> impl Iterator<Item = ScenarioBlock> {
        let own = world.definition().blocks;
        WorldKind::ALL
            .into_iter()
            .flat_map(|w| w.definition().blocks.iter().copied())
            .filter(move |b| !own.contains(b))
    }

    /// The error of this block in a scenario of `world`, naming the worlds it
    /// belongs to (`hint`: and how to pick the first).
    fn misplaced_in(self, world: WorldKind, hint: bool) -> ScenarioError {
        let owners: Vec<&str> = WorldKind::ALL
            .into_iter()
            .filter(|w| w.definition().blocks.contains(&self))
            .map(WorldKind::as_str)
            .collect();
        let plural = if owners.len() == 1 { "" } else { "s" };
        let mut message = format!(
            "belongs to the {} world{plural}, and this scenario's world is {world}",
            owners.join(" and ")
        );
        if hint {
            message += &format!(" (set \"world\": \"{}\")", owners[0]);
        }
        ScenarioError::World {
            field: self.field().into(),
            message,
        }
    }
}

/// Why a scenario is unusable.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The JSON does not parse or names an unknown field.
    #[error("scenario JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A traffic rule does not compile, has no name or repeats one.
    #[error("scenario field `rules.properties[{index}]`: {message}")]
    Rule {
        /// The rule's index in the list.
        index: usize,
        /// What is wrong (a formula error shows a caret under it).
        message: String,
    },
    /// The `world` field names no world, or a field belongs to another world.
    #[error("scenario field `{field}`: {message}")]
    World {
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A value is out of its range.
    #[error("scenario field `{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
}

impl Scenario {
    /// The defaults of `world`: [`Scenario::default`]'s roads, vehicles and drivers
    /// with the world's traffic rules ([`crate::rules::rule_rows`]) and the
    /// defaults of its scenario blocks ([`ScenarioBlock`]: `gap` for
    /// `two_way_stop`).
    pub fn for_world(world: WorldKind) -> Scenario {
        let mut s = Scenario {
            world,
            ..Scenario::default()
        };
        s.rules.properties = crate::rules::default_rule_properties(world);
        for block in world.definition().blocks {
            block.add_defaults(&mut s);
        }
        s
    }

    /// The `two_way_stop` world's gap parameters (their defaults for a scenario
    /// built by hand without them).
    pub fn gap_params(&self) -> GapParams {
        self.gap.clone().unwrap_or_default()
    }

    /// The scenario as pretty JSON (every field).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario is plain data")
    }

    /// The half-size of the intersection square, m (two lanes per road).
    pub fn intersection_half(&self) -> f64 {
        self.road.lane_width
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip_through_json() {
        let s = Scenario::default();
        s.validate().unwrap();
        let back = Scenario::from_json(&s.to_json()).unwrap();
        assert_eq!(back, s);
    }
}
