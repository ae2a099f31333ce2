//! The monitor against an independent evaluator of LTL on lasso words `u v^ω`
//! and of LTLf on finite traces, for random formulas and random prefixes.
//!
//! Soundness of the comparison: a prefix has LTL3 verdict TRUE iff every infinite
//! extension satisfies the formula, so a TRUE verdict is refuted by one violating
//! lasso extension, FALSE by one satisfying extension. An UNDECIDED verdict is
//! confirmed by finding both kinds of extension among short lassos (a satisfiable
//! LTL formula has a lasso model; for these small formulas over two APs, short
//! ones suffice, and the search widens before it reports a failure). The runner is
//! seeded, so every run checks the same cases.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use wisemove_verifier::{parse, ApRegistry, Formula, Monitor, Valuation, Verdict};

const NAMES: [&str; 3] = ["a", "b", "c"];

fn registry() -> ApRegistry {
    ApRegistry::new(NAMES).unwrap()
}

/// Random formulas over the first `aps` names, `depth` levels deep at most.
fn formula_over(aps: usize, depth: u32, size: u32) -> impl Strategy<Value = Formula> {
    let leaf = prop_oneof![
        1 => Just(Formula::True),
        1 => Just(Formula::False),
        6 => (0..aps).prop_map(|i| Formula::Ap { index: i, name: NAMES[i].to_string() }),
    ];
    leaf.prop_recursive(depth, size, 2, |inner| {
        let b = |f: Formula| Box::new(f);
        prop_oneof![
            inner.clone().prop_map(move |a| Formula::Not(b(a))),
            inner.clone().prop_map(move |a| Formula::Next(b(a))),
            inner.clone().prop_map(move |a| Formula::Eventually(b(a))),
            inner.clone().prop_map(move |a| Formula::Globally(b(a))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::And(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::Or(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::Implies(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| Formula::Until(b(x), b(y))),
        ]
    })
}

/// Truth of `f` at every position of the lasso `word[..loop_start] (word[loop_start..])^ω`,
/// by fixpoint iteration over its positions.
fn eval_lasso(f: &Formula, word: &[u64], loop_start: usize) -> Vec<bool> {
    let n = word.len();
    let succ = |i: usize| if i + 1 < n { i + 1 } else { loop_start };
    let fix = |init: bool, step: &dyn Fn(usize, &[bool]) -> bool| {
        let mut x = vec![init; n];
        loop {
            let mut changed = false;
            for i in (0..n).rev() {
                let v = step(i, &x);
                if v != x[i] {
                    x[i] = v;
                    changed = true;
                }
            }
            if !changed {
                return x;
            }
        }
    };
    match f {
        Formula::True => vec![true; n],
        Formula::False => vec![false; n],
        Formula::Ap { index, .. } => word.iter().map(|w| (w >> index) & 1 == 1).collect(),
        Formula::Not(a) => eval_lasso(a, word, loop_start).iter().map(|x| !x).collect(),
        Formula::And(a, b) | Formula::Or(a, b) | Formula::Implies(a, b) => {
            let (x, y) = (
                eval_lasso(a, word, loop_start),
                eval_lasso(b, word, loop_start),
            );
            (0..n)
                .map(|i| match f {
                    Formula::And(..) => x[i] && y[i],
                    Formula::Or(..) => x[i] || y[i],
                    _ => !x[i] || y[i],
                })
                .collect()
        }
        Formula::Next(a) => {
            let x = eval_lasso(a, word, loop_start);
            (0..n).map(|i| x[succ(i)]).collect()
        }
        Formula::Eventually(a) => {
            let x = eval_lasso(a, word, loop_start);
            fix(false, &|i, cur| x[i] || cur[succ(i)])
        }
        Formula::Globally(a) => {
            let x = eval_lasso(a, word, loop_start);
            fix(true, &|i, cur| x[i] && cur[succ(i)])
        }
        Formula::Until(a, b) => {
            let (x, y) = (
                eval_lasso(a, word, loop_start),
                eval_lasso(b, word, loop_start),
            );
            fix(false, &|i, cur| y[i] || (x[i] && cur[succ(i)]))
        }
    }
}

/// LTLf truth of `f` at position `i` of the finite trace `t`, by direct quantification.
fn eval_finite(f: &Formula, t: &[u64], i: usize) -> bool {
    let n = t.len();
    match f {
        Formula::True => true,
        Formula::False => false,
        Formula::Ap { index, .. } => (t[i] >> index) & 1 == 1,
        Formula::Not(a) => !eval_finite(a, t, i),
        Formula::And(a, b) => eval_finite(a, t, i) && eval_finite(b, t, i),
        Formula::Or(a, b) => eval_finite(a, t, i) || eval_finite(b, t, i),
        Formula::Implies(a, b) => !eval_finite(a, t, i) || eval_finite(b, t, i),
        Formula::Next(a) => i + 1 < n && eval_finite(a, t, i + 1),
        Formula::Eventually(a) => (i..n).any(|j| eval_finite(a, t, j)),
        Formula::Globally(a) => (i..n).all(|j| eval_finite(a, t, j)),
        Formula::Until(a, b) => {
            (i..n).any(|j| eval_finite(b, t, j) && (i..j).all(|k| eval_finite(a, t, k)))
        }
    }
}

fn formula() -> impl Strategy<Value = Formula> {
    formula_over(2, 4, 14)
}

/// All words of length exactly `len` over the valuations `0..letters`.
fn words(letters: u64, len: usize) -> Vec<Vec<u64>> {
    let mut out = vec![Vec::new()];
    for _ in 0..len {
        out = out
            .into_iter()
            .flat_map(|w| {
                (0..letters).map(move |l| {
                    let mut w2 = w.clone();
                    w2.push(l);
                    w2
                })
            })
            .collect();
    }
    out
}

/// Whether some lasso extension of `prefix` with a stem of at most `max_stem` and
/// a loop of 1..=`max_loop` letters satisfies (`want`) / violates (`!want`) `f`.
fn exists_extension(
    f: &Formula,
    prefix: &[u64],
    letters: u64,
    (max_stem, max_loop): (usize, usize),
    want: bool,
) -> bool {
    for stem_len in 0..=max_stem {
        for stem in words(letters, stem_len) {
            for loop_len in 1..=max_loop {
                for lp in words(letters, loop_len) {
                    let mut w = prefix.to_vec();
                    w.extend_from_slice(&stem);
                    let loop_start = w.len();
                    w.extend_from_slice(&lp);
                    if eval_lasso(f, &w, loop_start)[0] == want {
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// Checks every verdict of the monitor on every prefix of `trace`: TRUE/FALSE are
/// refuted by any lasso extension within `bound` (stem, loop); UNDECIDED must
/// find both kinds of extension within `bound` or the wider `wide`.
fn check_case(
    f: &Formula,
    trace: &[u64],
    letters: u64,
    bound: (usize, usize),
    wide: (usize, usize),
) -> Result<(), TestCaseError> {
    let reg = registry();
    let mut m = Monitor::from_formula(f, &reg).map_err(|e| TestCaseError::fail(e.to_string()))?;
    for i in 1..=trace.len() {
        let prefix = &trace[..i];
        let v = m.step(Valuation(trace[i - 1]));
        let ctx = format!("formula {f}, prefix {prefix:?}, monitor says {v}");
        match v {
            Verdict::True => prop_assert!(
                !exists_extension(f, prefix, letters, bound, false),
                "violating extension exists: {}",
                ctx
            ),
            Verdict::False => prop_assert!(
                !exists_extension(f, prefix, letters, bound, true),
                "satisfying extension exists: {}",
                ctx
            ),
            Verdict::Undecided => {
                for want in [true, false] {
                    let found = exists_extension(f, prefix, letters, bound, want)
                        || exists_extension(f, prefix, letters, wide, want);
                    prop_assert!(found, "no extension with truth {} found: {}", want, ctx);
                }
            }
        }
        prop_assert_eq!(
            m.finite_verdict(),
            eval_finite(f, prefix, 0),
            "LTLf verdict: {}",
            ctx
        );
    }
    Ok(())
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

#[test]
fn monitor_agrees_with_lasso_and_finite_evaluators() {
    let strategy = (formula(), prop::collection::vec(0..4u64, 1..6));
    let result = runner(600).run(&strategy, |(f, trace)| {
        check_case(&f, &trace, 4, (2, 3), (4, 4))
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn deeper_formulas_over_three_aps() {
    let strategy = (formula_over(3, 5, 20), prop::collection::vec(0..8u64, 1..8));
    let result = runner(150).run(&strategy, |(f, trace)| {
        check_case(&f, &trace, 8, (1, 2), (3, 3))
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn printed_formulas_parse_back_to_the_same_tree() {
    let reg = registry();
    let result = runner(500).run(&formula(), |f| {
        let printed = f.to_string();
        let back = parse(&printed, &reg).map_err(|e| TestCaseError::fail(e.render(&printed)))?;
        prop_assert_eq!(back, f);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn evaluator_sanity() {
    let reg = registry();
    let f = |s: &str| parse(s, &reg).unwrap();
    // (a, not a)^ω
    assert!(eval_lasso(&f("G F a"), &[1, 0], 0)[0]);
    assert!(!eval_lasso(&f("F G a"), &[1, 0], 0)[0]);
    // not a, then a forever
    assert!(eval_lasso(&f("F G a"), &[0, 1], 1)[0]);
    assert!(eval_lasso(&f("not a U a"), &[0, 1], 1)[0]);
    assert!(!eval_lasso(&f("a U b"), &[1], 0)[0]);
    assert!(eval_finite(&f("G a"), &[1, 1], 0));
    assert!(!eval_finite(&f("X a"), &[1], 0));
    assert!(eval_finite(&f("not X a"), &[1], 0));
}
