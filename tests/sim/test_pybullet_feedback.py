"""The twin closes the loop (DIRECT): text -> store -> plan -> twin -> dissonance -> store -> plan.

Run 1: amr2 crosses the drop zone (gravel, 0.8 m/s) on a plan made with the store's knowledge; a
scripted supervisor, who sees mud on a stretch of it, slows the robot there to walking pace
(0.3 m/s) and says why ("The drop zone is deep mud after the rain ..."). The twin's run writes the
intervention and the dissonance event it caused (PROV-O: ``prov:wasInfluencedBy`` the
intervention, ``prov:wasGeneratedBy`` the run) into the store; ingestion turns the text into a
mud fact on the drop zone. Run 2, the same scenario: the plan cites the fact, leaves the mud the
shortest way at mud's 0.3 m/s speed limit and goes round it, and the same supervisor rule -- slow
it to 0.3 m/s where it is faster on the mud -- has nothing to do: the dissonance falls.
"""

from __future__ import annotations

import datetime as dt
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from kg import IRI, OxigraphStore, ensure_ontology
from planner.plan import Plan
from service.schemas import parse_model
from service.schemas.plan import PlanRequest
from service.schemas.simulate import SimulateRequest
from service.settings import Settings
from service.usecases.ingest import Ingestor
from service.usecases.plan import plan
from service.usecases.simulate import simulate
from sim.shared_control import HumanInput, HumanInputs

pytestmark = pytest.mark.sim

REPO = Path(__file__).resolve().parents[2]
SITE = "https://example.org/site/riverside#riverside"
START, GOAL = (10, 84), (10, 110)  # across the drop zone (gravel), amr2's own parking strip
MUD = {(r, c) for r in range(8, 13) for c in range(94, 101)}  # what the supervisor sees
WALKING = 0.3  # m/s: what the supervisor wants on the mud
TEXT = "The drop zone is deep mud after the rain, the wheels dig in - slow down to walking pace."
DROP_ZONE = "https://example.org/site/riverside#dropZone"
DROP_ZONE_CELLS = {(r, c) for r in range(4, 19) for c in range(80, 113)}  # its stored region
RUN1 = dt.datetime(2026, 5, 4, 9, 0, tzinfo=dt.UTC)


@pytest.fixture(scope="module")
def store() -> Iterator[OxigraphStore]:
    st = OxigraphStore()
    ensure_ontology(st)
    for path in sorted((REPO / "examples" / "site").glob("*.ttl")):
        st.load(path)
    yield st
    st.close()


def _plan(st: OxigraphStore) -> Plan:
    req = parse_model(
        PlanRequest,
        {"site": SITE, "start": list(START), "goal": list(GOAL), "robot": "amr2"},
        source="test",
    )
    return plan(lambda: st, req)


def _stretches(
    doc: Plan, cells: set[tuple[int, int]] | None = None
) -> list[tuple[float, float, float]]:
    """``(t, t_next, v)`` of every stretch of the plan between two cells (of ``cells``)."""
    (r,) = doc.robots
    out = []
    for k in range(len(r.cells) - 1):
        a, b = (r.cells[k].row, r.cells[k].col), (r.cells[k + 1].row, r.cells[k + 1].col)
        if cells is None or (a in cells and b in cells):
            t0, t1 = float(r.times[k]), float(r.times[k + 1])
            dist = 0.5 * float(np.hypot(b[0] - a[0], b[1] - a[1]))
            out.append((t0, t1, dist / max(t1 - t0, 1e-9)))
    return out


def _supervisor(doc: Plan) -> HumanInputs:
    """Slow the robot to walking pace while it is on the mud faster than that (equal pooling
    weights: an increment of twice the difference)."""
    fast = [(t0, t1, v) for t0, t1, v in _stretches(doc, MUD) if v > WALKING + 0.05]
    if not fast:
        return HumanInputs()
    t0, t1 = fast[0][0], fast[-1][1]
    v = max(v for _, _, v in fast)
    return HumanInputs(
        inputs=(
            HumanInput(
                robot="amr2",
                t=t0,
                duration=t1 - t0,
                increment=2 * (WALKING - v),
                text=TEXT,
                author="Tom Okafor (ground-works supervisor)",
                id="rr-twin-mud-001",
            ),
        )
    )


