"""The teachers experiment (paper Fig. 4; ``neurosim experiment teachers``).

For each teaching strategy and each seed: train and test the network (its own ``run:`` phases,
with ``groups.<teacher>.strategy`` set), then analyse the basins of what was learned. Runs go to
``OUT/<strategy>/seed_<k>/``; the summary to ``results.json``, ``results.md`` (beside the paper's
figures) and ``fig4.png``. Runs are spread over processes; a failing run is reported and the
others are kept.
"""
from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm import tqdm

from neurosim.errors import Loc, NetworkError
from neurosim.fileio import check_output, save_figure, write_text

PAPER = {"prescriptive": (45.0, 40.0), "proscriptive": (10.7, 12.4), "human_model": (6.5, 6.9)}
KEYS = ("e_t", "e_p", "places", "n_attractors", "n_parasitic", "basin_fraction", "max_deviation",
        "teacher_active_fraction")


def one_run(file: str, sets: list[str], strategy: str, seed: int, laps, out: str, teacher: str,
            basin_grid: int, basin_headings: int, basin_steps: int, force: bool = False) -> dict:
    """Train and test one (strategy, seed), then its basin analysis; never raises."""
    from neurosim.analysis.basin import basin_analysis, write_basin
    from neurosim.loader import load_network
    from neurosim.run import Run

    try:
        spec = load_network(file, [*sets, f"groups.{teacher}.strategy={strategy}"])
        m = Run(spec, out=out, laps=laps, quiet=True, seed=seed, force=force).execute()
        basin = basin_analysis(spec, Path(out) / "weights.npz", grid=basin_grid, headings=basin_headings,
                               steps=basin_steps)
        write_basin(basin, Path(out), *basin["_world"])
        m.update({k: basin[k] for k in ("basin_fraction", "n_attractors", "n_parasitic")})
        m["basin_counts"] = basin["counts"]
        return {"strategy": strategy, "seed": seed, "ok": True, "metrics": m, "out": out}
    except BaseException as exc:  # noqa: BLE001 - a failing seed is reported, the others are kept
        return {"strategy": strategy, "seed": seed, "ok": False, "out": out,
                "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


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
    def f(e, k, fmt=".1f"):
        v = e[k]
        return "–" if v["mean"] is None else f"{v['mean']:{fmt}} ± {v['std']:{fmt}}"

    lines = ["# Teachers experiment (paper Fig. 4)", "",
             f"World: `{world}`; {seeds} seeds; training laps: {laps if laps is not None else 'as in the network file'}.",
             "Means ± standard deviations over the seeds; e_t and e_p in world units (the paper's pixels), "
             "measured on the autonomous laps.", "",
             "| strategy | e_t | e_p | paper e_t / e_p | places | attractors | parasitic | basin fraction | failed |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s, e in summary.items():
        paper = e.get("paper")
        p = f"{paper['e_t']} / {paper['e_p']}" if paper else "–"
        lines.append(f"| {s} | {f(e, 'e_t', '.3g')} | {f(e, 'e_p', '.3g')} | {p} | {f(e, 'places', '.0f')} | "
                     f"{f(e, 'n_attractors')} | {f(e, 'n_parasitic')} | {f(e, 'basin_fraction', '.2f')} | "
                     f"{len(e['failed'])} |")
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


def teachers_command(args) -> int:
    out = check_output(args.out, "--out", directory=True)
    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    used = [p for s in strategies for k in range(args.seeds) if (p := out / s / f"seed_{k}").is_dir() and any(p.iterdir())]
    if used and not args.force:
        raise NetworkError(f"{out} already holds runs ({', '.join(str(p.relative_to(out)) for p in used[:3])}"
                           f"{' ...' if len(used) > 3 else ''}); give another --out, or --force to replace them",
                           Loc("--out"))
    out.mkdir(parents=True, exist_ok=True)
    file = str(Path(args.file).resolve())
    sets = list(args.sets)
    from neurosim.loader import load_network

    probe = load_network(file, sets)                     # fail early, with the file's line, on a bad file
    teacher = next((n for n, g in probe.groups.items() if g.cls.type_name == "teacher"), None)
    if teacher is None:
        raise NetworkError("the teachers experiment needs a group of type 'teacher'", Loc(file))
    if args.world:
        dev = probe.run.device or next(iter(probe.devices))
        sets.append(f"devices.{dev}.file={json.dumps(str(Path(args.world).resolve()))}")
        load_network(file, sets)
    b = probe.run.basin.given(args.basin_grid, args.basin_headings, args.basin_steps)
    jobs = args.jobs or os.cpu_count() or 1
    tasks = [(s, k) for s in strategies for k in range(args.seeds)]
    t0 = time.perf_counter()
    results = []
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        futures = [pool.submit(one_run, file, sets, s, probe.seed + k, args.laps, str(out / s / f"seed_{k}"),
                               teacher, b.grid, b.headings, b.steps, args.force)
                   for s, k in tasks]
        with tqdm(total=len(futures), disable=args.quiet, unit="run", desc="teachers") as bar:
            for fut in as_completed(futures):
                r = fut.result()
                results.append(r)
                if not r["ok"]:
                    tqdm.write(f"{r['strategy']} seed {r['seed']} failed: {r['error']}")
                bar.update(1)
    wall = time.perf_counter() - t0
    summary = summarise(results, strategies)
    world = args.world or "the network's default world"
    data = {"file": file, "world": world, "seeds": args.seeds, "laps": args.laps, "wall_s": round(wall, 2),
            "jobs": jobs, "strategies": summary,
            "runs": [{k: v for k, v in r.items() if k != "traceback"} for r in results]}
    write_text(out / "results.json", json.dumps(data, indent=2, default=float))
    md = markdown(summary, world, args.seeds, args.laps) + f"\nWall time: {wall:.1f} s on {jobs} processes.\n"
    write_text(out / "results.md", md)
    figure(results, strategies, out / "fig4.png")
    print(md)
    print(f"wrote {out / 'results.json'}, {out / 'results.md'} and {out / 'fig4.png'}")
    failed = sum(1 for r in results if not r["ok"])
    if failed:
        print(f"{failed} of {len(results)} runs failed; see results.json")
    return 1 if failed == len(results) else 0
