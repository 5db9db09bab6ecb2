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
- ``replace(remove, add)``: ONE operation ``DELETE { ground quads } INSERT { quads } WHERE { }``
  (``DELETE DATA`` / an ``INSERT`` template alone when one side is empty). Virtuoso runs one
  operation as one transaction: when the server rejects it (tested: an ill-typed
  ``xsd:integer`` in ``add``) nothing of it is applied, so ``remove`` stays. Terms are checked
  locally first (an unsafe IRI sends nothing). Blank nodes in ``remove`` are refused (they
  cannot be named across requests); in ``add`` they become fresh nodes. The returned counts
  come from queries around the operation (off under concurrent writers). Two Virtuoso 7.2
  defects are worked around (both measured):

  * its ``DELETE``/``INSERT`` drops a quad that is in both templates (SPARQL keeps it), so such
    quads are left out of the ``DELETE``;
  * it does not delete a language-tagged literal with non-ASCII text (``"Ünï"@en``) in a request
    naming more than one graph (``DELETE DATA`` too, so ``remove`` as well): after such a
    request ``remove``/``replace`` look for what should be gone and delete it again, one graph
    per request. Only then is the deletion a second step; if that step fails, the old quads
    stay next to the new ones (nothing is lost, the error is raised).
- ``update`` with several operations (``op1 ; op2``): NOT atomic on Virtuoso, which keeps the
  operations that ran before a failing one (tested; Oxigraph undoes them). One operation is.
- ``clear()`` of everything: one request of ``CLEAR SILENT GRAPH`` operations (they do not fail).

Answers cut by the server (measured on Virtuoso 7.2, tests/kg/test_endpoint_paging.py)
--------------------------------------------------------------------------------------
Virtuoso cuts every answer at ``[SPARQL] ResultSetMaxRows`` rows (10000 in a stock Debian
``virtuoso.ini``) without an error: a SELECT then carries the header ``X-SPARQL-MaxRows``, a
CONSTRUCT (and a Graph Store GET) nothing at all. Hence:

- ``export`` and the store's own whole-graph reads (``graphs``) never trust one answer: they page
  a SELECT sorted in a subquery (``SELECT * { { SELECT ... ORDER BY ?s ?p ?o } } OFFSET LIMIT``;
  a plain ``ORDER BY ... OFFSET`` past ``MaxSortedTopRows``, 10000, fails with SR353), shrink the
  page to the server's cap when an answer is cut, and compare what they read with ``count``
  (a ``COUNT(*)``, one row): a difference raises ``StoreError`` instead of exporting less.
- A user's ``select`` whose answer reaches the cap (the header says so), or a ``construct`` with
  at least as many triples as the cap (read once with ``bif:cfg_item_value`` on Virtuoso), is
  reported: ``on_truncated="error"`` (the default) raises ``StoreError`` naming the cap, so no
  caller plans on a silently partial answer; ``"warn"`` logs a warning and returns the cut
  answer. An answer of exactly the cap's size is reported too (the server cannot tell them
  apart). Page such queries with ``ORDER BY`` + ``LIMIT``/``OFFSET``, or raise the server's
  limit.
