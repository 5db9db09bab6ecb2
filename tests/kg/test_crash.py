"""A process killed (SIGKILL) in the middle of a large load leaves an on-disk store that opens and
holds either all of that load or none of it."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kg import OxigraphStore

REPO = Path(__file__).resolve().parents[2]
N_TRIPLES = 400_000
BASE_TRIPLES = 3

CHILD = """
import sys
from pathlib import Path
from kg import OxigraphStore

store = OxigraphStore(Path(sys.argv[1]))
print("loading", flush=True)
added = store.load(Path(sys.argv[2]))
print("done", added, flush=True)
store.close()
"""


@pytest.fixture(scope="module")
def big_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("crash") / "big.nt"
    with path.open("w", encoding="utf-8") as out:
        for i in range(N_TRIPLES):
            out.write(f'<http://example.org/s{i}> <http://example.org/p{i % 13}> "value {i}" .\n')
    return path


def _spawn(store_dir: Path, big_file: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", CHILD, str(store_dir), str(big_file)],
        cwd=REPO,
        env=dict(os.environ, OMP_NUM_THREADS="1"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture(scope="module")
def load_seconds(big_file: Path, tmp_path_factory: pytest.TempPathFactory) -> float:
    """How long a full load of ``big_file`` takes here, from "loading" to "done"."""
    store_dir = tmp_path_factory.mktemp("calibrate") / "store"
    _store_with_base(store_dir)
    proc = _spawn(store_dir, big_file)
    assert _read_line(proc, 60) == "loading"
    t0 = time.perf_counter()
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0 and out.startswith("done"), err
    return time.perf_counter() - t0


def _store_with_base(path: Path) -> None:
    store = OxigraphStore(path)
    store.load(
        "@prefix e: <http://example.org/> . e:base e:p 1, 2, 3 .", format="turtle", source="base"
    )
    assert store.count() == BASE_TRIPLES
    store.close()


def _read_line(proc: subprocess.Popen[str], timeout: float) -> str:
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    if not ready:
        proc.kill()
        pytest.fail("the child did not start its load in time")
    return proc.stdout.readline().strip()


@pytest.mark.slow
@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.6])
def test_sigkill_mid_load_leaves_all_or_nothing(
    big_file: Path, load_seconds: float, tmp_path: Path, fraction: float
) -> None:
    # Kill at a fraction of a full load's duration on this machine, so the kill lands inside the
    # load however fast or loaded the machine is.
    delay = fraction * load_seconds
    store_dir = tmp_path / "store"
    _store_with_base(store_dir)
    proc = _spawn(store_dir, big_file)
    try:
        assert _read_line(proc, 60) == "loading"
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    # the kill really happened in the middle of the load
    assert proc.returncode == -signal.SIGKILL, err
    assert "done" not in out, "the load finished before the kill: use a larger file"

    store = OxigraphStore(store_dir)  # opens (no lock left behind, no corruption)
    try:
        count = store.count()
        print(
            f"kill after {delay:.2f} s of a {load_seconds:.2f} s load: "
            f"{count - BASE_TRIPLES} of {N_TRIPLES} triples"
        )
        assert count in (BASE_TRIPLES, BASE_TRIPLES + N_TRIPLES), count
        assert store.ask("ASK { <http://example.org/base> ?p 3 }")
        if count > BASE_TRIPLES:
            assert store.ask(f'ASK {{ ?s ?p "value {N_TRIPLES - 1}" }}')
        # and it is writable again
        assert (
            store.load("<http://example.org/after> <http://example.org/p> 1 .", format="turtle")
            == 1
        )
    finally:
        store.close()


def test_second_writer_is_refused_with_the_directory_named(tmp_path: Path) -> None:
    from kg import StoreUnavailableError

    first = OxigraphStore(tmp_path / "locked")
    try:
        with pytest.raises(StoreUnavailableError) as err:
            OxigraphStore(tmp_path / "locked")
        assert str(tmp_path / "locked") in str(err.value)
    finally:
        first.close()
