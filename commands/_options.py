"""Options shared by several commands: one decorator each, the same choices everywhere, and
the comma-list option types.

Nothing here imports physics, so ``kicklab --help`` and every command's ``--help`` stay fast.
"""

from __future__ import annotations

from collections.abc import Callable

import click

ROBOT_NAMES = ("naotoe", "nao")
TASK_NAMES = ("straight", "multidir")


def robot_option(default: str | None = "naotoe") -> Callable:
    """``--robot naotoe|nao`` (``default`` None: the kick's own robot)."""
    return click.option("--robot", type=click.Choice(ROBOT_NAMES), default=default,
                        show_default=default is not None,
                        help="Robot model" + ("" if default else " (default: the kick's)") + ".")


def task_option(default: str | None = None) -> Callable:
    """``--task straight|multidir`` (default: the kick's own task)."""
    return click.option("--task", type=click.Choice(TASK_NAMES), default=default,
                        help="Kick task (default: the kick's own).")


def multi_dir_option() -> Callable:
    """``--multi-dir``: the multi-directional task (direction and distance as inputs)."""
    return click.option("--multi-dir", is_flag=True,
                        help="the multi-directional task (direction and distance as inputs)")


def seed_option(default: int = 0, help_text: str = "Seed of the first episode.") -> Callable:
    """``--seed N`` (N >= 0)."""
    return click.option("--seed", type=click.IntRange(min=0), default=default,
                        show_default=True, help=help_text)


def workers_option(default: int = 2) -> Callable:
    """``--workers N``: processes that play episodes."""
    return click.option("--workers", type=click.IntRange(min=1), default=default,
                        show_default=True, help="Worker processes that play episodes.")


def trust_option() -> Callable:
    """``--trust``: allow kick files that need unpickling."""
    return click.option("--trust", is_flag=True,
                        help="Allow a kick file that needs unpickling (an SB3 .zip that does "
                             "not load as weights); only for files you trust.")


class Numbers(click.ParamType):
    """``A,B,C`` -> a tuple of numbers (ints with ``integer``)."""

    name = "A,B,..."

    def __init__(self, integer: bool = False) -> None:
        self.integer = integer

    def convert(self, value, param, ctx) -> tuple:
        """Parse comma-separated numbers; anything else is a usage error."""
        if isinstance(value, tuple):
            return value
        try:
            return tuple((int if self.integer else float)(v) for v in str(value).split(","))
        except ValueError:
            self.fail(f"{value!r} is not a comma-separated list of "
                      f"{'integers' if self.integer else 'numbers'}", param, ctx)


class Words(click.ParamType):
    """``a,b,c`` -> a tuple of words."""

    name = "A,B,..."

    def convert(self, value, param, ctx) -> tuple[str, ...]:
        """Split at commas."""
        return value if isinstance(value, tuple) else tuple(w for w in str(value).split(",") if w)
