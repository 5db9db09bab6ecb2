"""Places: the zone a record's cell lies in, and the places people name, linked by meaning.

A mention of a place is linked to the zone or obstacle it means by comparing its words with each
candidate's ``rdfs:label`` and ``skos:altLabel`` values, the words of its class ("pathway",
"gate", "material stack") and its label's initials ("EP" for the east pathway): fuzzy string
similarity (rapidfuzz) on the whole name and word by word (so that "the eastern footpath",
"fish mkt lane", "blok A" and "the laydown" find their zone), and, when a sentence-embedding
model is loaded, the cosine similarity of the embeddings. The best candidate wins when it is
good enough and clearly ahead of the next one; when two fit about equally well the mention stays
an unresolved place with both as ``candidates`` (an ambiguity, reported, never guessed); when
none fits it is an unresolved place of its own words.
"""

from __future__ import annotations

__all__ = [
    "WAY_NOUNS",
    "PlaceMatch",
    "PlaceResolver",
    "described_as",
    "name_head",
    "only_directions",
    "resolve_place",
    "unresolved_places",
    "zone_at",
]

import logging
import re
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache, lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rapidfuzz import fuzz, process
from spacy.lang.en.stop_words import STOP_WORDS

from kg import IRI, Quad, Store, literal
from kg.regions import MapRegions
from nlp.lexicon import LexEntry, Lexicon
from ontology.namespaces import INTERO

if TYPE_CHECKING:
    from nlp.semantic import SemanticModel

logger = logging.getLogger(__name__)

# Abbreviations people type in place names (English usage, not site vocabulary).
_COMPASS = frozenset(
    {"north", "south", "east", "west", "northeast", "northwest", "southeast", "southwest"}
)
ABBREVIATIONS = {
    "ln": "lane",
    "rd": "road",
    "st": "street",
    "mkt": "market",
    "ctr": "centre",
    "yd": "yard",
    "bldg": "building",
    "blk": "block",
    "hse": "house",
    "whse": "warehouse",
    "pkg": "parking",
    "no": "",
    "number": "",
    "nr": "",
    "num": "",
    "#": "",
}
_NUMBER_WORDS = {
    "one": "1",
    "two": "2",
    "three": "3",
    "four": "4",
    "five": "5",
    "six": "6",
    "seven": "7",
    "eight": "8",
    "nine": "9",
    "ten": "10",
    "first": "1",
    "second": "2",
    "third": "3",
}
# Words that say where, not what: "the eastern footpath" is the east pathway.
_ADJECTIVE_FORMS = {
    "eastern": "east",
    "western": "west",
    "northern": "north",
    "southern": "south",
    "easterly": "east",
    "westerly": "west",
}
# Nouns that name the same kind of place (English usage): "the eastern footpath" is the east
# pathway, "entrance 1" is gate 1, "the block pile" the block stack, "the hole" the excavation.
_PLACE_SYNONYMS: tuple[frozenset[str], ...] = (
    frozenset(
        {
            "pathway",
            "path",
            "footpath",
            "footway",
            "walkway",
            "lane",
            "corridor",
            "track",
            "passage",
            "passageway",
            "aisle",
        }
    ),
    frozenset({"gate", "entrance", "entry", "gateway", "exit"}),
    frozenset({"stack", "pile", "heap", "stockpile", "stash", "pallets"}),
    frozenset({"base", "pad", "foundation", "footing"}),
    frozenset({"cabin", "hut", "portacabin", "portakabin", "office"}),
    frozenset({"excavation", "hole", "pit", "dig", "trench", "hollow"}),
    frozenset({"ramp", "slope", "incline"}),
    frozenset({"yard", "compound"}),
    frozenset({"skip", "bin", "dumpster"}),
    frozenset({"barrier", "barriers", "railing", "railings", "guardrail"}),
    frozenset({"fence", "fencing"}),
    frozenset({"building", "block", "structure"}),
)
_SYNONYM_OF = {w: group for group in _PLACE_SYNONYMS for w in group}
# Head nouns of a way robots drive along: a place the site does not model named so is a pathway
# ("the service road", "the back lane"); the pathway's synonyms and the names of roads.
WAY_NOUNS = _SYNONYM_OF["pathway"] | {
    *("road", "roadway", "route", "street", "drive", "avenue", "alley", "gangway", "way", "strip")
}
# Words that say nothing of which place by themselves ("the edge", "the area").
_GENERIC = frozenset(
    {
        "edge",
        "side",
        "end",
        "area",
        "zone",
        "bit",
        "part",
        "spot",
        "place",
        "corner",
        "top",
        "bottom",
        "front",
        "back",
        "middle",
        "way",
        "site",
        "floor",
        "level",
        "ground",
        "one",
    }
)
# Prepositions that end a name's head phrase ("ramp to the yard", "lane past the stalls").
_NAME_PREPOSITIONS = frozenset(
    {"to", "by", "at", "on", "in", "of", "for", "from", "near", "behind", "beside", "along"}
    | {"past", "outside", "inside", "next", "off", "round", "around", "between", "under"}
)
_STOP = frozenset({"the", "a", "an", "of", "to", "by", "at", "on", "in", "this", "that", "our"})
_TOKEN = re.compile(r"[a-z0-9]+")
_CAMEL = re.compile(r"(?<!^)(?=[A-Z])")

