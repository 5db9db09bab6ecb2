"""Replay: a velocity profile for a sequence of contexts, from the stored embeddings.

For a context sequence with durations ``[(context, seconds), ...]`` (a test trial's own, or a
planned path's terrain sequence) the profile is built window by window, ``stride`` samples apart:

1. the candidates are the stored embeddings of the window's context, by SPARQL
   (:class:`replay.store.StoreRetriever`: the context's own label or its terrain type's labels);
2. among them, the ``k`` windows whose place in their context run is nearest to the wanted one:
   time since the run began and time left in it, both capped at ``horizon_s`` (away from a
   boundary every place is alike), plus ``boundary_cost`` seconds when the context before or
   after differs. A candidate whose run began after another context than the wanted one is
   wanted away from that boundary (``since >= horizon_s``; likewise for its end): its entry
   says nothing about this one, and the acceleration limit (below) shapes the change instead;
3. nearest neighbours in embedding space: of those ``k``, the ``keep`` nearest to their
   centroid (a demonstration that went differently is dropped);
4. the decoder turns each kept embedding into a window of velocities and they are averaged.
   Where the wanted window lies next to a boundary none of the ``k`` shares (the steady case of
   step 2), their elementwise maximum is taken instead (``envelope``): a transition learned next
   to other contexts only ever lowers the speed (acceleration ramps), so the upper envelope is the
   best estimate of the context's own speed, and the acceleration limit draws this transition.

Windows overlap (``stride < length``) and are blended with a Hann weight, across context
boundaries too, so the profile is smooth between windows. Every sample is then clipped to
``[0, min(robot's top speed, the context's speed limit in the store)]``.

:class:`ReplaySpeedSource` offers the result through the planner's ``SpeedSource`` hook
(``(robot, cell, s_m) -> m/s | None``, ``cell`` a :class:`kg.grid.Cell`), matched structurally.
"""

from __future__ import annotations

__all__ = [
    "ProfileDocument",
    "ReplayParams",
    "ReplaySpeedSource",
    "ReplayedProfile",
    "Replayer",
    "accel_limited",
    "evaluate",
]

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from kg.arrays import BoolArray, FloatArray, IntArray
from kg.grid import Cell
from ontology.errors import InputError
from replay.log import Trial
from replay.model import EmbeddingBank, VelocityModel
from replay.store import ContextCandidates


class Retriever(Protocol):
    def candidates(self, context: str) -> ContextCandidates: ...


@dataclass(frozen=True, slots=True)
class ReplayParams:
    """Retrieval and stitching parameters (see the module docstring)."""

    k: int | None = None
    keep: int | None = None
    horizon_s: float = 3.5
    boundary_cost: float = 1.0
    steady_fallback: bool = True
    envelope: bool = True
    align: bool = True
    max_shift: int = 4

    def __post_init__(self) -> None:
        if self.k is not None and self.k < 1:
            raise InputError(f"k must be >= 1, got {self.k}", source="k")
        if self.keep is not None and not 1 <= self.keep <= (self.k or self.keep):
            raise InputError(f"need 1 <= keep <= k, got k={self.k} keep={self.keep}", source="keep")
        if not (self.horizon_s > 0 and math.isfinite(self.horizon_s)):
            raise InputError("horizon_s must be > 0", source="horizon_s")

    def neighbours(self, trials: int) -> tuple[int, int]:
        """``(k, keep)``; by default four per stored demonstration (at most 8), keeping 60 %.

        A place has about one window per stored trial (two with the stride half the filter's
        reach); averaging over them smooths what is noise in each. Chosen on validation seeds in
        ``bench/replay_eval.py``.
        """
        k = self.k if self.k is not None else min(8, 4 * max(trials, 1))
        keep = self.keep if self.keep is not None else math.ceil(0.6 * k)
        return k, min(keep, k)


