//! Parser: the grammar's precedence and associativity (crate docs), printing, errors that never panic.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use wisemove_verifier::{parse, parse_open, ApRegistry, Formula, MAX_DEPTH};

fn reg() -> ApRegistry {
    ApRegistry::new([
        "a",
        "b",
        "c",
        "in_stop_region",
        "has_stopped_in_stop_region",
    ])
    .unwrap()
}

fn p(s: &str) -> Formula {
    parse(s, &reg()).unwrap_or_else(|e| panic!("{}", e.render(s)))
}

#[test]
fn precedence_and_associativity() {
    let same = [
        ("G a => b", "G (a => b)"),
        ("a U b => c", "a U (b => c)"),
        ("a => b U c", "(a => b) U c"),
        ("a => b => c", "a => (b => c)"),
        ("a U b U c", "a U (b U c)"),
        ("not a and b", "(not a) and b"),
        ("a and b or c", "(a and b) or c"),
        ("a or b and c", "a or (b and c)"),
        ("a or b or c", "(a or b) or c"),
        ("a and b and c", "(a and b) and c"),
        ("a or b => c", "(a or b) => c"),
        ("F a and b", "F (a and b)"),
        ("a and F b or c", "a and F (b or c)"),
        ("not G a U b", "not (G (a U b))"),
        ("X a U b", "X (a U b)"),
        ("not not a", "not (not a)"),
        ("G F a", "G (F a)"),
        ("a U G b => c", "a U (G (b => c))"),
        ("((a))", "a"),
    ];
    for (src, explicit) in same {
        assert_eq!(p(src), p(explicit), "`{src}` should parse as `{explicit}`");
    }
    assert_ne!(p("(G a) => b"), p("G a => b"));
}

#[test]
fn fully_parenthesised_printing() {
    assert_eq!(p("G a => b").to_string(), "(G (a => b))");
    assert_eq!(p("a U b => c").to_string(), "(a U (b => c))");
    assert_eq!(
        p("G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))").to_string(),
        "(G (in_stop_region => (in_stop_region U has_stopped_in_stop_region)))"
    );
    assert_eq!(p("not true or false").to_string(), "((not true) or false)");
    assert_eq!(p("a and b and c").to_string(), "((a and b) and c)");
}

#[test]
fn unknown_ap_names_the_closest_registered_ones() {
    let src = "G(in_stop_regoin => b)";
    let e = parse(src, &reg()).unwrap_err();
    assert_eq!(e.span, 2..16);
    assert_eq!(e.suggestions[0], "in_stop_region");
    assert!(e
        .message
        .contains("unknown atomic proposition `in_stop_regoin`"));
    let rendered = e.render(src);
    let lines: Vec<&str> = rendered.lines().collect();
    assert_eq!(lines[0], src);
    assert_eq!(lines[1], "  ^^^^^^^^^^^^^^");
    assert!(lines[2].contains("did you mean `in_stop_region`"));
}

#[test]
fn syntax_errors_have_spans_and_expectations() {
    let cases: [(&str, std::ops::Range<usize>, &str); 9] = [
        ("", 0..0, "an atomic proposition"),
        ("a and", 5..5, "an atomic proposition"),
        ("(a or b", 7..7, "`)`"),
        ("a b", 2..3, "`and`"),
        (
            "a && b",
            2..3,
            "`and`, `or`, `=>`, `U` or the end of the formula",
        ),
        ("G and", 2..5, "an atomic proposition"),
        ("a )", 2..3, "the end of the formula"),
        (
            "a -> b",
            2..3,
            "`and`, `or`, `=>`, `U` or the end of the formula",
        ),
        ("a U", 3..3, "an atomic proposition"),
    ];
    for (src, span, expected) in cases {
        let e = parse(src, &reg()).unwrap_err();
        assert_eq!(e.span, span, "span for `{src}`: {e}");
        assert!(e.expected.contains(expected), "`{src}`: {e}");
    }
    // An invalid character is reported with what was expected where it stands,
    // and the hint of what to write instead.
    let e = parse("a && b", &reg()).unwrap_err();
    assert!(e.message.contains("write `and`"), "{e}");
    assert!(!e.expected.contains("an atomic proposition"), "{e}");
    let e = parse("(a & b)", &reg()).unwrap_err();
    assert_eq!(e.expected, "`and`, `or`, `=>`, `U` or `)`", "{e}");
    let e = parse("a and !b", &reg()).unwrap_err();
    assert!(
        e.expected.contains("an atomic proposition") && e.message.contains("`not`"),
        "{e}"
    );
    // Non-ASCII: the span covers the whole character and the caret lines up by chars.
    let src = "a ∧ b";
    let e = parse(src, &reg()).unwrap_err();
    assert_eq!(&src[e.span.clone()], "∧");
    assert_eq!(e.render(src).lines().nth(1), Some("  ^"));
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    for src in [
        "(".repeat(100_000) + "a" + &")".repeat(100_000),
        "not ".repeat(100_000) + "a",
        "G ".repeat(100_000) + "a",
        "a => ".repeat(100_000) + "a",
        "a and ".repeat(100_000) + "a",
        "a U ".repeat(100_000) + "a",
    ] {
        let e = parse(&src, &reg()).unwrap_err();
        assert!(e.message.contains("nested more than"), "{e}");
    }
    let ok = "not ".repeat(MAX_DEPTH - 2) + "a";
    assert!(parse(&ok, &reg()).is_ok());
}

#[test]
fn open_parsing_registers_identifiers_in_order() {
    let (f, reg) = parse_open("G(x => (y U x))").unwrap();
    assert_eq!(reg.names(), ["x", "y"]);
    assert_eq!(f.to_string(), "(G (x => (y U x)))");
    let many: Vec<String> = (0..65).map(|i| format!("p{i}")).collect();
    assert!(parse_open(&many.join(" and ")).is_err());
}

fn runner() -> TestRunner {
    TestRunner::new_with_rng(
        Config {
            cases: 3000,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::deterministic_rng(RngAlgorithm::ChaCha),
    )
}

#[test]
fn random_and_malformed_strings_never_panic() {
    let token = prop_oneof![
        Just("a"),
        Just("b"),
        Just("zz"),
        Just("("),
        Just(")"),
        Just("=>"),
        Just("="),
        Just("not"),
        Just("and"),
        Just("or"),
        Just("U"),
        Just("F"),
        Just("G"),
        Just("X"),
        Just("true"),
        Just("false"),
        Just(" "),
        Just("é"),
        Just("\n"),
        Just("_x"),
        Just("9"),
    ];
    let soup = prop::collection::vec(token, 0..30).prop_map(|t| t.concat());
    let strategy = prop_oneof![soup, any::<String>(), "[ -~]{0,40}"];
    let reg = reg();
    let result = runner().run(&strategy, |src| {
        match parse(&src, &reg) {
            Ok(f) => {
                // Whatever parses prints and parses back to itself.
                prop_assert_eq!(parse(&f.to_string(), &reg).ok(), Some(f));
            }
            Err(e) => {
                prop_assert!(e.span.start <= e.span.end && e.span.end <= src.len());
                prop_assert!(
                    src.is_char_boundary(e.span.start) && src.is_char_boundary(e.span.end)
                );
                let _ = e.render(&src);
            }
        }
        let _ = parse_open(&src);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
}
