"""The remote backend: any SPARQL 1.1 endpoint over the SPARQL 1.1 Protocol (httpx).

This is the only module that talks HTTP to an endpoint. RDF is parsed and serialised locally by
:mod:`kg._oxigraph`, so a malformed file is rejected (with file, line and column) before any
request is sent.

Dataset model
-------------
Queries see the endpoint's default graph, which must be the union of its graphs (Virtuoso's
behaviour; for Fuseki set ``tdb:unionDefaultGraph``). Because such a default graph cannot be
written, the store keeps "default graph" triples in the named graph ``default_graph``
(:data:`DEFAULT_GRAPH` unless given): ``load``/``insert`` without a graph write there, and on
Virtuoso user updates get ``DEFINE input:default-graph-uri <default_graph>`` (plus one
``input:named-graph-uri`` per named graph) so an ``INSERT DATA`` without ``GRAPH`` and the
``WHERE`` of an update use it, and ``GRAPH`` patterns the named graphs, as in Oxigraph.
``graphs()`` lists neither that graph nor the server's system graphs (Virtuoso ships
``virtrdf#``, ``ldp#``, its service description and DAV graphs, ~2.5k triples);
``count``/``export``/``clear`` without a graph cover the default graph and the named graphs only.
Queries do see the system graphs (they are in Virtuoso's union); intero's queries name their
own terms, so they are not affected.

Atomicity (measured on Virtuoso 7.2, see tests/kg/test_endpoint_crash.py and the contract suite)
---------
- ``load``/``load_many``: parsed locally first (a malformed source sends nothing), then staged
  into fresh graphs ``urn:x-intero:staging:<uuid>:<n>`` (Graph Store Protocol POST, on Virtuoso
  ``/sparql-graph-crud[-auth]``, one request per graph; elsewhere ``INSERT DATA`` batches), then
  committed by ONE update operation (``ADD``, or one ``INSERT ... WHERE`` over all staging
  graphs). A single operation is all or nothing on Virtuoso, also when the server is killed
  during it (tested), so the target graphs get all of the sources or none. If staging or the
  commit fails, the staging graphs are dropped (best effort).
  NOT atomic: staged triples are visible to union queries while a load runs (in their own
  graph, never listed by ``graphs()``); a staging graph left by a crash stays until ``clear()``;
  the counts of added triples come from queries and are off when others write concurrently.
- ``insert``/``remove``: one operation, all or nothing.
- ``update`` with several operations (``op1 ; op2``): NOT atomic on Virtuoso, which keeps the
  operations that ran before a failing one (tested; Oxigraph undoes them). One operation is.
- ``clear()`` of everything: one request of ``CLEAR SILENT GRAPH`` operations (they do not fail).
"""

from __future__ import annotations

__all__ = ["DEFAULT_GRAPH", "SparqlEndpointStore"]

import json
import logging
import re
import uuid
from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import httpx

from kg._forms import query_form
from kg._oxigraph import (
    UploadGraph,
    parse_for_upload,
    parse_rdf,
    serialize_quads,
    serialize_triples,
)
from kg.errors import QuerySyntaxError, StoreError, StoreUnavailableError
from kg.store import RdfFormat, SelectResult
from kg.terms import IRI, BNode, Literal, Quad, Term, Triple, bind, n3
from ontology.namespaces import RDF, XSD

logger = logging.getLogger(__name__)

DEFAULT_GRAPH = "https://w3id.org/intero/graph/default"
_STAGING = "urn:x-intero:staging:"
_QUERIES = Path(__file__).resolve().parent / "queries"
_RESULTS_JSON = "application/sparql-results+json"
_NTRIPLES = "application/n-triples"
# Graphs Virtuoso creates for itself.
_SYSTEM_GRAPHS = frozenset(
    {
        "http://www.openlinksw.com/schemas/virtrdf#",
        "http://www.w3.org/ns/ldp#",
        "http://www.w3.org/2002/07/owl#",
        "urn:activitystreams-owl:map",
        "virtrdf-label",
    }
)
_SYSTEM_PATTERN = re.compile(r"^https?://[^/]+/(?:sparql/?|DAV/?)$|^http://www\.openlinksw\.com/")
_LINE = re.compile(r"line (\d+)")


@cache
def _rq(name: str) -> str:
    return (_QUERIES / name).read_text(encoding="utf-8")


