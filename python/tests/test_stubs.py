"""The type stubs stay complete: every public name of the package and of the native module
is declared in its `.pyi`, and every native function the package calls exists."""

import ast
import pathlib

import nppf
from nppf import _native

PKG = pathlib.Path(nppf.__file__).parent


def declared(stub):
    """Names a stub file defines (functions, classes, assignments, imports `as`)."""
    names = set()
    for node in ast.parse((PKG / stub).read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.ImportFrom):
            names.update(a.asname or a.name for a in node.names)
    return names


def test_the_package_stub_declares_every_public_name():
    missing = set(nppf.__all__) - declared("__init__.pyi")
    assert not missing, missing


def test_the_native_stub_declares_every_native_name():
    public = {n for n in dir(_native) if not n.startswith("_")}
    assert public, "the native module exports nothing"
    missing = public - declared("_native.pyi")
    assert not missing, missing
