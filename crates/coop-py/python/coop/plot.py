"""The chapter's figures, from results or logs (needs matplotlib: the
``plot`` extra).

Every function takes a :class:`coop.Result` (from :func:`coop.run` or
:func:`coop.read_log`) or the path of a coop MCAP log, and returns a
``matplotlib.figure.Figure``. Figures are built without pyplot, so they
render headless (no display, no backend to choose): save them with
``fig.savefig("fig.png")``. Functions that draw one panel also take
``ax=`` to draw into an existing Axes (the return value is then its figure).

- :func:`trajectories`: vehicle paths over the a priori map (Figs. 1.9-1.11)
- :func:`metric`: uncertainty or target search gain against time, every
  variant (the lower-right panels of Figs. 1.9-1.11)
- :func:`search_figure`: both, in the chapter's layout
- :func:`swarm_snapshots`: the swarm at several times (Fig. 1.13(a))
- :func:`swarm_distances`: inter-member distances against time (Fig. 1.13(b))
- :func:`swarm_figure`: both, side by side
"""

from __future__ import annotations

import math
import os
from typing import Any, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

import coop

try:
    from matplotlib.figure import Figure
except ImportError as e:  # pragma: no cover - depends on the install
    raise ImportError(
        "coop.plot needs matplotlib: pip install matplotlib "
        "(or, from the repository root, pip install './crates/coop-py[plot]')"
    ) from e

__all__ = [
    "trajectories",
    "metric",
    "search_figure",
    "swarm_snapshots",
    "swarm_distances",
    "swarm_figure",
]

ResultLike = Union["coop.Result", str, "os.PathLike[str]"]
Steps = Union[None, int, Mapping[str, int]]

#: Axis labels of the series the chapter plots.
LABELS = {
    "uncertainty_pct": "uncertainty (%)",
    "target_gain_pct": "target search gain (%)",
    "overlap_pct": "sensing on cells sensed by another vehicle (%)",
    "V": "V(t) = Σ ||e^i(t)| − d|",
    "max_error": "max_i ||e^i(t)| − d|",
    "formation_error": "max_i |e^i(t) − r^i|",
}


def _result(obj: ResultLike) -> "coop.Result":
    if isinstance(obj, coop.Result):
        return obj
    if isinstance(obj, (str, os.PathLike)):
        return coop.read_log(obj)
    raise TypeError(f"expected a coop.Result or the path of a coop log (got {type(obj).__name__})")


def _variant(r: "coop.Result", variant: Optional[str]) -> "coop.Variant":
    return r[variant if variant is not None else r.variants[0]]


def _axes(ax: Any, figsize: Tuple[float, float]) -> Tuple[Figure, Any]:
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def _steps_for(steps: Steps, name: str) -> Optional[int]:
    if steps is None or isinstance(steps, int):
        return steps
    return steps.get(name)


def _colors(n: int) -> List[Any]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def trajectories(
    result: ResultLike,
    variant: Optional[str] = None,
    *,
    steps: Optional[int] = None,
    ax: Any = None,
    title: Optional[str] = None,
) -> Figure:
    """Vehicle paths of ``variant`` (default: the first) over the a priori
    search map, for the first ``steps`` steps (default: all), as in the
    trajectory panels of Figs. 1.9-1.11. Darker green is more certain.
    """
    r = _result(result)
    v = _variant(r, variant)
    traj = v.trajectories
    if traj is None:
        raise coop.CoopError("trajectories() is for search results")
    sc = r.load_scenario()
    width, height = sc.get("region.width"), sc.get("region.height")
    fig, ax = _axes(ax, (5.0, 5.0))
    prior = r.a_priori_map()
    ax.imshow(
        prior,
        origin="lower",
        extent=(0.0, width, 0.0, height),
        cmap="Greens",
        vmin=0.0,
        vmax=1.5,
        interpolation="nearest",
    )
    _outline(ax, sc)
    last = traj.shape[1] if steps is None else min(traj.shape[1], steps + 1)
    for i, c in enumerate(_colors(traj.shape[0])):
        xy = traj[i, :last]
        ax.plot(xy[:, 0], xy[:, 1], color=c, lw=0.8, label=f"A{i + 1}")
        ax.plot(xy[0, 0], xy[0, 1], "o", color=c, ms=4)
        ax.plot(xy[-1, 0], xy[-1, 1], ">", color=c, ms=5)
    ax.set_xlim(0.0, width)
    ax.set_ylim(0.0, height)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    shown = last - 1
    ax.set_title(title if title is not None else f"{v.name}: first {shown} steps")
    if traj.shape[0] <= 8:
        ax.legend(loc="upper right", fontsize="small", framealpha=0.8)
    return fig


