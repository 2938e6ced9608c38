"""The teachers experiment (paper Fig. 4; ``neurosim experiment teachers``).

For each teaching strategy and each seed: train and test the network (its own ``run:`` phases,
with ``groups.<teacher>.strategy`` set), then analyse the basins of what was learned. Runs go to
``OUT/<strategy>/seed_<k>/``; the summary to ``results.json``, ``results.md`` (beside the paper's
figures) and ``fig4.png``. It is a sweep (:mod:`neurosim.sweep`) over the strategies and the seeds:
the runs go to local Dask worker processes or to a cluster (``--scheduler``), a rerun skips the
complete ones, and a failing run is reported while the others are kept.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import check_output, json_text, save_figure, write_text

PAPER = {"prescriptive": (45.0, 40.0), "proscriptive": (10.7, 12.4), "human_model": (6.5, 6.9)}
KEYS = ("e_t", "e_p", "places", "n_attractors", "n_parasitic", "basin_fraction", "max_deviation",
        "teacher_active_fraction", "left_arena", "outside_ticks", "unsettled")


def summarise(results: list[dict], strategies: list[str]) -> dict:
    summary = {}
    for s in strategies:
        rows = sorted((r for r in results if r["strategy"] == s and r["ok"]), key=lambda r: r["seed"])
        entry = {"seeds": [r["seed"] for r in rows],
                 "failed": [{"seed": r["seed"], "error": r["error"]} for r in results
                            if r["strategy"] == s and not r["ok"]]}
        for k in KEYS:
            vals = [r["metrics"].get(k) for r in rows]
            vals = [float(v) for v in vals if v is not None]
            entry[k] = {"mean": float(np.mean(vals)) if vals else None,
                        "std": float(np.std(vals)) if vals else None, "values": vals}
        if s in PAPER:
            entry["paper"] = {"e_t": PAPER[s][0], "e_p": PAPER[s][1]}
        summary[s] = entry
    return summary


def markdown(summary: dict, world: str, seeds: int, laps) -> str:
    def left(e):                     # runs whose robot was outside the arena on some tick, of the runs
        v = e["left_arena"]["values"]
        return f"{int(sum(v))} of {len(v)}" if v else "–"

    def f(e, k, fmt=".1f"):
        v = e[k]
        return "–" if v["mean"] is None else f"{v['mean']:{fmt}} ± {v['std']:{fmt}}"

    lines = ["# Teachers experiment (paper Fig. 4)", "",
             f"World: `{world}`; {seeds} seed{'s' if seeds != 1 else ''}; training laps: {laps if laps is not None else 'as in the network file'}.",
             "Means ± standard deviations over the seeds; e_t and e_p in world units (the paper's pixels), "
             "measured on the autonomous laps.", "",
             "| strategy | e_t | e_p | paper e_t / e_p | places | attractors | parasitic | basin fraction | left | failed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s, e in summary.items():
        paper = e.get("paper")
        p = f"{paper['e_t']} / {paper['e_p']}" if paper else "–"
        lines.append(f"| {s} | {f(e, 'e_t', '.3g')} | {f(e, 'e_p', '.3g')} | {p} | {f(e, 'places', '.0f')} | "
                     f"{f(e, 'n_attractors')} | {f(e, 'n_parasitic')} | {f(e, 'basin_fraction', '.2f')} | "
                     f"{left(e)} | {len(e['failed'])} |")
    return "\n".join(lines) + "\n"


def figure(results: list[dict], strategies: list[str], path: Path) -> None:
    """One row per strategy (its lowest seed): training laps, autonomous laps, attractors and basins."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.image import imread

    fig, axes = plt.subplots(len(strategies), 3, figsize=(12, 4 * len(strategies)), squeeze=False)
    for row, s in zip(axes, strategies):
        ok = sorted((r for r in results if r["strategy"] == s and r["ok"]), key=lambda r: r["seed"])
        for ax in row:
            ax.axis("off")
        if not ok:
            row[0].set_title(f"{s}: no successful run")
            continue
        out = Path(ok[0]["out"])
        rec = np.load(out / "record.npz", allow_pickle=False)
        meta = json.loads((out / "metrics.json").read_text())
        poses = rec["pose"][:, 0] if "pose" in rec.files else None    # (T, B, 3): the one robot
        route = json.loads((out / "basin.json").read_text())
        ticks = [ph["ticks"] for ph in meta["phases"]]
        bounds = np.cumsum([0, *ticks])
        for ax, want, title in ((row[0], True, "training laps"), (row[1], False, "autonomous laps")):
            ax.axis("on")
            if poses is not None:
                for ph, a, b in zip(meta["phases"], bounds[:-1], bounds[1:]):
                    if ph["learning"] == want or (not want and ph["evaluate"]):
                        ax.plot(poses[a:b, 0], poses[a:b, 1], lw=0.8, color="#1f5fbf" if want else "#d1401f")
            ax.set_aspect("equal")
            m = ok[0]["metrics"]
            extra = f" e_t={m.get('e_t', float('nan')):.1f} e_p={m.get('e_p', float('nan')):.1f}" if not want else \
                f" {m.get('places', 0):.0f} places"
            ax.set_title(f"{s} (seed {ok[0]['seed']}): {title}{extra}", fontsize=9)
        traj_png = out / "trajectory.png"
        basin_png = out / "basin.png"
        if basin_png.exists():
            row[2].imshow(imread(basin_png))
            row[2].set_title(f"attractors and basins ({route['n_attractors']} attractors)", fontsize=9)
        elif traj_png.exists():
            row[2].imshow(imread(traj_png))
    # draw the route on the trajectory panels from the first successful run's basin figure world
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def teachers_command(*, file, out, world=None, sets=(), seeds=10, laps=None,
                     strategies="prescriptive,proscriptive,human_model", basin_grid=None, basin_headings=None,
                     basin_steps=None, basin_extend=None, jobs=None, scheduler=None, quiet=False) -> int:
    """``neurosim experiment teachers``: each strategy x seed trained, tested and its basin analysed."""
    from neurosim.loader import load_network
    from neurosim.sweep import expand, run_tasks
    from neurosim.sweep.rundir import read_record

    out = check_output(out, "--out", directory=True)
    strategies = [s.strip() for s in strategies.split(",") if s.strip()]
    probe = load_network(file, sets)           # fail early, with the file's line, on a bad file
    teacher = next((n for n, g in probe.groups.items() if g.cls.type_name == "teacher"), None)
    if teacher is None:
        raise NetworkError("the teachers experiment needs a group of type 'teacher'", Loc(file))
    b = probe.run.basin.given(basin_grid, basin_headings, basin_steps, basin_extend)
    # the experiment is a sweep over the teacher's strategy and the seeds, each run then analysed
    try:
        tasks = expand(file, [(f"groups.{teacher}.strategy", strategies)], seeds,
                       [world] if world else [], sets, laps, basin=(b.grid, b.headings, b.steps, b.extend),
                       name=lambda point, world, seed: f"{point[0][1]}/seed_{seed - probe.seed}")
    except NetworkError as exc:          # the sweep's options, named as this command's
        option = {"--worlds": "--world"}.get(exc.loc.file, "--strategies" if exc.loc.file.startswith("--grid")
                                             else None)
        if option is None:
            raise
        raise NetworkError(exc.message, Loc(option), key=exc.key) from None
    from neurosim.sweep.results import check_owner
    check_owner(out, "experiment teachers")                # before anything is written
    report = run_tasks(tasks, out, scheduler=scheduler, workers=jobs, quiet=quiet, desc="teachers")
    results = []
    for t in tasks:
        rec = read_record(out / t.rel) or {"ok": False, "error": "not run", "metrics": None}
        results.append({"strategy": t.point[0][1], "seed": t.seed, "ok": rec["ok"], "metrics": rec["metrics"],
                        "out": str(out / t.rel), "error": rec.get("error")})
    summary = summarise(results, strategies)
    world = world or "the network's default world"
    data = {"command": "experiment teachers", "file": tasks[0].file, "world": world, "seeds": seeds, "laps": laps,
            "wall_s": report["wall_s"], "where": report["where"], "ran": report["ran"],
            "strategies": summary, "runs": results}
    write_text(out / "results.json", json_text(data))
    md = markdown(summary, world, seeds, laps) + \
        f"\nWall time: {report['wall_s']:.1f} s for {len(report['ran'])} runs on {report['where'] or 'no worker'}.\n"
    write_text(out / "results.md", md)
    figure(results, strategies, out / "fig4.png")
    print(md)
    print(f"wrote {out / 'results.json'}, {out / 'results.md'} and {out / 'fig4.png'}")
    failed = sum(1 for r in results if not r["ok"])
    if failed:
        print(f"{failed} of {len(results)} runs failed; see results.json")
    return 1 if failed == len(results) else 0