def _term(obj: Mapping[str, Any]) -> Term:
    """A term of the SPARQL 1.1 Query Results JSON format (and Virtuoso's ``typed-literal``)."""
    kind = obj.get("type")
    value = str(obj.get("value", ""))
    if kind == "uri":
        return IRI(value)
    if kind == "bnode":
        # Virtuoso writes blank nodes as "nodeID://b10000".
        return BNode(value.removeprefix("_:").removeprefix("nodeID://"))
    if kind in ("literal", "typed-literal"):
        lang = obj.get("xml:lang")
        if lang:
            return Literal(value, RDF.langString, str(lang).lower())
        return Literal(value, str(obj.get("datatype") or XSD.string))
    raise StoreError(f"unsupported term in the results: {obj!r}")


def _data_block(quads: Iterable[Quad]) -> str:
    """The body of ``INSERT DATA``/``DELETE DATA``, every term serialised by :func:`n3`."""
    by_graph: dict[str | None, list[str]] = {}
    for q in quads:
        line = f"{n3(q.subject)} {n3(q.predicate)} {n3(q.object)} ."
        by_graph.setdefault(q.graph, []).append(line)
    parts = []
    for graph, lines in by_graph.items():
        body = "\n".join(lines)
        parts.append(body if graph is None else f"GRAPH {n3(IRI(graph))} {{\n{body}\n}}")
    return "\n".join(parts)


def _has_bnode(q: Quad) -> bool:
    return isinstance(q.subject, BNode) or isinstance(q.object, BNode)


def _commit_operation(pairs: Sequence[tuple[IRI, IRI]]) -> str:
    """ONE update operation copying each staging graph into its target graph.

    One operation, because Virtuoso does not undo the earlier operations of a request when a
    later one fails, while a single statement is all or nothing. (``VALUES`` with a variable
    target graph fails on Virtuoso 7.2 for large copies: UNION branches bind it instead.)
    """
    if len(pairs) == 1:
        staging, target = pairs[0]
        return f"ADD SILENT {n3(staging)} TO {n3(target)}"
    targets = {t for _, t in pairs}
    if len(targets) == 1:
        branches = " UNION ".join(f"{{ GRAPH {n3(s)} {{ ?s ?p ?o }} }}" for s, _ in pairs)
        return f"INSERT {{ GRAPH {n3(next(iter(targets)))} {{ ?s ?p ?o }} }} WHERE {{ {branches} }}"
    branches = " UNION ".join(
        f"{{ GRAPH {n3(s)} {{ ?s ?p ?o }} BIND({n3(t)} AS ?target) }}" for s, t in pairs
    )
    return f"INSERT {{ GRAPH ?target {{ ?s ?p ?o }} }} WHERE {{ {branches} }}"