RESOLVE_THRESHOLD = 0.78
"""Below this score a mention is not linked to a zone."""
AMBIGUITY_MARGIN = 0.04
SEMANTIC_FLOOR = 0.45
"""Below this fuzzy score embeddings are not consulted (nothing alike in the names)."""
"""Two candidates closer than this are an ambiguity."""


@cache
def _query(name: str) -> str:
    return (Path(__file__).parent / "queries" / name).read_text(encoding="utf-8")


def normalise_place(text: str) -> str:
    """Lower case, abbreviations and number words expanded, articles and punctuation gone."""
    words: list[str] = []
    for w in _TOKEN.findall(text.lower().replace("'s", "")):
        w = _ADJECTIVE_FORMS.get(w, w)
        w = _NUMBER_WORDS.get(w, w)
        w = ABBREVIATIONS.get(w, w)
        if w and w not in _STOP:
            words.append(w)
    # "quay3" -> "quay 3"
    out = " ".join(words)
    return re.sub(r"(?<=[a-z])(?=\d)|(?<=\d)(?=[a-z]{2,})", " ", out)


def only_directions(words: str) -> bool:
    """Whether ``words`` are compass directions alone ("south", "north to south"): a way to
    head, no place."""
    said = normalise_place(words).split()
    return bool(said) and set(said) <= _COMPASS


def _class_words(entry: LexEntry) -> list[str]:
    return [
        _CAMEL.sub(" ", c.rsplit("#", 1)[-1]).lower()
        for c in entry.classes
        if c.startswith(str(INTERO))
    ]


def _initials(phrase: str) -> str:
    words = [w for w in phrase.split() if w not in _STOP]
    return "".join(w[0] for w in words) if len(words) >= 2 else ""


# Nouns too general to name one place however a description uses them ("low ground on the
# west pathway" does not make every "ground" the muddy area).
_GENERAL_PLACE_NOUNS = frozenset(
    {"ground", "area", "zone", "place", "site", "part", "space", "road", "way", "path", "route"}
    | {"surface", "floor", "level", "spot", "section", "strip", "side", "end", "edge", "bit"}
)


