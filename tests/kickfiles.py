"""Kick files the tests read that are not bundled kicks (older worlds' kicks kept in the repo)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the NAO kick bundled as ppo-nao until 2026-12-24: a plain (not residual) policy learned in
#: world 1
NAO_WORLD1 = ROOT / "tests" / "data" / "kicks" / "nao-world1.kick"
#: a multi-directional kick (update 147 of trained/ppo-multidir-8, world 1) and the calibrated
#: kick made from it, bundled as ppo-multidir until 2026-12-24 and kept with its run
UNCALIBRATED = ROOT / "trained" / "ppo-multidir-8" / "kicks" / "update-00147.kick"
CALIBRATED = ROOT / "trained" / "ppo-multidir-8" / "calibrated.kick"
