"""The package's surface: the hand-written stub names what the native module exports, and
every function, class and method has a docstring."""

import ast
import inspect
from pathlib import Path

import ftarm

STUB = Path(__file__).resolve().parents[1] / "ftarm" / "__init__.pyi"


def stub_names():
    tree = ast.parse(STUB.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
    return names


def test_stub_and_module_name_the_same_things():
    exported = set(ftarm.__all__)
    assert exported == stub_names()


def test_every_function_and_method_has_a_docstring():
    missing = []
    for name in ftarm.__all__:
        obj = getattr(ftarm, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if not (getattr(member, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{attr}")
    assert not missing, f"no docstring: {missing}"


def test_functions_state_their_pinocchio_and_rtb_names():
    for name in ["rnea", "nle", "gravity", "crba", "coriolis", "aba", "forward_dynamics"]:
        doc = getattr(ftarm, name).__doc__
        assert "Pinocchio" in doc and "RTB" in doc, name