def described_as(nlp: Any, entries: Sequence[LexEntry]) -> dict[str, str]:
    """The noun each place's description calls it, where it names that place alone: "Paved
    slab at the foot of the building ..." makes "the slab" the workspace. A description that
    opens with a clause ("Delivery trucks come in here") calls its place nothing; a noun of
    another place's names, of two descriptions or too general to name one place is left out."""
    heads: dict[str, str] = {}
    for e in entries:
        if e.kind not in ("zone", "obstacle") or not e.comment:
            continue
        doc = nlp(re.split(r"[;:.]", e.comment, maxsplit=1)[0])
        chunk = next(iter(doc.noun_chunks), None)
        if chunk is None or chunk.root.dep_ != "ROOT" or doc[: chunk.start].text.strip():
            continue  # not a description opening with what the place is
        head = chunk.root.lower_
        if len(head) >= 3 and head.isalpha() and head not in _GENERAL_PLACE_NOUNS:
            heads[e.iri] = head
    counts = Counter(heads.values())
    named = Counter(
        w
        for e in entries
        if e.kind in ("zone", "obstacle")
        for p in e.phrases
        for w in set(normalise_place(p).split())
    )
    return {iri: head for iri, head in heads.items() if counts[head] == 1 and named[head] == 0}


@dataclass(frozen=True, slots=True)
class PlaceMatch:
    """The zone a mention means (``iri``) with a confidence, or the candidates of an ambiguity."""

    iri: str | None
    score: float
    candidates: tuple[str, ...] = ()