"""

from __future__ import annotations

__all__ = ["DEFAULT_GRAPH", "SparqlEndpointStore"]

import json
import logging
import re
import time
import uuid
from collections.abc import Iterable, Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any, BinaryIO, Literal
from urllib.parse import urlencode

import httpx

from kg._endpoint_stream import XmlResults, ntriples
from kg._forms import query_form
from kg._oxigraph import (
    UploadGraph,
    data_block,
    parse_for_upload,
    parse_rdf,
    serialize_quads,
    serialize_triples,
)
from kg._results import (
    RowLimitReached,
    Sink,
    check_format,
    write_boolean,
    write_graph,
    write_solutions,
)
from kg.errors import (
    QuerySyntaxError,
    QueryTimeoutError,
    ResultLimitError,
    StoreError,
    StoreUnavailableError,
)
from kg.store import (
    DATASET_FORMATS,
    QueryLimits,
    QueryOutcome,
    RdfFormat,
    ResultKind,
    SelectResult,
)
from kg.terms import IRI, BNode, Quad, Term, Triple, bind, n3
from kg.terms import Literal as RdfLiteral
from ontology.namespaces import PREFIXES, RDF, XSD

logger = logging.getLogger(__name__)

DEFAULT_GRAPH = "https://w3id.org/intero/graph/default"
_STAGING = "urn:x-intero:staging:"
_QUERIES = Path(__file__).resolve().parent / "queries"
_RESULTS_JSON = "application/sparql-results+json"
_RESULTS_XML = "application/sparql-results+xml"
_MAX_ROWS_HEADER = "x-sparql-maxrows"  # Virtuoso: the answer reached ResultSetMaxRows
_NTRIPLES = "application/n-triples"
_FORM = "application/x-www-form-urlencoded"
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
            return RdfLiteral(value, RDF.langString, str(lang).lower())
        return RdfLiteral(value, str(obj.get("datatype") or XSD.string))
    raise StoreError(f"unsupported term in the results: {obj!r}")


_VIRTUOSO_PREFIX = re.compile(r"^Virtuoso \w+ Error (SP\d+): SPARQL compiler, line \d+: ")


def _short_virtuoso(message: str) -> str:
    """Virtuoso's compiler message without its code and line (the error carries the line)."""
    match = _VIRTUOSO_PREFIX.match(message)
    if match is None:
        return message
    return f"{message[match.end() :]} (Virtuoso {match.group(1)})"