@dataclass(frozen=True)
class ReplayedProfile:
    """A replayed velocity profile: ``v[k]`` (m/s) at ``t[k] = k * dt`` in ``context[k]``."""

    t: FloatArray
    v: FloatArray
    context: tuple[str, ...]
    dt: float
    unknown: tuple[str, ...] = ()

    def document(self, **extra: Any) -> ProfileDocument:
        """The profile as its JSON document (``extra``: e.g. the model's IRI)."""
        return ProfileDocument(
            dt=self.dt,
            t=[round(float(x), 4) for x in self.t],
            v=[round(float(x), 4) for x in self.v],
            context=list(self.context),
            unknown_contexts=list(self.unknown),
            **extra,
        )

    @classmethod
    def from_document(cls, doc: ProfileDocument) -> ReplayedProfile:
        return cls(
            t=np.array(doc.t, dtype=np.float64),
            v=np.array(doc.v, dtype=np.float64),
            context=tuple(doc.context),
            dt=doc.dt,
            unknown=tuple(doc.unknown_contexts),
        )

    def distance(self) -> FloatArray:
        """Arc length (m) reached at each ``t[k]`` (``v[k]`` held over ``[t[k], t[k] + dt)``)."""
        return np.concatenate([[0.0], np.cumsum(self.v[:-1]) * self.dt])


class ProfileDocument(BaseModel):
    """``PROFILE.json``: a replayed profile, ``v[k]`` m/s at ``t[k]`` s in ``context[k]``."""

    model_config = ConfigDict(extra="forbid")

    dt: float = Field(gt=0)
    t: list[float]
    v: list[float]
    context: list[str]
    unknown_contexts: list[str] = Field(default_factory=list)
    model: str | None = None

    @model_validator(mode="after")
    def _same_length(self) -> ProfileDocument:
        if not len(self.t) == len(self.v) == len(self.context):
            raise ValueError("t, v and context must have the same length")
        return self


def _hann(n: int) -> FloatArray:
    return np.asarray(0.05 + np.hanning(n + 2)[1:-1], dtype=np.float64)


