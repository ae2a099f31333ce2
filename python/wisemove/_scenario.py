"""Scenario overrides: a file, a dict or keyword arguments, merged into one dict that
the Rust side parses and checks exactly as a scenario file (unknown fields and
out-of-range values raise ``ValueError`` naming the field; a NaN or a value JSON has
no form for raises ``ValueError`` too)."""

from __future__ import annotations

import json
import os
from typing import Any, Mapping

from . import _wisemove


def _merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    # the one deep merge, the Rust crates' (wisemove_host::json::merge)
    return _wisemove.merge_json(dict(base), dict(over))


def scenario_overrides(
    scenario: str | os.PathLike[str] | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> dict[str, Any] | None:
    """The fields of ``scenario`` (a path to a scenario file, or a dict of the same
    fields) with ``overrides`` (top-level fields such as ``dt=0.1`` or
    ``traffic={"max_others": 2}``) merged in, as a new dict; ``None`` when both are
    empty."""
    base: dict[str, Any] = {}
    if scenario is not None:
        if isinstance(scenario, Mapping):
            base = _merge({}, scenario)
        else:
            try:
                with open(os.fspath(scenario), encoding="utf-8") as f:
                    text = f.read()
            except OSError as e:
                raise ValueError(f"reading scenario file {os.fspath(scenario)}: {e}") from e
            try:
                loaded = json.loads(text)
            except json.JSONDecodeError as e:
                raise ValueError(f"scenario file {os.fspath(scenario)}: {e}") from e
            if not isinstance(loaded, dict):
                raise ValueError(f"scenario file {os.fspath(scenario)}: not a JSON object")
            base = loaded
    if overrides:
        base = _merge(base, overrides)
    return base or None
