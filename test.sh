#!/usr/bin/env bash
# The test suite: the Rust workspace, then the Python package built from python/
# into a virtual environment (target/venv) and its pytest tests.
# Needs the Rust toolchain and Python >= 3.11 with pip; installs gymnasium, numpy,
# pytest and maturin from the package registry into the venv on first use.
set -euo pipefail
cd "$(dirname "$0")"
cargo test --workspace --release
# maturin builds the extension into the same target dir, reusing the dependencies.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
venv="${WISEMOVE_VENV:-$CARGO_TARGET_DIR/venv}"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet "maturin>=1.7,<2" "gymnasium>=1.0" "numpy>=1.24" "pytest>=7"
"$venv/bin/python" -m pip install --quiet "ray>=2.9,<3"  # the sweeps on Ray (wisemove[sweep])
PATH="$venv/bin:$PATH" "$venv/bin/python" -m pip install --quiet --no-build-isolation --force-reinstall --no-deps ./python
# run from the repository root so that the installed package, not python/wisemove, is imported
"$venv/bin/python" -m pytest -q python/tests
