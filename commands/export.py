"""``kicklab export``: write a trained kick as a stable-baselines3 PPO ``.zip``."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console

from kicklab.commands._options import trust_option
from kicklab.errors import KicklabError
from kicklab.outputs import check_writable


def _kick_file(ref: str) -> Path:
    """The trained kick file of a bundled name or a path."""
    from kicklab.kicks import bundled_kicks

    bundled = bundled_kicks()
    path = bundled.get(ref) or Path(ref)
    if ref not in bundled and not path.is_file():
        raise KicklabError(f"unknown kick {ref!r}: not a file; bundled kicks: "
                           f"{', '.join(bundled)}")
    if path.suffix not in (".kick", ".zip"):
        raise KicklabError(f"kick {ref!r} is not a trained kick (.kick or .zip): only a "
                           "network exports as an SB3 model")
    return path


@click.command("export")
@click.argument("kick")
@click.argument("out", type=click.Path(path_type=Path))
@click.option("--force", is_flag=True, help="Replace OUT if it exists.")
@trust_option()
def command(kick: str, out: Path, force: bool, trust: bool) -> None:
    """Write KICK (a bundled trained kick or a .kick file) as OUT, a stable-baselines3 PPO
    .zip: stable_baselines3.PPO.load reads it, and kicklab reads it back (without
    unpickling) as the same kick.  kicklab.json inside says what SB3 alone does not play
    (normaliser, a residual kick's base)."""
    check_writable(out, ".zip")
    if out.exists() and not force:
        raise KicklabError(f"output {str(out)!r} exists; pass --force to replace it")
    source = _kick_file(kick)
    from kicklab.sb3zip import write_sb3_zip

    meta = write_sb3_zip(source, out, trust=trust)
    Console().print(f"wrote {out}: kick {meta['name']!r} ({meta['robot']}, {meta['task']}, "
                    f"net {meta['net_arch']}) as a stable-baselines3 PPO model")
