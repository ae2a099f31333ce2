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

/// The same formula over APs placed in one window, spread over the bit set
/// (gathered per byte), and compiled lazily must give the same verdicts.
#[test]
fn window_gather_and_lazy_tables_agree() {
    use wisemove_verifier::{parse, CompileLimits};
    let names: Vec<String> = (0..64).map(|i| format!("p{i}")).collect();
    let reg = ApRegistry::new(names).unwrap();
    let shape = "G((A => (A U B)) and (C => F B)) or (C U G A)";
    let place = |a: usize, b: usize, c: usize| {
        shape
            .replace('A', &format!("p{a}"))
            .replace('B', &format!("p{b}"))
            .replace('C', &format!("p{c}"))
    };
    let window = place(3, 4, 6);
    let spread = place(60, 1, 33);
    let lazy_limits = CompileLimits {
        dense_max_aps: 0,
        ..CompileLimits::default()
    };
    let mut m_window = Monitor::compile(&window, &reg).unwrap();
    let mut m_spread = Monitor::compile(&spread, &reg).unwrap();
    let f = parse(&window, &reg).unwrap();
    let mut m_lazy = Monitor::with_limits(&f, &reg, &lazy_limits).unwrap();
    // Window columns, but a transition budget too small for an eager table.
    let budget = CompileLimits {
        eager_max_transitions: 3,
        ..CompileLimits::default()
    };
    let mut m_lazy_window = Monitor::with_limits(&f, &reg, &budget).unwrap();
    assert!(m_window.is_eager() && m_spread.is_eager());
    assert!(!m_lazy.is_eager() && !m_lazy_window.is_eager());
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut decided = 0;
    for step in 0..20_000 {
        if step % 13 == 0 {
            m_window.reset();
            m_spread.reset();
            m_lazy.reset();
            m_lazy_window.reset();
        }
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        let (a, b, c) = (seed & 1 == 1, seed & 2 == 2, seed & 4 == 4);
        // Unused bits, also inside the window, are random: only the APs count.
        let noise = seed >> 3;
        let vw = Valuation(noise).with(3, a).with(4, b).with(6, c);
        let vs = Valuation(noise).with(60, a).with(1, b).with(33, c);
        let w = m_window.step(vw);
        assert_eq!(w, m_spread.step(vs), "step {step}");
        assert_eq!(w, m_lazy.step(vw), "step {step}");
        assert_eq!(w, m_lazy_window.step(vw), "step {step}");
        assert_eq!(m_window.finite_verdict(), m_lazy_window.finite_verdict());
        assert_eq!(m_window.finite_verdict(), m_spread.finite_verdict());
        assert_eq!(m_window.finite_verdict(), m_lazy.finite_verdict());
        decided += usize::from(w.is_decided());
    }
    assert!(
        decided > 1000,
        "the trace should reach decided states ({decided})"
    );
}

#[test]
fn formulas_with_many_aps_compile_lazily() {
    let names: Vec<String> = (0..20).map(|i| format!("p{i}")).collect();
    let reg = ApRegistry::new(names.clone()).unwrap();
    let f = names
        .iter()
        .map(|n| format!("(F {n})"))
        .collect::<Vec<_>>()
        .join(" and ");
    let mut m = Monitor::compile(&format!("G({f})"), &reg).unwrap();
    assert!(!m.is_eager());
    assert_eq!(m.step(Valuation(0)), U);
    let all = Valuation((1 << 20) - 1);
    assert_eq!(m.step(all), U);
    assert!(m.finite_verdict());
    // Cloned monitors share the lazily built automaton.
    let mut c = m.clone();
    c.reset();
    assert_eq!(c.step(Valuation(0)), U);
    assert!(!c.finite_verdict());
}

/// Valid formulas are TRUE and unsatisfiable ones FALSE after the first state,
/// whatever it is: only an exact satisfiability check decides these. (Prefix
/// operators extend to the right, hence the parentheses.)
#[test]
fn validities_and_contradictions_are_decided_at_once() {
    let valid = [
        "(G a) => F a",
        "(F G a) => G F a",
        "(a U b) => F b",
        "(G (a => X a)) => (a => G a)",
        "X (a or not a)",
        "(F G a) or (G F not a)",
        "((G F a) and (G F b)) or (F G not a) or (F G not b)",
        "((G (a => b)) and (G F a)) => G F b",
        "not (a U b) or F b",
    ];
    let unsat = [
        "(G (a => X a)) and a and F not a",
        "(a U b) and G not b",
        "(F G a) and (G F not a)",
        "(G (a => X not a)) and (G (not a => X a)) and G F (a and X a)",
        "(G (a => F b)) and (F G a) and G not b",
        "X X X (a and not a)",
    ];
    for s in 0..8 {
        for f in valid {
            let mut m = Monitor::compile(f, &reg()).unwrap();
            assert_eq!(m.step(Valuation(s)), T, "`{f}` is valid");
        }
        for f in unsat {
            let mut m = Monitor::compile(f, &reg()).unwrap();
            assert_eq!(m.step(Valuation(s)), F, "`{f}` is unsatisfiable");
        }
    }
}
