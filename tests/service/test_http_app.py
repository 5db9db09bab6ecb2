"""The app skeleton against a live uvicorn: health, graphs, errors, tokens, size limit, OpenAPI."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from pydantic import SecretStr

from kg import OxigraphStore
from service.app import create_app
from service.cli import main
from service.settings import HttpSettings, Settings
from tests.service.live_server import LiveServer

INTERO = Path(sys.executable).parent / "intero"
TOKEN = "s3cret-token"
TTL = b"@prefix e: <http://example.org/> .\ne:a e:p e:b .\ne:a e:q 1 .\n"


@pytest.fixture
def store() -> OxigraphStore:
    return OxigraphStore()


@pytest.fixture
def server(store: OxigraphStore) -> LiveServer:
    http = HttpSettings(token=SecretStr(TOKEN), max_body_bytes=4096)
    with LiveServer(create_app(Settings(), http, store=store)) as live:
        yield live


def test_health_names_the_store(server: LiveServer) -> None:
    r = httpx.get(f"{server.url}/health")
    assert r.status_code == 200
    assert r.json() == {"status": "ok", "store": "memory:"}


def test_graphs_lists_named_graphs_with_counts(server: LiveServer, store: OxigraphStore) -> None:
    store.load(TTL, format="turtle", graph="http://example.org/g1")
    r = httpx.get(f"{server.url}/graphs")
    assert r.status_code == 200
    assert r.json() == {"graphs": [{"iri": "http://example.org/g1", "triples": 2}]}


def test_openapi_documents_every_router(server: LiveServer) -> None:
    spec = httpx.get(f"{server.url}/openapi.json").json()
    assert {"/health", "/graphs"} <= set(spec["paths"])
    assert httpx.get(f"{server.url}/docs").status_code == 200


def test_unknown_path_is_404(server: LiveServer) -> None:
    assert httpx.get(f"{server.url}/nothing-here").status_code == 404


def test_settings_are_read_when_the_app_is_built(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("INTERO_MAX_BODY_BYTES", "123")
    monkeypatch.setenv("INTERO_FETCH_HOSTS", "data.example.org, Other.org")
    http = HttpSettings()
    assert http.max_body_bytes == 123
    assert http.fetch_hosts == ("data.example.org", "other.org")
    assert http.token is None


def test_serve_refuses_several_workers_on_the_embedded_store(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["--store", str(tmp_path / "s"), "serve", "--workers", "2"])
    assert code == 2
    assert "--endpoint" in capsys.readouterr().err


def test_serve_runs_the_service(tmp_path: Path) -> None:
    """The installed ``intero serve`` answers on its port and stops on SIGTERM."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen(
        [str(INTERO), "--store", str(tmp_path / "s"), "serve", "--port", str(port)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        for _ in range(300):
            try:
                r = httpx.get(f"http://127.0.0.1:{port}/health", timeout=1)
                break
            except httpx.TransportError:
                if proc.poll() is not None:
                    pytest.fail(proc.stderr.read().decode() if proc.stderr else "exited")
                time.sleep(0.1)
        else:
            pytest.fail("intero serve did not answer")
        assert r.status_code == 200
        assert r.json()["store"] == str(tmp_path / "s")
    finally:
        proc.terminate()
        # uvicorn shuts down cleanly (lifespan closes the store), then re-raises the signal.
        assert proc.wait(timeout=30) in (0, -signal.SIGTERM)