class PlaceResolver:
    """Links place mentions to the zones and obstacles of a lexicon (see the module docstring)."""

    def __init__(
        self,
        lexicon: Lexicon,
        *,
        semantic: SemanticModel | None = None,
        threshold: float = RESOLVE_THRESHOLD,
        described: dict[str, str] | None = None,
    ) -> None:
        """``described``: a place's IRI to the noun its description calls it ("slab" for "Paved
        slab at the foot of the building"), from :func:`described_as`."""
        self.threshold = threshold
        self.semantic = semantic
        self._entries = [e for e in lexicon.entries if e.kind in ("zone", "obstacle")]
        self._kind = {e.iri: e.kind for e in self._entries}
        self._names: list[tuple[LexEntry, str, str]] = []  # entry, name, its head noun
        self._initials: dict[str, set[str]] = {}
        self._heads: dict[str, set[str]] = {}
        for e in self._entries:
            if described and e.iri in described:
                self._names.append((e, described[e.iri], described[e.iri]))
            for p in e.phrases:
                n = normalise_place(p)
                if n:
                    self._names.append((e, n, _head_noun(p)))
                ini = _initials(n)
                if ini:
                    self._initials.setdefault(ini, set()).add(e.iri)
            for cw in _class_words(e):
                self._names.append((e, f"{normalise_place(e.label)} {cw}", cw.split()[-1]))
        # which names hold each word: a mention is compared only with the names it could match
        self._holding: dict[str, list[int]] = {}
        for k, (_, name, _) in enumerate(self._names):
            for w in dict.fromkeys(name.split()):
                self._holding.setdefault(w, []).append(k)
        self._name_texts = [name for _, name, _ in self._names]
        self._holding_cache: dict[tuple[str, Callable[[str, str], bool]], frozenset[int]] = {}
        self._fuzzy_cache: dict[str, dict[str, float]] = {}
        self._kind_cache: dict[str, frozenset[str]] = {}
        self._literal_cache: dict[str, dict[str, float]] = {}
        self._vectors = None
        if semantic is not None and self._names:
            self._vectors = semantic.encode([n for _, n, _ in self._names])

    def of_kind(self, noun: str) -> frozenset[str]:
        """The zones whose names have ``noun`` (or a synonym: "lane", "path") as head noun."""
        word = normalise_place(noun)
        found = self._kind_cache.get(word)
        if found is None:
            found = frozenset(
                e.iri
                for e, _, head in self._names
                if e.kind == "zone" and word and _word_likeness(word, head) >= 0.9
            )
            if len(self._kind_cache) > 20_000:
                self._kind_cache.clear()
            self._kind_cache[word] = found
        return found

    def embedding_query(self, words: str) -> str | None:
        """The text :meth:`resolve` would embed for ``words`` (names alone leave it in doubt),
        else ``None``: lets a batch embed all such texts in one call."""
        query = normalise_place(words)
        if not query or self._vectors is None:
            return None
        top = max(self._fuzzy(query).values(), default=0.0)
        return query if SEMANTIC_FLOOR <= top < self.threshold else None

    def _literal(self, query: str) -> dict[str, float]:
        """The best likeness of the names that share a word with ``query`` (cached)."""
        found = self._literal_cache.get(query)
        if found is None:
            found = {}
            for k in sorted(self._holding_words(query, _word_in_name)):
                e, name, head = self._names[k]
                s = _similarity(query, name, head)
                if s > found.get(e.iri, 0.0):
                    found[e.iri] = s
            if len(self._literal_cache) > 20_000:
                self._literal_cache.clear()
            self._literal_cache[query] = found
        return found

    def _fuzzy(self, query: str) -> dict[str, float]:
        """The best name-likeness of every candidate (cached: the same places come back)."""
        found = self._fuzzy_cache.get(query)
        if found is None:
            found = {}
            for k in self._candidates(query):
                e, name, head = self._names[k]
                s = _similarity(query, name, head)
                if s > found.get(e.iri, 0.0):
                    found[e.iri] = s
            if len(self._fuzzy_cache) > 20_000:
                self._fuzzy_cache.clear()
            self._fuzzy_cache[query] = found
        return found

    def _holding_words(self, query: str, alike: Callable[[str, str], bool]) -> set[int]:
        """The names holding a word ``alike`` one of ``query``'s (by index in ``self._names``;
        cached per word and test: the words of mentions come back)."""
        out: set[int] = set()
        for w in dict.fromkeys(query.split()):
            key = (w, alike)
            found = self._holding_cache.get(key)
            if found is None:
                found = frozenset(
                    k for n, holding in self._holding.items() if alike(w, n) for k in holding
                )
                if len(self._holding_cache) > 20_000:
                    self._holding_cache.clear()
                self._holding_cache[key] = found
            out |= found
        return out

    def _candidates(self, query: str) -> list[int]:
        """The names :func:`_similarity` can score above 0 for ``query``: those with a word like
        one of the query's, and those alike as a whole, in the order of ``self._names``."""
        ks = self._holding_words(query, _word_alike)
        ks.update(
            k
            for _, _, k in process.extract(
                query, self._name_texts, scorer=fuzz.ratio, score_cutoff=88, limit=None
            )
        )
        return sorted(ks)

    def resolve(self, words: str) -> PlaceMatch:
        """The best zone for ``words``, an ambiguity, or no match (``iri`` None, no candidates)."""
        query = normalise_place(words)
        if not query or only_directions(query):
            # a way to head ("north to south", "go east"), no place: "south" is not the south gate
            return PlaceMatch(None, 0.0)
        raw = words.strip()
        # initials, in capitals ("EP") or typed lower case ("stopped nr tc"), never a word
        # of English grammar ("so" is no "site office")
        if re.fullmatch(r"[A-Z]{2,4}", raw) or (
            re.fullmatch(r"[a-z]{2,4}", raw) and raw not in STOP_WORDS
        ):
            found = self._initials.get(raw.lower(), set())
            zones = {i for i in found if self._kind.get(i) == "zone"}
            if len(found) > 1 and len(zones) == 1:
                found = zones  # robots drive in zones: "EP" is the east pathway
            if len(found) == 1:
                return PlaceMatch(next(iter(found)), 0.8)
            if len(found) > 1:
                return PlaceMatch(None, 0.8, tuple(sorted(found)))
        best = dict(self._fuzzy(query))
        # the best score of the names that share a word with the query (not only a synonym)
        literal = self._literal(query)
        top_fuzzy = max(best.values(), default=0.0)
        if (
            self._vectors is not None
            and self.semantic is not None
            and SEMANTIC_FLOOR <= top_fuzzy < self.threshold
        ):
            # only in the grey zone: embeddings help a paraphrase over the line, never carry a
            # mention alone, and never join names whose numbers differ
            q = self.semantic.encode([query])[0]
            sims = self._vectors @ q
            qd = {w for w in query.split() if w.isdigit()}
            for (e, name, _), sim in zip(self._names, sims, strict=True):
                if qd != {w for w in name.split() if w.isdigit()}:
                    continue
                s = 0.5 * best.get(e.iri, 0.0) + 0.5 * float(sim)
                if s > best.get(e.iri, 0.0):
                    best[e.iri] = s
        if not best:
            return PlaceMatch(None, 0.0)
        named = {i: s for i, s in literal.items() if s >= self.threshold}
        if named:
            # names sharing a word with the mention decide first ("lane": the east or the west
            # lane, whatever a synonym says)
            best = named
        ranked = sorted(best.items(), key=lambda kv: -kv[1])
        top_iri, top = ranked[0]
        if top < self.threshold:
            return PlaceMatch(None, top)
        if not named and any(s >= self.threshold for _, s in ranked[1:]) and top_fuzzy >= top:
            # only a synonym of a head noun ("the track"): a place of that kind, but which one
            # only when the site has no other ("the hole": the one excavation)
            return PlaceMatch(None, top)
        close = [iri for iri, s in ranked[1:] if top - s < AMBIGUITY_MARGIN]
        if close:
            return PlaceMatch(None, top, tuple(sorted([top_iri, *close])))
        return PlaceMatch(top_iri, top)


