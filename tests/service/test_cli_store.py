"""The store commands end to end: in process (service.cli.main) and as the installed `intero`."""

from __future__ import annotations

import csv
import io
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kg import OxigraphStore
from kg._virtuoso import VirtuosoServer
from service.cli import main

E = "http://example.org/"
G = "http://example.org/graph/site"
INTERO = Path(sys.executable).parent / "intero"

SITE = f"""@prefix e: <{E}> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
e:zoneA rdfs:label "Zone A" ; e:speed 0.5 ; e:muddy true .
e:zoneB rdfs:label "Zone, \\"B\\"" ; e:speed 1.5 .
e:zoneC rdfs:label "Zone C"@en .
"""
MORE = f'<{E}zoneD> <http://www.w3.org/2000/01/rdf-schema#label> "Zone D" .\n'
BAD = f'@prefix e: <{E}> .\ne:a e:p "fine" .\ne:b e:p e:c e:d .\n'  # error on line 3
VIOLATING = """@prefix intero: <https://w3id.org/intero/ns#> .
@prefix e: <http://example.org/> .
e:z a intero:Zone .
"""


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    out = {}
    for name, text in {
        "site.ttl": SITE,
        "more.nt": MORE,
        "bad.ttl": BAD,
        "violating.ttl": VIOLATING,
    }.items():
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        out[name] = path
    (tmp_path / "speed.rq").write_text(
        f"PREFIX e: <{E}>\nSELECT ?z ?speed WHERE {{ ?z e:speed ?speed }} ORDER BY ?z\n",
        encoding="utf-8",
    )
    (tmp_path / "slow.ru").write_text(
        f"PREFIX e: <{E}>\nINSERT {{ ?z e:slow true }} WHERE {{ ?z e:speed ?s FILTER(?s < 1) }}\n",
        encoding="utf-8",
    )
    out["speed.rq"] = tmp_path / "speed.rq"
    out["slow.ru"] = tmp_path / "slow.ru"
    return out


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def store_args(tmp_path: Path) -> list[str]:
    return ["--store", str(tmp_path / "store")]


# -- in process, on a disk store ------------------------------------------------------------------


def test_load_query_formats(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    code, out, _ = run(capsys, *s, "load", str(files["site.ttl"]), str(files["more.nt"]))
    assert code == 0
    assert f"{files['site.ttl']}: 6 triples added" in out
    assert f"{files['more.nt']}: 1 triples added" in out
    assert "total: 7 triples added" in out

    code, out, _ = run(capsys, *s, "query", f"@{files['speed.rq']}")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].split() == ["z", "speed"]
    assert lines[2].split() == [f"<{E}zoneA>", "0.5"]
    assert lines[-1] == "(2 rows)"

    code, out, _ = run(capsys, *s, "query", f"@{files['speed.rq']}", "--format", "json")
    doc = json.loads(out)
    assert doc == {
        "head": {"vars": ["z", "speed"]},
        "results": {
            "bindings": [
                {
                    "z": {"type": "uri", "value": f"{E}zoneA"},
                    "speed": {"type": "literal", "datatype": f"{XSD}decimal", "value": "0.5"},
                },
                {
                    "z": {"type": "uri", "value": f"{E}zoneB"},
                    "speed": {"type": "literal", "datatype": f"{XSD}decimal", "value": "1.5"},
                },
            ]
        },
    }

    labels = f"SELECT ?z ?l WHERE {{ ?z <{RDFS}label> ?l }} ORDER BY ?z"
    code, out, _ = run(capsys, *s, "query", labels, "--format", "csv")
    assert out.startswith("z,l\r\n")
    rows = list(csv.reader(io.StringIO(out)))
    assert rows[2] == [f"{E}zoneB", 'Zone, "B"']  # quoting per RFC 4180
    assert rows[3] == [f"{E}zoneC", "Zone C"]  # CSV drops the language tag

    code, out, _ = run(capsys, *s, "query", labels, "--format", "tsv")
    tsv = out.splitlines()
    assert tsv[0] == "?z\t?l"
    assert tsv[2] == f'<{E}zoneB>\t"Zone, \\"B\\""'
    assert tsv[3] == f'<{E}zoneC>\t"Zone C"@en'

    code, out, _ = run(capsys, *s, "query", f"ASK {{ <{E}zoneA> <{E}muddy> true }}")
    assert (code, out) == (0, "true\n")
    code, out, _ = run(capsys, *s, "query", "ASK { ?s ?p 42 }", "--format", "json")
    assert json.loads(out) == {"head": {}, "boolean": False}

    code, out, _ = run(
        capsys, *s, "query", f"CONSTRUCT {{ ?z a <{E}Zone> }} WHERE {{ ?z <{E}speed> ?v }}"
    )
    assert code == 0
    check = OxigraphStore()
    assert check.load(out, format="turtle") == 2


