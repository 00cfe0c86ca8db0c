"""The ``kicklab`` program as a new user meets it: imports, help, and what stdout carries."""

from __future__ import annotations

import subprocess
import sys

#: PyBullet's start-up lines, none of which is a command's output
BANNERS = ("pybullet build time", "argv[0]=", "Constraint Solver", "switched solver")


def _python(code: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, cwd=cwd)


def test_import_kicklab_registers_the_gymnasium_ids():
    """After ``import kicklab`` alone, gymnasium.make finds kicklab's ids; no physics loaded
    until the env is made."""
    done = _python("import sys, gymnasium, kicklab\n"
                   "assert 'pybullet' not in sys.modules\n"
                   "env = gymnasium.make('kicklab/NAOToe-Straight-v0')\n"
                   "print(env.observation_space.shape, 'pybullet' in sys.modules)")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["(120,)", "True"]


def test_help_loads_no_physics():
    """``kicklab --help`` and each command's ``--help`` import neither PyBullet nor torch."""
    done = _python("import sys\nfrom click.testing import CliRunner\nfrom kicklab.cli import cli\n"
                   "for args in (['--help'], ['render', '--help'], ['train', '--help']):\n"
                   "    assert CliRunner().invoke(cli, args).exit_code == 0, args\n"
                   "print(sorted(m for m in ('pybullet', 'torch', 'cv2') if m in sys.modules))")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_pybullet_banners_stay_off_the_output(tmp_path):
    """A real ``kicklab render`` prints its table and no PyBullet banner, on stdout or
    stderr."""
    done = subprocess.run([sys.executable, "-m", "kicklab.cli", "render", "k.mp4", "--size",
                           "64x48"], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "kick outcome" in done.stdout
    for banner in BANNERS:
        assert banner not in done.stdout and banner not in done.stderr, banner
