"""The command line a written file records (``made_by``): the options as given."""

from __future__ import annotations

import shlex

import click


def _words(param: click.Parameter, value) -> list[str]:
    several = getattr(param, "multiple", False) or getattr(param, "nargs", 1) != 1
    if isinstance(value, (tuple, list)) and not several:
        value = ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    values = value if isinstance(value, (tuple, list)) else (value,)
    if isinstance(param, click.Argument):
        return [str(v) for v in values]
    if getattr(param, "is_flag", False):
        return [param.opts[0]] if value else []
    return [w for v in values for w in (param.opts[0], str(v))]


def command_line() -> str:
    """``kicklab <command> ...`` with the arguments and the options given on the command
    line (in canonical form), for the ``made_by`` of a written file."""
    ctx = click.get_current_context()
    words: list[str] = []
    for param in ctx.command.params:
        if ctx.get_parameter_source(param.name) == click.core.ParameterSource.COMMANDLINE:
            words += _words(param, ctx.params[param.name])
    path = ["kicklab", *ctx.command_path.split()[1:]]  # the program's name, however invoked
    return " ".join(path + ([shlex.join(words)] if words else []))
