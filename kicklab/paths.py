"""The one place that finds the data shipped with kicklab (robots, profiles, kicks)."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path


def data_path(package: str, name: str = "") -> Path:
    """Path of ``name`` inside a data package: 'robots', 'profiles' or 'kicks'."""
    root = Path(str(files(f"kicklab.{package}")))
    return root / name if name else root


def urdf_path(filename: str) -> Path:
    """Path of a bundled URDF file."""
    return data_path("robots", filename)
