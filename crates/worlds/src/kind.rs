//! The worlds this crate hosts, named by a scenario's `world` field.
//!
//! Every world shares the vehicles, their dynamics, the ego's horizontal road with
//! its stop region, the observation's length and the Gym-like [`crate::World`]; each
//! owns what makes it a different driving problem:
//!
//! | | `simple_intersection` | `two_way_stop` |
//! |---|---|---|
//! | crossing road | stops at its own stop region (all-way stop) | the major road: never stops |
//! | who may enter | the head of the first-come-first-served queue | a minor-road vehicle at the head of its queue, when the gap is safe ([`crate::gap`]) |
//! | APs | all but `gap_is_safe` | all ([`crate::aps`]) |
//! | traffic rules | [`crate::rules::TRAFFIC_RULES`] | [`crate::rules::TWO_WAY_STOP_RULES`] |
//! | scenario block | – | `gap` ([`crate::scenario::GapParams`]) |
//!
//! To add a third world: a variant here (with its name), its scenario block (refused
//! for the other worlds in `Scenario::from_json`), its drivers' decision in
//! `drivers::view_of`, its APs' registry and default rules, and its own
//! options specification and hierarchies under `configs/<name>/`; docs/architecture.md
//! walks through it.

use serde::{Deserialize, Serialize};

/// Which world a scenario describes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldKind {
    /// Two two-lane one-way roads crossing at an all-way stop (the paper's world).
    #[default]
    SimpleIntersection,
    /// The ego's stop-controlled road crosses a major road whose traffic does not
    /// stop: the ego must stop, then accept a gap.
    TwoWayStop,
}

impl WorldKind {
    /// Every world, in the order the docs list them.
    pub const ALL: [WorldKind; 2] = [WorldKind::SimpleIntersection, WorldKind::TwoWayStop];

    /// Its name, as a scenario file and the command line write it.
    pub fn as_str(self) -> &'static str {
        match self {
            WorldKind::SimpleIntersection => "simple_intersection",
            WorldKind::TwoWayStop => "two_way_stop",
        }
    }

    /// The world called `name`.
    pub fn from_name(name: &str) -> Option<WorldKind> {
        WorldKind::ALL.into_iter().find(|k| k.as_str() == name)
    }

    /// The names of every world, comma-separated (for error messages).
    pub fn names() -> String {
        WorldKind::ALL.map(WorldKind::as_str).join(", ")
    }

    /// Whether vehicles on the crossing (vertical) road stop at a stop region of
    /// their own.
    pub fn crossing_road_stops(self) -> bool {
        self == WorldKind::SimpleIntersection
    }
}

impl std::fmt::Display for WorldKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for WorldKind {
    type Err = String;
    fn from_str(s: &str) -> Result<WorldKind, String> {
        WorldKind::from_name(s)
            .ok_or_else(|| format!("unknown world `{s}`; the worlds are {}", WorldKind::names()))
    }
}
