"""The project's layout rules: what imports what."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


@pytest.mark.parametrize("folder", ["kicklab", "commands", "tests"])
def test_nothing_imports_benchmarks(folder):
    """No module of the product, and no test, imports ``benchmarks`` (it only measures)."""
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / folder).rglob("*.py")
                 if any(m == "benchmarks" or m.startswith("benchmarks.")
                        for m in _imported_modules(p))]
    assert offenders == []


def test_profiles_folder_holds_data_only():
    """``profiles/`` holds TOML and a docstring-only package marker, no code."""
    init = ROOT / "profiles" / "__init__.py"
    body = ast.parse(init.read_text()).body
    assert len(body) == 1 and isinstance(body[0], ast.Expr)  # the docstring
    assert {p.suffix for p in (ROOT / "profiles").iterdir() if p.is_file()} <= {".toml", ".py"}


@pytest.mark.parametrize("module, absent", [
    ("kicklab.kicks", "kicklab.env"),
    ("kicklab.kicks.policy", "kicklab.env"),
    ("kicklab.env", "kicklab.kicks"),
])
def test_env_and_kicks_do_not_import_each_other(module, absent):
    """The env does not import the kicks, nor the kicks the env (no import cycle)."""
    code = f"import sys, {module}; print({absent!r} in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


def test_import_kicklab_registers_the_envs():
    """``import kicklab`` alone registers the gymnasium ids."""
    code = ("import gymnasium, kicklab; "
            "print(sorted(i for i in gymnasium.registry if i.startswith('kicklab/')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "kicklab/NAOToe-Straight-v0" in out
