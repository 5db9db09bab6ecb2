"""Marking domain entities in a parsed text: lexicon phrases (exact and fuzzy) and robot ids.

Entities are set as ``doc.ents`` with the lexicon kind as label (``TERRAIN``, ``HAZARD``,
``ZONE``, ``OBSTACLE``, ``ROBOT``, ``OBJECT``, ``TASK``) and the IRI as ``ent_id_``.
"""

from __future__ import annotations

__all__ = ["DomainMatcher", "Mention", "known_words"]

import re
import weakref
from dataclasses import dataclass, replace
from typing import Any

from nlp.lexicon import LexEntry, Lexicon
from nlp.typos import inflection_of_known

# Robot ids people type: "v1", "amr-2", "AGV3", "r2", "robot 4", "bot B".
_ROBOT_ID = re.compile(r"^(?:v|r|amr|agv|ugv|amrs?|bot|rb|mr|robot)[-_]?\d{1,3}$", re.IGNORECASE)
_ROBOT_WORD = frozenset({"robot", "amr", "agv", "ugv", "bot", "vehicle", "unit"})
_ROBOT_TAG = re.compile(r"^(?:\d{1,3}|[A-Z])$")
# Kinds that name places or agents win over condition words of the same length ("the ramp" is the
# zone called ramp when the site has one).
_PRIORITY = {
    "zone": 0,
    "obstacle": 1,
    "robot": 2,
    "object": 3,
    "task": 4,
    "terrain": 5,
    "hazard": 5,
}


@dataclass(frozen=True, slots=True)
class Mention:
    """A lexicon entity (or a robot id) found in a text, by token range."""

    start: int
    end: int
    kind: str
    iri: str | None
    text: str
    fuzzy: bool = False
    robot_id: str | None = None
    # matched by words saying the condition is not there (``LexEntry.absent``): "full width"
    absent: bool = False

    @property
    def label(self) -> str:
        return self.kind.upper()


def _fuzzy_op(word: str) -> str | None:
    # Fuzzy matching only for long words: short ones collide with ordinary English words.
    n = len(word)
    if n >= 10:
        return "FUZZY2"
    if n >= 7:
        return "FUZZY1"
    return None


# Per language object (a matcher is rebuilt whenever the store's names change; what depends on
# the model alone is computed once): its known words, and the lemma bag of each phrase.
_KNOWN: weakref.WeakKeyDictionary[Any, frozenset[str]] = weakref.WeakKeyDictionary()
_BAGS: weakref.WeakKeyDictionary[Any, dict[str, frozenset[str]]] = weakref.WeakKeyDictionary()


def known_words(nlp: Any) -> frozenset[str]:
    """English words the model's lemmatizer knows (WordNet index, and the irregular forms of
    its exceptions: "feet", "geese"): never fuzzy-matched."""
    if nlp in _KNOWN:
        return _KNOWN[nlp]
    try:
        tables = nlp.get_pipe("lemmatizer").lookups
        index = tables.get_table("lemma_index")
        exceptions = tables.get_table("lemma_exc")
    except (KeyError, ValueError):
        words: frozenset[str] = frozenset()
    else:
        words = frozenset(w for key in index for w in index[key]) | frozenset(
            form for key in exceptions for form in exceptions[key]
        )
    _KNOWN[nlp] = words
    return words


_BAG_WINDOW = 5
_SAID_OF = 2  # the sort rank of a bag whose words a copula links (after exact and in-window)
_BAG_STOP = frozenset({"the", "a", "an", "of", "on", "in", "to", "up", "down", "is", "are"})


def _lemma_bags(nlp: Any, phrases: list[str]) -> list[frozenset[str]]:
    """The bag of lemmas of each phrase (stop words and punctuation left out)."""
    cached = _BAGS.setdefault(nlp, {})
    todo = list(dict.fromkeys(p for p in phrases if p not in cached))
    for phrase, d in zip(todo, nlp.pipe(todo), strict=True):
        cached[phrase] = frozenset(
            t.lemma_.lower() for t in d if t.lower_ not in _BAG_STOP and not t.is_punct
        )
    return [cached[p] for p in phrases]


