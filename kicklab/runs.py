"""Run folders: what a training run writes, and how it is resumed (a fresh run's warm start
from a kick is ``kicklab.warmstart``).

``runs/<name>/`` holds ``profile.toml`` (resolved), ``command.txt``, ``seed``,
``metrics.csv`` (one row per update), ``curve.png``, ``train.log``,
``checkpoints/latest.pt``, the kick file ``kick.kick`` and, with the profile's
``keep_kicks``, every checkpoint's kick as ``kicks/update-NNNNN.kick``.  Every write is
atomic (``kicklab.atomic``), so a crash or a full disk leaves the previous
checkpoint and kick intact.  Checkpoints hold tensors and plain numbers only
and are read with ``torch.load(weights_only=True)``: nothing is unpickled.
"""

from __future__ import annotations

import csv
import io
import logging
import math
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from kicklab import atomic
from kicklab.errors import KicklabError
from kicklab.kickfile import (
    policy_state,
    read_kick_file,
    save_kick_file,
)
from kicklab.layout import LAYOUT_VERSION
from kicklab.profile import Profile, load_profile
from kicklab.robot import WORLD_VERSION
from kicklab.warmstart import check_init, init_from, kick_ref

CHECKPOINT = "checkpoints/latest.pt"
KICK = "kick.kick"
KEPT_KICKS = "kicks"
RUN_FILES = ("profile.toml", "command.txt", "seed")
#: metrics.csv columns that hold counts (written back as integers)
COUNT_COLUMNS = ("update", "evaluations", "steps", "episodes", "rollout_steps", "dropped_episodes",
                 "restarts")


@dataclass
class Checkpoint:
    """Counters of a run, saved with its tensors so that a resume continues them."""

    update: int = 0
    steps: int = 0
    episodes: int = 0
    wall_s: float = 0.0
    blob: dict | None = None  #: the tensors (policy, optimizer, normaliser, RNG)


