"""``every: <group>``: a group that runs on the ticks of another (docs/written-once.md).

The engine keeps a :class:`Followers` table: who follows whom. Each group's ``every`` and
``phase`` are then plain numbers, those of the group it follows (through any chain of
followers), recomputed whenever a period changes between ticks.
"""
from __future__ import annotations

from neurosim.errors import NetworkError
from neurosim.yamlio import closest


class Followers:
    """``name -> the group it follows``, built from the groups' ``every`` values that are names.

    Parameters
    ----------
    groups : dict
        ``name -> Group`` (their ``p.every`` may name another group; the loader checked the names
        and that following them ends at a number).
    """

    def __init__(self, groups: dict):
        self.groups = groups
        self.leader = {n: g.p.every for n, g in groups.items() if isinstance(g.p.every, str)}

    def resolve(self) -> list[str]:
        """Give every follower the current ``every`` and ``phase`` of the group it follows;
        returns the names of the followers whose period changed."""
        changed = []

        def resolve(name):
            g = self.groups[name]
            if name in self.leader:
                every, phase = resolve(self.leader[name])
                if (g.p.every, g.p.phase) != (every, phase):
                    g.p = g.p.model_copy(update={"every": every, "phase": phase})
                    changed.append(name)
            return g.p.every, g.p.phase
        for name in self.groups:
            resolve(name)
        return changed

    def check(self, group: str, ref: str, at) -> None:
        """Raise NetworkError at ``at`` unless ``group`` may follow ``ref`` (it exists, no loop)."""
        if ref not in self.groups:
            raise NetworkError(f"every: no group named {ref!r}{closest(ref, self.groups)}", at, key="every")
        chain = [group, ref]
        while chain[-1] in self.leader and chain[-1] != group:
            chain.append(self.leader[chain[-1]])
        if chain[-1] == group:
            raise NetworkError("every: groups follow each other's ticks in a loop: " + " -> ".join(chain),
                               at, key="every")

    def set(self, group: str, every) -> list[str]:
        """``group`` now has ``every`` (a name: it follows that group; a number: its own period);
        returns the groups whose period changed with it (see :meth:`resolve`)."""
        if isinstance(every, str):
            self.leader[group] = every
        else:
            self.leader.pop(group, None)
        return self.resolve()