class SparqlEndpointStore:
    """A store behind a SPARQL 1.1 query (and update) endpoint.

    Parameters
    ----------
    query_url
        The SPARQL 1.1 Protocol query endpoint.
    update_url
        The update endpoint (default: ``query_url``).
    user, password
        Credentials; ``auth`` chooses HTTP ``"basic"`` or ``"digest"`` authentication.
    timeout
        Seconds for connecting and for each read or write.
    graph_store_url
        The SPARQL 1.1 Graph Store HTTP Protocol endpoint used for bulk loads. Default: on
        Virtuoso, ``/sparql-graph-crud`` (``/sparql-graph-crud-auth`` with credentials) next to
        the query endpoint; elsewhere none (loads use ``INSERT DATA`` batches).
    default_graph
        The named graph that holds this store's "default graph" triples (see the module notes).
    batch_size
        Triples per ``INSERT DATA`` request when there is no Graph Store endpoint.
    system_graphs
        More graph IRIs to treat as the server's own (never listed, counted, exported, cleared).
    use_graph_store
        ``False``: never use the Graph Store Protocol; stage loads with ``INSERT DATA`` batches.

    Raises
    ------
    StoreError
        For an unknown ``auth`` scheme. The endpoint is contacted on first use only.
    """

    def __init__(
        self,
        query_url: str,
        *,
        update_url: str | None = None,
        user: str | None = None,
        password: str | None = None,
        auth: str = "basic",
        timeout: float = 30.0,
        graph_store_url: str | None = None,
        default_graph: str = DEFAULT_GRAPH,
        batch_size: int = 5000,
        system_graphs: Iterable[str] = (),
        use_graph_store: bool = True,
    ) -> None:
        self.query_url = query_url
        self.update_url = update_url or query_url
        self.default_graph = default_graph
        self.batch_size = batch_size
        self._graph_store_url = graph_store_url
        self._use_graph_store = use_graph_store
        self._system = _SYSTEM_GRAPHS | frozenset(system_graphs)
        self._user = user
        auth_obj: httpx.Auth | None = None
        if user is not None:
            if auth == "basic":
                auth_obj = httpx.BasicAuth(user, password or "")
            elif auth == "digest":
                auth_obj = httpx.DigestAuth(user, password or "")
            else:
                raise StoreError(f"unknown HTTP authentication scheme {auth!r} (basic, digest)")
        self._client = httpx.Client(auth=auth_obj, timeout=httpx.Timeout(timeout))
        self._server: str | None = None

    @property
    def location(self) -> str:
        return self.query_url

    def __repr__(self) -> str:
        return f"SparqlEndpointStore({self.query_url!r})"

    # -- HTTP -----------------------------------------------------------------------------------

    def _request(
        self,
        url: str,
        *,
        what: str,
        data: Mapping[str, str] | None = None,
        content: bytes | None = None,
        headers: Mapping[str, str] | None = None,
        params: Mapping[str, str] | None = None,
        method: str = "POST",
    ) -> httpx.Response:
        """Send one request; map transport failures and error statuses to intero errors."""
        try:
            response = self._client.request(
                method, url, data=data, content=content, headers=headers, params=params
            )
        except httpx.TimeoutException as exc:
            raise StoreUnavailableError(f"timed out ({exc})", location=url) from exc
        except httpx.TransportError as exc:
            raise StoreUnavailableError(f"unreachable ({exc})", location=url) from exc
        server = response.headers.get("server")
        if server and self._server is None:
            self._server = server
        if response.is_success:
            return response
        status = response.status_code
        body = response.text.strip()
        if status in (401, 403):
            raise StoreUnavailableError(
                f"refused ({status} {response.reason_phrase}); check --user/--password",
                location=url,
            )
        message = self._server_message(body) or f"HTTP {status} {response.reason_phrase}"
        if status == 400:
            match = _LINE.search(message)
            raise QuerySyntaxError(
                message, source=f"<{what}>", line=int(match.group(1)) if match else None
            )
        if status == 500 and message.startswith("Virtuoso"):
            # The server ran the request and rejected it: an error of the request, not an outage.
            if re.search(r"Error SP0\d\d", message):
                match = _LINE.search(message)
                raise QuerySyntaxError(
                    message, source=f"<{what}>", line=int(match.group(1)) if match else None
                )
            raise StoreError(f"{url}: {what} failed: {message}")
        if status == 404:
            raise StoreUnavailableError("no SPARQL service here (HTTP 404)", location=url)
        raise StoreUnavailableError(f"{what} failed: {message}", location=url)

    @staticmethod
    def _server_message(body: str) -> str:
        """The first meaningful lines of an error body (Virtuoso repeats the query after them)."""
        text = re.sub(r"<[^>]+>", " ", body) if body.lstrip().startswith("<") else body
        text = text.split("\n\nSPARQL query:", 1)[0]
        lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
        return " ".join(lines)[:1000]

    @property
    def is_virtuoso(self) -> bool:
        """Whether the server says it is Virtuoso (asks it once when unknown)."""
        if self._server is None:
            self._request(
                self.query_url,
                what="query",
                data={"query": _rq("endpoint_probe.rq")},
                headers={"Accept": _RESULTS_JSON},
            )
        return (self._server or "").startswith("Virtuoso")

    @property
    def graph_store_url(self) -> str | None:
        """The Graph Store Protocol endpoint for bulk loads, if any."""
        if not self._use_graph_store:
            return None
        if self._graph_store_url is None and self.is_virtuoso:
            base = re.sub(r"/sparql(?:-auth)?/?$", "", self.query_url)
            if base != self.query_url:
                suffix = "-auth" if self._user is not None else ""
                self._graph_store_url = f"{base}/sparql-graph-crud{suffix}"
        return self._graph_store_url

    # -- queries --------------------------------------------------------------------------------

    @staticmethod
    def _bind(text: str, bindings: Mapping[str, Term] | None) -> str:
        try:
            return bind(text, bindings)
        except ValueError as exc:
            raise StoreError(str(exc)) from exc

    def _query(self, text: str, accept: str) -> httpx.Response:
        return self._request(
            self.query_url, what="query", data={"query": text}, headers={"Accept": accept}
        )

    def _json(self, response: httpx.Response) -> dict[str, Any]:
        try:
            doc = json.loads(response.content)
        except ValueError as exc:
            raise StoreError(f"{self.query_url}: the results are not JSON: {exc}") from exc
        if not isinstance(doc, dict):
            raise StoreError(f"{self.query_url}: unexpected results {doc!r:.200}")
        return doc

    def _select_doc(self, doc: Mapping[str, Any]) -> SelectResult:
        try:
            variables = [str(v) for v in doc["head"]["vars"]]
            rows = [
                {str(k): _term(v) for k, v in binding.items()}
                for binding in doc["results"]["bindings"]
            ]
        except (KeyError, TypeError, AttributeError) as exc:
            raise StoreError(f"{self.query_url}: malformed SELECT results: {exc}") from exc
        return SelectResult(variables, rows)

    def _triples(self, response: httpx.Response) -> list[Triple]:
        quads = parse_rdf(
            response.content, "ntriples", source=self.query_url, rename_blank_nodes=False
        )
        return [Triple(q.subject, q.predicate, q.object) for q in quads]

    def select(self, query: str, bindings: Mapping[str, Term] | None = None) -> SelectResult:
        """Run a SELECT query.

        Raises
        ------
        QuerySyntaxError
            The server rejected the query (HTTP 400) with its message and line.
        StoreUnavailableError
            The endpoint is unreachable, times out, refuses (401/403) or fails (5xx).
        StoreError
            The answer is not a SELECT result.
        """
        doc = self._json(self._query(self._bind(query, bindings), _RESULTS_JSON))
        if "boolean" in doc:
            raise StoreError("not a SELECT query")
        return self._select_doc(doc)

    def ask(self, query: str, bindings: Mapping[str, Term] | None = None) -> bool:
        """Run an ASK query (raises like :meth:`select`)."""
        doc = self._json(self._query(self._bind(query, bindings), _RESULTS_JSON))
        if not isinstance(doc.get("boolean"), bool):
            raise StoreError("not an ASK query")
        return bool(doc["boolean"])

    def construct(self, query: str, bindings: Mapping[str, Term] | None = None) -> list[Triple]:
        """Run a CONSTRUCT or DESCRIBE query (raises like :meth:`select`).

        On Virtuoso a DESCRIBE gets ``DEFINE sql:describe-mode "CBD"``: its default mode finds
        nothing without ``FROM``; CBD over the union is what Oxigraph returns.
        """
        text = self._bind(query, bindings)
        if query_form(text) == "describe" and self.is_virtuoso:
            text = f'DEFINE sql:describe-mode "CBD" {text}'
        return self._triples(self._query(text, _NTRIPLES))

    def raw_query(
        self, query: str, bindings: Mapping[str, Term] | None = None
    ) -> SelectResult | bool | list[Triple]:
        """Run any query form; returns ``SelectResult``, ``bool`` or ``list[Triple]``."""
        form = query_form(query)
        if form in ("construct", "describe"):
            return self.construct(query, bindings)
        doc = self._json(self._query(self._bind(query, bindings), _RESULTS_JSON))
        if isinstance(doc.get("boolean"), bool):
            return bool(doc["boolean"])
        return self._select_doc(doc)

    # -- writes ---------------------------------------------------------------------------------

    def _update_text(self, text: str) -> None:
        self._request(
            self.update_url,
            what="update",
            content=text.encode("utf-8"),
            headers={
                "Content-Type": "application/sparql-update; charset=utf-8",
                "Accept": _RESULTS_JSON,
            },
        )

    def update(self, update: str, bindings: Mapping[str, Term] | None = None) -> None:
        """Run a SPARQL 1.1 update in one request.

        On Virtuoso the update's dataset is ``default_graph`` as its default graph and every
        named graph (as Oxigraph's update sees its default graph and its named graphs).

        Raises
        ------
        QuerySyntaxError
            The server rejected the update (HTTP 400).
        StoreUnavailableError
            The endpoint is unreachable or refuses.
        StoreError
            The server ran and rejected it.
        """
        text = self._bind(update, bindings)
        if self.is_virtuoso:
            # The dataset of the update: our default graph, and every named graph for GRAPH
            # patterns (naming only a default graph would leave the named ones out). On the
            # first line, so that the server's line numbers stay those of the user's text.
            defines = [f"DEFINE input:default-graph-uri {n3(IRI(self.default_graph))}"]
            defines += [f"DEFINE input:named-graph-uri {n3(IRI(g))}" for g in self.graphs()]
            text = " ".join(defines) + " " + text
        self._update_text(text)

    def _target(self, graph: str | None) -> IRI:
        return IRI(graph if graph is not None else self.default_graph)

    def _stored(self, quads: Iterable[Quad]) -> list[Quad]:
        """``quads`` with their graph as stored (``None`` -> ``default_graph``), deduplicated."""
        return list(
            dict.fromkeys(
                Quad(q.subject, q.predicate, q.object, self._target(q.graph)) for q in quads
            )
        )

    def _insert_request(self, quads: Sequence[Quad]) -> None:
        body = _data_block(quads)
        if any(_has_bnode(q) for q in quads):
            # INSERT DATA may not hold blank nodes on Virtuoso; a template with an empty WHERE may.
            self._update_text(f"INSERT {{\n{body}\n}} WHERE {{ }}")
        else:
            self._update_text(f"INSERT DATA {{\n{body}\n}}")

    def insert(self, quads: Iterable[Quad]) -> int:
        """Add ``quads`` in one update request; returns how many were new.

        Raises
        ------
        StoreError
            On an unsafe term or a rejected request.
        StoreUnavailableError
            The endpoint is unreachable or refuses.
        """
        batch = self._checked(self._stored(quads))
        if not batch:
            return 0
        targets = sorted({str(q.graph) for q in batch})
        before = sum(self.count(graph=g) for g in targets)
        self._insert_request(batch)
        return sum(self.count(graph=g) for g in targets) - before

    def remove(self, quads: Iterable[Quad]) -> int:
        """Remove ``quads`` (one ``DELETE DATA`` request); returns how many were there.

        Blank nodes cannot be named across requests, so quads holding them are skipped.

        Raises
        ------
        StoreError, StoreUnavailableError
            As :meth:`insert`.
        """
        batch = [q for q in self._checked(self._stored(quads)) if not _has_bnode(q)]
        if not batch:
            return 0
        targets = sorted({str(q.graph) for q in batch})
        before = sum(self.count(graph=g) for g in targets)
        self._update_text(f"DELETE DATA {{\n{_data_block(batch)}\n}}")
        return before - sum(self.count(graph=g) for g in targets)

    @staticmethod
    def _checked(quads: list[Quad]) -> list[Quad]:
        for q in quads:
            try:
                n3(q.subject), n3(q.predicate), n3(q.object)
            except ValueError as exc:
                raise StoreError(f"invalid term in {q!r}: {exc}") from exc
        return quads

    def load(
        self,
        data: bytes | str | Path,
        *,
        format: RdfFormat | None = None,
        graph: str | None = None,
        base_iri: str | None = None,
        source: str | None = None,
    ) -> int:
        """Parse ``data`` locally, then add it all or nothing (see the module notes).

        Raises
        ------
        RdfParseError
            The data is malformed: nothing is sent.
        InputError
            The format cannot be determined.
        StoreUnavailableError, StoreError
            The endpoint failed; the target graphs are unchanged.
        """
        return self.load_many([(data, format, source)], graph=graph, base_iri=base_iri)[0]

    def load_many(
        self,
        items: Sequence[tuple[bytes | str | Path, RdfFormat | None, str | None]],
        *,
        graph: str | None = None,
        base_iri: str | None = None,
    ) -> list[int]:
        """Load several sources (``(data, format, source name)``) with ONE commit.

        Returns the new triples per source. Raises like :meth:`load`.
        """
        # Parsed locally (Oxigraph) first: a malformed source raises before any request.
        uploads = parse_for_upload(items, graph=graph, base_iri=base_iri)
        load_id = uuid.uuid4().hex
        staged: list[tuple[int, IRI, IRI]] = []  # (source index, staging graph, target graph)
        counts = [0] * len(items)
        try:
            for i, parts in enumerate(uploads):
                for part in parts:
                    staging = IRI(f"{_STAGING}{load_id}:{len(staged)}")
                    staged.append((i, staging, self._target(part.graph)))
                    self._stage(staging, part)
            for i, staging, target in staged:
                result = self.select(
                    _rq("endpoint_count_new.rq"), {"staging": staging, "target": target}
                )
                counts[i] += int(str(result.rows[0]["n"])) if result.rows else 0
            if staged:
                self._update_text(_commit_operation([(s, t) for _, s, t in staged]))
        except BaseException:
            self._drop_quietly([s for _, s, _ in staged])
            raise
        self._drop_quietly([s for _, s, _ in staged])
        logger.debug("loaded %s new triples into %s", counts, self.query_url)
        return counts

    def _stage(self, staging: IRI, part: UploadGraph) -> None:
        """Write one graph's share of a source into the fresh graph ``staging``."""
        crud = self.graph_store_url
        if crud is not None:
            # One request per graph keeps blank nodes shared across the whole graph.
            self._request(
                crud,
                what="graph store POST",
                params={"graph": str(staging)},
                content=part.with_bnodes + part.ground,
                headers={"Content-Type": "application/n-triples; charset=utf-8"},
            )
            return
        # N-Triples as written by Oxigraph is valid (and escaped) SPARQL triple syntax.
        target = n3(staging)
        if part.with_bnodes:
            # Blank nodes must stay in one request; Virtuoso refuses them in INSERT DATA.
            body = part.with_bnodes.decode("utf-8")
            self._update_text(f"INSERT {{ GRAPH {target} {{\n{body}}} }} WHERE {{ }}")
        lines = part.ground.decode("utf-8").splitlines()
        for start in range(0, len(lines), self.batch_size):
            body = "\n".join(lines[start : start + self.batch_size])
            self._update_text(f"INSERT DATA {{ GRAPH {target} {{\n{body}\n}} }}")

    def _drop_quietly(self, graphs: Sequence[IRI]) -> None:
        if not graphs:
            return
        try:
            self._update_text(" ;\n".join(f"DROP SILENT GRAPH {n3(g)}" for g in graphs))
        except StoreError as exc:
            # Already failing: report the original error; leftovers go with the next clear().
            logger.warning("could not drop the staging graphs %s: %s", graphs, exc)

    def clear(self, *, graph: str | None = None) -> None:
        """Remove ``graph``'s triples, or (``None``) every non-system graph's, in one request.

        Raises
        ------
        StoreUnavailableError, StoreError
            When the endpoint fails.
        """
        if graph is not None:
            self._update_text(f"CLEAR SILENT GRAPH {n3(IRI(graph))}")
            return
        targets = self._all_graphs()
        if targets:
            self._update_text(" ;\n".join(f"CLEAR SILENT GRAPH {n3(IRI(g))}" for g in targets))

    # -- inspection -----------------------------------------------------------------------------

    def _is_system(self, graph: str) -> bool:
        return graph in self._system or _SYSTEM_PATTERN.match(graph) is not None

    def _all_graphs(self) -> list[str]:
        """Every non-system graph holding triples: named graphs, the default one, staging ones."""
        result = self.select(_rq("endpoint_graphs.rq"))
        return sorted(
            str(g) for g in result.column("g") if isinstance(g, IRI) and not self._is_system(g)
        )

    def graphs(self) -> list[str]:
        """The named graphs holding triples (not the default, staging or system graphs)."""
        return [
            g for g in self._all_graphs() if g != self.default_graph and not g.startswith(_STAGING)
        ]

    def count(self, *, graph: str | None = None) -> int:
        """Triples in ``graph`` (``None``: in the default graph and all named graphs)."""
        if graph is None:
            return sum(self.count(graph=g) for g in self._data_graphs())
        result = self.select(_rq("endpoint_count_graph.rq"), {"graph": IRI(graph)})
        if not result.rows or "n" not in result.rows[0]:
            return 0
        return int(str(result.rows[0]["n"]))

    def _data_graphs(self) -> list[str]:
        return [g for g in self._all_graphs() if not g.startswith(_STAGING)]

    def _graph_triples(self, graph: str) -> list[Triple]:
        return self.construct(_rq("endpoint_construct_graph.rq"), {"graph": IRI(graph)})

    def export(self, *, graph: str | None = None, format: RdfFormat = "turtle") -> bytes:
        """Serialise ``graph`` or everything (quads for N-Quads/TriG, the union otherwise).

        Raises
        ------
        StoreUnavailableError, StoreError
            When the endpoint or the serialisation fails.
        """
        if graph is not None:
            triples = self._graph_triples(graph)
            if format in ("nquads", "trig"):
                return serialize_quads([Quad(*t) for t in triples], format)
            return serialize_triples(triples, format)
        quads: list[Quad] = []
        for g in self._data_graphs():
            name = None if g == self.default_graph else IRI(g)
            quads.extend(Quad(*t, name) for t in self._graph_triples(g))
        if format in ("nquads", "trig"):
            return serialize_quads(quads, format)
        union = dict.fromkeys(Triple(q.subject, q.predicate, q.object) for q in quads)
        return serialize_triples(list(union), format)

    def state_token(self) -> str | None:
        """``None``: other clients may change the endpoint at any time."""
        return None

    def close(self) -> None:
        """Close the HTTP connections."""
        self._client.close()
