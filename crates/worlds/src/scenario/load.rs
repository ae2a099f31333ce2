//! Reading a scenario file: the JSON object over its world's defaults, then the
//! checks of [`Scenario::validate`].

use super::{Scenario, ScenarioBlock, ScenarioError, TerminateOn};
use crate::kind::WorldKind;

impl Scenario {
    /// Parses a scenario from JSON (missing fields take their defaults) and checks it.
    ///
    /// The file's `world` (absent: `simple_intersection`) decides the defaults of
    /// what it leaves out ([`Scenario::for_world`]); a block that belongs to another
    /// world is refused, naming it.
    pub fn from_json(text: &str) -> Result<Scenario, ScenarioError> {
        let given: serde_json::Map<String, serde_json::Value> =
            wisemove_host::json::from_object_str(text).map_err(|e| match e {
                wisemove_host::json::ObjectError::NotAnObject => not_an_object(),
                wisemove_host::json::ObjectError::Parse(e) => ScenarioError::Json(e),
            })?;
        Scenario::from_fields(given)
    }

    /// [`Scenario::from_json`] for a JSON value already parsed (an inline
    /// scenario object of a hierarchy or run file, say).
    pub fn from_value(value: serde_json::Value) -> Result<Scenario, ScenarioError> {
        match value {
            serde_json::Value::Object(given) => Scenario::from_fields(given),
            _ => Err(not_an_object()),
        }
    }

    /// A scenario object's fields over its world's defaults, checked.
    fn from_fields(
        given: serde_json::Map<String, serde_json::Value>,
    ) -> Result<Scenario, ScenarioError> {
        let world = match given.get("world") {
            None => WorldKind::default(),
            Some(serde_json::Value::String(name)) => {
                WorldKind::from_name(name).ok_or_else(|| ScenarioError::World {
                    field: "world".into(),
                    message: format!(
                        "unknown world \"{name}\"; the worlds are {}",
                        WorldKind::names()
                    ),
                })?
            }
            Some(other) => {
                return Err(ScenarioError::World {
                    field: "world".into(),
                    message: format!("must be a world's name (a string), not {other}"),
                })
            }
        };
        // checked here so that the error names the field (serde's would not)
        match given.get("terminate_on") {
            None => {}
            Some(serde_json::Value::String(name)) if TerminateOn::from_name(name).is_some() => {}
            Some(other) => {
                return Err(ScenarioError::World {
                    field: "terminate_on".into(),
                    message: format!("must be one of {}, not {other}", TerminateOn::names()),
                })
            }
        }
        if let Some(block) =
            ScenarioBlock::of_other_worlds(world).find(|b| given.contains_key(b.field()))
        {
            return Err(block.misplaced_in(world, true));
        }
        let mut merged =
            serde_json::to_value(Scenario::for_world(world)).expect("a scenario is plain data");
        wisemove_host::json::merge(&mut merged, serde_json::Value::Object(given));
        let scenario: Scenario = serde_json::from_value(merged)?;
        scenario.validate()?;
        Ok(scenario)
    }
}

/// The error for a scenario that is not a JSON object.
fn not_an_object() -> ScenarioError {
    ScenarioError::Json(serde::de::Error::custom(
        "a scenario is a JSON object of named fields, e.g. {\"dt\": 0.1}",
    ))
}

impl Scenario {
    /// The scenario as the file form [`Scenario::from_json`] reads: only what
    /// differs from its world's defaults, with `world` named when it is not the
    /// default world. Files that carry a scenario (a hierarchy's, a run's, a
    /// believed one) are written in this form, so they stay short and keep
    /// following the defaults they did not change.
    pub fn overrides(&self) -> serde_json::Value {
        let plain = |s: &Scenario| serde_json::to_value(s).expect("a scenario is plain data");
        let mut changed =
            match wisemove_host::json::diff(&plain(&Scenario::for_world(self.world)), &plain(self))
            {
                Some(serde_json::Value::Object(m)) => m,
                _ => serde_json::Map::new(),
            };
        if self.world != WorldKind::default() {
            changed.insert("world".into(), self.world.as_str().into());
        }
        serde_json::Value::Object(changed)
    }

    /// Whether the scenario is its world's defaults and that world the default one
    /// (its [`Scenario::overrides`] are empty).
    pub fn is_default(&self) -> bool {
        *self == Scenario::default()
    }
}

/// Serde's `with` module for a scenario field written as its
/// [`Scenario::overrides`] and read by [`Scenario::from_json`] (its world's
/// defaults under what the object gives, then the range checks).
pub mod as_overrides {
    use super::Scenario;

    /// Writes `scenario`'s overrides.
    pub fn serialize<S: serde::Serializer>(scenario: &Scenario, s: S) -> Result<S::Ok, S::Error> {
        serde::Serialize::serialize(&scenario.overrides(), s)
    }

    /// Reads a scenario object over its world's defaults and checks it.
    pub fn deserialize<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Scenario, D::Error> {
        let value: serde_json::Value = serde::Deserialize::deserialize(d)?;
        Scenario::from_value(value).map_err(serde::de::Error::custom)
    }

