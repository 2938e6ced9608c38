"""Figures of a run: the top view of trajectories (``trajectory.png``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from neurosim.fileio import save_figure


def place_centres(poses: np.ndarray, winners: np.ndarray) -> np.ndarray:
    """Mean position of the robot while each place was the winner: ``(n_places, 2)`` (NaN rows if never)."""
    winners = np.asarray(winners)
    n = int(winners.max()) + 1 if len(winners) and winners.max() >= 0 else 0
    centres = np.full((n, 2), np.nan)
    for j in range(n):
        sel = winners == j
        if sel.any():
            centres[j] = poses[sel, :2].mean(axis=0)
    return centres


def draw_world(ax, summary: dict, route) -> None:
    """Arena or room outline, landmarks or objects, and the reference route."""
    from matplotlib.patches import Circle, Rectangle

    size = summary.get("size")
    if size is not None and not summary.get("outdoor", False):
        ax.add_patch(Rectangle((0, 0), size[0], size[1], fill=False, ec="#888", lw=1))
    lms = summary.get("landmarks")
    if lms is not None and len(lms):
        lms = np.asarray(lms, float)
        ax.plot(lms[:, 0], lms[:, 1], "k^", ms=6, label="landmarks")
    for obj in summary.get("objects", []) or []:
        x, y = obj["position"][:2]
        sx, sy = obj["size"][:2]
        if obj.get("shape") == "cylinder":
            ax.add_patch(Circle((x, y), sx, fc="#c9b79c", ec="#7a6a50"))
        else:
            ax.add_patch(Rectangle((x - sx / 2, y - sy / 2), sx, sy, fc="#c9b79c", ec="#7a6a50"))
    pts = np.vstack([route.points, route.points[:1]]) if route.closed else route.points
    ax.plot(pts[:, 0], pts[:, 1], color="#2a9d34", lw=5, alpha=0.35, label="route")


def track_kind(learning: bool, evaluate: bool, phase: str, learns: bool) -> str:
    """The legend of one phase's track: "training" only when something can learn (a network with
    no learnable link, a reactive vehicle, is not trained), "autonomous" for an evaluated phase,
    else the phase's name."""
    if learning and learns:
        return "training"
    return "autonomous" if evaluate else phase


def trajectory_title(kinds: list[str], learns: bool) -> str:
    """What the figure shows: the route and the kinds of phase drawn, in the order they ran."""
    if not learns or not kinds:
        return "route and trajectory"
    names = ", ".join(kinds[:-1]) + " and " + kinds[-1] if len(kinds) > 1 else kinds[0]
    return f"route, {names} laps"


def trajectory_figure(run, path: Path) -> None:
    """Route, training laps, autonomous laps and the centres of the learned places."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    summary = run.device.summary()
    fig, ax = plt.subplots(figsize=(7, 7 * _aspect(summary, run.route)))
    draw_world(ax, summary, run.route)
    styles = {True: dict(color="#1f5fbf", lw=0.8, alpha=0.7), False: dict(color="#d1401f", lw=1.4)}
    seen: list[str] = []
    learns = any(ls.params.learn for ls in run.spec.links)
    for lg in run.logs:
        if not lg.poses:
            continue
        p = lg.track()
        kind = track_kind(lg.learning, lg.evaluate, lg.name, learns)
        label = f"{kind} ({lg.laps:.1f} laps)" if kind not in seen else None
        if kind not in seen:
            seen.append(kind)
        ax.plot(p[:, 0], p[:, 1], label=label, **styles[lg.learning])
    if run.centre_hits:
        poses = np.concatenate([lg.track() for lg in run.logs])
        n = min(len(poses), len(run.centre_hits))      # a signal may land between a tick's pose and its winner
        c = place_centres(poses[:n], np.asarray(run.centre_hits[:n]))
        ax.plot(c[:, 0], c[:, 1], "o", ms=4, mfc="#ffd000", mec="k", mew=0.5, label=f"place centres ({len(c)})")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    ax.set_title(f"{run.spec.name}: {trajectory_title(seen, learns)}")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)


def _aspect(summary: dict, route) -> float:
    size = summary.get("size")
    if size is not None and not summary.get("outdoor", False):
        return max(min(size[1] / size[0], 1.5), 0.5)
    span = np.ptp(route.points, axis=0)
    return float(max(min(span[1] / max(span[0], 1e-9), 1.5), 0.5))
