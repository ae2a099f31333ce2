//! The worlds this crate hosts: each is one [`WorldDefinition`], named by a
//! scenario's `world` field.
//!
//! Every world shares the vehicles, their dynamics, the ego's horizontal road with
//! its stop region, the observation's length and the Gym-like [`crate::World`]; its
//! definition holds what makes it a different driving problem:
//!
//! | | `simple_intersection` ([`SIMPLE_INTERSECTION`]) | `two_way_stop` ([`TWO_WAY_STOP`]) |
//! |---|---|---|
//! | crossing road ([`CrossingRoad`]) | stops at its own stop region (all-way stop) | the major road: never stops |
//! | who may enter | the head of the first-come-first-served queue | a minor-road vehicle at the head of its queue, when the gap is safe ([`crate::gap`]) |
//! | APs ([`ApSet`]) | those of every world ([`ApSet::EVERY_WORLD`]) | those and `gap_is_safe` |
//! | traffic rules | [`crate::rules::TRAFFIC_RULES`] | [`crate::rules::TWO_WAY_STOP_RULES`] |
//! | scenario block ([`ScenarioBlock`]) | – | `gap` ([`crate::scenario::GapParams`]) |
//! | options specification | `configs/options.json` | `configs/two_way_stop/options.json` |
//! | Gymnasium id | `WiseMove/Intersection-v0` | `WiseMove/TwoWayStop-v0` |
//!
//! To add a world (docs/architecture.md's recipe, step by step): (1) a line in the
//! `worlds!` list below naming (2) its [`WorldDefinition`] constant, whose every
//! field the compiler asks for; (3) its own APs, if any, at the end of the `aps!`
//! list ([`crate::aps`]), in `aps::evaluate`'s table and in its [`ApSet`]; (4) its
//! default rules, if not another world's ([`crate::rules`]); (5) its options
//! specification `configs/<name>/options.json` ([`WorldDefinition::options_spec`]);
//! (6) a [`ScenarioBlock`] variant and its `Scenario` field, if it has constants of
//! its own; (7) a [`CrossingRoad`] variant, if its crossing traffic behaves unlike
//! both (the compiler names every match over it); (8) its hierarchies under
//! `configs/<name>/` and its floors. A world that reuses the rest is (1), (2) and
//! (5).

use serde::{Deserialize, Serialize};
use wisemove_verifier::RuleRow;

use crate::aps::{Ap, ApSet};
use crate::scenario::ScenarioBlock;

/// A file of the repository's `configs/` built into the binary.
#[derive(Debug)]
pub struct ShippedFile {
    /// Its path from the repository's root (named in errors).
    pub path: &'static str,
    /// Its text.
    pub text: &'static str,
}

/// What traffic on the crossing (vertical) road does at the intersection: the
/// behaviour that the code of the drivers, arrivals, stop regions and gap
/// acceptance dispatches on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CrossingRoad {
    /// It stops at a stop region of its own, and every vehicle enters at the head
    /// of one first-come-first-served queue: an all-way stop.
    Stops,
    /// A major road that never stops and arrives at its own rate
    /// (`gap.major_arrival_rate`); a vehicle of the ego's (minor) road enters at the
    /// head of its road's queue and into a safe gap ([`crate::gap`]).
    Major,
}

impl CrossingRoad {
    /// Whether vehicles on the crossing road stop at a stop region of their own.
    pub const fn stops(self) -> bool {
        match self {
            CrossingRoad::Stops => true,
            CrossingRoad::Major => false,
        }
    }
}

/// Everything one world owns; the rest is shared by every world.
#[derive(Debug)]
pub struct WorldDefinition {
    /// Its name, as a scenario file, the command line and Python write it.
    pub name: &'static str,
    /// The id of its Gymnasium environment, registered by the Python package.
    pub gym_id: &'static str,
    /// Its atomic propositions: the only ones its formulas (traffic rules, options
    /// specification) may name ([`crate::aps::ap_registry_for`]).
    pub aps: ApSet,
    /// The APs that all hold when nothing keeps the ego, stopped at its line, from
    /// entering the intersection (its turn, a clear intersection, and on a major
    /// road a safe gap): a Wait start without them all has traffic to wait for.
    pub clear_to_go: ApSet,
    /// Its default traffic rules ([`crate::rules::rule_rows`]).
    pub rules: &'static [RuleRow],
    /// Its shipped options specification: what a hierarchy or run on this world
    /// without a `spec` gets.
    pub options_spec: ShippedFile,
    /// The scenario blocks that belong to it (refused in another world's scenario).
    pub blocks: &'static [ScenarioBlock],
    /// What its crossing road's traffic does.
    pub crossing_road: CrossingRoad,
}

