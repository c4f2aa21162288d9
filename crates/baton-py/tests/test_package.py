"""The package's surface: every public name is documented and has a stub."""

import ast
import inspect
from pathlib import Path

import baton
from baton import sweep

STUBS = Path(baton.__file__).with_name("_baton.pyi")


def stub_names():
    tree = ast.parse(STUBS.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names


def test_every_public_name_has_a_stub():
    missing = set(baton.__all__) - stub_names()
    assert not missing


def test_every_public_name_and_method_has_a_docstring():
    undocumented = []
    for name in baton.__all__:
        obj = getattr(baton, name)
        if name.startswith("__"):
            continue
        if not (obj.__doc__ or "").strip():
            undocumented.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if not (getattr(member, "__doc__", None) or "").strip():
                    undocumented.append(f"{name}.{attr}")
    for name in sweep.__all__:
        obj = getattr(sweep, name)
        if callable(obj) and not (obj.__doc__ or "").strip():
            undocumented.append(f"sweep.{name}")
    assert not undocumented


def test_the_version_is_the_crates():
    assert baton.__version__.count(".") == 2
