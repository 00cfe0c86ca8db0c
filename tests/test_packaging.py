"""The built wheel installs on its own and carries its data, not a top-level `commands`."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_SKIP = shutil.ignore_patterns(".git", ".venv", "venv", "build", "dist", "*.egg-info", "runs",
                               "__pycache__", ".pytest_cache", "*.mp4", "out")


def _run(cmd: list[str], cwd: Path, env: dict[str, str]) -> str:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{cmd} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> tuple[Path, Path, dict[str, str]]:
    """(wheel, venv, env): the wheel built from a clean copy, installed into a fresh venv."""
    tmp = tmp_path_factory.mktemp("pkg")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=_SKIP)  # no stale build/ from earlier builds
    _run([sys.executable, "-m", "build", "--wheel", "--outdir",
          str(tmp / "dist"), str(src)], tmp, env)
    wheel = next((tmp / "dist").glob("kicklab-*.whl"))
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], tmp, env)
    py = venv / "bin" / "python"
    # The dependencies come from this interpreter's site-packages (no download); only
    # the path is added, so its .pth files (an editable kicklab) are not run.
    here = sysconfig.get_paths()["purelib"]
    venv_site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                                          "['purelib'])"], tmp, env).strip())
    (venv_site / "_kicklab_test_deps.pth").write_text(here + "\n")
    _run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed",
          "--quiet", str(wheel)], tmp, env)
    return wheel, venv, env


def test_wheel_carries_robots_profiles_and_no_top_level_commands(installed):
    """The wheel holds kicklab/robots/*.urdf, kicklab/profiles/ and no `commands/` package."""
    names = zipfile.ZipFile(installed[0]).namelist()
    assert {"kicklab/robots/naotoe.urdf", "kicklab/robots/nao.urdf"} <= set(names)
    assert any(n.startswith("kicklab/profiles/") for n in names)
    assert "kicklab/commands/render.py" in names and "kicklab/cli.py" in names
    tops = {n.split("/")[0] for n in names if not n.startswith("kicklab-")}
    assert tops == {"kicklab"}, tops


def test_installed_kicklab_runs_from_elsewhere(installed, tmp_path):
    """`kicklab --help` and a small render work from another cwd with the installed copy."""
    _, venv, env = installed
    py, exe = venv / "bin" / "python", venv / "bin" / "kicklab"
    where = _run([str(py), "-c", "import kicklab, importlib.util as u; print(kicklab.__file__);"
                  "print(u.find_spec('commands'))"], tmp_path, env).split()
    assert where[0].startswith(str(venv)) and where[1] == "None", where
    assert "render" in _run([str(exe), "--help"], tmp_path, env)
    _run([str(exe), "render", "small.mp4", "--size", "160x120", "--episodes", "1"],
         tmp_path, env)
    assert (tmp_path / "small.mp4").stat().st_size > 1000