class Replayer:
    """Replays profiles from a model and a retriever of its stored embeddings.

    A context nothing is stored for replays its speed limit (else the model's top speed) and is
    listed in :attr:`ReplayedProfile.unknown`. ``decode`` maps retrieved vectors to velocity
    windows (default: the model's decoder; the benchmark's window-lookup baseline passes the
    identity over raw windows).
    """

    def __init__(
        self,
        model: VelocityModel,
        retriever: Retriever,
        *,
        params: ReplayParams | None = None,
        decode: Callable[[FloatArray], FloatArray] | None = None,
    ) -> None:
        self.model = model
        self.retriever = retriever
        self.params = params or ReplayParams()
        self.decode = decode or model.decode
        self._decoded_cache: dict[tuple[str, int], FloatArray] = {}

    def _decoded(self, cand: ContextCandidates) -> FloatArray:
        key = (cand.context, len(cand.bank))
        if key not in self._decoded_cache:
            self._decoded_cache[key] = np.asarray(self.decode(cand.bank.vectors), dtype=np.float64)
        return self._decoded_cache[key]

    def _window(
        self,
        cand: ContextCandidates,
        since: float,
        until: float,
        previous: str,
        following: str,
    ) -> FloatArray | None:
        bank = cand.bank
        if len(bank) == 0:
            return None
        p = self.params
        h = p.horizon_s
        same_prev = np.array(bank.previous) == previous
        same_next = np.array(bank.following) == following
        if p.steady_fallback:
            # An entry (exit) learned next to another context says nothing about this one: take
            # a window away from that boundary and let the acceleration limit shape the change.
            want_since = np.where(same_prev, min(since, h), h)
            want_until = np.where(same_next, min(until, h), h)
        else:
            want_since = np.full(len(bank), min(since, h))
            want_until = np.full(len(bank), min(until, h))
        cost = np.abs(np.minimum(bank.since, h) - want_since) + np.abs(
            np.minimum(bank.until, h) - want_until
        )
        cost += p.boundary_cost * (~same_prev) + p.boundary_cost * (~same_next)
        decoded = self._decoded(cand)
        k, n_keep = p.neighbours(len(set(bank.trial)))
        k = min(k, len(bank))
        near = np.argsort(cost, kind="stable")[:k]
        if p.steady_fallback and p.envelope:
            matched = (same_prev[near] | (since >= h)) & (same_next[near] | (until >= h))
            if not matched.any():
                return np.asarray(decoded[near].max(axis=0), dtype=np.float64)
        z = bank.vectors[near]
        centroid = z.mean(axis=0)
        keep = near[np.argsort(np.linalg.norm(z - centroid, axis=1), kind="stable")][
            : min(n_keep, k)
        ]
        windows = decoded[keep]
        if p.align:
            windows = self._aligned(windows, bank, keep, since, until, same_prev, same_next)
        return np.asarray(windows.mean(axis=0), dtype=np.float64)

    def _aligned(
        self,
        windows: FloatArray,
        bank: EmbeddingBank,
        rows: IntArray,
        since: float,
        until: float,
        same_prev: BoolArray,
        same_next: BoolArray,
    ) -> FloatArray:
        """Each window shifted (edges held) so the boundary it was matched on lines up.

        Near the end of the run it is the exit (``until``), else near its start the entry
        (``since``); a window matched on neither stays as it is.
        """
        h, dt = self.params.horizon_s, self.model.dt
        length = windows.shape[1]
        out = np.empty_like(windows)
        for j, row in enumerate(rows):
            shift = 0
            if until < h and same_next[row] and (until <= since or not same_prev[row]):
                shift = round((bank.until[row] - until) / dt)
            elif since < h and same_prev[row]:
                shift = round((since - bank.since[row]) / dt)
            if abs(shift) > self.params.max_shift:
                shift = 0  # a far place is not this one moved a little
            idx = np.clip(np.arange(length) + shift, 0, length - 1)
            out[j] = windows[j, idx]
        return out

    def profile(
        self,
        segments: Sequence[tuple[str, float]],
        *,
        max_speed: float | None = None,
        max_acceleration: float | None = None,
        start_speed: float | None = None,
        end_speed: float | None = None,
    ) -> ReplayedProfile:
        """The replayed profile of ``[(context, seconds), ...]``.

        With ``max_acceleration`` (m/s^2) the profile is also held to the robot's acceleration
        limit (only ever lowered: a forward and a backward pass), starting from ``start_speed``
        and ending at ``end_speed`` when given (0 for a robot that starts and ends at rest).

        Raises
        ------
        InputError
            For an empty sequence, a negative or non-finite duration, or a bad ``max_speed``.
        """
        if not segments:
            raise InputError("no contexts to replay", source="contexts")
        if max_speed is not None and not (math.isfinite(max_speed) and max_speed > 0):
            raise InputError(f"max speed must be > 0, got {max_speed}", source="max_speed")
        dt = self.model.dt
        length, stride = self.model.window.length, self.model.window.stride
        counts = []
        for c, seconds in segments:
            if not (math.isfinite(seconds) and seconds >= 0):
                raise InputError(f"duration of {c!r} must be >= 0, got {seconds}", source=c)
            counts.append(round(seconds / dt))
        n = sum(counts)
        acc = np.zeros(n + length)
        wsum = np.zeros(n + length)
        weight = _hann(length)
        contexts: list[str] = []
        caps = np.full(n, np.inf)
        unknown: list[str] = []
        top = max_speed if max_speed is not None else math.inf
        start = 0
        words = [c.strip().lower() for c, _ in segments]
        for j, (word, count) in enumerate(zip(words, counts, strict=True)):
            cand = self.retriever.candidates(word)
            cap = min(top, cand.speed_limit if cand.speed_limit is not None else math.inf)
            caps[start : start + count] = cap
            contexts += [word] * count
            previous = words[j - 1] if j > 0 else ""
            following = words[j + 1] if j + 1 < len(words) else ""
            if len(cand.bank) == 0:
                unknown.append(word)
            offsets = list(range(0, count, stride))
            if j == len(words) - 1 and count >= length:
                # The profile's last window ends with it, as the demonstrations' last ones do.
                offsets = sorted({min(o, count - length) for o in offsets} | {count - length})
            for off in offsets:
                a = start + off
                values = self._window(cand, off * dt, (count - off) * dt, previous, following)
                if values is None:
                    fill = cap if math.isfinite(cap) else float(self.model.v_scale)
                    values = np.full(length, fill)
                acc[a : a + length] += weight * values
                wsum[a : a + length] += weight
            start += count
        v = np.divide(acc[:n], wsum[:n], out=np.zeros(n), where=wsum[:n] > 0)
        v = np.clip(v, 0.0, caps)
        if max_acceleration is not None:
            v = accel_limited(v, max_acceleration * dt, start=start_speed, end=end_speed)
        return ReplayedProfile(
            t=np.arange(n, dtype=np.float64) * dt,
            v=v,
            context=tuple(contexts),
            dt=dt,
            unknown=tuple(dict.fromkeys(unknown)),
        )