def _never_connected(exc: BaseException) -> bool:
    """Whether ``exc`` is a request that failed before reaching the server."""
    return isinstance(exc, StoreUnavailableError) and isinstance(exc.__cause__, httpx.ConnectError)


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
    page_size
        Rows per request when the store reads a whole graph (``export``, ``graphs``); shrunk to
        the server's cap when an answer comes back cut.
    on_truncated
        What a user's ``select``/``construct`` whose answer the server cut does: ``"error"``
        raises ``StoreError``, ``"warn"`` logs a warning and returns the cut answer.

    Raises
    ------
    StoreError
        For an unknown ``auth`` scheme, a ``page_size`` below 1 or an unknown ``on_truncated``.
        The endpoint is contacted on first use only.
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
        page_size: int = 10_000,
        on_truncated: Literal["error", "warn"] = "error",
    ) -> None:
        self.query_url = query_url
        self.update_url = update_url or query_url
        self.default_graph = default_graph
        self.batch_size = batch_size
        if page_size < 1:
            raise StoreError(f"page_size must be positive, not {page_size}")
        if on_truncated not in ("error", "warn"):
            raise StoreError(f"on_truncated must be 'error' or 'warn', not {on_truncated!r}")
        self.page_size = page_size
        self.on_truncated = on_truncated
        # The server's ResultSetMaxRows once known (from a cut answer, or asked on Virtuoso).
        self._max_rows: int | None = None
        self._max_rows_asked = False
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
        self._check(response, url=url, what=what)
        return response

    def _check(self, response: httpx.Response, *, url: str, what: str) -> None:
        """Map an error status to an intero error (the body must have been read)."""
        server = response.headers.get("server")
        if server and self._server is None:
            self._server = server
        if response.is_success:
            return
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
                _short_virtuoso(message),
                source=f"<{what}>",
                line=int(match.group(1)) if match else None,
            )
        if status == 500 and message.startswith("Virtuoso"):
            # The server ran the request and rejected it: an error of the request, not an outage.
            if re.search(r"Error SP0\d\d", message):
                match = _LINE.search(message)
                raise QuerySyntaxError(
                    _short_virtuoso(message),
                    source=f"<{what}>",
                    line=int(match.group(1)) if match else None,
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

    def _select_response(self, text: str) -> tuple[dict[str, Any], int | None]:
        """The JSON results of ``text`` and the cap the server says the answer reached."""
        response = self._query(text, _RESULTS_JSON)
        cap: int | None = None
        header = response.headers.get(_MAX_ROWS_HEADER)
        if header is not None:
            try:
                cap = int(header)
            except ValueError:
                logger.warning(
                    "%s: unreadable %s header %r", self.query_url, _MAX_ROWS_HEADER, header
                )
            else:
                self._max_rows = cap
        return self._json(response), cap

    def _cut(self, what: str, size: int, cap: int) -> None:
        """Report an answer the server cut at its limit (see the module notes)."""
        message = (
            f"{self.query_url}: the server cut the {what} answer at its limit of {cap} rows "
            f"(Virtuoso [SPARQL] ResultSetMaxRows); got {size}. Page the query (ORDER BY with "
            "LIMIT/OFFSET) or raise the server's limit"
        )
        if self.on_truncated == "error":
            raise StoreError(message)
        logger.warning("%s", message)

    def _server_max_rows(self) -> int | None:
        """The server's answer limit: learnt from a cut answer, or asked once on Virtuoso."""
        if self._max_rows is None and not self._max_rows_asked and self.is_virtuoso:
            self._max_rows_asked = True
            try:
                doc, _ = self._select_response(_rq("endpoint_max_rows.rq"))
                value = self._select_doc(doc).rows[0].get("m")
                if value is not None and self._max_rows is None:
                    self._max_rows = int(str(value))
            except (StoreError, IndexError, ValueError) as exc:
                # Only a safety net for CONSTRUCT; SELECT answers carry the header anyway.
                logger.debug("could not read ResultSetMaxRows from %s: %s", self.query_url, exc)
        return self._max_rows

    def _check_triples(self, triples: list[Triple]) -> list[Triple]:
        cap = self._server_max_rows() if triples else None
        if cap is not None and len(triples) >= cap:
            self._cut("CONSTRUCT/DESCRIBE", len(triples), cap)
        return triples

    def _select_checked(self, doc: Mapping[str, Any], cap: int | None) -> SelectResult:
        result = self._select_doc(doc)
        if cap is not None and len(result) >= cap:
            self._cut("SELECT", len(result), cap)
        return result

    def _select_all(self, inner: str, *, expected: int | None = None) -> list[dict[str, Term]]:
        """Every row of ``inner`` (a SELECT with a total ``ORDER BY``), read page by page.

        The sort sits in a subquery: Virtuoso refuses ``ORDER BY ... OFFSET`` past its
        ``MaxSortedTopRows`` otherwise. A page the server cut (fewer rows than asked, with the
        cap header) shrinks the page size to the cap and the reading goes on. Stops at a short
        page that was not cut, or at ``expected`` rows.
        """
        rows: list[dict[str, Term]] = []
        size = min(self.page_size, self._max_rows or self.page_size)
        while True:
            text = f"SELECT * WHERE {{ {{\n{inner}\n}} }} OFFSET {len(rows)} LIMIT {size}"
            doc, cap = self._select_response(text)
            page = self._select_doc(doc).rows
            rows.extend(page)
            if expected is not None and len(rows) >= expected:
                return rows
            if cap is not None and len(page) >= cap and cap < size:
                logger.debug("%s cuts answers at %d rows: paging by %d", self.query_url, cap, cap)
                size = cap
                continue
            if len(page) < size:
                return rows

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
        """:meth:`kg.Store.select`, as the endpoint answers it.

        Raises
        ------
        QuerySyntaxError
            The server rejected the query (HTTP 400) with its message and line.
        StoreUnavailableError
            The endpoint is unreachable, times out, refuses (401/403) or fails (5xx).
        StoreError
            The answer is not a SELECT result, or the server cut it at its row limit (with
            ``on_truncated="error"``, see the module notes).
        """
        doc, cap = self._select_response(self._bind(query, bindings))
        if "boolean" in doc:
            raise StoreError("not a SELECT query")
        return self._select_checked(doc, cap)

    def ask(self, query: str, bindings: Mapping[str, Term] | None = None) -> bool:
        """:meth:`kg.Store.ask` (raises like :meth:`select`)."""
        doc, _ = self._select_response(self._bind(query, bindings))
        if not isinstance(doc.get("boolean"), bool):
            raise StoreError("not an ASK query")
        return bool(doc["boolean"])

    def construct(self, query: str, bindings: Mapping[str, Term] | None = None) -> list[Triple]:
        """:meth:`kg.Store.construct` (raises like :meth:`select`).

        On Virtuoso a DESCRIBE gets ``DEFINE sql:describe-mode "CBD"``: its default mode finds
        nothing without ``FROM``; CBD over the union is what Oxigraph returns.
        """
        text = self._bind(query, bindings)
        if query_form(text) == "describe" and self.is_virtuoso:
            text = f'DEFINE sql:describe-mode "CBD" {text}'
        return self._check_triples(self._triples(self._query(text, _NTRIPLES)))

    def raw_query(
        self, query: str, bindings: Mapping[str, Term] | None = None
    ) -> SelectResult | bool | list[Triple]:
        """Run any query form; returns ``SelectResult``, ``bool`` or ``list[Triple]``."""
        form = query_form(query)
        if form in ("construct", "describe"):
            return self.construct(query, bindings)
        doc, cap = self._select_response(self._bind(query, bindings))
        if isinstance(doc.get("boolean"), bool):
            return bool(doc["boolean"])
        return self._select_checked(doc, cap)

    def query_to(
        self,
        out: BinaryIO,
        query: str,
        *,
        format: str,
        bindings: Mapping[str, Term] | None = None,
        limits: QueryLimits | None = None,
        default_graphs: Sequence[str] | None = None,
        named_graphs: Sequence[str] | None = None,
    ) -> QueryOutcome:
        """:meth:`kg.Store.query_to` on the endpoint.

        The answer is asked for as SPARQL results XML or N-Triples, parsed as it arrives and
        written in ``format``; the reading stops (and the connection closes) at the row limit or
        the deadline. Each network read waits at most the time left (or the store's timeout,
        if shorter); the deadline is also checked every few hundred rows.

        Raises
        ------
        QuerySyntaxError, ResultFormatError, QueryTimeoutError, ResultLimitError
            As :meth:`kg.Store.query_to` says.
        StoreUnavailableError
            The endpoint is unreachable or refuses.
        StoreError
            The answer is malformed, or the server cut it at its own limit (``on_truncated``).
        """
        limits = limits or QueryLimits()
        start = time.monotonic()
        deadline = None if limits.timeout_s is None else start + limits.timeout_s
        text = self._bind(query, bindings)
        form = query_form(text)
        graph_answer = form in ("construct", "describe")
        if form is not None:
            check_format("graph" if graph_answer else form, format)  # type: ignore[arg-type]
        if form == "describe" and self.is_virtuoso:
            text = f'DEFINE sql:describe-mode "CBD" {text}'
        data = [("query", text)]
        data += [("default-graph-uri", g) for g in default_graphs or ()]
        data += [("named-graph-uri", g) for g in named_graphs or ()]

        def timed_out() -> QueryTimeoutError:
            return QueryTimeoutError(
                f"{self.query_url}: the query was stopped at its time limit of "
                f"{limits.timeout_s:g} s",
                limit_s=limits.timeout_s or 0.0,
            )

        def tick() -> None:
            if deadline is not None and time.monotonic() >= deadline:
                raise timed_out()

        base = self._client.timeout
        read_timeout = base.read
        if limits.timeout_s is not None:
            read_timeout = min(read_timeout or limits.timeout_s, limits.timeout_s)
        sink = Sink(out.write)
        kind: ResultKind
        try:
            with self._client.stream(
                "POST",
                self.query_url,
                content=urlencode(data).encode("ascii"),
                headers={
                    "Accept": _NTRIPLES if graph_answer else _RESULTS_XML,
                    "Content-Type": _FORM,
                },
                timeout=httpx.Timeout(
                    connect=base.connect, read=read_timeout, write=base.write, pool=base.pool
                ),
            ) as response:
                if not response.is_success:
                    response.read()
                self._check(response, url=self.query_url, what="query")
                chunks = response.iter_bytes()
                if graph_answer:
                    kind = "graph"
                    rows = write_graph(
                        sink,
                        ntriples(chunks),
                        format,
                        max_rows=limits.max_rows,
                        tick=tick,
                        prefixes=dict(PREFIXES),
                    )
                    cap = self._server_max_rows() if rows else None
                    if cap is not None and rows >= cap:
                        self._cut("CONSTRUCT/DESCRIBE", rows, cap)
                else:
                    results = XmlResults(chunks, source=self.query_url)
                    if results.boolean is not None:
                        kind, rows = "ask", 1
                        write_boolean(sink, results.boolean, format)
                    else:
                        kind = "select"
                        rows = write_solutions(
                            sink,
                            results.variables,
                            results.rows(),
                            format,
                            max_rows=limits.max_rows,
                            tick=tick,
                        )
                        header = response.headers.get(_MAX_ROWS_HEADER)
                        if header is not None and header.isdigit() and rows >= int(header):
                            self._cut("SELECT", rows, int(header))
        except RowLimitReached as exc:
            raise ResultLimitError(
                f"{self.query_url}: the answer has more than {limits.max_rows} rows, the row "
                f"limit; the first {exc.rows} were written",
                max_rows=exc.rows,
            ) from None
        except httpx.TimeoutException as exc:
            if deadline is not None and time.monotonic() >= deadline - 0.05:
                raise timed_out() from exc
            raise StoreUnavailableError(f"timed out ({exc})", location=self.query_url) from exc
        except httpx.TransportError as exc:
            raise StoreUnavailableError(f"unreachable ({exc})", location=self.query_url) from exc
        except SyntaxError as exc:
            raise StoreError(f"{self.query_url}: malformed N-Triples answer: {exc}") from exc
        return QueryOutcome(kind=kind, rows=rows, seconds=time.monotonic() - start)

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
        """:meth:`kg.Store.update` in one request.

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
        body = data_block(quads)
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
        self._update_text(f"DELETE DATA {{\n{data_block(batch)}\n}}")
        self._finish_deletion(batch, len(targets))
        return before - sum(self.count(graph=g) for g in targets)

    def replace(self, remove: Iterable[Quad], add: Iterable[Quad]) -> tuple[int, int]:
        """Remove ``remove``, then add ``add``, in ONE update operation; ``(removed, added)``.

        ``DELETE { ... } INSERT { ... } WHERE { }`` with ground data: one operation is one
        transaction on Virtuoso, so a request the server rejects leaves ``remove`` in place and
        adds nothing (see the module notes). A quad in both stays and counts in both.

        Raises
        ------
        StoreError
            On an unsafe term or a blank node in ``remove`` (nothing is sent), or when the
            server rejects the update (nothing of it is applied).
        StoreUnavailableError
            The endpoint is unreachable or refuses.
        """
        gone = self._checked(self._stored(remove))
        new = self._checked(self._stored(add))
        bnodes = [q for q in gone if _has_bnode(q)]
        if bnodes:
            raise StoreError(
                f"replace() cannot remove quads holding blank nodes (e.g. {bnodes[0]!r}); "
                "remove them with an update whose WHERE finds them"
            )
        if not gone and not new:
            return 0, 0
        # Virtuoso's DELETE/INSERT drops a quad that is in both templates (measured), where
        # SPARQL removes then adds it: such a quad is simply not deleted.
        in_both = set(gone) & set(new)
        to_delete = [q for q in gone if q not in in_both]
        targets = sorted({str(q.graph) for q in (*gone, *new)})
        present = len(self._present(gone)) if gone else 0
        before = sum(self.count(graph=g) for g in targets)
        if to_delete and new:
            self._update_text(
                f"DELETE {{\n{data_block(to_delete)}\n}}\n"
                f"INSERT {{\n{data_block(new)}\n}}\nWHERE {{ }}"
            )
        elif to_delete:
            self._update_text(f"DELETE DATA {{\n{data_block(to_delete)}\n}}")
        else:
            self._insert_request(new)
        self._finish_deletion(to_delete, len(targets))
        after = sum(self.count(graph=g) for g in targets)
        return present, after - before + present

    def _present(self, quads: Sequence[Quad], chunk: int = 200) -> list[Quad]:
        """Those of the ground ``quads`` (graphs as stored) that the endpoint holds."""
        found: list[Quad] = []
        for start in range(0, len(quads), chunk):
            part = quads[start : start + chunk]
            branches = " UNION ".join(
                f"{{ GRAPH {n3(IRI(str(q.graph)))} {{ {n3(q.subject)} {n3(q.predicate)} "
                f"{n3(q.object)} }} BIND({i} AS ?i) }}"
                for i, q in enumerate(part)
            )
            doc, _ = self._select_response(f"SELECT ?i WHERE {{ {branches} }}")
            indices = {int(str(row["i"])) for row in self._select_doc(doc).rows if "i" in row}
            found.extend(part[i] for i in sorted(indices))
        return found

    def _finish_deletion(self, deleted: Sequence[Quad], graphs: int) -> None:
        """Delete again, one graph per request, what a multi-graph request left behind.

        Virtuoso 7.2 does not delete a language-tagged literal with non-ASCII text when the
        request names more than one graph (measured: ``"Ünï"@en``; ``DELETE DATA`` and
        ``DELETE``/``INSERT`` alike), while a one-graph request does.
        """
        if graphs < 2 or not deleted:
            return
        left = self._present(deleted)
        by_graph: dict[str, list[Quad]] = {}
        for q in left:
            by_graph.setdefault(str(q.graph), []).append(q)
        for graph, quads in by_graph.items():
            logger.debug("deleting %d quads of %s again, alone", len(quads), graph)
            self._update_text(f"DELETE DATA {{\n{data_block(quads)}\n}}")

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
        written = False  # a staging request went through: there may be something to drop
        try:
            for i, parts in enumerate(uploads):
                for part in parts:
                    staging = IRI(f"{_STAGING}{load_id}:{len(staged)}")
                    staged.append((i, staging, self._target(part.graph)))
                    self._stage(staging, part)
                    written = True
            for i, staging, target in staged:
                result = self.select(
                    _rq("endpoint_count_new.rq"), {"staging": staging, "target": target}
                )
                counts[i] += int(str(result.rows[0]["n"])) if result.rows else 0
            if staged:
                self._update_text(_commit_operation([(s, t) for _, s, t in staged]))
        except BaseException as exc:
            # A request that could not even connect wrote nothing: no staging graph to drop,
            # and no warning about one before the real error.
            if written or not _never_connected(exc):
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
        rows = self._select_all(_rq("endpoint_graphs.rq"))
        return sorted(
            str(g)
            for g in (row.get("g") for row in rows)
            if isinstance(g, IRI) and not self._is_system(g)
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
        """All triples of ``graph``, paged, checked against its ``count`` (see the module notes).

        Raises
        ------
        StoreError
            When what was read is not what the graph holds (it changed meanwhile, or an answer
            was cut): never a silently partial export.
        """
        expected = self.count(graph=graph)
        if expected == 0:
            return []
        inner = self._bind(_rq("endpoint_graph_rows.rq"), {"graph": IRI(graph)})
        rows = self._select_all(inner, expected=expected)
        try:
            triples = list(
                dict.fromkeys(Triple(r["s"], r["p"], r["o"]) for r in rows)  # type: ignore[arg-type]
            )
        except KeyError as exc:
            raise StoreError(f"{self.query_url}: a row of <{graph}> lacks {exc}") from exc
        if len(triples) != expected:
            raise StoreError(
                f"{self.query_url}: read {len(triples)} distinct triples of <{graph}>, which holds "
                f"{expected}: it changed during the export, or the server cut an answer"
            )
        return triples

    def export(self, *, graph: str | None = None, format: RdfFormat = "turtle") -> bytes:
        """Serialise ``graph``, or everything (see :meth:`kg.Store.export`).

        Raises
        ------
        ResultFormatError
            RDF/XML and a predicate it cannot write.
        StoreUnavailableError, StoreError
            When the endpoint or the serialisation fails.
        """
        if graph is not None:
            triples = self._graph_triples(graph)
            if format in DATASET_FORMATS:
                return serialize_quads([Quad(*t) for t in triples], format)
            return serialize_triples(triples, format)
        quads: list[Quad] = []
        for g in self._data_graphs():
            name = None if g == self.default_graph else IRI(g)
            quads.extend(Quad(*t, name) for t in self._graph_triples(g))
        if format in DATASET_FORMATS:
            return serialize_quads(quads, format)
        union = dict.fromkeys(Triple(q.subject, q.predicate, q.object) for q in quads)
        return serialize_triples(list(union), format)

    def state_token(self) -> str | None:
        """``None``: other clients may change the endpoint at any time."""
        return None

    def close(self) -> None:
        """Close the HTTP connections."""
        self._client.close()
