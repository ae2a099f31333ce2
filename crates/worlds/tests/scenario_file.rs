//! `configs/scenario.json` is exactly the default scenario.

use wisemove_worlds::Scenario;

#[test]
fn the_shipped_scenario_file_holds_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/scenario.json");
    let text = std::fs::read_to_string(path).expect("configs/scenario.json exists");
    assert_eq!(Scenario::from_json(&text).unwrap(), Scenario::default());
}
