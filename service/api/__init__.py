"""The HTTP API: one router per resource, assembled by :func:`service.app.create_app`
(``/sparql`` is a plain ASGI endpoint, :mod:`service.api.sparql`, served ahead of them)."""

from __future__ import annotations

__all__ = ["ROUTERS"]

from fastapi import APIRouter

from service.api import (
    dissonance,
    graphs,
    gui,
    health,
    ontologies,
    plan,
    rationale,
    runs,
    sites,
)

ROUTERS: tuple[APIRouter, ...] = (
    health.router,
    graphs.router,
    ontologies.router,
    rationale.router,
    dissonance.router,
    plan.router,
    runs.router,
    sites.router,
    gui.router,
)
