"""Reading world files: YAML checked against a device's world schema, errors with file:line."""
from __future__ import annotations

from pathlib import Path

from neurosim.errors import Loc, NetworkError
from neurosim.params import Params, validate
from neurosim.yamlio import load_file


def resolve(base_dir: str | Path, file: str | Path) -> Path:
    """A world file named in a network file is relative to that file (or to robots/worlds/)."""
    p = Path(file)
    if not p.is_absolute():
        p = Path(base_dir) / p
    return p


def load_world(path: str | Path, schema: type[Params], expect_type: str) -> Params:
    """Load a world file and validate it against ``schema`` (whose ``type`` must be ``expect_type``)."""
    path = Path(path)
    data = load_file(path)
    if not isinstance(data, dict):
        raise NetworkError("a world file must be a mapping", Loc(str(path), 1, 1))
    wtype = data.get("type")
    if wtype != expect_type:
        raise NetworkError(f"this device reads '{expect_type}' worlds, the file says type: {wtype!r}",
                           data.where("type") if "type" in data else data.loc, key="type")
    return validate(schema, data, f"world file ({expect_type})", data.loc)
