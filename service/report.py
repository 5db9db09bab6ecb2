"""The demo's report: ``summary.json``, ``details.json``, the plots and one HTML page.

:func:`write_report` writes them for an :class:`service.usecases.episodes.EpisodesResult`;
:func:`print_table` prints the few lines a person reads at a glance. The page
(``index.html``) refers to its images by relative paths, so it opens from the directory and is
served as it is by the service (``GET /reports/demo/``).
"""

from __future__ import annotations

__all__ = ["PLOTS", "print_table", "write_report"]

import html
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from kg.store import Store
    from service.usecases.episodes import EpisodesResult

PLOTS = ("dissonance_per_episode", "paths_before_after", "distances_alerts", "tsne")


def _change(first: float, last: float) -> str:
    if first == 0:
        return "n/a"
    return f"{(last - first) / first * 100:+.0f} %"


def _summary(result: EpisodesResult) -> dict[str, Any]:
    return {"episodes": [r.model_dump(mode="json") for r in result.rows]}


def _details(result: EpisodesResult) -> dict[str, Any]:
    first, last = result.rows[0], result.rows[-1]
    return {
        "site": result.site.site,
        "backend": result.backend,
        "wall_seconds": round(result.wall_seconds, 2),
        "seconds": result.seconds,
        "change_first_to_last": {
            "interventions": _change(first.interventions, last.interventions),
            "dissonance_mean": _change(first.dissonance_mean, last.dissonance_mean),
        },
        "rationales": result.rationales,
        "nlp_misreads": [
            {
                "episode": m.episode,
                "robot": m.robot,
                "truth": m.area,
                "text": m.text,
                "why": m.why,
                "facts": list(m.facts),
                "reason": m.reason,
            }
            for m in result.misreads
        ],
        "replay_model": str(result.replay_model) if result.replay_model else None,
    }


