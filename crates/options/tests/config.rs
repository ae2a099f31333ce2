//! Loading hierarchy files: the shipped one loads; bad ones are errors naming the
//! field, option or file.

use std::path::Path;

use wisemove_host::tensors::NamedTensor;
use wisemove_options::learned::LOW_LEVEL_ACT_DIM;
use wisemove_options::{
    ConfigError, Hierarchy, HierarchyConfig, OptionKind, PolicyRef, OPTION_OBS_LEN,
};
use wisemove_policy::{write_policy, Activation, DenseMlp, PolicyMeta};

fn load(dir: &Path, text: &str) -> Result<HierarchyConfig, ConfigError> {
    let path = dir.join("h.json");
    std::fs::write(&path, text).unwrap();
    HierarchyConfig::load(&path)
}

fn err(dir: &Path, text: &str) -> String {
    load(dir, text).unwrap_err().to_string()
}

const HL: &str = r#""high_level": {"policy": "programmed"}"#;

#[test]
fn the_shipped_programmed_hierarchy_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/programmed.json");
    let c = HierarchyConfig::load(&path).unwrap();
    assert_eq!(c.option_policies().count(), 5);
    assert!(c
        .option_policies()
        .all(|(_, p)| *p == PolicyRef::Programmed));
    assert!(c.additional_ltl);
    let h = Hierarchy::build(&c).unwrap();
    assert_eq!(h.options().len(), 5);
}

