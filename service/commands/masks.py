"""``intero export-masks``: Nav2 costmap-filter masks from the compiled knowledge layers.

``intero export-masks --map FILE|--site IRI --out DIR [--resolution M]`` writes, following the
conventions of Nav2's costmap filters (map_server images + a ``costmap_filter_info_server``):

- ``keepout_mask.pgm`` + ``keepout_mask.yaml``: ``mode: trinary``; black (0, occupancy 100) where
  the compiled ``blocked`` layer is set, 254 (free) elsewhere. ``keepout_filter_info.yaml``:
  filter type 0 (keepout).
- ``speed_mask.pgm`` + ``speed_mask.yaml``: ``mode: raw`` so that each pixel is the mask value
  itself (0 = no limit, 1..100). ``speed_filter_info.yaml``: filter type 2 (absolute speed limit,
  ``limit = base + multiplier x value`` m/s) with ``base: 0.0`` and ``multiplier: 0.02``: a cell
  limited to ``v`` m/s gets ``floor(v / 0.02)`` (rounded down, never faster than the knowledge
  says; at least 1; limits of 2 m/s and more are 100).

Image row 0 is the map's row 0 (the top), ``origin`` is the map's REP-103 origin, so the masks
overlay the map they were compiled from.
"""

from __future__ import annotations

__all__ = ["SPEED_MULTIPLIER", "register", "speed_mask_values", "write_masks"]

import argparse
import logging
from pathlib import Path

import numpy as np
import numpy.typing as npt

from kg.compile import CompiledLayers
from ontology.errors import InputError
from service import jsonout
from service.context import CliContext

logger = logging.getLogger(__name__)

#: m/s per speed-mask unit (Nav2 speed filter type 2: limit = base + multiplier * value).
SPEED_MULTIPLIER = 0.02


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add ``export-masks`` to the ``intero`` parser."""
    p = subparsers.add_parser(
        "export-masks", help="write Nav2 keepout and speed filter masks from the knowledge"
    )
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--map", type=Path, metavar="FILE", help=".map, .yaml, .npy, .pgm, .png")
    where.add_argument("--site", metavar="IRI", help="a site (or grid map) held in the store")
    p.add_argument("--out", type=Path, metavar="DIR", required=True, help="output directory")
    p.add_argument("--resolution", type=float, metavar="M", help="cell size (default: the map's)")
    p.set_defaults(func=_export_masks, knowledge=True)


def speed_mask_values(speed_limit: npt.NDArray[np.float64]) -> npt.NDArray[np.uint8]:
    """Nav2 speed-mask values (0 = no limit, else ``floor(limit / SPEED_MULTIPLIER)`` in 1..100)."""
    finite = np.isfinite(speed_limit)
    steps = np.floor(np.where(finite, speed_limit, 0.0) / SPEED_MULTIPLIER + 1e-9)
    values = np.clip(steps, 1, 100)
    return np.where(finite, values, 0).astype(np.uint8)


def _yaml(path: Path, image: str, layers: CompiledLayers, mode: str) -> None:
    ox, oy = layers.origin
    path.write_text(
        f"image: {image}\n"
        f"mode: {mode}\n"
        f"resolution: {layers.resolution!r}\n"
        f"origin: [{ox!r}, {oy!r}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n",
        encoding="utf-8",
    )


def _filter_info(path: Path, kind: int, mask_topic: str, base: float, multiplier: float) -> None:
    path.write_text(
        "costmap_filter_info_server:\n"
        "  ros__parameters:\n"
        f"    type: {kind}\n"
        '    filter_info_topic: "/costmap_filter_info"\n'
        f'    mask_topic: "{mask_topic}"\n'
        f"    base: {base!r}\n"
        f"    multiplier: {multiplier!r}\n",
        encoding="utf-8",
    )


def write_masks(layers: CompiledLayers, out: Path) -> list[Path]:
    """Write the keepout and speed masks of ``layers`` into ``out``; returns the files written.

    Raises
    ------
    InputError
        When ``out`` cannot be created or written.
    """
    from PIL import Image

    try:
        out.mkdir(parents=True, exist_ok=True)
        keepout = np.where(layers.blocked, 0, 254).astype(np.uint8)
        Image.fromarray(keepout, mode="L").save(out / "keepout_mask.pgm")
        _yaml(out / "keepout_mask.yaml", "keepout_mask.pgm", layers, "trinary")
        _filter_info(out / "keepout_filter_info.yaml", 0, "/keepout_filter_mask", 0.0, 1.0)
        speed = speed_mask_values(layers.speed_limit)
        Image.fromarray(speed, mode="L").save(out / "speed_mask.pgm")
        _yaml(out / "speed_mask.yaml", "speed_mask.pgm", layers, "raw")
        _filter_info(out / "speed_filter_info.yaml", 2, "/speed_filter_mask", 0.0, SPEED_MULTIPLIER)
    except OSError as exc:
        raise InputError(f"cannot write the masks: {exc.strerror or exc}", source=str(out)) from exc
    names = (
        "keepout_mask.pgm",
        "keepout_mask.yaml",
        "keepout_filter_info.yaml",
        "speed_mask.pgm",
        "speed_mask.yaml",
        "speed_filter_info.yaml",
    )
    return [out / n for n in names]


def _export_masks(args: argparse.Namespace, ctx: CliContext) -> int:
    from service.commands.plan import load_layers

    _, layers = load_layers(args, ctx)
    assert layers is not None  # knowledge is always on here
    files = write_masks(layers, args.out)
    limited = np.isfinite(layers.speed_limit)
    summary = {
        "map": layers.map_iri,
        "files": [str(f) for f in files],
        "keepout_cells": int(np.count_nonzero(layers.blocked)),
        "speed_limited_cells": int(np.count_nonzero(limited)),
        "min_speed_limit": float(layers.speed_limit[limited].min()) if limited.any() else None,
        "speed_multiplier": SPEED_MULTIPLIER,
    }
    ctx.out.write(jsonout.dumps(summary) + "\n")
    return 0