def _run(st: OxigraphStore, doc: Plan, human: HumanInputs, start: dt.datetime) -> Any:
    from sim.pybullet.backend import PybulletBackend

    req = parse_model(
        SimulateRequest,
        {
            "plan": doc,
            "human": human,
            "site": SITE,
            "backend": "pybullet",
            "start_time": start,
            "label": "twin feedback test",
        },
        source="test",
    )
    _, summary = simulate(lambda: st, req, plots=False, backend=PybulletBackend())
    return summary


def test_a_second_run_plans_with_what_the_first_taught(store: OxigraphStore) -> None:
    first = _plan(store)
    crossing = _stretches(first, MUD)
    assert crossing and max(v for *_, v in crossing) > 0.6  # run 1 crosses the mud briskly
    human = _supervisor(first)
    assert len(human.inputs) == 1 and human.inputs[0].increment < -0.5
    s1 = _run(store, first, human, RUN1)
    assert not s1.collisions
    assert s1.dissonance["events"] >= 1 and s1.dissonance["peak"] > 0.1
    (iv,) = s1.store["interventions"]

    # in the store: the intervention at its place, the dissonance event it caused, the run
    links = store.select(
        """PREFIX intero: <https://w3id.org/intero/ns#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?event ?run ?place WHERE {
          $iv a intero:Intervention ; prov:atLocation ?place .
          ?event a intero:DissonanceEvent ; prov:wasInfluencedBy $iv ; prov:wasGeneratedBy ?run .
        }""",
        {"iv": IRI(iv)},
    ).python_rows()
    assert links and {str(r["run"]) for r in links} == {s1.store["run"]}

    # the rationale through ingestion: a mud fact on the intervention's place
    ingestor = Ingestor(lambda: store, spacy_models=Settings().spacy_models, embedding_model=None)
    results = ingestor.pending(site=SITE)
    facts = [f for r in results for f in r.extraction.facts if str(f.object).endswith("#Mud")]
    assert [str(f.subject) for f in facts] == [DROP_ZONE]

    # run 2, the same scenario: the plan knows the mud and keeps to its speed limit there
    second = _plan(store)
    (mud_fact,) = store.select(
        """PREFIX rdf: <http://www.w3.org/1999/02/22-rdf-syntax-ns#>
        PREFIX intero: <https://w3id.org/intero/ns#>
        PREFIX prov: <http://www.w3.org/ns/prov#>
        SELECT ?fact WHERE { ?fact rdf:object intero:Mud ; prov:wasDerivedFrom $iv }""",
        {"iv": IRI(iv)},
    ).python_rows()
    assert str(mud_fact["fact"]) in second.knowledge.facts
    assert str(mud_fact["fact"]) not in first.knowledge.facts
    # the whole drop zone is mud now: the plan leaves it the shortest way at mud's 0.3 m/s speed
    # limit, goes round it outside and comes back in to the goal, where run 1 crossed it at
    # 0.8 m/s (gravel's limit)
    in_zone = _stretches(second, DROP_ZONE_CELLS)
    assert in_zone and max(v for *_, v in in_zone) <= 0.3 + 0.005  # times have 1 ms steps
    assert max(v for *_, v in _stretches(first, DROP_ZONE_CELLS)) > 0.6
    assert not _stretches(second, MUD)  # round what the supervisor saw
    assert (second.robots[0].arrival or 0.0) > (first.robots[0].arrival or 0.0)  # mud costs time
    human2 = _supervisor(second)
    s2 = _run(store, second, human2, RUN1 + dt.timedelta(hours=1))
    assert not s2.collisions
    assert s2.dissonance["peak"] < s1.dissonance["peak"]
    assert s2.dissonance["mean"] < s1.dissonance["mean"]
