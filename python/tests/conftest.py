"""Shared helpers: the repository root and the CLI binary (built by `cargo test
--release` / `cargo build --release`), when present."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def cli_binary() -> str | None:
    """The `wisemove` binary: $WISEMOVE_BIN, $CARGO_TARGET_DIR/release, target/release."""
    env = os.environ.get("WISEMOVE_BIN")
    if env:
        return env
    for target in (os.environ.get("CARGO_TARGET_DIR"), str(ROOT / "target")):
        if target:
            p = Path(target) / "release" / "wisemove"
            if p.is_file() and os.access(p, os.X_OK):
                return str(p)
    return shutil.which("wisemove")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
