"""The scripted supervisor: it reacts to what the robots do against the hidden truth, and to
nothing else (no store reaches it)."""

from __future__ import annotations

import ast
import inspect
import itertools
import json
from pathlib import Path

import pytest

from kg.grid import GridFrame, Pose
from ontology.errors import InputError
from sim.backend import RobotState
from sim.shared_control import SharedControlParams, blend
from sim.supervisor import (
    PHRASES,
    HiddenTruth,
    ScriptedSupervisor,
    SupervisorParams,
    TruthArea,
    load_phrase_bank,
    load_truth,
)

ROOT = Path(__file__).resolve().parents[2]
FRAME = GridFrame(rows=20, cols=40, resolution=0.5, origin=(0.0, 0.0))
MUD = TruthArea(name="mud", kind="slow", rows=(5, 9), cols=(10, 19), max_speed=0.3, phrases="mud")
DEBRIS = TruthArea(
    name="debris", kind="keep_out", rows=(5, 9), cols=(30, 33), phrases="debris", mark_radius_m=2
)
TRUTH = HiddenTruth(site="https://example.org/s#s", author="tester", areas=(MUD, DEBRIS))
DT = 0.1


def _state(col: float, v: float, row: int = 7) -> RobotState:
    c = FRAME.center((row, 0))
    return RobotState(Pose(col * FRAME.resolution + FRAME.resolution / 2, c.y, 0.0), 0.0, v, 0.0)


def _drive(
    sup: ScriptedSupervisor, cols: list[float], v: float, robot: str = "r1", *, obey: bool = True
) -> None:
    """The robot at ``cols`` with own speed ``v``; with ``obey`` it executes the pooled speed."""
    for k, col in enumerate(cols):
        t = k * DT
        u = sup.increment_at(robot, t) if obey else 0.0
        sup.observe(t, {robot: _state(col, blend(v, u, SharedControlParams(), v_max=1.0))})


def _sup(**kw: float) -> ScriptedSupervisor:
    return ScriptedSupervisor(TRUTH, FRAME, {"r1": 0.3}, params=SupervisorParams(**kw))


def test_too_fast_in_the_mud_gets_one_correction_after_the_reaction_delay() -> None:
    sup = _sup(reaction_s=1.0, correction_s=2.0, release_s=1.0)
    sup.controller("r1", SharedControlParams(), v_max=1.0)
    # 0.5 m/s through the mud (cols 10-19) and on to col 26, one sample every 0.1 s
    cols = [8 + 0.1 * k for k in range(180)]
    _drive(sup, cols, 0.5)
    inputs = sup.inputs()
    assert len(inputs) == 1
    h = inputs[0]
    first_inside = next(
        k for k, c in enumerate(cols) if FRAME.cell_of(*_state(c, 0).pose[:2]).col >= 10
    )
    assert h.t == pytest.approx(first_inside * DT + 1.0, abs=DT + 1e-9)
    # the pooled velocity is brought to aim * 0.3 m/s or below: 0.5 + 0.5 * u <= 0.24
    assert blend(0.5, h.increment, SharedControlParams(), v_max=1.0) <= 0.8 * 0.3 + 1e-9
    assert h.increment == pytest.approx(round(h.increment / 0.05) * 0.05)
    assert h.text is not None and "0.3" in h.text
    assert h.author == "tester"
    # held while inside, released 1 s after the robot left the mud
    left = max(k for k, c in enumerate(cols) if FRAME.cell_of(*_state(c, 0).pose[:2]).col <= 19)
    assert h.end == pytest.approx(left * DT + 1.0 + DT, abs=2 * DT)


def test_no_correction_at_a_safe_speed_outside_or_shorter_than_the_reaction() -> None:
    sup = _sup()
    _drive(sup, [12.0] * 50, 0.3)  # in the mud, within tolerance
    _drive(sup, [25.0] * 50, 1.0)  # fast but on open ground
    assert sup.inputs() == ()
    sup = _sup(reaction_s=1.0)
    _drive(sup, [12.0] * 9, 0.6)  # too fast, but for 0.8 s only
    assert sup.inputs() == ()


def test_keep_out_triggers_near_the_hazard_with_a_marked_radius() -> None:
    sup = _sup(reaction_s=0.5)
    sup.controller("r1", SharedControlParams(), v_max=1.0)
    _drive(sup, [20 + 0.1 * k for k in range(110)], 0.8)  # towards the debris at col 30
    inputs = sup.inputs()
    assert len(inputs) >= 1
    answer = sup.rationale(0)
    assert answer.area == "debris" and answer.radius_m == 2
    # triggered on approach: within the robot's radius plus the margin of the box, not far away
    assert DEBRIS.distance_m(answer.pose, FRAME) <= 0.3 + 0.25 + 0.8 * 0.5 + 1e-9
    assert "keep out" in answer.text.lower()
    with pytest.raises(InputError):
        sup.rationale(len(inputs))


