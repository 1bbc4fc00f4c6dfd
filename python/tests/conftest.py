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
