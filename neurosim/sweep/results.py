"""A sweep's summary: ``results.json``, ``results.md`` and a figure per swept key.

Everything here is computed from the tasks' ``task.json`` files, in the tasks' fixed order, so the
numbers do not depend on where or in which order the tasks ran (timings are kept apart, under
``"timing"``).
"""
from __future__ import annotations

import json
import textwrap
import warnings
from pathlib import Path

import numpy as np

from neurosim.fileio import json_text, read_input, save_figure, write_text
from neurosim.sweep.rundir import TIMING


def numeric(metrics: dict) -> dict:
    """The metrics that are numbers and say what a run did (not how fast it went)."""
    return {k: float(v) for k, v in metrics.items()
            if isinstance(v, (int, float)) and not isinstance(v, bool) and k not in TIMING and k != "seed"}


def stats(values: list[float]) -> dict:
    a = np.asarray(values, float)
    return {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()), "max": float(a.max())}


def summarise(tasks: list, records: dict) -> dict:
    """``{"tasks": [...], "points": [...]}``: per task its metrics; per grid point and world the
    mean, std, min and max over seeds of each metric, and its value per seed."""
    rows, points = [], {}
    for t in tasks:
        rec = records.get(t.rel)
        status = "missing" if rec is None else ("ok" if rec["ok"] else "failed")
        row = {"rel": t.rel, "point": dict(t.point), "world": t.world, "seed": t.seed, "status": status}
        if status == "ok":
            row["metrics"] = numeric(rec["metrics"])
        elif status == "failed":
            row["error"] = rec.get("error")
        rows.append(row)
        points.setdefault((t.point, t.world), []).append(row)
    summary = []
    for (point, world), members in points.items():
        ok = [r for r in members if r["status"] == "ok"]
        names = [k for k in ok[0]["metrics"]] if ok else []
        entry = {"point": dict(point), "world": world, "seeds": [r["seed"] for r in ok],
                 "failed": [r["seed"] for r in members if r["status"] == "failed"],
                 "missing": [r["seed"] for r in members if r["status"] == "missing"], "metrics": {}}
        for k in names:
            vals = [(r["seed"], r["metrics"][k]) for r in ok if k in r["metrics"]]
            entry["metrics"][k] = {**stats([v for _, v in vals]), "per_seed": {str(s): v for s, v in vals}}
        summary.append(entry)
    return {"tasks": rows, "points": summary}


def ranked(points: list[dict], metric: str, descending: bool = False) -> list[dict]:
    """Grid points by their mean ``metric`` (those without it last)."""
    have = [p for p in points if metric in p["metrics"]]
    rest = [p for p in points if metric not in p["metrics"]]
    return sorted(have, key=lambda p: p["metrics"][metric]["mean"], reverse=descending) + rest


