"""Shared helpers: the CLI binary (`target/release/nppf` after `cargo build --release`,
or `$NPPF_CLI`) whose JSON the package must reproduce."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def cli_path() -> pathlib.Path:
    return pathlib.Path(os.environ.get("NPPF_CLI", ROOT / "target" / "release" / "nppf"))


@pytest.fixture(scope="session")
def cli():
    """`cli(*args)` runs the CLI and returns (exit code, stdout, stderr)."""
    path = cli_path()
    if not path.exists():
        pytest.fail(f"the CLI binary {path} is missing: run cargo build --release first")

    def run(*args):
        p = subprocess.run([str(path), *map(str, args)], capture_output=True, text=True)
        return p.returncode, p.stdout, p.stderr

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    """`cli_json(*args)`: the parsed JSON the CLI prints with `--json`."""

    def run(*args):
        code, out, err = cli(*args, "--json")
        assert code == 0, err
        return json.loads(out)

    return run


@pytest.fixture(scope="session")
def cli_error(cli):
    """`cli_error(*args)`: the CLI's error message (stderr without `error: `)."""

    def run(*args):
        code, out, err = cli(*args)
        assert code != 0, out
        line = err.strip().splitlines()[-1]
        return line[len("error: "):] if line.startswith("error: ") else line

    return run


@pytest.fixture(scope="session")
def assert_close():
    """`assert_close(got, expected)`: `close`."""
    return close


def close(got, expected, rel=1e-12, path="result"):
    """`got == expected` with floats equal to `rel` relative: the extension and the CLI are
    separate builds whose dependencies unify their features differently (numpy's ndarray
    turns on matrixmultiply's complex kernels), so a design's complex arithmetic may round
    differently in the last digit. Keys, lengths, strings and flags must match exactly."""
    if isinstance(expected, dict):
        assert isinstance(got, dict) and set(got) == set(expected), f"{path}: keys differ"
        for k in expected:
            close(got[k], expected[k], rel, f"{path}.{k}")
    elif isinstance(expected, list):
        assert isinstance(got, list) and len(got) == len(expected), f"{path}: lengths differ"
        for i, (a, b) in enumerate(zip(got, expected)):
            close(a, b, rel, f"{path}[{i}]")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert abs(got - expected) <= rel * max(abs(expected), 1e-300), f"{path}: {got!r} != {expected!r}"
    else:
        assert got == expected, f"{path}: {got!r} != {expected!r}"
