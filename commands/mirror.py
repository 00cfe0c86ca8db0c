"""``kicklab mirror``: a left-leg kick from a right-leg kick (or back), paper section IV-F."""

from __future__ import annotations

import shlex
from pathlib import Path

import click

from kicklab.commands._options import trust_option
from kicklab.errors import KicklabError
from kicklab.outputs import check_writable


@click.command("mirror")
@click.argument("kick_ref", metavar="KICK")
@click.option("-o", "--out", required=True, type=click.Path(path_type=Path),
              help="The mirrored kick file: .toml for a keyframe kick, .kick for a trained one.")
@click.option("--name", help="The mirrored kick's name (default: OUT's file name without "
                             "its suffix).")
@click.option("--force", is_flag=True, help="Overwrite OUT if it exists.")
@trust_option()
def command(kick_ref: str, out: Path, name: str | None, force: bool, trust: bool) -> None:
    """Write the mirror image of KICK (a bundled name or a kick file) to OUT: it kicks with
    the other leg, in the mirrored world (evaluate and render it as any kick).

    A keyframe kick becomes a keyframe TOML with the mirrored joints; a trained kick a .kick
    that carries its source and plays it mirrored.  Mirroring a mirrored kick gives the
    original back."""
    if out.exists() and not force:
        raise KicklabError(f"output {str(out)!r} exists; pass --force to overwrite it")
    check_writable(out)
    from kicklab.kicks.mirrored import write_mirror

    words = ["kicklab", "mirror", kick_ref, "-o", str(out)] + (["--name", name] if name else [])
    source = write_mirror(kick_ref, out, name, shlex.join(words), trust)
    click.echo(f"wrote {out}: the mirror image of {source.name}")