def test_still_too_fast_under_a_correction_pushes_harder() -> None:
    sup = _sup(reaction_s=0.5, correction_s=10.0)
    sup.controller("r1", SharedControlParams(), v_max=1.0)
    _drive(sup, [12.0] * 12, 0.8, obey=False)  # it ignores the correction: another one
    inputs = sup.inputs()
    assert len(inputs) == 2
    assert inputs[1].increment < inputs[0].increment < 0


def test_the_controller_applies_the_pooling_law_with_the_increment() -> None:
    sup = _sup(reaction_s=0.2)
    hook = sup.controller("r1", SharedControlParams(), v_max=1.0)
    assert hook is not None
    _drive(sup, [12.0] * 5, 0.6)
    (h,) = sup.inputs()
    c = hook(h.t + 0.05, 0.6)
    assert c.increment == pytest.approx(h.increment)
    assert c.velocity == pytest.approx(blend(0.6, h.increment, SharedControlParams(), v_max=1.0))
    assert hook(0.0, 0.6).velocity == 0.6  # before the reaction: the robot's own velocity


def test_wording_varies_between_corrections() -> None:
    sup = _sup(reaction_s=0.2, correction_s=0.3, release_s=0.1)
    sup.controller("r1", SharedControlParams(), v_max=1.0)
    t = 0.0
    for _ in range(8):  # in and out of the mud eight times
        for col in [12.0] * 10 + [25.0] * 10:
            u = sup.increment_at("r1", t)
            sup.observe(t, {"r1": _state(col, blend(0.6, u, SharedControlParams(), v_max=1.0))})
            t += DT
    texts = [h.text for h in sup.inputs()]
    assert len(texts) == 8
    assert all(a != b for a, b in itertools.pairwise(texts))
    assert len(set(texts)) >= 3


def test_the_policy_sees_no_store() -> None:
    """Its policy can depend only on the robots and the truth: nothing of the store, the NLP
    or the planner's knowledge reaches the module or its constructor."""
    params = inspect.signature(ScriptedSupervisor).parameters
    assert set(params) == {"truth", "frame", "radii", "params", "bank", "id_prefix"}
    src = Path(inspect.getfile(ScriptedSupervisor)).read_text(encoding="utf-8")
    imported = set()
    for node in ast.walk(ast.parse(src)):
        if isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module)
        elif isinstance(node, ast.Import):
            imported.update(a.name for a in node.names)
    assert not {m for m in imported if m.startswith(("kg.store", "kg.compile", "nlp", "replay"))}
    assert not any(m.startswith("planner") and m != "planner.velocity" for m in imported)


def test_only_the_supervisor_is_given_the_truth() -> None:
    """Outside tests, the hidden-truth files are read by ``load_truth`` in the episodes use case
    and handed to the supervisor (and the report, after the run) only."""
    readers = []
    for py in ROOT.glob("*/**/*.py"):
        if py.parts[len(ROOT.parts)] in {"tests", ".venv", "bench"}:
            continue
        text = py.read_text(encoding="utf-8")
        if "load_truth(" in text:
            readers.append(py.relative_to(ROOT).as_posix())
    assert sorted(readers) == ["service/usecases/episodes.py", "sim/supervisor.py"]
    for pkg in ("planner", "nlp", "kg", "replay", "ontology"):
        for py in (ROOT / pkg).rglob("*.py"):
            assert "sim.supervisor" not in py.read_text(encoding="utf-8"), py


def test_the_phrase_bank_is_not_the_nlp_test_set() -> None:
    bank = load_phrase_bank()
    phrases = {p.replace("{speed}", "").lower() for ps in bank.phrases.values() for p in ps}
    corpus = ""
    for folder in (ROOT / "tests" / "data", ROOT / "bench" / "data"):
        for f in folder.rglob("*"):
            if f.is_file() and f.suffix in {".jsonl", ".json", ".csv", ".txt"}:
                corpus += f.read_text(encoding="utf-8", errors="ignore").lower()
    for p in phrases:
        assert p[:30] not in corpus, p


def test_every_truth_file_reads_and_its_phrases_exist() -> None:
    for path in (
        ROOT / "examples" / "site" / "hidden_truth.json",
        ROOT / "examples" / "harbour" / "hidden_truth.json",
    ):
        truth = load_truth(path)
        bank = load_phrase_bank()
        assert all(a.phrases in bank.phrases for a in truth.areas)


def test_a_bad_truth_file_names_the_field(tmp_path: Path) -> None:
    bad = tmp_path / "t.json"
    bad.write_text(
        json.dumps(
            {
                "site": "s",
                "areas": [
                    {"name": "m", "kind": "slow", "rows": [1, 2], "cols": [1, 2], "phrases": "mud"}
                ],
            }
        ),
        encoding="utf-8",
    )
    with pytest.raises(InputError, match=r"areas\.0"):
        load_truth(bad)
    bad.write_text("{", encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_truth(bad)
    assert info.value.line == 1
    assert PHRASES.exists()
