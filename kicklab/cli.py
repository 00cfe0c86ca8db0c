"""The ``kicklab`` command group: one subcommand per module of ``kicklab.commands``.

A module ``kicklab/commands/<name>.py`` that defines ``command`` (a
``click.Command``) is the subcommand ``<name>`` (underscores become dashes).
Modules are imported only when their command runs or help lists them, so a
heavy import in one command does not slow the others.

Every ``KicklabError`` and every click usage error ends the program with one
red line ``error: <message>`` on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterator
from contextlib import contextmanager

import click
from rich.console import Console
from rich.markup import escape

import kicklab
import kicklab.commands
from kicklab.errors import KicklabError

USER_ERROR_EXIT = 2


class OneLineError(click.ClickException):
    """A user error that click reports as one red line and exit code 2."""

    exit_code = USER_ERROR_EXIT

    def show(self, file=None) -> None:
        """Print ``error: <message>`` on stderr (ignores ``file``, like rich's stderr)."""
        message = " ".join(str(self.message).split())
        Console(stderr=True, highlight=False, soft_wrap=True, emoji=False).print(
            f"[bold red]error:[/] {escape(message)}")


def _usage_message(e: click.UsageError) -> str:
    hint = f" (see '{e.ctx.command_path} --help')" if e.ctx is not None else ""
    return e.format_message() + hint


@contextmanager
def one_line_errors() -> Iterator[None]:
    """Turn ``KicklabError`` and click usage errors into ``OneLineError``."""
    try:
        yield
    except KicklabError as e:
        raise OneLineError(str(e)) from None
    except click.exceptions.NoArgsIsHelpError:
        raise
    except click.UsageError as e:
        raise OneLineError(_usage_message(e)) from None


class KicklabGroup(click.Group):
    """A group whose commands are the modules of ``kicklab.commands``, loaded lazily."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        """Names of all command modules, sorted."""
        mods = pkgutil.iter_modules(kicklab.commands.__path__)
        return sorted(m.name.replace("_", "-") for m in mods if not m.name.startswith("_"))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        """Import ``kicklab.commands.<name>`` and return its ``command``."""
        if name not in self.list_commands(ctx):
            return None
        module = importlib.import_module(f"kicklab.commands.{name.replace('-', '_')}")
        command = getattr(module, "command", None)
        if not isinstance(command, click.Command):
            raise RuntimeError(f"{module.__name__} defines no click command named 'command'")
        return command

    def make_context(self, info_name, args, parent=None, **extra) -> click.Context:
        """Parse the group's own options; errors become one line."""
        with one_line_errors():
            return super().make_context(info_name, args, parent=parent, **extra)

    def invoke(self, ctx: click.Context):
        """Parse and run the subcommand; errors become one line."""
        with one_line_errors():
            return super().invoke(ctx)


@click.group(cls=KicklabGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(kicklab.__version__, "--version", prog_name="kicklab")
def cli() -> None:
    """Learn, measure and compare kicks of a simulated NAO with toes (PyBullet)."""


def main() -> None:
    """Entry point of the ``kicklab`` script."""
    cli.main(prog_name="kicklab")


if __name__ == "__main__":
    main()