_ADJECTIVES: weakref.WeakKeyDictionary[Any, dict[str, str]] = weakref.WeakKeyDictionary()


def _adjectives(nlp: Any, words: list[str]) -> list[str]:
    """Each word itself when the model tags it an adjective in its base form, else "" (cached
    per model: a matcher is rebuilt whenever the store's names change)."""
    cached = _ADJECTIVES.setdefault(nlp, {})
    todo = list(dict.fromkeys(w for w in words if w not in cached))
    for word, d in zip(todo, nlp.pipe(todo), strict=True):
        cached[word] = next(
            (t.lower_ for t in d if t.pos_ == "ADJ" and t.lemma_.lower() == t.lower_), ""
        )
    return [cached[w] for w in words]


def _hyphen_variants(entry: LexEntry) -> list[str]:
    """The entry's phrases written the other way round, hyphen or space ("drop-off area" for
    "drop off area", "one way" for "one-way"): people type either."""
    have = set(entry.phrases)
    out: list[str] = []
    for p in entry.phrases:
        words = p.split(" ")
        options = [p.replace("-", " ")] if "-" in p else []
        if 2 <= len(words) <= 3:
            options += [
                " ".join(words[:i]) + "-" + " ".join(words[i:]) for i in range(1, len(words))
            ]
        out += [o for o in options if o not in have and o not in out]
    return out


