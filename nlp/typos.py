"""Typo tolerance: misspelt words mapped to the lexicon's words before parsing.

A word is corrected only when it is not an English word the language model knows, not a lexicon
word already, and exactly one lexicon word (or rule cue) lies within a small optimal-string-
alignment distance of it (rapidfuzz; a swap of two letters counts one edit): one edit for words
of up to seven letters, two for longer ones, and the first letter must agree. A plural in "-ys"
of a noun in consonant and "y" is its plural ("lorrys": "lorries"). Runs of three or
more equal letters are squeezed first ("muddd"), and shorthand is written out ("@" "at", "w/"
"with", "outta" "out of"). Offsets of the corrected text map back to the
original, so that the spans of facts point into what the person typed.
"""

from __future__ import annotations

__all__ = ["Corrected", "TypoCorrector", "inflection_of_known"]

import bisect
import re
from collections.abc import Iterable
from dataclasses import dataclass

from rapidfuzz.distance import OSA

from nlp.places import ABBREVIATIONS

# Shorthand people type for English words (not site vocabulary): written out before parsing.
_SHORTHAND = {
    "@": "at",
    "w/": "with",
    "b/c": "because",
    "&": "and",
    "outta": "out of",
    "gonna": "going to",
    "gotta": "got to",
    "wanna": "want to",
    "tho": "though",
    "thru": "through",
    "cuz": "because",
    "coz": "because",
    "tmrw": "tomorrow",
    "tmr": "tomorrow",
    "ppl": "people",
    "pple": "people",
    "peeps": "people",
    "susp": "suspended",
    "approx": "approximately",
    "asap": "as soon as possible",
    "conc": "concrete",
    # shorthand of place words (those of place names, as the resolver reads them): the parser
    # reads "by blk A" as a preposition and a sentence
    **{short: ABBREVIATIONS[short] for short in ("mkt", "blk", "rd", "bldg")},
    "cnr": "corner",
    "b4": "before",
    # contractions typed without their apostrophe ("theyre" is no typo of "there")
    "theyre": "they're",
    "youre": "you're",
    "theyve": "they've",
    "theres": "there's",
    "thats": "that's",
    "whats": "what's",
    # negations typed without their apostrophe: the parser reads "hasn't" as "has" + "not"
    **{
        f"{verb}nt": f"{verb}n't"
        for verb in (
            *("is", "are", "was", "were", "has", "have", "had", "does", "did"),
            *("could", "would", "should", "need", "must"),
        )
    },
}
# A compass point as its letter before a way or a side: "W lane", "e lane", "N gate", "S. end".
_COMPASS = {"n": "north", "s": "south", "e": "east", "w": "west"}
_COMPASS_LETTER = (
    r"(?<![\w'])[nsew]\.?(?=\s+(?:lane|pathway|path|walkway|footpath|gate|entrance|exit|end|side|"
    r"track|road|corridor|route|quay|fence|wall|corner|edge|berth|stack|yard)s?\b)"
)
# a word, or a shorthand standing alone: symbols between spaces, words not inside a longer one
_TOKEN = re.compile(
    f"(?P<compass>{_COMPASS_LETTER})"
    + r"|(?<!\S)(?:"
    + "|".join(re.escape(k) for k in _SHORTHAND if not k.isalpha())
    + r")(?!\S)|(?<![\w'])(?:"
    + "|".join(k for k in _SHORTHAND if k.isalpha())
    + r")(?:\.(?=\s+[a-z]))?(?![\w'])|[A-Za-z]+",
    re.IGNORECASE,
)
_RUN = re.compile(r"(\w)\1{2,}")
_O_FOR_ZERO = re.compile(r"(?<![\w.])[oO]\.(?=\d)")
_CONTRACTED = re.compile(r"['\u2019]t\b")  # "aren't" ("mudd's" is still corrected)
# "'s" for "is" before an article or a comparison, which the parser reads as a possessive ("the
# north strip's the quickest route", "the track's faster"): spelt out. A possessive never
# stands there ("the crane's hook").
_IS_CONTRACTED = re.compile(
    r"(?<=[a-z0-9])['\u2019]s(?= (?:the|a|an|faster|quicker|better|shorter|safer|quickest|"
    r"fastest|best|shortest|safest|miles better|much better|way better)\b)",
    re.IGNORECASE,
)
_SUFFIXES = ("ing", "es", "s", "ed", "d", "er", "est", "ly")


