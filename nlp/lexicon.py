"""The domain lexicon: the words people use for terrain, hazards, zones, obstacles, robots, objects
and tasks, read from the ontology's and the store's ``rdfs:label`` / ``skos:altLabel`` values.

Nothing here is a hard-coded word list: a new site's zone names, or a new terrain kind in the
ontology, are recognised as soon as they are in the store (or the packaged ontology).
"""

from __future__ import annotations

__all__ = ["KINDS", "LexEntry", "Lexicon", "load_lexicon", "normalise_phrase", "ontology_store"]

import logging
import math
import re
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

from kg import IRI, Literal, OxigraphStore, Store
from kg.regions import thing_regions
from ontology.loader import ontology_turtle
from ontology.namespaces import INTERO

logger = logging.getLogger(__name__)

KINDS: tuple[str, ...] = ("zone", "obstacle", "robot", "object", "task", "terrain", "hazard")
_TOP_KIND = {
    INTERO.Zone: "zone",
    # a place named in an earlier rationale: later texts that name it again refer to it
    INTERO.MentionedPlace: "zone",
    INTERO.Obstacle: "obstacle",
    INTERO.Robot: "robot",
    INTERO.SiteObject: "object",
    INTERO.Task: "task",
    INTERO.TerrainType: "terrain",
    INTERO.HazardType: "hazard",
}
# When a thing is both (a zone that is also a task's object), the more specific kind wins.
_KIND_RANK = {
    "terrain": 0,
    "hazard": 0,
    "robot": 1,
    "zone": 2,
    "obstacle": 3,
    "object": 4,
    "task": 5,
}
# Places whose regions come this close (metres) are each other's neighbours ("by", "next to").
TOUCHING_M = 2.0
_SPACES = re.compile(r"\s+")
_ARTICLE = re.compile(r"^(?:the|a|an)\s+")


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def normalise_phrase(text: str, *, strip_article: bool = False) -> str:
    """Lower case and single spaces (and no leading article when asked): how phrases compare."""
    out = _SPACES.sub(" ", text.strip().lower())
    return _ARTICLE.sub("", out) if strip_article else out


@dataclass(frozen=True, slots=True)
class LexEntry:
    """One named thing: its IRI, kind (one of :data:`KINDS`), preferred label and all names."""

    iri: str
    kind: str
    label: str
    phrases: tuple[str, ...]
    classes: frozenset[str] = frozenset()
    site: str | None = None
    robot_id: str | None = None
    # words saying the condition is not there ("full width" for a narrow passage)
    absent: tuple[str, ...] = ()
    # the terrain kinds a place is declared to have (``intero:hasTerrain``)
    terrain: frozenset[str] = frozenset()
    # what the site model says the thing is (its ``rdfs:comment``): "Paved slab at the foot of ..."
    comment: str = ""


@dataclass(frozen=True)
class Lexicon:
    """All entries, with lookups by IRI and by phrase."""

    entries: tuple[LexEntry, ...]
    # pairs of zones or obstacles whose regions touch on a grid map (both orders): "the lane by
    # the bricks" is the lane beside the brick stack
    touching: frozenset[tuple[str, str]] = frozenset()
    _by_iri: dict[str, LexEntry] = field(default_factory=dict, repr=False, compare=False)
    _by_phrase: dict[str, list[LexEntry]] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_phrase: dict[str, list[LexEntry]] = defaultdict(list)
        for e in self.entries:
            self._by_iri[e.iri] = e
            for p in e.phrases:
                by_phrase[p].append(e)
        self._by_phrase.update(by_phrase)

    def __len__(self) -> int:
        return len(self.entries)

    def get(self, iri: str) -> LexEntry | None:
        return self._by_iri.get(iri)

    def of_kind(self, *kinds: str) -> list[LexEntry]:
        return [e for e in self.entries if e.kind in kinds]

    def lookup(self, phrase: str, *kinds: str) -> list[LexEntry]:
        """Entries named ``phrase`` (normalised), optionally of the given kinds."""
        found = self._by_phrase.get(normalise_phrase(phrase), []) or self._by_phrase.get(
            normalise_phrase(phrase, strip_article=True), []
        )
        return [e for e in found if not kinds or e.kind in kinds]

    def resolve_zone(self, name_or_iri: str) -> LexEntry | None:
        """The zone (or obstacle) an IRI or a name given by a user refers to, if any."""
        if name_or_iri in self._by_iri:
            return self._by_iri[name_or_iri]
        found = self.lookup(name_or_iri, "zone", "obstacle")
        return found[0] if found else None

    def robot(self, robot_id: str) -> LexEntry | None:
        """The robot with ``intero:robotId`` (or a label) ``robot_id``."""
        key = robot_id.strip().lower()
        for e in self.entries:
            if e.kind == "robot" and (e.robot_id or "").lower() == key:
                return e
        found = self.lookup(robot_id, "robot")
        return found[0] if found else None

    def neighbours(self, iri: str) -> set[str]:
        """The zones and obstacles whose regions touch the region of ``iri``."""
        return {b for a, b in self.touching if a == iri}

    def with_entries(self, extra: Iterable[LexEntry]) -> Lexicon:
        return Lexicon((*self.entries, *extra), self.touching)