class RunFolder:
    """One training run's folder."""

    checkpoint_file = CHECKPOINT  #: where the run's checkpoint lies, in the folder
    kick_file = KICK  #: the run's kick file, in the folder
    kept_pattern = "update-*.kick"  #: the kept checkpoint kicks, in ``kicks/``

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.trust = False  #: whether the init kick may need unpickling (``--trust``)
        self._packed_base: tuple[dict, dict] | None = None  #: a residual run's base kick

    # --- creating and opening -------------------------------------------------------------
    @classmethod
    def create(cls, root: str | Path, name: str, profile: Profile, command: str,
               trust: bool = False) -> RunFolder:
        """A new run folder; an existing run of that name is an error (use --resume).

        ``trust`` lets ``profile.init`` be a kick file that needs unpickling (an SB3 zip).
        """
        run = cls(Path(root) / check_run_name(name))
        run.trust = trust
        if profile.init:
            _, meta = check_init(profile, trust)
            if "base" in meta and not profile.residual:  # a residual kick goes on as one
                profile = profile.with_overrides(residual=True)
        if (run.path / "profile.toml").exists():
            raise KicklabError(f"run {run.path} exists; resume it with --resume {run.path} "
                               "or pick another --name")
        try:
            (run.path / "checkpoints").mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise KicklabError(f"cannot create run folder {run.path}: {e.strerror}") from None
        if not os.access(run.path, os.W_OK):
            raise KicklabError(f"run folder {run.path} is not writable")
        atomic.write_text(run.path / "profile.toml", profile.to_toml())
        atomic.write_text(run.path / "command.txt", command + "\n")
        atomic.write_text(run.path / "seed", f"{profile.seed}\n")
        return run

    @classmethod
    def open(cls, path: str | Path) -> RunFolder:
        """An existing run folder with a checkpoint; anything else is an error naming what
        is missing (a run that ended before its first checkpoint cannot be resumed)."""
        run = cls(path)
        if not run.path.is_dir():
            raise KicklabError(f"--resume {path}: no such folder")
        missing = [f for f in RUN_FILES if not (run.path / f).is_file()]
        if missing:
            raise KicklabError(f"--resume {path}: not a kicklab run (missing {', '.join(missing)})")
        if not (run.path / cls.checkpoint_file).is_file():
            held = ", ".join(sorted(p.name for p in run.path.iterdir() if p.is_file()))
            raise KicklabError(f"--resume {path}: the run has no checkpoint yet, so there is "
                               f"nothing to resume (it holds {held}); to start afresh, remove "
                               f"the folder and run again: {run.command()}")
        return run

    def profile(self) -> Profile:
        """The resolved profile the run uses."""
        return load_profile(str(self.path / "profile.toml"))

    def update_profile(self, profile: Profile) -> None:
        """Replace the resolved profile (a resume that extends the budget)."""
        atomic.write_text(self.path / "profile.toml", profile.to_toml())

    def command(self) -> str:
        """The command that created the run."""
        return self.commands()[0]

    def commands(self) -> list[str]:
        """Every command that ran the run: the one that created it, then each resume."""
        lines = (self.path / "command.txt").read_text().splitlines()
        return [line.strip() for line in lines if line.strip()] or [""]

    def record_command(self, command: str) -> None:
        """Append a resume's command to ``command.txt`` (atomically)."""
        history = [*self.commands(), command]
        atomic.write_text(self.path / "command.txt", "\n".join(history) + "\n")

    def logger(self) -> logging.Logger:
        """A logger writing to ``train.log`` (appending across resumes)."""
        log = logging.getLogger(f"kicklab.run.{self.path.resolve()}")
        if not log.handlers:
            h = logging.FileHandler(self.path / "train.log")
            h.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
            log.addHandler(h)
            log.setLevel(logging.INFO)
            log.propagate = False
        return log

    @property
    def kick_path(self) -> Path:
        """The run's kick file (written at every checkpoint and at the end)."""
        return self.path / self.kick_file

    # --- checkpoints ----------------------------------------------------------------------
    def latest_checkpoint(self) -> Checkpoint | None:
        """The last checkpoint, or None for a fresh run."""
        path = self.path / CHECKPOINT
        if not path.exists():
            return None
        try:
            blob = torch.load(path, weights_only=True)
            c = blob["counters"]
            return Checkpoint(int(c["update"]), int(c["steps"]), int(c["episodes"]),
                              float(c["wall_s"]), blob)
        except Exception:  # a corrupt file: say so, and what is left, instead of a traceback
            intact = ", ".join(str(p) for p in self.intact_kicks()) or "none"
            raise KicklabError(f"checkpoint {path} is corrupt and cannot be resumed; intact "
                               f"kick files of the run: {intact}") from None

    def spent(self) -> tuple[int, float] | None:
        """(steps, wall seconds) of the last checkpoint, or None for a fresh run."""
        ckpt = self.latest_checkpoint()
        return None if ckpt is None else (ckpt.steps, ckpt.wall_s)

    def intact_kicks(self) -> list[Path]:
        """The run's kick files that load (``kick.kick``, then the kept ones)."""
        intact = []
        for path in [self.kick_path, *self.kept_kicks()]:
            try:
                read_kick_file(path)
            except (KicklabError, OSError):
                continue
            intact.append(path)
        return intact

    def start_state(self, model, norm, ckpt: Checkpoint | None, log: logging.Logger) -> Checkpoint:
        """Load a checkpoint (resume) or the profile's init kick into the model; the counters."""
        if ckpt is not None:
            _restore(model, norm, ckpt.blob)
            self.truncate_metrics(ckpt.update)
            log.info("resumed at update %d, %d steps", ckpt.update, ckpt.steps)
            return ckpt
        profile = self.profile()
        if profile.init:
            init_from(profile, model, norm, log, self.trust)
        return Checkpoint()

    def save(self, model, norm, state: Checkpoint, stats) -> None:
        """Write the checkpoint, the kick file and the curve, each atomically."""
        blob = _snapshot(model, norm, state)
        atomic.write_with(self.path / CHECKPOINT, lambda tmp: torch.save(blob, tmp))
        self.save_kick(model, norm, state, stats)
        self.plot()

    def save_kick(self, model, norm, state: Checkpoint, stats) -> None:
        """The kick file of the current policy, with the run's metadata."""
        profile = self.profile()
        meta = {"name": self.path.name, "robot": profile.robot, "task": profile.task,
                "layout_version": LAYOUT_VERSION, "world": WORLD_VERSION,
                "action_map": profile.action_map,
                "net_arch": list(profile.net_arch), "activation": "tanh",
                "obs_size": int(model.observation_space.shape[0]),
                "action_size": int(model.action_space.shape[0]),
                "profile": profile.to_dict(), "command": self.command(),
                "commands": self.commands(), "seed": profile.seed,
                "metrics": {"update": state.update, "steps": state.steps,
                            "episodes": state.episodes, "wall_s": round(state.wall_s, 1),
                            **({} if stats is None else _finite(stats.row()))}}
        extra = None
        if profile.residual:
            extra, meta["base"] = self._base()
        save_kick_file(self.kick_path, policy_state(model), meta, norm.stats(), extra)
        if profile.keep_kicks:
            self.keep_kick(state.update)

    def _base(self) -> tuple[dict, dict]:
        """The residual run's base kick as a kick file stores it (read once)."""
        if self._packed_base is None:
            from kicklab.kicks.residual import pack_base

            self._packed_base = pack_base(kick_ref(self.profile().init))
        return self._packed_base

    def keep_kick(self, update: int) -> Path:
        """Copy the kick file to ``kicks/update-NNNNN.kick`` (atomically); its path."""
        dest = self.path / KEPT_KICKS / f"update-{update:05d}.kick"
        try:
            dest.parent.mkdir(exist_ok=True)
            atomic.write_with(dest, lambda tmp: shutil.copyfile(self.kick_path, tmp))
        except OSError as e:
            raise KicklabError(f"cannot keep kick file {dest}: {e.strerror or e}") from None
        return dest

    def kept_kicks(self) -> list[Path]:
        """The kept checkpoint kicks, oldest update first."""
        by_update = {}
        for path in (self.path / KEPT_KICKS).glob(self.kept_pattern):
            number = path.name.split("-", 1)[1].split(".", 1)[0]
            if number.isdigit():
                by_update[int(number)] = path
        return [by_update[u] for u in sorted(by_update)]

    # --- metrics --------------------------------------------------------------------------
    def append_metrics(self, stats) -> None:
        """Add one row to metrics.csv (header on the first).  A row with columns the file
        lacks (a run begun by an older kicklab) rewrites the file with them added, blank in
        the old rows."""
        path = self.path / "metrics.csv"
        row = stats.row()
        header = self._metrics_header(path)
        if header and not set(row) <= set(header):
            header = header + [k for k in row if k not in header]
            self._write_metrics(self.metrics(), header)
        with open(path, "a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=header or list(row), restval="")
            if not header:
                w.writeheader()
            w.writerow(row)
            fh.flush()

    @staticmethod
    def _metrics_header(path: Path) -> list[str]:
        if not path.exists():
            return []
        with open(path, newline="") as fh:
            return next(csv.reader(fh), [])

    def metrics(self) -> list[dict[str, float]]:
        """The rows of metrics.csv as floats (a blank cell is NaN)."""
        path = self.path / "metrics.csv"
        if not path.exists():
            return []
        with open(path, newline="") as fh:
            return [{k: float(v) if v != "" else math.nan for k, v in r.items()}
                    for r in csv.DictReader(fh)]

    def truncate_metrics(self, update: int) -> None:
        """Drop rows after ``update`` (they were logged after the checkpoint resumed from)."""
        rows = [r for r in self.metrics() if r["update"] <= update]
        if rows:
            self._write_metrics(rows, list(rows[0]))

    def _write_metrics(self, rows: list[dict[str, float]], header: list[str]) -> None:
        """Replace metrics.csv atomically with ``rows`` under ``header`` (missing cells blank)."""
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=header, restval="")
        w.writeheader()
        for r in rows:
            w.writerow({k: (int(v) if k in COUNT_COLUMNS else v) for k, v in r.items()})
        atomic.write_text(self.path / "metrics.csv", buf.getvalue())

    def plot(self) -> None:
        """Redraw curve.png from metrics.csv."""
        from kicklab.plots import training_curve

        rows = self.metrics()
        if rows:
            atomic.write_with(self.path / "curve.png",
                              lambda tmp: training_curve(rows, tmp, title=self.path.name))


