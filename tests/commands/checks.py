"""Assertions shared by the command tests."""

from __future__ import annotations


def assert_one_line_error(result, *needles: str) -> None:
    """The command failed with exit 2 and one ``error:`` line holding every needle."""
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]