def _figure(nrows: int = 1, ncols: int = 1, **kw: Any) -> tuple[Figure, Any]:
    """``plt.subplots`` drawing off screen (the report is written without a display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, ncols, **kw)


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` and close it (pyplot keeps every open figure alive)."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot_dissonance(result: EpisodesResult, path: Path) -> Path:
    eps = [r.episode for r in result.rows]
    fig, ax = _figure(figsize=(7, 4))
    ax.bar(eps, [r.interventions for r in result.rows], color="#c8d6e5", label="interventions")
    ax.set_xlabel("episode")
    ax.set_ylabel("interventions")
    ax.set_xticks(eps)
    ax2 = ax.twinx()
    ax2.plot(eps, [r.dissonance_mean for r in result.rows], "o-", color="#c0392b", label="mean")
    ax2.plot(eps, [r.dissonance_peak for r in result.rows], "s--", color="#e67e22", label="peak")
    ax2.set_ylabel("dissonance")
    ax2.set_ylim(bottom=0)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax2.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="upper right")
    ax.set_title(f"dissonance per episode ({result.site.key}, {result.backend})")
    return _save(fig, path)


def _plot_paths(result: EpisodesResult, path: Path) -> Path:
    from matplotlib.patches import Rectangle

    first_model = result.models[0]
    ran = [i for i, r in enumerate(result.runs) if r is not None]
    picks = [(ran[0], "episode 1 (site model only)" if ran[0] == 0 else ""), (ran[-1], "")]
    fig, axes = _figure(1, 2, figsize=(13, 5.5))
    for ax, (i, title) in zip(axes, picks, strict=True):
        run = result.runs[i]
        assert run is not None
        model = result.models[i]
        img = np.ones((*model.frame.shape, 3))
        img[model.blocked] = (0.35, 0.35, 0.35)
        slower = np.isfinite(model.speed_limit) & (
            model.speed_limit
            < np.where(np.isfinite(first_model.speed_limit), first_model.speed_limit, np.inf) - 1e-9
        )
        img[slower & ~model.blocked] = (1.0, 0.8, 0.45)
        learned_block = (model.blocked & ~first_model.blocked) | result.keep_out[i]
        img[learned_block] = (0.85, 0.2, 0.2)
        ax.imshow(img, origin="upper", interpolation="nearest")
        for area in result.truth.areas:
            (r0, r1), (c0, c1) = area.rows, area.cols
            ax.add_patch(
                Rectangle(
                    (c0 - 0.5, r0 - 0.5),
                    c1 - c0 + 1,
                    r1 - r0 + 1,
                    fill=False,
                    ls="--",
                    lw=1.2,
                    ec="#8e44ad",
                )
            )
            ax.text(c0, r0 - 1, area.name, fontsize=7, color="#8e44ad")
        for k, (rid, m) in enumerate(run.trajectories.items()):
            cells = run.frame.cells_of(np.stack([m.x, m.y], axis=1))
            ax.plot(cells[:, 1], cells[:, 0], lw=1.4, color=f"C{k}", label=rid)
        for h in run.human_inputs:
            m = run.trajectories[h.robot]
            j = min(round(h.t / m.dt), len(m.t) - 1)
            rc = run.frame.cells_of(np.array([m.x[j], m.y[j]]))
            ax.plot([rc[1]], [rc[0]], "kx", ms=6)
        n = result.rows[i].episode
        ax.set_title(
            title
            or f"episode {n}: with what was learned ({result.rows[i].interventions} interventions)"
        )
        ax.legend(fontsize=7, loc="lower right")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(
        "paths (x: supervisor input; dashed: hidden truth; orange: learned speed limit; "
        "red: learned keep-out)",
        fontsize=9,
    )
    return _save(fig, path)


def _plot_distances(result: EpisodesResult, path: Path) -> Path:
    ran = [i for i, r in enumerate(result.runs) if r is not None]
    picks = sorted({ran[0], ran[-1]})
    fig, axes = _figure(len(picks), 1, figsize=(8, 2.8 * len(picks)), squeeze=False)
    for ax, i in zip(axes[:, 0], picks, strict=True):
        run = result.runs[i]
        assert run is not None
        for pair, d in run.distances.items():
            ax.plot(run.tracks.t, d, lw=1.2, label=" - ".join(pair))
        thr = run.params.threshold_m
        ax.axhline(thr, color="#c0392b", ls=":", lw=1, label=f"alert at {thr:g} m")
        for a in run.alerts:
            ax.axvspan(a.start, a.end, color="#c0392b", alpha=0.2)
        for c in run.collisions:
            ax.axvspan(c.start, c.end, color="black", alpha=0.4)
        ax.set_ylabel("distance (m)")
        ax.set_title(
            f"episode {result.rows[i].episode}: {len(run.alerts)} alerts, "
            f"{len(run.collisions)} collisions",
            fontsize=9,
        )
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t (s)")
    return _save(fig, path)


def _plot_tsne(result: EpisodesResult, path: Path) -> Path | None:
    if result.replay_model is None:
        return None
    from replay.model import VelocityModel
    from replay.plots import plot_tsne

    model = VelocityModel.load(result.replay_model)
    return plot_tsne(model.bank, path)


def _local(iri: object) -> str:
    return str(iri).rsplit("#", 1)[-1].rsplit("/", 1)[-1]


def _fact_text(f: dict[str, Any]) -> str:
    value = f["value"] if f.get("value") is not None else _local(f.get("object"))
    return f"{f['category']} {_local(f['subject'])} {_local(f['predicate'])} {value}"


def _page(result: EpisodesResult, details: dict[str, Any], images: dict[str, Path]) -> str:
    e = html.escape
    head = [
        "episode",
        "interventions",
        "input energy",
        "dissonance mean",
        "peak",
        "s above",
        "alerts",
        "min dist (m)",
        "collisions",
        "completed",
        "task s",
        "facts learned",
    ]
    rows = []
    for r in result.rows:
        cells = [
            r.episode,
            r.interventions,
            f"{r.human_input_energy:.3f}",
            f"{r.dissonance_mean:.4f}",
            f"{r.dissonance_peak:.3f}",
            f"{r.seconds_above:.1f}",
            r.alerts,
            "-" if r.min_distance_m is None else f"{r.min_distance_m:.2f}",
            len(r.collisions),
            "yes" if r.task_completed else "NO",
            r.task_seconds,
            r.facts_learned,
        ]
        rows.append("<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in cells) + "</tr>")
    said = []
    for k, answers in enumerate(result.rationales, 1):
        for a in answers:
            facts = "; ".join(_fact_text(f) for f in a["facts"])
            said.append(
                f"<tr><td>{k}</td><td>{e(a['robot'])}</td><td>{a['t']}</td>"
                f"<td>&ldquo;{e(a['text'])}&rdquo;</td><td>{e(facts or 'no fact')}</td></tr>"
            )
    misreads = "".join(
        f"<li>episode {m['episode']}: &ldquo;{e(m['text'])}&rdquo; &mdash; {e(m['why'])}</li>"
        for m in details["nlp_misreads"]
    )
    figs = "".join(
        f'<figure><img src="{e(p.name)}" alt="{e(name)}"><figcaption>{e(name)}</figcaption>'
        "</figure>"
        for name, p in images.items()
    )
    change = details["change_first_to_last"]
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>intero demo: {e(result.site.key)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 2em; max-width: 1300px; }}
table {{ border-collapse: collapse; margin: 1em 0; }}
td, th {{ border: 1px solid #ccc; padding: 3px 8px; text-align: right; font-size: 14px; }}
td:nth-child(4) {{ text-align: left; }}
figure {{ display: inline-block; margin: 0.5em; }} img {{ max-width: 640px; }}
</style></head><body>
<h1>The loop closed: {e(result.site.site)} ({e(result.backend)})</h1>
<p>Episode 1 plans with the site model only; a scripted supervisor who knows the site's hidden
truth corrects the robots and explains; the rationale becomes facts in the store; replay learns the
supervisor's velocity profiles; the next episodes plan and drive with what was learned.
Interventions {e(change["interventions"])}, mean dissonance {e(change["dissonance_mean"])} from
episode 1 to the last; {details["wall_seconds"]:.0f} s wall time.</p>
<table><tr>{"".join(f"<th>{e(h)}</th>" for h in head)}</tr>{"".join(rows)}</table>
{figs}
<h2>What the supervisor said and what was learned</h2>
<table><tr><th>episode</th><th>robot</th><th>t (s)</th><th>rationale</th><th>facts</th></tr>
{"".join(said)}</table>
<h2>Rationale the NLP misread</h2><ul>{misreads or "<li>none</li>"}</ul>
<p><a href="summary.json">summary.json</a> &middot; <a href="details.json">details.json</a></p>
</body></html>
"""