class DomainMatcher:
    """Every lexicon phrase, matched on lower-cased text (exact), on long unknown words (fuzzy,
    for typos), as a bag of lemmas within a few words (for "crane is lifting", "loss of GPS")
    and, for one-word condition adjectives, by lemma ("narrows", "steeper"), plus robot ids."""

    def __init__(self, nlp: Any, lexicon: Lexicon) -> None:
        from spacy.matcher import Matcher, PhraseMatcher

        self.lexicon = lexicon
        self._known = known_words(nlp)
        # Multi-word condition phrases as bags of lemmas: {frozenset(lemmas): entry}
        self._bags: list[tuple[frozenset[str], LexEntry]] = []
        conditions = [e for e in lexicon.entries if e.kind in ("terrain", "hazard")]
        multi = [(e, p) for e in conditions for p in e.phrases if " " in p]
        for (e, _), bag in zip(multi, _lemma_bags(nlp, [p for _, p in multi]), strict=True):
            if len(bag) >= 2:
                self._bags.append((bag, e))
        self._bag_words = frozenset(w for b, _ in self._bags for w in b)
        # One-word condition adjectives, for their other forms ("narrows", "steeper"); a noun's
        # or a verb's other forms name other things ("sanding" is no sand, "packed up" no packed
        # ground). Only a lemma one entry alone has.
        single = [(e, p) for e in conditions for p in e.phrases if " " not in p and len(p) >= 4]
        by_lemma: dict[str, set[str]] = {}
        entry_of: dict[str, LexEntry] = {}
        for (e, _), adjective in zip(single, _adjectives(nlp, [p for _, p in single]), strict=True):
            if adjective:
                by_lemma.setdefault(adjective, set()).add(e.iri)
                entry_of[adjective] = e
        self._single = {w: entry_of[w] for w, iris in by_lemma.items() if len(iris) == 1}
        self._phrases = PhraseMatcher(nlp.vocab, attr="LOWER")
        self._fuzzy = Matcher(nlp.vocab)
        self._keys: dict[int, LexEntry] = {}
        self._absent_keys: set[int] = set()
        self._vocab = frozenset(w for e in lexicon.entries for p in e.phrases for w in p.split())
        for entry in lexicon.entries:
            key = f"{entry.kind}|{entry.iri}"
            docs = [nlp.make_doc(p) for p in entry.phrases]
            self._phrases.add(key, docs + [nlp.make_doc(v) for v in _hyphen_variants(entry)])
            fuzzy_patterns = []
            for d in docs:
                words = [t.lower_ for t in d]
                ops = [_fuzzy_op(w) for w in words]
                if not any(ops) or entry.kind in ("robot",):
                    continue
                fuzzy_patterns.append(
                    [
                        {"LOWER": {op: w}} if op else {"LOWER": w}
                        for w, op in zip(words, ops, strict=True)
                    ]
                )
            if fuzzy_patterns:
                self._fuzzy.add(key, fuzzy_patterns)
            self._keys[nlp.vocab.strings[key]] = entry
            if entry.absent:
                gone = f"{key}|absent"
                self._phrases.add(gone, [nlp.make_doc(p) for p in entry.absent])
                self._keys[nlp.vocab.strings[gone]] = entry
                self._absent_keys.add(nlp.vocab.strings[gone])

    def mentions(self, doc: Any) -> list[Mention]:
        """Non-overlapping mentions, longest first, exact before fuzzy, places before conditions."""
        found: list[tuple[int, int, int, int, Mention]] = []
        for match_id, start, end in self._phrases(doc):
            e = self._keys[match_id]
            m = Mention(
                start,
                end,
                e.kind,
                e.iri,
                doc[start:end].text,
                robot_id=e.robot_id,
                absent=match_id in self._absent_keys,
            )
            found.append((-(end - start), 0, _PRIORITY[e.kind], start, m))
        typo_like = any(
            len(t.text) >= 6
            and t.lower_ not in self._vocab
            and t.lower_ not in self._known
            and t.lemma_.lower() not in self._known
            for t in doc
        )
        # Fuzzy matches are for misspelt long words: a text without any skips the matcher.
        for match_id, start, end in self._fuzzy(doc) if typo_like else ():
            e = self._keys[match_id]
            if all(
                t.lower_ in self._known
                or t.lemma_.lower() in self._known
                or inflection_of_known(t.lower_, self._known)  # "handing" (not "banding")
                for t in doc[start:end]
            ):
                continue  # a real English word ("slowing"), not a typo of "sloping"
            m = Mention(
                start, end, e.kind, e.iri, doc[start:end].text, fuzzy=True, robot_id=e.robot_id
            )
            found.append((-(end - start), 1, _PRIORITY[e.kind], start, m))
        for tok in doc:
            lemma = tok.lemma_.lower()
            other_form = self._single.get(lemma) if lemma != tok.lower_ else None
            if other_form is not None and tok.pos_ in ("VERB", "NOUN", "ADJ"):
                m = Mention(tok.i, tok.i + 1, other_form.kind, other_form.iri, tok.text)
                found.append((-1, 1, _PRIORITY[other_form.kind], tok.i, m))
            if _ROBOT_ID.match(tok.text):
                rid = re.sub(r"[-_\s]", "", tok.lower_)
                m = Mention(tok.i, tok.i + 1, "robot", None, tok.text, robot_id=rid)
                found.append((-1, 2, _PRIORITY["robot"], tok.i, m))
            elif (
                tok.lower_ in _ROBOT_WORD
                and tok.i + 1 < len(doc)
                and _ROBOT_TAG.match(doc[tok.i + 1].text)
            ):
                rid = f"{tok.lower_}{doc[tok.i + 1].text.lower()}"
                m = Mention(
                    tok.i, tok.i + 2, "robot", None, doc[tok.i : tok.i + 2].text, robot_id=rid
                )
                found.append((-2, 2, _PRIORITY["robot"], tok.i, m))
        found.sort(key=lambda f: f[:4])
        # Task labels are whole phrases ("clear the east pathway"): they may contain a place.
        tasks = [m for *_, m in found if m.kind == "task"]
        found = [f for f in found if f[-1].kind != "task"]
        taken: set[int] = set()
        chosen: list[Mention] = []
        for *_, m in found:
            if any(i in taken for i in range(m.start, m.end)):
                # two names of one place overlapping ("the pier" and "pier road" in "the pier
                # road"): one mention of all their words
                same = [
                    j
                    for j, c in enumerate(chosen)
                    if c.iri is not None
                    and c.iri == m.iri
                    and c.kind == m.kind
                    and c.start < m.end
                    and m.start < c.end
                ]
                if same and not any(
                    i in taken
                    for i in range(
                        min(m.start, chosen[same[0]].start), max(m.end, chosen[same[0]].end)
                    )
                    if not chosen[same[0]].start <= i < chosen[same[0]].end
                ):
                    c = chosen[same[0]]
                    lo, hi = min(c.start, m.start), max(c.end, m.end)
                    chosen[same[0]] = replace(c, start=lo, end=hi, text=doc[lo:hi].text)
                    taken.update(range(lo, hi))
                continue
            taken.update(range(m.start, m.end))
            chosen.append(m)
        for t in tasks:
            span = set(range(t.start, t.end))
            if not any(
                span & set(range(c.start, c.end))
                for c in chosen
                if c.kind not in ("zone", "obstacle")
            ):
                chosen.append(t)
        # Bags may share words with places ("crane is lifting": the crane is the obstacle too)
        # and replace a shorter condition they contain ("gravel is loose": loose gravel).
        for _, how, _, _, b in sorted(self._bag_matches(doc), key=lambda f: f[:4]):
            span = set(range(b.start, b.end))
            overlap = [
                c
                for c in chosen
                if c.kind in ("terrain", "hazard") and span & set(range(c.start, c.end))
            ]
            if any(c.iri == b.iri for c in overlap) or any(
                c.kind in ("zone", "obstacle") and c.start <= b.start and b.end <= c.end
                for c in chosen
            ):
                continue  # already said, or part of a place's name ("the loose gravel patch")
            # (a bag said of a noun is that noun's words: "gravel ... is loose" replaces gravel)
            if all(
                c.start >= b.start
                and c.end <= b.end
                and (c.end - c.start < b.end - b.start or how == _SAID_OF)
                for c in overlap
            ):
                chosen = [c for c in chosen if c not in overlap]
                chosen.append(b)
        chosen.sort(key=lambda m: m.start)
        return chosen

    def _bag_matches(self, doc: Any) -> list[tuple[int, int, int, int, Mention]]:
        """Condition phrases whose content lemmas all occur within a few words of each other."""
        out: list[tuple[int, int, int, int, Mention]] = []
        if not self._bags:
            return out
        lemmas = [t.lemma_.lower() for t in doc]
        for sent in doc.sents:
            positions: dict[str, list[int]] = {}
            for t in sent:
                for w in {lemmas[t.i], t.lower_}:
                    if w in self._bag_words:
                        positions.setdefault(w, []).append(t.i)
            if len(positions) < 2:
                continue
            for bag, e in self._bags:
                if not bag <= positions.keys():
                    continue
                # The tightest window around any occurrence, ties to the earliest: a bag's own
                # (hash) order must not decide which "one" of "one robot at one time" is meant.
                spans = []
                for anchor in sorted(i for w in bag for i in positions[w]):
                    picks = [min(positions[w], key=lambda i: abs(i - anchor)) for w in bag]
                    spans.append((max(picks) - min(picks), min(picks)))
                width, lo = min(spans)
                hi = lo + width
                if width < _BAG_WINDOW and not any(doc[i].text in ",;.:" for i in range(lo, hi)):
                    m = Mention(lo, hi + 1, e.kind, e.iri, doc[lo : hi + 1].text)
                    out.append((-(hi + 1 - lo), 1, _PRIORITY[e.kind], lo, m))
                    continue
                said = _said_of(doc, bag, positions)
                if said is not None:
                    # only the noun's words: a place between them stays a place
                    m = Mention(said, said + 1, e.kind, e.iri, doc[said].text)
                    out.append((-2, _SAID_OF, _PRIORITY[e.kind], said, m))
        return out


def _said_of(doc: Any, bag: frozenset[str], positions: dict[str, list[int]]) -> int | None:
    """The noun of a two-word bag whose other word is said of it by a copula, however far
    apart ("the gravel over the old sidings is loose": loose gravel), else None."""
    if len(bag) != 2:
        return None
    first, second = sorted(bag)
    for i in positions[first]:
        for j in positions[second]:
            for noun, said in ((doc[i], doc[j]), (doc[j], doc[i])):
                if (
                    noun.dep_ in ("nsubj", "nsubjpass")
                    and said.dep_ in ("acomp", "attr", "oprd")
                    and noun.head.i == said.head.i
                    and noun.head.lemma_ in ("be", "get", "go", "stay", "remain", "look", "feel")
                ):
                    return int(noun.i)
    return None
