"""PNG plots of a control run (matplotlib's Agg canvas: headless, no pyplot state).

The paper's figures: "Heatmap of AMRs position tracking", "AMRs distance tracking and alerting",
and the factorised cognitive dissonance "demonstrated using a contour plot". Every function takes a
:class:`planner.motion.run.ControlRun` and a file path and returns the path written.
"""

from __future__ import annotations

__all__ = [
    "PLOTS",
    "plot_dissonance",
    "plot_dissonance_contour",
    "plot_dissonance_map",
    "plot_distances",
    "plot_heatmap",
    "plot_paths",
    "plot_velocities",
    "render_run",
]

import logging
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from sim.monitor.dissonance import dissonance_field
from sim.run import ControlRun

logger = logging.getLogger(__name__)

_DPI = 110


def _figure(width: float = 7.0, height: float = 5.0) -> tuple[Figure, Axes]:
    fig = Figure(figsize=(width, height), dpi=_DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    return fig, ax


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, format="png")
    logger.debug("wrote %s", path)
    return path


def _extent(run: ControlRun) -> tuple[float, float, float, float]:
    f = run.frame
    x0, y0 = f.origin
    return (x0, x0 + f.cols * f.resolution, y0, y0 + f.rows * f.resolution)


def _map_background(ax: Axes, run: ControlRun) -> None:
    if run.blocked is not None:
        ax.imshow(
            run.blocked.astype(float),
            cmap="Greys",
            vmin=0,
            vmax=1.6,
            extent=_extent(run),
            origin="upper",
            interpolation="nearest",
        )
    ax.set_xlim(*_extent(run)[:2])
    ax.set_ylim(*_extent(run)[2:])
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _colors(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def plot_paths(run: ControlRun, path: Path) -> Path:
    """Every robot's path on the map, with start, goal and wait cells."""
    fig, ax = _figure()
    _map_background(ax, run)
    for color, tp in zip(_colors(len(run.paths)), run.paths, strict=True):
        xy = run.frame.centers(list(tp.cells))
        ax.plot(xy[:, 0], xy[:, 1], "-", color=color, lw=2, label=tp.robot)
        ax.plot(xy[0, 0], xy[0, 1], "o", color=color, ms=8)
        ax.plot(xy[-1, 0], xy[-1, 1], "*", color=color, ms=12)
        for w in tp.waits:
            wx, wy = run.frame.centers([w.at])[0]
            ax.plot(wx, wy, "s", mfc="none", mec=color, ms=11, mew=2)
    ax.set_title("Paths (o start, * goal, square wait)")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_heatmap(run: ControlRun, path: Path) -> Path:
    """Seconds robots spent in each cell: the time-occupancy heatmap."""
    fig, ax = _figure()
    _map_background(ax, run)
    heat = np.ma.masked_less_equal(run.occupancy, 0.0)
    top = float(run.occupancy.max())
    # Log colours: seconds driving through a cell and minutes waiting in one both stay visible.
    norm = LogNorm(vmin=min(run.tracks.dt, top), vmax=max(top, run.tracks.dt * 1.01))
    im = ax.imshow(
        heat,
        cmap="viridis",
        norm=norm,
        extent=_extent(run),
        origin="upper",
        interpolation="nearest",
    )
    fig.colorbar(im, ax=ax, label="occupancy (s, log scale)")
    ax.set_title("Heatmap of robot position tracking")
    return _save(fig, path)


def plot_distances(run: ControlRun, path: Path) -> Path:
    """Distance of every pair over time, the alert threshold and the alert spans."""
    fig, ax = _figure(8.0, 4.5)
    t = run.tracks.t
    mc = run.monte_carlo
    for color, (pair, d) in zip(_colors(len(run.distances)), run.distances.items(), strict=True):
        ax.plot(t, d, color=color, label=f"{pair[0]} - {pair[1]}")
        if mc is not None and pair in mc.distance_p05:
            ax.fill_between(
                mc.t,
                mc.distance_p05[pair],
                mc.distance_p95[pair],
                color=color,
                alpha=0.2,
                label=f"Monte Carlo 5-95 % ({mc.samples} draws, sigma {mc.sigma:g})",
            )
    ax.axhline(run.params.threshold_m, color="red", ls="--", label="alert threshold")
    if run.params.hysteresis_m > 0:
        ax.axhline(
            run.params.threshold_m + run.params.hysteresis_m,
            color="red",
            ls=":",
            lw=1,
            label="alert release",
        )
    for n, a in enumerate(run.alerts):
        ax.axvspan(a.start, a.end, color="red", alpha=0.15, label="alert" if n == 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("distance between robot centres (m)")
    ax.set_title("Robot distance tracking and alerting")
    ax.set_ylim(bottom=0)
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_dissonance(run: ControlRun, path: Path) -> Path:
    """Each robot's dissonance and human input intensity over time, with events shaded."""
    fig, ax = _figure(8.0, 4.5)
    colors = _colors(len(run.paths))
    for color, tp in zip(colors, run.paths, strict=True):
        tr = run.trajectories[tp.robot]
        ax.plot(tr.t, run.dissonance[tp.robot], color=color, lw=2, label=f"D {tp.robot}")
        if tr.intensity.any():
            ax.plot(tr.t, tr.intensity, color=color, ls=":", lw=1, label=f"intensity {tp.robot}")
    ax.axhline(run.params.dissonance.threshold, color="black", ls="--", lw=1, label="threshold")
    for n, e in enumerate(run.events):
        ax.axvspan(e.start, e.end, color="orange", alpha=0.2, label="event" if n == 0 else None)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("cognitive dissonance D / intensity")
    ax.set_ylim(0, 1.05)
    ax.set_title("Cognitive dissonance over time")
    ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def plot_dissonance_contour(run: ControlRun, path: Path) -> Path:
    """``D`` over (robot belief speed, human input intensity) by the pooling law, run on top."""
    fig, ax = _figure()
    v_max = max(r.max_speed for r in run.robots.values())
    speeds = np.linspace(0.0, v_max, 81)
    intensities = np.linspace(0.0, 1.0, 81)
    field = dissonance_field(
        speeds, intensities, control=run.params.control, v_max=v_max, params=run.params.dissonance
    )
    cs = ax.contourf(speeds, intensities, field, levels=np.linspace(0, 1, 21), cmap="viridis")
    lines = ax.contour(
        speeds, intensities, field, levels=[run.params.dissonance.threshold], colors="white"
    )
    ax.clabel(lines, fmt="threshold %.2f", fontsize=8)
    fig.colorbar(cs, ax=ax, label="cognitive dissonance D (slow-down input)")
    for color, tp in zip(_colors(len(run.paths)), run.paths, strict=True):
        tr = run.trajectories[tp.robot]
        mask = tr.intensity > 0
        if mask.any():
            ax.scatter(
                tr.v_planned[mask], tr.intensity[mask], s=8, color=color, label=f"{tp.robot} run"
            )
    ax.set_xlabel("robot belief speed (m/s)")
    ax.set_ylabel("human input intensity")
    ax.set_title("Factorised cognitive dissonance")
    if any(tr.intensity.any() for tr in run.trajectories.values()):
        ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def plot_dissonance_map(run: ControlRun, path: Path) -> Path:
    """Peak dissonance per cell over the map, with smoothed contour lines."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap
    from scipy.ndimage import gaussian_filter

    fig, ax = _figure()
    _map_background(ax, run)
    for tp in run.paths:
        xy = run.frame.centers(list(tp.cells))
        ax.plot(xy[:, 0], xy[:, 1], "-", color="lightgrey", lw=0.8, zorder=1)
    dmap = run.dissonance_map
    shown = np.ma.masked_less_equal(dmap, 0.0)
    # Reds without its near-white end: the lowest dissonance stays visible on white free space.
    cmap = ListedColormap(colormaps["Reds"](np.linspace(0.3, 1.0, 256)))
    im = ax.imshow(
        shown,
        cmap=cmap,
        vmin=0.0,
        vmax=max(float(dmap.max()), 1e-6),
        extent=_extent(run),
        origin="upper",
        interpolation="nearest",
        zorder=2,
    )
    fig.colorbar(im, ax=ax, label="peak dissonance D")
    if dmap.max() > 0:
        smooth = gaussian_filter(dmap, sigma=1.0)
        f = run.frame
        xs = f.origin[0] + (np.arange(f.cols) + 0.5) * f.resolution
        ys = f.origin[1] + (f.rows - 1 - np.arange(f.rows) + 0.5) * f.resolution
        ax.contour(xs, ys, smooth, levels=5, colors="tab:blue", linewidths=0.6, zorder=3)
    ax.set_title("Cognitive dissonance over the map")
    return _save(fig, path)


def plot_velocities(run: ControlRun, path: Path) -> Path:
    """Planned (belief) and executed speed of every robot over time."""
    fig = Figure(figsize=(8.0, 2.2 * len(run.paths) + 0.6), dpi=_DPI)
    FigureCanvasAgg(fig)
    for i, tp in enumerate(run.paths):
        ax = fig.add_subplot(len(run.paths), 1, i + 1)
        tr = run.trajectories[tp.robot]
        nominal = run.nominal[tp.robot]
        ax.step(nominal.t, nominal.v, where="post", color="grey", lw=1, label="nominal")
        ax.step(tr.t, tr.v_planned, where="post", color="tab:blue", ls="--", label="belief")
        ax.step(tr.t, tr.v, where="post", color="tab:orange", label="executed")
        ax.set_ylabel(f"{tp.robot} (m/s)")
        ax.legend(loc="upper right", fontsize=7)
    fig.axes[-1].set_xlabel("time (s)")
    fig.suptitle("Velocity profiles")
    return _save(fig, path)


PLOTS: dict[str, Callable[[ControlRun, Path], Path]] = {
    "paths": plot_paths,
    "heatmap": plot_heatmap,
    "distances": plot_distances,
    "dissonance": plot_dissonance,
    "dissonance_contour": plot_dissonance_contour,
    "dissonance_map": plot_dissonance_map,
    "velocities": plot_velocities,
}
"""Plot names (file stems) and their functions."""


def render_run(
    run: ControlRun, directory: str | Path, *, only: Iterable[str] | None = None
) -> dict[str, Path]:
    """Write the run's PNG plots (``<name>.png``) to ``directory``; returns name -> path.

    Raises
    ------
    KeyError
        When ``only`` names an unknown plot.
    """
    out = Path(directory)
    names = list(only) if only is not None else list(PLOTS)
    for name in names:
        if name not in PLOTS:
            raise KeyError(name)
    written: dict[str, Path] = {}
    for name in names:
        if name == "distances" and not run.distances:
            continue  # one robot: no pair
        written[name] = PLOTS[name](run, out / f"{name}.png")
    return written
