"""An engine's learned state: link weights and group state, as plain arrays (``weights.npz``).

Mixed into :class:`neurosim.engine.Engine`: ``state_dict()`` gathers ``link:<name>`` weights and
``group:<name>:<key>`` arrays, ``load_state_dict()`` checks names and shapes before it changes
anything, ``save()``/``load()`` write and read a weights file with what it was trained on
(:mod:`neurosim.weights`), atomically and without pickle.
"""
from __future__ import annotations

import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from neurosim import weights as weights_file
from neurosim.errors import Loc, NetworkError
from neurosim.fileio import save_npz


class State:
    """The state half of the engine (it reads ``self.links``, ``self.groups`` and calls ``self.reset``)."""

    def structure(self) -> dict[str, tuple]:
        """Names and shapes of everything in the state, to check a weights file against."""
        return {k: v.shape for k, v in self.state_dict().items()}

    def state_dict(self) -> dict[str, np.ndarray]:
        """Link weights (``link:<name>``) and group state (``group:<name>:<key>``)."""
        state = {}
        for link in self.links:
            if link.W is not None:
                state[f"link:{link.name}"] = np.asarray(link.W)
        for name, g in self.groups.items():
            for k, v in self._group_state(name, g).items():
                state[f"group:{name}:{k}"] = v
        return state

    def _group_state(self, name: str, g) -> dict[str, np.ndarray]:
        """Group ``name``'s ``state_dict()``, checked: non-empty string keys without ':' (a key is
        ``group:<name>:<key>`` in weights.npz) giving arrays of real numbers (what a weights file
        holds and reads back); a NetworkError at the group's line, a bug of its type, otherwise."""
        from neurosim.engine import named

        def bug(what: str) -> NetworkError:
            return NetworkError(f"{named(name, g)}: state_dict() gave {what}: a bug of the group type",
                                self.spec.groups[name].loc, key=name)
        state = g.state_dict()
        if not isinstance(state, Mapping):
            raise bug(f"{type(state).__name__}, not a dict key -> array")
        out = {}
        for k, v in state.items():
            if not isinstance(k, str) or not k or ":" in k:
                raise bug(f"the key {k!r}: keys are non-empty strings without ':'")
            try:
                out[k] = np.asarray(v)
            except (TypeError, ValueError):
                out[k] = np.asarray(None)
            if out[k].dtype.kind not in "biuf":
                raise bug(f"{k!r} as {type(v).__name__} of dtype {out[k].dtype}, not an array of real numbers "
                          "(a weights file could not be read back)")
        return out

    def load_state_dict(self, state: dict[str, np.ndarray], source: str = "<state>") -> None:
        mine = self.state_dict()
        missing = sorted(set(mine) - set(state))
        extra = sorted(k for k in set(state) - set(mine) if not k.startswith("meta:"))
        if missing or extra:
            detail = []
            if missing:
                detail.append("missing " + ", ".join(missing[:5]) + (" ..." if len(missing) > 5 else ""))
            if extra:
                detail.append("not in this network: " + ", ".join(extra[:5]) + (" ..." if len(extra) > 5 else ""))
            raise NetworkError(f"weights do not fit this network ({'; '.join(detail)})", Loc(source))
        for k, v in mine.items():
            if state[k].shape != v.shape:
                raise NetworkError(f"weights do not fit this network: {k} has shape {state[k].shape}, "
                                   f"expected {v.shape}", Loc(source), key=k)
        for link in self.links:
            if link.W is not None:
                link.W = np.array(state[f"link:{link.name}"], dtype=link.W.dtype)
        for name, g in self.groups.items():
            # its own keys (a prefix would also take those of a group named 'name:...')
            sub = {k: state[f"group:{name}:{k}"] for k in self._group_state(name, g)}
            if sub:
                try:
                    g.load_state_dict(sub)
                except (ValueError, KeyError) as exc:
                    raise NetworkError(f"weights do not fit group {name!r}: {exc}", Loc(source)) from None

    def save(self, path: str | Path) -> Path:
        """Write :meth:`state_dict` and what it was trained on (neurosim/weights.py) to ``path``, atomically."""
        return save_npz(path, {**self.state_dict(), **weights_file.provenance(self)})

    def load(self, path: str | Path) -> None:
        """Start from a weights file; a warning when it was trained on another network file or world."""
        state = weights_file.read(path)
        self.load_state_dict(state, str(path))
        for msg in weights_file.mismatches(state, self):
            print(f"warning: {path}: {msg}", file=sys.stderr)
        self.reset()