@cache
def ontology_store() -> OxigraphStore:
    """The packaged ontology in a private in-memory store (read once)."""
    store = OxigraphStore(None)
    store.load(ontology_turtle(), format="turtle")
    return store


def _hierarchy(stores: Iterable[Store]) -> dict[str, set[str]]:
    """Class -> the lexicon kinds of the top classes it is (reflexively) a subclass of."""
    subclasses: dict[str, set[str]] = defaultdict(set)
    for s in stores:
        for row in s.select(_query("class_hierarchy.rq")).rows:
            subclasses[str(row["super"])].add(str(row["cls"]))
    kinds: dict[str, set[str]] = defaultdict(set)
    for top, kind in _TOP_KIND.items():
        seen, todo = {str(top)}, [str(top)]
        while todo:  # a walk down from each top class; `seen` guards against subclass cycles
            for sub in subclasses.get(todo.pop(), ()):
                if sub not in seen:
                    seen.add(sub)
                    todo.append(sub)
        for cls in seen:
            kinds[cls].add(kind)
    return kinds


def _text(term: object) -> str | None:
    return term.value if isinstance(term, Literal) else None


def load_lexicon(
    store: Store | None = None, *, site: str | None = None, include_ontology: bool = True
) -> Lexicon:
    """Build the lexicon from the packaged ontology and the labels in ``store``.

    Parameters
    ----------
    store
        Site data (zones, obstacles, robots, ...) and possibly more labels for terrain and hazard
        kinds. ``None``: the packaged ontology only.
    site
        When given, zones contained (``bot:containsZone``) in another site are left out.
    include_ontology
        Also read ``ontology/intero.ttl`` (so the store need not hold the ontology).

    Raises
    ------
    kg.StoreError
        When a query fails.
    """
    sources: list[Store] = []
    if include_ontology:
        sources.append(ontology_store())
    if store is not None:
        sources.append(store)
    hierarchy = _hierarchy(sources)
    labels: dict[str, str] = {}
    phrases: dict[str, list[str]] = defaultdict(list)
    classes: dict[str, set[str]] = defaultdict(set)
    sites: dict[str, str] = {}
    robot_ids: dict[str, str] = {}
    absent: dict[str, list[str]] = defaultdict(list)
    terrain: dict[str, set[str]] = defaultdict(set)
    comments: dict[str, str] = {}
    for s in sources:
        for row in s.select(_query("lexicon_labels.rq")).rows:
            thing, cls = str(row["thing"]), str(row["cls"])
            if cls not in hierarchy:
                continue
            classes[thing].add(cls)
            label, alt, rid = (
                _text(row.get("label")),
                _text(row.get("alt")),
                _text(row.get("robotId")),
            )
            if row.get("site") is not None:
                sites[thing] = str(row["site"])
            for name in (label, alt, rid):
                if name and normalise_phrase(name) and normalise_phrase(name) not in phrases[thing]:
                    phrases[thing].append(normalise_phrase(name))
            if label and thing not in labels:
                labels[thing] = label
            if rid:
                robot_ids[thing] = rid
            gone = _text(row.get("absent"))
            if gone and normalise_phrase(gone) not in absent[thing]:
                absent[thing].append(normalise_phrase(gone))
            if row.get("terrain") is not None:
                terrain[thing].add(str(row["terrain"]))
            comment = _text(row.get("comment"))
            if comment and thing not in comments:
                comments[thing] = comment
    entries: list[LexEntry] = []
    for thing, names in phrases.items():
        if site is not None and thing in sites and sites[thing] != site:
            continue
        kinds = {k for c in classes[thing] for k in hierarchy.get(c, ())}
        if not kinds:
            continue
        kind = min(kinds, key=lambda k: _KIND_RANK[k])
        entries.append(
            LexEntry(
                iri=thing,
                kind=kind,
                label=labels.get(thing, names[0]),
                phrases=tuple(names),
                classes=frozenset(classes[thing]),
                site=sites.get(thing),
                robot_id=robot_ids.get(thing),
                absent=tuple(absent.get(thing, ())),
                terrain=frozenset(terrain.get(thing, ())),
                comment=comments.get(thing, "") if kind in ("zone", "obstacle") else "",
            )
        )
    entries.sort(key=lambda e: (KINDS.index(e.kind), e.iri))
    places = [e.iri for e in entries if e.kind in ("zone", "obstacle")]
    lex = Lexicon(tuple(entries), _touching(store, places) if store is not None else frozenset())
    logger.debug("lexicon: %d entries", len(lex))
    return lex


def _touching(store: Store, places: list[str]) -> frozenset[tuple[str, str]]:
    """The pairs of ``places`` whose regions come within :data:`TOUCHING_M` of each other on a
    grid map."""
    out: set[tuple[str, str]] = set()
    for row in store.select(_query("grid_maps.rq")).python_rows():
        try:
            shape, res = (int(row["rows"]), int(row["cols"])), float(row["res"])
        except (TypeError, ValueError):
            continue  # a malformed map header is reported where the map is used
        if shape[0] <= 0 or shape[1] <= 0 or res <= 0:
            continue
        regions = thing_regions(store, str(row["map"]), shape=shape, res=res)
        out |= regions.touching(places, cells=max(1, math.ceil(TOUCHING_M / res)))
    return frozenset(out)


def entry_iri(entry: LexEntry) -> IRI:
    return IRI(entry.iri)
