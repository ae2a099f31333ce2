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
                wisemove_host::json::ObjectError::NotAnObject => {
                    ScenarioError::Json(serde::de::Error::custom(
                        "a scenario is a JSON object of named fields, e.g. {\"dt\": 0.1}",
                    ))
                }
                wisemove_host::json::ObjectError::Parse(e) => ScenarioError::Json(e),
            })?;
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
}