def accel_limited(
    v: FloatArray, dv: float, *, start: float | None = None, end: float | None = None
) -> FloatArray:
    """``v`` lowered where it changes by more than ``dv`` per sample (from ``start``, to ``end``).

    Examples
    --------
    >>> accel_limited(np.array([1.0, 1.0, 1.0, 1.0]), 0.25, start=0.0, end=0.0).tolist()
    [0.0, 0.25, 0.25, 0.0]
    """
    out = v.astype(np.float64, copy=True)
    if start is not None and len(out):
        out[0] = min(out[0], start)
    for k in range(1, len(out)):
        out[k] = min(out[k], out[k - 1] + dv)
    if end is not None and len(out):
        out[-1] = min(out[-1], end)
    for k in range(len(out) - 2, -1, -1):
        out[k] = min(out[k], out[k + 1] + dv)
    return out


def evaluate(
    replayer: Replayer,
    trials: Sequence[Trial],
    *,
    max_speed: float | None = None,
    max_acceleration: float | None = None,
) -> dict[str, float | int]:
    """RMSE and MAE (m/s) of the profiles replayed for each trial's own context sequence.

    With ``max_acceleration`` the robot is taken to start and end each trial at rest.
    """
    errors = []
    rest = 0.0 if max_acceleration is not None else None
    for trial in trials:
        prof = replayer.profile(
            trial.context_durations(),
            max_speed=max_speed,
            max_acceleration=max_acceleration,
            start_speed=rest,
            end_speed=rest,
        )
        m = min(len(prof.v), len(trial.v))
        errors.append(prof.v[:m] - trial.v[:m])
    e = np.concatenate(errors) if errors else np.zeros(0)
    if not len(e):
        return {"rmse": math.nan, "mae": math.nan, "samples": 0}
    return {
        "rmse": float(np.sqrt(np.mean(e**2))),
        "mae": float(np.mean(np.abs(e))),
        "samples": len(e),
    }


@dataclass(frozen=True)
class _PathProfile:
    s: FloatArray
    v: FloatArray
    known: BoolArray