@lru_cache(maxsize=1 << 16)
def _word_likeness(w: str, n: str) -> float:
    """How alike two words of place names are: equal, synonyms (0.9), or a typo of each other
    (fuzzy: "blok", "block"). Cached: every mention is compared with every name, and the words
    of both come back."""
    if w == n:
        return 1.0
    group = _SYNONYM_OF.get(w)
    if group is not None and n in group:
        return 0.9
    if w.isdigit() or n.isdigit():
        return 0.0
    if w in _SYNONYM_OF:
        return 0.95 if n.rstrip("s") == w.rstrip("s") else 0.0  # a plural is the same word
    return _typo_likeness(w, n)


@lru_cache(maxsize=1 << 16)
def _typo_likeness(w: str, n: str) -> float:
    """How alike ``w`` is to ``n`` as a misspelling of it; a number, or a kind of place spelt
    right ("path" is no typo of "patch"), is no misspelling of another word."""
    if w.isdigit() or w in _SYNONYM_OF:
        return 0.0
    return fuzz.ratio(w, n) / 100.0


def _word_alike(w: str, n: str) -> bool:
    """Whether ``w`` can make a name holding ``n`` score above 0 in :func:`_similarity`."""
    return _word_likeness(w, n) >= 0.8


def _word_in_name(w: str, n: str) -> bool:
    """Whether ``w`` is the name word ``n``, as it is or misspelt (:func:`_word_is_in`)."""
    return _word_is_in(w, [n])


def _word_is_in(w: str, nw: list[str]) -> bool:
    """Whether the content word ``w`` is one of ``nw``, as it is or misspelt (not a synonym)."""
    return w not in _GENERIC and any(w == n or _typo_likeness(w, n) >= 0.8 for n in nw)


def _before_preposition(phrase: str) -> list[str]:
    """The words of a name before its first preposition ("ramp to the yard": "ramp")."""
    words = _TOKEN.findall(phrase.lower().replace("'s", ""))
    for k, w in enumerate(words):
        if k and w in _NAME_PREPOSITIONS:
            return words[:k]
    return words


def _head_noun(phrase: str) -> str:
    """The head noun of a name: its last word before a preposition ("ramp to the yard" is a
    ramp, "pathway by the office" a pathway), normalised like the name."""
    kept = normalise_place(" ".join(_before_preposition(phrase))).split()
    return kept[-1] if kept else ""


def name_head(name: str) -> str:
    """The noun a name ends with, past its number or letter and before a preposition ("quay 3":
    "quay", "container stack b": "stack", "ramp to the yard": "ramp"), singular: what "the quay"
    refers back to."""
    words = [
        w
        for w in _before_preposition(name)
        if w.isalpha() and len(w) > 1 and w not in ("no", "nr", "number", "the")
    ]
    head = words[-1] if words else ""
    return head[:-1] if head.endswith("s") and not head.endswith("ss") else head