@dataclass(frozen=True, slots=True)
class Corrected:
    """A corrected text and how to map its offsets back to the original."""

    text: str
    original: str
    # (corrected offset, original offset) at the start of every changed word and after it
    _marks: tuple[tuple[int, int], ...] = ()
    changes: tuple[tuple[str, str], ...] = ()

    def to_original(self, pos: int) -> int:
        """The offset in the original text of ``pos`` in the corrected one."""
        if not self._marks:
            return pos
        keys = [m[0] for m in self._marks]
        i = bisect.bisect_right(keys, pos) - 1
        if i < 0:
            return pos
        new0, old0 = self._marks[i]
        return min(len(self.original), old0 + (pos - new0))


def _one_doubled_letter_more(word: str, cand: str) -> bool:
    """Whether ``word`` is ``cand`` with one letter typed twice."""
    if len(word) != len(cand) + 1:
        return False
    return any(
        word[i] == word[i + 1] and word[:i] + word[i + 1 :] == cand for i in range(len(word) - 1)
    )


def _two_swapped(word: str, cand: str) -> bool:
    """Whether ``word`` is ``cand`` with two neighbouring letters swapped."""
    if len(word) != len(cand):
        return False
    diff = [i for i in range(len(word)) if word[i] != cand[i]]
    return len(diff) == 2 and diff[1] == diff[0] + 1 and word[diff[0]] == cand[diff[1]]


def _one_missed(word: str, cand: str) -> bool:
    """Whether ``word`` is ``cand`` with one letter left out."""
    return len(cand) == len(word) + 1 and any(
        cand[:i] + cand[i + 1 :] == word for i in range(len(cand))
    )


def _plural_of_y(word: str) -> str | None:
    """The plural ``word`` means when it adds "s" to a noun in consonant and "y" ("lorrys":
    "lorries"; "days" and "keys" are right as they are)."""
    if len(word) >= 5 and word.endswith("ys") and word[-3] not in "aeiouy":
        return word[:-2] + "ies"
    return None


def inflection_of_known(low: str, known: frozenset[str]) -> bool:
    """Whether ``low`` is an inflection of a word in ``known`` ("thinks", "drifting", "jammed",
    "wider"): the model's word index holds base forms only."""
    for suffix in _SUFFIXES:
        if not low.endswith(suffix) or len(low) - len(suffix) < 3:
            continue
        stem = low[: -len(suffix)]
        options = set()
        # a three-letter stem takes "-er" only as a form ("wid" of "wider"): short words would
        # make "seter" (set + er) and "theer" (the + er) inflections
        if not (len(stem) == 3 and suffix in ("er", "est", "ly")):
            options.add(stem)
        if suffix == "d" and not stem.endswith("e") and len(stem) > 3:
            options.discard(stem)  # "hoped", not "closd" ("bund" may be a word)
        if suffix == "es" and not stem.endswith(("s", "x", "z", "ch", "sh", "o")):
            options.discard(stem)  # "boxes", not "workes"
        if suffix in ("ing", "ed", "er", "est"):
            options.add(stem + "e")  # "hoping", "wider" (not "cabls": "cables" keeps its "e")
            if len(stem) >= 2 and stem[-1] == stem[-2]:
                options.add(stem[:-1])  # "jammed", "slipping" (not "soliid")
        if stem.endswith("i"):
            options.add(stem[:-1] + "y")  # "dries", "muddier"
        if options & known:
            return True
    return False


