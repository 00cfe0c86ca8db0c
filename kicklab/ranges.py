"""Number ranges typed on the command line: ``A:B:STEP`` (light: no physics imported)."""

from __future__ import annotations

import math

from kicklab.errors import KicklabError

#: the most values a range may hold (a typo such as 3:10:0.001 is an error, not a day's run)
MAX_RANGE_VALUES = 1000


def parse_range(text: str, what: str = "range") -> tuple[float, ...]:
    """``A:B:STEP`` -> (A, A + STEP, ..., B), B included when the steps reach it; a single
    number is one value.  STEP must be positive and A <= B, else a ``KicklabError``."""
    parts = str(text).split(":")
    try:
        numbers = [float(p) for p in parts]
    except ValueError:
        numbers = []
    if len(numbers) not in (1, 3) or not all(math.isfinite(v) for v in numbers):
        raise KicklabError(f"{what} {text!r}: give A:B:STEP (numbers, e.g. -30:30:10) or "
                           "one number")
    if len(numbers) == 1:
        return (numbers[0],)
    start, stop, step = numbers
    if step <= 0:
        raise KicklabError(f"{what} {text!r}: STEP must be positive, got {step:g}")
    if start > stop:
        raise KicklabError(f"{what} {text!r}: A must not exceed B ({start:g} > {stop:g})")
    n = int(math.floor((stop - start) / step + 1e-9)) + 1
    if n > MAX_RANGE_VALUES:
        raise KicklabError(f"{what} {text!r}: {n} values, more than {MAX_RANGE_VALUES}")
    return tuple(round(start + k * step, 9) for k in range(n))