def write_report(
    result: EpisodesResult, out: Path, *, plots: bool = True, store: Store | None = None
) -> dict[str, Path]:
    """Write ``summary.json``, ``details.json`` and (with ``plots``) the PNGs and ``index.html``
    to ``out``; returns name -> path of what was written."""
    del store  # the report reads only the result
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    summary = out / "summary.json"
    summary.write_text(json.dumps(_summary(result), indent=1) + "\n", encoding="utf-8")
    written["summary"] = summary
    details = _details(result)
    (out / "details.json").write_text(json.dumps(details, indent=1) + "\n", encoding="utf-8")
    written["details"] = out / "details.json"
    if not plots or all(r is None for r in result.runs):
        return written
    images: dict[str, Path] = {}
    images["dissonance_per_episode"] = _plot_dissonance(result, out / "dissonance_per_episode.png")
    images["paths_before_after"] = _plot_paths(result, out / "paths_before_after.png")
    images["distances_alerts"] = _plot_distances(result, out / "distances_alerts.png")
    tsne = _plot_tsne(result, out / "tsne.png")
    if tsne is not None:
        images["tsne"] = tsne
    page = out / "index.html"
    page.write_text(_page(result, details, images), encoding="utf-8")
    written.update(images)
    written["index"] = page
    return written


def print_table(result: EpisodesResult, written: dict[str, Path], *, file: TextIO) -> None:
    """The summary in a few lines."""
    print(
        f"\n{result.site.key} site, {result.backend} backend, {len(result.rows)} episodes, "
        f"{result.wall_seconds:.0f} s",
        file=file,
    )
    print(" ep  interventions  dissonance mean/peak  task s  done  collisions  facts", file=file)
    for r in result.rows:
        print(
            f"{r.episode:3d}  {r.interventions:13d}  "
            f"{r.dissonance_mean:9.4f} / {r.dissonance_peak:5.2f}"
            f"  {r.task_seconds if r.task_seconds is not None else '-':>6}  "
            f"{'yes' if r.task_completed else 'NO':>4}  {len(r.collisions):10d}  "
            f"{r.facts_learned:5d}",
            file=file,
        )
    first, last = result.rows[0], result.rows[-1]
    print(
        f"interventions {_change(first.interventions, last.interventions)}, mean dissonance "
        f"{_change(first.dissonance_mean, last.dissonance_mean)}, "
        f"{len(result.misreads)} rationale(s) misread by the NLP",
        file=file,
    )
    where = written.get("index") or written["summary"]
    print(f"report: {where}", file=file)
