//! Property sets: firing, rewards, termination, groups, errors naming the property.

use wisemove_verifier::{
    ApRegistry, Mode, PropertySet, PropertySpec, Valuation, Verdict, VerifierError,
};

fn spec(
    name: &str,
    formula: &str,
    mode: Mode,
    reward: f64,
    terminates: bool,
    group: &str,
) -> PropertySpec {
    PropertySpec {
        name: name.into(),
        formula: formula.into(),
        mode,
        reward,
        terminates,
        group: group.into(),
        enabled: true,
    }
}

fn reg() -> ApRegistry {
    ApRegistry::new([
        "in_stop_region",
        "has_stopped_in_stop_region",
        "goal_reached",
        "stopped_now",
    ])
    .unwrap()
}

fn set() -> PropertySet {
    PropertySet::new(
        &reg(),
        &[
            spec(
                "stop_rule",
                "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))",
                Mode::Violation,
                -200.0,
                true,
                "traffic",
            ),
            spec(
                "goal",
                "F goal_reached",
                Mode::Satisfaction,
                100.0,
                true,
                "goal",
            ),
            spec(
                "keep_moving",
                "G(not stopped_now)",
                Mode::Violation,
                -1.0,
                false,
                "additional",
            ),
        ],
    )
    .unwrap()
}

const IN: u64 = 1;
const STOPPED_IN: u64 = 2;
const GOAL: u64 = 4;
const STOPPED_NOW: u64 = 8;

#[test]
fn properties_fire_once_with_reward_and_termination() {
    let mut s = set();
    assert_eq!(s.step(Valuation(IN)), Default::default());
    let st = s.step(Valuation(IN | STOPPED_NOW));
    assert_eq!(st.fired, 0b100);
    assert_eq!(st.reward, -1.0);
    assert!(!st.terminate);
    assert_eq!(s.verdict(2), Verdict::False);
    // Leaving the stop region without stopping violates the traffic rule.
    let st = s.step(Valuation(0));
    assert_eq!((st.fired, st.reward, st.terminate), (0b001, -200.0, true));
    // Fired properties do not fire again.
    let st = s.step(Valuation(GOAL | STOPPED_NOW));
    assert_eq!((st.fired, st.reward, st.terminate), (0b010, 100.0, true));
    assert_eq!(s.step(Valuation(GOAL)), Default::default());
    s.reset();
    assert_eq!(s.verdict(0), Verdict::Undecided);
    assert_eq!(s.step(Valuation(GOAL)).fired, 0b010);
}

#[test]
fn groups_switch_properties_off_and_on() {
    let mut s = set();
    s.set_group_enabled("additional", false).unwrap();
    assert!(!s.is_enabled(2) && s.is_enabled(0));
    let st = s.step(Valuation(STOPPED_NOW | STOPPED_IN));
    assert_eq!(st.fired, 0);
    assert_eq!(
        s.verdict(2),
        Verdict::Undecided,
        "a disabled property is not stepped"
    );
    s.set_group_enabled("additional", true).unwrap();
    assert_eq!(s.step(Valuation(STOPPED_NOW)).fired, 0b100);
    let err = s.set_group_enabled("nope", true).unwrap_err();
    assert!(
        err.to_string().contains("additional, goal, traffic"),
        "{err}"
    );
}

#[test]
fn bad_properties_are_errors_naming_the_property() {
    let bad = PropertySet::new(
        &reg(),
        &[spec(
            "p1",
            "G(in_stop_regio)",
            Mode::Violation,
            0.0,
            false,
            "g",
        )],
    );
    let err = match bad {
        Err(e) => e,
        Ok(_) => panic!("unknown AP accepted"),
    };
    assert!(matches!(err, VerifierError::Property { ref name, .. } if name == "p1"));
    assert!(err.to_string().contains("in_stop_region"), "{err}");
    let rendered = err.render();
    assert!(
        rendered.contains("G(in_stop_regio)\n  ^^^^^^^^^^^^^"),
        "{rendered}"
    );
    let nan = PropertySet::new(
        &reg(),
        &[spec("p2", "true", Mode::Violation, f64::NAN, false, "g")],
    );
    assert!(nan.is_err());
    let dup = PropertySet::new(
        &reg(),
        &[
            spec("p", "true", Mode::Violation, 0.0, false, "g"),
            spec("p", "true", Mode::Violation, 0.0, false, "g"),
        ],
    );
    assert!(matches!(dup, Err(VerifierError::DuplicateProperty { .. })));
}

#[test]
fn specs_read_from_json_default_enabled_and_reject_unknown_fields() {
    let s: PropertySpec = serde_json::from_str(
        r#"{"name":"n","formula":"G a","mode":"violation","reward":-1,"terminates":true,"group":"g"}"#,
    )
    .unwrap();
    assert!(s.enabled);
    assert_eq!(s.mode, Mode::Violation);
    let e = serde_json::from_str::<PropertySpec>(
        r#"{"name":"n","formula":"G a","mode":"violation","reward":-1,"terminates":true,"group":"g","rewrd":1}"#,
    );
    assert!(e.unwrap_err().to_string().contains("rewrd"));
}

#[test]
fn monitors_and_sets_can_cross_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<wisemove_verifier::Monitor>();
    send_sync::<PropertySet>();
    // A clone steps independently of the original.
    let mut a = set();
    let mut b = a.clone();
    a.step(Valuation(STOPPED_NOW));
    assert_eq!(a.verdict(2), Verdict::False);
    assert_eq!(b.verdict(2), Verdict::Undecided);
    assert_eq!(b.step(Valuation(0)).fired, 0);
}
