"""The type stubs of the extension module: every stubbed name exists, and the classes stubbed
list all their public members. (Names not stubbed yet are listed by ``missing_from_stub``.)"""

import ast
from pathlib import Path

import halfcar_gym
from halfcar_gym import _core

STUB = Path(halfcar_gym.__file__).with_name("_core.pyi")


def _stubbed() -> dict[str, ast.AST]:
    out: dict[str, ast.AST] = {}
    for node in ast.parse(STUB.read_text(encoding="utf-8")).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = node
    return out


def missing_from_stub() -> set[str]:
    return {k for k in dir(_core) if not k.startswith("_")} - set(_stubbed())


def test_every_stubbed_name_exists():
    assert not [name for name in _stubbed() if not hasattr(_core, name)]


def test_core_api_of_the_envs_is_stubbed():
    names = set(_stubbed())
    for required in ("VecCore", "CONTROLLER_NAMES", "controller_defaults", "simulate", "Road", "Fault"):
        assert required in names


def test_stubbed_classes_list_every_public_member():
    for name, node in _stubbed().items():
        if isinstance(node, ast.ClassDef):
            members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
            real = {k for k in dir(getattr(_core, name)) if not k.startswith("_")}
            assert real <= members, f"{name}: {sorted(real - members)} missing from _core.pyi"