class TypoCorrector:
    """See the module docstring. ``vocabulary``: the lexicon's words and the rules' cue words;
    ``known``: words never corrected (English words the model knows)."""

    def __init__(
        self,
        vocabulary: Iterable[str],
        known: Iterable[str] = (),
        *,
        standalone: Iterable[str] | None = None,
    ) -> None:
        self._vocab: dict[str, list[str]] = {}
        words = {w.lower() for w in vocabulary if len(w) >= 4 and w.isalpha()}
        self._words = frozenset(words)
        # Words that name something alone; a word found only inside longer names ("narow" of
        # "narow passage", a misspelling kept as an altLabel) may still be a typo of one of them.
        self._standalone = (
            self._words if standalone is None else frozenset(w.lower() for w in standalone)
        )
        for w in words:
            self._vocab.setdefault(w[0], []).append(w)
        self._known = frozenset(known)

    def _inflection_of_known(self, low: str) -> bool:
        return inflection_of_known(low, self._known)

    def _best(self, word: str) -> str | None:
        low = _RUN.sub(r"\1\1", word.lower())
        if low in self._words and (low in self._standalone or low in self._known):
            return low if low != word.lower() else None
        plural = _plural_of_y(low)
        if plural is not None and (plural in self._words or plural[:-3] + "y" in self._known):
            return plural  # "lorrys", "batterys": the plural of a noun in -y
        if len(low) < 4 or low in self._known or self._inflection_of_known(low):
            return None
        if len(low) >= 5 and low.endswith("in"):
            dropped = low + "g"  # "backin", "spinnin", "nothin": the g people leave off
            if dropped in self._known or self._inflection_of_known(dropped):
                return dropped

        limit = 1 if len(low) <= 7 else 2
        found: list[tuple[int, str]] = []
        for cand in self._vocab.get(low[0], ()):
            if cand == low or (low in self._words and cand not in self._standalone):
                continue
            if abs(len(cand) - len(low)) > limit:
                continue
            d = OSA.distance(low, cand, score_cutoff=limit)
            if d <= limit:
                found.append((d, cand))
        found.sort()
        if not found or found[0][0] > 1:
            # a key pressed twice in a known word ("swwapping"): that word, not a far one
            for i in range(len(low) - 1):
                single = low[:i] + low[i + 1 :]
                if low[i] == low[i + 1] and (
                    single in self._known or self._inflection_of_known(single)
                ):
                    return single
        if not found:
            return None
        best = [c for d, c in found if d == found[0][0]]
        if len(best) > 1:
            # the commonest slips decide a tie: a key pressed twice ("snoww", "reebar"), two
            # keys swapped ("puddels" is "puddles", not "puddel"), a key missed ("stak" is
            # "stack", not "stay"), then one pressed for another
            for slip in (_one_doubled_letter_more, _two_swapped, _one_missed):
                slipped = [c for c in best if slip(low, c)]
                if slipped:
                    best = slipped
                    break
            else:
                best = [c for c in best if len(c) == len(low)]
        return best[0] if len(best) == 1 else None  # two equally near: not a typo we can fix

    def _fixed(self, text: str, m: re.Match[str]) -> str | None:
        """What the word ``m`` of ``text`` is written out or corrected to, if anything."""
        word = m.group(0)
        key = word.lower().rstrip(".")
        fixed = _COMPASS[key] if m.group("compass") else _SHORTHAND.get(key)  # "susp. load"
        if fixed is None:
            if word.lower() in self._standalone or word.lower() in self._known:
                return None
            if _CONTRACTED.match(text, m.end()):
                return None  # "aren't": the stem of a contraction is no word to correct
            fixed = self._best(word)
        if fixed is None:
            return None
        return fixed[0].upper() + fixed[1:] if word[0].isupper() else fixed

    def correct(self, text: str) -> Corrected:
        parts: list[str] = []
        marks: list[tuple[int, int]] = []
        changes: list[tuple[str, str]] = []
        last = 0
        new_len = 0
        typed = text
        # the letter O typed for a zero ("keep it at o.2"): same length, the offsets stay
        text = _O_FOR_ZERO.sub(lambda z: "0" + z.group(0)[1:], text)
        if text != typed:
            changes.append(("o.", "0."))
        # the "'s" spelt out sorts before the "s" it holds, which is then skipped
        found = sorted(
            [*_IS_CONTRACTED.finditer(text), *_TOKEN.finditer(text)], key=lambda m: m.start()
        )
        for m in found:
            if m.start() < last:
                continue
            word = m.group(0)
            fixed = " is" if m.re is _IS_CONTRACTED else self._fixed(text, m)
            if fixed is None:
                continue
            parts.append(text[last : m.start()])
            new_len += m.start() - last
            marks.append((new_len, m.start()))
            parts.append(fixed)
            new_len += len(fixed)
            marks.append((new_len, m.end()))
            changes.append((word, fixed))
            last = m.end()
        if not changes:
            return Corrected(text, text)
        parts.append(text[last:])
        return Corrected("".join(parts), typed, tuple(marks), tuple(changes))