def run_folder(path: str | Path) -> RunFolder:
    """The run folder at ``path`` as its learner writes it: a CMA-ES run's
    (``kicklab.cmaes.GeneticRun``) when its profile says ``algo = "cmaes"``, else PPO's."""
    profile = Path(path) / "profile.toml"
    if profile.is_file() and load_profile(str(profile)).algo == "cmaes":
        from kicklab.cmaes import GeneticRun

        return GeneticRun(path)
    return RunFolder(path)


def check_run_name(name: str) -> str:
    """``name`` if it is one folder name (the run's folder inside ``--runs-dir``), else a
    ``KicklabError``."""
    bad = not name or name in (".", "..") or name != name.strip() or any(
        c in name for c in ("/", "\\", "\0"))
    if bad:
        raise KicklabError(f"--name {name!r}: a run name is one folder name, without '/', "
                           "'\\' or surrounding spaces, and not '.' or '..'")
    return name


def _finite(row: dict) -> dict:
    return {k: float(v) for k, v in row.items() if isinstance(v, (int, float)) and math.isfinite(v)}


def _snapshot(model, norm, state: Checkpoint) -> dict:
    """Everything a resume needs, as tensors and plain numbers."""
    np_state = np.random.get_state()
    blob = {"counters": {"update": state.update, "steps": state.steps,
                         "episodes": state.episodes, "wall_s": state.wall_s,
                         "saved": time.time()},
            "policy": model.policy.state_dict(),
            "optimizer": model.policy.optimizer.state_dict(),
            "torch_rng": torch.get_rng_state(),
            "numpy_rng": {"keys": torch.as_tensor(np_state[1].astype(np.int64)),
                          "pos": int(np_state[2]), "has_gauss": int(np_state[3]),
                          "cached_gaussian": float(np_state[4])}}
    if norm.enabled:
        blob["obs_rms"] = {"mean": torch.as_tensor(norm.rms.mean),
                           "var": torch.as_tensor(norm.rms.var), "count": float(norm.rms.count)}
    return blob


def _restore(model, norm, blob: dict) -> None:
    model.policy.load_state_dict(blob["policy"])
    model.policy.optimizer.load_state_dict(blob["optimizer"])
    torch.set_rng_state(blob["torch_rng"])
    r = blob["numpy_rng"]
    np.random.set_state(("MT19937", r["keys"].numpy().astype(np.uint32), r["pos"],
                         r["has_gauss"], r["cached_gaussian"]))
    if norm.enabled and "obs_rms" in blob:
        norm.rms.mean = blob["obs_rms"]["mean"].numpy().copy()
        norm.rms.var = blob["obs_rms"]["var"].numpy().copy()
        norm.rms.count = blob["obs_rms"]["count"]
