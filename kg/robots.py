"""Robot kinematic parameters from the store (``intero:maxSpeed`` etc.), with defaults."""

from __future__ import annotations

__all__ = ["robot_params"]

import logging
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path

from pydantic import ValidationError

from kg.store import Store
from kg.terms import Literal
from kg.trajectory import RobotParams
from ontology.errors import InputError

logger = logging.getLogger(__name__)

_FIELDS = {
    "maxSpeed": "max_speed",
    "maxAcceleration": "max_acceleration",
    "footprintRadius": "footprint_radius",
    "wheelBase": "wheel_base",
    "wheelRadius": "wheel_radius",
}


@cache
def _query() -> str:
    return (Path(__file__).parent / "queries" / "robots.rq").read_text(encoding="utf-8")


def robot_params(
    store: Store | None,
    ids: Sequence[str],
    *,
    overrides: Mapping[str, Mapping[str, float]] | None = None,
) -> dict[str, RobotParams]:
    """Parameters of the robots ``ids``: what ``overrides`` give (field name -> value, e.g. a
    request's speed), else what the store says, else the :class:`RobotParams` defaults.

    Raises
    ------
    InputError
        When the store gives a robot a non-numeric or non-positive parameter (names the robot).
    StoreError
        When the store cannot be queried.
    """
    found: dict[str, dict[str, float]] = {}
    if store is not None:
        for row in store.select(_query()).rows:
            id_term = row.get("id")
            if not isinstance(id_term, Literal) or id_term.value not in ids:
                continue
            if id_term.value in found:
                continue
            values: dict[str, float] = {}
            for var, attr in _FIELDS.items():
                term = row.get(var)
                if term is None:
                    continue
                value = term.to_python() if isinstance(term, Literal) else None
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InputError(
                        f"intero:{var} of robot {id_term.value!r} is not a number: {term}",
                        source=str(row.get("robot")),
                    )
                values[attr] = float(value)
            found[id_term.value] = values
    out: dict[str, RobotParams] = {}
    for rid in ids:
        if rid not in found:
            logger.info("robot %s: not in the store, default kinematics", rid)
        values = found.get(rid, {}) | dict((overrides or {}).get(rid, {}))
        try:
            out[rid] = RobotParams(rid, **values)
        except ValidationError as exc:
            err = exc.errors()[0]
            field = ".".join(str(p) for p in err["loc"])
            raise InputError(
                f"robot {rid!r}: {field} {err['msg']}", source=f"robot {rid}: {field}"
            ) from exc
    return out