    /// The same for an optional scenario (`null` or absent: none).
    pub mod option {
        use super::Scenario;

        /// Writes the scenario's overrides, or `null`.
        pub fn serialize<S: serde::Serializer>(
            scenario: &Option<Scenario>,
            s: S,
        ) -> Result<S::Ok, S::Error> {
            serde::Serialize::serialize(&scenario.as_ref().map(Scenario::overrides), s)
        }

        /// Reads an optional scenario object.
        pub fn deserialize<'de, D: serde::Deserializer<'de>>(
            d: D,
        ) -> Result<Option<Scenario>, D::Error> {
            let value: Option<serde_json::Value> = serde::Deserialize::deserialize(d)?;
            value
                .map(|v| Scenario::from_value(v).map_err(serde::de::Error::custom))
                .transpose()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{GapParams, VehicleParams};

    #[test]
    fn the_file_picks_its_world_and_its_defaults() {
        let s = Scenario::from_json(r#"{"world": "two_way_stop", "dt": 0.1}"#).unwrap();
        assert_eq!(s.world, WorldKind::TwoWayStop);
        assert_eq!(s.gap, Some(GapParams::default()));
        assert_eq!(s, Scenario::for_world(WorldKind::TwoWayStop));
        assert!(s
            .rules
            .properties
            .iter()
            .any(|r| r.name == "yield_to_major_road"));
        let back = Scenario::from_json(&s.to_json()).unwrap();
        assert_eq!(back, s);
        let partial =
            Scenario::from_json(r#"{"world": "two_way_stop", "gap": {"time_margin": 2.0}}"#)
                .unwrap();
        assert_eq!(partial.gap_params().time_margin, 2.0);
        assert_eq!(partial.gap_params().major_arrival_rate, 0.2);
        let si = Scenario::from_json("{}").unwrap();
        assert_eq!(si, Scenario::default());
        assert!(!si.to_json().contains("\"gap\""));
    }

    #[test]
    fn another_worlds_field_or_an_unknown_world_is_refused_by_name() {
        let err = Scenario::from_json(r#"{"gap": {"time_margin": 2.0}}"#).unwrap_err();
        assert!(err.to_string().contains("`gap`"), "{err}");
        assert!(err.to_string().contains("two_way_stop"), "{err}");
        let err = Scenario::from_json(r#"{"world": "roundabout"}"#).unwrap_err();
        assert!(err.to_string().contains("`world`"), "{err}");
        assert!(
            err.to_string()
                .contains("simple_intersection, two_way_stop"),
            "{err}"
        );
        let err = Scenario::from_json(r#"{"world": 3}"#).unwrap_err();
        assert!(err.to_string().contains("`world`"), "{err}");
        let err = Scenario::from_json(
            r#"{"world": "two_way_stop", "gap": {"impatient_time_margin": 0}}"#,
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("gap.impatient_time_margin"),
            "{err}"
        );
        let err =
            Scenario::from_json(r#"{"world": "two_way_stop", "gap": {"margin": 1}}"#).unwrap_err();
        assert!(err.to_string().contains("margin"), "{err}");
    }

    #[test]
    fn a_partial_file_keeps_the_other_defaults() {
        let s = Scenario::from_json(r#"{"road": {"half_length": 60.0}, "max_steps": 10}"#).unwrap();
        assert_eq!(s.road.half_length, 60.0);
        assert_eq!(s.road.lane_width, 4.0);
        assert_eq!(s.max_steps, 10);
        assert_eq!(s.vehicle, VehicleParams::default());
    }

    #[test]
    fn an_unknown_field_is_an_error_naming_it() {
        let err = Scenario::from_json(r#"{"road": {"lane_widht": 3.0}}"#).unwrap_err();
        assert!(err.to_string().contains("lane_widht"), "{err}");
        let err = Scenario::from_json(r#"{"speed": 3.0}"#).unwrap_err();
        assert!(err.to_string().contains("speed"), "{err}");
    }

    #[test]
    fn overrides_hold_what_differs_and_read_back_to_the_same_scenario() {
        assert_eq!(Scenario::default().overrides(), serde_json::json!({}));
        assert!(Scenario::default().is_default());
        let two = Scenario::for_world(WorldKind::TwoWayStop);
        assert_eq!(
            two.overrides(),
            serde_json::json!({"world": "two_way_stop"})
        );
        assert!(!two.is_default());
        let partial = Scenario::from_json(
            r#"{"world": "two_way_stop", "gap": {"time_margin": 2.0}, "max_steps": 123}"#,
        )
        .unwrap();
        assert_eq!(
            partial.overrides(),
            serde_json::json!({"world": "two_way_stop", "gap": {"time_margin": 2.0}, "max_steps": 123})
        );
        assert_eq!(
            Scenario::from_json(&partial.overrides().to_string()).unwrap(),
            partial
        );
        assert_eq!(Scenario::from_value(partial.overrides()).unwrap(), partial);
        let err = Scenario::from_value(serde_json::json!([1])).unwrap_err();
        assert!(err.to_string().contains("JSON object"), "{err}");
    }
}
