#!/bin/sh
# The Python package's tests: a virtual environment of its own (target/python-venv, or
# $NPPF_VENV), its tools from the registry, the package built and installed by
# `pip install ./python`, then pytest against the CLI binary of `cargo build --release`.
# The extension builds into the workspace's target/ (CARGO_TARGET_DIR), so the crates the
# CLI compiled are reused where their features match.
set -eu
cd "$(dirname "$0")/.."
ROOT=$(pwd)
VENV=${NPPF_VENV:-$ROOT/target/python-venv}
python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q maturin pytest numpy scipy dask distributed
"$VENV/bin/python" -m pip install -q matplotlib || echo "matplotlib not installed: the plot test is skipped"
cargo build --release --bin nppf
# maturin from the venv (no build isolation: no second download of it).
PATH="$VENV/bin:$PATH" CARGO_TARGET_DIR="$ROOT/target" \
    "$VENV/bin/python" -m pip install -q --no-build-isolation ./python
NPPF_CLI="$ROOT/target/release/nppf" "$VENV/bin/python" -m pytest -q -p no:cacheprovider --import-mode=importlib python/tests
