//! `configs/scenario.json` is exactly the default scenario.

use wisemove_worlds::Scenario;

#[test]
fn the_shipped_scenario_file_holds_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/scenario.json");
    let text = std::fs::read_to_string(path).expect("configs/scenario.json exists");
    assert_eq!(Scenario::from_json(&text).unwrap(), Scenario::default());
}

/// The traffic rules are scenario data: a file without `speed_limit` lets a
/// speeding ego drive on, and a bad rule is refused naming its place.
#[test]
fn the_traffic_rules_are_read_from_the_scenario() {
    use wisemove_worlds::{state_in_lane, Action, Lane, OutcomeKind, Route, World};
    let speeding = |sc: Scenario| {
        let mut world = World::new(sc.clone()).unwrap();
        let start = -world.road().half_length;
        let v = sc.vehicle.speed_limit + 1.0;
        let ego = state_in_lane(&sc, Route::Horizontal, Lane::Right, start + 5.0, v);
        world.place(ego, &[], 0).unwrap();
        // the start state already breaks the rule; else the next step would
        if !world.is_over() {
            let coast = Action {
                acc: 0.0,
                psi_dot: 0.0,
            };
            world.step(coast).unwrap();
        }
        world.outcome().map(|o| (o.kind(), o.reason.clone()))
    };
    assert_eq!(
        speeding(Scenario::default()),
        Some((
            OutcomeKind::Violation,
            "traffic rule `speed_limit` violated: G(not over_speed_limit)".to_string()
        ))
    );
    let mut lenient = Scenario::default();
    lenient.rules.properties.retain(|r| r.name != "speed_limit");
    let text = lenient.to_json();
    assert_eq!(speeding(Scenario::from_json(&text).unwrap()), None);

    let bad = text.replacen("G(on_route)", "G(on_rout)", 1);
    let e = Scenario::from_json(&bad).unwrap_err().to_string();
    assert!(
        e.contains("rules.properties[3]") && e.contains("on_route"),
        "{e}"
    );
    let bad = text.replacen("G(on_route)", "G(on_route", 1);
    let e = Scenario::from_json(&bad).unwrap_err().to_string();
    assert!(e.contains("rules.properties[3]") && e.contains('^'), "{e}");
    let dup = text.replacen("\"stay_on_road\"", "\"drive_forward\"", 1);
    let e = Scenario::from_json(&dup).unwrap_err().to_string();
    assert!(e.contains("used twice"), "{e}");
}