/// The all-way stop (the paper's world).
pub const SIMPLE_INTERSECTION: WorldDefinition = WorldDefinition {
    name: "simple_intersection",
    gym_id: "WiseMove/Intersection-v0",
    aps: ApSet::EVERY_WORLD,
    clear_to_go: ApSet::EMPTY
        .with(Ap::HighestPriority)
        .with(Ap::IntersectionIsClear),
    rules: crate::rules::TRAFFIC_RULES,
    options_spec: ShippedFile {
        path: "configs/options.json",
        text: include_str!("../../../configs/options.json"),
    },
    blocks: &[],
    crossing_road: CrossingRoad::Stops,
};

/// The ego's stop-controlled road crossing a major road.
pub const TWO_WAY_STOP: WorldDefinition = WorldDefinition {
    name: "two_way_stop",
    gym_id: "WiseMove/TwoWayStop-v0",
    aps: ApSet::EVERY_WORLD.with(Ap::GapIsSafe),
    clear_to_go: ApSet::EMPTY
        .with(Ap::HighestPriority)
        .with(Ap::IntersectionIsClear)
        .with(Ap::GapIsSafe),
    rules: crate::rules::TWO_WAY_STOP_RULES,
    options_spec: ShippedFile {
        path: "configs/two_way_stop/options.json",
        text: include_str!("../../../configs/two_way_stop/options.json"),
    },
    blocks: &[ScenarioBlock::Gap],
    crossing_road: CrossingRoad::Major,
};

/// Declares [`WorldKind`] with one variant per world, and with it
/// [`WorldKind::ALL`] and [`WorldKind::definition`], so that a world is one line
/// here and its definition.
macro_rules! worlds {
    ($($(#[$meta:meta])* $variant:ident => $definition:ident,)*) => {
        /// Which world a scenario describes; written as its definition's name.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
        pub enum WorldKind {
            $($(#[$meta])* $variant,)*
        }

        impl WorldKind {
            /// Every world, in the order the docs list them.
            pub const ALL: [WorldKind; [$(stringify!($variant)),*].len()] =
                [$(WorldKind::$variant),*];

            /// Everything this world owns.
            pub const fn definition(self) -> &'static WorldDefinition {
                match self {
                    $(WorldKind::$variant => &$definition,)*
                }
            }
        }
    };
}

worlds! {
    /// Two two-lane one-way roads crossing at an all-way stop (the paper's world).
    #[default]
    SimpleIntersection => SIMPLE_INTERSECTION,
    /// The ego's stop-controlled road crosses a major road whose traffic does not
    /// stop: the ego must stop, then accept a gap.
    TwoWayStop => TWO_WAY_STOP,
}

/// Every world's name, in the order of [`WorldKind::ALL`].
const NAMES: [&str; WorldKind::ALL.len()] = {
    let mut names = [""; WorldKind::ALL.len()];
    let mut i = 0;
    while i < names.len() {
        names[i] = WorldKind::ALL[i].definition().name;
        i += 1;
    }
    names
};

impl WorldKind {
    /// Its place in [`WorldKind::ALL`] (for tables with one entry per world).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Its name, as a scenario file and the command line write it.
    pub const fn as_str(self) -> &'static str {
        self.definition().name
    }

    /// The world called `name`.
    pub fn from_name(name: &str) -> Option<WorldKind> {
        WorldKind::ALL.into_iter().find(|k| k.as_str() == name)
    }

    /// The names of every world, comma-separated (for error messages).
    pub fn names() -> String {
        NAMES.join(", ")
    }

    /// Whether vehicles on the crossing (vertical) road stop at a stop region of
    /// their own ([`CrossingRoad::stops`]).
    pub const fn crossing_road_stops(self) -> bool {
        self.definition().crossing_road.stops()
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

impl Serialize for WorldKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for WorldKind {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<WorldKind, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = WorldKind;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a world's name")
            }
            fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<WorldKind, E> {
                WorldKind::from_name(name).ok_or_else(|| E::unknown_variant(name, &NAMES))
            }
        }
        deserializer.deserialize_str(Name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_serde_and_from_str() {
        for world in WorldKind::ALL {
            let json = serde_json::to_string(&world).unwrap();
            assert_eq!(json, format!("\"{}\"", world.as_str()));
            assert_eq!(serde_json::from_str::<WorldKind>(&json).unwrap(), world);
            assert_eq!(world.as_str().parse::<WorldKind>(), Ok(world));
            assert_eq!(WorldKind::ALL[world.index()], world);
        }
        let err = serde_json::from_str::<WorldKind>("\"roundabout\"").unwrap_err();
        assert!(
            err.to_string().contains(
                "unknown variant `roundabout`, expected `simple_intersection` or `two_way_stop`"
            ),
            "{err}"
        );
        assert_eq!(WorldKind::names(), "simple_intersection, two_way_stop");
    }

    #[test]
    fn every_world_has_its_own_name_and_gym_id_and_goes_on_its_own_aps() {
        for (i, a) in WorldKind::ALL.iter().enumerate() {
            let d = a.definition();
            assert!(d.aps.contains_all(d.clear_to_go), "{a}");
            for b in &WorldKind::ALL[i + 1..] {
                assert_ne!(d.name, b.definition().name);
                assert_ne!(d.gym_id, b.definition().gym_id);
            }
        }
    }
}