def markdown(data: dict, metric: str, descending: bool, columns: list[str]) -> str:
    keys = list(data["grid"])
    worlds = any(p["world"] for p in data["points"])
    head = [*keys, *(["world"] if worlds else []), *columns, "seeds", "failed"]
    lines = [f"# Sweep of `{Path(data['file']).name}`", "",
             f"{len(data['tasks'])} tasks; grid points ranked by the mean of `{metric}` "
             f"({'largest' if descending else 'smallest'} first); mean ± std over the seeds.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in ranked(data["points"], metric, descending):
        cells = [json.dumps(p["point"][k]) for k in keys] + ([Path(p["world"]).stem if p["world"] else "–"]
                                                              if worlds else [])
        for c in columns:
            m = p["metrics"].get(c)
            cells.append("–" if m is None else f"{m['mean']:.4g} ± {m['std']:.2g}")
        cells += [str(len(p["seeds"])), str(len(p["failed"]) + len(p["missing"]))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _short(text: str, limit: int = 20) -> str:
    """``text`` cut to ``limit`` characters for a figure (a long value would squeeze the plot away)."""
    return text if len(text) <= limit else text[:limit - 1] + "…"


def key_figure(data: dict, key: str, metric: str, path: Path) -> None:
    """``metric`` against the values of ``key`` (pooled over the other keys' values), error bars
    one standard deviation over the seeds, one line per world."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = data["grid"][key]
    numeric_x = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    xs = values if numeric_x else list(range(len(values)))
    fig, ax = plt.subplots(figsize=(6, 4))
    for world in dict.fromkeys(r["world"] for r in data["tasks"]):
        means, stds = [], []
        for v in values:
            vals = [r["metrics"][metric] for r in data["tasks"] if r["world"] == world and r["status"] == "ok"
                    and r["point"][key] == v and metric in r["metrics"]]
            means.append(np.mean(vals) if vals else np.nan)
            stds.append(np.std(vals) if vals else np.nan)
        ax.errorbar(xs, means, yerr=stds, marker="o", capsize=4, label=Path(world).stem if world else "default world")
    if not numeric_x:
        ax.set_xticks(xs, [_short(json.dumps(v) if not isinstance(v, str) else v) for v in values])
    ax.set_xlabel(_short(key, 60))
    ax.set_ylabel(_short(metric, 40))
    over = "seeds" if len(data["grid"]) == 1 else "seeds and the other keys' values"
    ax.set_title(textwrap.fill(f"{_short(metric, 40)} against {_short(key, 60)} (mean ± std over {over})", 80),
                 fontsize=9)
    ax.legend(fontsize=8)
    with warnings.catch_warnings():          # many values still crowd it: the figure is kept, unwarned
        warnings.simplefilter("ignore", UserWarning)
        fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)


def figure_path(out: Path, key: str) -> Path:
    """``fig_<key>.png`` (an included group's ``prefix/name`` as ``prefix_name``)."""
    return out / f"fig_{key.removeprefix('groups.').replace('/', '_')}.png"


def write(out: Path, data: dict, metric: str, descending: bool) -> list[Path]:
    """results.json, results.md and ``fig_<key>.png`` per swept key, atomically; the paths written.

    The figures of the results.json this replaces that are not written again (a resumed sweep
    with another ``--grid``, or a metric no run reports) are deleted: no figure is left that
    this summary does not describe."""
    names = list(dict.fromkeys(k for p in data["points"] for k in p["metrics"]))
    columns = [metric] + [k for k in ("e_t", "e_p", "places", "basin_fraction") if k in names and k != metric]
    before = _grid_keys(out / "results.json")
    write_text(out / "results.json", json_text(data))
    write_text(out / "results.md", markdown(data, metric, descending, columns))
    written = [out / "results.json", out / "results.md"]
    if metric in names:
        for key in data["grid"]:
            key_figure(data, key, metric, figure_path(out, key))
            written.append(figure_path(out, key))
    for key in before:
        if figure_path(out, key) not in written:
            figure_path(out, key).unlink(missing_ok=True)
    return written


def _grid_keys(path: Path) -> list[str]:
    """The swept keys of an earlier sweep's results.json (none when there is none or it cannot be read)."""
    from neurosim.rundir import loads
    try:
        grid = loads(read_input(path)).get("grid") if path.exists() else None
    except (OSError, ValueError, RecursionError, AttributeError):
        return []
    return [k for k in grid if isinstance(k, str)] if isinstance(grid, dict) else []


#: the commands that write a summary into an --out, as results.json's "command" names them
COMMANDS = ("sweep", "experiment teachers")


def owner(data: dict) -> str | None:
    """Which command wrote a results.json (older ones, without "command", by their keys)."""
    if data.get("command") in COMMANDS:
        return data["command"]
    if "points" in data and "grid" in data:
        return "sweep"
    if "strategies" in data and "runs" in data:
        return "experiment teachers"
    return None


def check_owner(out: Path, command: str) -> None:
    """Refuse an --out whose results.json another command wrote (or that is not a summary at all):
    writing this command's summary there would destroy that one."""
    from neurosim.errors import Loc, NetworkError
    from neurosim.rundir import loads

    path = Path(out) / "results.json"
    if not path.exists():
        return
    try:
        data = loads(read_input(path))
    except (OSError, ValueError, RecursionError):
        data = None
    found = owner(data) if isinstance(data, dict) else None
    if found != command:
        whose = f"`neurosim {found}`'s results" if found else "a file that is not a `neurosim " \
                f"{command}` summary"
        raise NetworkError(f"{path} holds {whose}; `neurosim {command}` would overwrite it: "
                           "choose another --out", Loc("--out"))
