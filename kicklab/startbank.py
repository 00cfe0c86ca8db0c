"""A bank of saved kick start states: the walk-in to the trigger, simulated once, used a few times.

Every reset of the kick scenario simulates about 60-160 cycles (beam, init,
stepping in place, trigger) before the 18 learning cycles; that walk-in is
most of an episode's cost.  The bank saves the state at the trigger
(``KickScenario.snapshot``) and restores it for up to ``uses`` resets, then
drops it, so the start states stay the paper's distribution (each one a full
seeded walk-in) with each drawn at most ``uses`` times.

Determinism: an entry is a pure function of its key (the walk-in's seed), so
the bank is a cache and never changes an episode: a key whose entry was used
up or evicted is simply walked in again.  Restoring is exact
(``tests/test_startbank.py``).
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from kicklab.scenario import KickScenario

#: Salt of the walk-in's random generator, so that it differs from the env's own.
_SALT = 0x6B69636B


class StartBank:
    """Saved trigger states of one scenario, keyed by walk-in seed; each used ``uses`` times."""

    def __init__(self, scenario: KickScenario, uses: int = 4, capacity: int = 8) -> None:
        if uses < 1 or capacity < 1:
            raise ValueError("uses and capacity must be >= 1")
        self.scenario = scenario
        self.uses = uses
        self.capacity = capacity
        self._entries: OrderedDict[int, list] = OrderedDict()  # key -> [snapshot, uses left]
        self.walk_ins = 0  #: walk-ins simulated (cache misses)
        self.restores = 0  #: resets served from a saved state

    def start(self, key: int, walk_in: Callable[[np.random.Generator], None]) -> None:
        """Put the scenario at the trigger state of walk-in ``key``.

        ``walk_in(rng)`` runs the scenario to its trigger (retrying as it must)
        drawing only from ``rng``.  With a hook on the scenario the walk-in is
        simulated (the hook sees it) and nothing is stored.
        """
        if self.scenario.hook is not None:
            walk_in(self._rng(key))
            return
        entry = self._entries.get(key)
        if entry is None:
            walk_in(self._rng(key))
            self.walk_ins += 1
            entry = [self.scenario.snapshot(), self.uses]
            self._store(key, entry)
        else:
            self.restores += 1
        entry[1] -= 1
        if entry[1] <= 0:
            del self._entries[key]
        self.scenario.restore(entry[0])  # also after a walk-in: every use starts the same way
        if entry[1] <= 0:
            self.scenario.world.discard(entry[0].world)

    def clear(self) -> None:
        """Drop every saved state."""
        for snap, _ in self._entries.values():
            self.scenario.world.discard(snap.world)
        self._entries.clear()

    def _store(self, key: int, entry: list) -> None:
        self._entries[key] = entry
        while len(self._entries) > self.capacity:
            _, (old, _) = self._entries.popitem(last=False)
            self.scenario.world.discard(old.world)

    @staticmethod
    def _rng(key: int) -> np.random.Generator:
        return np.random.default_rng([key, _SALT])


