"""What an executor needs to know about a site: its map, speed limits, task space (and, for the
physics twin, more), loaded once from the store."""

from __future__ import annotations

__all__ = ["SiteModel", "load_site_model"]

import datetime as dt
from dataclasses import dataclass

import numpy as np

from kg.arrays import BoolGrid, FloatArray
from kg.grid import GridFrame
from kg.hypergraph import TaskSpace
from kg.store import Store


@dataclass(frozen=True)
class SiteModel:
    """A site as the executors see it.

    ``blocked`` and ``speed_limit`` (m/s, ``inf`` where none) are ``frame.shape`` grids compiled
    from the store's current knowledge; ``task_space`` says what the plan's preconditions and
    tasks are and which regions they gate.
    """

    map_iri: str
    content_hash: str | None
    frame: GridFrame
    blocked: BoolGrid
    speed_limit: FloatArray
    task_space: TaskSpace | None = None
    site_iri: str | None = None

    def __post_init__(self) -> None:
        for name in ("blocked", "speed_limit"):
            shape = getattr(self, name).shape
            if shape != self.frame.shape:
                raise ValueError(f"{name} has shape {shape}, the frame {self.frame.shape}")


def load_site_model(store: Store, site: str, *, now: dt.datetime | None = None) -> SiteModel:
    """The site (or grid map) ``site`` with the knowledge current at ``now`` (default: now).

    Raises
    ------
    StoreError
        When the store holds no usable grid map for ``site``, or malformed task data.
    """
    from kg.compile import compile_site
    from kg.gridmap import load_site_map
    from kg.hypergraph import compile_task_space, load_hypergraph
    from kg.regions import load_regions

    gm = load_site_map(store, site)
    layers = compile_site(store, site, now=now)
    regions = load_regions(store, layers.map_iri, shape=layers.shape, res=layers.resolution)
    space = compile_task_space(load_hypergraph(store, now=now), regions)
    return SiteModel(
        map_iri=gm.iri,
        content_hash=gm.content_hash,
        frame=GridFrame.of_map(gm),
        blocked=np.asarray(gm.blocked, dtype=bool),
        speed_limit=np.asarray(layers.speed_limit, dtype=np.float64),
        task_space=space,
        site_iri=site,
    )