#[test]
fn bad_files_are_errors_naming_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let e = err(
        d,
        &format!(r#"{{"options": {{"Park": {{"policy": "programmed"}}}}, {HL}}}"#),
    );
    assert!(e.contains("Park"), "{e}");
    let e = err(
        d,
        &format!(r#"{{"options": {{"Stop": {{"polcy": "programmed"}}}}, {HL}}}"#),
    );
    assert!(e.contains("polcy"), "{e}");
    let e = err(
        d,
        &format!(r#"{{"options": {{"Stop": {{"policy": "programed"}}}}, {HL}}}"#),
    );
    assert!(e.contains("programed"), "{e}");
    let e = err(
        d,
        &format!(r#"{{"options": {{"Stop": {{"policy": "programmed"}}}}, {HL}, "planer": {{}}}}"#),
    );
    assert!(e.contains("planer"), "{e}");
    let e = err(d, r#"{"options": {"Stop": {"policy": "programmed"}}}"#);
    assert!(e.contains("high_level"), "{e}");
    let e = err(d, &format!(r#"{{"options": {{}}, {HL}}}"#));
    assert!(e.contains("no option"), "{e}");
    let e = err(
        d,
        &format!(
            r#"{{"options": {{"Stop": {{"policy": "programmed"}}}}, {HL}, "params": {{"timeouts": {{"stop": 0}}}}}}"#
        ),
    );
    assert!(e.contains("timeouts.stop"), "{e}");
    let e = err(
        d,
        &format!(
            r#"{{"options": {{"Stop": {{"policy": "programmed"}}}}, {HL}, "planner": {{"kind": "mcts", "iterations": 10, "depth": 3}}}}"#
        ),
    );
    assert!(e.contains("depth"), "{e}");
    // a missing weights file names the option and the resolved path
    let e = err(
        d,
        &format!(
            r#"{{"options": {{"Stop": {{"policy": {{"learned": "w/stop.safetensors"}}}}}}, {HL}}}"#
        ),
    );
    assert!(
        e.contains("options.Stop.policy") && e.contains("stop.safetensors"),
        "{e}"
    );
    // a bad scenario (inline or in a file) names its field
    let e = err(
        d,
        &format!(
            r#"{{"scenario": {{"road": {{"lane_widht": 3}}}}, "options": {{"Stop": {{"policy": "programmed"}}}}, {HL}}}"#
        ),
    );
    assert!(e.contains("lane_widht"), "{e}");
    let e = err(
        d,
        &format!(
            r#"{{"scenario": "nowhere.json", "options": {{"Stop": {{"policy": "programmed"}}}}, {HL}}}"#
        ),
    );
    assert!(e.contains("nowhere.json"), "{e}");
}

#[test]
fn relative_paths_resolve_against_the_file_and_learned_parts_go_to_the_resolver() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("w")).unwrap();
    std::fs::write(d.join("w/stop.safetensors"), b"x").unwrap();
    std::fs::write(d.join("sc.json"), r#"{"max_steps": 123}"#).unwrap();
    let c = load(
        d,
        &format!(r#"{{"scenario": "sc.json", "options": {{"KeepLane": {{"policy": "programmed"}}, "Stop": {{"policy": {{"learned": "w/stop.safetensors"}}}}}}, {HL}, "additional_ltl": false}}"#),
    )
    .unwrap();
    assert_eq!(c.scenario.max_steps, 123);
    assert!(!c.additional_ltl);
    let stop = c.options.get(OptionKind::Stop).unwrap();
    assert_eq!(
        stop.policy,
        PolicyRef::Learned(d.join("w/stop.safetensors"))
    );
    let e = Hierarchy::build(&c).err().unwrap().to_string();
    assert!(
        e.contains("options.Stop.policy")
            && e.contains("stop.safetensors")
            && e.contains("corrupt"),
        "{e}"
    );
    // a valid policy file for Stop: the hierarchy loads it itself
    let layer = |name: &str, shape: Vec<usize>| NamedTensor {
        name: name.into(),
        data: vec![0.01; shape.iter().product()],
        shape,
    };
    let net = DenseMlp::from_tensors(
        vec![(
            layer("net.0.weight", vec![OPTION_OBS_LEN, LOW_LEVEL_ACT_DIM]),
            layer("net.0.bias", vec![LOW_LEVEL_ACT_DIM]),
        )],
        Activation::Relu,
        Activation::Tanh,
    )
    .unwrap();
    let meta = PolicyMeta::of(&net, "ddpg", Some("Stop"));
    write_policy(&d.join("w/stop.safetensors"), &meta, &net).unwrap();
    let h = Hierarchy::build(&c).unwrap();
    assert_eq!(h.options().len(), 2);
}

#[test]
fn an_array_is_not_a_hierarchy_and_left_out_options_are_listed() {
    let dir = tempfile::tempdir().unwrap();
    let e = err(
        dir.path(),
        r#"[{"KeepLane": {"policy": "programmed"}}, {}]"#,
    );
    assert!(e.contains("a hierarchy is a JSON object"), "{e}");
    let c = load(
        dir.path(),
        &format!(r#"{{"options": {{"KeepLane": {{"policy": "programmed"}}, "Stop": {{"policy": "programmed"}}}}, {HL}}}"#),
    )
    .unwrap();
    assert_eq!(
        c.missing_options(),
        vec![OptionKind::Wait, OptionKind::Follow, OptionKind::ChangeLane]
    );
    assert!(HierarchyConfig::programmed().missing_options().is_empty());
}

#[test]
fn an_mcts_planner_takes_defaults_for_missing_fields_and_round_trips() {
    let p: wisemove_options::PlannerConfig =
        serde_json::from_str(r#"{"kind": "mcts", "max_depth": 3}"#).unwrap();
    let want = wisemove_options::MctsParams {
        max_depth: 3,
        ..Default::default()
    };
    assert_eq!(p, wisemove_options::PlannerConfig::Mcts(want));
    let text = serde_json::to_string(&p).unwrap();
    assert!(
        text.starts_with(r#"{"kind":"mcts","iterations":100,"max_depth":3"#),
        "{text}"
    );
    assert_eq!(
        serde_json::from_str::<wisemove_options::PlannerConfig>(&text).unwrap(),
        p
    );
    let none: wisemove_options::PlannerConfig =
        serde_json::from_str(r#"{"kind": "none"}"#).unwrap();
    assert_eq!(none, wisemove_options::PlannerConfig::None);
}

#[test]
fn a_loaded_hierarchy_holds_typed_settings_and_writes_a_file_that_loads_back_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    std::fs::write(
        dir.path().join("scenario.json"),
        r#"{"max_steps": 321, "traffic": {"max_others": 3}}"#,
    )
    .unwrap();
    std::fs::write(
        dir.path().join("belief.json"),
        r#"{"traffic": {"max_others": 5}}"#,
    )
    .unwrap();
    std::fs::copy(
        configs.join("paper/options.json"),
        dir.path().join("spec.json"),
    )
    .unwrap();
    let c = load(
        dir.path(),
        &format!(
            r#"{{"scenario": "scenario.json", "spec": "spec.json",
                "options": {{"Stop": {{"policy": "programmed"}}}}, {HL},
                "planner": {{"kind": "mcts", "model": "believed", "believed_scenario": "belief.json"}}}}"#
        ),
    )
    .unwrap();
    // read once, typed: the scenario file's fields over the defaults, the spec file's content
    assert_eq!(c.scenario.max_steps, 321);
    assert_eq!(c.scenario.traffic.max_others, 3);
    let paper = wisemove_options::OptionsSpec::load(&configs.join("paper/options.json")).unwrap();
    assert_eq!(c.options_spec(), &paper);
    assert_ne!(
        c.options_spec(),
        wisemove_options::OptionsSpec::standard_for(c.scenario.world)
    );
    let wisemove_options::PlannerConfig::Mcts(m) = &c.planner else {
        panic!("an MCTS planner")
    };
    let belief = wisemove_options::config::belief_of(m.model, m.believed_scenario.as_ref())
        .unwrap()
        .unwrap();
    assert_eq!(belief.traffic.max_others, 5);
    // written, the scenario is its overrides and the rest inline: self-contained
    let text = serde_json::to_string_pretty(&c).unwrap();
    let written: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        written["scenario"],
        serde_json::json!({"max_steps": 321, "traffic": {"max_others": 3}})
    );
    assert!(written["spec"].is_object(), "{text}");
    let elsewhere = tempfile::tempdir().unwrap();
    assert_eq!(load(elsewhere.path(), &text).unwrap(), c);
    // without a scenario or spec, the file writes neither
    let plain = serde_json::to_value(HierarchyConfig::programmed()).unwrap();
    assert!(plain.get("scenario").is_none() && plain.get("spec").is_none());
}