def _outline(ax: Any, sc: Any) -> None:
    """The irregular region's boundary and holes (``region.boundary``,
    ``region.holes``), where the scenario has them."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path

    # (An absent key is the default given: `get` raises where it is None.)
    boundary = sc.get("region.boundary", []) or None
    holes = sc.get("region.holes", [])
    if boundary is None and not holes:
        return
    width, height = sc.get("region.width"), sc.get("region.height")
    rect = [[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]]
    # What is not searched, greyed: the rectangle outside the boundary
    # (a compound path, even-odd), and each hole.
    def oriented(ring: Any, ccw: bool) -> List[Any]:
        ring = [list(p) for p in ring]
        area2 = sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, ring[1:] + ring[:1]))
        return ring if (area2 > 0) == ccw else ring[::-1]

    # Counter-clockwise outside, clockwise the boundary, counter-clockwise
    # the holes: filled by either fill rule.
    rings = [rect, oriented(boundary, False)] if boundary is not None else []
    rings += [oriented(h, True) for h in holes]
    verts, codes = [], []
    for ring in rings:
        verts += [tuple(p) for p in ring] + [tuple(ring[0])]
        codes += [Path.MOVETO] + [Path.LINETO] * (len(ring) - 1) + [Path.CLOSEPOLY]
    grey = PathPatch(Path(verts, codes), facecolor="0.85", edgecolor="none", zorder=1.5)
    ax.add_patch(grey)
    for ring in ([boundary] if boundary is not None else []) + list(holes):
        xy = np.asarray(list(ring) + [ring[0]], dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], color="0.25", lw=1.0)


def _default_metric(r: "coop.Result") -> str:
    v = r[r.variants[0]]
    series = v.series
    if r.kind == "swarm":
        return "V"
    gain = series.get("target_gain_pct")
    if gain is not None and np.isfinite(gain).any():
        return "target_gain_pct"
    return "uncertainty_pct"


def metric(
    result: ResultLike,
    name: Optional[str] = None,
    *,
    ax: Any = None,
    variants: Optional[Sequence[str]] = None,
) -> Figure:
    """Series ``name`` against time for every variant (or ``variants``).

    The default is the chapter's measure: target search gain where the
    scenario has targets (Fig. 1.11), else uncertainty (Figs. 1.9, 1.10);
    V(t) for swarms.
    """
    r = _result(result)
    name = name or _default_metric(r)
    fig, ax = _axes(ax, (5.5, 4.0))
    for vname, c in zip(variants or r.variants, _colors(len(r.variants))):
        v = r[vname]
        s = v.series
        if name not in s:
            raise KeyError(f"no series `{name}`; the series are {', '.join(s)}")
        ax.plot(s["step"], s[name], color=c, lw=1.2, label=vname)
    ax.set_xlabel("time step k" if r.kind == "search" else "time index t")
    ax.set_ylabel(LABELS.get(name, name))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(f"{r.scenario}: {LABELS.get(name, name)}")
    return fig


def search_figure(
    result: ResultLike,
    *,
    steps: Steps = None,
    metric_name: Optional[str] = None,
    title: Optional[str] = None,
) -> Figure:
    """The chapter's layout for Figs. 1.9-1.11: one trajectory panel per
    variant, then the metric against time. ``steps`` limits the paths shown:
    one number for all, or ``{variant: steps}``.
    """
    r = _result(result)
    n = len(r.variants) + 1
    cols = 2
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.6 * cols, 4.4 * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for ax, name in zip(axes, r.variants):
        trajectories(r, name, steps=_steps_for(steps, name), ax=ax)
    metric(r, metric_name, ax=axes[n - 1])
    axes[n - 1].set_title(LABELS.get(metric_name or _default_metric(r), "") + " against time")
    for ax in axes[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    return fig


def _swarm_parts(r: "coop.Result", variant: Optional[str]) -> Tuple["coop.Variant", np.ndarray, np.ndarray, float]:
    if r.kind != "swarm":
        raise coop.CoopError("swarm plots are for swarm results")
    v = _variant(r, variant)
    arrays = v.arrays
    pos = arrays["positions"]
    steps = arrays.get("position_steps")
    if steps is None:
        steps = np.arange(pos.shape[1], dtype=float)
    d = float(r.load_scenario().get("swarm.comfortable_distance"))
    return v, pos, steps, d


def _parents(r: "coop.Result", variant: str) -> Sequence[Optional[int]]:
    return coop.Simulation(r.load_scenario(), variant, r.seed).parents


def swarm_snapshots(
    result: ResultLike,
    variant: Optional[str] = None,
    *,
    times: Optional[Sequence[int]] = None,
    ax: Any = None,
) -> Figure:
    """The swarm at several times (default: five, from t = 0 to the end),
    members as dots, the topology's links as lines, member 1 as a star
    (Fig. 1.13(a)). The first two coordinates are drawn (x against t for
    M = 1).
    """
    r = _result(result)
    v, pos, steps, _ = _swarm_parts(r, variant)
    parents = _parents(r, v.name)
    end = int(steps[-1])
    if times is None:
        # Spread the snapshots over the approach to the comfortable distance.
        conv = v.final.get("convergence_step")
        last = min(end, max(int(conv), 1)) if isinstance(conv, int) else end
        times = sorted({0, last // 4, last // 2, (3 * last) // 4, last})
    fig, ax = _axes(ax, (5.5, 5.0))
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    for n, t in enumerate(times):
        k = int(np.searchsorted(steps, t))
        k = min(k, len(steps) - 1)
        x = pos[:, k, :]
        xs = x[:, 0]
        ys = x[:, 1] if x.shape[1] > 1 else np.full_like(xs, float(steps[k]))
        c = cmap(n / max(1, len(times) - 1))
        for j, p in enumerate(parents):
            if p is not None:
                ax.plot([xs[p], xs[j]], [ys[p], ys[j]], color=c, lw=0.6, alpha=0.7)
        ax.scatter(xs[1:], ys[1:], s=18, color=c, label=f"t = {int(steps[k])}", zorder=3)
        ax.scatter(xs[:1], ys[:1], s=90, color=c, marker="*", edgecolors="k", linewidths=0.4, zorder=4)
    ax.set_aspect("equal" if pos.shape[2] > 1 else "auto")
    ax.set_xlabel("x_1")
    ax.set_ylabel("x_2" if pos.shape[2] > 1 else "t")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(f"{v.name}: snapshots (member 1 ★)")
    return fig


def swarm_distances(
    result: ResultLike,
    variant: Optional[str] = None,
    *,
    until: Optional[int] = None,
    ax: Any = None,
) -> Figure:
    """Every inter-neighbour distance |e^i(t)| against t (up to ``until``,
    default: the end), with the comfortable distance d dashed
    (Fig. 1.13(b)): with delays and asynchronism they need not fall at
    every step.
    """
    r = _result(result)
    v, _, _, d = _swarm_parts(r, variant)
    dist = v.arrays["distances"]
    fig, ax = _axes(ax, (5.5, 4.0))
    t = v.series["step"]
    keep = slice(None) if until is None else t <= until
    for i, c in zip(range(dist.shape[0]), _colors(dist.shape[0])):
        ax.plot(t[keep], dist[i][keep], color=c, lw=1.0, label=f"|e^{i + 1}|")
    ax.axhline(d, color="k", ls="--", lw=0.8, label="d")
    ax.set_xlabel("time index t")
    ax.set_ylabel("inter-member distance")
    ax.grid(True, alpha=0.3)
    if dist.shape[0] <= 12:
        ax.legend(fontsize="x-small", ncol=2)
    ax.set_title(f"{v.name}: inter-member distances")
    return fig


def swarm_figure(
    result: ResultLike,
    variant: Optional[str] = None,
    *,
    times: Optional[Sequence[int]] = None,
    until: Optional[int] = None,
    title: Optional[str] = None,
) -> Figure:
    """Fig. 1.13: (a) snapshots and (b) inter-member distances, side by side."""
    r = _result(result)
    fig = Figure(figsize=(11.0, 4.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    swarm_snapshots(r, variant, times=times, ax=a)
    swarm_distances(r, variant, until=until, ax=b)
    a.set_title("(a) " + a.get_title())
    b.set_title("(b) " + b.get_title())
    if title:
        fig.suptitle(title)
    return fig