def test_update_export_graphs_count_clear(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    assert run(capsys, *s, "load", str(files["site.ttl"]))[0] == 0
    assert run(capsys, *s, "load", str(files["more.nt"]), "--graph", G)[0] == 0
    assert run(capsys, *s, "graphs")[1] == f"{G}\n"
    assert run(capsys, *s, "count")[1] == "7\n"
    assert run(capsys, *s, "count", "--graph", G)[1] == "1\n"

    assert run(capsys, *s, "update", f"@{files['slow.ru']}")[0] == 0  # zoneA is slow
    assert run(capsys, *s, "count")[1] == "8\n"

    out_file = tmp_path / "dump.nq"
    code, _, err = run(capsys, *s, "export", "--out", str(out_file))
    assert code == 0 and str(out_file) in err
    copy = OxigraphStore()
    assert copy.load(out_file) == 8 and copy.graphs() == [G]
    code, out, _ = run(capsys, *s, "export", "--graph", G, "--format", "nt")
    assert len(out.strip().splitlines()) == 1
    code, out, _ = run(capsys, *s, "export", "--format", "jsonld")
    assert isinstance(json.loads(out), list)

    code, _, err = run(capsys, *s, "clear")
    assert code == 2 and "--yes" in err
    assert run(capsys, *s, "count")[1] == "8\n"
    assert run(capsys, *s, "clear", "--graph", G, "--yes")[0] == 0
    assert run(capsys, *s, "count")[1] == "7\n"
    assert run(capsys, *s, "clear", "--yes")[0] == 0
    assert run(capsys, *s, "count")[1] == "0\n"


def test_bad_file_exit_2_names_file_and_line_and_changes_nothing(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    run(capsys, *s, "load", str(files["site.ttl"]))
    before = run(capsys, *s, "export", "--format", "nquads")[1]
    code, out, err = run(capsys, *s, "load", str(files["more.nt"]), str(files["bad.ttl"]))
    assert code == 2
    assert f"{files['bad.ttl']}:3:" in err
    assert "triples added" not in out
    assert run(capsys, *s, "export", "--format", "nquads")[1] == before
    assert run(capsys, *s, "count")[1] == "6\n"


def test_validate(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, _ = run(capsys, "validate", str(files["site.ttl"]))
    assert (code, out.strip()) == (0, "conforms")
    code, out, err = run(capsys, "validate", str(files["violating.ttl"]))
    assert code == 1
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert lines and all(ln.startswith(str(files["violating.ttl"])) for ln in lines)
    assert any(f"<{E}z>" in ln and "rdfs:label" in ln for ln in lines)
    assert "violation" in err
    code, _, err = run(capsys, "validate", str(files["bad.ttl"]))
    assert code == 2 and f"{files['bad.ttl']}:3:" in err
    # load --validate loads nothing when a file violates
    s = store_args(tmp_path)
    code, out, err = run(
        capsys, *s, "load", "--validate", str(files["site.ttl"]), str(files["violating.ttl"])
    )
    assert code == 1 and "SHACL violation" in err and "triples added" not in out
    assert run(capsys, *s, "count")[1] == "0\n"
    assert run(capsys, *s, "load", "--validate", str(files["site.ttl"]))[0] == 0
    assert run(capsys, *s, "count")[1] == "6\n"


def test_query_syntax_error_exit_2_with_position(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, _, err = run(capsys, *store_args(tmp_path), "query", "SELECT ?s\nWHERE { ?s ?p }")
    assert code == 2
    assert "<query>:2:" in err
    code, _, err = run(capsys, *store_args(tmp_path), "update", "INSERT DATA { <http://a> }")
    assert code == 2 and "<update>:1:" in err
    code, _, err = run(capsys, *store_args(tmp_path), "query", "@/nonexistent/q.rq")
    assert code == 2 and "/nonexistent/q.rq" in err


# -- as a subprocess: exit codes, stderr, no traceback --------------------------------------------


def intero(*argv: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    assert INTERO.exists(), f"{INTERO} missing: run `make install`"
    return subprocess.run(
        [str(INTERO), *argv], capture_output=True, text=True, timeout=120, env=env, check=False
    )


def test_subprocess_exit_codes_and_no_traceback(
    tmp_path: Path, files: dict[str, Path], closed_port_url: str
) -> None:
    store = str(tmp_path / "store")
    ok = intero("--store", store, "load", str(files["site.ttl"]))
    assert ok.returncode == 0, ok.stderr
    assert "6 triples added" in ok.stdout

    bad = intero("--store", store, "load", str(files["bad.ttl"]))
    assert bad.returncode == 2
    assert f"{files['bad.ttl']}:3:" in bad.stderr
    assert intero("--store", store, "count").stdout == "6\n"

    syntax = intero("--store", store, "query", "SELECT * WHERE {")
    assert syntax.returncode == 2 and "<query>:1:" in syntax.stderr

    down = intero("--endpoint", closed_port_url, "--timeout", "3", "count")
    assert down.returncode == 3
    assert closed_port_url in down.stderr

    down_load = intero("--endpoint", closed_port_url, "load", str(files["site.ttl"]))
    assert down_load.returncode == 3 and closed_port_url in down_load.stderr

    missing = intero("--store", store, "load", str(tmp_path / "nope.ttl"))
    assert missing.returncode == 2 and "nope.ttl" in missing.stderr

    unknown = intero("--store", store, "load", "--format", "yaml", str(files["site.ttl"]))
    assert unknown.returncode == 2 and "yaml" in unknown.stderr

    for done in (ok, bad, syntax, down, down_load, missing, unknown):
        assert "Traceback" not in done.stderr


def test_locked_store_exit_3(tmp_path: Path) -> None:
    holder = OxigraphStore(tmp_path / "store")
    try:
        locked = intero("--store", str(tmp_path / "store"), "count")
    finally:
        holder.close()
    assert locked.returncode == 3
    assert str(tmp_path / "store") in locked.stderr
    assert "Traceback" not in locked.stderr


# -- against Virtuoso -----------------------------------------------------------------------------


@pytest.mark.endpoint
def test_cli_against_virtuoso(
    virtuoso: VirtuosoServer,
    files: dict[str, Path],
    capsys: pytest.CaptureFixture[str],
) -> None:
    ep = ["--endpoint", virtuoso.sparql_url]
    assert run(capsys, *ep, "clear", "--yes")[0] == 0
    code, out, _ = run(capsys, *ep, "load", str(files["site.ttl"]), "--graph", G)
    assert code == 0 and "6 triples added" in out
    code, out, err = run(capsys, *ep, "load", str(files["more.nt"]), str(files["bad.ttl"]))
    assert code == 2 and f"{files['bad.ttl']}:3:" in err
    assert run(capsys, *ep, "count")[1] == "6\n"
    assert run(capsys, *ep, "graphs")[1] == f"{G}\n"
    code, out, _ = run(capsys, *ep, "query", f"@{files['speed.rq']}", "--format", "json")
    doc = json.loads(out)
    assert doc["head"]["vars"] == ["z", "speed"]
    assert [b["speed"]["value"] for b in doc["results"]["bindings"]] == ["0.5", "1.5"]
    code, _, err = run(capsys, *ep, "query", "SELECT * WHERE {")
    assert code == 2 and "<query>:" in err and "syntax error" in err
    assert run(capsys, *ep, "update", f"@{files['slow.ru']}")[0] == 0
    # the update's WHERE sees the default graph only: the site is in G, so nothing matched
    assert run(capsys, *ep, "count")[1] == "6\n"
    assert run(capsys, *ep, "load", str(files["site.ttl"]))[0] == 0
    assert run(capsys, *ep, "update", f"@{files['slow.ru']}")[0] == 0
    assert run(capsys, *ep, "count")[1] == "13\n"
    assert run(capsys, *ep, "clear", "--yes")[0] == 0
    assert run(capsys, *ep, "count")[1] == "0\n"

    sub = intero("--endpoint", virtuoso.sparql_url, "load", str(files["bad.ttl"]))
    assert sub.returncode == 2 and "Traceback" not in sub.stderr


XSD = "http://www.w3.org/2001/XMLSchema#"
RDFS = "http://www.w3.org/2000/01/rdf-schema#"


# -- no silent acceptance (issue 10) --------------------------------------------------------------


def test_store_places_that_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "--store", "", "count")
    assert code == 2 and "--store: is empty" in err
    assert list(tmp_path.iterdir()) == []  # nothing written into the current directory

    monkeypatch.setenv("INTERO_STORE", "")
    code, _, err = run(capsys, "count")
    assert code == 2 and "INTERO_STORE: is set but empty" in err
    monkeypatch.delenv("INTERO_STORE")

    folder = tmp_path / "notes"
    folder.mkdir()
    (folder / "todo.txt").write_text("x", encoding="utf-8")
    code, _, err = run(capsys, "--store", str(folder), "count")
    assert code == 2 and "is not an intero store" in err and "todo.txt" in err
    assert [p.name for p in folder.iterdir()] == ["todo.txt"]

    code, _, err = run(capsys, "--store", str(folder / "todo.txt"), "count")
    assert code == 2 and "is a file" in err

    code, _, err = run(
        capsys, "--store", str(tmp_path / "s"), "--endpoint", "http://x/sparql", "count"
    )
    assert code == 2 and "not both" in err

    monkeypatch.setenv("INTERO_STORE", str(tmp_path / "s"))
    monkeypatch.setenv("INTERO_ENDPOINT", "http://127.0.0.1:9/sparql")
    code, _, err = run(capsys, "count")
    assert code == 2 and "not both" in err
    monkeypatch.delenv("INTERO_ENDPOINT")

    for url, why in (("ftp://x/y", "scheme 'ftp'"), ("not a url", "no scheme")):
        code, _, err = run(capsys, "--endpoint", url, "count")
        assert code == 2 and f"--endpoint: {url!r}" in err and why in err, err
    code, _, err = run(capsys, "--endpoint", "http:///sparql", "count")
    assert code == 2 and "host" in err
    # An empty folder is a fine new store.
    (tmp_path / "empty").mkdir()
    assert run(capsys, "--store", str(tmp_path / "empty"), "count")[:2] == (0, "0\n")


def test_bad_limit_values_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    s = store_args(tmp_path)
    code, _, err = run(capsys, *s, "--query-timeout", "soon", "count")
    assert code == 2 and "--query-timeout" in err
    code, _, err = run(capsys, *s, "--max-rows", "-3", "count")
    assert code == 2 and "--max-rows" in err


def test_wiping_updates_need_yes(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    run(capsys, *s, "load", str(files["site.ttl"]))
    run(capsys, *s, "load", str(files["more.nt"]), "--graph", G)
    for text in ("DROP ALL", "clear all", "DROP SILENT DEFAULT", "CLEAR NAMED", "# x\nDROP  ALL"):
        code, _, err = run(capsys, *s, "update", text)
        assert code == 2 and "--yes" in err, text
    assert run(capsys, *s, "count")[1] == "7\n"
    # The words inside a string or a comment are data, not operations.
    harmless = f'INSERT DATA {{ <{E}n> <{E}says> "DROP ALL" }} # CLEAR ALL'
    assert run(capsys, *s, "update", harmless)[0] == 0
    assert (
        run(capsys, *s, "update", f"DROP GRAPH <{G}>")[0] == 0
    )  # one named graph: as clear --graph
    assert run(capsys, *s, "count")[1] == "7\n"
    code, _, err = run(capsys, *s, "update", "DROP ALL", "--yes")
    assert code == 0 and run(capsys, *s, "count")[1] == "0\n"


def test_load_directory_and_stdin(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    store = str(tmp_path / "store")
    code, _, err = run(capsys, "--store", store, "load", str(tmp_path))
    assert code == 2 and "is a directory" in err and "RDF file(s)" in err
    assert "no such file" not in err
    piped = subprocess.run(
        [str(INTERO), "--store", store, "load", "-"],
        input=SITE,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert piped.returncode == 0 and "<stdin>: 6 triples added" in piped.stdout, piped.stderr
    dev = subprocess.run(
        [str(INTERO), "--store", store, "load", "/dev/stdin", "--format", "nt", "--graph", G],
        input=MORE,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert dev.returncode == 0 and "1 triples added" in dev.stdout, dev.stderr
    assert intero("--store", store, "count").stdout == "7\n"


def test_syntax_errors_are_short(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    s = store_args(tmp_path)
    code, _, err = run(capsys, *s, "query", "SELECT ?x WHERE { ?x foo:bar ?o }")
    assert code == 2
    assert (
        err.strip()
        == "intero: error: <query>:1:29: undeclared prefix 'foo:' (add PREFIX foo: <...>)"
    )
    code, _, err = run(capsys, *s, "query", "SELECT * WHERE {\n ?s ?p ?o . FILTER(?s = ?) }")
    assert code == 2 and "\\u{" not in err and "..=" not in err and len(err.splitlines()) == 1
    assert err.count("error at") == 0  # the parser's own position is not repeated


def test_dead_endpoint_load_prints_only_the_error(
    files: dict[str, Path], closed_port_url: str
) -> None:
    down = intero("--endpoint", closed_port_url, "load", str(files["site.ttl"]))
    assert down.returncode == 3
    assert down.stderr.splitlines() == [
        f"intero: error: {closed_port_url}: unreachable ([Errno 111] Connection refused)"
    ]


def test_lock_hint_only_for_the_lock(tmp_path: Path) -> None:
    holder = OxigraphStore(tmp_path / "store")
    try:
        locked = intero("--store", str(tmp_path / "store"), "count")
    finally:
        holder.close()
    assert locked.returncode == 3 and "another process holds its lock" in locked.stderr
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "CURRENT").write_text("MANIFEST-000009\n", encoding="utf-8")
    (tmp_path / "broken" / "MANIFEST-000001").write_bytes(b"garbage")
    broken = intero("--store", str(tmp_path / "broken"), "count")
    assert broken.returncode == 3 and "another process" not in broken.stderr, broken.stderr
    assert "MANIFEST-000009" in broken.stderr


# -- bounded queries -------------------------------------------------------------------------------


def test_query_row_limit_and_timeout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    s = store_args(tmp_path)
    lines = "".join(f"<{E}s{i}> <{E}p> {i} .\n" for i in range(3000))
    data = tmp_path / "many.ttl"
    data.write_text(lines, encoding="utf-8")
    assert run(capsys, *s, "load", str(data))[0] == 0
    q = f"SELECT ?s WHERE {{ ?s <{E}p> ?o }} ORDER BY ?o"
    code, out, err = run(capsys, *s, "--max-rows", "3", "query", q, "--format", "csv")
    assert code == 2 and "more than 3 rows" in err and "--max-rows" in err
    assert out.splitlines() == ["s", f"{E}s0", f"{E}s1", f"{E}s2"]
    monkeypatch.setenv("INTERO_MAX_ROWS", "2")
    code, out, err = run(capsys, *s, "query", q)  # the table too
    assert code == 2 and "more than 2 rows" in err and out.endswith("(2 rows)\n")
    monkeypatch.setenv("INTERO_MAX_ROWS", "0")  # no limit
    code, out, _ = run(capsys, *s, "query", q, "--format", "tsv")
    assert code == 0 and len(out.splitlines()) == 3001
    # no row passes the filter and memory stays flat: only the time limit (or Ctrl-C) stops it
    runaway = "SELECT * WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"
    started = time.monotonic()
    code, _, err = run(capsys, *s, "--query-timeout", "1", "query", runaway, "--format", "csv")
    assert code == 2 and "time limit of 1 s" in err and "--query-timeout" in err
    assert time.monotonic() - started < 3.0


def test_query_formats_follow_the_form(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    run(capsys, *s, "load", str(files["site.ttl"]))
    code, out, _ = run(
        capsys, *s, "query", f"SELECT ?z WHERE {{ ?z <{E}speed> 0.5 }}", "--format", "xml"
    )
    assert code == 0 and f"<uri>{E}zoneA</uri>" in out
    code, _, err = run(capsys, *s, "query", "SELECT * WHERE { ?s ?p ?o }", "--format", "turtle")
    assert code == 2 and "json, xml, csv, tsv" in err
    construct = f"CONSTRUCT WHERE {{ ?z <{E}speed> ?v }}"
    code, out, _ = run(capsys, *s, "query", construct, "--format", "rdfxml")
    assert code == 0 and OxigraphStore().load(out, format="rdfxml") == 2
    code, out, _ = run(capsys, *s, "query", construct, "--format", "json")
    assert code == 0 and isinstance(json.loads(out), list)
    assert run(capsys, *s, "query", "ASK { ?s ?p ?o }")[1] == "true\n"


# -- exports that round-trip -----------------------------------------------------------------------


def test_export_keeps_graphs_or_refuses(
    tmp_path: Path, files: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    s = store_args(tmp_path)
    run(capsys, *s, "load", str(files["site.ttl"]))
    run(capsys, *s, "load", str(files["more.nt"]), "--graph", G)
    for argv in (["--format", "turtle"], ["--format", "nt"], ["--out", str(tmp_path / "x.ttl")]):
        code, out, err = run(capsys, *s, "export", *argv)
        assert code == 2 and "1 named graph(s)" in err and "trig, nquads or jsonld" in err, argv
        assert out == ""
    assert not (tmp_path / "x.ttl").exists()
    code, out, _ = run(capsys, *s, "export")  # default: TriG, graphs kept
    copy = OxigraphStore()
    copy.load(out, format="trig")
    assert copy.graphs() == [G] and copy.count() == 7
    code, out, _ = run(capsys, *s, "export", "--union", "--format", "nt")
    assert code == 0 and len(out.splitlines()) == 7
    code, out, _ = run(capsys, *s, "export", "--graph", G, "--format", "rdfxml")
    one = OxigraphStore()
    assert code == 0 and one.load(out, format="rdfxml") == 1
    code, _, err = run(capsys, *s, "export", "--union", "--format", "nquads")
    assert code == 2 and "--union" in err
    code, _, err = run(capsys, *s, "export", "--union", "--graph", G)
    assert code == 2 and "not both" in err
    # Without named graphs a graph-less format is the whole store.
    assert run(capsys, *s, "clear", "--graph", G, "--yes")[0] == 0
    code, out, _ = run(capsys, *s, "export", "--format", "turtle")
    assert code == 0 and OxigraphStore().load(out) == 6


# -- one exit-code rule, per store command ---------------------------------------------------------

EXIT_TABLE = [
    # (command and arguments, where: "store" | "down", exit code, text on stderr)
    (["load", "{site}"], "store", 0, ""),
    (["load", "{bad}"], "store", 2, "bad.ttl:3:"),
    (["load", "{dir}"], "store", 2, "is a directory"),
    (["load", "{site}"], "down", 3, "unreachable"),
    (["query", "SELECT * WHERE { ?s ?p ?o }", "--format", "csv"], "store", 0, ""),
    (["query", "SELECT * WHERE {"], "store", 2, "<query>:1:"),
    (["query", "ASK { ?s ?p ?o }"], "down", 3, "unreachable"),
    (["update", f"INSERT DATA {{ <{E}a> <{E}b> <{E}c> }}"], "store", 0, ""),
    (["update", "DROP ALL"], "store", 2, "--yes"),
    (["update", "INSERT DATA { <a> }"], "store", 2, "<update>:1:"),
    (["update", f"INSERT DATA {{ <{E}a> <{E}b> <{E}c> }}"], "down", 3, "unreachable"),
    (["export", "--format", "nquads"], "store", 0, ""),
    (["export", "--format", "yaml"], "store", 2, "yaml"),
    (["export", "--graph", "not an iri"], "store", 2, "--graph"),
    (["export"], "down", 3, "unreachable"),
    (["validate", "{site}"], "store", 0, ""),
    (["validate", "{violating}"], "store", 1, "violation"),
    (["validate", "{bad}"], "store", 2, "bad.ttl:3:"),
    (["graphs"], "store", 0, ""),
    (["graphs"], "down", 3, "unreachable"),
    (["count", "--graph", "<x>"], "store", 2, "--graph"),
    (["count"], "down", 3, "unreachable"),
    (["clear"], "store", 2, "--yes"),
    (["clear", "--yes"], "store", 0, ""),
    (["clear", "--yes"], "down", 3, "unreachable"),
]


@pytest.mark.parametrize(("argv", "where", "code", "text"), EXIT_TABLE)
def test_exit_code_rule_per_store_command(
    argv: list[str],
    where: str,
    code: int,
    text: str,
    tmp_path: Path,
    files: dict[str, Path],
    closed_port_url: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    names = {k.split(".")[0]: str(v) for k, v in files.items()} | {"dir": str(tmp_path)}
    args = [names.get(a[1:-1], a) if a.startswith("{") and a.endswith("}") else a for a in argv]
    place = (
        store_args(tmp_path)
        if where == "store"
        else ["--endpoint", closed_port_url, "--timeout", "3"]
    )
    got, _, err = run(capsys, *place, *args)
    assert got == code, err
    assert text in err


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_stops_a_running_query_and_its_child(tmp_path: Path) -> None:
    store = str(tmp_path / "store")
    data = tmp_path / "many.ttl"
    data.write_text("".join(f"<{E}s{i}> <{E}p> {i} .\n" for i in range(3000)), encoding="utf-8")
    assert intero("--store", store, "load", str(data)).returncode == 0
    # no row passes the filter and memory stays flat: only the time limit (or Ctrl-C) stops it
    runaway = "SELECT * WHERE { ?a ?p ?o . ?b ?q ?r . ?c ?x ?y FILTER(?o + ?r + ?y < 0) }"
    proc = subprocess.Popen(
        [str(INTERO), "--store", store, "--query-timeout", "120", "query", runaway],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        # a suite started in the background (nohup, `make test &`) passes SIGINT on ignored, and
        # an interpreter started so keeps ignoring it: give the CLI the terminal's default
        preexec_fn=_default_sigint,
    )
    children: list[int] = []
    deadline = time.monotonic() + 30
    while not children and time.monotonic() < deadline:  # wait for the query's child
        time.sleep(0.1)
        path = Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
        children = [int(c) for c in path.read_text().split()] if path.exists() else []
    assert children, "the query child never started"
    time.sleep(0.5)
    started = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert time.monotonic() - started < 5
    for pid in children:  # reaped: no process (or only a zombie) is left
        status = Path(f"/proc/{pid}/status")
        assert not status.exists() or "State:\tZ" in status.read_text()
