"""The verifier from Python: LTL3 verdicts, the finite-trace verdict, state forms."""

from __future__ import annotations

import pytest

import wisemove


def test_safety_formula_verdicts() -> None:
    m = wisemove.Monitor("G a", aps=["a"])
    assert m.verdict == "undecided"
    assert [m.step(1), m.step(1)] == ["undecided", "undecided"]
    assert m.finite_verdict() is True
    assert m.step(0) == "false"
    assert m.step(1) == "false"  # FALSE is final
    assert m.finite_verdict() is False
    m.reset()
    assert m.verdict == "undecided" and m.step({"a": True}) == "undecided"


def test_exact_ltl3_where_progression_is_not() -> None:
    # after any state, G a and F not a is unsatisfiable; a or X true is valid
    assert wisemove.Monitor("G a and F not a").step(1) == "false"
    assert wisemove.Monitor("a or X true").step(0) == "true"


def test_liveness_and_ltlf() -> None:
    m = wisemove.Monitor("F b", aps=["a", "b"])
    assert m.step(["a"]) == "undecided" and m.finite_verdict() is False
    assert m.step({"b"}) == "true" and m.finite_verdict() is True
    x = wisemove.Monitor("X a", aps=["a"])
    x.step(0)
    assert x.finite_verdict() is False  # X at the last state is false


def test_paper_rule_on_a_stop() -> None:
    m = wisemove.Monitor(
        "G(in_stop_region => (in_stop_region U has_stopped_in_stop_region))",
        aps=["in_stop_region", "has_stopped_in_stop_region"],
    )
    run = m.run([0, {"in_stop_region": True}, ["in_stop_region", "has_stopped_in_stop_region"], 2])
    assert run == ["undecided"] * 4
    bad = wisemove.Monitor(m.formula, aps=m.aps)
    assert bad.run([1, 0])[-1] == "false"


def test_state_errors_and_helpers() -> None:
    m = wisemove.Monitor("G(a => F b)", aps=["a", "b"])
    with pytest.raises(ValueError, match="beyond"):
        m.step(0b100)
    with pytest.raises(ValueError, match="did you mean"):
        m.step({"bb": True})
    with pytest.raises(ValueError):
        m.step(3.5)
    assert m.bits({"a": True, "b": False}) == 1 and m.bits(["b"]) == 2
    assert wisemove.check_formula("G a => b") == "(G (a => b))"
    assert wisemove.Monitor("b U a").aps == ["b", "a"]
    assert "G(a => F b)" in repr(m)
