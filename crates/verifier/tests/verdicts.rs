//! Verdict timing of every operator, and the paper's formulas.

use wisemove_verifier::{ApRegistry, Monitor, Valuation, Verdict};

use Verdict::{False as F, True as T, Undecided as U};

fn reg() -> ApRegistry {
    ApRegistry::new(["a", "b", "c"]).unwrap()
}

/// A state from the APs that hold in it, e.g. "ab".
fn state(s: &str) -> Valuation {
    let mut v = Valuation::default();
    for ch in s.chars() {
        v.set((ch as u8 - b'a') as usize, true);
    }
    v
}

/// Feeds `trace` (states separated by spaces, `-` = no AP) and checks the LTL3
/// verdict after each state and the final LTLf verdict.
fn check(formula: &str, trace: &str, expected: &[Verdict], finite: bool) {
    let mut m = Monitor::compile(formula, &reg()).unwrap();
    assert_eq!(m.verdict(), U, "{formula}: verdict before any state");
    let states: Vec<&str> = trace.split_whitespace().collect();
    assert_eq!(states.len(), expected.len());
    for (k, (s, e)) in states.iter().zip(expected).enumerate() {
        let v = m.step(state(s.trim_matches('-')));
        assert_eq!(v, *e, "{formula} on `{trace}`: verdict at step {k}");
        assert_eq!(m.verdict(), *e);
    }
    assert_eq!(
        m.finite_verdict(),
        finite,
        "{formula} on `{trace}`: LTLf verdict"
    );
    m.reset();
    assert_eq!(m.verdict(), U);
}

#[test]
fn atoms_and_constants() {
    check("a", "a -", &[T, T], true);
    check("a", "- a", &[F, F], false);
    check("true", "-", &[T], true);
    check("false", "a", &[F], false);
    check("not a", "- a", &[T, T], true);
}

#[test]
fn boolean_connectives() {
    check("a and b", "ab", &[T], true);
    check("a and b", "a", &[F], false);
    check("a or b", "b", &[T], true);
    check("a or b", "c", &[F], false);
    check("a => b", "c", &[T], true);
    check("a => b", "a", &[F], false);
}

#[test]
fn next_is_decided_one_state_later() {
    check("X a", "- a -", &[U, T, T], true);
    check("X a", "a - a", &[U, F, F], false);
    // LTLf: a trace that ends right after the first state has no next state.
    check("X a", "a", &[U], false);
    check("not X a", "a", &[U], true);
    check("X X a", "- - a", &[U, U, T], true);
    // Exact where progression alone is not: X true is true at once.
    check("X true", "-", &[T], false);
    check("a or X true", "-", &[T], false);
}

#[test]
fn eventually_and_globally() {
    check("F a", "- - a -", &[U, U, T, T], true);
    check("F a", "- -", &[U, U], false);
    check("G a", "a a -", &[U, U, F], false);
    check("G a", "a a", &[U, U], true);
    check("G F a", "a - a", &[U, U, U], true);
    check("G F a", "a -", &[U, U], false);
    check("F G a", "- a", &[U, U], true);
}

#[test]
fn until_timing() {
    // `a U b` on the one-state trace {b} is already TRUE.
    check("a U b", "b", &[T], true);
    check("a U b", "a a b", &[U, U, T], true);
    check("a U b", "a c", &[U, F], false);
    check("a U b", "a a", &[U, U], false);
    check("a U b", "-", &[F], false);
}

#[test]
fn precedence_in_monitors() {
    // G a => b is G(a => b).
    check("G a => b", "ab b a", &[U, U, F], false);
    // a U b => c is a U (b => c): the first state {c} satisfies b => c.
    check("a U b => c", "c", &[T], true);
}

#[test]
fn exact_where_progression_is_not() {
    // G a and F not a is unsatisfiable: FALSE at the first state whatever it is.
    check("G a and F not a", "a", &[F], false);
    check("G a and F not a", "-", &[F], false);
    check("G a or F not a", "a", &[T], true);
    check("F a and G not a", "b", &[F], false);
    check("G (a => X false)", "-", &[U], true);
    check("G (a => X false)", "- a", &[U, F], false);
    check("X (a and not a)", "-", &[F], false);
    check("G F a and F G not a", "a", &[F], false);
}

#[test]
fn paper_stop_region_rule() {
    let reg = ApRegistry::new(["in_stop_region", "has_stopped_in_stop_region"]).unwrap();
    let rule = "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))";
    let mut m = Monitor::compile(rule, &reg).unwrap();
    let inside = Valuation(0b01);
    let stopped_inside = Valuation(0b11);
    let outside = Valuation(0b00);
    // {in_stop_region}, {} is already FALSE at the second state.
    assert_eq!(m.step(inside), U);
    assert_eq!(m.step(outside), F);
    m.reset();
    assert_eq!(m.step(outside), U);
    assert_eq!(m.step(inside), U);
    assert!(
        !m.finite_verdict(),
        "trace ends inside the region without stopping"
    );
    assert_eq!(m.step(stopped_inside), U);
    assert!(m.finite_verdict());
    assert_eq!(m.step(outside), U);
    assert!(m.is_eager());
}

#[test]
fn paper_option_preconditions() {
    let reg = ApRegistry::new([
        "has_stopped_in_stop_region",
        "in_stop_region",
        "highest_priority",
        "veh_ahead",
        "close_to_stop_region",
        "in_intersection",
    ])
    .unwrap();
    let formulas = [
        "G(not has_stopped_in_stop_region)",
        "G((has_stopped_in_stop_region and in_stop_region) U highest_priority)",
        "G(veh_ahead U (in_stop_region or close_to_stop_region))",
        "G(not (in_intersection or in_stop_region))",
    ];
    for f in formulas {
        let mut m = Monitor::compile(f, &reg).unwrap();
        // The empty state satisfies none of the waiting conditions of Wait and Follow.
        let v = m.step(Valuation(0));
        let expected = if f.contains(" U ") { F } else { U };
        assert_eq!(v, expected, "{f}");
    }
    // Stop's precondition is violated once the ego has stopped.
    let mut stop = Monitor::compile(formulas[0], &reg).unwrap();
    assert_eq!(stop.step(Valuation(0)), U);
    assert_eq!(stop.step(Valuation(1)), F);
}
