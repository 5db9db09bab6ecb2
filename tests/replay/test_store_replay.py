"""Embeddings in the store, retrieval by context, replay, the SpeedSource hook, rosbag2 export."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from kg import OxigraphStore, ensure_ontology
from kg.grid import Cell, GridFrame
from kg.terms import IRI
from kg.trajectory import RobotParams
from ontology.errors import InputError
from ontology.namespaces import INTERO
from planner.plan import TimedPath
from planner.velocity import time_parametrise
from replay.errors import ReplayError
from replay.log import Trial
from replay.model import EmbeddingBank, VelocityModel
from replay.replay import (
    ReplayedProfile,
    Replayer,
    ReplayParams,
    ReplaySpeedSource,
    accel_limited,
    evaluate,
)
from replay.rosbag import read_twist_bag, write_twist_bag
from replay.store import (
    GRAPH_REPLAY,
    ContextCandidates,
    StoreRetriever,
    model_iri,
    register_model,
    terrain_of,
)


def test_terrain_lookup_uses_the_store_labels(replay_store: OxigraphStore) -> None:
    assert terrain_of(replay_store, "mud") == (IRI(INTERO.Mud), 0.3)
    assert terrain_of(replay_store, "Muddy")[0] == IRI(INTERO.Mud)
    assert terrain_of(replay_store, "handover") == (None, None)


def test_retrieval_by_context(replay_store: OxigraphStore, small_model: VelocityModel) -> None:
    ret = StoreRetriever(replay_store, small_model)
    bank = small_model.bank
    mud = ret.candidates("mud")
    assert set(mud.bank.context) == {"mud"}
    assert len(mud.bank) == bank.context.count("mud")
    assert mud.speed_limit == pytest.approx(0.3)
    rows = [i for i, c in enumerate(bank.context) if c == "mud"]
    np.testing.assert_allclose(mud.bank.vectors, bank.vectors[rows])
    # found through the terrain type's labels, too
    assert ret.candidates("muddy ground").bank.trial == mud.bank.trial
    assert ret.candidates("handover").speed_limit is None
    assert len(ret.candidates("handover").bank) == bank.context.count("handover")
    nothing = ret.candidates("pothole")
    assert len(nothing.bank) == 0 and nothing.speed_limit == pytest.approx(0.2)


def test_registering_again_replaces(
    replay_store: OxigraphStore, small_model: VelocityModel, tmp_path: Path
) -> None:
    before = replay_store.count(graph=GRAPH_REPLAY)
    register_model(replay_store, small_model, tmp_path / "again.vectors.npz")
    assert replay_store.count(graph=GRAPH_REPLAY) == before
    # one VelocityEmbedding per training window, 6 or 7 statements each
    assert len(small_model.bank) * 6 < before < len(small_model.bank) * 7 + 3


def test_unknown_model_is_an_error(small_model: VelocityModel) -> None:
    store = OxigraphStore()
    ensure_ontology(store)
    with pytest.raises(ReplayError, match="train"):
        StoreRetriever(store, small_model)


def test_replay_follows_the_context_and_its_limits(
    replay_store: OxigraphStore, small_model: VelocityModel, demo: Trial
) -> None:
    replayer = Replayer(small_model, StoreRetriever(replay_store, small_model))
    prof = replayer.profile([("paved", 4.0), ("mud", 6.0), ("paved", 3.0)], max_speed=1.0)
    assert len(prof.v) == 130 and prof.context[40] == "mud"
    mud = prof.v[np.array(prof.context) == "mud"]
    paved = prof.v[:40]
    assert mud.max() <= 0.3 + 1e-9  # the store's limit for mud
    assert 0.1 < mud[-30:].mean() < 0.3  # the supervisor's ~0.2 m/s
    assert paved.max() > 0.7
    # stitched without jumps inside a context (at its start the mud limit may clip)
    jumps = np.abs(np.diff(prof.v))
    inside = np.ones(len(jumps), dtype=bool)
    inside[[39, 99]] = False
    assert jumps[inside].max() < 0.1
    limited = replayer.profile(
        [("paved", 4.0)], max_speed=0.5, max_acceleration=0.5, start_speed=0.0, end_speed=0.0
    )
    assert limited.v.max() <= 0.5 and limited.v[0] == 0.0 and limited.v[-1] == 0.0
    assert np.abs(np.diff(limited.v)).max() <= 0.05 + 1e-9
    unknown = replayer.profile([("pothole", 2.0)])
    assert unknown.unknown == ("pothole",) and np.allclose(unknown.v, 0.2)
    with pytest.raises(InputError):
        replayer.profile([])
    with pytest.raises(InputError):
        replayer.profile([("mud", -1.0)])


def test_replay_of_the_training_trial_is_close(
    replay_store: OxigraphStore, small_model: VelocityModel, demo: Trial
) -> None:
    replayer = Replayer(small_model, StoreRetriever(replay_store, small_model))
    result = evaluate(replayer, [demo], max_speed=1.0, max_acceleration=0.5)
    assert result["samples"] == len(demo)
    assert result["rmse"] < 0.1  # the per-context mean is ~0.17 here


class _Windows:
    """Candidates whose vectors are velocity windows themselves (decoded by the identity)."""

    def __init__(self, bank: EmbeddingBank) -> None:
        self.bank = bank

    def candidates(self, context: str) -> ContextCandidates:
        rows = [i for i, c in enumerate(self.bank.context) if c == context]
        return ContextCandidates(context, self.bank.rows(rows), None)


def _paved_bank(length: int) -> EmbeddingBank:
    """Four paved windows learned between mud and ramp, two ramping, two steady (1.0 m/s)."""
    ramp = np.linspace(0.4, 1.0, length)
    vectors = np.stack([ramp, ramp[::-1], np.full(length, 1.0), np.full(length, 0.98)])
    return EmbeddingBank(
        vectors=vectors,
        trial=("a", "a", "b", "b"),
        index=(0, 1, 2, 3),
        context=("paved",) * 4,
        since=np.array([0.0, 2.0, 1.0, 1.2]),
        until=np.array([2.0, 0.0, 1.2, 1.0]),
        previous=("mud",) * 4,
        following=("ramp",) * 4,
    )


def test_steady_fallback_takes_the_upper_envelope(small_model: VelocityModel) -> None:
    # Wanted: paved between gravel and handover, which no stored window saw: each sample is the
    # most any of the k nearest reached (a transition only lowers the speed).
    bank = _paved_bank(small_model.window.length)
    params = ReplayParams(k=4, keep=2)
    env = Replayer(small_model, _Windows(bank), params=params, decode=lambda x: x)
    mean = Replayer(
        small_model,
        _Windows(bank),
        params=dataclasses.replace(params, envelope=False),
        decode=lambda x: x,
    )
    cand = env.retriever.candidates("paved")
    got = env._window(cand, 1.0, 1.0, "gravel", "handover")
    assert got is not None
    np.testing.assert_allclose(got, bank.vectors.max(axis=0))
    averaged = mean._window(cand, 1.0, 1.0, "gravel", "handover")
    assert averaged is not None and np.all(averaged <= got + 1e-12)
    np.testing.assert_allclose(averaged, 0.99)  # the two nearest the centroid: the steady ones
    # next to boundaries the windows did see, they are averaged as before
    same = env._window(cand, 1.0, 1.0, "mud", "ramp")
    assert same is not None
    np.testing.assert_allclose(same, averaged)


def test_neighbours_are_aligned_on_the_boundary_they_matched(small_model: VelocityModel) -> None:
    bank = _paved_bank(small_model.window.length)
    params = ReplayParams(max_shift=4)
    rep = Replayer(small_model, _Windows(bank), params=params, decode=lambda x: x)
    ramp = bank.vectors[0]
    same = np.ones(4, dtype=bool)
    rows = np.array([0, 0, 0])
    # wanted 0.2 s later after the entry than row 0 was learned: read 2 samples further on
    got = rep._aligned(bank.vectors[rows], bank, rows, 0.2, 9.0, same, same)
    np.testing.assert_allclose(got[0], np.concatenate([ramp[2:], [ramp[-1]] * 2]))
    # near the exit row 1 (0 s left) is read as if it ended 0.3 s later
    got = rep._aligned(bank.vectors[[1]], bank, np.array([1]), 3.0, 0.3, same, same)
    np.testing.assert_allclose(got[0], np.concatenate([[ramp[-1]] * 3, ramp[::-1][:-3]]))
    # more than max_shift apart: not moved
    got = rep._aligned(bank.vectors[[0]], bank, np.array([0]), 1.0, 9.0, same, same)
    np.testing.assert_allclose(got[0], ramp)


def test_accel_limited_only_lowers() -> None:
    v = np.array([0.0, 1.0, 1.0, 0.2, 1.0])
    out = accel_limited(v, 0.3)
    assert np.all(out <= v) and np.abs(np.diff(out)).max() <= 0.3 + 1e-12


def test_speed_source_plugs_into_the_planner(
    replay_store: OxigraphStore, small_model: VelocityModel
) -> None:
    replayer = Replayer(small_model, StoreRetriever(replay_store, small_model))
    cells = [Cell(0, c) for c in range(24)]
    zone = {c: ("mud" if 8 <= c.col < 16 else "paved") for c in cells}
    source = ReplaySpeedSource(
        replayer, {"amr1": cells}, lambda cell: zone.get(Cell(*cell)), resolution=0.5
    )
    assert source("amr1", Cell(10, 10), 5.0) is None  # a cell with no context
    assert source("other", Cell(0, 10), 5.0) is None  # a robot it has no path for
    mud = source("amr1", Cell(0, 12), 6.0)
    paved = source("amr1", Cell(0, 3), 1.5)
    assert mud is not None and paved is not None and mud <= 0.3 < paved
    frame = GridFrame(rows=1, cols=24, resolution=0.5)
    robot = RobotParams(id="amr1", max_speed=1.0)
    path = TimedPath(
        robot="amr1", params=robot, cells=tuple(cells), times=tuple(0.5 * i for i in range(24))
    )
    plain = time_parametrise(path, robot, frame)
    replayed = time_parametrise(path, robot, frame, speed_source=source)
    in_mud = (replayed.s > 4.5) & (replayed.s < 7.5)
    assert replayed.v[in_mud].max() <= 0.3 + 1e-6
    assert replayed.arrival_time > plain.arrival_time + 5.0


def test_rosbag_export_reads_back(tmp_path: Path) -> None:
    prof = ReplayedProfile(
        t=np.arange(30) * 0.1, v=np.linspace(0.0, 0.6, 30), context=("mud",) * 30, dt=0.1
    )
    yaw = np.linspace(-0.2, 0.2, 30)
    bag = write_twist_bag(prof, tmp_path / "bag", yaw_rate=yaw, start_ns=1_000)
    assert (bag / "metadata.yaml").exists()
    stamps, linear, angular = read_twist_bag(bag)
    np.testing.assert_array_equal(stamps, 1_000 + np.arange(30) * 100_000_000)
    np.testing.assert_allclose(linear, prof.v)
    np.testing.assert_allclose(angular, yaw)
    assert read_twist_bag(bag, topic="/other")[0].size == 0
    with pytest.raises(InputError, match="exists"):
        write_twist_bag(prof, bag)
    with pytest.raises(InputError):
        read_twist_bag(tmp_path)


def test_profile_document_round_trip(
    replay_store: OxigraphStore, small_model: VelocityModel
) -> None:
    replayer = Replayer(small_model, StoreRetriever(replay_store, small_model))
    prof = replayer.profile([("gravel", 2.0)])
    doc = prof.document(model=str(model_iri(small_model)))
    back = ReplayedProfile.from_document(type(doc).model_validate_json(doc.model_dump_json()))
    np.testing.assert_allclose(back.v, prof.v, atol=1e-4)
    with pytest.raises(ValueError, match="same length"):
        type(doc).model_validate({"dt": 0.1, "t": [0.0], "v": [], "context": []})
