"""Text for ``neurosim groups`` (every registered type with its parameters, ports and outputs) and
``neurosim check`` (a built network: groups in execution order, shapes, links, record, memory)."""
from __future__ import annotations

import inspect
import typing

from neurosim import registry
from neurosim.errors import Loc, NetworkError
from neurosim.params import describe
from neurosim.yamlio import closest


def _first_paragraph(cls) -> str:
    doc = inspect.getdoc(cls) or ""
    return doc.split("\n\n")[0].replace("\n", " ")


def _schema_rows(model, indent: str) -> list[str]:
    """Rows of a (nested) schema: a section's keys are listed under it."""
    from neurosim.params import _submodel

    rows = []
    for row, field in zip(describe(model), model.model_fields.values()):
        default = "required" if row["required"] else f"default {row['default']!r}"
        sub = _submodel(field.annotation)
        if sub is not None:
            origin = typing.get_origin(field.annotation)
            shape = {list: " (a list; each item:)", dict: " (a mapping: name -> entry)"}.get(origin, "")
            rows.append(f"{indent}{row['name']}: {row['doc']}{shape}")
            rows += _schema_rows(sub, indent + "  ")
        else:
            rng = f", {row['range']}" if row["range"] else ""
            rows.append(f"{indent}{row['name']} ({row['type']}, {default}{rng}): {row['doc']}")
    return rows


def describe_type(cls, full: bool = True) -> str:
    lines = [f"{cls.type_name}: {_first_paragraph(cls)}"]
    if not full:
        return lines[0]
    doc = inspect.getdoc(cls) or ""
    rest = doc.split("\n\n", 1)[1] if "\n\n" in doc else ""
    if rest:
        lines += ["", *("  " + ln for ln in rest.splitlines()), ""]
    lines.append("  parameters:")
    for row in describe(cls.Params):
        default = "required" if row["required"] else f"default {row['default']!r}"
        rng = f", {row['range']}" if row["range"] else ""
        lines.append(f"    {row['name']} ({row['type']}, {default}{rng}): {row['doc']}")
    if hasattr(cls, "fixed_params"):       # a group type: what a phase (or set_param) may change
        lines.append("  fixed once built (a phase cannot change them): "
                     + ", ".join(f"{k} ({why})" for k, why in cls.fixed_params().items()))
        if cls.inert_params:
            lines.append("  changing these has no effect: "
                         + "; ".join(f"{k} ({why})" for k, why in cls.inert_params.items()))
        lines.append("  every other parameter may change between ticks (a phase's set:) and takes effect "
                     "from the next tick")
    if getattr(cls, "ports", None):
        lines.append("  ports:")
        for name, port in cls.ports.items():
            flags = [port.role, "required" if port.required else "optional"]
            if port.multiple:
                flags.append("several links")
            if port.at == "learn":
                flags.append("read when learning")
            lines.append(f"    {name} ({', '.join(flags)}): {port.doc}")
    world = getattr(cls, "WorldSchema", None)
    if world is not None:
        lines.append("  world file:")
        lines += _schema_rows(world, "    ")
    if getattr(cls, "outputs", None):
        lines.append("  outputs: " + ", ".join(f"{o}{' (default)' if i == 0 else ''}"
                                              for i, o in enumerate(cls.outputs)))
    return "\n".join(lines)


def describe_run() -> str:
    """``neurosim groups run``: the ``run:`` section, from the declarations that check it."""
    from neurosim.runspec import RunParams

    doc = inspect.getdoc(RunParams) or ""
    head, _, rest = doc.partition("\n\n")
    lines = [f"run: {head.replace(chr(10), ' ')}"]
    if rest:
        lines += ["", *("  " + ln for ln in rest.splitlines()), ""]
    lines.append("  keys:")
    lines += _schema_rows(RunParams, "    ")
    return "\n".join(lines)


def describe_types(name: str | None = None) -> str:
    registry.load_builtins()
    if name == "run":
        return describe_run()
    if name:
        for table in (registry.GROUP_TYPES, registry.LINK_KINDS, registry.DEVICE_TYPES):
            if name in table:
                return describe_type(table[name])
        known = [*registry.GROUP_TYPES, *registry.LINK_KINDS, *registry.DEVICE_TYPES, "run"]
        raise NetworkError(f"no group type, link kind or device named {name!r}{closest(name, known)}"
                           " (`neurosim groups` lists them; `neurosim groups run` describes the run: section)",
                           Loc("command line"))
    out = ["group types:"]
    out += [describe_type(registry.GROUP_TYPES[n]) + "\n" for n in sorted(registry.GROUP_TYPES)
            if not registry.GROUP_TYPES[n].__module__.startswith("neurosim.testing")]
    out.append("link kinds:")
    out += [describe_type(registry.LINK_KINDS[n]) + "\n" for n in sorted(registry.LINK_KINDS)]
    out.append("devices:")
    out += [describe_type(registry.DEVICE_TYPES[n]) + "\n" for n in sorted(registry.DEVICE_TYPES)]
    out.append("the run: section and record.npz: `neurosim groups run`")
    return "\n".join(out)


def describe_network(spec, eng) -> str:
    """What ``neurosim check`` prints of a built network ``eng`` of ``spec``."""
    from neurosim.limits import human, memory_limit

    lines = [f"network {spec.name!r}: {len(spec.groups)} groups, {len(spec.links)} links, "
             f"{len(spec.devices)} devices, dt = {spec.dt}, seed = {spec.seed}"]
    if eng.devices:
        lines.append("devices:")
        lines += [f"  {name}: {dev.type_name}" for name, dev in eng.devices.items()]
    lines.append("groups (in execution order):")
    for name in eng.order:
        g = eng.groups[name]
        outs = ", ".join(f"{o} {g.shapes[o]}" for o in g.outputs)
        every = f" every {g.p.every} (phase {g.p.phase})" if g.p.every != 1 else ""
        lines.append(f"  {name}: {g.type_name}{every} -> {outs}")
    lines.append("links:")
    for ls, link in zip(spec.links, eng.links):
        extra = [word for word, on in (("learnable", ls.params.learn), (f"delay {ls.params.delay}", ls.params.delay))
                 if on]
        w = f" W{tuple(link.W.shape)}" if link.W is not None else ""
        lines.append(f"  {ls.src}.{ls.output} -> {ls.dst}.{ls.port} [{ls.params.kind}{w}]"
                     + (f" ({', '.join(extra)})" if extra else ""))
    if spec.record:
        lines.append("record.npz (each (T, B, *shape); `neurosim groups run`): "
                     + ", ".join(f"{g}.{o} {eng.groups[g].shapes[o]}" for g, o, _ in spec.record))
    lines.append("order: " + " -> ".join(eng.order))
    lines.append(f"memory: {human(eng.memory())} (limit {human(memory_limit())}, --max-memory)")
    return "\n".join(lines)
