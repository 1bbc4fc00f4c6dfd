"""Every ```python block of README.md and docs/**/*.md runs (tests/docs_examples.rs runs the
```sh blocks): each in a fresh namespace, with the current folder a fresh temporary one
holding a copy of the repository's examples/, so that a block reads as typed at the
repository's root. Info strings: ```python (run), ```python slow (run only when
NPPF_SLOW_DOCS=1), ```python no-run (not run). Blocks that plot need matplotlib and are
skipped without it (python/test.sh installs it when it can)."""

import importlib.util
import os
import pathlib
import shutil

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def markdown_files():
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def python_blocks():
    """(place, info words, code) of every ```python block."""
    out = []
    for path in markdown_files():
        lines = path.read_text(encoding="utf-8").splitlines()
        block = None
        for i, line in enumerate(lines, 1):
            stripped = line.lstrip()
            if block is None:
                if stripped.startswith("```"):
                    words = stripped[3:].split()
                    block = (i, words, [])
            elif stripped.startswith("```"):
                start, words, body = block
                if words and words[0] == "python":
                    out.append((f"{path.relative_to(ROOT)}:{start}", words[1:], "\n".join(body) + "\n"))
                block = None
            else:
                block[2].append(line)
    return out


BLOCKS = python_blocks()


def test_blocks_are_found_and_labelled():
    assert len(BLOCKS) >= 4
    for place, tags, _ in BLOCKS:
        assert tags in ([], ["slow"], ["no-run"]), f"{place}: unknown info string {tags}"


@pytest.mark.parametrize("place,tags,code", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_python_block_runs(place, tags, code, tmp_path, monkeypatch):
    if tags == ["no-run"]:
        pytest.skip("```python no-run")
    if tags == ["slow"] and os.environ.get("NPPF_SLOW_DOCS") != "1":
        pytest.skip("```python slow: set NPPF_SLOW_DOCS=1")
    if ("plot(" in code or "matplotlib" in code) and importlib.util.find_spec("matplotlib") is None:
        pytest.skip("matplotlib is not installed")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, place, "exec"), {"__name__": "__docs__"})