class ReplaySpeedSource:
    """A replayed profile as the planner's ``SpeedSource``: ``(robot, cell, s_m) -> m/s | None``.

    Built for known paths (``paths[robot]``: its cells in order) and a per-cell context lookup
    ``context_of(cell) -> label | None``. Each run of cells of one context becomes a segment
    whose duration is chosen so that the replayed profile covers the run's length (the robot
    drives through cell centres ``resolution`` metres apart); the call returns the mean
    replayed speed over the cell (half a cell either side of ``s_m``), ``None`` where the cell
    has no context, no stored embeddings, or the robot is unknown.
    """

    def __init__(
        self,
        replayer: Replayer,
        paths: Mapping[str, Sequence[Cell]],
        context_of: Callable[[Cell], str | None],
        *,
        resolution: float,
        max_speed: float | None = None,
    ) -> None:
        if not (math.isfinite(resolution) and resolution > 0):
            raise InputError(f"resolution must be > 0, got {resolution}", source="resolution")
        self.replayer = replayer
        self.resolution = resolution
        self.context_of = context_of
        self._profiles = {
            robot: self._build(list(cells), max_speed) for robot, cells in paths.items()
        }

    def _build(self, cells: list[Cell], max_speed: float | None) -> _PathProfile:
        merged = [Cell(*c) for i, c in enumerate(cells) if i == 0 or cells[i - 1] != c]
        xy = np.array([(float(c[1]), -float(c[0])) for c in merged]) * self.resolution
        steps = np.hypot(*np.diff(xy, axis=0).T) if len(xy) > 1 else np.zeros(0)
        s_vertex = np.concatenate([[0.0], np.cumsum(steps)])
        labels = [self.context_of(c) for c in merged]
        # Runs of one context, as arc-length spans between the midpoints around them.
        runs: list[tuple[str | None, float, float]] = []
        for i, lab in enumerate(labels):
            a = 0.0 if i == 0 else 0.5 * (s_vertex[i - 1] + s_vertex[i])
            b = s_vertex[-1] if i == len(labels) - 1 else 0.5 * (s_vertex[i] + s_vertex[i + 1])
            if runs and runs[-1][0] == lab:
                runs[-1] = (lab, runs[-1][1], b)
            else:
                runs.append((lab, a, b))
        segments = [((lab or ""), b - a) for lab, a, b in runs]
        durations = [self._guess(lab, length) for lab, length in segments]
        profile = None
        for _ in range(3):  # fit the durations to the lengths
            profile = self.replayer.profile(
                [(lab or "", d) for (lab, _), d in zip(segments, durations, strict=True)],
                max_speed=max_speed,
            )
            dist = profile.distance()
            bounds = np.cumsum([0, *(round(d / profile.dt) for d in durations)])
            new = []
            for j, ((_, length), d) in enumerate(zip(segments, durations, strict=True)):
                covered = float(dist[min(bounds[j + 1], len(dist) - 1)] - dist[bounds[j]])
                new.append(d * length / covered if covered > 1e-6 else d)
            durations = [min(max(d, profile.dt), 3600.0) for d in new]
        assert profile is not None
        known = np.array([c not in profile.unknown and c != "" for c in profile.context])
        return _PathProfile(profile.distance(), profile.v, known)

    def _guess(self, label: str, length: float) -> float:
        cand = self.replayer.retriever.candidates(label) if label else None
        speed = self.replayer.model.v_scale / 2
        if cand is not None and len(cand.bank):
            speed = max(float(self.replayer.decode(cand.bank.vectors).mean()), 0.05)
        return max(length / speed, self.replayer.model.dt)

    def __call__(self, robot: str, cell: Cell, s_m: float) -> float | None:
        prof = self._profiles.get(robot)
        if prof is None or self.context_of(cell) is None:
            return None
        lo, hi = s_m - 0.5 * self.resolution, s_m + 0.5 * self.resolution
        inside = (prof.s >= lo) & (prof.s <= hi)
        if not inside.any():
            inside = np.zeros(len(prof.s), dtype=bool)
            inside[int(np.clip(np.searchsorted(prof.s, s_m), 0, len(prof.s) - 1))] = True
        if not prof.known[inside].any():
            return None
        value = float(prof.v[inside & prof.known].mean())
        return value if value > 0 else None