def _similarity(query: str, name: str, head: str) -> float:
    """In [0, 1]: the whole names, and every query word found (fuzzily) among the name's;
    ``head`` is the name's head noun (:func:`_head_noun`)."""
    whole = fuzz.ratio(query, name) / 100.0
    if whole < 0.88:
        whole = 0.0  # whole-name likeness counts only for near-identical names ("blok a")
    qw, nw = query.split(), name.split()
    if not qw or not nw:
        return whole
    if all(w in _GENERIC for w in qw) and query != name:
        return 0.0  # "the edge" alone names no place ("edge protection" is not meant)
    likeness = [[_word_likeness(w, n) for n in nw] for w in qw]
    # each query word's best partner among the name's words
    per_word = [max(row) for row in likeness]
    covered = sum(1 for s in per_word if s >= 0.8)
    if covered == 0:
        return whole * 0.8
    precision = sum(per_word) / len(qw)  # the query says nothing the name does not
    recall = covered / len(nw)  # how much of the name the query says
    said = [any(row[j] >= 0.8 for row in likeness) for j in range(len(nw))]
    if len(nw) >= 2 and head in nw and said[nw.index(head)]:
        # the name's head noun said counts double: "the hole" is the "basement dig"
        recall = max(recall, (1 + sum(said)) / (len(nw) + 1))
    # a number must agree exactly: "berth 4" is not "berth 5"
    qd = {w for w in qw if w.isdigit()}
    nd = {w for w in nw if w.isdigit()}
    if qd != nd and (qd or nd):
        return min(whole, 0.5)
    return max(whole, 0.6 * precision + 0.4 * recall)


def zone_at(regions: MapRegions, lexicon: Lexicon, cell: tuple[int, int]) -> str | None:
    """The zone whose cells hold ``cell`` (the smallest such zone: the most specific), if any."""
    r, c = cell
    rows, cols = regions.shape
    if not (0 <= r < rows and 0 <= c < cols):
        return None
    best: tuple[int, str] | None = None
    for e in lexicon.of_kind("zone"):
        mask = regions.masks.get(e.iri)
        if mask is None or not mask[r, c]:
            continue
        area = int(mask.sum())
        if best is None or area < best[0]:
            best = (area, e.iri)
    return best[1] if best else None


def unresolved_places(store: Store) -> list[dict[str, object]]:
    """Mentioned places no zone or region is known for yet, with their anchors and facts.

    The same query is ``nlp/queries/unresolved_places.rq`` (for ``intero query``).

    Raises
    ------
    kg.StoreError
        When the query fails.
    """
    return store.select(_query("unresolved_places.rq")).python_rows()


def resolve_place(
    store: Store,
    place: str,
    *,
    zone: str | None = None,
    region: str | None = None,
    graph: str | None = None,
) -> int:
    """Link a mentioned place to a zone (``intero:refersTo``) or give it a region
    (``intero:hasRegion``): its facts then take effect in planning, without re-ingesting.

    Raises
    ------
    ValueError
        When neither or both of ``zone`` and ``region`` are given.
    kg.StoreError
        When the write fails.
    """
    if (zone is None) == (region is None):
        raise ValueError("give a zone or a region, not both")
    g = IRI(graph) if graph else IRI("https://w3id.org/intero/graph/places")
    node = IRI(place)
    link = (
        Quad(node, IRI(INTERO.refersTo), IRI(zone), g)
        if zone
        else Quad(node, IRI(INTERO.hasRegion), IRI(str(region)), g)
    )
    stale = [Quad(node, IRI(INTERO.resolved), literal(False), gg) for gg in _graphs_of(store, node)]
    store.replace(stale, [link, Quad(node, IRI(INTERO.resolved), literal(True), g)])
    return 1


def _graphs_of(store: Store, node: IRI) -> Sequence[IRI]:
    rows = store.select(_query("place_graphs.rq"), {"place": node}).rows
    return [IRI(str(r["g"])) for r in rows if r.get("g") is not None]
