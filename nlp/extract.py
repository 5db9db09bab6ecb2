"""Rationale text to typed facts: the domain rules over spaCy's parse and the lexicon.

For each sentence, and within it each clause (split at ``;``, ``,``, ``but`` and clause-level
``and``):

- lexicon mentions of terrain and hazard kinds give ``terrain`` / ``hazard`` / ``localization``
  facts; negation ("no", "not", "no longer", "without", "free of") and clearing predicates
  ("gone", "cleared", "filled", "has left") set the polarity; "dry now" negates wet ground;
- speeds give ``speed_limit`` facts (m/s), distances with clearance cues ("keep", "stay",
  "clearance", "away from") ``safety_margin`` facts (m); other distances size the condition;
- preference verbs ("use", "take", "stick to"; "avoid", "stay off") with a zone give
  ``path_preference``; rule phrases ("one way", "give way", "no entry", "closed") ``traffic_rule``;
- sequence cues ("wait for", "until", "once", "before", "after", "as soon as", "first ... then",
  "queue behind") give ``task_sequence`` facts with a :class:`~nlp.facts.Precondition` naming the
  robots, tasks or objects involved;
- zone and obstacle mentions (labels from the store) are the subjects of the facts in their
  clause; without one, the record's own location is;
- what none of this covers but names a known place or robot is kept as an ``other`` fact from
  the OpenIE-style clause (:mod:`nlp.clauses`).

The override direction (the human slowing the robot down or speeding it up) is evidence: it
raises or lowers each fact's confidence.
"""

from __future__ import annotations

__all__ = ["PLACE_KINDS", "Context", "RationaleExtractor", "check_text"]

import logging
import re
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass, replace
from functools import cache
from typing import Any

from nlp.clauses import extract_clauses
from nlp.errors import ModelUnavailableError
from nlp.facts import Extraction, Fact, Precondition, condition_claim, quantity_claim
from nlp.lexicon import LexEntry, Lexicon
from nlp.matching import DomainMatcher, Mention, known_words
from nlp.places import (
    WAY_NOUNS,
    PlaceMatch,
    PlaceResolver,
    described_as,
    name_head,
    normalise_place,
    only_directions,
)
from nlp.quantities import Quantity, find_quantities
from nlp.records import MAX_TEXT_CHARS, RationaleRecord
from nlp.semantic import (
    DEFAULT_EMBEDDING_MODEL,
    DEFAULT_NOTE_PROBABILITY,
    DEFAULT_PROPOSAL_THRESHOLD,
    ConditionProposer,
    NoteClassifier,
    SemanticModel,
    load_semantic_model,
)
from nlp.storage import accounted_for_by, ends, incompatible_with, place_iri
from nlp.typos import Corrected, TypoCorrector, inflection_of_known
from ontology.namespaces import INTERO, RDFS

logger = logging.getLogger(__name__)

ROBOT_BASE = "https://w3id.org/intero/robot/"
PLACE_KINDS = ("zone", "obstacle", "place")
"""Mention kinds that name a place: modelled zones and obstacles, and unresolved places."""
# Words the rules read that a typo may hide ("cloesd", "rihgt", "reverseing").
_Clauses = list[tuple[int, int, list[Mention]]]
"""Clauses as ``(start char, end char, mentions in it)`` (:func:`clauses_of`)."""
_DAYS = ("monday", "tuesday", "wednesday", "thursday", "friday", "saturday", "sunday")
_CUE_WORDS = (
    "closed",
    "right",
    "left",
    "reversing",
    "reverse",
    "overtaking",
    "overtake",
    "again",
    "avoid",
    "keep",
    "stay",
    "wait",
    "until",
    "slow",
    "clear",
    "clearance",
    "metres",
    "meters",
    "lifting",
    "running",
    "everywhere",
    "excavation",
    "expires",
    "across",
    "before",
    "cables",
    "pothole",
    "potholes",
    "narrow",
    "around",
    "slippery",
    "muddy",
    "blocked",
    "finish",
    "leave",
    "workspace",
    "struggling",
    "dropping",
    "lorries",
    "dumpers",
    "vehicles",
    "people",
    "workers",
    "bots",
    "robots",
    "amrs",
    "agvs",
    "nobody",
    # words of ways and routes ("sitck to the lane", "no shortucts", "the track's fatser")
    "stick",
    "shortcut",
    "shortcuts",
    "preferred",
    "prefer",
    "route",
    "routed",
    "routing",
    "designated",
    "quickest",
    "quicker",
    "faster",
    "drive",
    "entry",
    # prepositions that say where ("thorugh the gate", "towrads the wall")
    "through",
    "towards",
    "toward",
    "behind",
    "between",
    "beside",
    "along",
    "outside",
)


@cache
def _pattern_words() -> frozenset[str]:
    """The words of five letters or more the rules' patterns spell out ("longer", "closed",
    "empty"): a typo may hide any of them. Stems ("slipp" of "slipp(?:y|ery)") are left out by
    the caller, which keeps only English words."""
    words: set[str] = set()
    for value in globals().values():
        if isinstance(value, re.Pattern):
            plain = re.sub(r"\\[a-zA-Z]", " ", value.pattern)  # "\bwait": no "bwait"
            words.update(re.findall(r"(?<![a-z])[a-z]{5,}(?![a-z])", plain))
    return frozenset(words)


# --- grammar cues (English function words and phrases, not domain vocabulary) -------------------
_NEG_WORDS = frozenset({"no", "not", "n't", "never", "without", "none", "nothing", "nt", "non"})
# Verbs a negation may govern and still negate the condition ("isn't muddy", "didn't see mud").
_STATE_VERBS = frozenset(
    {
        "be",
        "have",
        "get",
        "seem",
        "look",
        "remain",
        "feel",
        "find",
        "see",
        "notice",
        "exist",
        "spot",
        "there",
        "appear",
        "stay",
    }
)
# Clearing words whose sense depends on their scope ("swinging over", "left sparks", "keep
# clear"): read in context by the rules, never as a bare word.
_SCOPED_CLEARING = frozenset({"over", "left", "packed", "away", "moved", "clear", "done", "fill"})
_CLEARING = frozenset(
    {
        "gone",
        "clear",
        "cleared",
        "clears",
        "remove",
        "removed",
        "fix",
        "fixed",
        "filled",
        "fill",
        "repaired",
        "repair",
        "backfilled",
        "covered",
        "dried",
        "swept",
        "cleaned",
        "finished",
        "done",
        "over",
        "stopped",
        "ceased",
        "left",
        "moved",
        "tidied",
        "away",
        "resolved",
        "ended",
        "packed",
        "drained",
        "cured",
        "hardened",
        "scraped",
        "sorted",
        "patched",
        "graded",
        "levelled",
        "leveled",
        "flattened",
        "rolled",  # only loose gravel (intero:endedBy)
        "compacted",
        "thawed",
        "melted",
        "burnt",  # "frost's burnt off", "the fog burned off"
        "burned",
        "settled",
        "pumped",
        "set",
        "subsided",
        "lifted",
        "picked",
        "collected",
        "shifted",
        "isolated",
        "knocked",  # "the crew have knocked off": only workers (intero:endedBy), only "off"
        "clocked",
        "dead",
        "washed",
        "hosed",
        "brushed",
        "wiped",
        "mopped",
    }
)
# Clearing verbs that take what they clear as their object ("washed the mud off the lane",
# "picked up the rubble"); each only where the condition is ended by it (intero:endedBy).
_REMOVING = frozenset(
    {
        *("cleared", "removed", "filled", "fixed", "repaired", "swept", "cleaned", "washed"),
        *("hosed", "brushed", "wiped", "mopped", "scraped", "picked", "collected", "shifted"),
        *("isolated", "drained", "pumped", "patched", "backfilled", "tidied"),
    }
)
_AWAITED_MARKS = frozenset({"once", "when", "before", "b4", "after", "unless", "if"})
_SLOW_CUES = re.compile(
    r"\b(slow\w*|cautious\w*|careful\w*|crawl\w*|halt\w*|stop\w*|brake\w*|easy|gently|gentle)\b"
)
_FAST_CUES = re.compile(r"\b(fast\w*|quick\w*|speed(?:ing)? up|hurry\w*|rush\w*|faster|briskly)\b")
_MARGIN_CUES = re.compile(
    r"\b(keep\w*|stay\w*|clearance|clear of|margin|buffer|distance|away|back|berth|gap|at least|"
    r"min(?:imum)?|offset|maintain|leave|give|"
    # "no closer than 2 m", "a 15 m exclusion around it", "stand off 3 m", "2 m either side"
    r"closer than|nearer than|exclusion|exclude\w*|stand[- ]?off|either side|each side|radius)\b"
)
_SPEED_WORD_LIMIT = re.compile(
    r"\b(?:speed limit|limit|max(?:imum)?|top speed|speed|no more than|not more than|at most|"
    r"under|below|slow(?:\s+down)? to|reduce(?:d)? to|keep it (?:under|below|at))"
    r"\s*(?:is|of|to|at|:|=)?\s*(?P<num>\d+(?:[.,]\d+)?|[.,]\d+)"
    r"(?!\s*(?:%|x|times|robots?|min|s\b|sec|seconds|m\b|cm|mm|ft|metre|meter))",
    re.IGNORECASE,
)
# the robot a supervisor sends or keeps: "send it via", "keep the robots off"
_ROBOT_WORDS = (
    r"(?:it|them|em|(?:the\s+)?(?:robots?|bots?|amrs?|agvs?)|(?:amr|bot|agv|robot)\s?\d+)"
)
_PREFER_VERBS = frozenset(
    {"use", "take", "prefer", "stick", "follow", "route", "go", "travel", "drive", "head", "run"}
)
_PREFER_PHRASE = re.compile(
    r"\b(use|take(?! (?:it|them|this|that|these|those|(?:the |a )?\w+) to\b)(?! care\b)"
    # "take the ramp at 0.35", "take it slow": how to drive it, no choice of way
    r"(?! (?:(?:the |a )?\w+ )?(?:at \d|at [.,]\d|slow\w*|easy|gently|careful\w*|steady))|"
    r"prefer\w*|"
    r"pref|try|keep " + _ROBOT_WORDS + r" (?:on|to)(?! (?:the )?(?:left|right)\b)(?! \d)|"
    r"favou?r\w*|(?:is|'s) the (?:way|route) to go|(?:is|'s) the (?:quickest|fastest|shortest|"
    r"best|easiest|safest|smoothest|better|quicker|faster|shorter|safer|easier)|"
    r"makes? a (?:good|decent|quick|nice) (?:short ?cut|route)|"
    r"stick(?:ing)? (?:to|with)|keep(?:ing)? too? (?!(?:the )?(?:left|right))(?!\d|[.,]\d)|follow|"
    r"send(?:ing)? (?:" + _ROBOT_WORDS + r" )?(?:a?round )?(?:via|down|through|along|up|by)|"
    # a robot and its way, the verb left out: "amr2 via the east pathway pls"
    r"(?:amr|bot|agv|robot)\s?\d+,? (?:to go |should go |goes |going )?(?:via|by way of)|"
    r"go (?:down|along)|long way round (?:via|through|thru|by|along|down|using)|"
    # a way chosen over another, the preposition left out: "go east lane instead"
    r"go(?= (?:the )?(?:[\w-]+ ){1,3}instead\b)|"
    r"stay(?:ing)? on (?!(?:the )?(?:left|right))|"
    # "route" the verb, not the noun ("the route past the office is muddy" prefers nothing)
    r"(?<!the )(?<!a )(?<!this )(?<!that )(?<!our )route(?! (?:is|was|has)\b)|"
    r"(?:better|best|quicker|safer|smoother)"
    r"(?: to go)? (?:via|through|by)|go (?:round |around )?(?:via|through|by)|(?:is|are) (?:better|"
    r"best|quicker|safer|smoother))\b"
)
_AVOID_PHRASE = re.compile(
    r"\b(avoid\w*|bypass\w*|stay(?:ing)? off|keep(?:ing)? off|stay(?:ing)? away from|"
    r"keep(?:ing)? away from|go(?:ing)? around|detour\w*|steer clear of|not through|never through|"
    r"don'?t use|do not use|don'?t take|do not take|not via|don'?t go (?:via|through)|"
    r"not (?:round |around )?(?:by|past)(?= the\b)|"
    r"do not go (?:via|through)|no\s+(?:robots|amrs)\s+through|give (?:\S+ ){1,6}a miss|"
    r"(?:keep|stay)(?:ing)? (?:well |right )?away from|"
    r"(?:route|send|take|steer|drive) (?:(?:it|them|em|[a-z]+ ?\d+|" + _ROBOT_WORDS + r") )?"
    r"(?:round|around)(?! by)|"
    r"keep(?:ing)? (?:" + _ROBOT_WORDS + r") (?:off|away from|clear of)|"
    r"(?<!the )(?<!a )skip(?:ping)?(?= the | it\b| that\b)|"
    # "the long way round" avoids what it goes round, not the way it goes by ("... via X")
    r"(?:the )?long way round(?! (?:via|through|thru|by|along|down|using)\b)|"
    r"don'?t bother (?:with|going (?:via|through|down|along))|do not bother with|"
    # a motion forbidden along a route: "don't drive through X", "never cut across X"
    r"(?:don'?t|do not|dont|never|not)\s+(?:\w+\s+)?(?:go(?:ing)?|driv\w*|cut\w*|head\w*|"
    r"travel\w*|run\w*|pass\w*|cross\w*|rout\w*)\s+(?:through|thru|across|down|along|via|over|"
    r"past|up|round|around|by)|"
    r"(?:stop|quit|no more|cease) (?:using|sending|taking|going|driving|routing|cutting|running)|"
    # "no shortcuts through the laydown yard", "don't take the shortcut over the gravel patch"
    r"(?:no|not|never|don'?t|do not|dont)\s+(?:more\s+|take\s+|use\s+)?(?:the\s+|a\s+|any\s+)?"
    r"short\s?-?cuts?\s+(?:through|thru|across|over|via)|"
    r"keep(?:ing)? clear of|stay(?:ing)? clear of)\b"
)
_KEEP_OUT = re.compile(
    r"\b(no[- ]entry|no[- ]access|do not enter|don'?t enter|dont enter|keep out|stay out|closed|"
    # nothing and nobody going in: "no robot goes into the dig", "nobody goes in the yard"
    r"(?:no|nothing|nobody|no one|no-one)\b(?!\s+(?:need|reason|point|problem|harm)\b)"
    r"[^,;.]{0,20}?\b(?:goes|go|enters?)\s+(?:in|into|inside)|"
    r"(?:must|should|may|shall|will|are|is) not (?:to )?enter|(?:can'?t|cannot|can not|"
    r"mustn'?t|shouldn'?t|shan'?t|won'?t|must never|shall never) enter|stays out(?! from under)|"
    r"keep " + _ROBOT_WORDS + r" out(?! from under)|"
    r"off[- ]limits|no[- ]go|out of bounds|"
    # "restricted to 0.4 m/s": a limit, not a keep-out
    r"restricted(?! to (?:a |an |about |around )?(?:\d|max|walking|crawl|slow|low|half))|"
    r"barricaded|fenced off|cordoned off|taped off|shut|blocked off|not allowed (?:in|on|into)|"
    r"no\s+(?:robots|amrs|agvs|bots|vehicles)\s+(?:in|on|into|inside)|"
    r"closed to (?:robots|amrs|agvs)|"
    # "entry to berth 5 is prohibited", "access to the dig is forbidden for robots"
    # (not the words of a place: "reversing on the access ramp is not permitted")
    r"(?:entry|access(?! (?:ramp|road|lane|route|gate|point|way|track))|entering|going in)\b"
    r"[^,;.]{0,40}?\b(?:is|are)?\s*(?:strictly\s+)?"
    r"(?:prohibited|forbidden|banned|not (?:permitted|allowed))|"
    r"(?:prohibited|forbidden|banned) (?:to|for) (?:robots|amrs|agvs|bots))\b"
)
# A manoeuvre named right before "not allowed": the rule is about it ("reversing not allowed on
# customs lane"), not about going in.
_MANOEUVRE_BEFORE = re.compile(
    r"\b(?:revers\w*|overtak\w*|passing|turning|u-?turns?|parking|stopping|speeding|towing)"
    r"\s+(?:is\s+|are\s+)?$"
)
# the spellings of "until" people type, written once for every pattern below
_UNTIL_SPELLINGS = "until|till|til|untill"
_REOPEN = re.compile(
    r"\b(re-?opened|open again|back open|open now|is open|reopen\w*|"
    # a rule of keeping out taken away: "keep-out on berth 5 is lifted", "the no entry's gone"
    r"(?:keep[- ]?out|no[- ]?entry|no[- ]go|exclusion|closure|cordon|ban)\b"
    r"(?:(?!\b(?:" + _UNTIL_SPELLINGS + r"|once|when|before|unless)\b)[^,.;]){0,30}?\b"
    r"(?:lifted|removed|cancel+ed|ended|over|off|gone|taken down|scrapped|withdrawn|finish(?:ed)?|"
    r"done|no more)|"
    r"(?:may|can|allowed to|free to|ok to|okay to) (?:enter|go in|go back in|use it)\b"
    r"[^,.;]{0,12}\bagain)\b"
)
_SEQ_STRONG = re.compile(
    r"\b(wait(?:ing|ed|s)? (?:" + _UNTIL_SPELLINGS + r"|for|on)|"
    # "for" left out: "waiting the other robot leave", "wait amr2 to go out"
    r"wait(?:ing)? (?=(?:the |an? )?(?:other |second |first |next )?(?:robot|bot|amr|agv)\w*)|"
    r"as soon as|queue(?:d|ing|s)?|synchroni[sz]\w*|"
    r"in sync with|hold(?:ing)? (?:" + _UNTIL_SPELLINGS + r"|for|on)|"
    r"hang(?:ing)? (?:on |about |fire |back )?(?:" + _UNTIL_SPELLINGS + r"|for)|"
    r"let (?:\w+ ){1,3}(?:go|pass) first|"
    r"let (?:\w+ ){1,3}(?:through|by|past)(?: first)?|"
    r"give (?:\w+ ){1,2}(?:a minute|a min|a sec|a second|a moment|time) to|"
    r"go(?:es)? first|only (?:after|once|when)|not before|first\b.+\bthen|"
    r"to finish\b.+\bfirst|finish(?:es|ed)? first|"
    r"let (?:the )?other (?:bot|robot|amr|agv|vehicle|unit)s?)\b"
)
# A robot in the way: "handover area occupied by robot 2, wait", "agv 1 still on the lane, hold".
_NOT_YET = re.compile(
    r"\b(?:(?:not|\w*n'?t|never) (?:\w+ ){0,4}yet|still (?:waiting|not)\w*|(?:has|have)n'?t "
    r"(?:arrived|come|turned up|landed)|not (?:here|there|arrived|in) yet|held it|holding)\b"
)
# "you follow bot7 through the market lane": the other robot goes first
_FOLLOW_WORDS = r"(?:you|u|this robot|this one)(?: (?:is|are) to| should| must| can)? follow"
_FOLLOW = re.compile(rf"\b{_FOLLOW_WORDS}\b")
_OCCUPIED = re.compile(
    r"\b(occupied by|in use by|still (?:on|in|at|inside|blocking|using|has)|"
    # "bot7 hasn't cleared customs lane", "agv1 hasn't got off the market lane yet"
    r"(?:has|have)n'?t (?:got off|got out of|cleared|left|come off|come out of|moved off)|"
    r"has not (?:got off|got out of|cleared|left|come off)|"
    # "bot3 still backing out of berth 5", "still working its way out from under the gantry"
    r"still (?:backing|reversing|working its way|making its way|coming) (?:out|off)|"
    + _FOLLOW_WORDS
    + r")\b"
)
_OTHER_ROBOT = re.compile(r"\b(?:the )?other (?:bot|robot|amr|agv|vehicle|unit)s?\b")
# An order to hold back, said on its own beside what another robot is doing ("amr1 is in the
# workspace, hang back"; "don't go in while the panda is working"; "bot3 is unloading, go after").
_HOLD_CMD = re.compile(
    r"\b(wait\w*|hold(?:s|ing)?(?: on| off| back| up| fire| position| here| it)?|hang(?:ing)? "
    r"(?:on|back|fire|about|off)|sit(?:s|ting)? tight|stand ?by|stay(?:s|ing)? put|stay here|"
    r"paus(?:e|es|ed|ing)|(?<=\d )held|"
    r"park up|idl(?:e|es|ing)|"
    r"(?:don'?t|do not|dont|can'?t|cannot|not) (?:go|move|enter|start|proceed|set off|head)\w*|"
    r"(?:you|u|then) go(?: in)? after|go after (?:it|that|them|him|her)|your turn)\b"
)
# What another robot is doing, right after its name: in a place, at a task, moving through, or
# holding the right to go first ("has priority", "needs the lane first").
_BUSY = re.compile(
    r"\s*(?:(?:is|'s|s|are|was)\s+(?:still\s+|currently\s+|now\s+|just\s+)?"
    r"(?:\w+ing\b|mid[- ]?\w+|busy|(?:\w+ )?(?:in|on|at|inside)\b|there\b|using|coming|first)|"
    r"(?:still|currently|now) (?:in|on|at|inside|\w+ing|mid[- ]?\w+|busy)\b|\w{3,}ing\b|"
    r"(?:has|have|gets?|needs?|wants?)\s+(?:\w+\s+){0,3}(?:priority|first)\b)"
)
# A place said not yet free, beside an order to hold: "hold, the drop zone isn't empty".
_NOT_FREE = re.compile(
    r"(?:\bnot|n'?t|\bnever)(?: \w+)? (?:free|empty|clear|vacant|emptied|cleared)\b"
)
_PERMISSION = re.compile(r"\b(?:permits?|permission|approval|sign[- ]?off|authori[sz]ation)\b")
# Someone to ask first ("ask Priya in the site office before ..."), not someone asked to do a
# thing first ("ask the crane driver to finish the lift before ...").
_WHO_TO_ASK = re.compile(
    r"\b(?:ask|check with|speak (?:to|with)|talk to|ring|phone|contact|get hold of|"
    r"get the (?:ok|okay|nod|go-ahead) from)\b(?!(?:\s+\w+){0,3}?\s+to\s)"
)
_OBJECT_THERE = (
    r"\b(?:is|are|'s|s|gets?|has been|have been|been) (?:at|in|on|here|there|down|in place)\b"
)
# A state a place or an object must reach first: "workspace must be empty before entry", "the
# glass has to arrive at the workspace first".
_REQUIRED_FIRST = re.compile(
    r"\b(?:must|has to|have to|needs? to|should|got to|gotta) (?:be )?(?:\w+ )?"
    r"(?:free|empty|clear|vacant|cleared|emptied|done|finished|complete|arrived?|delivered|"
    r"unloaded|dropped|there|here|in place)\b(?=.*\b(?:before|b4|first|then|prior)\b)"
)
_PREFER_OUTSIDE = re.compile(
    r"\b(use|take|stick(?:ing)? to|keep(?:ing)? to|follow|go (?:via|by|through))\b"
)
# A route said to be in the way now: "market lane's jammed", "EP blocked by the delivery".
_OBSTRUCTED = re.compile(
    r"\s*(?:(?:is|'s|s|are|was|got|gets)\s+)?(?:\w+\s+)?(?:completely\s+|totally\s+|all\s+)?"
    r"(blocked|jammed|rammed|chock\w*|congested|clogged|obstructed|full|packed|heaving|busy|"
    r"gridlocked|backed up|choked|snarled)\b"
)
_GO_OTHER_WAY = re.compile(
    r"\b(go(?:ing)? (?:round|around)|(?:another|other|different) (?:way|route)|detour\w*|"
    r"divert\w*|re-?rout\w*|find a way round|use the other)\b"
)
_AVOID_IT = re.compile(
    r"\b(?:(?:avoid(?:ing|in)?|stay(?:ing|in)? off|keep(?:ing|in)? off|stay away from|"
    r"keep away from|go (?:round|around)|bypass|plan (?:round|around)|"
    r"steer clear of|keep clear of|(?<!the )skip)\s+(?:it|that|there|this one|that one)\b|"
    r"give (?:it|that|them) a miss|"
    # "cones out on pier road, don't route that way"
    r"(?:don'?t|do not|dont|never)\s+(?:go|route|send|take|drive|head)\s+(?:(?:it|them|em|"
    + _ROBOT_WORDS
    + r")\s+)?(?:that|this)\s+way|"
    # a way other than the place just named: "stuck on the ramp again, take it another way"
    r"(?:route|send|take|steer|drive|go|find)\s+(?:(?:it|them|em|" + _ROBOT_WORDS + r")\s+)?"
    r"(?:some ?other|another|a different)\s+(?:way|route)|"
    # "route round it if you can", "steer the bots clear of it"
    r"(?:route|send|take|steer|drive)\s+(?:(?:it|them|em|" + _ROBOT_WORDS + r")\s+)?"
    r"(?:round|around|clear of|away from)\s+(?:it|that|there)\b|keep "
    + _ROBOT_WORDS
    + r" (?:off|out of|away from) (?:it|there)|"
    # "forklifts all over the laydown today, avoid": the place named before
    r"(?<![\w'])avoid(?=\s*(?:[,.;!]|$|please\b|pls\b|today\b|for now\b))|"
    # "don't use it", "never take that route": a preference word said not to
    r"(?:don'?t|do not|dont|never)\s+(?:use|take|follow)\s+(?:it|that(?: one| way| route| road)?|"
    r"this(?: one| way| route| road)?)\b|"
    # "keep well away", "keep amr2 away", "best keep bot3 away from it", "stay well back",
    # "keep the robots out from under it", "don't let it near": the place the sentence named
    r"(?:keep|stay)\s+(?:" + _ROBOT_WORDS + r"\s+)?(?:well\s+|right\s+|way\s+)?"
    r"(?:off|away|clear|back|out from under)(?:\s+(?:from|of)\s+(?:it|them|there|that))?"
    r"(?=\s*(?:[,.;!]|$|and\b|or\b|please\b|pls\b|today\b|for now\b))|"
    r"(?:don'?t|do not|dont|never)\s+let\s+(?:" + _ROBOT_WORDS + r")\s+(?:go\s+|get\s+)?"
    r"(?:near|close)(?:\s+(?:it|them|there|that))?\b)"
)
_PREFER_IT = re.compile(
    r"\b(?<!don't )(?<!dont )(?<!not )(?<!never )(?:(?:use|take|try|follow|favou?r)\s+"
    r"(?:it|that one|this one|(?:that|this) (?:way|route|road|lane|path))|"
    r"go (?:that|this) way)(?=\s*(?:[,.;!]|$|and\b|then\b|instead|today|now|again|please|pls|"
    r"always|from now|for now|to (?:get|go) to\b|to reach\b))"
)
# Words that tell one place from another of its kind ("the north one", "the other one").
_WHICH_ONE = frozenset(
    {
        *("north", "south", "east", "west", "northern", "southern", "eastern", "western"),
        *("left", "right", "upper", "lower", "top", "bottom", "other", "first", "second"),
        *("near", "far", "front", "back", "old", "new", "inner", "outer", "middle", "third"),
    }
)
# Moving through a place rather than out of it: the place is a way to clear, whatever its kind
# ("wait till robot 1 has passed the ramp").
_TRANSIT = re.compile(
    r"\b(pass(?:es|ed|ing)?|past|through|thru|cross(?:es|ed|ing)?|go(?:es)? first|off|"
    r"(?:coming|going|driving|heading|climbing|moving) (?:up|down|along) (?:it|the)\b)\b"
)
_LET_ROBOT = re.compile(r"\s*\w+")
# Another robot's right to go first, which needs no order to wait beside it ("bot3 first on
# the pier road", "bot7 then you", "amr2 has right of way through the east pathway").
_PRIORITY = re.compile(
    r"\s*(?:first\b|then (?:you|u|me|us|amr\d|bot\d|agv\d)\b|goes first|"
    r"(?:has|have|gets?|'s got) (?:the )?(?:priority|right of way|right-of-way)\b)"
)
# An avoid phrase right before what it avoids ("stay off the ...").
_AVOIDED_BEFORE = re.compile(r"(?:" + _AVOID_PHRASE.pattern + r")\s+(?:the\s+|that\s+)?$")
_FORBIDDEN_MOTION = re.compile(r"(?:don'?t|do not|dont|never|not)\s")
# Someone else in a place, robot or person, that must be gone first.
_ANYONE_ELSE = re.compile(
    r"\b(?:no ?-?one else|nobody else|no other (?:bot|robot|amr|agv|vehicle)s?|"
    r"(?:while|as long as|if|when|whenever) (?:there'?s |there is )?(?:an?other|the other|a "
    r"second) (?:bot|robot|amr|agv|unit)(?:'s|s| is)?|"
    r"(?:an?other|the other|other) (?:bot|robot|amr|agv|unit)(?:'s| is) (?:still )?"
    r"(?:in|on|at|inside)|"
    r"(?:clear|free|empty) of (?:other |any )?(?:bots|robots|amrs|agvs))\b"
)
# People a note may wait for or speak of: no place, and no task by themselves.
_PERSON_NOUNS = (
    *("mechanic", "fitter", "electrician", "engineer", "foreman", "supervisor", "banksman"),
    *("driver", "manager", "inspector", "surveyor", "sparky", "sparkie", "plumber", "welder"),
    *("crew", "gang", "team", "guy", "bloke", "man", "lad", "lads", "boss"),
    *("master", "police", "gaffer", "vendor", "officer", "officers"),
)
_PERSON_WORDS = frozenset(_PERSON_NOUNS)
# A group at work: its work is what a wait for it awaits ("hold for the lashing gang").
_CREW = re.compile(r"(?:\w+ )?(?:crew|gang|team|squad|lads)\b")
_PERSON_AWAITED = re.compile(
    r"\s*(?:"
    + _UNTIL_SPELLINGS
    + r"|for|on)?\s*(?:the |a |an )?(?:\w+ )?(?:"
    + "|".join(_PERSON_NOUNS)
    + r"|someone|somebody)s?\b"
)
_TASK_VERBS = frozenset(
    {
        "unload",
        "load",
        "work",
        "pick",
        "deliver",
        "lift",
        "charge",
        "hand",
        "place",
        "drop",
        "weld",
        "clean",
        "offload",
        "stack",
        "sort",
        "scan",
        "inspect",
        "survey",
        "fill",
        "tip",
        "restock",
        "transfer",
        "grab",
        "assemble",
        "install",
    }
)
# Words before a "then" that make it a time, not the next step ("heaving from then").
_UNTIL_WORDS = frozenset(_UNTIL_SPELLINGS.split("|"))
_SINCE_WORDS = _UNTIL_WORDS | {"from", "since", "by", "before", "after"}
_SEQ_WEAK = re.compile(r"\b(" + _UNTIL_SPELLINGS + r"|before|b4|after|once|behind|when|then)\b")
_PATHWAY_VERBS = re.compile(
    r"\b(clear\w*|pass\w*|leave\w*|left|exit\w*|through|thru|gets? out|move[sd]? out|cross\w*|"
    r"go(?:es)? first|behind|out of|gone|past|drive[sn]? (?:by|past)|backs? out|reverse[sd]? out|"
    r"vacate\w*|comes? (?:out|down|off)|off the|off (?:it|there)|pull\w* (?:out|off|away)|"
    r"moved? off|out of the way)\b"
)
# Material named as such: what is unloaded from a vehicle, and an object awaited (below).
_MATERIAL = (
    r"pallets?|blocks?|bricks?|panels?|bundles?|tiles?|boards?|pipes?|beams?|bags?|crates?|"
    r"boxes|box|parts|supplies|timber|steel|glass|goods"
)
# An object coming to a place. Unloading is a task (a truck, a delivery, a ship is unloaded)
# unless what is unloaded is named as material ("the pallets are unloaded at the drop zone").
_OBJECT_VERBS = re.compile(
    r"\b(deliver\w*|drop\w*|arriv\w*|brought|bring\w*|dump\w*|restock\w*|supply|supplied|"
    r"stack(?:ed|ing)|lands?|landed|set down|put down|(?:got|gets?|getting) (?:to|here|there)|"
    r"turn(?:s|ed)? up|show(?:s|ed)? up|(?:"
    + _MATERIAL
    + r")\b[^,;.]*\b(?:unload\w*|offload\w*))\b"
)
# A thing arriving, whatever it is: "till the tubes turn up", "until it's here", "the pallet
# comes down to the yard".
_ARRIVAL = re.compile(
    r"\b(ar{1,2}(?:i|ri)?v(?:i?e[sd]?|ing|als?)|turn(?:s|ed|ing)? up|show(?:s|ed|ing)? up|"
    r"(?:comes?|coming|came) (?:in|down|over|"
    r"across|through the gate)|(?:is|are|it'?s|they'?re|be|been) (?:here|there|in place|on site)|"
    r"(?:'s|is|are|'re) (?:on|in) there|"
    r"(?:gets?|got|getting) (?:here|there|delivered)|(?:been |is |are |be |being )delivered|"
    r"lands?|landed|due in)\b"
)
_FREE_WORDS = re.compile(
    r"\b(free|empty|vacant|available|clear|cleared|unoccupied|quiet|nobody|no one|no-one|"
    r"no (?:people|persons?|workers|staff|crew|one|body|bots|robots|amrs|agvs)|"
    r"emptied|empties)\b"
)
# A wait called off or said over: "no need to wait for amr2", "cancel the hold on bot7", "scrap
# the hold for the lift", "stop waiting for the tiles", "amr2 released". What was awaited is the
# precondition, negated: it no longer holds the robot back.
_WAIT_OVER = re.compile(
    r"\b(?:(?:cancel\w*|scrap\w*|scratch\w*|bin|nix|drop(?:ped)?|lift(?:ed)?|ignore|"
    r"forget(?: about)?|call(?:ed)? off|"
    r"remove\w*|end(?:ed)?|release\w*)(?: the| that| this| my| your| its| his| her| their)?"
    r"(?: previous| last| earlier| current)? (?:hold|wait|pause)s?|"
    r"(?:stop|quit|no more|no longer|no need (?:to|for)|needn'?t|need not) (?:need to )?"
    r"(?:wait|hold)(?:ing)?|"
    r"(?:no|don'?t|do not|dont|doesn'?t|does not|doesnt) (?:need to |have to )?"
    r"(?:(?:sit|stand|stay|hang|be) (?:there |here |around |about |back )?)?(?:wait|hold)(?:ing)?"
    r"(?= (?:" + _UNTIL_SPELLINGS + r"|for|on|any ?more)\b|\s*[,;.!-]|\s*$)|"
    r"(?:hold|wait|pause)(?:'s| is| has been| was| now)? (?:over|lifted|cancel+ed|released|"
    r"scrapped|ended)|"
    r"(?<!not )(?<!n't )(?<!dont )(?<!never )"  # "do not release amr2 until ...": the wait
    r"releas(?:e|ed|ing)(?! (?:agent|oil|valve|lever|catch|brake))"
    # "release when bot3 exits": when the wait ends, not that it has
    r"(?!(?:\s+(?:it|him|her|them|\w*\d))?\s+(?:"
    + _UNTIL_SPELLINGS
    + r"|when|once|after|as soon as|if)\b))\b"
)
# Another robot said out of the way beside a go-ahead: "bot7 is out of customs lane, bot3 can
# go" (the wait for it is over).
_ROBOT_OUT = re.compile(
    r"\s*(?:is |'s |has |have |now )*(?:now )?(?:out of|clear of|off|gone from|left|cleared|"
    r"moved out of|backed out of|out|through|past)\b"
)
_GO_AHEAD = re.compile(
    r"\b(?:can|may|could) (?:go|proceed|move|enter|carry on|continue|set off)|go ahead|"
    r"carry on|off (?:you|it|he|she) goes?|good to go|clear to go|free to go|proceed|resume|"
    r"releas(?:e|ed)|your turn|on you go|send (?:it|him|her|them|\w+) (?:in|down|through|on)|"
    r"(?:\b\w*\d|is|'s|now|got) (?:rolling|moving again|under way|on (?:its|the) way)|"
    r"(?<!not )(?:can|may|could) (?:use|crack on|get (?:on|going)|head|resume)|crack on"
)
# a load put down: "the crane's set them down", "until the gantry has put the container down"
_SET_DOWN = r"(?:set|put|landed|lowered) (?:it |them |(?:the |those |these )?\w+ )?down"
# One vocabulary of endings for the patterns that follow: a work ended ("done", "packed up"), a
# machine stopped ("stood down", "switched off") or put away ("parked up", "stowed").
_ENDED_WORDS = r"done|packed up|wrapped up|knocked off|" + _SET_DOWN
_STOPPED_WORDS = r"stopped|finished|halted|ceased|idle|stood down|packed up|shut down|switched off"
_PUT_AWAY_WORDS = (
    r"parked(?: up)?|stowed|(?:done|finished) for the day|knocked off|wrapped up|called it a day"
)
# the words between a thing and its ending: "has", "'s been", "now", "finally"
_ENDING_LEAD_WORDS = frozenset(
    {"has", "have", "had", "is", "are", "'s", "'re", "was", "were", "been", "all", "now", "just"}
    | {"finally"}
)
_ENDING_LEAD = r"(?:(?:" + "|".join(sorted(_ENDING_LEAD_WORDS)) + r")\s+)*"
_DONE_WORDS = re.compile(r"\b(finish\w*|complet\w*|over|ends?|ended|" + _ENDED_WORDS + r")\b")
# What was awaited, said to have happened: a work done, an object come, a place free. Beside a
# go-ahead ("stair lift on block A done. amr1 rolling", "Berth 5 is now clear; Bot 7 may
# proceed") it says a wait is over, as a robot said out of the way does.
_WORK_DONE = re.compile(
    r"\b" + _ENDING_LEAD + r"(?:finished|completed?|parked up|" + _ENDED_WORDS + r")\b"
)
_OBJECT_HERE = re.compile(
    r"\s*(?:(?:has|have|is|are|'s|'re|was|were|been|all|now|just|finally|already)\s+)*"
    r"(?:arrived|landed|delivered|dropped(?: off)?|down|here|in|on site|unloaded|offloaded|"
    r"(?:on|at|in) (?:the )?(?=\w))"
)
_PLACE_FREE = re.compile(
    r"\s*(?:(?:is|'s|now|are|'re|has been|all|finally)\s+)*(?:clear|free|empty|vacant|emptied)\b"
)
# people by role or by trade ("the tilers", "scaffolders", "the welders"), as a regex alternation
_PEOPLE = "|".join(_PERSON_NOUNS) + r"|\w+(?:ers|ists)"
# people said to leave a place: a wait for them is a wait for the place to be free ("until the
# mooring gang is leaving from berth 5", "till the lads have cleared off the slab")
# the words after people that say they leave: "... have all left", "... are off quay 3"
_LEAVING_AFTER = re.compile(
    r"(?:\s+(?:is|are|have|has|'s|'re|'ve|all|now|finally|got))*\s*"
    r"(?:leav\w*|left|gone|cleared (?:off|out|away)|clear(?:ed)? (?:of|out of|off)|"
    r"moved (?:off|out|away)|out of|off (?:the |it\b|there\b))",
    re.IGNORECASE,
)
_CREW_LEAVING = re.compile(
    r"\b(?:people|workers|operatives|men|guys|squad|" + _PEOPLE + r")s?\b"
    r"(?:\s+\w+){0,3}?\s+(?:is |are |have |has |'s |'re )?"
    r"(?:leav\w*|left|gone|"
    r"cleared (?:off|out|away)|clear(?:ed)? (?:of|out of|off)|moved (?:off|out|away)|out of)\b"
)
_WIND_SPEED = re.compile(
    r"\b(?:wind|winds|gusts?|gusting|breeze|windspeed|wind speed)\b(?:\s+\w+){0,4}?\s*"
    r"(?:of|above|over|up to|around|about|at|to|reaching|hitting|exceed\w*|beyond|past|topping|"
    r">|\+)?\s*$"
)
_THEY_LEAVE = re.compile(
    r"\b(?:they|they'?re|theyre|everyone|everybody)\s*(?:are |have |'ve |'s |has |is )?"
    r"(?:all )?(?:out|gone|left|off|clear|cleared (?:off|out))\b"
)
# a load's work awaited as done: "to be unloaded", "has been offloaded", "done unloading"
_UNLOADING_DONE = re.compile(
    r"\b(?:(?P<passive>be|been|is|are|gets?|got|getting)\s+(?:un|off)loaded"
    r"|(?:done|finish\w*|through)\s+(?:un|off)loading"
    r"|(?:un|off)load(?:s|ed)?(?:\s+\w+){0,4}?\s+(?:done|finished|complete))\b"
)
# what brings a load and is unloaded: its unloading is a task ("the truck's been unloaded")
_CARRIER = re.compile(
    r"\b(?:truck|lorr(?:y|ies)|wagon|van|trailer|artic|hgv|flatbed|ship|vessel|boat|barge|"
    r"deliver(?:y|ies))s?\b"
)


def _unloading_done(after: str) -> re.Match[str] | None:
    """The words saying a load's work is done in the text after a wait's cue: someone done
    unloading, or a carrier (a truck, a delivery) unloaded; a thing unloaded is a thing that
    comes (None)."""
    m = _UNLOADING_DONE.search(after)
    if m is None:
        return None
    return m if not m.group("passive") or _CARRIER.search(after[: m.start()]) else None


_LIFTERS = r"crane|cranes|gantry|hook|hoist|stacker|telehandler|forklift|excavator|tc\d*"
_LIFTING_MACHINE = re.compile(r"\b(?:" + _LIFTERS + r")(?:'s)?\b")
# A machine or people having done a work, after "until" ("till the crane's lifted the panels
# off", "until the sparkies have isolated the supply"): the work awaited, done. Said of a thing
# ("until the ramp has dried") it is how long a condition lasts.
_WORK_DONE_BY = re.compile(
    r"^\s*(?:the |that |those |these |our |your )?(?:\w+ ){0,2}?"
    r"(?:"
    + _LIFTERS
    + r"|digger|dumper|roller|grader|"
    + _PEOPLE
    + r"|crew|gang|team|lads|guys|squad)s?(?:'s|'ve| has| have)\s+(?:\w+ly\s+)?"
    r"(?!been\b|got\b|gone\b|left\b)\w+(?:ed|en|ne|t|ug|id|wn)\b"
)
_UNTIL_WORD = re.compile(r"\b(?:" + _UNTIL_SPELLINGS + r")\b")


def _work_done_awaited(text: str) -> bool:
    """Whether ``text`` awaits a work a machine or people will have done (:data:`_WORK_DONE_BY`
    after its "until")."""
    until = _UNTIL_WORD.search(text)
    return until is not None and _WORK_DONE_BY.match(text[until.end() :]) is not None


# who or what does a work
_WORKERS_NAMED = re.compile(
    r"\b(?:job|work|works|crane|gantry|stacker|they|\w+men|" + _PEOPLE + r")s?\b"
)
_NOT_DONE = re.compile(r"\b(?:not|n't|never|yet|nearly|almost|half|still)\b")
_TASK_NOUN = re.compile(
    r"\b(hand-?overs?|handing over|hands? over|handed over|unloads?|unloaded|offloads?|"
    r"offloaded|delivers|delivered|pours|poured|"
    r"loading|unloading|offloading|delivery|deliveries|pour(?:ing)?|"
    r"lift(?:ing|s)?|inspection|install\w*|pick-?up|picking|placing|placement|drop-?off|"
    r"transfer|cleaning|welding|survey(?:s|ing|ed)?|shift change|break)\b"
)
_GENERIC_OBJECT = re.compile(
    r"\b(materials?|loads?|deliver(?:y|ies)|formwork|cement|rebar bundles?|containers?|stock|"
    r"skips?|batter(?:y|ies)|spares?|tyres?|tires?|adhesive|glue|fuel|kit|equipment|tools?|"
    r"sheets?|reels?|drums?|" + _MATERIAL + r")\b"
)

# Typed traffic rules: the phrase that states each (the individuals are in ontology/intero.ttl).
_RULE_TYPES: tuple[tuple[str, re.Pattern[str]], ...] = (
    (
        "SlowZone",
        re.compile(
            r"\b(slow(?:-| )?(?:zone|area|speed zone)|(?:reduced|restricted|low)[- ]speed "
            r"(?:zone|area)|speed[- ]restricted (?:zone|area))\b"
        ),
    ),
    (
        "PreferredLane",
        re.compile(
            r"\b((?:the )?(?:preferred|designated|dedicated|marked) (?:robot |amr |agv )?"
            r"(?:lane|route|path|corridor)|(?:robot|amr|agv) (?:lane|route))\b"
        ),
    ),
    (
        "OneWay",
        re.compile(
            r"\b(one[- ]?way(?: only| system| traffic)?|single direction|one direction only|"
            r"(?:north|south|east|west)bound only)\b"
        ),
    ),
    (
        "GiveWay",
        re.compile(
            r"\b(give[sn]? way|giving way|yield(?:s|ing)?(?: to)?|right of way|give priority|"
            r"let (?:the |any )?(?:\w+ )?(?:trucks?|lorr(?:y|ies)|dumpers?|vehicles?|forklifts?|"
            r"traffic|cars?|vans?|people|pedestrians|workers|stackers?|plant) "
            r"(?:pass|go|through|by|past))\b"
        ),
    ),
    (
        "KeepLeft",
        re.compile(
            r"\b((?:keep|stay|drive|hold|stick)(?: to| on)?(?: the)?[- ]left(?:-hand side)?)\b"
        ),
    ),
    (
        "KeepRight",
        re.compile(
            r"\b((?:keep|stay|drive|hold|stick)(?: to| on)?(?: the)?[- ](?:right|rite)"
            r"(?:-hand side)?)\b"
        ),
    ),
    (
        "NoReversing",
        re.compile(r"\b(no revers\w*|(?:do not|don'?t|never|not) reverse|no backing up)\b"),
    ),
    (
        "NoOvertaking",
        re.compile(
            r"\b(no overtaking|no passing|(?:do not|don'?t|never|not|no) overtak\w*|"
            r"no overtake)\b"
        ),
    ),
)
# A manoeuvre named, and forbidden somewhere in its clause: "overtaking not allowed on the ramp",
# "robots mustn't pass each other", "too narrow for overtaking", "reversing is banned here".
_MANOEUVRES: tuple[tuple[str, re.Pattern[str]], ...] = (
    ("NoOvertaking", re.compile(r"\b(overtak\w*|pass(?:ing|es)? (?:each other|one another))\b")),
    ("NoReversing", re.compile(r"\b(revers\w*|back(?:ing)? up)\b")),
    ("OneWay", re.compile(r"\b(?:only )?one direction(?: only| allowed)?\b")),
)
_FORBIDDING = re.compile(
    r"\b(?:not (?:allowed|permitted)|forbidden|banned|prohibited|must ?not|mustn'?t|never|"
    r"no|not|don'?t|dont|do not|can'?t|cannot|too (?:narrow|tight|tigth) (?:for|to)|only)\b|"
    r"n't\b"
)
_ONE_WAY_DETAIL = re.compile(
    r"\b((?:from )?(?:north|south|east|west|the \w+)\s+to\s+(?:the )?\w+|"
    r"(?:north|south|east|west)bound|"
    r"(?:up|down|in|out) (?:from|towards?|to) (?:the )?\w+(?: only)?)\b"
)
_GIVE_WAY_DETAIL = re.compile(r"\b(?:give way|giving way|yield\w*|priority) to (?P<what>[\w\s-]+)")
# Place mentions: prepositions that locate ("at the weighbridge"), verbs whose object is a route.
_LOCATIVE = frozenset(
    {
        "at",
        "on",
        "in",
        "by",
        "near",
        "behind",
        "past",
        "along",
        "beside",
        "outside",
        "inside",
        "round",
        "around",
        "across",
        "over",
        "under",
        "off",
        "from",
        "into",
        "onto",
        "through",
        "alongside",
        "between",
        "towards",
        "toward",
        "beyond",
        "opposite",
        "up",
        "down",
        "via",
        "next",
        "underneath",
        "beneath",
        "above",
        "within",
        "out",
    }
)
_OF_PLACE = frozenset(
    {
        "out",
        "clear",
        "front",
        "side",
        "edge",
        "end",
        "back",
        "middle",
        "corner",
        "outside",
        "inside",
        "bottom",
        "top",
        "foot",
        "rear",
        "ends",
        "sides",
        "edges",
        "corners",
    }
)
# Words after which "to the X" names a place ("next to the cabin", "keep to the track").
_TO_PLACE = frozenset(
    {
        "go",
        "head",
        "next",
        "close",
        "adjacent",
        "up",
        "down",
        "back",
        "road",
        "way",
        "track",
        "route",
        "lane",
        "path",
        "take",
        "use",
        "stick",
        "keep",
        "stay",
        "enter",
    }
)
_ROUTE_VERBS = frozenset(
    {
        "take",
        "use",
        "avoid",
        "prefer",
        "follow",
        "bypass",
        "stick",
        "keep",
        "stay",
        "enter",
        "leave",
        "exit",
        "clear",
        "vacate",
        "reach",
        "cross",
        "pass",
        "skip",
    }
)
# Nouns that name how a robot goes or how wide a way is, never where: "back to normal speed".
_NEVER_PLACE = frozenset(
    {"speed", "pace", "width", "limit", "grip", "traction", "visibility"}
    # events and times: what happens at a place, or when
    | {"delivery", "deliveries", "drill", "inspection", "visit", "talk", "order", "percent"}
    | {"o'clock", "morning", "afternoon", "evening", "night", "today", "tomorrow", "tonight"}
    | {"tide", "distance", "weekend", "weekends", *_DAYS, *(f"{d}s" for d in _DAYS)}
    # ways of reaching people: "ring him on the usual number", "on channel 4"
    | {"number", "channel", "phone", "mobile", "email", "extension"}
)
# What is said of a way: "the north strip is clear", "the river track's quicker".
_WAY_STATES = frozenset(
    {"clear", "open", "closed", "blocked", "free", "shut", "passable", "impassable", "flooded"}
    | {"better", "best", "quicker", "quickest", "faster", "fastest", "shorter", "safer"}
)
# The words of a side of a way, which is no place of its own: "the right side is for trucks".
_SIDE_WORDS = frozenset({"left", "right", "side", "hand", "-", "lane", "sides"})
# Nouns too vague to name a place on their own ("the ground", "the track here").
_GENERIC_PLACE = frozenset(
    {
        "ground",
        "floor",
        "surface",
        "area",
        "track",
        "path",
        "way",
        "road",
        "route",
        "lane",
        "side",
        "edge",
        "bit",
        "place",
        "spot",
        "thing",
        "everything",
        "everywhere",
        "container",
        "containers",
        "box",
        "boxes",
        "wall",
        "walls",
        "stuff",
        "lot",
        "site",
        "here",
        "there",
        "end",
        "ends",
        "middle",
        "top",
        "bottom",
        "front",
        "back",
        "left",
        "right",
        "corner",
        "robot",
        "robots",
        "bot",
        "it",
        "one",
        "tyres",
        "tires",
        "wheels",
        "load",
        "loads",
        "sparks",
        "lights",
        "people",
        "anything",
        "nothing",
        "gap",
        "squeeze",
        "rain",
        "fog",
        "wind",
        "sun",
        "weather",
        "dark",
        "snow",
        "ice",
        "mist",
        "glare",
        "shade",
        "bars",
        "metre",
        "meter",
    }
)
# Parts of a place: "the edge of the hole" is about the hole.
# Nouns of a state or a time after a locating word, never a place: "operations in progress",
# "at the moment", "in use", "in general".
_STATE_NOUNS = frozenset(
    {"progress", "moment", "use", "service", "operation", "general", "case", "future", "advance"}
    | {"motion", "action", "charge", "circles", "circle", "vain"}
    # a manner or a speed: "unloading by hand", "back to a crawl", "at walking pace"
    | {"hand", "crawl", "pace", "standstill", "halt"}
    # a means of reaching someone: "ch 4 on the radio", "on channel 2", "on the phone"
    | {"radio", "channel", "phone", "mobile", "email", "whatsapp", "text"}
)
_ROBOT_NOUNS = frozenset({"robot", "bot", "amr", "agv", "ugv"})
# Names of the whole site: "the whole terminal", "on site" name no place of it.
_WHOLE_SITE = frozenset({"site", "terminal", "port", "harbour", "harbor", "premises", "job"})
# A robot's own parts: "low sun into the cameras", "one went under the wheel" say no place.
_ROBOT_PARTS = frozenset(
    {"camera", "sensor", "lidar", "scanner", "lens", "wheel", "tyre", "tire", "bumper", "chassis"}
)
# Nouns said to be in a condition that are a sensor or a machine, not a place ("gps is rubbish")
_NO_SUBJECT_PLACE = _ROBOT_PARTS | {"gps", "signal", "roller"}
# Nouns that, with "that" or "same", are a place named before ("within that zone").
_AREA_NOUNS = frozenset({"zone", "area", "place", "spot", "section", "part", "bit", "stretch"})
# Nouns that, with "this" or "its current", say where the robot is ("at this location").
_HERE_NOUNS = frozenset({"location", "spot", "point", "position", "place", "site", "posiiton"})
# What a route verb takes in an idiom, not a way: "take care", "take your time", "take a look".
_IDIOM_OBJECTS = frozenset(
    {"care", "time", "look", "note", "break", "turn", "photo", "picture", "pictures", "chance"}
)
# Prepositions of containment: "the hose on quay 3" is a thing of the quay.
_CONTAINING = frozenset({"on", "at", "of", "in", "inside", "along", "across", "within"})
_PART_WORDS = frozenset(
    {
        "edge",
        "edges",
        "side",
        "sides",
        "end",
        "ends",
        "corner",
        "top",
        "bottom",
        "front",
        "back",
        "rear",
        "middle",
        "floor",
        "level",
        "entrance",
        "door",
        "doorway",
        "face",
        "vicinity",
        "base",
        "foot",
        "far",
        "near",
        "north",
        "south",
        "east",
        "west",
        "outside",
        "inside",
        "rest",
        "part",
        "half",
        "lip",
        "rim",
    }
)
# Parts of a machine: "stay 3 m from its legs" is the gantry's
_MACHINE_PARTS = frozenset({"legs", "leg", "outriggers", "boom", "jib"})
# Parts named alone ("welding on the stairs", "off the kerb"): of a place the note names
_PART_ONLY_WORDS = frozenset({"stairs", "steps", "kerb", "curb", "flr", "row"}) | _MACHINE_PARTS
# "the lane by the bricks": what puts a place beside a landmark
_BESIDE = frozenset(
    {"by", "beside", "next", "alongside", "along", "behind", "past", "near", "outside"}
)
_PATH_HEADS = frozenset(
    {"road", "route", "lane", "track", "path", "way", "side", "corridor", "strip", "end"}
)
_TIME_WORDS = frozenset(
    {
        "morning",
        "afternoon",
        "evening",
        "night",
        "today",
        "tonight",
        "tomorrow",
        "yesterday",
        "monday",
        "tuesday",
        "wednesday",
        "thursday",
        "friday",
        "saturday",
        "sunday",
        "week",
        "minute",
        "minutes",
        "hour",
        "hours",
        "moment",
        "time",
        "shift",
        "lunch",
        "break",
        "day",
        "pm",
        "am",
        "noon",
        "midday",
        "weekend",
        "fortnight",
        "month",
        "night shift",
        "nights",
        "overnight",
    }
)
_RECOVERY = frozenset({"back", "restored", "solid", "returned", "fixed", "recovered"})
_BARE_SPEED = re.compile(
    # a full stop after the number ends the sentence ("slowed bot3 to 0.3."), "0.3.1" no number
    r"(?<![\w.:/])(?P<num>[0-3]?\.\d{1,2}|[.]\d{1,2})"
    r"(?![\w:/%]|\.\w|\s*(?:x\b|%|m\b|cm|mm|ft|km|mph|kph|s\b))"
)

# A note about when or what state something is in: schedules, times, equipment status.
_CALLED_OFF_WORDS = r"cancell?ed|called off|postponed|rescheduled"
_NOTE_CUES = re.compile(
    r"\b(tomorrow|tonight|later today|this (?:afternoon|evening)|next week|"
    + "".join(f"{d}s?|" for d in _DAYS)
    + r"due|scheduled|expect\w*|arriv\w+|"
    r"at \d{1,2}(?:[:.]\d{2})?\s*(?:am|pm)?|\d{1,2}[:.]\d{2}|\d{1,2}\s*(?:am|pm)|"
    r"(?:around|about) \d{1,2}|half past|quarter (?:past|to)|o'?clock|noon|midday|tides?|"
    r"\d+\s*(?:%|percent|per cent)|charge|charging|toolbox talk|briefing|meeting|sensor|"
    r"(?:is|are|isn't|aren't|not|doesn't|don't|won't) work(?:ing)?|"
    r"battery|charger|broken|out of order|not working|(?:gets?|getting|being|is) "
    r"(?:moved|swapped|replaced|emptied|collected|serviced)|drill|inspection|"
    # days and times of day people schedule by
    r"mon|tues?|weds?|thurs?|fri|weekend|dusk|dawn|overnight|all week|this [ap]m|"
    # permits and notices of the site's authorities
    r"permits?|booked|booking|closes|opens|police|security|audit|survey\w*|"
    # who to ask
    r"ask|check with|speak to|talk to|(?:ring|call|radio|phone) \w+ (?:on|in|at)|list|"
    r"ch\.? ?\d+|channel \d+|on the radio|"
    # the state and upkeep of equipment
    r"replaced|swapped|(?:re)?calibrat\w*|servic\w*|repaired|cracked|faulty|fault|sticking|"
    r"broken down|puncture\w*|flat tyre|maintenance|mechanic|firmware|padlocked|locked up|"
    r"expir\w*|"
    # what was planned and is off or moved
     + _CALLED_OFF_WORDS + r"|put back to|on order)\b",
    re.IGNORECASE,
)
# A plan called off: what it would have brought is not there ("hot work permit cancelled", "the
# concrete pour has been called off").
_CALLED_OFF = re.compile(r"\b(?:" + _CALLED_OFF_WORDS + r"|scrapped)\b")
# A permit, or what someone in charge said: a note of its own beside the facts it comes with
# ("hot works permit issued for the ice plant till 4", "the foreman says the west pathway is
# open again from monday", "per the manager, ...").
_AUTHORITY = re.compile(
    r"\b(?:(?:hot ?works?|dig|excavation|lifting|work) permit|permit (?:to|for)\b|"
    r"(?:foreman|site manager|manager|supervisor|harbour master|harbor master|gaffer|boss|client|"
    r"mgmt|management|security|customs|officers?|office|engineer|banksman)(?:'s)?\s+"
    r"(?:says?|said|asked|wants?|wanted|okayed|ok'd|approved|reckons?|told|orders?|instructions?)|"
    r"per the (?:manager|foreman|site manager|harbour master|boss|office)|"
    r"(?:asked|told|instructed) by\b)"
)
# A note saying it has nothing to say ("handover from day shift, nothing to report").
_NOTHING_TO_SAY = re.compile(
    r"\b(?:nothing|nothin|nowt|naught) (?:to (?:report|flag|note|add|mention)|wrong|new|"
    r"unusual|of note)\b|\bno (?:change|changes) to (?:robot|the robots?|operations)|"
    # a past event that went as planned: "unloaded without any trouble", "drill went fine"
    r"\bwithout (?:any )?(?:trouble|problems?|issues?|incident|findings|faults?|defects?)\b|"
    r"\bwent (?:fine|well|ok|okay|smoothly|to plan)\b|"
    # a check or a test that calls for nothing: "no further action is required", "all secure"
    r"\bno (?:further|more) action (?:is |was )?(?:required|needed|necessary)\b|"
    r"\bneeds? no (?:restrictions?|changes?)\b|\ball (?:secure|quiet|normal)\b|"
    r"\beverything (?:is |'s |was )?(?:normal|as normal|fine|ok|okay|good)\b"
)
_BUT = re.compile(r"\b(?:but|except|apart from|however|although|though)\b")
# Equipment out of use: a note of its own, whatever else the text says.
_FAULT = re.compile(
    r"\b(?:out of (?:action|service|order|use|commission)|broken ?down|broke down|packed in|"
    r"playing up|acting up|(?:has|have) (?:failed|"
    r"packed up|gone down)|(?:is|are|'s|s) (?:down|kaput|bust|u/s)\b(?! (?:to|by|"
    r"on|at|of|there|here|the|in)\b)|won't start|(?:is|are) faulty|"
    r"(?:is |are |'s |s |gone |went )?off-?line\b|(?:been |is |are |was )stood down|"
    r"(?:is |are |'s |s |been )tagged out)"
    # "crane not working", "cables are dead now": the activity or the danger is not there (a
    # negated fact), not a note; "the lights are out": it is dark (limited visibility)
)
# What is happening, for hazards told that way (see RationaleExtractor._activity_claims).
_LIFTED_OVER = re.compile(
    r"\b(?:lift(?:ed|ing)?|hoisted|hoisting|swung|swing(?:ing)?|hang(?:ing)?|craned|craning|flown|flying|"
    r"going up|held|holding|slung|dangl(?:e|es|ed|ing)|suspended)\b[^,;.]{0,40}?"
    r"(?<!all )\b(?:over|above|across|overhead)\b"  # "plugs dangling all over": strewn
)
_PASS_UNDER = re.compile(
    r"\b(?:go|get|pass|drive|walk|be|stop|park)\w*\s+(?:right\s+)?(?:under(?:neath)?|below|beneath)"
    r"(?:\s+(?:a|the|that|any|it|them)\b(?:\s+(?:\w+\s+)?(?:load|box|container|reefer|lift|pallet|"
    r"bundle|boxes|loads|crane|hook))?|(?=\s*(?:[,.;!]|$)))"
    # robots banned from under it, no verb: "no robot under the boxes", "no one beneath the hook"
    r"|\bno\s+(?:robots?|bots?|amrs?|one)\s+(?:right\s+)?(?:under(?:neath)?|below|"
    r"beneath)\b(?:\s+(?:a|the|that|any|it|them)\b)?"
)
# A lifting machine taking a load over a place ("hook's taking a bundle right over the drop
# zone", "crane bringing steel over the yard"): a load overhead.
_CARRIED_OVER = re.compile(
    r"\b(?:" + _LIFTERS + r")(?:'s| is| are|s)?\s+(?:\w+\s+)?(?:taking|bringing|carrying|moving|"
    r"sending|swinging|passing|flying|slewing)\b[^,;.]{0,40}?\b(?:over|above|overhead)\b"
)
# A motion said to be allowed ("then it can drive under"), not warned against.
_ALLOWED = re.compile(
    r"\b(?:can|may|could|free to|ok to|okay to|allowed to|good to|safe to)\s+(?:now\s+)?$"
)
# "keep 5 m from the reach stacker while it's lifting": when the rule applies, not what happens
_WHILE_IT = re.compile(r"\b(?:while|when|whenever|if)\s+(?:it'?s|it is|they'?re|they are)\b")
_MACHINE_LIFTS = re.compile(r"\b(lift\w*|hoist\w*|doing lifts|picking up boxes|slew\w*|swing\w*)\b")
_MACHINE_MOVES = re.compile(
    r"\b(operat\w*|working|moving|travel\w*|running|driv\w*|revers\w*|backing|shunting|"
    r"going round|coming and going|in and out|busy|in use)\b"
)
_CORNER_BLIND = re.compile(
    r"\bcorner\b[^,;.]{0,40}?\b(?:is|'s|are|gets)\s+(?:\w+\s+)?blind\b|"
    r"\bblind\s+(?:round|around)\b|"
    # what a blind corner is, told by what happens at it: someone comes out unseen from behind
    # a thing ("stepped out from behind B stack", "walked straight out from behind the cabin"),
    # people go round it blind, nothing can be seen round it
    r"\b(?:out|round|around) from behind\b|"
    r"\b(?:step|walk|come|came|pop|nip|jump|wander|pull)\w*\s+(?:straight\s+|right\s+|just\s+)?"
    r"out\s+(?:from|of nowhere|in front|round|around|blind)\b|"
    r"\b(?:round|around)\s+(?:it|them|the corner)\s+blind\b|"
    r"\b(?:no|zero)\s+(?:sight\s?lines?|line of sight|view)\s+(?:at|round|around|where|on|of)\b|"
    r"\bblind\s+(?:spot|end|bend|junction|exit|turn)s?\b"
)
_NOT_HAPPENING = re.compile(
    r"\b(?:not|no|n't|never|stopped|finished|done|over for|parked up|off for)\b"
)
# a negation right before a machine's work ("isn't running", "is not working")
_NOT_AT_WORK = re.compile(r"(?:\b(?:not|never|no longer)|n['’]t)\s+(?:\w+\s+)?$")
# A machine or a work said to have stopped, inside the words that name it.
_STOPPED = re.compile(rf"\b({_STOPPED_WORDS})\b")
# A crane's work said ended, right after its name ("crane's finished", "stood down for the day").
_CRANE_ENDED = re.compile(
    r"\W*"
    + _ENDING_LEAD
    + rf"(?:done|completed|(?:off|down) for the day|{_STOPPED_WORDS}|{_PUT_AWAY_WORDS})\b"
)
# Words before a thing whose change is awaited: "until the gantry has finished".
_AWAITED_LEAD = re.compile(
    r"\b(?:"
    + _UNTIL_SPELLINGS
    + r"|before|once|when|after|for|unless)\s+(?:the\s+|that\s+)?(?:\w+\s+)?$"
)
# Verbs whose object is a work that ended ("finished lifting", "completed the lifts").
_ENDING_LEMMAS = frozenset({"finish", "stop", "complete", "cease", "quit", "end", "halt"})
# A machine put away: no longer at work ("crane's parked up", "gantry stowed for the day").
_PUT_AWAY = re.compile(rf"\b({_PUT_AWAY_WORDS})\b")
# Hazards that are something working: a machine out of use is not doing them.
_ACTIVITIES = frozenset(
    {INTERO.CraneOperation, INTERO.VehicleTraffic, INTERO.HotWork, INTERO.OverheadLoad}
)
# A clause about what is planned rather than what is: its conditions are not there yet ("concrete
# pour booked for thurs", "new banksman on the yard from monday", "permit for the excavation").
_SCHEDULED = re.compile(
    r"\b(booked|scheduled|planned|due|(?:from|starting) (?:mon|tue|wed|thu|fri|sat|sun)\w*|"
    r"next (?:week|month)|will need|expir\w*|runs? out (?:on|at|by|this|next)|"
    # a work to come: "the laydown yard will be resurfaced over the weekend"
    r"(?:will|'ll|going to|gonna) be (?:\w+ly )?\w+ed|"
    # "open till tomorrow" is what is, until then
    r"(?<!till )(?<!until )(?<!til )(?<!by )(?:tomorrow|tmrw))\b"
)

# Localisation stated as what a sensor does: a positioning word with a word of trouble ("lidar
# blinded by the dust", "scanner can't find the walls") or of recovery ("pose is solid again").
_POSITIONING = re.compile(
    r"\b(gps|gnss|rtk|lidar|lidars|laser|scanner|scanners|slam|amcl|locali[sz]\w*|"
    r"pose|position(?:ing)?|odom\w*|map match\w*|scan match\w*|nav(?:igation)?|loc|locn)\b"
)
_POSITION_TROUBLE = re.compile(
    r"\b(lost|los(?:es|ing)|strug+l\w*|blind\w*|jump\w*|drift\w*|fail\w*|can'?t|cannot|"
    r"confus\w*|unreliable|poor|bad|weak|flaky|patchy|spotty|dropp?\w*|dead|black hole|"
    r"all over|wander\w*|useless|rubbish|garbage|junk|shocking|terrible|awful|hopeless|wrong|off|"
    r"jittery|jumpy|no fix|float\w*|"
    r"mess\w* up|playing up|acting up|not working|down|out)\b"
)
_POSITION_RECOVERY = re.compile(
    r"\b(back|solid|restored|recovered|fine|good|great|perfect|spot on|ok|okay|stable|locked|"
    r"returned|fixed|working again|sorted|normal\w*|reliable|"
    r"working (?:well|fine|ok|properly|really well|perfectly))\b"
)
# The robot not knowing where it is, without naming a sensor.
_LOST_ITSELF = re.compile(
    r"\b(?:(?:does ?n'?t|do ?n'?t|doesnt|dont|not|no idea|unsure|isn'?t sure) (?:\w+ )?"
    r"(?:know|sure|idea)? ?where (?:it|she|he|we) (?:is|are)|"
    r"thinks (?:it'?s|it is|its) (?:somewhere|elsewhere|some ?where else)|"
    r"(?:robot|bot|it)(?: is|'s|s)? (?:completely |totally )?lost\b(?! (?:time|the load))|"
    r"(?:lost|los(?:es|ing)) (?:itself|its way|its bearings)|"
    r"(?:keeps? |kept )?(?:getting|gets|got) lost\b|"
    # a position fix, or the positioning signal, lost
    r"(?:lost|los(?:es|ing)|no|can'?t get|cannot get|won'?t get|couldn'?t get|without|drops?) "
    r"(?:the |its |a |any |her )?(?:gps |gnss |rtk )?fix\b|"
    r"\bno (?:gps |gnss )?signal\b|\bsignal(?: is|'s)? (?:all over|lost|dropp\w*|weak|patchy|"
    r"bad|poor|rubbish|useless|jumping))"
)
# Nobody at a place: the absence of workers ("nobody left in the yard", "no one on the lane").
_NOBODY = re.compile(
    r"\b(nobody|no ?-?one|no people|no workers|no-body|deserted|empty of people|"
    # "everybody's cleared out", "everyone has gone home": all of them left
    r"(?:everybody|everyone|all the (?:lads|crew|workers|men|people))(?:'s| is| are| has| have)?"
    r" (?:\w+ )?(?:cleared out|cleared off|gone|left|knocked off|clocked off))\b"
)
# What may follow "nobody" when it says a place has no people: "nobody in the yard", "no one
# working there", "nobody's around", "no-one left on quay 3".
_NOBODY_THERE = re.compile(
    r"\s*(?:$|[,.;!]|(?:is|are|was|were|'s|s|should be|allowed|to be|at all)\b|"
    r"(?:in|on|at|of|from|inside|around|about|here|there|near|by|left|up|down|else)\b|\w+ing\b)"
)
# A negation as one token: "not", "n't", "never", "hasnt", "didnt".
_NOT = re.compile(
    r"^(?:not|n'?t|nt|never|(?:has|have|had|is|was|are|were|did|does|do|wo|ca|could|would)n'?t)$"
)
_CONDITION_CONF = 0.85
_FUZZY_CONF = 0.65


@dataclass(frozen=True, slots=True)
class Context:
    """What the record says about where and who, already grounded to IRIs where possible."""

    subject: str | None = None
    robot: str | None = None
    robot_id: str | None = None
    zone: str | None = None
    slowing: bool | None = None
    v_robot: float | None = None


def robot_iri(robot_id: str, lexicon: Lexicon | None = None) -> str:
    """The robot's IRI in the store, or ``<https://w3id.org/intero/robot/ID>`` when unknown."""
    if lexicon is not None:
        entry = lexicon.robot(robot_id)
        if entry is not None:
            return entry.iri
    safe = re.sub(r"[^A-Za-z0-9._~-]", "_", robot_id.strip())
    return f"{ROBOT_BASE}{safe}"


@dataclass
class _Clause:
    start: int  # token indices within doc
    end: int
    mentions: list[Mention]

    def text(self, doc: Any) -> str:
        return str(doc[self.start : self.end].text)


def _space_before(tok: Any) -> bool:
    """Whether whitespace precedes ``tok``."""
    return bool(tok.i == 0 or tok.doc[tok.i - 1].whitespace_ != "")


def _clause_bounds(sent: Any) -> list[tuple[int, int]]:
    bounds: list[tuple[int, int]] = []
    start = sent.start
    for tok in sent:
        cut = False
        if tok.text in (";", ",", ":", "!", "?", "(", ")", "-", "–", "/") and tok.i > start:
            # A slash or hyphen inside a word ("loading/unloading", "one-way") is no clause break.
            glued = tok.whitespace_ == "" and not _space_before(tok)
            cut = tok.text not in ("/", "-") or not glued
        elif (
            tok.lower_ in ("but", "though", "although", "however", "whereas", "so")
            and tok.i > start
        ) or (
            tok.lower_ in ("and", "&", "plus")
            and tok.i > start
            and tok.head.pos_ in ("VERB", "AUX", "ADJ")
            and tok.i + 1 < sent.end
            and tok.nbor(1).pos_ not in ("ADJ",)
        ):
            cut = True
        if cut:
            if tok.i > start:
                bounds.append((start, tok.i))
            start = tok.i + 1
    if start < sent.end:
        bounds.append((start, sent.end))
    return bounds or [(sent.start, sent.end)]


class RationaleExtractor:
    """Extracts :class:`~nlp.facts.Fact` from rationale text.

    Parameters
    ----------
    nlp
        A spaCy ``Language`` with a dependency parser (see :func:`nlp.language.load_language`).
    lexicon
        Names of terrain and hazard kinds, zones, obstacles, robots, objects and tasks.
    keep_other
        Also keep ``other`` facts from OpenIE clauses that name a known place or robot.
    """

    def __init__(
        self,
        nlp: Any,
        lexicon: Lexicon,
        *,
        keep_other: bool = True,
        semantic: SemanticModel | str | None = "default",
        proposal_threshold: float = DEFAULT_PROPOSAL_THRESHOLD,
        note_probability: float = DEFAULT_NOTE_PROBABILITY,
        scope: str | None = None,
    ) -> None:
        self.nlp = nlp
        self.lexicon = lexicon
        self.keep_other = keep_other
        self._matcher = DomainMatcher(nlp, lexicon)
        self.semantic = _semantic_model(semantic)
        self._resolver = PlaceResolver(
            lexicon, semantic=self.semantic, described=described_as(nlp, lexicon.entries)
        )
        self._proposer = (
            ConditionProposer(self.semantic, lexicon, threshold=proposal_threshold)
            if self.semantic is not None
            else None
        )
        self._notes = (
            NoteClassifier(self.semantic, min_probability=note_probability)
            if self.semantic is not None
            else None
        )
        sites = [e.site for e in lexicon.entries if e.site]
        self.scope = scope or (max(set(sites), key=sites.count) if sites else None)
        vocab = {w for e in lexicon.entries for p in e.phrases for w in p.split()}
        # words that end a condition are cues too ("fog's cleaerd"); short ones ("set", "over")
        # would correct too much
        cues = set(_CUE_WORDS) | {w for w in _CLEARING if len(w) >= 5} | set(_DAYS)
        # English words the model knows, and its function words ("than" is no typo of "thank")
        known = known_words(nlp) | frozenset(nlp.Defaults.stop_words)
        # the rules' own words: "no longr", "closd", "emmpty" (English words, not stems)
        cues |= {w for w in _pattern_words() if w in known or inflection_of_known(w, known)}
        vocab |= cues
        alone = {p for e in lexicon.entries for p in e.phrases if " " not in p} | cues
        self._typos = TypoCorrector(vocab, known, standalone=alone)
        self._note_places: list[Mention] = []  # the places the note being read names
        self._unresolved_words: dict[str, str] = {}  # the words of its places the site lacks

    # -- public --------------------------------------------------------------------------------

    def context_for(self, record: RationaleRecord, *, subject: str | None = None) -> Context:
        """The :class:`Context` of ``record`` (its zone, robot and override direction)."""
        zone = None
        if record.zone:
            entry = self.lexicon.resolve_zone(record.zone)
            zone = entry.iri if entry else (record.zone if "://" in record.zone else None)
        slowing = None
        if record.v_human is not None and record.v_human != 0:
            slowing = record.v_human < 0
        return Context(
            subject=subject or zone,
            robot=robot_iri(record.robot, self.lexicon) if record.robot else None,
            robot_id=record.robot,
            zone=zone,
            slowing=slowing,
            v_robot=record.v_robot,
        )

    def context_for_robot(self, robot_id: str | None) -> Context:
        """A :class:`Context` naming only the robot the text is about."""
        if not robot_id:
            return Context()
        return Context(robot=robot_iri(robot_id, self.lexicon), robot_id=robot_id)

    def extract(self, text: str, context: Context | None = None) -> Extraction:
        """The facts of one text (see the module docstring).

        Raises
        ------
        nlp.errors.RationaleInputError
            When ``text`` is empty or longer than :data:`~nlp.records.MAX_TEXT_CHARS`.
        """
        check_text(text)
        fixed = self._typos.correct(text)
        return self._finish(fixed, self._extract_doc(self.nlp(fixed.text), context or Context()))

    def extract_many(
        self, items: Iterable[tuple[str, Context | None]], *, batch_size: int = 64
    ) -> list[Extraction]:
        """Like :meth:`extract` for many texts, parsed in batches (faster)."""
        pairs = list(items)
        for text, _ in pairs:
            check_text(text)
        fixed = [self._typos.correct(t) for t, _ in pairs]
        docs = list(self.nlp.pipe((f.text for f in fixed), batch_size=batch_size))
        self._prewarm(docs)
        # every doc up to the learned layer, its clauses embedded in one call, then the rest
        steps = [self._steps(d, c or Context()) for d, (_, c) in zip(docs, pairs, strict=True)]
        done: list[Extraction | None] = [None] * len(steps)
        wanted: list[str] = []
        for i, step in enumerate(steps):
            try:
                wanted += next(step)
            except StopIteration as stop:
                done[i] = stop.value
        if self.semantic is not None and wanted:
            self.semantic.encode(wanted)
        for i, step in enumerate(steps):
            while done[i] is None:
                try:
                    next(step)
                except StopIteration as stop:
                    done[i] = stop.value
        return [self._finish(f, e) for f, e in zip(fixed, done, strict=True) if e is not None]

    def _prewarm(self, docs: Sequence[Any]) -> None:
        """Embed the noun chunks of a batch whose place the names alone leave in doubt, at once
        (the model caches them): one batched call instead of one per text."""
        if self.semantic is None:
            return
        texts: list[str] = []
        for doc in docs:
            for chunk in doc.noun_chunks:
                start, end = _place_span(doc, chunk)
                if start < end:
                    query = self._resolver.embedding_query(doc[start:end].text)
                    if query is not None:
                        texts.append(query)
        self.semantic.encode(texts)

    def _finish(self, fixed: Corrected, extraction: Extraction) -> Extraction:
        """Spans back into the text as typed; the learned layer's proposals for what is left."""
        if fixed.text == fixed.original:
            return extraction
        facts = tuple(
            replace(
                f,
                span=(
                    fixed.to_original(f.span[0]),
                    max(fixed.to_original(f.span[0]) + 1, fixed.to_original(f.span[1])),
                ),
            )
            for f in extraction.facts
        )
        return Extraction(text=fixed.original, facts=facts, reason=extraction.reason)

    # -- the rules ------------------------------------------------------------------------------

    def _extract_doc(self, doc: Any, ctx: Context) -> Extraction:
        steps = self._steps(doc, ctx)
        try:
            while True:
                next(steps)
        except StopIteration as done:
            result: Extraction = done.value
            return result

    def _steps(self, doc: Any, ctx: Context) -> Generator[list[str], None, Extraction]:
        """The extraction of one doc, pausing once to yield the clause texts the learned layer
        will embed (so that a batch embeds all of its texts in one call)."""
        self._doc = doc
        text = doc.text
        found = self._matcher.mentions(doc)
        # condition words the rules read as something else ("two way traffic", "the brickies'
        # sand"): no condition, and their clauses are read, the learned layer does not read them
        # again
        payload = [m.span() for m in _PAYLOAD.finditer(text.lower())]  # the robot's own load
        other = [
            m
            for m in found
            if _speaker_or_owner(doc, m)
            or _rule_traffic(doc, m)
            or (m.iri == INTERO.OverheadLoad and any(a <= doc[m.start].idx < b for a, b in payload))
        ]
        kept, sinking = _sinking_in(doc, [m for m in _in_context(doc, found) if m not in other])
        read_as_other = [
            (doc[m.start].idx, doc[m.end - 1].idx + len(doc[m.end - 1])) for m in (*other, *sinking)
        ] + payload
        mentions, unresolved = self._with_places(doc, kept)
        note_places = [m for m in mentions if m.kind in PLACE_KINDS]
        self._note_places = note_places
        # the words of the places the site lacks (a wait for one carries them, below)
        place_words = {m.iri: m.text for m in note_places if m.kind == "place" and m.iri}
        self._unresolved_words = place_words
        facts: list[Fact] = []
        quantities = _with_bare_clearances(text, find_quantities(text))
        used_q: set[int] = set()
        called_off: list[tuple[int, int]] = []  # the words calling a wait off
        for sent in doc.sents:
            sent_mentions = [m for m in mentions if sent.start <= m.start < sent.end]
            clauses = [
                _Clause(s, e, [m for m in sent_mentions if s <= m.start < e])
                for s, e in _clause_bounds(sent)
            ]
            sent_places = [m for m in sent_mentions if m.kind in PLACE_KINDS]
            for ci, clause in enumerate(clauses):
                facts.extend(
                    self._clause_facts(
                        doc, clauses, ci, clause, sent_places, ctx, quantities, used_q
                    )
                )
            sequence = _bounded_rule(
                facts, self._sequence_facts(doc, sent, sent_mentions, ctx), sent
            )
            if sequence and not sent_mentions and any(f.precondition for f in facts):
                sequence = []  # "... amr1 is still in the corridor. After it's out you can go."
            sequence, cue = self._wait_over(doc, sent, sent_mentions, ctx, sequence)
            if cue is not None:
                called_off.append(cue)
            if sequence:
                facts = _explained_by_sequence(facts, sequence, doc, sent, sent_mentions)
            facts.extend(sequence)
            facts = self._preference_contrasts(doc, sent, sent_places, facts, ctx)
            until = _until_time(sent.text)
            if until is not None:
                facts = [
                    replace(f, until=until) if sent.start_char <= f.span[0] < sent.end_char else f
                    for f in facts
                ]
        spans = clauses_of(doc, mentions)  # read once: every pass below walks them
        facts = self._named_condition_ended(doc, spans, _fine_now(doc, spans, facts))
        facts = _another_way(doc, facts)
        facts.extend(self._speed_words(doc, ctx, spans, quantities, facts))
        facts.extend(self._cue_conditions(doc, spans, facts, ctx))
        # a note no rule read, without a word of the notes' rules: the learned layer decides
        ask_note = bool(
            self._notes is not None
            and self.keep_other
            and not facts
            and not _NOTE_CUES.search(text)
        )
        if self._proposer is not None:
            todo = self._proposal_todo(doc, spans, facts, read_as_other)
            yield [t[2] for t in todo] + ([text.lower()] if ask_note else [])
            self._doc = doc  # other docs of the batch ran meanwhile
            self._note_places = note_places
            self._unresolved_words = place_words
            facts.extend(self._proposals(doc, todo, facts, ctx))
        if facts and self.keep_other:
            facts = _without_planned(doc, facts)  # what is planned, not what is: a note, below
        if not facts and self.keep_other:
            learned = self._notes.keeps(text) if ask_note and self._notes is not None else None
            facts.extend(self._other_facts(doc, mentions, ctx, learned=learned))
        elif self.keep_other:
            facts = self._planned_beside(
                doc,
                spans,
                self._called_off(doc, spans, self._faults_beside(doc, spans, facts, ctx), ctx),
                ctx,
            )
        facts = _carried_places(doc, facts, note_places, ctx)
        facts = _coordinated_places(doc, facts, note_places)
        # a wait for a place the site does not model carries that place's words
        facts = [
            replace(
                f,
                place_unresolved=True,
                candidates=unresolved[f.subject],
                confidence=round(max(0.05, f.confidence - 0.15), 3),
            )
            if f.subject in unresolved
            else replace(
                f,
                place_unresolved=True,
                candidates=unresolved[_gated(f)],
                zone_label=f.zone_label or place_words.get(_gated(f)),
            )
            if _gated(f) in unresolved
            else f
            for f in facts
        ]
        # the words calling a wait off name nothing ("hold lifted" is no load)
        facts = [
            f
            for f in facts
            if f.category == "task_sequence" or not any(a <= f.span[0] < b for a, b in called_off)
        ]
        # without what another fact of the note explains
        facts = _incidental_vehicles(doc, _accounted(_agents(doc, facts)))
        facts = _awaited_absence(_nobody_doing(doc, facts))
        facts = _placed_once(_dry_beside_ended_wet(doc, self._slopes_of_ramps(facts)))
        facts = _dedupe([self._evidence(f, ctx, text) for f in facts])
        reason = None if facts else _no_fact_reason(doc, mentions)
        return Extraction(text=text, facts=tuple(facts), reason=reason)

    def _named_before(self, doc: Any, start: int, end: int, mentions: list[Mention]) -> Any:
        """The zone (a :class:`LexEntry`) that "the" and one noun at ``doc[start:end]`` refer
        back to: the one place named before it in the note whose name has that noun for its
        head ("Quay 3 ... on the quay", "the office lane ... the north end of the lane").
        ``None`` when the words are more than that noun, or no place or two places fit."""
        while start < end and doc[start].lower_ in ("the", "that"):
            start += 1
        if end - start != 1 or start == 0 or doc[start - 1].lower_ not in ("the", "that"):
            return None
        noun = doc[start].lemma_.lower()
        if doc[start].pos_ != "NOUN":
            return None
        fits = {}
        for m in mentions:
            entry = self.lexicon.get(m.iri or "") if m.end <= start - 1 else None
            if entry is None or entry.kind not in ("zone", "obstacle"):
                continue
            heads = {name_head(p) for p in (*entry.phrases, doc[m.start : m.end].text.lower())}
            if noun in heads:
                fits[entry.iri] = entry
        return next(iter(fits.values())) if len(fits) == 1 else None

    def _slopes_of_ramps(self, facts: list[Fact]) -> list[Fact]:
        """A slope said of a zone declared a ramp (``intero:hasTerrain intero:Ramp``) is that
        ramp's ("the ramp's steeper than it looks"): the built ramp, not naturally sloping
        ground."""
        out = []
        for f in facts:
            entry = self.lexicon.get(f.subject or "") if f.object == INTERO.Slope else None
            if entry is not None and str(INTERO.Ramp) in entry.terrain:
                f = replace(f, object=INTERO.Ramp)
            out.append(f)
        return out

    # places named by meaning, and places the site does not model
    def _with_places(
        self, doc: Any, mentions: list[Mention]
    ) -> tuple[list[Mention], dict[str, tuple[str, ...]]]:
        """Mentions plus the places the lexicon's phrases missed: linked to a zone by meaning
        (:class:`nlp.places.PlaceResolver`), else kept as unresolved places (``kind`` "place",
        IRI from :func:`nlp.storage.place_iri`). Returns the unresolved IRIs with candidates."""
        # mentions read again in their sentence, one pass after another
        for read in (
            self._new_things,
            _not_addressed,
            _debris_of_kind,
            _poured_places,
            self._hazards_entered,
        ):
            mentions = read(doc, mentions)
        taken: set[int] = set()
        for m in mentions:
            if m.kind in (*PLACE_KINDS, "robot", "task"):
                taken.update(range(m.start, m.end))
        conditions = {
            i
            for m in mentions
            if m.kind in ("terrain", "hazard", "object")
            for i in range(m.start, m.end)
        }
        for q in find_quantities(doc.text):
            span = doc.char_span(q.start, q.end, alignment_mode="expand")
            if span is not None:
                taken.update(range(span.start, span.end))  # "1 m clearance" is no place
        lowered = doc.text.lower()
        said = [
            *_FAULT.finditer(lowered),  # "out of service"
            *(m for _, p in (*_RULE_TYPES, *_MANOEUVRES) for m in p.finditer(lowered)),
            *_SPEED_WORD_LIMIT.finditer(doc.text),  # "speed 0.5 on pier road", "max 0.3"
            *self._NUMBER_THEN_MAX.finditer(doc.text),  # "0.3 limit"
            *_AVOID_IT.finditer(lowered),  # "route round it": the place is the one named before
        ]
        for cue in said:
            span = doc.char_span(cue.start(), cue.end(), alignment_mode="expand")
            if span is not None:
                taken.update(range(span.start, span.end))  # a rule's or a limit's words: no place
        for cue in _KEEP_OUT.finditer(lowered):
            word = re.match(r"(?:no )?(?:entry|access|entering|going in|go)\b", cue.group(0))
            span = doc.char_span(cue.start(), cue.start() + word.end()) if word else None
            if span is not None:
                taken.update(range(span.start, span.end))  # "access to the dig is forbidden"
        out = list(mentions)
        unresolved: dict[str, tuple[str, ...]] = {}
        chunks = _place_chunks(doc)
        used: set[int] = set()
        for k, chunk in enumerate(chunks):
            start, end = _place_span(doc, chunk)
            inside = [
                m
                for m in out
                if m.kind in PLACE_KINDS
                and min(start, chunk.start) <= m.start
                and m.end < end
                and not m.fuzzy
            ]
            if len(inside) == 1 and not any(i in used for i in range(start, end)):
                # "the block pile": a name ("the block") inside a longer one that fits better
                whole = self._resolver.resolve(doc[start:end].text)
                if whole.iri is not None and whole.iri != inside[0].iri and whole.score >= 0.9:
                    entry = self.lexicon.get(whole.iri)
                    kind = entry.kind if entry is not None else "zone"
                    out.remove(inside[0])
                    first = min(start, inside[0].start)
                    out.append(Mention(first, end, kind, whole.iri, doc[first:end].text, True))
                    used.update(range(first, end))
                    continue
            if start >= end or any(i in taken or i in used for i in range(start, end)):
                continue
            root = chunk.root if start <= chunk.root.i < end else doc[start:end].root
            if root.i in conditions or root.pos_ == "PRON" or root.lower_ in _TIME_WORDS:
                continue
            if chunk.start > 0 and _obstructed_by(doc[chunk.start - 1]):
                continue  # "narrowed by the barriers", "blocked by a pallet jack": what did it
            if root.lower_ in _STATE_NOUNS or (
                root.lower_ == "hold"
                and start == root.i
                and start > 0
                and doc[start - 1].lower_ == "on"
            ):
                continue  # "in progress", "at the moment", "in use", "on hold": a state or a time
            if root.lemma_.lower() in _ROBOT_NOUNS:
                continue  # "too narrow for two robots", "clear of other bots": robots, no place
            if root.lower_ in _WHOLE_SITE and (
                start == root.i or any(t.lower_ in ("whole", "entire", "all") for t in chunk)
            ):
                continue  # "1 m/s max on the whole terminal", "across the site": everywhere
            if root.lower_ in ("shop", "place") and re.search(
                r"\ball over (?:the )?$", doc.text[: doc[chunk.start].idx].lower()
            ):
                continue  # "offcuts all over the shop": everywhere, no place
            if root.lemma_.lower() in _ROBOT_PARTS and start == root.i:
                continue  # "straight into the cameras", "under the wheel": the robot's own parts
            if root.lemma_.lower() in _PERSON_NOUNS and start == root.i:
                continue  # "waiting on the surveyor": a person, no place
            if root.lower_ in _HERE_NOUNS and any(
                t.lower_ in ("this", "its", "current", "present") for t in chunk
            ):
                continue  # "at this location", "at its current position": the record's place
            if (
                root.lower_ in _HERE_NOUNS | _AREA_NOUNS
                and any(t.lower_ in ("that", "same", "said") for t in chunk)
                and any(m.kind in PLACE_KINDS and m.end <= start for m in out)
            ):
                continue  # "within that zone": the place named before (see _carried_places)
            if root.lower_ in _PART_WORDS and any(
                m.kind in ("zone", "obstacle") and m.end in (start, chunk.start) for m in out
            ):
                continue  # "block A entrance" (parsed "block" + "A entrance"): the zone's part
            # "gate one is shut": a name with its number, no "one" standing for a place
            sign = 1 if root.i > 0 and doc[root.i - 1].lower_ in ("#", "no", "no.", "nr") else 0
            numbered = root.pos_ == "NUM" and any(
                c.dep_ in ("compound", "nmod")
                and c.i == root.i - 1 - sign
                and c.lower_ not in _WHICH_ONE
                for c in root.children
            )
            if (
                root.lower_ != "one"
                and not numbered
                and (root.like_num or all(t.like_num or t.is_punct for t in doc[start:end]))
            ):
                continue
            if (
                root.lower_ == "one"
                and not numbered
                and (
                    start == root.i
                    or not any(m.kind in PLACE_KINDS and m.end <= start for m in out)
                )
            ):
                continue  # "send this one down": which one is not said, no place
            words = doc[start:end].text
            if root.lower_ == "one" and start < root.i and not numbered:
                # "the south track, the north one is closed": the north track ("the preferred
                # one" distinguishes no place: a word of which one is needed)
                before = [m for m in out if m.kind in PLACE_KINDS and m.end <= start]
                if not before or not any(t.lower_ in _WHICH_ONE for t in doc[start : root.i]):
                    continue
                noun = doc[before[-1].start : before[-1].end].root.text
                words = f"{doc[start : root.i].text} {noun}"
                anaphor = True
            else:
                anaphor = False
            nxt = chunks[k + 1] if k + 1 < len(chunks) else None
            part_of = root.lower_ in _PART_WORDS and end < len(doc) and doc[end].lower_ == "of"
            if part_of and any(
                m.kind in PLACE_KINDS and end < m.start <= end + 2 for m in mentions
            ):
                continue  # "the far end of the laydown": the laydown, named after "of"
            if part_of:
                # "the edge of the hole": the place is the whole; the words after "of" (the
                # parser may not see a noun chunk there: "the laydown")
                n_end = end + 1
                while (
                    n_end < len(doc)
                    and n_end - end <= 5
                    and not doc[n_end].is_punct
                    and doc[n_end].pos_ not in ("ADP", "CCONJ", "SCONJ", "AUX", "PRON")
                    and n_end not in taken
                ):
                    n_end += 1
                whole = self._named_before(doc, end + 1, n_end, out)
                part = PlaceMatch(None, 0.0)
                if whole is not None:
                    part = PlaceMatch(whole.iri, 1.0)
                elif n_end > end + 1:
                    part = self._resolver.resolve(doc[end + 1 : n_end].text)
                elif n_end < len(doc) and doc[n_end].lower_ in ("it", "them", "that"):
                    # "the south edge of it": of the place named last, not one locating it
                    # ("the storage yard by the back gate ... the south edge of it")
                    before = [m for m in out if m.kind in ("zone", "obstacle") and m.end <= start]
                    before = [m for m in before if not _locating(doc, m)] or before
                    if before and before[-1].iri is not None:
                        part, n_end = PlaceMatch(before[-1].iri, 1.0), n_end + 1
                if part.iri is not None:
                    entry = self.lexicon.get(part.iri)
                    kind = entry.kind if entry is not None else "zone"
                    out.append(Mention(start, n_end, kind, part.iri, doc[start:n_end].text, True))
                    used.update(range(start, n_end))
                    continue
            if (
                end < len(doc)
                and doc[end].lower_ in ("here", "there")
                and len(normalise_place(words).split()) == 1
            ):
                continue  # "across the track here": the track the robot is on, its own place
            named = self._named_before(doc, start, end, out)
            if named is not None:
                # "Quay 3 is busy ... give way on the quay": the quay named before
                out.append(Mention(start, end, named.kind, named.iri, words, fuzzy=True))
                used.update(range(start, end))
                continue
            match = self._resolver.resolve(words)
            if match.iri is not None:
                entry = self.lexicon.get(match.iri)
                kind = entry.kind if entry is not None else "zone"
                out.append(Mention(start, end, kind, match.iri, words, fuzzy=True))
                used.update(range(start, end))
                continue
            inner = [m for m in out if m.kind in ("terrain", "hazard") and start <= m.start < end]
            if inner and not match.candidates:
                # "the ice plant": a condition word naming what a place is, not a condition there
                if not all(
                    doc[i].dep_ in ("compound", "amod") and doc[i].head.i == root.i
                    for m in inner
                    for i in range(m.start, m.end)
                ) or not self._place_like(doc, start, end, set()):
                    continue  # "loose gravel", "slippy steel plates": a condition, not a place
                out = [m for m in out if m not in inner]
            # "the route past the tool store": a route named by a landmark is one place
            nxt = chunks[k + 1] if k + 1 < len(chunks) else None
            landmark = (
                root.lower_ in _PATH_HEADS
                and not (end < len(doc) and _obstructed_by(doc[end]))  # "blocked ... by a jack"
                and not (start > 0 and doc[start - 1].lemma_.lower() in ("give", "of", "one"))
                and nxt is not None
                and (
                    (nxt.start == end + 1 and doc[end].lower_ in _LOCATIVE | {"to"})
                    or (nxt.start == end + 2 and doc[end : end + 2].text.lower() == "next to")
                )
            )
            if _names_no_place(root) or not (
                anaphor
                or landmark
                or match.candidates
                or self._place_like(doc, start, end, conditions)
            ):
                continue
            if landmark and nxt is not None:
                n_start, n_end = _place_span(doc, nxt)
                end = max(end, n_end)
                words = doc[start:end].text
                n_root = doc[n_start:n_end].root
                out = [
                    m
                    for m in out
                    if not (
                        m.kind in ("terrain", "hazard")
                        and n_start <= m.start < n_end
                        and all(
                            i != n_root.i
                            and (doc[i].head.i == n_root.i or doc[i].dep_ in ("compound", "amod"))
                            for i in range(m.start, m.end)
                        )
                    )
                ]
            if only_directions(words):
                continue  # "go round by the south": a way to head, no place
            iri = str(place_iri(_place_words(words), scope=self.scope))
            unresolved[iri] = match.candidates
            out.append(Mention(start, end, "place", iri, _place_words(words)))
            if anaphor:
                used.update(range(start, end))
                continue
            used.update(range(start, end))
        out.sort(key=lambda m: m.start)
        # "the bunker hose on quay 3", "the doorway of the new build", "the kerb on customs lane":
        # a thing no zone matched, inside a zone named right after it, is a feature of that zone
        # (not "the path by the welfare cabin": a way named by a landmark is a place of its own)
        for m in [m for m in out if m.kind == "place"]:
            if m.end >= len(doc) or doc[m.end].lower_ not in _CONTAINING:
                continue
            if doc[m.start : m.end].root.lower_ in _PATH_HEADS:
                continue
            if any(z.kind in ("zone", "obstacle") and m.end < z.start <= m.end + 3 for z in out):
                out.remove(m)
                unresolved.pop(m.iri or "", None)
        out = self._conditions_by_landmarks(doc, self._beside_landmarks(doc, out, unresolved))
        return self._parts_of_wholes(doc, out, unresolved), unresolved

    def _hazards_entered(self, doc: Any, mentions: list[Mention]) -> list[Mention]:
        """A hazard named as where robots must not go is the zone it names ("no robots in the
        dig", "keep out of the basement dig", "nothing goes into the excavation": the excavation
        zone, entry forbidden; no hazard said there), when the site has a zone of those words."""
        out = []
        for m in mentions:
            zone = self._avoided_zone(doc, m)
            if zone is not None:
                out.append(zone)
                continue
            if m.kind != "hazard" or not _KEEP_OUT.search(doc[m.start].sent.text.lower()):
                out.append(m)
                continue
            # the zone may be named inside the hazard's words ("out of the basement dig")
            inner = [
                z
                for z in mentions
                if z.kind in ("zone", "obstacle") and m.start < z.start and z.end == m.end
            ]
            i = (inner[0].start if inner else m.start) - 1
            while i >= 0 and (doc[i].pos_ in ("DET", "ADJ") or doc[i].lower_ in ("the", "that")):
                i -= 1
            entered = i >= 0 and (
                doc[i].lower_ in ("in", "into", "inside", "within")
                or (i > 0 and doc[i - 1 : i + 1].text.lower() == "out of")
                # "keep out the dig": "of" left out
                or (
                    i > 0
                    and doc[i].lower_ == "out"
                    and doc[i - 1].lemma_.lower() in ("keep", "stay")
                )
            )
            if entered and inner:
                continue  # the zone is its own mention already
            if entered:
                m = self._zone_named(doc, i + 1, m) or m
            out.append(m)
        return out

    def _zone_named(
        self, doc: Any, start: int, m: Mention, kinds: tuple[str, ...] = ("zone", "obstacle")
    ) -> Mention | None:
        """``m`` as the zone (or obstacle) the words from ``start`` to its end name, when the
        site has one of those words and ``kinds``."""
        match = self._resolver.resolve(doc[start : m.end].text)
        entry = self.lexicon.get(match.iri) if match.iri else None
        if entry is None or entry.kind not in kinds:
            return None
        return Mention(m.start, m.end, entry.kind, entry.iri, m.text, fuzzy=True)

    def _new_things(self, doc: Any, mentions: list[Mention]) -> list[Mention]:
        """A zone's name said with "a" or "another" is a thing of that kind, not the zone ("they've
        knocked up a ply ramp into the work area": a ramp there, not the site's ramp), when the
        words also name a condition."""
        out = []
        for m in mentions:
            i = m.start - 1
            while i >= 0 and m.start - i <= 3 and doc[i].pos_ in ("ADJ", "NOUN", "PROPN"):
                i -= 1  # "a ply ramp", "a new timber ramp"
            kinds = [
                e
                for e in self.lexicon.lookup(m.text, "terrain", "hazard")
                if m.kind == "zone" and i >= 0 and doc[i].lower_ in ("a", "an", "another")
            ]
            if kinds:
                m = Mention(m.start, m.end, kinds[0].kind, kinds[0].iri, m.text)
            out.append(m)
        return out

    def _conditions_by_landmarks(self, doc: Any, mentions: list[Mention]) -> list[Mention]:
        """``mentions`` with a landmark that locates a ground condition's zone standing for it:
        "the mud patch by the dig", "the loose gravel next to the ramp" are the muddy area and
        the loose-gravel patch (zones named by the condition's words, beside the landmark on the
        grid map), not the dig or the ramp. Ground only: a hazard beside a way is a hazard of
        that way ("the dig next to the west pathway is widening")."""
        out = list(mentions)
        for m in mentions:
            if m.kind != "terrain":
                continue
            i = m.end
            if i < len(doc) and doc[i].lower_ in _AREA_NOUNS | {"patch"}:
                i += 1  # "the mud patch", "the gravel bit"
            lead = doc[i : i + 2].text.lower()
            if not re.match(r"(?:by|near|beside|alongside|behind|next to)\b", lead):
                continue
            landmark = next(
                (z for z in out if z.kind in ("zone", "obstacle") and i < z.start <= i + 4), None
            )
            zone = self._zone_named(doc, m.start, m, ("zone",))
            if (
                landmark is None
                or zone is None
                or zone.iri == landmark.iri
                or zone.iri not in self.lexicon.neighbours(landmark.iri or "")
            ):
                continue
            out[out.index(landmark)] = replace(landmark, kind=zone.kind, iri=zone.iri, fuzzy=True)
        return out

    def _avoided_zone(self, doc: Any, m: Mention) -> Mention | None:
        """A condition named as the way not to go is the zone of its words, when the site has
        one ("don't cut across the loose gravel", "stay off the soft ground"): the zone
        avoided, not the condition said to be there."""
        if m.kind not in ("terrain", "hazard"):
            return None
        sent = doc[m.start].sent
        # the few words just before it (an avoid phrase is short; Doc.text joins every token)
        lead = doc[max(sent.start, m.start - 8) : m.start].text.lower() + " "
        return (
            self._zone_named(doc, m.start, m, ("zone",)) if _AVOIDED_BEFORE.search(lead) else None
        )

    def _parts_of_wholes(
        self, doc: Any, mentions: list[Mention], unresolved: dict[str, tuple[str, ...]]
    ) -> list[Mention]:
        """A place named only by a part ("the west side", "the office door", "its legs", "the
        kerb") is that part of a place the note names (see :meth:`_whole_of`); with none named
        it stays a place of its own words."""
        out = list(mentions)
        for m in mentions:
            if not self._is_part(doc, m) or doc[m.start : m.end].root.i != m.end - 1:
                continue
            whole = self._whole_of(doc, m, out)
            if whole is not None:
                out[out.index(m)] = replace(m, kind=whole[0], iri=whole[1], fuzzy=True)
                unresolved.pop(m.iri or "", None)
        return out

    def _whole_of(self, doc: Any, m: Mention, mentions: list[Mention]) -> tuple[str, str] | None:
        """The kind and IRI of the place the part ``m`` is of: the one named right after "of" or
        "to" ("the legs of the lighting tower", unknown: none); for a machine's part the machine
        named before it, in a place's words or as at work ("the gantry's working berth 5, keep
        off its legs"); else the first place its sentence names before it (the sentence's
        topic), else the nearest after it, else the one place the note names; with no place
        named in its sentence, the zone a hazard's words before it name ("the dig's been
        backfilled on the west side")."""
        wholes = [
            z
            for z in mentions
            if z is not m and z.kind in ("zone", "obstacle", "place") and not self._is_part(doc, z)
        ]
        sent = doc[m.start].sent
        in_sent = [z for z in wholes if sent.start <= z.start < sent.end]
        if m.end < len(doc) and doc[m.end].lower_ in ("of", "to"):
            named = [z for z in in_sent if m.end < z.start <= m.end + 3]
            return (
                (named[0].kind, str(named[0].iri))
                if named
                else self._hazard_whole(doc, m, sent, mentions)
            )
        before = [z for z in in_sent if z.end <= m.start]
        if doc[m.start : m.end].root.lower_ in _MACHINE_PARTS:
            machines = [z for z in before if self._is_machine(z)]
            if machines:
                return machines[0].kind, str(machines[0].iri)
            said = doc[sent.start : m.start].text
            for e in self.lexicon.entries:
                if (_is_crane(e) or _is_plant(e)) and self._says_words_of(said, e.iri):
                    return e.kind, e.iri
        after = [z for z in in_sent if z.start >= m.end]
        if before or after:
            z = (before or after)[0]
            return z.kind, str(z.iri)
        if len({z.iri for z in wholes}) == 1:
            return wholes[0].kind, str(wholes[0].iri)
        return self._hazard_whole(doc, m, sent, mentions)

    def _hazard_whole(
        self, doc: Any, m: Mention, sent: Any, mentions: list[Mention]
    ) -> tuple[str, str] | None:
        """The zone the words of a hazard before the part ``m`` name, when its sentence names no
        other place."""
        if any(
            z is not m and sent.start <= z.start < sent.end and z.kind in PLACE_KINDS
            for z in mentions
        ):
            return None
        zone = self._zone_of_words(doc, [h for h in mentions if sent.start <= h.start < m.start])
        return (zone.kind, zone.iri) if zone is not None and zone.iri else None

    @staticmethod
    def _is_part(doc: Any, m: Mention) -> bool:
        root = doc[m.start : m.end].root
        return m.kind == "place" and root.lower_ in _PART_WORDS | _PART_ONLY_WORDS

    def _beside_landmarks(
        self, doc: Any, mentions: list[Mention], unresolved: dict[str, tuple[str, ...]]
    ) -> list[Mention]:
        """ "the lane by the bricks", "the corridor next to the office": a way (or gate) named by
        its kind alone and a landmark beside it is the one zone of that kind whose region touches
        the landmark's (the site's geometry); two that touch it are an ambiguity, none leaves the
        mention as it was. A way the site has one of ("the road"), named by a landmark the site
        does not know or one it does not touch, is a place of its own with that way as its
        candidate: which way is meant is not certain."""
        out = list(mentions)
        for m in [m for m in mentions if m.kind in ("zone", "place")]:
            span = doc[m.start : m.end]
            head = span.root
            if m.kind == "place":
                head = doc[m.start]
                while head.i + 1 < m.end and doc[head.i + 1].lower_ not in _BESIDE:
                    head = doc[head.i + 1]
            said = [t for t in doc[m.start : head.i + 1] if t.dep_ != "det" and not t.is_punct]
            kind_of = self._resolver.of_kind(head.text) if len(said) == 1 else frozenset()
            if not kind_of:
                continue  # "the east lane by the office": named already; "the van by the gate"
            k = head.i + 1
            if k < len(doc) and doc[k].lower_ == "next" and k + 1 < len(doc):
                k += 1  # "next to"
            if k >= len(doc) or doc[k].lower_ not in _BESIDE | {"to"}:
                continue
            if doc[k].lower_ == "to" and doc[k - 1].lower_ != "next":
                continue
            after = [
                z
                for z in out
                if z is not m and z.kind in ("zone", "obstacle", "place") and k < z.start <= k + 3
            ]
            if after and after[0].kind == "place":
                if m.kind == "zone" and head.lower_ in _PATH_HEADS:
                    # "the road outside the ice plant": a road, but not surely the one known
                    out = self._own_place(doc, m, after[0], out, unresolved)
                continue
            landmark = after[0] if after else None
            if landmark is not None:
                mark, last = landmark.iri, max(m.end, landmark.end)
            elif m.kind == "place" and k + 1 < m.end:
                # the landmark is inside the place's own words ("lane by the bricks")
                mark, last = self._resolver.resolve(doc[k + 1 : m.end].text).iri, m.end
            else:
                continue
            if mark is None or not self.lexicon.touching:
                continue
            fits = sorted(z for z in self.lexicon.neighbours(mark) if z in kind_of and z != mark)
            if len(fits) > 1 and m.kind == "place":
                unresolved[m.iri or ""] = tuple(fits)  # reported, never guessed
            if (
                not fits
                and landmark is not None
                and m.kind == "zone"
                and head.lower_ in _PATH_HEADS
                and m.iri not in self.lexicon.neighbours(mark)
            ):
                out = self._own_place(doc, m, landmark, out, unresolved)  # it does not touch
            if len(fits) != 1:
                continue
            out = [z for z in out if z is not m and z is not landmark]
            out.append(Mention(m.start, last, "zone", fits[0], doc[m.start : last].text, True))
            if m.kind == "place":
                unresolved.pop(m.iri or "", None)
        out.sort(key=lambda z: z.start)
        return out

    def _own_place(
        self,
        doc: Any,
        way: Mention,
        landmark: Mention,
        out: list[Mention],
        unresolved: dict[str, tuple[str, ...]],
    ) -> list[Mention]:
        """``way`` and its ``landmark`` as one unresolved place, ``way``'s zone its candidate."""
        last = max(way.end, landmark.end)
        words = _place_words(doc[way.start : last].text)
        iri = str(place_iri(words, scope=self.scope))
        unresolved.pop(landmark.iri or "", None)
        unresolved[iri] = (way.iri,) if way.iri else ()
        kept = [z for z in out if z is not way and z is not landmark]
        return [*kept, Mention(way.start, last, "place", iri, words)]

    def _place_like(self, doc: Any, start: int, end: int, conditions: set[int]) -> bool:
        """Whether words no zone matched still name a place: the object of a locating
        preposition or of a route verb, or a named or numbered subject ("berth 4 is ...")."""
        span = doc[start:end]
        root = span.root
        modified = len([t for t in span if not t.is_punct]) >= 2
        tagged = any(t.like_num or (len(t.text) == 1 and t.text.isupper()) for t in span)
        if root.lower_ in _GENERIC_PLACE and not modified:
            return False
        if _names_no_place(root):
            return False
        if len(span) == 1 and len(span.text) == 1:
            return False  # "E-stop on amr2 sticks": a letter alone names nothing
        if all(t.lower_ in _SIDE_WORDS for t in span if t.pos_ != "DET"):
            return False  # "the right side is for trucks": a side of the way, not a place
        if end < len(doc) and doc[end].lower_ in ("here", "there") and not tagged:
            return False
        if any(t.pos_ == "PROPN" and t.lower_ in ("gps", "lidar") for t in span):
            return False
        head = root.head
        if _after_locative(doc, start):
            return True  # by the words, when the parse misreads "round" as a verb
        if root.dep_ == "pobj" and head.lower_ == "of" and head.head.lower_ in _OF_PLACE:
            return True  # "keep out of the paint store", "in front of the canteen"
        if root.dep_ == "pobj" and head.lower_ in _LOCATIVE | {"to"}:
            return head.lower_ != "to" or head.head.lemma_.lower() in _TO_PLACE
        if root.dep_ in ("dobj",) and head.lemma_.lower() in _ROUTE_VERBS:
            return root.lower_ not in _IDIOM_OBJECTS  # "take care", "take a break"
        if (
            root.dep_ in ("dative", "dobj")
            and head.lemma_.lower() == "give"
            and any(c.lower_ == "miss" and c.i >= end for c in head.children)
        ):
            return True  # "give the road by the chandlery a miss"
        if (
            root.dep_ in ("conj", "appos")
            and modified
            and head.dep_ == "dobj"
            and head.head.lemma_.lower() in _ROUTE_VERBS
            and any(
                t.lower_ in ("not", "never", "nor")
                for t in doc[max(0, start - 3) : start]
                if all(u.pos_ == "DET" for u in doc[t.i + 1 : start])
            )
        ):
            return True  # "take the lane behind the cabins, not the north strip"
        if root.dep_ in ("nsubj", "nsubjpass", "ROOT", "compound"):
            if tagged:
                return True  # "berth 4 is one way", "stack A closed off"
            # "fish market floor is slippery": the subject of a condition's copula; "the north
            # strip is clear", "the river track's quicker": of a way's state
            # ("slipway is slimy": one word will do for a condition, not for a state); "the
            # tool store has mud": of what a place has
            if (
                modified
                and root.dep_ in ("nsubj", "nsubjpass")
                and (
                    head.lemma_.lower() in _SURFACE_WORK
                    or any(
                        c.lemma_.lower() in _SURFACE_WORK and c.pos_ == "VERB"
                        for c in head.children
                    )
                )
            ):
                return True  # "reefer row is swept clean", "the back lane's been gritted"
            if root.dep_ != "nsubj" or head.lemma_ not in ("be", "have"):
                return False
            said = ("acomp", "attr") if head.lemma_ == "be" else ("dobj",)
            has_condition = any(
                t.i in conditions for c in head.children if c.dep_ in said for t in c.subtree
            )
            noun = root.pos_ in ("NOUN", "PROPN") and root.lower_ not in _NO_SUBJECT_PLACE
            if head.lemma_ == "have":
                return has_condition and (modified or noun)
            return (noun and has_condition) or (
                modified
                and (
                    any(t.i in conditions for t in head.subtree if not start <= t.i < end)
                    or any(c.dep_ == "acomp" and c.lower_ in _WAY_STATES for c in head.children)
                    # "quay road is the quickest", "the service road's the better bet"
                    or any(
                        c.dep_ == "attr"
                        and any(t.lower_ in _WAY_STATES for t in c.subtree if t.i <= c.i)
                        for c in head.children
                    )
                )
            )
        return False

    # subject resolution
    def _place_for(
        self,
        clause: _Clause,
        clauses: list[_Clause],
        ci: int,
        sent_places: list[Mention],
        anchor: int,
        condition: str | None = None,
    ) -> Mention | None:
        doc = self._doc
        named = bool(sent_places)
        zoned = any(m.kind in ("zone", "obstacle") for m in sent_places)
        ambient = condition == INTERO.LimitedVisibility

        def usable(m: Mention) -> bool:
            # never a thing seen from where the note is ("you can't see the skip from the
            # slab"); for poor sight, never where the haze comes from ("mist off the river"):
            # sight is poor where one looks from
            return (
                m.kind in PLACE_KINDS
                and not _seen(doc, m)
                and not (ambient and _from_source(doc, m))
            )

        places = [m for m in clause.mentions if usable(m)]
        sent_places = [m for m in sent_places if usable(m)]
        if places:
            # a place after a locating word ("over the formwork stack") before one that is part
            # of what is said ("crane swinging loads"), then the nearest; a place the site does
            # not know, after a word of origin, last ("glare off the water at berth 5")
            said_of = _subject_places(doc, clause.mentions, anchor)
            # a machine is where the hazard comes from, a zone it is over is where it is ("a box
            # swinging off the gantry over quay 3": quay 3)
            located = any(z.kind == "zone" and _after_locative(doc, z.start) for z in places)
            best = min(
                places,
                key=lambda m: (
                    _from_source(doc, m),
                    located and self._is_machine(m),
                    m not in said_of,
                    not _after_locative(doc, m.start),
                    abs(m.start - anchor),
                ),
            )
            zones = [m for m in sent_places if m.kind in ("zone", "obstacle")]
            if _from_source(doc, best) and zones:
                return zones[0]  # "poor visibility at berth 5, glare off the water": berth 5
            return best
        # A fragment like "ramp: mud" or "mud, north gate" names the place in a neighbour clause
        # that has no condition of its own.
        for j in (ci - 1, ci + 1):
            if 0 <= j < len(clauses):
                nb = clauses[j]
                nb_places = [m for m in nb.mentions if usable(m)]
                nb_conditions = [m for m in nb.mentions if m.kind in ("terrain", "hazard")]
                if nb_places and not nb_conditions:
                    return nb_places[0]
        if len({m.iri for m in sent_places}) == 1:
            return sent_places[0]  # the one place the sentence names
        # Otherwise the place named last before this clause in the sentence ("potholes by the
        # south gate, 0.2 m/s max").
        for j in range(ci - 1, -1, -1):
            prev = [m for m in clauses[j].mentions if usable(m)]
            known = [m for m in prev if not _from_source(doc, m)]
            if known or (prev and not zoned):
                return (known or prev)[-1]
        # A sentence naming no place in a note that names one ("Quay 3 is wet. Max 0.4 m/s."),
        # unless it says it is about where the robot is
        if (
            not named
            and len({m.iri for m in self._note_places}) == 1
            and not re.search(
                r"\b(here|this spot|this bit|where (?:it|i|we) (?:is|am|are))\b",
                self._doc[clause.start].sent.text.lower(),
            )
        ):
            return self._note_places[0]
        return None

    def _named_condition_ended(self, doc: Any, clauses: _Clauses, facts: list[Fact]) -> list[Fact]:
        """A zone the site declares wet or loose ground (``intero:hasTerrain``: the muddy area,
        the loose-gravel patch), opening a clause that says it dried out or is fine or firm
        again ("the muddy corner has dried out", "mud patch is fine now"): that ground is gone
        there, said of the declared condition, not as dry ground beside it."""
        out = list(facts)
        for cs, ce, ms in clauses:
            zones = [m for m in ms if m.kind == "zone" and m.iri]
            if not zones or doc[zones[0].start].idx > cs + 5:
                continue  # the zone's name opens the clause (after an article): its subject
            zone = zones[0]
            entry = self.lexicon.get(zone.iri or "")
            declared = [
                t for t in sorted(entry.terrain if entry else ()) if t not in _STANDING_SURFACES
            ]
            if not declared:
                continue
            here = [i for i, f in enumerate(out) if cs <= f.span[0] < ce]
            if any(str(out[i].object) in declared and out[i].subject == zone.iri for i in here):
                continue  # the clause says it of the declared ground itself ("no more mud")
            wet = [t for t in declared if t in incompatible_with(INTERO.DryGround)]
            dry = [
                i
                for i in here
                if out[i].object == INTERO.DryGround
                and out[i].polarity
                and out[i].subject == zone.iri
            ]
            rest = doc.text[doc[zone.end - 1].idx + len(doc[zone.end - 1]) : ce].lower()
            state = _fine_state("x" + rest)  # (a word standing for the zone's name)
            if dry and wet:
                out[dry[0]] = replace(out[dry[0]], object=wet[0], polarity=False)
            elif state is not None and not any(
                out[i].category in ("terrain", "hazard") for i in here
            ):
                ended = [t for t in declared if _firmed(t)] if state in _FIRM else declared
                if not ended:
                    continue
                category, predicate = condition_claim("terrain", ended[0])
                out.append(
                    Fact(
                        category=category,
                        subject=zone.iri,
                        predicate=predicate,
                        object=ended[0],
                        polarity=False,
                        confidence=_CONDITION_CONF,
                        span=(doc[zone.start].idx, ce),
                        zone_label=zone.text,
                        subject_from_text=True,
                        evidence=doc.text[doc[zone.start].idx : ce],
                    )
                )
        return out

    def _subject(
        self, doc: Any, place: Mention | None, ctx: Context
    ) -> tuple[str | None, str | None, bool]:
        # "gravel between the ramp and the yard" (or "north of the ramp") is about the ground there,
        # not the ramp: the record's own place (where the robot was) grounds it better, if known.
        if place is not None and ctx.subject is not None and _between_bound(doc, place):
            return ctx.subject, None, False
        if place is not None and place.iri:
            return place.iri, place.text, True
        return ctx.subject, None, False

    def _clause_facts(
        self,
        doc: Any,
        clauses: list[_Clause],
        ci: int,
        clause: _Clause,
        sent_places: list[Mention],
        ctx: Context,
        quantities: list[Quantity],
        used_q: set[int],
    ) -> list[Fact]:
        out: list[Fact] = []
        ctext = clause.text(doc).lower()
        c_start_char = doc[clause.start].idx
        c_end_char = doc[clause.end - 1].idx + len(doc[clause.end - 1])
        # "you follow bot7 through the market lane": an order of going, not a way preferred
        seq_clause = bool(_SEQ_STRONG.search(ctext) or _FOLLOW.search(ctext))
        conditions = [m for m in clause.mentions if m.kind in ("terrain", "hazard")]
        # conditions
        for m in conditions:
            lead = doc.text[doc[clause.start].idx : doc[m.start].idx].lower()
            if re.search(
                r"\b(?:give way|giving way|yield|priority) to\s*(?:the\s+|any\s+)?$", lead
            ):
                continue  # "give way to pedestrians": whom the rule yields to
            root = doc[m.start : m.end].root
            if (
                m.iri in (INTERO.VehicleTraffic, INTERO.WorkersPresent)
                and root.dep_ == "pobj"
                and (
                    root.head.lower_ == "from"
                    or (root.head.lower_ == "for" and root.head.head.pos_ in ("NOUN", "PROPN"))
                )
            ):
                continue  # "ruts from the dumper", "right side for trucks": no one there now
            if _COVERED.search(doc.text[doc[clause.start].idx : doc[m.start].idx].lower()):
                continue  # "steel plates over the trench": the trench is covered, not open
            if m.kind == "terrain" and (
                (root.dep_ == "dobj" and root.head.lemma_.lower() in _WORKING_VERBS)
                or any(
                    c.dep_ == "amod" and c.tag_ == "VBG" and c.lemma_.lower() in _WORKING_VERBS
                    for c in root.children
                )
            ):
                continue  # "torch-cutting rebar", "lifting steel": what is worked, not the ground
            place = self._place_for(clause, clauses, ci, sent_places, m.start, m.iri)
            subject, zlabel, from_text = self._subject(doc, place, ctx)
            if m.absent:
                # "back to full width": words of absence, which a negation or a "only" right
                # before turns round ("not wide enough", "only really wide enough for one")
                before = doc[max(0, m.start - 3) : m.start].text.lower()
                turned = r"\b(?:not|never|no longer|only|barely|just|hardly|scarcely)\b|n't\b"
                polarity = re.search(turned, before) is not None
            else:
                polarity = not self._negated(doc, clause, m) and not _ended_inside(m)
            if not polarity and _in_since_clause(root):
                continue  # "rubble everywhere since the crew left": when, not a state now
            cat, predicate = condition_claim(m.kind, m.iri)
            span = (doc[m.start].idx, doc[m.end - 1].idx + len(doc[m.end - 1]))
            out.append(
                Fact(
                    category=cat,
                    subject=subject,
                    predicate=predicate,
                    object=m.iri,
                    polarity=polarity,
                    confidence=_FUZZY_CONF if m.fuzzy else _CONDITION_CONF,
                    span=span,
                    zone_label=zlabel,
                    subject_from_text=from_text,
                    evidence=m.text,
                )
            )
        # quantities in this clause
        for qi, q in enumerate(quantities):
            if qi in used_q or not (c_start_char <= q.start < c_end_char):
                continue
            if q.kind == "speed":
                # "from 1 m/s to 0.3 m/s": the limit is the second one
                before = doc.text[max(0, q.start - 6) : q.start].lower()
                if "from" in before and any(
                    o.kind == "speed" and o.start > q.start and o.start - q.end < 12
                    for o in quantities
                ):
                    used_q.add(qi)
                    continue
                used_q.add(qi)
                if _WIND_SPEED.search(doc.text[max(0, q.start - 40) : q.start].lower()):
                    continue  # "gusts above 45 km/h": the weather's speed, not the robot's
                place = self._place_for(clause, clauses, ci, sent_places, _tok_at(doc, q.start))
                out.append(_quantity_fact(doc, q, self._subject(doc, place, ctx), 0.9))
            else:
                used_q.add(qi)
                window = doc.text[
                    max(c_start_char, q.start - 40) : min(c_end_char, q.end + 25)
                ].lower()
                is_margin = (
                    bool(_MARGIN_CUES.search(window))
                    or bool(
                        re.search(r"\bwithin\b", window)
                        and re.search(r"\b(?:not|never|no|dont)\b|n't\b", ctext)
                    )
                    # "50 cm off the brick stack"; "2 ft from the fence" as a fragment (not
                    # "the hole is 2 m from the fence", which says where)
                    or bool(re.match(r"\s*(?:off|clear)\b", doc.text[q.end : c_end_char]))
                    or bool(
                        re.match(r"\s*(?:from|of)\b", doc.text[q.end : c_end_char])
                        and not doc.text[c_start_char : q.start].strip(" ,:;-")
                    )
                )
                dimension = re.search(
                    r"\b(deep|wide|long|high|tall|across|diameter|depth|width)\b",
                    doc.text[q.end : min(c_end_char, q.end + 12)].lower(),
                )
                if is_margin and not dimension:
                    places = [m for m in clause.mentions if m.kind in PLACE_KINDS]
                    place = (
                        min(places, key=lambda m: abs(doc[m.start].idx - q.end))
                        if places
                        else self._place_for(
                            clause, clauses, ci, sent_places, _tok_at(doc, q.start)
                        )
                    )
                    out.append(_quantity_fact(doc, q, self._subject(doc, place, ctx), 0.85))
                else:
                    # a size of the condition in the same clause ("30 cm deep pothole")
                    for k in range(len(out) - 1, -1, -1):
                        f = out[k]
                        if f.category in ("terrain", "hazard") and f.value is None and f.object:
                            out[k] = replace(f, value=q.si_value, unit="m")
                            break
        # path preference
        places = [m for m in clause.mentions if m.kind in PLACE_KINDS]
        then = re.search(r"\bthen\b(?!.*\bthen\b)", ctext) if seq_clause else None
        pref_places = places
        if then is not None:
            # "wait till it's done then take customs lane": the part after "then" is a route
            pref_places = [m for m in places if doc[m.start].idx - c_start_char >= then.end()]
        if pref_places and (not seq_clause or then is not None):
            # after "then" only (the same length, so offsets stay those of the clause)
            ptext = " " * then.end() + ctext[then.end() :] if then is not None else ctext
            avoid = _AVOID_PHRASE.search(ptext)
            if (
                avoid is not None
                and re.search(r"clear of|away from", avoid.group(0))
                and any(
                    q.kind == "length" and c_start_char <= q.start < c_end_char for q in quantities
                )
            ):
                avoid = None  # "keep clear of the crane by 3 m": a margin, not a way to avoid
            prefer = _PREFER_PHRASE.search(ptext)
            negated_verb = self._negated_verb(doc, clause)
            if avoid or prefer:
                cue = avoid or prefer
                assert cue is not None
                target = _first_after(doc, pref_places, clause, cue.end())
                before = [m for m in pref_places if doc[m.end - 1].idx - c_start_char < cue.start()]
                if (
                    target is not None
                    and before
                    and re.match(r"(?:is|'s) the", cue.group(0))
                    and re.fullmatch(
                        r"\s*(?:\w+\s+)?(?:to|into|for)\s+(?:get\s+to\s+)?(?:the\s+)?",
                        ptext[cue.end() : doc[target.start].idx - c_start_char],
                    )
                ):
                    target = before[-1]  # "pier road is the quickest way to quay 3": the road
                if (
                    avoid is not None
                    and _FORBIDDEN_MOTION.match(avoid.group(0))
                    and target is not None
                    and any(
                        m.kind in ("terrain", "hazard")
                        and doc[clause.start].idx + cue.end() <= doc[m.start].idx
                        and m.start < target.start
                        for m in clause.mentions
                    )
                ):
                    target = None  # "don't drive over the wet concrete near X": the concrete
                if target is not None and re.search(
                    r"\b(?:to (?:get|go|head|come) (?:to|into)|to reach|on (?:the|its) way to)"
                    r"\s+(?:the\s+)?$",
                    ptext[cue.end() : doc[target.start].idx - c_start_char],
                ):
                    target = None  # "use it to get to the drop zone": where to go, not the way
                value = avoid is None and not negated_verb
                if prefer and avoid is None and not self._prefer_verb_ok(doc, clause, target):
                    target = None
                sent_low = doc[clause.start].sent.text.lower()
                if (
                    prefer
                    and avoid is None
                    and re.match(r"send|go", prefer.group(0))
                    and re.search(
                        r"\b(" + _UNTIL_SPELLINGS + r"|once|before|b4|first|after)\b", sent_low
                    )
                    and not re.search(r"\bthen\b", sent_low)
                ):
                    target = None  # "let bot7 go down market lane first": the way it waits for
                if target is not None and not _KEEP_OUT.search(ptext):
                    subject, zlabel, from_text = self._subject(doc, target, ctx)
                    out.append(
                        _preference(
                            subject,
                            value,
                            0.75,
                            (c_start_char, c_end_char),
                            zlabel,
                            from_text,
                            ctext,
                        )
                    )
        # traffic rules
        keep_out = _KEEP_OUT.search(ctext)
        if keep_out is not None and _MANOEUVRE_BEFORE.search(ctext[: keep_out.start()]):
            keep_out = None  # "overtaking not allowed on the ramp": the manoeuvre, not entry
        reopen = _REOPEN.search(ctext)
        if reopen is not None and re.search(
            r"\b(?:" + _UNTIL_SPELLINGS + r"|once|when|before|b4|unless)\b[^,.;]*$",
            ctext[: reopen.start()],
        ):
            reopen = None  # "keep out till the ban is lifted": the rule holds until then
        if reopen is not None and any(
            m.iri in _OPEN_HOLES and doc[m.start].idx - c_start_char < reopen.start()
            for m in clause.mentions
        ):
            reopen = None  # "the trench is open and unprotected": a hole open, no way reopened
        if keep_out or reopen:
            place = (
                places[0]
                if places
                else self._place_for(clause, clauses, ci, sent_places, clause.start)
            )
            subject, zlabel, from_text = self._subject(doc, place, ctx)
            if keep_out or reopen:
                polarity = not (reopen or self._negation_before_phrase(ctext, keep_out))
                out.append(
                    Fact(
                        category="traffic_rule",
                        subject=subject,
                        predicate=INTERO.keepOut,
                        object=None,
                        value=True,
                        polarity=polarity,
                        confidence=0.8,
                        span=(c_start_char, c_end_char),
                        zone_label=zlabel,
                        subject_from_text=from_text,
                        evidence=(keep_out or reopen).group(0),  # type: ignore[union-attr]
                    )
                )
        sent_text = doc[clause.start].sent.text.lower()
        for rule_type, rule_match, polarity, detail in _typed_rules(ctext, sent_text):
            place = (
                places[0]
                if places
                else self._place_for(clause, clauses, ci, sent_places, clause.start)
            )
            subject, zlabel, from_text = self._subject(doc, place, ctx)
            out.append(
                Fact(
                    category="traffic_rule",
                    subject=subject,
                    predicate=INTERO.trafficRule,
                    object=INTERO[rule_type],
                    value=None,
                    polarity=polarity,
                    confidence=0.8,
                    span=(c_start_char, c_end_char),
                    zone_label=zlabel,
                    subject_from_text=from_text,
                    evidence=rule_match,
                    detail=detail,
                )
            )
        return out

    def _preference_contrasts(
        self, doc: Any, sent: Any, places: list[Mention], facts: list[Fact], ctx: Context
    ) -> list[Fact]:
        """Preferences a sentence states by contrast, beside its clauses' own ones:

        - the other term of a comparison: "prefer A over B", "A rather than / instead of B",
          "A is quicker than B" (B gets the opposite of A's value; in "A is quicker than B" A is
          the preferred one);
        - a route stated obstructed beside an order to go another way: "take A, B is jammed",
          "B is chocka, go round" (B avoided; "closed" is a no-entry rule, not a preference);
        - a pronoun for the sentence's place, or for the last place of the note when the
          sentence names none: "forklifts in the yard, avoid it", "ice on q3. Route round it";
        and none where the preference word is a typed rule's ("the preferred lane").
        """
        lo, hi = sent.start_char, sent.end_char
        here = [f for f in facts if lo <= f.span[0] < hi]
        stext = sent.text.lower()
        rules = [
            f for f in here if f.category == "traffic_rule" and f.object == INTERO.PreferredLane
        ]
        out = list(facts)
        if rules:
            # "use the east pathway, it's the preferred lane": the rule says it
            ruled = {r.subject for r in rules}
            # a preference word inside the rule's words ("the preferred lane for robots heading
            # to quay 3") is the rule's, not a preference for the place after it
            own_verb = _PREFER_OUTSIDE.search(_RULE_TYPES[1][1].sub(" ", stext))
            out = [
                f
                for f in out
                if not (
                    f.category == "path_preference"
                    and lo <= f.span[0] < hi
                    and (f.subject in ruled or own_verb is None)
                )
            ]
        prefs = [f for f in out if f.category == "path_preference" and lo <= f.span[0] < hi]
        said = {f.subject for f in prefs}
        new: list[Fact] = []

        def add(m: Mention, value: bool, evidence: str) -> None:
            subject, zlabel, from_text = self._subject(doc, m, ctx)
            if subject is None or subject in said:
                return
            said.add(subject)
            span = (doc[m.start].idx, doc[m.end - 1].idx + len(doc[m.end - 1]))
            new.append(_preference(subject, value, 0.7, span, zlabel, from_text, evidence))

        # comparisons: the place right after "over" / "than" / "instead of" / "rather than"
        for m in places:
            before = doc.text[max(lo, doc[m.start].idx - 20) : doc[m.start].idx].lower()
            cmp = re.search(
                r"\b(over|than|instead of|rather than|in preference to|not|never)\s+"
                r"(?:the\s+|a\s+)?$",
                before,
            )
            if cmp is None:
                continue
            first = next((p for p in places if p.start < m.start), None)
            if (
                cmp.group(1) == "than"
                and first is not None
                and re.search(r"\b(?:rather|sooner|prefer\w*)\b", stext[: doc[m.start].idx - lo])
            ):
                add(first, True, "rather ... than")  # "rather it used the west lane than the yard"
                add(m, False, cmp.group(0))
                continue
            if re.search(r"\b(?:better|quicker|faster|safer|smoother|easier)\s+than\s", before):
                # "A is quicker than B": A is the preferred one, whatever the clause rules said
                first = next((p for p in places if p.start < m.start), None)
                if first is not None:
                    out = [
                        f
                        for f in out
                        if not (f.category == "path_preference" and lo <= f.span[0] < hi)
                    ]
                    said = set()
                    add(first, True, "better than")
                add(m, False, cmp.group(0))
                continue
            if (
                cmp.group(1) in ("not", "never")
                and not re.search(r",\s*(?:but\s+)?not", before)
                and not any(_contrasted_place(doc, k, places) for k in (m.start - 1, m.start - 2))
            ):
                continue  # "A, not B" and "A not B" contrast; "not the X" elsewhere is the clause's
            if cmp.group(1) == "over" and not re.search(r"\bprefer", stext):
                continue  # "loads over the lane": a place, not a comparison
            values = [f.value for f in prefs if f.subject != self._subject(doc, m, ctx)[0]]
            if values or cmp.group(1) in ("rather than", "instead of", "in preference to"):
                add(m, not (values[0] if values else True), cmp.group(0))
        # obstructed routes beside an order to go another way
        go_other = bool(prefs) or bool(_GO_OTHER_WAY.search(stext))
        if go_other:
            for m in places:
                tail = doc.text[doc[m.end - 1].idx + len(doc[m.end - 1]) : hi].lower()
                tail = re.split(r"[,;:]| but | so ", tail + " ", maxsplit=1)[0]
                lead = doc.text[max(lo, doc[m.start].idx - 12) : doc[m.start].idx].lower()
                if re.search(r"\b(when|whenever|if|in case|unless)\s+(?:the\s+)?$", lead):
                    continue  # "prefer the west lane when the east lane is busy": a condition
                if _OBSTRUCTED.match(tail):
                    add(m, False, _OBSTRUCTED.match(tail).group(0).strip())  # type: ignore[union-attr]
        # "avoid it", "use it", "keep off": the place the sentence named before
        for pattern, value in ((_AVOID_IT, False), (_PREFER_IT, True)):
            for a in pattern.finditer(stext):
                prior = [m for m in places if doc[m.start].idx - lo < a.start()]
                if not places and re.search(r"\b(it|that|there|way|route)$", a.group(0)):
                    # "ice on the yard. Route round it": the place the sentence before named
                    prior = [m for m in self._note_places if m.end <= sent.start]
                    sent_before = doc[prior[-1].start].sent.start if prior else 0
                    prior = [m for m in prior if m.start >= sent_before]  # that sentence's
                # a thing no zone matched is not what "it" is when the clause is about a zone
                # named before it ("east pathway blocked by a pallet jack, don't use it")
                it = prior[-1] if prior else None
                if it is not None and it.kind == "place":
                    topics = [m for m in prior if m.kind == "zone" and _is_topic(doc, m)]
                    it = topics[-1] if topics else it
                if it is not None and not any(
                    f.value is value for f in prefs if f.subject == it.iri
                ):
                    add(it, value, a.group(0))
        return out + new

    def _cue_conditions(
        self, doc: Any, clauses: _Clauses, facts: list[Fact], ctx: Context
    ) -> list[Fact]:
        """Conditions stated by what happens rather than named: localisation from a sensor's
        trouble or recovery, the absence of workers from "nobody"."""
        out: list[Fact] = []
        sentences = list(doc.sents)  # once, not per clause
        text = doc.text  # once: Doc.text joins every token
        for cs, ce, ms in clauses:
            ctext = text[cs:ce].lower()
            claims: list[tuple[str, str, bool, str]] = []
            said = {
                f.object
                for f in [*facts, *out]
                if cs <= f.span[0] < ce or f.span[0] <= cs < f.span[1]
            }
            if INTERO.LocalisationLoss not in said:
                sensor = _POSITIONING.search(ctext)
                lost = _LOST_ITSELF.search(ctext)
                if lost is not None:
                    claims.append(("hazard", INTERO.LocalisationLoss, True, lost.group(0)))
                elif sensor is not None:
                    rest = ctext[: sensor.start()] + " " + ctext[sensor.end() :]
                    good = _POSITION_RECOVERY.search(rest)
                    if good is not None and re.search(
                        r"(?:\bnot|n'?t|\bnever|\bhardly|\bfar from|\banything but)(?: \w+)?\s*$",
                        rest[: good.start()],
                    ):
                        # "gps not reliable", "pose isn't stable": the recovery word negated
                        claims.append(("hazard", INTERO.LocalisationLoss, True, sensor.group(0)))
                    elif good is not None or re.search(
                        r"\b(no more|no longer|not any ?more|any ?more|no (?:drop ?-?outs?|"
                        r"problems?|issues?|trouble|jumps?))\b",
                        rest,
                    ):
                        claims.append(("hazard", INTERO.LocalisationLoss, False, sensor.group(0)))
                    elif _POSITION_TROUBLE.search(rest) or re.search(r"(n'?t|not|no)", rest):
                        claims.append(("hazard", INTERO.LocalisationLoss, True, sensor.group(0)))
            if INTERO.WetConcrete not in said and INTERO.PavedGround not in said:
                cured = _CURED_EVENT.search(ctext.lower())
                if cured is not None and not re.search(
                    r"\b(?:yet|not|if|once|when|until|till)\b", ctext.lower()
                ):
                    # "the concrete has set on berth 5": the wet concrete is no more
                    claims.append(("terrain", INTERO.WetConcrete, False, cured.group(0)))
            if INTERO.WorkersPresent not in said:
                nobody = _NOBODY.search(ctext)
                after = ctext[nobody.end() :] if nobody is not None else ""
                moves = re.match(r"\s+(\w+)", after)
                if (
                    nobody is not None
                    and not after.startswith(" else")
                    and not (
                        moves is not None
                        and re.sub(r"(?:es|s)$", "", moves.group(1)) in _MOTION_LEMMAS
                    )
                    # "nobody wonders where I've gone": someone's thought, not a place's people
                    and not (moves is not None and not _NOBODY_THERE.match(after))
                    and not any(
                        m.kind == "hazard" and doc[m.start].idx == cs + nobody.end() + 1 for m in ms
                    )  # "nobody welding there": no hot work (negated with the hazard, below)
                ):
                    claims.append(("hazard", INTERO.WorkersPresent, False, nobody.group(0)))
            sent = next(s for s in sentences if s.start_char <= cs < s.end_char)
            in_sentence = {
                f.object for f in [*facts, *out] if sent.start_char <= f.span[0] < sent.end_char
            }
            # the work a wait awaits is not under way as a hazard ("hold till the crane's
            # lifted the panels off"): only what is said before its "until"
            awaited = _UNTIL_WORD.search(ctext) if INTERO.TaskCompleted in in_sentence else None
            told = ctext[: awaited.start()] if awaited is not None else ctext
            claims.extend(
                self._activity_claims(
                    told,
                    [m for m in ms if doc[m.start].idx < cs + len(told)],
                    said | {c[1] for c in claims},
                    start=cs,
                    in_sentence=in_sentence,
                )
            )
            if not claims:
                continue
            # a machine at work is where it works ("reach stacker working quay 3": the quay)
            zoned = any(m.kind == "zone" for m in ms)
            here = [m for m in ms if m.kind in PLACE_KINDS]
            if not here and not _HERE_WORDS.search(ctext):
                # "corner of the reefer stacks, blokes walk round it blind", "fog on q3 and the
                # gps is wandering too": the one place the sentence named before ("gps is
                # rubbish here": the record's own)
                named = {
                    m.iri: m
                    for m in self._note_places
                    if sent.start <= m.start and doc[m.start].idx < cs and m.kind in PLACE_KINDS
                }
                here = list(named.values()) if len(named) == 1 else []
            places = sorted(
                here,
                key=lambda m: (
                    not _after_locative(doc, m.start),
                    zoned and self._is_machine(m),
                    m.start,
                ),
            )
            subject, zlabel, from_text = self._subject(doc, places[0] if places else None, ctx)
            for kind, iri, polarity, evidence in claims:
                category, predicate = condition_claim(kind, iri)
                out.append(
                    Fact(
                        category=category,
                        subject=subject,
                        predicate=predicate,
                        object=iri,
                        polarity=polarity,
                        confidence=_FUZZY_CONF,
                        span=(cs, ce),
                        zone_label=zlabel,
                        subject_from_text=from_text,
                        evidence=evidence,
                    )
                )
        return out

    def _activity_claims(
        self,
        ctext: str,
        mentions: list[Mention],
        said: set[str | None],
        *,
        start: int = 0,
        in_sentence: frozenset[str | None] | set[str | None] = frozenset(),
    ) -> list[tuple[str, str, bool, str]]:
        """Hazards told by what is happening rather than named: a load lifted over a place or a
        warning not to pass under one (overhead load), a crane or a machine of the site at work
        (crane operation, plant traffic, a lift), a corner said to be blind."""
        out: list[tuple[str, str, bool, str]] = []
        negated = bool(_NOT_HAPPENING.search(ctext)) or bool(_WHILE_IT.search(ctext))
        if INTERO.OverheadLoad not in said:
            under = _PASS_UNDER.search(ctext)
            if under is not None and _ALLOWED.search(ctext[: under.start()]):
                under = None  # "then it can drive under": allowed, no load warned of
            # a crane said to work over a place is crane operation, not also a load overhead
            over = (
                None
                if negated or INTERO.CraneOperation in said
                else _LIFTED_OVER.search(ctext) or _CARRIED_OVER.search(ctext)
            )
            told = under or over
            if told is not None:
                # "nothing hanging over the handover area now": no load overhead any more
                none_over = re.search(
                    r"\b(?:nothing|none|no (?:loads?|lifts?))\s+(?:\w+\s+)?$", ctext[: told.start()]
                )
                if none_over is not None and _GOING_UNDER.match(told.group(0)):
                    none_over = None  # "nothing passes under the boom": a ban, the boom is there
                if none_over is not None and re.match(r"lift", told.group(0)):
                    # "no more lifts over the drop zone": the crane's work is not going on
                    if INTERO.CraneOperation not in said:
                        out.append(("hazard", INTERO.CraneOperation, False, told.group(0)))
                else:
                    out.append(("hazard", INTERO.OverheadLoad, none_over is None, told.group(0)))
        # the cranes named, each with where its name ends in the clause's text
        cranes = [
            (m, max(0, self._doc[m.end - 1].idx + len(self._doc[m.end - 1]) - start))
            for m in mentions
            if m.iri
            and m.kind in PLACE_KINDS
            and (entry := self.lexicon.get(m.iri)) is not None
            and _is_crane(entry)
        ]
        if INTERO.CraneOperation not in said | in_sentence | {c[1] for c in out}:
            # a crane said to have ended its work: "crane's finished", "crane stood down for the
            # day", "ship's crane stowed", "the gantry has completed discharging"
            for m, after in cranes:
                ended = _CRANE_ENDED.match(ctext, after, after + 50)
                lead = ctext[: max(0, self._doc[m.start].idx - start)]
                if ended is not None and not _AWAITED_LEAD.search(lead):
                    # not "hold until the crane has finished": an end awaited, not one told
                    out.append(("hazard", INTERO.CraneOperation, False, ended.group(0)))
                    break
        for _, after in cranes if INTERO.CraneOperation not in said else ():
            # "the tower crane isn't running": a crane said not at work
            work = _MACHINE_MOVES.search(ctext, after, after + 40)
            if work is not None and _NOT_AT_WORK.search(ctext[after : work.start()]):
                out.append(("hazard", INTERO.CraneOperation, False, work.group(0)))
                negated = True  # nothing of it is at work below
                break
        if not negated:
            for m in mentions:
                entry = self.lexicon.get(m.iri) if m.iri else None
                if entry is None or m.kind not in PLACE_KINDS:
                    continue
                crane = _is_crane(entry)
                machine = _is_plant(entry)
                # what the machine itself does: said right after its name ("the crane's lifting"),
                # not what passes it ("going round past the crane", "lorries turning near it")
                last = self._doc[m.end - 1]
                after = max(0, last.idx + len(last) - start)
                lifting = _MACHINE_LIFTS.search(ctext, after, after + 40)
                moving = _MACHINE_MOVES.search(ctext, after, after + 40) or _doing(
                    self._doc, m.end, ctext, start
                )
                at_work = lifting or moving
                if crane and at_work is not None and INTERO.CraneOperation not in said:
                    out.append(("hazard", INTERO.CraneOperation, True, at_work.group(0)))
                elif machine and lifting and not out and INTERO.OverheadLoad not in said:
                    out.append(("hazard", INTERO.OverheadLoad, True, lifting.group(0)))
                elif machine and moving and INTERO.VehicleTraffic not in said:
                    out.append(("hazard", INTERO.VehicleTraffic, True, moving.group(0)))
        if INTERO.BlindCorner not in said:
            blind = _CORNER_BLIND.search(ctext)
            if blind is not None:
                # "no sightline at the corner": the cue's own "no" is the hazard, not its end
                rest = ctext[: blind.start()] + " " + ctext[blind.end() :]
                gone = bool(_NOT_HAPPENING.search(rest)) or bool(_WHILE_IT.search(rest))
                out.append(("hazard", INTERO.BlindCorner, not gone, blind.group(0)))
        return out

    def _is_machine(self, m: Mention) -> bool:
        """Whether the place ``m`` names is a machine of the site (parked plant, a crane)."""
        entry = self.lexicon.get(m.iri) if m.iri else None
        return entry is not None and (_is_crane(entry) or _is_plant(entry))

    def _says_words_of(self, text: str, iri: str) -> bool:
        """Whether ``text`` has a word (stem) of one of the lexicon's names of ``iri``."""
        entry = self.lexicon.get(iri)
        if entry is None:
            return False
        words = {w[:4] for w in re.findall(r"[a-z]+", text.lower()) if len(w) >= 3}
        return any(w[:4] in words for p in entry.phrases for w in p.split() if len(w) >= 3)

    def _proposal_todo(
        self, doc: Any, clauses: _Clauses, facts: list[Fact], read: list[tuple[int, int]]
    ) -> list[tuple[int, int, str, Mention | None]]:
        """The clauses no rule gave a fact for, nor read otherwise (``read``: the spans of
        condition words read as something else), that say something besides a place's name:
        ``(start, end, text, place)``."""
        covered = [f.span for f in facts] + read
        todo: list[tuple[int, int, str, Mention | None]] = []
        for cs, ce, ms in clauses:
            if any(cs <= a < ce or a <= cs < b for a, b in covered):
                continue
            ctext = doc.text[cs:ce]
            if _FINE_NOW.search(ctext.lower()):
                continue  # "the ramp is fine now" states no condition
            in_place = {
                i
                for m in ms
                if m.kind in PLACE_KINDS or m.kind == "robot"
                for i in range(m.start, m.end)
            }
            words = [
                t
                for t in doc.char_span(cs, ce, alignment_mode="expand") or []
                if t.is_alpha and t.i not in in_place
            ]
            content = [
                t
                for t in words
                if not t.is_stop
                and not _SLOW_CUES.match(t.lower_)
                and not _FAST_CUES.match(t.lower_)
            ]
            if len(words) < 2 or not content:
                continue  # nothing besides the place's name and "slow down" to say anything new
            places = sorted(
                (m for m in ms if m.kind in PLACE_KINDS),
                key=lambda m: (not _after_locative(doc, m.start), m.start),
            )
            todo.append((cs, ce, ctext, places[0] if places else None))
        return todo

    def _proposals(
        self,
        doc: Any,
        todo: list[tuple[int, int, str, Mention | None]],
        facts: list[Fact],
        ctx: Context,
    ) -> list[Fact]:
        """Conditions the embedding model proposes for the clauses no rule gave a fact for
        (``todo``, from :meth:`_proposal_todo`)."""
        if self._proposer is None:
            return []
        out: list[Fact] = []
        for (cs, ce, ctext, place), prop in zip(
            todo, self._proposer.propose([t[2] for t in todo]), strict=True
        ):
            if prop is None or any(f.object == prop.iri for f in facts):
                continue  # "no more ice, all thawed": the rules already said it about the ice
            if incompatible_with(prop.iri) and not self._says_words_of(ctext, prop.iri):
                continue  # embeddings confuse opposites ("still wet" near "dry"): words decide
            category, predicate = condition_claim(prop.kind, prop.iri)
            subject, zlabel, from_text = self._subject(doc, place, ctx)
            low = ctext.lower()
            negated = (
                bool(
                    re.search(
                        r"\b(no longer|no more|anymore|any more|gone|cleared|nothing|nobody|"
                        r"finished|(?:is|are|was|were) stop)\b|^\s*no\b|"
                        r"(?:n['’]t|\bnot|\bnt) (?:be )?(?:running|working|operating|lifting|"
                        r"moving|in use)\b",
                        low,
                    )
                    or _STOPPED.search(low)
                    or (prop.iri in _ACTIVITIES and _PUT_AWAY.search(low))
                    # a word of ending that can end what was proposed ("the dust has settled")
                    or any(
                        w in _CLEARING and w not in _SCOPED_CLEARING and ends(w, prop.iri)
                        for w in re.findall(r"[a-z]+", low)
                    )
                )
                or (
                    prop.iri == INTERO.LocalisationLoss
                    and bool(re.search(r"\b(back|restored|solid|recovered)\b", ctext.lower()))
                )
                or _state_denied(doc.char_span(cs, ce, alignment_mode="expand"))
            )
            out.append(
                Fact(
                    category=category,
                    subject=subject,
                    predicate=predicate,
                    object=prop.iri,
                    polarity=not negated,
                    confidence=round(min(0.7, prop.confidence), 3),
                    span=(cs, ce),
                    zone_label=zlabel,
                    subject_from_text=from_text,
                    evidence=f"~{prop.prototype}",
                )
            )
        return out

    _NUMBER_THEN_MAX = re.compile(
        r"(?<![\w.])(?P<num>\d+(?:[.,]\d+)?|[.,]\d+)\s*(?:max|maximum|tops|limit)\b", re.IGNORECASE
    )

    def _speed_words(
        self,
        doc: Any,
        ctx: Context,
        clauses: list[tuple[int, int, list[Mention]]],
        quantities: list[Quantity],
        facts: Sequence[Fact] = (),
    ) -> list[Fact]:
        """Speed limits written without a unit ("limit 0.3", "max 5"): m/s up to 3, else km/h;
        and a bare decimal ("pier road 0.6") when the text states no other limit."""
        out: list[Fact] = []
        # "quay 3 limit back up to 1.2": the 3 names the quay
        named = [
            (doc[x.start].idx, doc[x.end - 1].idx + len(doc[x.end - 1]))
            for _, _, ms in clauses
            for x in ms
            if x.kind in ("zone", "obstacle")
        ]
        found = [
            m
            for m in (
                *_SPEED_WORD_LIMIT.finditer(doc.text),
                *self._NUMBER_THEN_MAX.finditer(doc.text),
            )
            if not any(a <= m.start("num") < b for a, b in named)
        ]
        if (
            not found
            and not any(q.kind == "speed" for q in quantities)
            and not any(f.category == "speed_limit" for f in facts)
        ):
            found = [
                m
                for m in _BARE_SPEED.finditer(doc.text)
                if not any(q.start <= m.start() < q.end for q in quantities)
                and not any(a <= m.start("num") < b for a, b in named)
            ]
        for m in found:
            start, end = m.start("num"), m.end("num")
            if any(q.start <= start < q.end for q in quantities):
                continue
            value = float(m.group("num").replace(",", "."))
            if value <= 0:
                continue
            si = value if value <= 3 else value / 3.6
            place = None
            last_place: Mention | None = None
            for cs, ce, ms in clauses:
                places = [x for x in ms if x.kind in PLACE_KINDS and not _from_source(doc, x)]
                if cs <= start < ce:
                    place = places[0] if places else last_place
                    break
                if places:
                    last_place = places[-1]
                elif any(x.kind in PLACE_KINDS for x in ms) and last_place is None:
                    # only where something comes from ("dust off the hoppers, 0.5 max"): that
                    last_place = next(x for x in ms if x.kind in PLACE_KINDS)
            subject, zlabel, from_text = self._subject(doc, place, ctx)
            out.append(
                Fact(
                    category="speed_limit",
                    subject=subject,
                    predicate=INTERO.speedLimit,
                    object=None,
                    value=round(si, 12),
                    unit="m/s",
                    confidence=0.6,
                    span=(m.start(), end),
                    zone_label=zlabel,
                    subject_from_text=from_text,
                    evidence=m.group(0),
                )
            )
        return out

    # task sequence
    def _sequence_facts(
        self, doc: Any, sent: Any, mentions: list[Mention], ctx: Context
    ) -> list[Fact]:
        stext = sent.text.lower()
        strong = _SEQ_STRONG.search(stext)
        if (
            strong is not None
            and re.search(r"\b(?:" + _UNTIL_SPELLINGS + r")$", strong.group(0))
            and _UNTIL.match("until " + stext[strong.end() :].lstrip())
        ):
            strong = None  # "on hold till 8": a time, no event awaited (a note, if any)
        weak = None
        if not strong:
            for w in _SEQ_WEAK.finditer(stext):
                if self._weak_cue_ok(doc, sent, w, mentions):
                    weak = w
                    break
        robots_here = [m for m in mentions if m.kind == "robot"]
        if strong and strong.group(0).startswith("queue") and not robots_here:
            # "lorries queueing at the weighbridge": traffic, not an order of work, unless
            # another cue says so ("queue and wait for the delivery")
            strong = next(
                (c for c in _SEQ_STRONG.finditer(stext) if not c.group(0).startswith("queue")),
                None,
            )
        cue = strong or weak
        busy_robot: Mention | None = None
        if cue is None:
            found = self._busy_cue(doc, sent, stext, mentions, ctx)
            if found is not None:
                cue, busy_robot = found
        if cue is None:
            cue = _REQUIRED_FIRST.search(stext)
        if cue is None and _HOLD_CMD.search(stext):
            cue = _NOT_FREE.search(stext)  # "wait, the workspace is not free yet"
            if cue is not None and not any(
                m.kind in PLACE_KINDS and doc[m.start].idx - sent.start_char < cue.start()
                for m in mentions
            ):
                cue = None  # no place said not free
        if (cue is None and _HOLD_CMD.search(stext)) or (cue is not None and cue.re is _SEQ_WEAK):
            anyone = _ANYONE_ELSE.search(stext)
            if anyone is not None and any(m.kind in PLACE_KINDS for m in mentions):
                cue = anyone  # "don't go onto quay 3 while another bot's there"
        elif cue is None and any(m.kind in PLACE_KINDS for m in mentions):
            cue = _ANYONE_ELSE.search(stext)  # "no one else on q3 before you go in"
        if cue is None and (
            robots_here
            or any(m.kind in ("object", "task") for m in mentions)
            or _GENERIC_OBJECT.search(stext)
            or _TASK_NOUN.search(stext)
        ):
            cue = _NOT_YET.search(stext)  # "tiles aren't at the workspace yet": waiting for them
        if cue is None:
            occupied = _OCCUPIED.search(stext)
            if occupied is None or not robots_here:
                return []
            cue = occupied
        if _PERMISSION.search(stext) or _WHO_TO_ASK.search(stext):
            # "need a permit from the site manager before driving the haul road", "ask Priya
            # first": a permission or a word awaited is no precondition the site models (a note,
            # with the other notes)
            return []
        cue_char = sent.start_char + cue.start()
        # what the cue governs: up to the next clause break
        after = _first_clause(stext[cue.start() :] + " ")
        if after.strip() == cue.group(0).strip():
            # "hold on, waiting for the tubes to turn up": the cue alone, what it awaits next
            rest = stext[cue.end() :].lstrip(" ,;:-")
            after = cue.group(0) + " " + _first_clause(rest + " ")
        robots = [m for m in mentions if m.kind == "robot"]
        own = (ctx.robot_id or "").lower()
        others = [r for r in robots if (r.robot_id or r.text).lower() != own]
        waiting = None
        # "v1 must wait for v2": the first robot named before the cue is the one that waits
        before_cue = [r for r in others if doc[r.start].idx < cue_char]
        after_cue = [r for r in others if doc[r.start].idx >= cue_char]
        if busy_robot is not None:
            others = [busy_robot]
        elif before_cue and after_cue:
            waiting = before_cue[0]
            others = after_cue
        zones = _gated_places(doc, sent, [m for m in mentions if m.kind in PLACE_KINDS], cue_char)
        # a place in what the cue governs before one elsewhere in the sentence ("hold until the
        # pallet's at the workspace, and keep 1 m off the brick stack")
        governed = [m for m in zones if 0 <= doc[m.start].idx - cue_char < len(after)]
        # a place that does the work awaited is no place gated ("not going onto berth 5 till the
        # gantry's finished"): the zone the robot is kept from, when the sentence names one
        doers = [m for m in governed if doc[m.end - 1].dep_ in ("nsubj", "nsubjpass", "poss")]
        elsewhere = [m for m in zones if m not in governed and m.kind == "zone"]
        if governed and len(doers) == len(governed) and elsewhere:
            zones = elsewhere
        else:
            zones = governed or zones
        gates = zones[-1].iri if zones else (ctx.zone or ctx.subject)
        applies = self._robot_iri(waiting) if waiting else ctx.robot
        objects = [m for m in mentions if m.kind == "object"]
        tasks = [m for m in mentions if m.kind == "task"]
        kind: str
        pre: Precondition
        theme: Any = None
        done = bool(_DONE_WORDS.search(stext) or _TASK_NOUN.search(after))

        def task_done(label: str | None, cleared_by: str | None = None) -> Precondition:
            # a work awaited as done: the task named, else the words that name it
            return Precondition(
                "TaskCompleted",
                gates=gates,
                applies_to=applies,
                requires_task=tasks[0].iri if tasks else None,
                task_label=tasks[0].text if tasks else label,
                cleared_by=cleared_by,
                cue=cue.group(0),
            )

        crew_leaving = (
            not after_cue
            and bool(
                _CREW_LEAVING.search(after)
                # "once the stevedores have all left the berth": people the lexicon names
                or any(
                    m.iri == INTERO.WorkersPresent
                    and 0 <= doc[m.start].idx - cue_char < len(after)
                    and _LEAVING_AFTER.match(doc.text, doc[m.end - 1].idx + len(doc[m.end - 1]))
                    for m in mentions
                )
                # "tilers back in workspace, amr2 wait til theyre out": the people named before
                or (
                    _THEY_LEAVE.search(after)
                    and (
                        _WORKERS_NAMED.search(stext[: cue.start()])
                        or any(m.iri == INTERO.WorkersPresent for m in mentions)
                    )
                )
            )
        )
        awaited_zone = _zone_awaited(doc, sent, cue, mentions)
        if awaited_zone is not None and not after_cue:
            gates = awaited_zone.iri or gates
        if (
            cue.re in (_ANYONE_ELSE, _NOT_FREE)
            or (not others and _ANYONE_ELSE.search(stext))
            or crew_leaving
            or (awaited_zone is not None and not after_cue)
        ):
            # "hold until no other robots are on berth 5", "other bot's still in the yard, wait"
            kind = "WorkspaceFree"
            pre = Precondition(kind, gates=gates, applies_to=applies, cue=cue.group(0))
        elif cue.re in (_BUSY, _LET_ROBOT, _PRIORITY):
            kind = self._busy_kind(sent, cue, [m for m in mentions if m.kind in PLACE_KINDS])
            tn = _TASK_NOUN.search(after)
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                task_label=(tn.group(0) if tn else None) if kind == "TaskCompleted" else None,
                cleared_by=self._robot_iri(others[0]) if others else None,
                cue=cue.group(0).strip(),
            )
        elif cue.re is _OCCUPIED:
            kind = "PathwayClearedBy"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                cleared_by=self._robot_iri(others[0]) if others else None,
                cue=cue.group(0),
            )
        elif (
            not others
            and (
                (
                    _DONE_WORDS.search(after)
                    and not _OBJECT_VERBS.search(after)
                    and not _ARRIVAL.search(after)
                    and not _FREE_WORDS.search(after)
                )
                # "until the gantry has put the container down", "hook's taking a bundle over the
                # drop zone, wait till its landed": a machine's lift, done, whatever it carries
                or _work_done_awaited(after)
                or (
                    re.search(r"\b(?:put|set|lowered|landed|lands|dropped)\b", after)
                    and (
                        _LIFTING_MACHINE.search(after)
                        or (
                            re.match(
                                r"\s*(?:it|its|it's|they|they're|theyre)\b", stext[cue.end() :]
                            )
                            and _LIFTING_MACHINE.search(stext[: cue.start()])
                        )
                    )
                )
            )
        ):
            # "hold until the lift's finished": the work awaited, whatever it moves
            tn = _TASK_NOUN.search(after) or _TASK_NOUN.search(stext)
            kind = "TaskCompleted"
            pre = task_done(tn.group(0) if tn else None)
        elif (crew := self._awaited_crew(doc, sent, cue, mentions)) is not None:
            # "hold for the mooring gang at the bollards": the work they are doing there
            kind = "TaskCompleted"
            pre = Precondition(
                kind, gates=gates, applies_to=applies, task_label=crew, cue=cue.group(0)
            )
        elif not others and (unloading := _unloading_done(after)) is not None:
            # "wait for the truck to be unloaded", "till the forklift's done unloading": the
            # work on what came, not its coming (not "till the crates are unloaded": they come)
            kind = "TaskCompleted"
            pre = task_done(unloading.group(0))
        elif not others and (arrival := _ARRIVAL.search(after)) is not None:
            # "waiting for the scaffold tubes to turn up", "load of sand due in, wait till it's
            # here": a thing coming, named or not
            thing = objects[0].text if objects else _thing_before(sent, cue_char, arrival, after)
            kind = "ObjectAvailableAt"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_object=objects[0].iri if objects else None,
                object_label=thing,
                at_zone=gates,
                cue=cue.group(0),
            )
        elif (
            self._object_awaited(stext, others, doc, sent.start_char)
            or (
                theme := _arriving_thing(
                    sent,
                    mentions,
                    sent.start_char if _ORDER_AFTER.search(cue.group(0)) else cue_char,
                )
            )
            is not None
        ):
            objects = objects or []
            kind = "ObjectAvailableAt"  # "waiting on the pallet to arrive before bot7 goes"
            g = _GENERIC_OBJECT.search(after) or _GENERIC_OBJECT.search(stext)
            if not objects and theme is not None:
                g = re.search(re.escape(theme.lower_), stext)
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_object=objects[0].iri if objects else None,
                object_label=objects[0].text if objects else (g.group(0) if g else None),
                at_zone=gates,
                cue=cue.group(0),
            )
        elif others and done and not _PATHWAY_VERBS.search(after):
            tn = _TASK_NOUN.search(stext)
            kind = "TaskCompleted"
            pre = task_done(tn.group(0) if tn else None, self._robot_iri(others[0]))
        elif others and (_PATHWAY_VERBS.search(after) or re.search(r"\bqueue", stext)):
            kind = "PathwayClearedBy"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                cleared_by=self._robot_iri(others[0]),
                cue=cue.group(0),
            )
        elif not others and _OTHER_ROBOT.search(stext) and _PATHWAY_VERBS.search(after):
            kind = "PathwayClearedBy"  # "wait for the other bot to leave ...": a robot, unnamed
            pre = Precondition(kind, gates=gates, applies_to=applies, cue=cue.group(0))
        elif (
            not others
            and _PATHWAY_VERBS.search(after)
            and _leaving_traffic(doc, mentions, cue_char)
        ):
            # "once the lashing gang are off it", "till the artic has pulled out": people or
            # vehicles leaving the place, which must then be free
            kind = "WorkspaceFree"
            pre = Precondition(kind, gates=gates, applies_to=applies, cue=cue.group(0))
        elif objects or (
            _GENERIC_OBJECT.search(stext)
            and (
                _OBJECT_VERBS.search(stext)
                or cue.re is _NOT_YET
                or re.search(
                    r"(?:\bis|\bare|'s|\bgets?|\bhas been|\bhave been)(?: down| back| over)? "
                    r"(?:at|in|on|here|there)\b",
                    after,
                )
            )
        ):
            kind = "ObjectAvailableAt"
            if objects:
                obj_iri: str | None = objects[0].iri
                obj_label: str | None = objects[0].text
            else:
                g = _GENERIC_OBJECT.search(stext)
                obj_iri, obj_label = None, g.group(0) if g else None
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_object=obj_iri,
                object_label=obj_label,
                at_zone=gates,
                cue=cue.group(0),
            )
        elif (
            (
                _FREE_WORDS.search(after)
                or (
                    weak is not None
                    and re.search(r"\b(?:be|is|are|'s) (?:\w+ly )?(?:free|empty|clear)\b", stext)
                )
            )
            and not _TASK_NOUN.search(_without(after, zones))
            and (not others or _place_required_free(doc, sent, stext, mentions))
        ):
            kind = "WorkspaceFree"
            pre = Precondition(kind, gates=gates, applies_to=applies, cue=cue.group(0))
        elif others and not _DONE_WORDS.search(after) and not _TASK_NOUN.search(after):
            kind = "PathwayClearedBy"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                cleared_by=self._robot_iri(others[0]),
                cue=cue.group(0),
            )
        else:
            kind = "TaskCompleted"
            task_iri = tasks[0].iri if tasks else None
            tn = _TASK_NOUN.search(stext)
            label = (
                tasks[0].text if tasks else (tn.group(0) if tn else _after_cue_phrase(stext, cue))
            )
            if (
                not (tasks or tn or others)
                and _PERSON_AWAITED.match(stext[cue.end() :])
                and not _DONE_WORDS.search(after)
            ):
                return []  # "waiting on a mechanic": a person to come, no task of the site's
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_task=task_iri,
                task_label=label,
                cleared_by=self._robot_iri(others[0]) if others else None,
                cue=cue.group(0),
            )
        transit = _TRANSIT.search(stext[cue.start() :])
        if (
            transit is not None
            and transit.group(0) == "off"
            and self.lexicon.get(gates or "") is None
        ):
            transit = None  # "got off the lashing platform": left a place, not passed along it
        if (
            pre.kind == "PathwayClearedBy"
            and zones
            and gates
            and not self._is_pathway(gates)
            and transit is None
        ):
            # leaving a zone that is no pathway frees it: the zone is the workspace to wait for
            pre = Precondition(
                "WorkspaceFree",
                gates=gates,
                applies_to=applies,
                cleared_by=pre.cleared_by,  # the robot that occupies it
                cue=cue.group(0),
            )
            kind = "WorkspaceFree"
        subject = applies or ctx.subject
        return [
            Fact(
                category="task_sequence",
                subject=subject,
                predicate=INTERO.hasPrecondition,
                object=INTERO[kind],
                confidence=0.8 if strong else 0.65,
                span=(sent.start_char, sent.end_char),
                zone_label=zones[-1].text if zones else None,
                subject_from_text=waiting is not None,
                precondition=pre,
                evidence=cue.group(0),
            )
        ]

    def _wait_over(
        self,
        doc: Any,
        sent: Any,
        mentions: list[Mention],
        ctx: Context,
        sequence: list[Fact],
    ) -> tuple[list[Fact], tuple[int, int] | None]:
        """A wait called off ("no need to wait for amr2", "scrap the hold for the lift") or over
        ("bot7 is out of customs lane, bot3 can go"): the sentence's sequence facts negated, or,
        when no wait was read, the awaited robot's way clear, negated; and the character span of
        the words calling the wait off, which name nothing ("hold lifted" is no load, "scrap the
        hold" no debris)."""
        stext = sent.text.lower()
        lo = sent.start_char
        own = (ctx.robot_id or "").lower()
        robots = [m for m in mentions if m.kind == "robot"]
        over = _WAIT_OVER.search(stext)
        if (
            over is not None
            and over.group(0).startswith("releas")
            and not (robots or re.match(r" (?:it|him|her|them)\b", stext[over.end() :]))
        ):
            over = None  # "releasing the strap": no robot is let go
        out: tuple[Mention, re.Match[str]] | None = None
        done: tuple[str, re.Match[str], Mention | None] | None = None
        if over is None and not sequence:
            go = _GO_AHEAD.search(stext)
            for r in robots if go is not None else []:
                last = doc[r.end - 1]
                moved = _ROBOT_OUT.match(stext, last.idx + len(last) - lo)
                if moved is not None and (r.robot_id or r.text).lower() != own:
                    out = (r, moved)
                    break
            if out is None:
                done = self._awaited_happened(doc, sent, mentions)
        elif over is not None and not sequence:
            done = self._awaited_happened(doc, sent, mentions, go_ahead=False)
        if over is None and out is None and done is None:
            return sequence, None
        span = (lo + over.start(), lo + over.end()) if over is not None else None
        # the robot held back, when the cue names it: "the hold on bot7", "release amr2",
        # "amr2 released"; else the record's
        held: Mention | None = None
        for r in robots:
            at, end = doc[r.start].idx - lo, doc[r.end - 1].idx + len(doc[r.end - 1]) - lo
            if (
                over is not None
                and (
                    re.search(r"\b(?:hold|wait|pause)s? (?:on|of) (?:the )?$", stext[:at])
                    or re.search(r"\breleas(?:e|ing) (?:the )?$", stext[:at])
                    or re.match(r"\s*(?:is |'s |now |been )*released\b", stext[end:])
                )
            ) or (
                (out is not None or done is not None)
                and (out is None or r is not out[0])
                and re.match(
                    r"\s*(?:can|may|could|is|'s|good|clear|free|rolling|moving|released)\b",
                    stext[end:],
                )
            ):
                held = r
        applies = self._robot_iri(held) if held is not None else ctx.robot
        if sequence:
            if held is None:  # the wait as read (its waiting robot, if the text named one)
                return [replace(f, polarity=False) for f in sequence], span
            return [
                replace(
                    f,
                    polarity=False,
                    subject=applies,
                    subject_from_text=True,
                    precondition=replace(
                        f.precondition,
                        applies_to=applies,
                        cleared_by=None
                        if f.precondition.cleared_by == applies
                        else f.precondition.cleared_by,
                    )
                    if f.precondition is not None
                    else None,
                )
                for f in sequence
            ], span
        awaited = (
            out[0]
            if out is not None
            else None
            if done is not None  # what happened is the work, the object or the place
            else next(
                (r for r in robots if r is not held and (r.robot_id or r.text).lower() != own), None
            )
        )
        places = [m for m in mentions if m.kind in PLACE_KINDS]
        zones = [m for m in places if m.kind == "zone"]
        gates = (
            zones[0].iri
            if zones
            else places[0].iri
            if places
            else self._note_places[0].iri
            if self._note_places and done is not None
            else (ctx.zone or ctx.subject)
        )
        cue = out[1] if out is not None else over if over is not None else done[1] if done else None
        assert cue is not None
        task = _TASK_NOUN.search(stext)
        objects = [m for m in mentions if m.kind == "object"]
        if done is not None and done[0] == "free" and done[2] is not None:
            kind = "WorkspaceFree"
            gates = done[2].iri
            pre = Precondition(kind, gates=gates, applies_to=applies, cue=cue.group(0).strip())
        elif done is not None and done[0] == "object" and done[2] is not None:
            kind = "ObjectAvailableAt"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_object=done[2].iri,
                object_label=done[2].text,
                at_zone=gates,
                cue=cue.group(0).strip(),
            )
        elif done is not None and done[0] == "task":
            kind = "TaskCompleted"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                task_label=task.group(0) if task else _after_cue_phrase(stext, cue),
                cue=cue.group(0).strip(),
            )
        elif awaited is not None:
            kind = (
                "PathwayClearedBy"
                if gates is None or self._is_pathway(gates) or not places
                else "WorkspaceFree"
            )
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                cleared_by=self._robot_iri(awaited),
                cue=cue.group(0).strip(),
            )
        elif task is not None or _DONE_WORDS.search(stext[cue.end() :]):
            # "cancel the hold, the pour is finished": the awaited work
            kind = "TaskCompleted"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                task_label=task.group(0) if task else _after_cue_phrase(stext, cue),
                cue=cue.group(0).strip(),
            )
        elif objects:
            kind = "ObjectAvailableAt"
            pre = Precondition(
                kind,
                gates=gates,
                applies_to=applies,
                requires_object=objects[0].iri,
                object_label=objects[0].text,
                at_zone=gates,
                cue=cue.group(0).strip(),
            )
        else:
            return [], span  # called off, but nothing says what was awaited
        fact = Fact(
            category="task_sequence",
            subject=applies or ctx.subject,
            predicate=INTERO.hasPrecondition,
            object=INTERO[kind],
            polarity=False,
            confidence=0.7,
            span=(sent.start_char, sent.end_char),
            zone_label=places[0].text if places else None,
            subject_from_text=held is not None,
            precondition=pre,
            evidence=cue.group(0).strip(),
        )
        return [fact], span

    def _awaited_happened(
        self, doc: Any, sent: Any, mentions: list[Mention], go_ahead: bool = True
    ) -> tuple[str, re.Match[str], Mention | None] | None:
        """What a wait was for, said in ``sent`` to have happened: ("task", the words, None) for a
        work done ("the tilers have packed up, job done"), ("object", the words, the object) for
        one come ("the reefer boxes are already on quay 3"), ("free", the words, the place) for a
        place free ("Berth 5 is now clear"). With ``go_ahead``, only when a go-ahead or a wait
        called off follows, in the sentence or after it: said alone, it is news, not a release.
        Never under a condition ("once the lift is done"): that is the wait itself."""
        stext = sent.text.lower()
        lo = sent.start_char
        if go_ahead:
            later = doc.text.lower()[lo:]
            if not (_GO_AHEAD.search(later) or _WAIT_OVER.search(later)):
                return None

        def unconditional(at: int) -> bool:
            before = stext[:at]
            return not (
                _SEQ_WEAK.search(before)
                or re.search(
                    r"\b(?:" + _UNTIL_SPELLINGS + r"|if|as soon as|wait\w*|hold\w*|let)\b", before
                )
                or _NOT_DONE.search(" ".join(before.split()[-3:]))
            )

        for m in mentions:
            end = doc[m.end - 1].idx + len(doc[m.end - 1]) - lo
            if m.kind == "object":
                here = _OBJECT_HERE.match(stext, end)
                if here is not None and unconditional(doc[m.start].idx - lo):
                    return ("object", here, m)
            elif m.kind == "zone" and m.iri and not self._is_pathway(m.iri):
                free = _PLACE_FREE.match(stext, end)
                if free is not None and unconditional(doc[m.start].idx - lo):
                    return ("free", free, m)
        finished = _WORK_DONE.search(stext)
        if (
            finished is not None
            and unconditional(finished.start())
            and (
                _TASK_NOUN.search(stext, 0, finished.start())
                or _CREW.search(stext[: finished.start()])
                or _WORKERS_NAMED.search(stext[: finished.start()])
            )
        ):
            return ("task", finished, None)
        return None

    def _awaited_crew(
        self, doc: Any, sent: Any, cue: re.Match[str], mentions: list[Mention]
    ) -> str | None:
        """The words of a crew or trade the cue waits for, said right after it ("wait for the
        lashing gang", "hold for the tilers"), unless they are said to come or arrive."""
        rest = sent.text.lower()[cue.end() :]
        head = re.match(r"\s*(?:for|on)?\s*(?:the |a |an |those |these )?", rest)
        skip = head.end() if head else 0  # the words before the awaited noun phrase
        at = sent.start_char + cue.end() + skip
        group = _CREW.match(rest, skip)
        workers = next(
            (
                m
                for m in mentions
                if m.kind == "hazard"
                and m.iri == INTERO.WorkersPresent
                and doc[m.start].idx >= at
                # right after the cue, at most one word before: "hold for the (mooring) gang"
                and re.fullmatch(r"(?:[\w-]+ )?", doc.text[at : doc[m.start].idx].lower())
            ),
            None,
        )
        if group is not None:
            words = group.group(0).strip()
        elif workers is not None:
            words = doc[workers.start : workers.end].text.lower()
        else:
            return None
        tail = rest[skip + len(words) :]
        if re.match(r"\s*(?:\w+ )?(?:to )?(?:come|arrive|turn up|show up|get here)", tail):
            return None  # "waiting on the fitters to turn up": people to come
        if _PATHWAY_VERBS.search(_first_clause(tail)):
            return None  # "once the lashing gang are off it": the place, free of them
        return words

    def _busy_cue(
        self, doc: Any, sent: Any, stext: str, mentions: list[Mention], ctx: Context
    ) -> tuple[re.Match[str], Mention] | None:
        """Another robot's state beside an order to hold back ("amr1 is in the workspace, hang
        back", "don't go in while the panda is working"), or "let <robot> <verb>": the match of
        the state (from right after the robot's name) and the robot."""
        own = (ctx.robot_id or "").lower()
        hold = _HOLD_CMD.search(stext)
        for r in mentions:
            if r.kind != "robot" or (r.robot_id or r.text).lower() == own:
                continue
            last = doc[r.end - 1]
            pos = last.idx + len(last) - sent.start_char
            head = stext[: doc[r.start].idx - sent.start_char]
            if re.search(r"\blet (?:the )?$", head):
                nxt = doc[r.end] if r.end < sent.end else None
                if nxt is not None and (nxt.pos_ not in ("NOUN", "PROPN") or nxt.lower_ == "go"):
                    let = _LET_ROBOT.match(stext, pos)
                    if let is not None:
                        return let, r
            first = _PRIORITY.match(stext, pos)
            if first is not None:
                return first, r
            # "bot9 is coming up the market lane, let it out first"
            it = re.search(r"\blet (?:it|them|him|her) ", stext[pos:])
            if it is not None:
                let = _LET_ROBOT.match(stext, pos + it.end() - 1)
                if let is not None:
                    return let, r
            busy = _BUSY.match(stext, pos)
            if busy is None or hold is None or busy.start() <= hold.start() < busy.end():
                continue
            return busy, r
        return None

    def _busy_kind(self, sent: Any, cue: re.Match[str], places: Sequence[Mention] = ()) -> str:
        """What a robot's stated state makes the waiting robot wait for: its way clear (moving
        through, out of, past), its task done (a task verb or noun, "mid-", "busy"), else the
        place it is in (a pathway, or a workspace: see the caller's zone check)."""
        stext = sent.text.lower()
        state = _first_clause(stext[cue.start() :] + " ")
        lo, hi = sent.start_char + cue.start(), sent.start_char + cue.start() + len(state)
        lemmas = {t.lemma_.lower() for t in sent if lo <= t.idx < hi}
        lemmas |= {w[:-3] for w in re.findall(r"\b\w+ing\b", state)}
        located = [
            m
            for m in places
            if lo <= sent.doc[m.start].idx < hi and _after_locative(sent.doc, m.start)
        ]
        if cue.re is _PRIORITY:
            return "PathwayClearedBy"
        if _PATHWAY_VERBS.search(state) or lemmas & {"come", "move", "drive", "reverse", "back"}:
            return "PathwayClearedBy"
        if re.search(r"\b(?:there|in there|in it|on it)\b", state) and not _DONE_WORDS.search(
            state
        ):
            return "WorkspaceFree"  # "while bot9's charging there": the place is taken
        if (
            _TASK_NOUN.search(_without(state, located))  # "in the handover area": a place
            or lemmas & _TASK_VERBS
            or re.search(r"\b(mid[- ]?\w*|busy|finish\w*|complet\w*|done)\b", state)
        ):
            return "TaskCompleted"
        return "PathwayClearedBy"

    def _object_awaited(self, stext: str, others: list[Mention], doc: Any, sent_start: int) -> bool:
        """Whether the cue awaits an object named before any robot: "waiting on the pallet to
        arrive at quay 3 before bot7 heads over", "bundle needs to be at the workspace b4 ..."."""
        g = _GENERIC_OBJECT.search(stext)
        if g is None:
            return False
        moving = _OBJECT_VERBS.search(stext) or re.search(
            r"\b(?:needs? to be|must be|has to be|should be|to be) (?:at|in|on)\b", stext
        )
        if moving is None:
            return False
        first_robot = min((doc[r.start].idx for r in others), default=None)
        return first_robot is None or sent_start + g.start() < first_robot

    def _is_pathway(self, iri: str) -> bool:
        entry = self.lexicon.get(iri)
        if entry is None:
            # a place the site does not model: a lane if its words end in one ("the service
            # road"), else nothing says it is one ("the lashing platform")
            words = self._unresolved_words.get(iri, "")
            return bool(words) and name_head(words) in WAY_NOUNS
        return INTERO.Pathway in entry.classes or any("Pathway" in c for c in entry.classes)

    def _weak_cue_ok(
        self, doc: Any, sent: Any, cue: re.Match[str], mentions: list[Mention]
    ) -> bool:
        """A "before"/"after"/"until"/"once"/"behind"/"when" that orders work, not places."""
        word = cue.group(0)
        char = sent.start_char + cue.end()
        rest = [t for t in sent if t.idx >= char][:6]
        if not rest:
            before = sent.text.lower()[: cue.start()].split()
            return word == "then" and (not before or before[-1] not in _SINCE_WORDS)
        nxt = rest[0]
        content = next((t for t in rest if t.pos_ != "DET"), nxt)
        if word in ("before", "b4", "after", "until", "till", "untill", "til") and (
            content.lower_ in _TIME_WORDS
            or content.like_num
            or re.match(
                r"(?:the )?(?:end|close|start|beginning|rest) of (?:the |this |next |today'?s )?"
                r"(?:day|week|month|shift|year|play|job|morning|afternoon)",
                sent.text.lower()[cue.end() :].lstrip(),
            )
        ):
            # "after the break", "before lunch", "until 5", "until the end of the month": a
            # time, not a task
            return False
        if (
            word in ("once", "when", "until", "till", "til", "untill")
            and nxt.lower_ in ("it", "its", "it's")
            and re.match(
                r"it(?:'s| is|s)? (?:\w+ )?(?:dark|light|daylight|night|raining|windy|foggy|"
                r"misty|sunny|cold|hot|wet|dry|late|early)\b",
                " ".join(t.lower_ for t in rest).replace(" '", "'"),
            )
        ):
            return False  # "can't see a thing once it's dark": the time of day, no order
        verb = next((t for t in rest if t.pos_ in ("VERB", "AUX")), None)
        if (
            word in ("before", "b4", "after", "once", "when")
            and verb is not None
            and verb.tag_ == "VBD"
            and verb.lower_ != verb.lemma_.lower()  # "before you set off": present, too
            and not any(t.tag_ == "MD" for t in rest)
        ):
            return False  # "before it stopped", "after it rained": what happened, no order
        ments_after = [
            m for m in mentions if doc[m.start].idx >= char and doc[m.start].idx - char < 40
        ]
        robot_after = any(m.kind == "robot" for m in ments_after)
        obj_after = any(m.kind in ("object", "task") for m in ments_after)
        rest_text = " ".join(t.lower_ for t in rest)
        if word == "behind":
            # "stay behind amr2", not "reversing right up behind it, stopped amr2"
            return any(
                m.kind == "robot"
                and m.start in (nxt.i, nxt.i + 1)
                and all(t.pos_ == "DET" for t in doc[nxt.i : m.start])
                for m in mentions
            )
        if word == "then":
            return bool(re.search(r"\bfirst\b", sent.text.lower()[: cue.start()]))
        if word == "when":
            place_after = any(m.kind in PLACE_KINDS for m in ments_after) or (
                nxt.lower_ in ("it", "there") and any(m.kind in PLACE_KINDS for m in mentions)
            )
            if place_after and re.search(
                r"\b(?:is|are|'s)\s+(?:\w+\s+)?(?:free|empty|clear)\b|\b(?:has|have|with) no "
                r"(?:people|persons?|workers|staff|crew|one|body|bots|robots)\b",
                rest_text + " " + sent.text.lower()[cue.end() :],
            ):
                return True  # "go when the handover area is free"
            if (robot_after or obj_after) and (
                _DONE_WORDS.search(rest_text)
                or _PATHWAY_VERBS.search(rest_text)
                or _FREE_WORDS.search(rest_text)
            ):
                return True
            # "when the truck's gone from the drop zone, send it in": plant or people leaving
            return bool(
                _PATHWAY_VERBS.search(sent.text.lower()[cue.end() :])
                and _leaving_traffic(doc, mentions, char)
            )
        if word in ("until", "till", "untill", "til", "once", "when") and _ARRIVAL.search(
            _first_clause(sent.text.lower()[cue.end() :])
        ):
            return True  # "till the pallet of blocks comes down to the yard": an arrival
        if (
            word in _UNTIL_WORDS
            and any(m.kind in PLACE_KINDS for m in mentions)
            and re.match(
                r"(?:it|they)(?:'s|'re| is| are) (?:\w+ly )?(?:clear|empty|free)\b",
                rest_text.replace(" '", "'"),
            )
        ):
            return True  # "don't enter the workspace until it's clear": the place, free
        if (
            word in _UNTIL_WORDS
            and _HOLD_CMD.search(sent.text.lower()[: cue.start()])
            and re.match(
                r"(?:it|they|its)(?:'s|'re| is| are| has been| have been| gets?|(?<=its))\s+"
                r"(?:\w+ly\s+)?"
                r"(?:gritted|salted|swept|cleared|cleaned|fixed|repaired|filled|levell?ed|rolled|"
                r"compacted|tidied|patched|done|finished)\b",
                rest_text.replace(" '", "'"),
            )
        ):
            return True  # "hold at the ramp till it's gritted": a work on the place, awaited
        if word in _UNTIL_WORDS and re.match(
            r"(?:further notice|(?:\w+ )?(?:say|says|said|tell|tells|told|hear|advised|notified)"
            r"(?: \w+)? otherwise)\b",
            rest_text,
        ):
            return False  # "10 cm a second till I say otherwise": how long, open-ended
        its_state = (  # "till its gritted": "it's" written without its apostrophe
            nxt.lower_ == "its"
            and nxt.i + 1 < len(doc)
            and doc[nxt.i + 1].tag_ in ("VBN", "VBD", "JJ", "RB")
        )
        if word in _UNTIL_WORDS and (
            nxt.lower_ in ("it", "they", "this", "that")
            or its_state
            or _until_time(f"until {rest_text}")
        ):
            return False  # "until it dries out", "until eleven": how long the condition lasts
        if robot_after or obj_after or _TASK_NOUN.search(rest_text):
            return True
        if (
            word in ("until", "till", "untill", "til", "once", "when")
            and _PATHWAY_VERBS.search(sent.text.lower()[cue.end() :])
            and _leaving_traffic(doc, mentions, char)
        ):
            return True  # "once the lashing gang are off it": people or plant leaving
        if _DONE_WORDS.search(rest_text):
            return True
        if _work_done_awaited(sent.text.lower()[cue.start() :]):
            return True  # "till the crane's lifted the panels off"
        if word in ("until", "till", "untill", "til", "once") and re.search(
            r"\b" + _SET_DOWN + r"\b", _first_clause(sent.text.lower()[cue.end() :])
        ):
            return True  # "till the crane has set the panels down": a work, done
        if nxt.tag_ == "VBG" or nxt.pos_ in ("VERB", "PRON"):
            return not any(m.kind in ("terrain", "hazard") and m.start == nxt.i for m in mentions)
        if word in ("until", "till", "untill", "til", "once") and (
            _FREE_WORDS.search(rest_text)
            or _DONE_WORDS.search(rest_text)
            or _OBJECT_VERBS.search(rest_text)
        ):
            return True
        if _arriving_thing(sent, mentions, char) is not None:
            return True  # "b4 the rebar's on the drop zone": an arrival awaited
        # "until the crate is on quay 3": an object's arrival somewhere
        return bool(
            _GENERIC_OBJECT.match(" ".join(t.lower_ for t in rest[1:3]))
            and (_OBJECT_VERBS.search(sent.text.lower()) or re.search(_OBJECT_THERE, rest_text))
        )

    def _robot_iri(self, m: Mention) -> str:
        if m.iri:
            return m.iri
        return robot_iri(m.robot_id or m.text, self.lexicon)

    # negation
    def _negated(self, doc: Any, clause: _Clause, m: Mention) -> bool:
        ent = doc[m.start : m.end]
        root = ent.root
        ent_idx = set(range(m.start, m.end))
        toks = doc[clause.start : clause.end]
        if m.iri in _ACTIVITIES and _work_ended(root):
            return True  # "the crane has finished lifting over the yard": no load overhead now
        if _said_fine(doc, clause, m):
            return True  # "the muddy corner is fine now": the place named by its mud has none
        for tok in toks:
            if tok.i in ent_idx:
                if tok.dep_ == "neg" and tok.i > m.start and not self._negative_name(m):
                    return True  # "crane not working": a phrase read around its negation
                continue
            low = tok.lower_
            if tok.dep_ == "neg" and tok.head.i in ent_idx and not self._negative_name(m):
                return True  # "the road isn't flooded any more": the condition is negated
            if (
                tok.dep_ == "neg"
                and tok.i > m.start
                and tok.head.lemma_.lower() == "be"
                and any(
                    c.dep_ in ("nsubj", "nsubjpass") and c.i in ent_idx for c in tok.head.children
                )
                and not self._negative_name(m)
            ):
                return True  # "the cables aren't live any more": the condition is not so
            if tok.i < m.start:
                if low in _NEG_WORDS or tok.dep_ == "neg":
                    if (
                        low == "no"
                        and tok.i + 1 < len(doc)
                        and doc[tok.i + 1].lower_ in ("need", "problem", "issue", "rush", "hurry")
                    ):
                        continue
                    head = tok.head
                    if (
                        tok.dep_ == "neg"
                        and head.lemma_.lower() in ("see", "notice", "spot", "find", "hear")
                        and _through_preposition(root, head)
                    ):
                        continue  # "can't see a thing in this fog": the fog is there
                    if tok.dep_ == "neg" and _in_adverbial_clause(root, head):
                        continue  # "can't see a thing once it's dark": the dark is there
                    if _robots_banned(tok):
                        continue  # "no robot under the load": a ban, the load is there
                    # "do not drive on wet concrete": the driving is forbidden, not the concrete
                    if (
                        tok.dep_ == "neg"
                        and head.pos_ == "VERB"
                        and head.lemma_.lower() not in _STATE_VERBS
                        and not (root.head == head and root.dep_ in ("nsubj", "nsubjpass"))
                    ):
                        continue
                    return True
                if (
                    low
                    in (
                        "free",
                        "cleared",
                        "clear",
                        "rid",
                        "emptied",
                        "cleaned",
                        "empty",
                        "void",
                        "devoid",
                    )
                    and tok.i + 1 < len(doc)
                    and doc[tok.i + 1].lower_ in ("of", "from")
                    and all(doc[j].pos_ in ("DET", "ADP", "ADJ") for j in range(tok.i + 1, m.start))
                    and not _kept_clear(doc, tok)
                ):
                    return True  # "cleared of debris", "free of ice"
                if (
                    low in _REMOVING
                    and ends(low, m.iri)
                    and root.head == tok
                    and root.dep_ in ("dobj", "nsubjpass")
                    and not _not_done(tok)
                    # "avoid the haul road until they've scraped the mud off it": still there
                    and not any(
                        c.dep_ == "mark" and c.lower_ in _UNTIL_WORDS | _AWAITED_MARKS
                        for c in tok.children
                    )
                ):
                    return True  # "they washed the mud off customs lane", "picked up the rubble"
            else:
                if low in ("free",) and tok.i == m.end:
                    return True  # "gravel free", "ice-free"
                if (
                    low in _CLEARING
                    and ends(low, m.iri)
                    and not _clearing_exempt(doc, tok, clause)
                    and not any(c.dep_ == "neg" for c in tok.children)
                    and not (tok.i > 0 and _NOT.match(doc[tok.i - 1].lower_))
                ):
                    # "the puddle still hasn't drained": a clearing that did not happen
                    # negation scope: "rubble everywhere since the crew left" -- the crew left,
                    # not the rubble; a clearing verb with a subject of its own says nothing of m
                    own = [c for c in tok.children if c.dep_ in ("nsubj", "nsubjpass", "expl")]
                    if (
                        not own
                        or _contracted_is(doc, m, tok)
                        or any(
                            m.start <= c.i < m.end
                            or (root.dep_ in ("compound", "amod") and root.head.i == c.i)
                            # "the mud's all gone": "'s" read as a possessive of "all"
                            or _contracted_is(doc, m, tok)
                            # "quay 3 ice has cleared": the place's ice, parsed as its object
                            or (
                                any(
                                    p.kind in PLACE_KINDS and p.start <= c.i < p.end
                                    for p in clause.mentions
                                )
                                and c.left_edge.i <= m.start
                                and m.end - 1 <= c.right_edge.i
                            )
                            for c in own
                        )
                    ):
                        return True
                if low in _RECOVERY and m.iri == INTERO.LocalisationLoss and tok.i - m.end <= 3:
                    return True  # "GPS back on pier road": localisation is restored
                if low in ("longer",) and tok.i > 0 and doc[tok.i - 1].lower_ == "no":
                    return True
        return False

    def _negative_name(self, m: Mention) -> bool:
        """Whether the words matched are a name of the condition with a negation in it ("can't
        see"), not a negation of another of its names ("the gravel patch isn't loose")."""
        entry = self.lexicon.get(m.iri) if m.iri else None
        said = _negations_spelt_out(m.text)
        return entry is not None and any(
            re.search(r"n't|\bnot\b|cannot|\bno\b", p) and _negations_spelt_out(p) in said
            for p in entry.phrases
        )

    def _negated_verb(self, doc: Any, clause: _Clause) -> bool:
        return any(
            (t.dep_ == "neg" or t.lower_ in ("never", "dont"))
            and not _contrasted_place(doc, t.i, clause.mentions)
            for t in doc[clause.start : clause.end]
        )

    def _negation_before_phrase(self, ctext: str, match: re.Match[str] | None) -> bool:
        if match is None:
            return False
        before = ctext[: match.start()]
        return bool(re.search(r"\b(no longer|not|n't|isn't|never)\s*(?:\w+\s+)?$", before))

    def _prefer_verb_ok(self, doc: Any, clause: _Clause, target: Mention | None) -> bool:
        if target is None:
            return False
        ctext = clause.text(doc).lower()
        # "use/take/stick to/via/through X" or "X is better/quicker"
        return bool(
            re.search(
                r"\b(use|take|prefer\w*|pref|stick(?:ing)? (?:to|with)|keep(?:ing)? too?|via|"
                r"keep \w+ (?:on|to)(?! \d)|through|"
                r"follow|send(?:ing)?|go (?:down|along)|go (?:the )?(?:[\w-]+ ){1,3}instead|"
                r"route|by|try|favou?r\w*|way to go|short ?cut|stay(?:ing)? on)\b",
                ctext,
            )
            or re.search(
                r"\b(better|best|quicker|quickest|faster|fastest|shortest|smoother|safer)\b", ctext
            )
        )

    # other
    def _other_facts(
        self, doc: Any, mentions: list[Mention], ctx: Context, *, learned: float | None = None
    ) -> list[Fact]:
        """A note with nothing to compile ("the skip is swapped on thursday", "ship due at 14:00")
        is kept as an ``other`` fact about the place it names, else the record's place; text
        without such a cue (a greeting, "see email") gives nothing, unless the learned layer
        reads it as a note (``learned``: its probability), kept with a lower confidence."""
        lowered = doc.text.lower()
        nothing = _NOTHING_TO_SAY.search(lowered)
        if nothing is not None and _BUT.search(lowered, nothing.end()):
            nothing = None  # "all quiet tonight, but the pilot boat's due at quay 3": a note
        if (not _NOTE_CUES.search(doc.text) and learned is None) or nothing is not None:
            return []  # "back from the charger, nothing to flag": nothing to keep
        subject, zlabel, from_text = self._subject(doc, self._noted_place(doc, mentions), ctx)
        clauses = extract_clauses(doc)
        c = clauses[0] if clauses else None
        evidence = f"{c.subject} | {c.relation} | {c.object}" if c else doc.text
        note = _note((subject, zlabel, from_text), (0, len(doc.text)), evidence)
        if learned is not None and not _NOTE_CUES.search(doc.text):
            note = replace(note, confidence=round(0.3 * learned, 3))
        return [note]

    def _noted_place(self, doc: Any, mentions: list[Mention]) -> Mention | None:
        """The place a note is about: the first place it names, else :meth:`_zone_of_words`."""
        places = [m for m in mentions if m.kind in PLACE_KINDS and m.iri]
        return places[0] if places else self._zone_of_words(doc, mentions)

    def _zone_of_words(self, doc: Any, mentions: list[Mention]) -> Mention | None:
        """The zone a hazard's or a machine's words name, for a note naming no place ("permit
        for the excavation expires friday": the excavation zone; "crane inspection at 7": the
        crane's base), when the site has one zone of those words."""
        named = (
            self._zone_named(doc, m.start, m)
            for m in mentions
            if m.kind in ("hazard", "object", "obstacle")
        )
        return next((z for z in named if z is not None), None)

    def _faults_beside(
        self, doc: Any, clauses: _Clauses, facts: list[Fact], ctx: Context
    ) -> list[Fact]:
        """A clause saying equipment is out of use ("the weighbridge is down", "floodlights are
        out", "crane out of service") is a note of its own beside the other facts, and no
        activity of that equipment is happening in it (no crane operation from a crane that is
        out of service)."""
        return self._notes_beside(
            doc,
            clauses,
            facts,
            ctx,
            lambda low: _FAULT.search(low) or _AUTHORITY.search(low),
            lambda f: None if f.object in _ACTIVITIES else f,
        )

    def _called_off(
        self, doc: Any, clauses: _Clauses, facts: list[Fact], ctx: Context
    ) -> list[Fact]:
        """A clause saying a plan is called off ("hot work permit for quay 3 cancelled", "the
        pour on the ramp has been called off") is a note of its own, about the place it names,
        and the conditions the plan would have brought are not there (negated)."""
        return self._notes_beside(
            doc,
            clauses,
            facts,
            ctx,
            _CALLED_OFF.search,
            lambda f: replace(f, polarity=False) if f.category in ("terrain", "hazard") else f,
        )

    def _notes_beside(
        self,
        doc: Any,
        clauses: _Clauses,
        facts: list[Fact],
        ctx: Context,
        cue_of: Callable[[str], re.Match[str] | None],
        revise: Callable[[Fact], Fact | None],
    ) -> list[Fact]:
        """``facts`` with a note for each clause whose lower-cased text ``cue_of`` finds a cue
        in (about the place the clause names), unless the clause has a note already; the
        clause's facts go through ``revise`` first (``None``: dropped)."""
        out = list(facts)
        text = doc.text  # once: Doc.text joins every token
        for cs, ce, ms in clauses:
            cue = cue_of(text[cs:ce].lower())
            if cue is None:
                continue
            inside = [f for f in out if cs <= f.span[0] < ce]
            revised = [revise(f) if cs <= f.span[0] < ce else f for f in out]
            out = [f for f in revised if f is not None]
            if any(f.category == "other" for f in inside):
                continue
            where = self._subject(doc, self._noted_place(doc, ms), ctx)
            out.append(_note(where, (cs, ce), cue.group(0)))
        return out

    def _planned_beside(
        self, doc: Any, clauses: _Clauses, facts: list[Fact], ctx: Context
    ) -> list[Fact]:
        """A sentence telling only what is planned ("grader booked thursday") beside sentences
        that state facts is a note of its own, about the place it names (its conditions are not
        there yet: :func:`_without_planned`)."""
        out = list(facts)
        before: list[Mention] = []
        for sent in doc.sents:
            said = [m for cs, _, ms in clauses if sent.start_char <= cs < sent.end_char for m in ms]
            places = [m for m in said if m.kind in PLACE_KINDS]
            planned = _SCHEDULED.search(sent.text.lower())
            if planned is not None and not any(
                sent.start_char <= f.span[0] < sent.end_char for f in out
            ):
                # of the places it names, the one it is at ("skip swap at the laydown yard");
                # naming none, the one just named ("haul road rutted. grader booked thursday")
                ranked = sorted(
                    places,
                    key=lambda m: (not _after_locative(doc, m.start), m.kind == "place", m.start),
                )
                place = (
                    ranked[0]
                    if ranked
                    else before[-1]
                    if len(before) == 1
                    else self._zone_of_words(doc, said)
                )
                where = self._subject(doc, place, ctx)
                out.append(_note(where, (sent.start_char, sent.end_char), planned.group(0)))
            before = places
        return out

    # evidence from the override direction
    def _evidence(self, f: Fact, ctx: Context, text: str) -> Fact:
        conf = f.confidence
        if f.subject is None:
            conf -= 0.1
        elif f.subject_from_text:
            conf += 0.05
        low = text.lower()
        slowing = ctx.slowing
        if slowing is None:
            if _SLOW_CUES.search(low):
                slowing = True
            elif _FAST_CUES.search(low):
                slowing = False
        restrictive = (
            f.category
            in (
                "terrain",
                "hazard",
                "localization",
                "speed_limit",
                "safety_margin",
                "task_sequence",
            )
            and f.polarity
        ) or (f.category == "traffic_rule" and f.polarity)
        if slowing is not None:
            if restrictive == slowing:
                conf += 0.05
            elif f.category not in ("hazard",):
                # speeding past a hazard shortens exposure ("fast passing near falling debris")
                conf -= 0.05
        if f.category == "speed_limit" and ctx.v_robot is not None and isinstance(f.value, float):
            conf += 0.05 if f.value < ctx.v_robot else -0.05
        return replace(f, confidence=round(min(0.99, max(0.05, conf)), 3))


def _semantic_model(spec: SemanticModel | str | None) -> SemanticModel | None:
    """The embedding model: given, ``"default"`` (the packaged one, or none when it is not
    installed: rules only), a model name, or ``None`` (rules only)."""
    if spec is None or isinstance(spec, SemanticModel):
        return spec
    name = DEFAULT_EMBEDDING_MODEL if spec == "default" else spec
    try:
        return load_semantic_model(name)
    except ModelUnavailableError as exc:
        if spec not in ("default", DEFAULT_EMBEDDING_MODEL):
            raise  # a model asked for by name must be there
        logger.warning("no embedding model (%s): extracting with the rules alone", exc)
        return None


def _state_denied(span: Any) -> bool:
    """Whether a clause denies a state: a negated "be", "look", "seem" or "feel" with an
    adjective or noun after it ("the gravel patch is not loose now", "ramp doesn't look icy")."""
    for tok in span or []:
        if tok.dep_ != "neg" or tok.head.lemma_.lower() not in ("be", "look", "seem", "feel"):
            continue
        said = [c.lower_ for c in tok.head.children if c.dep_ in ("acomp", "attr", "oprd")]
        if said and not any(w in _ALL_RIGHT for w in said):
            return True  # (not "isn't fine", "doesn't look good": the condition is there)
    return False


def _negations_spelt_out(text: str) -> str:
    """``text`` with its negations written one way: "cant see", "can't see", "can not see" and
    "cannot see" are all "cannot see"; "isnt", "isn't" are "is not"."""
    low = " ".join(text.lower().replace("\u2019", "'").split())
    low = re.sub(r"\b(?:can'?t|can not|ca n'?t)\b", "cannot", low)
    low = re.sub(
        r"\b(is|was|are|were|does|do|did|could|would|should|has|have|had|wo)n'?t\b", r"\1 not", low
    )
    return re.sub(r"n't\b", " not", low)


_SEEING = frozenset({"see", "spot", "notice", "make", "tell"})


def _seen(doc: Any, m: Mention) -> bool:
    """Whether place ``m`` is what can or cannot be seen from a viewpoint the note gives, not
    where the sight is poor: "can't see the skip from the slab", "the skip isn't visible from
    here" ("can barely make out the market lane" is about the lane)."""
    root = doc[m.start : m.end].root
    seen = (root.dep_ == "dobj" and root.head.lemma_.lower() in _SEEING) or (
        root.dep_ == "nsubj"
        and any(c.lower_ in ("visible", "invisible") for c in root.head.children)
    )
    return seen and any(t.lower_ == "from" and t.i > root.i for t in root.head.subtree)


def _from_source(doc: Any, m: Mention) -> bool:
    """Whether ``m`` is a place the site does not know named after a word of origin ("from",
    "off", "out of") or of direction ("towards"): where something comes from or leads, not
    where it is ("glare off the water", "pier road drops down towards the slipway")."""
    if m.kind != "place":
        return False
    i = m.start - 1
    while i >= 0 and (doc[i].pos_ == "DET" or doc[i].lower_ in ("the", "a", "an")):
        i -= 1
    return i >= 0 and (
        doc[i].lower_ in ("from", "off", "towards", "toward")
        or (doc[i].lower_ == "of" and i > 0 and doc[i - 1].lower_ == "out")
    )


def _after_locative(doc: Any, start: int) -> bool:
    """Whether a locating word ("at", "round", "next to", "out of") stands right before token
    ``start`` (articles and possessives aside)."""
    i = start - 1
    while i >= 0 and (doc[i].pos_ == "DET" or doc[i].lower_ in ("the", "a", "an")):
        i -= 1
    if i < 0:
        return False
    word = doc[i].lower_
    if word in _LOCATIVE:
        return True
    return word in ("to", "of") and i > 0 and doc[i - 1].lower_ in _TO_PLACE | _OF_PLACE


# Going somewhere, said of what may not: "nothing passes under", "nobody goes beneath".
_GOING_UNDER = re.compile(r"(?:pass|go|driv|travel|enter|walk|mov|cross|stand)\w*\s", re.I)


def _locating(doc: Any, m: Mention) -> bool:
    """Whether the place ``m`` is named right after a word locating another by it ("by the
    back gate", "next to the skip")."""
    i = m.start - 1
    while i >= 0 and doc[i].pos_ == "DET":
        i -= 1
    return i >= 0 and doc[i].lower_ in ("by", "near", "beside", "behind", "past", "to", "next")


def _in_adverbial_clause(tok: Any, head: Any) -> bool:
    """Whether ``tok`` stands in an adverbial clause of ``head`` ("once it's dark", "when ...")."""
    node = tok
    for _ in range(12):
        if node.i == head.i or node.head.i == node.i:
            return False
        if node.dep_ == "advcl" and node.head.i == head.i:
            return True
        node = node.head
    return False


def _robots_banned(neg: Any) -> bool:
    """Whether the negation ``neg`` forbids robots, people or anything to be somewhere ("no
    robot under the boxes", "nothing passes under the boom", "no one under the load"): it says
    nothing of the condition there ("nobody welding there" does: no one at work is no work)."""
    low = neg.lower_
    if low == "no" and neg.dep_ == "det":
        noun = neg.head.lemma_.lower()
        return noun in _ROBOT_NOUNS or noun == "one"  # "no vehicles" is no traffic: no ban
    if low in ("nothing", "nobody") and neg.dep_ in ("nsubj", "nsubjpass"):
        return neg.head.lemma_.lower() in _MOTION_LEMMAS | {"travel", "move", "park"}
    return False


def _through_preposition(tok: Any, head: Any) -> bool:
    """Whether ``tok`` hangs from ``head`` through a preposition (not as its object)."""
    node = tok
    for _ in range(12):
        if node.i == head.i or node.head.i == node.i:
            return False
        if node.dep_ in ("pobj", "prep"):
            return True
        node = node.head
    return False


# Where the waiting robot waits, or where it goes next: not the place it waits to enter, when
# the sentence names another ("wait at the drop zone till amr2's through the east pathway",
# "till the lorry at the weighbridge is unloaded, then take customs lane").
_WAIT_AT = re.compile(
    r"\b(?:wait\w*|hold\w*|stop\w*|stay\w*|park\w*|sit tight|queue\w*)(?: \w+){0,2}? "
    r"(?:at|by|in|on|near)(?: the)? $"
)
_NEXT_STEP = re.compile(
    r"(?:,|\band|\.)?\s*\bthen\b|\bafter that\b|\bafterwards\b|"
    # where the robot is sent once the wait is over: "... send it to the workspace"
    r"\b(?:send|move|drive|bring|head|go|proceed)\b(?: (?:it|them|him|her|the \w+|\w*\d))?"
    r"(?: on| back| over| down| up| across)? (?:to|into|in to|onto)\b"
)


def _place_required_free(doc: Any, sent: Any, stext: str, mentions: list[Mention]) -> bool:
    """Whether a place is what must be free first ("the workspace has to be completely empty
    before the arm swings round"), not a robot ("amr1 has to be clear of the skip ...")."""
    req = _REQUIRED_FIRST.search(stext)
    if req is None or not _FREE_WORDS.search(req.group(0)):
        return False
    before = [m for m in mentions if doc[m.start].idx < sent.start_char + req.start()]
    return bool(before) and before[-1].kind in PLACE_KINDS


def _thing_before(sent: Any, cue_char: int, arrival: re.Match[str], after: str) -> str | None:
    """The noun said to arrive: the last noun chunk before the arrival words, after the cue if
    there is one there ("waiting for the scaffold tubes to turn up"), else in the sentence."""
    at = cue_char + arrival.start() - (len(after) - len(after.lstrip()))
    chunks = [
        c
        for c in sent.noun_chunks
        if c.end_char <= at and c.root.pos_ in ("NOUN", "PROPN") and c.root.lemma_ != "robot"
    ]
    after_cue = [c for c in chunks if c.start_char >= cue_char]
    pick = (after_cue or chunks or [None])[-1]
    if pick is None:
        return None
    return re.sub(r"^(?:the|a|an)\s+", "", pick.text, flags=re.IGNORECASE)


def _gated_places(doc: Any, sent: Any, places: list[Mention], cue_char: int) -> list[Mention]:
    """The places a sequence fact may gate: those named, less where the robot waits and what it
    does next after the awaited event, unless nothing else is named."""
    tail = _NEXT_STEP.search(sent.text.lower(), max(0, cue_char - sent.start_char))
    tail_char = sent.start_char + tail.start() if tail is not None else None
    kept = []
    for m in places:
        at = doc[m.start].idx
        head = sent.text[: at - sent.start_char].lower()
        if _WAIT_AT.search(head[-40:]) or (tail_char is not None and at >= tail_char):
            continue
        kept.append(m)
    return kept or places


def _without(text: str, places: Sequence[Mention]) -> str:
    """``text`` without the words of ``places`` ("the handover area is free" names no task)."""
    for m in places:
        text = text.replace(m.text.lower(), " ")
    return text


# Cues that follow what must happen first ("nets need to be on berth 5 before you go").
_ORDER_AFTER = re.compile(r"\b(before|b4|first|then|prior)\b")
_ARRIVE = frozenset({"arrive", "land", "appear", "reach"})
_ARRIVE_PRT = frozenset({"show", "turn", "come", "pull"})  # with "up" / "in"
_PUT = frozenset(
    {"deliver", "drop", "bring", "put", "place", "set", "stack", "leave", "tip", "offload"}
)
_NOT_A_THING = frozenset(
    {
        *("crew", "gang", "driver", "drivers", "worker", "workers", "people", "guys", "lads"),
        *("truck", "trucks", "lorry", "lorries", "forklift", "forklifts", "van", "vehicle"),
        *("delivery", "deliveries", "ship", "vessel", "boat", "crane", "dumper", "dumpers"),
    }
)


def _arriving_thing(sent: Any, mentions: list[Mention], after_char: int) -> Any:
    """The thing a waiting cue awaits the arrival of, by the parse: the subject of "arrive",
    "show up", "turn up", of a passive "delivered" / "dropped", of "be" with a place ("the
    rebar's on the drop zone", "nets need to be on berth five"), or the object of a robot's
    "bring" / "deliver" ("wait for amr1 to bring the adhesive"), or "wait for the X at Y". Not a
    robot, a place, a person or a vehicle (their arrival is traffic, or a task to finish)."""
    taken = {
        i
        for m in mentions
        if m.kind in (*PLACE_KINDS, "robot", "task")
        for i in range(m.start, m.end)
    }
    places = {i for m in mentions if m.kind in PLACE_KINDS for i in range(m.start, m.end)}

    def thing(tok: Any, *, moved: bool = False) -> bool:
        # a place's name that gets delivered names a material ("once the gravel's delivered")
        return bool(
            tok.pos_ in ("NOUN", "PROPN")
            and (tok.i not in taken or (moved and tok.i in places))
            and tok.lower_ not in _NOT_A_THING
            and tok.lower_ not in _TIME_WORDS
            and tok.idx >= after_char
        )

    def located(verb: Any) -> bool:
        doc = verb.doc
        nxt = doc[verb.i + 1] if verb.i + 1 < len(doc) else None
        if (
            nxt is not None
            and nxt.lower_ in ("on", "at", "in", "into", "onto")
            and any(j in places for j in range(nxt.i + 1, min(len(doc), nxt.i + 5)))
        ):
            return True  # "the rebar's on the drop zone" (the parser may hang "on" elsewhere)
        return any(
            c.dep_ == "prep"
            and c.lower_ in ("on", "at", "in", "into", "onto", "to")
            and any(g.i in places for g in c.subtree)
            for c in verb.children
        ) or any(c.lower_ in ("here", "there") for c in verb.children)

    for v in sent:
        lemma = v.lemma_.lower()
        if v.lower_ in ("'s", "’s") and v.dep_ == "case" and v.tag_ == "VBZ":
            if located(v) and thing(v.head):
                return v.head  # "before the rebar's on the drop zone", "'s" read as possessive
            continue
        subj = [c for c in v.children if c.dep_ in ("nsubj", "nsubjpass")]
        if not subj and v.dep_ == "xcomp":
            subj = [c for c in v.head.children if c.dep_ in ("nsubj", "nsubjpass")]
        prt = {c.lower_ for c in v.children if c.dep_ == "prt"}
        arrives = lemma in _ARRIVE or (lemma in _ARRIVE_PRT and prt & {"up", "in"})
        passive = lemma in _PUT and (
            v.tag_ == "VBN" or any(c.dep_ == "auxpass" for c in v.children)
        )
        is_there = lemma in ("be", "'s", "get") and located(v)
        if arrives or passive or is_there:
            for n in subj:
                if thing(n, moved=not is_there):
                    return n
        robots = {i for m in mentions if m.kind == "robot" for i in range(m.start, m.end)}
        if lemma in ("bring", "deliver", "drop", "fetch", "carry") and any(
            c.dep_ == "nsubj" and c.i in robots for c in v.children
        ):
            for n in v.children:
                if n.dep_ == "dobj" and thing(n):
                    return n
        if lemma in ("wait", "hold") or v.lower_.startswith("wait"):
            for p in v.children:
                if p.dep_ == "prep" and p.lower_ in ("for", "on"):
                    for n in p.children:
                        if n.dep_ == "pobj" and thing(n) and located(n):
                            return n
    return None


# A covering laid over a condition: "road plates over the trench", "boards across the hole".
_COVERED = re.compile(
    r"\b(?:plates?|plated|covers?|covered|boards?|boarded|sheets?|mats?|lids?|decking)\b"
    r"[^,;]{0,30}\b(?:over|across|on top of)\s+(?:the\s+|a\s+|an\s+)?(?:[\w-]+\s+){0,2}$"
)
_MOTION_LEMMAS = frozenset(
    {"go", "walk", "pass", "enter", "stand", "drive", "cross", "come", "get", "step"}
)


def _in_since_clause(tok: Any) -> bool:
    """Whether ``tok`` stands in a clause introduced by "since" (a time reference)."""
    node = tok
    for _ in range(6):
        if any(c.dep_ == "mark" and c.lower_ == "since" for c in node.children):
            return True
        if node.head.i == node.i:
            return False
        node = node.head
    return False


# A later clause saying it is all right now: "was slippy this am, fine now", "the electrician has
# isolated the cables; they are safe now".
_FINE_NOW = re.compile(
    r"\b(?:fine|ok|okay|alright|all right|safe|sorted|good|grand)\s+(?:now|again)\b|"
    r"\b(?:now|again)\s+(?:fine|ok|okay|safe|sorted)\b|\bmade safe\b"
)


def _preference(
    subject: str | None,
    value: bool,
    confidence: float,
    span: tuple[int, int],
    zone_label: str | None,
    from_text: bool,
    evidence: str,
) -> Fact:
    """A path preference (``value`` False: avoid) for ``subject``."""
    return Fact(
        category="path_preference",
        subject=subject,
        predicate=INTERO.preferred,
        object=None,
        value=value,
        confidence=confidence,
        span=span,
        zone_label=zone_label,
        subject_from_text=from_text,
        evidence=evidence,
    )


def _another_way(doc: Any, facts: list[Fact]) -> list[Fact]:
    """An order to go another way, said beside a condition at a named place, avoids that place:
    "labourers loading out rubbish by the skip, send amr2 another way"; "amr2 got stuck in the
    muddy area again. Route it some other way." (the sentence before, when its own names none)."""
    out = list(facts)
    sents = list(doc.sents)
    for k, sent in enumerate(sents):
        cue = _GO_OTHER_WAY.search(sent.text.lower())
        if cue is None or not re.search(
            r"\b(?:another|other|different) (?:way|route)\b", cue.group(0)
        ):
            continue

        def conditions(s: Any) -> list[Fact]:
            return [
                f
                for f in out
                if s.start_char <= f.span[0] < s.end_char
                and f.category in ("terrain", "hazard", "localization")
                and f.polarity
                and f.subject_from_text
            ]

        said = [
            f
            for f in out
            if sent.start_char <= f.span[0] < sent.end_char and f.category == "path_preference"
        ]
        if said:
            continue
        named = conditions(sent) or (conditions(sents[k - 1]) if k > 0 else [])
        for subject in dict.fromkeys(f.subject for f in named):
            first = next(f for f in named if f.subject == subject)
            span = (sent.start_char, sent.end_char)
            out.append(_preference(subject, False, 0.6, span, first.zone_label, True, cue.group(0)))
    return out


def _fine_now(doc: Any, clauses: _Clauses, facts: list[Fact]) -> list[Fact]:
    """Conditions a later clause of the sentence calls all right now are negated, when that
    clause names no other place and states no condition of its own."""
    out = list(facts)
    for cs, ce, ms in clauses:
        ok = _FINE_NOW.search(doc.text[cs:ce].lower())
        if ok is None or any(
            f.category in ("terrain", "hazard") and cs <= f.span[0] < ce for f in out
        ):
            continue
        places = {m.iri for m in ms if m.kind in PLACE_KINDS}
        sent = doc[doc.char_span(cs, ce, alignment_mode="expand").start].sent
        for i, f in enumerate(out):
            if (
                f.category in ("terrain", "hazard")
                and f.polarity
                and sent.start_char <= f.span[0] < cs
                and (not places or f.subject in places)
            ):
                out[i] = replace(f, polarity=False)
    return out


def _note(where: tuple[str | None, str | None, bool], span: tuple[int, int], evidence: str) -> Fact:
    """An ``other`` fact (a note) about ``where`` (subject, zone label, named in the text). A
    note is kept as said: "the charger doesn't work" is no absence, so its polarity is true."""
    subject, zlabel, from_text = where
    return Fact(
        category="other",
        subject=subject,
        predicate=RDFS.comment,
        object=None,
        value=None,
        polarity=True,
        confidence=0.3,
        span=span,
        zone_label=zlabel,
        subject_from_text=from_text,
        evidence=evidence,
    )


def _leaving_traffic(doc: Any, mentions: list[Mention], after_char: int) -> bool:
    """Whether people or vehicles are named after ``after_char`` (as what is to leave), or named
    before it and then referred to ("porters all round it, waiting till they've gone")."""
    traffic = [
        m
        for m in mentions
        if m.kind == "hazard" and m.iri in (INTERO.WorkersPresent, INTERO.VehicleTraffic)
    ]
    if any(doc[m.start].idx < after_char for m in traffic) and re.match(
        r"\W*(?:\w+\W+){0,3}?(?:they|them|they'?ve|they'?re|theyve|theyre)\b",
        doc.text[after_char:].lower(),
    ):
        return True
    return any(
        m.kind == "hazard"
        and m.iri in (INTERO.WorkersPresent, INTERO.VehicleTraffic)
        and doc[m.start].idx >= after_char
        for m in mentions
    ) or bool(
        re.search(r"\b(?:everyone|everybody|every1|all of them)\b", doc.text[after_char:].lower())
    )


# People said to have done something, as against being at it: "cleaners been through", "the
# sparky's isolated it", "lads have been round".
_DID_IT = re.compile(
    r"^\W*(?:(?:have|has|had|'ve|'s)\s+)?(?:just\s+|already\s+)?(?:been\b|\w+ed\b)"
)
# A vehicle said to have made something and gone: "has left deep ruts", "'s been".
_MADE_IT = re.compile(
    r"^\W*(?:(?:has|have|had|'s|'ve)\s+)(?:been|left|made|churned|cut|torn|dug|chewed)\b|"
    r"^\W*(?:left|made|churned|tore|chewed)\b"
)
_PEOPLE_ABOUT = re.compile(
    r"^\W*(?:\w+\s+){0,2}?(?:are\s+|is\s+)?(?:about|around|everywhere|all over|on foot|walking|"
    r"milling|wandering|present|in the way)\b"
)


def _agents(doc: Any, facts: list[Fact]) -> list[Fact]:
    """Without the people named as those doing what makes another hazard of the sentence: "the
    electricians have the panel open, live terminals" is the electrical hazard, "dockers step
    round the corner without seeing us" the blind corner; people said to be about ("loads of
    chippies about") stay."""
    out: list[Fact] = []
    for f in facts:
        if f.object in (INTERO.VehicleTraffic, INTERO.WorkersPresent):
            sent = doc.char_span(f.span[0], max(f.span[0] + 1, f.span[1]), alignment_mode="expand")
            lo, hi = (sent.sent.start_char, sent.sent.end_char) if sent is not None else (0, 10**9)
        if f.object == INTERO.VehicleTraffic and f.polarity:
            # a vehicle that made another condition and went: "the dumper has left deep ruts",
            # "ruts where the telehandler's been"
            made = any(
                g.category in ("hazard", "terrain")
                and g.object not in (INTERO.VehicleTraffic, INTERO.WorkersPresent, None)
                and lo <= g.span[0] < hi
                for g in facts
            )
            if made and _MADE_IT.match(doc.text[f.span[1] : f.span[1] + 30].lower()):
                continue
        if f.object == INTERO.WorkersPresent:
            # people who ended another condition ("the gang's moved off, no more welding",
            # "lads have cleared the rubbish", "cleaners been through, not slippy now"): that
            # condition's end is what is said, not where the people are
            ended = any(
                g.category in ("hazard", "terrain")
                and g.object not in (INTERO.WorkersPresent, None)
                and not g.polarity
                and lo <= g.span[0] < hi
                for g in facts
            )
            after = doc.text[f.span[1] : f.span[1] + 30].lower()
            if ended and (not f.polarity or _DID_IT.match(after)):
                continue
            if not f.polarity:
                out.append(f)
                continue
            other = any(
                g.category == "hazard"
                and g.object not in (INTERO.WorkersPresent, INTERO.LocalisationLoss)
                and lo <= g.span[0] < hi
                for g in facts
            )  # negated too: "the electricians isolated the board, cables are dead now"
            if other and not _PEOPLE_ABOUT.match(doc.text[f.span[1] : f.span[1] + 40].lower()):
                continue
        out.append(f)
    return out


def _accounted(facts: list[Fact]) -> list[Fact]:
    """Without the conditions another stated condition explains (``intero:accountsFor``): "mud
    on the ramp, no grip" is mud on the ramp, not also a slippery ramp. Both must be stated, about
    one subject, neither negated."""
    stated = [f for f in facts if f.polarity and f.object]

    def explains(a: Fact, b: Fact) -> bool:
        # one subject, or one of them about no place the text named (the place of the note)
        same = a.subject == b.subject or not (a.subject_from_text and b.subject_from_text)
        return same and a.object in accounted_for_by(str(b.object))

    return [
        f for f in facts if not (f.polarity and f.object and any(explains(a, f) for a in stated))
    ]


# Nouns a vehicle word may modify and still mean vehicles moving ("forklift traffic", "dumper
# route"); other heads make it a thing of its own ("the lorry park", "the truck driver").
_TRAFFIC_HEADS = frozenset(
    {
        *("traffic", "movement", "movements", "route", "routes", "lane", "lanes", "road", "run"),
        *("runs", "activity", "operations", "convoy", "queue", "crossing", "deliveries"),
    }
)
# Vehicles moving, said in the past: traffic reported, not a single past event.
_VEHICLE_MOTION = frozenset(
    {
        *("come", "drive", "fly", "reverse", "race", "speed", "zoom", "go", "pass", "cut"),
        *("back", "pull", "swing", "turn", "move", "charge", "tear", "barrel", "shoot"),
    }
)


def _incidental_vehicles(doc: Any, facts: list[Fact]) -> list[Fact]:
    """Without the vehicle traffic of a vehicle named only in passing: parked, a part of another
    noun ("the lorry park"), the agent of a passive ("cleared by the telehandler") or a single
    vehicle in a past event ("rebar fell off the truck", "close one with a forklift")."""
    out: list[Fact] = []
    for f in facts:
        if (
            f.object == INTERO.VehicleTraffic
            and f.polarity
            # a machine of the site said at work: the evidence is what it does, no vehicle noun
            and not _MACHINE_MOVES.fullmatch((f.evidence or "").lower())
        ):
            tok = _evidence_token(doc, f)
            if tok is not None and _in_passing(tok):
                continue
        out.append(f)
    return out


def _evidence_token(doc: Any, f: Fact) -> Any:
    """The token of the fact's evidence word (its last word) inside the fact's span."""
    words = re.findall(r"\w+", (f.evidence or "").lower())
    if not words:
        return None
    return next((t for t in doc if f.span[0] <= t.idx < f.span[1] and t.lower_ == words[-1]), None)


def _zone_awaited(
    doc: Any, sent: Any, cue: re.Match[str], mentions: list[Mention]
) -> Mention | None:
    """The zone a cue awaits itself, free: "wait for the workspace", "hold for berth 5 to be
    clear". After "on" only when it is to be free: "wait on berth 5" says where to wait."""
    stext = sent.text.lower()
    lead = re.match(r"\s*(?:for |on )?(?:the )?", stext[cue.end() :])
    said = stext[: cue.end() + (lead.end() if lead else 0)]
    prep = re.search(r"\b(for|on)\s+(?:the\s+)?$", said)
    at = sent.start_char + len(said)
    zone = next((z for z in mentions if z.kind == "zone" and doc[z.start].idx == at), None)
    if prep is None or zone is None:
        return None
    last = doc[zone.end - 1]
    tail = doc.text[last.idx + len(last) : sent.end_char].lower()
    if re.match(r"\s*to (?:be )?(?:free|clear|empty|freed|cleared|emptied)\b", tail) or (
        prep.group(1) == "for" and re.match(r"\s*(?:$|[,.;:!-]|(?:and|then|so|before|b4)\b)", tail)
    ):
        return zone
    return None


def _nobody_doing(doc: Any, facts: list[Fact]) -> list[Fact]:
    """An activity nobody does is not going on: "nobody welding there today" is no hot work."""
    out = []
    for f in facts:
        tok = _evidence_token(doc, f) if f.polarity and f.category == "hazard" else None
        before = doc.text[max(0, tok.idx - 12) : tok.idx].lower() if tok is not None else ""
        if tok is not None and re.search(r"\b(?:nobody|no ?-?one|no-body)(?:'s| is)?\s+$", before):
            out.append(replace(f, polarity=False))
        else:
            out.append(f)
    return out


def _in_passing(tok: Any) -> bool:
    if tok.lemma_.lower() == "traffic":
        # traffic is many vehicles moving, never one named in passing; "robot traffic" is the
        # robots' own
        return any(c.dep_ == "compound" and c.lemma_.lower() in _ROBOT_NOUNS for c in tok.children)
    near = [tok.head, *tok.children]
    if any(t.lemma_.lower() in ("park", "parked", "abandon") for t in near) and not any(
        t.lower_ in ("parking", "unparking") for t in near
    ):
        return True  # "lorries parked where the map has open space": standing, not traffic
    if tok.dep_ == "compound" and tok.head.pos_ in ("NOUN", "PROPN"):
        if tok.head.lower_.endswith("ing") and tok.head.i > tok.i:
            return False  # "truck backing in" (a verb the parser took for a noun): moving
        return tok.head.lemma_.lower() not in _TRAFFIC_HEADS
    if tok.dep_ == "pobj" and tok.head.dep_ == "agent":
        return True
    if tok.tag_ != "NN" or any(c.tag_ == "VBG" for c in tok.children):
        return False  # "trucks went through all morning", "wagon reversing at us": traffic
    verb = tok.head
    while verb.pos_ not in ("VERB", "AUX") and verb.head.i != verb.i:
        verb = verb.head
    if verb.tag_ != "VBD" or verb.lemma_.lower() in _VEHICLE_MOTION:
        return False
    return not any(c.lower_ in ("still", "now") for c in verb.children)


# a greeting only where the note starts, after a stop or as "good night": "the night lads" are
# workers of the night shift
_THANKS = re.compile(
    r"(?:\b(?:thanks|thank you|cheers|ta|nice one|good (?:job|work|stuff)|well done|great work)"
    r"|(?:^|[,.!?;:]\s*|\bgood\s+)(?:morning|evening|night)|(?:^|[,.!?;:]\s*)(?:hi|hello|hey))"
    r"[,!]?\s+$"
)


def _not_addressed(doc: Any, mentions: list[Mention]) -> list[Mention]:
    """``mentions`` without the people a note speaks to ("nice one lads", "morning guys, the
    ramp's icy"): no workers there."""
    out = []
    for m in mentions:
        if m.iri == INTERO.WorkersPresent:
            sent = doc[m.start].sent
            lead = doc[sent.start : m.start].text.lower() + " "
            rest = doc[m.end : sent.end]
            if _THANKS.search(lead) and (not len(rest) or rest[0].is_punct):
                continue
        out.append(m)
    return out


def _debris_of_kind(doc: Any, mentions: list[Mention]) -> list[Mention]:
    """``mentions`` without a debris word that a terrain's word right before it says the kind
    of ("rebar offcuts", "loose rebar offcuts": rebar, not debris as well)."""
    out = []
    for m in mentions:
        before = next((b for b in mentions if b.end == m.start), None)
        if (
            m.iri == INTERO.Debris
            and before is not None
            and before.kind == "terrain"
            and doc[before.end - 1].dep_ in ("compound", "amod", "nmod")
            and doc[before.end - 1].head.i in range(m.start, m.end)
        ):
            continue
        out.append(m)
    return out


def _poured_places(doc: Any, mentions: list[Mention]) -> list[Mention]:
    """``mentions`` and the pouring of a place named as what is poured ("they poured the bottom
    of the ramp this morning", "the workspace was poured"): wet concrete, the verb its words;
    without the pouring of rain ("it's pouring down on the ramp")."""
    # "it's pouring down": rain, no concrete
    out = [
        m
        for m in mentions
        if not (
            m.iri == INTERO.WetConcrete
            and any(
                t.lemma_.lower() == "pour"
                and (
                    any(c.dep_ == "nsubj" and c.lower_ == "it" for c in t.children)
                    or (t.i + 1 < len(doc) and doc[t.i + 1].lower_ == "down")
                )
                for t in doc[m.start : m.end]
            )
        )
    ]
    said = {i for m in out for i in range(m.start, m.end)}
    places = [m for m in out if m.kind in PLACE_KINDS]
    for tok in doc:
        if tok.lemma_.lower() != "pour" or tok.pos_ != "VERB" or tok.i in said:
            continue
        objects = [c for c in tok.children if c.dep_ in ("dobj", "nsubjpass")]
        if any(m.start <= t.i < m.end for c in objects for t in c.subtree for m in places):
            out.append(Mention(tok.i, tok.i + 1, "terrain", INTERO.WetConcrete, tok.text))
    return sorted(out, key=lambda m: m.start)


def _place_chunks(doc: Any) -> list[Any]:
    """The spans that may name a place, in order: the noun chunks, each with the number that
    follows and qualifies its head ("at gate one", "berth three": a name's number the parser
    leaves outside the chunk), and the names the parser gives no chunk: a number with its
    modifiers ("gate one is shut", parsed with "one" as the head) and "one" standing for a place
    ("the north one")."""
    chunks: list[Any] = []
    for chunk in doc.noun_chunks:
        nxt = chunk.end
        if (
            nxt < len(doc)
            and doc[nxt].pos_ == "NUM"
            and doc[nxt].head.i == chunk.root.i
            and doc[nxt].dep_ in ("nummod", "appos", "npadvmod")
        ):
            chunk = doc[chunk.start : nxt + 1]
        chunks.append(chunk)
    for tok in doc:
        mods = [c.i for c in tok.children if c.dep_ in ("compound", "amod", "det", "nmod")]
        # "Berth #5", "gate no. 2": the sign between a name and its number
        sign = 1 if tok.i > 0 and doc[tok.i - 1].lower_ in ("#", "no", "no.", "nr") else 0
        anaphor = tok.lower_ == "one" and len(mods) >= 2
        if anaphor or (
            tok.pos_ == "NUM"
            and mods
            and max(mods) == tok.i - 1 - sign
            and not any(c.start <= tok.i < c.end for c in chunks)
        ):
            chunks.append(doc[min(mods) : tok.i + 1])
    return sorted(chunks, key=lambda c: c.start)


# Words for the record's own place.
_HERE_WORDS = re.compile(r"\b(?:here|this (?:spot|bit|place|point|location|end|side))\b")


def _carried_places(doc: Any, facts: list[Fact], places: list[Mention], ctx: Context) -> list[Fact]:
    """A sentence that names no place goes on about the one the sentence before named ("The
    gantry is moving boxes above berth 5. Robots shall not pass under the load."): its facts
    put on the record's own place go on that place, when that sentence named one place only."""
    sents = list(doc.sents)
    carried: dict[int, Mention] = {}
    for i, sent in enumerate(sents[1:], 1):
        if any(sent.start <= m.start < sent.end for m in places) or _HERE_WORDS.search(
            sent.text.lower()
        ):
            continue  # "The ramp is icy. Here it's fine": the record's own place
        before = [m for m in places if sents[i - 1].start <= m.start < sents[i - 1].end and m.iri]
        # of a zone and a thing in it ("the gantry ... above berth 5"), the zone
        before = [m for m in before if m.kind == "zone"] or before
        if len({m.iri for m in before}) == 1:
            carried[i] = before[-1]
        elif not before and i - 1 in carried:
            carried[i] = carried[i - 1]  # "Mud on the ramp. Slowed it. Ruts too."
    # a wait said before its reason ("bot7 holding. gantry lifting over q3."): the place the
    # next sentence names, when that is one
    ahead: dict[int, Mention] = {}
    for i, sent in enumerate(sents[:-1]):
        if any(sent.start <= m.start < sent.end for m in places) or _HERE_WORDS.search(
            sent.text.lower()
        ):
            continue
        after = [m for m in places if sents[i + 1].start <= m.start < sents[i + 1].end and m.iri]
        after = [m for m in after if m.kind == "zone"] or after
        if len({m.iri for m in after}) == 1:
            ahead[i] = after[0]
    if not carried and not ahead:
        return facts
    out = []
    for f in facts:
        at = next((i for i, s in enumerate(sents) if s.start_char <= f.span[0] < s.end_char), None)
        place = carried.get(at) if at is not None else None
        pre = f.precondition
        if place is None and pre is not None and at is not None:
            place = ahead.get(at)
        if (
            place is not None
            and pre is not None
            and pre.gates is not None
            and pre.gates in (ctx.subject, ctx.zone)
        ):
            # "bot7 holding top of market lane. bot3 still in it. release when bot3 exits": the
            # wait gates the lane, not the record's place
            at_zone = place.iri if pre.at_zone == pre.gates else pre.at_zone
            out.append(replace(f, precondition=replace(pre, gates=place.iri, at_zone=at_zone)))
            continue
        if (
            place is None
            or f.category in ("task_sequence", "other", "path_preference", "traffic_rule")
            or f.subject_from_text
            or f.subject != ctx.subject
        ):
            out.append(f)
        else:
            out.append(replace(f, subject=place.iri, zone_label=place.text, subject_from_text=True))
    return out


# Words that may stand between two places a condition is said of ("ice on both pier road and
# quay 3", "iced over, and so is pier road", "lost the fix by the cabin and again by the stack").
_JOINING_PLACES = frozenset(
    {"and", "&", "plus", ",", "the", "on", "at", "in", "by", "near", "round", "around", "beside"}
    | {"so", "is", "are", "'s", "again", "then", "also", "too", "both", "along", "across"}
)
# ... and after the second ("and the pier road too")
_AFTER_JOINED = frozenset(
    {"too", "as", "well", "also", ",", ".", "!", "both", "now", "today", "again", "is", "are"}
    | {"'s", "'re"}
)
_SPREADING = frozenset({"terrain", "hazard", "localization", "speed_limit"})


def _coordinated_places(doc: Any, facts: list[Fact], places: list[Mention]) -> list[Fact]:
    """Facts of a condition said of one place copied to a place joined to it with nothing
    said of its own ("q3 is iced over and the pier road too", "customs lane and pier road are
    both flooded"): two places, one condition, a fact for each."""
    out = list(facts)
    for p in places:
        if not p.iri or any(f.subject == p.iri for f in out):
            continue
        p_start = doc[p.start].idx
        sent = doc[p.start].sent
        for f in facts:
            if (
                f.category not in _SPREADING
                or not f.subject_from_text
                or f.subject == p.iri
                or not sent.start_char <= f.span[0] < sent.end_char
            ):
                continue
            m = next(
                (
                    x
                    for x in places
                    if x.iri == f.subject and sent.start <= x.start < p.start and x is not p
                ),
                None,
            )
            if m is None or _between_bound(doc, m) or _between_bound(doc, p):
                continue
            m_end = doc[m.end - 1].idx + len(doc[m.end - 1])
            after_m = m_end if f.span[0] > p_start else max(m_end, f.span[1])
            between = [t for t in doc[m.end : p.start] if t.idx >= after_m]
            if not any(t.lower_ in ("and", "&", "plus", "again") for t in between) or any(
                t.lower_ not in _JOINING_PLACES for t in between
            ):
                continue
            if any(
                t.lower_ not in _AFTER_JOINED and not f.span[0] <= t.idx < f.span[1]
                for t in doc[p.end : sent.end]
            ):
                continue  # something else is said of the second place
            out.append(
                replace(f, subject=p.iri, zone_label=p.text, place_unresolved=p.kind == "place")
            )
            break
    return out


def _placed_once(facts: list[Fact]) -> list[Fact]:
    """Without a condition about the record's place when the note states the same condition at
    a place it names ("box hanging off the gantry over berth 5, never pass under it")."""
    named = {
        (f.object, f.polarity)
        for f in facts
        if f.subject_from_text and f.object is not None and f.category != "task_sequence"
    }
    return [
        f
        for f in facts
        if f.subject_from_text
        or f.category not in ("terrain", "hazard", "localization")
        or (f.object, f.polarity) not in named
    ]


def _dry_beside_ended_wet(doc: Any, facts: list[Fact]) -> list[Fact]:
    """Without a "dry" said beside a wet condition said ended on the same place in the same
    sentence ("puddles gone off the west pathway, it's dry"): the ended condition is the claim,
    dry ground adds nothing. A sentence of its own ("Pier road is dry now. The plates there are
    not slippy any more") states it."""
    starts = [s.start_char for s in doc.sents]

    def sentence(f: Fact) -> int:
        return sum(1 for a in starts if a <= f.span[0])

    wet_ended = {
        (f.subject, sentence(f))
        for f in facts
        if not f.polarity
        and f.object is not None
        and str(f.object) in incompatible_with(INTERO.DryGround)
    }
    return [
        f
        for f in facts
        if not (
            f.object == INTERO.DryGround and f.polarity and (f.subject, sentence(f)) in wet_ended
        )
    ]


def _awaited_absence(facts: list[Fact]) -> list[Fact]:
    """Without the people or traffic said to be gone in a sentence that waits for a place to be
    free ("hold until nobody's left in the drop off area"): their absence is what is awaited,
    not a report that the place has none now."""
    free = [
        f.span
        for f in facts
        if f.precondition is not None and f.precondition.kind == "WorkspaceFree"
    ]
    return [
        f
        for f in facts
        if f.polarity
        or f.object not in (INTERO.WorkersPresent, INTERO.VehicleTraffic)
        or not any(lo <= f.span[0] < hi for lo, hi in free)
    ]


def _bounded_rule(facts: list[Fact], sequence: list[Fact], sent: Any) -> list[Fact]:
    """The sequence facts left when the sentence states a standing rule until some work is done
    ("stay out of customs lane till the inspection is done", "avoid pier road til the
    resurfacing's finished"): the rule, bounded, is what is said, not a wait for the work."""
    lo, hi = sent.start_char, sent.end_char
    stext = sent.text.lower()
    ruled = [
        f
        for f in facts
        if lo <= f.span[0] < hi
        and (
            (f.predicate == INTERO.keepOut and f.polarity)
            or (f.category == "path_preference" and f.value is False)
        )
    ]
    if not ruled or not re.search(r"\b(" + _UNTIL_SPELLINGS + r")\b", stext):
        return sequence
    if re.search(
        r"\b(?:(?:don'?t|do not|dont|never|not) (?:enter|go|take|send|move|head)|no go)\b", stext
    ):
        return sequence  # "don't go in till it's done": a wait (the caller drops the rule)
    return [f for f in sequence if f.object != INTERO.TaskCompleted]


def _explained_by_sequence(
    facts: list[Fact], sequence: list[Fact], doc: Any, sent: Any, mentions: list[Mention]
) -> list[Fact]:
    """The sentence's facts without those its precondition explains: "don't enter berth 5
    while bot9's charging there" forbids entry only for a while (no standing no-entry rule);
    "amr2 has right of way through the east pathway" between robots orders them (no give-way
    rule); "nobody else on q3" speaks of robots, not of workers."""
    lo, hi = sent.start_char, sent.end_char
    stext = sent.text.lower()
    conditional = re.search(r"\b(" + _UNTIL_SPELLINGS + r"|while|once|before|b4)\b", stext)
    robot_priority = any(
        m.kind == "robot"
        and re.match(
            r"\s*(?:has|have|gets?|'s got) (?:the )?(?:priority|right of way)",
            stext[doc[m.end - 1].idx + len(doc[m.end - 1]) - lo :],
        )
        for m in mentions
    )
    awaited_work = any(
        f.object in (INTERO.TaskCompleted, INTERO.ObjectAvailableAt) for f in sequence
    )
    labels = {
        (f.precondition.object_label or "").lower()
        for f in sequence
        if f.precondition is not None and f.precondition.object_label
    }
    occupancy = {
        f.precondition.gates
        for f in sequence
        if f.precondition is not None
        and f.precondition.kind in ("WorkspaceFree", "PathwayClearedBy")
        and f.precondition.gates
    }
    # where the awaited event is told: after a cue of time ("once the gang are off it")
    awaited_from = min(
        (
            lo + c.end()
            for f in sequence
            if f.precondition is not None
            for c in [re.search(r"\b(" + _UNTIL_SPELLINGS + r"|once|before|b4|when)\b", stext)]
            if c is not None
        ),
        default=hi,
    )
    out = []
    for f in facts:
        if lo <= f.span[0] < hi:
            if awaited_work and f.object in (INTERO.VehicleTraffic, INTERO.WorkersPresent):
                continue  # "lorry unloading at the weighbridge, wait till it's done"
            if f.span[0] >= awaited_from and (
                f.object in _ACTIVITIES or f.object == INTERO.WorkersPresent or not f.polarity
            ):
                continue  # "once the gang are off it", "before the pour is done": awaited
            if f.category == "terrain" and (f.evidence or "").lower() in labels:
                continue  # "b4 the rebar's on the drop zone": the rebar awaited, no ground
            if (
                f.predicate == INTERO.keepOut
                and conditional
                and re.search(r"\b(?:(?:don'?t|do not|dont|never) (?:enter|go in)|no go\b)", stext)
            ):
                continue
            if f.object == INTERO.GiveWay and robot_priority:
                continue
            if (
                f.category == "path_preference"
                and f.value is False
                and occupancy
                and f.subject in occupancy
            ):
                continue  # "keep off quay 3 as long as another robot is on it": only meanwhile
        out.append(f)
    return out


def _gated(f: Fact) -> str:
    """The place a precondition is about (its gated zone), "" for other facts."""
    if f.precondition is None:
        return ""
    return f.precondition.gates or f.precondition.at_zone or ""


def _place_words(words: str) -> str:
    return re.sub(r"^(?:the|a|an)\s+", "", words.strip(), flags=re.IGNORECASE).strip(" ,.;:!?")


# a rule said not needed: "no need to give way here", "robots no longer need to keep left"
_RULE_NOT_NEEDED = re.compile(
    r"\b(?:no (?:longer )?(?:any )?need (?:to|for)|needn'?t|need not|"
    r"(?:do|does)(?:n'?t| not) (?:have|need) to|no (?:longer )?(?:required|necessary) to)\s*$"
)


def _typed_rules(ctext: str, sent_text: str = "") -> list[tuple[str, str, bool, str | None]]:
    """``(rule type, words, polarity, detail)`` of each typed traffic rule a clause states (the
    detail, a direction or whom to give way to, may stand elsewhere in its sentence)."""
    sent_text = sent_text or ctext
    out: list[tuple[str, str, bool, str | None]] = []
    for rule_type, pattern in _RULE_TYPES:
        m = pattern.search(ctext)
        if m is None:
            continue
        before = ctext[: m.start()]
        polarity = (
            not re.search(r"\b(no longer|not|n't|isn't|never|no more)\s*(?:\w+\s+)?$", before)
            and not _RULE_NOT_NEEDED.search(before)
            and not re.search(r"\b(anymore|any more|lifted|cancelled|over)\b", ctext[m.end() :])
        )
        detail = None
        if rule_type == "OneWay":
            d = _ONE_WAY_DETAIL.search(ctext) or _ONE_WAY_DETAIL.search(sent_text)
            detail = d.group(0) if d else None
        elif rule_type == "GiveWay":
            d = _GIVE_WAY_DETAIL.search(ctext)
            detail = d.group("what").strip() if d else None
        out.append((rule_type, m.group(0), polarity, detail))
    for rule_type, pattern in _MANOEUVRES:
        m = pattern.search(ctext)
        if m is None or any(r[0] == rule_type for r in out) or not _FORBIDDING.search(ctext):
            continue
        if rule_type != "OneWay" and re.search(r"\b(?:allowed|ok|fine) (?:again|now)\b", ctext):
            continue  # "overtaking's allowed again": no rule now
        detail = None
        if rule_type == "OneWay":
            d = _ONE_WAY_DETAIL.search(ctext) or _ONE_WAY_DETAIL.search(sent_text)
            detail = d.group(0) if d else None
        out.append((rule_type, m.group(0), True, detail))
    return out


# Words people use to address a crew ("cheers, lads"), not "workers" or "people", which a terse
# note lists as what is there ("ramp: mud, workers").
_ADDRESS_WORDS = frozenset(
    {"lads", "guys", "folks", "mate", "mates", "boys", "gents", "chaps", "fellas", "team"}
    | {"everyone", "everybody", "y'all", "yall", "all"}
)


_CURED_EVENT = re.compile(
    r"\b(?:concrete|slab|screed|pour)\b(?:\s+\w+){0,2}?(?:\s+|(?='s))(?:has |have |'s |is |now )*"
    r"(?:cured|set(?! (?:up|out|down|off|aside)\b)|hardened|gone off)\b"
)


def _is_crane(entry: LexEntry) -> bool:
    """Whether a place of the site is a crane (by its label or its crane base class)."""
    return bool(re.search(r"\b(crane|gantry)\b", entry.label.lower())) or any(
        c.endswith("#CraneBase") for c in entry.classes
    )


def _is_plant(entry: LexEntry) -> bool:
    """Whether a place of the site is a machine parked on it (a reach stacker, a digger)."""
    return any(c.endswith("#ParkedMachinery") for c in entry.classes)


_WORD = re.compile(r"\w+")
# Verbs in -ing that say where a thing is or how it is, not that it is at work.
_STILL_LEMMAS = frozenset(
    {"park", "stand", "sit", "wait", "idle", "block", "rest", "stop", "leak", "lie", "charge"}
    | {"be", "stay", "remain", "break", "need", "get", "look", "seem", "shelter", "hold"}
    # what it causes, not what it does: "gantry causing multipath"
    | {"cause", "make", "create", "give", "interfere", "affect", "throw", "kick"}
)
# Words between a machine's name and what it is doing ("the gantry's still trundling").
_DOING_LEAD = frozenset(
    {"is", "'s", "are", "'re", "was", "were", "still", "now", "keeps", "kept", "been", "just"}
    | {"constantly", "always", "forever", "busy", "currently", "again"}
)


def _doing(doc: Any, end: int, ctext: str, start: int) -> re.Match[str] | None:
    """What a machine named up to token ``end`` is doing, said by a verb in -ing right after its
    name ("reach stacker shuffling boxes", "the gantry keeps trundling up and down"), as a match
    in the clause's text ``ctext`` (which starts at character ``start``); None for a verb of
    standing still ("parked", "waiting", "blocking the lane")."""
    i = end
    while i < len(doc) and i - end < 3 and doc[i].lower_ in _DOING_LEAD:
        i += 1
    if i >= len(doc):
        return None
    tok = doc[i]
    if not tok.lower_.endswith("ing") or tok.tag_ != "VBG" or tok.lemma_.lower() in _STILL_LEMMAS:
        return None
    return _WORD.match(ctext, max(0, tok.idx - start))


def _work_ended(root: Any) -> bool:
    """Whether the work ``root`` names is said ended by the verb it is the object of ("finished
    lifting", "completed the lifts", "stopped operating") or a participle on it ("done
    lifting")."""
    if root.dep_ in ("xcomp", "dobj", "pcomp") and root.head.lemma_.lower() in _ENDING_LEMMAS:
        return not any(c.dep_ == "neg" for c in root.head.children)
    return any(c.dep_ == "amod" and c.lower_ in ("done", "finished") for c in root.children)


def _ended_inside(m: Mention) -> bool:
    """Whether the words matched themselves say the condition ended: "the cranes have stopped
    working", "the concrete has cured"."""
    low = m.text.lower()
    if m.iri in _ACTIVITIES and _STOPPED.search(low):
        return True
    return m.iri == INTERO.WetConcrete and _CURED_EVENT.search(low) is not None


def _in_context(doc: Any, mentions: list[Mention]) -> list[Mention]:
    """The lexicon's mentions as their sentence reads them: without the crew a note speaks to
    and a "drop" that is a delivery or a signal; "the concrete has cured" as wet concrete (ended,
    see :func:`_ended_inside`), not the paved ground "cured concrete" would name."""
    return [
        _read_in_context(doc, m)
        for m in mentions
        if not _vocative(doc, m)
        and not _dropping_not_falling(doc, m)
        and not _across_place(m, mentions)
        and not _a_time_of_day(doc, m)
        and not _landmark(doc, m, mentions)
        and not _names_a_thing(doc, m)
        and not _said_of_a_sensor(doc, m)
        and not _people_knocked_off(doc, m)
    ]


def _people_knocked_off(doc: Any, m: Mention) -> bool:
    """Whether "knocked off" is people stopping work ("crew have knocked off", "the lads
    knocked off early"), not something knocked off a height."""
    if m.iri != INTERO.FallingDebris or not m.text.lower().startswith("knock"):
        return False
    verb = doc[m.start]
    return any(
        c.dep_ == "nsubj"
        and (
            c.lemma_.lower() in _PERSON_WORDS
            or c.lower_ in ("they", "we", "everyone", "everybody", "workers", "people", "trades")
        )
        for c in verb.children
    )


def _said_of_a_sensor(doc: Any, m: Mention) -> bool:
    """Whether the words matched are what a sensor is said to be ("the GPS is rubbish", "lidar's
    junk by the mast"): its working, not a condition of the ground."""
    root = doc[m.start : m.end].root
    if root.dep_ not in ("attr", "acomp") or root.head.lemma_.lower() not in _BECOMING_VERBS:
        return False
    return any(
        c.dep_ in ("nsubj", "nsubjpass")
        and (c.lower_ in _NO_SUBJECT_PLACE or _POSITIONING.fullmatch(c.lower_) is not None)
        for c in root.head.children
    )


# Things a ground's word may name by what they hold or make ("the ice plant", "sand bags")
_THING_HEADS = frozenset(
    {"plant", "delivery", "lorry", "truck", "wagon", "bag", "machine", "factory", "store"}
    | {"shed", "box", "pallet", "bin", "silo", "bunker", "merchant", "supplier", "order", "van"}
)


# What puts the thing's load on the ground: "the sand delivery's spilled", "got tipped"
_SPILLING = frozenset({"spill", "tip", "dump", "split", "burst", "fall", "drop", "spread", "empty"})


def _names_a_thing(doc: Any, m: Mention) -> bool:
    """Whether a ground's word names a thing by what it holds or makes, not the ground: "the ice
    plant", "the ice delivery", "sand bags" (not "ice patch", "gravel track", nor a sand
    delivery spilled)."""
    if m.kind != "terrain" or m.end - m.start != 1:
        return False
    tok = doc[m.start]
    if tok.dep_ != "compound" or tok.head.lemma_.lower() not in _THING_HEADS:
        return False
    # what it held on the ground: "the sand delivery's spilled across the lane"
    return tok.head.head.lemma_.lower() not in _SPILLING


# What goes wrong with a thing: "no GPS dropouts", "no signal problems"
_FAULT_NOUNS = frozenset(
    {"dropout", "drop-out", "problem", "issue", "trouble", "error", "glitch", "fault", "loss"}
    | {"jump", "drama", "bother", "outage"}
)


def _read_in_context(doc: Any, m: Mention) -> Mention:
    """One mention as its sentence reads it (see :func:`_in_context`)."""
    if (
        m.kind == "hazard"
        and m.end - m.start >= 2
        and doc[m.start].lower_ == "no"
        and m.end < len(doc)
        and doc[m.end].lemma_.lower() in _FAULT_NOUNS
        and doc[m.end - 1].head.i == m.end
    ):
        # "no GPS dropouts": the "no" of a phrase for the loss ("no gps") says none of the
        # faults it names, the loss said absent (not "no gps signal": a loss)
        start = m.start + 1
        while start < m.end - 1 and doc[start].lower_ in ("more", "any"):
            start += 1
        return replace(m, start=start, end=m.end + 1, text=doc[start : m.end + 1].text)
    return (
        replace(m, iri=INTERO.WetConcrete)
        if m.iri == INTERO.PavedGround and _CURED_EVENT.search(m.text.lower())
        # "no more lifts over the drop zone", "the crane lift over the yard": lifts are the
        # crane's work
        else replace(m, iri=INTERO.CraneOperation)
        if m.iri == INTERO.OverheadLoad
        and doc[m.start].lemma_.lower() == "lift"
        and doc[m.start].pos_ == "NOUN"
        else m
    )


# The robot's own load, not one overhead: "with a load on", "load bouncing", "its load" (not
# "with a load on the hook")
_PAYLOAD = re.compile(
    r"\b(?:with (?:a|the|her|its|his) (?:full )?load"
    r"(?!\s+(?:on|in|over|under) (?:the|its|his|her|a)\b)(?: on)?"
    r"|(?:its|her|his|the robot'?s|the bot'?s|our) load"
    r"|load(?:'s| is| keeps| was)? (?:bounc|jump|rattl|slid|wobbl|slipp|shift)\w*"
    r"|carrying (?:a|the) load)\b"
)
# What wheels do in soft ground, mud or loose stuff alike ("wheels sinking", "tyres dig in")
_SINKING_LEMMAS = frozenset({"sink", "dig", "spin", "bog", "bury"})
# Loose stuff wheels sink in, by the words of its names (a zone's name included: "the gravel
# patch"); its condition, and the condition gravel is when wheels sink in it
_LOOSE_STUFF = {
    "gravel": INTERO.LooseGravel,
    "shingle": INTERO.LooseGravel,
    "chippings": INTERO.LooseGravel,
    "stones": INTERO.LooseGravel,
    "sand": INTERO.Sand,
    "snow": INTERO.Snow,
}
_SINKS_IN = frozenset(_LOOSE_STUFF.values()) | {INTERO.Gravel}


def _sinking_in(doc: Any, mentions: list[Mention]) -> tuple[list[Mention], list[Mention]]:
    """Wheels sinking where a sentence names loose stuff are its looseness, no mud: "pea shingle
    all over the yard, wheels digging in" is loose gravel alone; "gravel over the sidings, wheels
    sinking" is loose gravel, not gravel and mud; "not the gravel patch, wheels sink in that
    stuff" is loose gravel (the patch's name says what). Mud named as mud stays mud. Returns
    the mentions and the sinking words read as the loose stuff's."""
    sinking = [
        m
        for m in mentions
        if m.iri == INTERO.Mud
        and any(t.lemma_.lower() in _SINKING_LEMMAS for t in doc[m.start : m.end])
    ]
    out = list(mentions)
    absorbed: list[Mention] = []
    for m in sinking:
        sent = doc[m.start].sent
        near = [z for z in out if z is not m and sent.start <= z.start < sent.end]
        stuff = [z for z in near if z.iri in _SINKS_IN]
        named = [
            _LOOSE_STUFF[t.lower_]
            for z in near
            if z.kind in ("zone", "obstacle")
            for t in doc[z.start : z.end]
            if t.lower_ in _LOOSE_STUFF
        ]
        if not stuff and not named:
            continue
        out = [
            replace(z, iri=INTERO.LooseGravel) if z in stuff and z.iri == INTERO.Gravel else z
            for z in out
            if z is not m
        ]
        if stuff:
            absorbed.append(m)
        else:
            out.append(replace(m, iri=named[0]))
    return sorted(out, key=lambda m: m.start), absorbed


def _a_time_of_day(doc: Any, m: Mention) -> bool:
    """Whether darkness is named as a time ("a slow zone after dark", "until dark")."""
    return (
        m.iri == INTERO.LimitedVisibility
        and doc[m.start].lower_ == "dark"
        and m.start > 0
        and doc[m.start - 1].lower_ in ("after", "before", "till", "until", "til", "by", "at")
    )


# Words that put a thing as where something else is or what to keep from.
# Rules of movement said in a sentence: a ground named in it is where the rule holds.
_RULE_CUES = re.compile(
    r"\b(?:keep (?:left|right)|give way|yield|no reversing|one[- ]way|stay off)\b"
)
# (a named one: "by the drainage pit", not "near unfinished structures", which is the hazard)
_LANDMARK_BEFORE = re.compile(
    r"(?:\b(?:by|near|round|around|beside|next to|past|behind|outside|from)\s+(?:the|that|this)|"
    r"\b(?:keep|stay)(?:ing)? (?:\w+ )?(?:out of|away from|clear of|off)\s+(?:the |a |an |that "
    r"|this )?)\s*(?:\w+ )?$"
)


# Verbs of working a material (its object is no ground condition): "cutting rebar".
# (not "tie", "fix", "lay": rebar tied on a slab stays there, the ground it makes)
_WORKING_VERBS = frozenset(
    {"cut", "weld", "bend", "grind", "saw", "drill", "lift", "hoist", "carry", "lug", "load"}
    | {"unload", "sort", "fetch", "move", "shift", "bag"}
)
# Verbs that say what a thing is or has become: "the road is / looks / has turned to mud".
_BECOMING_VERBS = frozenset(
    {"be", "look", "seem", "get", "become", "turn", "stay", "remain", "feel"}
)


def _subject_places(doc: Any, mentions: list[Mention], anchor: int) -> list[Mention]:
    """The first place inside the subject of what the condition at ``anchor`` is said to be
    ("the haul road is pure mud from the top strip down to the yard": the road, not the yard;
    "top of the haul road by the fence is all ruts": the road); none when the subject is an
    agent ("the crane is hoisting containers above quay 3") or holds a condition ("mud on the
    ramp by the gate is deep")."""
    tok = doc[anchor]
    for _ in range(4):
        subj = [c for c in tok.children if c.dep_ in ("nsubj", "nsubjpass")]
        if subj:
            if subj[-1].dep_ == "nsubj" and tok.lemma_ not in _BECOMING_VERBS:
                return []
            inside = {t.i for t in subj[-1].subtree}  # of two, the one next to the verb
            if (
                any(m.kind in ("terrain", "hazard") and m.start in inside for m in mentions)
                or anchor in inside
            ):
                return []
            found = [
                m
                for m in mentions
                if m.kind in PLACE_KINDS and doc[m.start : m.end].root.i in inside
            ]
            # a place the site knows before one it does not ("the last stretch near the skip")
            found.sort(key=lambda m: (m.kind == "place", m.start))
            return found[:1]
        if tok.head.i == tok.i:
            break
        tok = tok.head
    return []


def _landmark(doc: Any, m: Mention, mentions: list[Mention]) -> bool:
    """Whether a hazard is named only as where something else is or what to keep from: "muddy
    as hell by the drainage pit", "nails all over the floor round the lift pit", "keep out of
    the basement dig" (the other condition, or the rule, is what is said)."""
    sent = doc[m.start].sent
    if m.kind == "terrain" and m.iri in (INTERO.Ramp, INTERO.PavedGround):
        # "deck plates at the ferry ramp are slippery", "keep left going down the ramp": a
        # ground that names where another condition or a rule is
        head = doc.text[max(sent.start_char, doc[m.start].idx - 30) : doc[m.start].idx].lower()
        if not re.search(
            r"\b(?:at|on|down|up|of|to|onto|off|by|near|round|past)\s+(?:the|that|this)\s+"
            r"(?:[\w-]+ )?$",
            head,
        ):
            return False
        low = sent.text.lower()
        return any(
            o is not m and o.kind in ("terrain", "hazard") and sent.start <= o.start < sent.end
            for o in mentions
        ) or bool(_RULE_CUES.search(low))
    if m.kind != "hazard" or m.iri not in (INTERO.Excavation, INTERO.UnfinishedStructure):
        return False
    before = doc.text[max(sent.start_char, doc[m.start].idx - 40) : doc[m.start].idx].lower()
    lead = _LANDMARK_BEFORE.search(before)
    if lead is None:
        return False
    if re.search(r"\b(?:keep|stay)", lead.group(0)):
        return True
    return any(
        o is not m and o.kind in ("terrain", "hazard") and sent.start <= o.start < sent.end
        for o in mentions
    )


def _across_place(m: Mention, mentions: list[Mention]) -> bool:
    """Whether a condition's words reach into a place's name without holding it: "snow cleared
    off the drop zone" names the drop zone, not anything "off the drop"."""
    if m.kind not in ("terrain", "hazard"):
        return False
    return any(
        p.kind in ("zone", "obstacle")
        and m.start < p.end
        and p.start < m.end
        and not (m.start <= p.start and p.end <= m.end)
        and not (p.start <= m.start and m.end <= p.end)
        for p in mentions
    )


def _dropping_not_falling(doc: Any, m: Mention) -> bool:
    """Whether a "drop" read as falling debris means a delivery or a signal instead: "pallets
    dropped off at berth 5", "taxis dropping off for the ferry", "the GPS keeps dropping out",
    "the ground drops away"."""
    if m.iri != INTERO.FallingDebris:
        return False
    drops = [t for t in doc[m.start : m.end] if t.lemma_.lower() == "drop"]
    if not drops:
        return False
    nxt = [t.lower_ for t in doc[drops[-1].i + 1 : drops[-1].i + 3]]
    if nxt[:1] in (["out"], ["away"]):
        return True
    return nxt[:1] == ["off"] and (len(nxt) < 2 or nxt[1] in ("at", "for", "to", "outside", "by"))


# Verbs of saying and thinking: people who "say", "reckon" or "want" something are a source.
_SAYING_LEMMAS = frozenset(
    {"say", "reckon", "tell", "ask", "want", "think", "report", "warn", "mention", "suggest"}
    | {"recommend", "advise", "confirm", "radio", "shout", "request"}
)


def _names_no_place(root: Any) -> bool:
    """Whether a noun chunk with this head names no place, whatever words it shares with place
    names: how one goes ("back to normal speed", "the shortcut over the gravel"), an event or a
    time ("delivery due at the north gate", "at 10 o'clock"), or people ("a permit from the site
    manager")."""
    words = {root.lower_, root.lemma_.lower()}
    if root.lower_ == "way" and any(
        c.dep_ == "amod" and c.lower_ in ("long", "longer", "longest", "roundabout")
        for c in root.children
    ):
        return True  # "the long way round": how one goes, no place
    if root.lower_ in ("shortcut", "shortcuts") and root.i + 1 < len(root.doc):
        # a way of going named by where it goes: "the shortcut over the gravel patch"
        return root.doc[root.i + 1].lower_ in ("over", "through", "thru", "across", "via")
    return bool(words & _NEVER_PLACE) or bool(words & _PERSON_WORDS)


def _speaker_or_owner(doc: Any, m: Mention) -> bool:
    """Whether a mention of people names whose word or whose thing it is, not who is there: "the
    banksman says keep 3 m off", "lads reckon customs lane's the best way", "the brickies'
    mixer", "brickies' sand all round the mixer"."""
    if m.iri != INTERO.WorkersPresent:
        return False
    last = doc[m.end - 1]
    owned = m.end + 1 < len(doc) and doc[m.end].tag_ == "POS" and doc[m.end + 1].tag_ != "VBG"
    if owned or (last.dep_ == "poss" and last.head.pos_ in ("NOUN", "PROPN")):
        return True  # not "the crew's pouring the slab"
    # who says it, or one of them ("Dave on the crane crew wanted me to...", "Dave, crane crew,
    # asked me to slow it")
    who = last
    while who.dep_ in ("pobj", "prep", "appos", "compound") and who.head.i != who.i:
        who = who.head
    if who.dep_ in ("nsubj", "nsubjpass") and who.head.lemma_.lower() in _SAYING_LEMMAS:
        return True
    # the parse often takes "says" for a plural noun: the word itself, right after
    nxt = doc[m.end].lower_ if m.end < len(doc) else ""
    return nxt in ("says", "said", "reckons", "reckon", "reckoned", "wants", "asked", "told")


def _rule_traffic(doc: Any, m: Mention) -> bool:
    """Whether vehicles are named as a traffic rule's words, not as being there: "two way
    traffic allowed again", "one-way, with traffic travelling from east to west", "keep left,
    trucks use the right", "right side is for the trucks"."""
    if m.iri != INTERO.VehicleTraffic:
        return False
    sent = doc[m.start].sent
    before = doc[max(sent.start, m.start - 5) : m.start].text.lower()
    after = doc[m.end : min(sent.end, m.end + 3)].text.lower()
    if re.match(r"(?:use|uses|have|get|keep to|on) (?:the )?(?:right|left)\b", after) or re.search(
        r"\b(?:right|left)(?: hand)?(?: side| lane)?(?: is)? for(?: the)?$", before
    ):
        return True
    if doc[m.start : m.end].text.lower() != "traffic":
        return False
    return bool(
        re.search(r"\b(?:one|two)[\s-]?way$", before)
        or re.match(r"(?:travel\w*|flow\w*|runs?|running|goes|going|moving)\s+(?:from|to)\b", after)
    )


def _vocative(doc: Any, m: Mention) -> bool:
    """Whether a mention of people is whom the note speaks to, not who is there: one word set off
    by a comma at either end of its sentence ("southbound only, lads"; "folks, slow down")."""
    if m.kind != "hazard" or m.end - m.start != 1 or doc[m.start].lower_ not in _ADDRESS_WORDS:
        return False
    sent = doc[m.start].sent
    before = doc[m.start - 1] if m.start > sent.start else None
    after = doc[m.end] if m.end < sent.end else None
    at_end = before is not None and before.text == "," and (after is None or after.is_punct)
    at_start = m.start == sent.start and after is not None and after.text == ","
    return at_end or at_start


# Conditions that are dangerous when "open": said of them, "open" reopens no way.
_OPEN_HOLES = frozenset(
    {INTERO.Excavation, INTERO.UnfinishedStructure, INTERO.Pothole, INTERO.ElectricalHazard}
)
# Work done on a surface, said of a place: its subject names a place ("reefer row is swept").
_SURFACE_WORK = frozenset(
    {"sweep", "clean", "grade", "resurface", "hose", "wash", "grit", "salt", "plough", "plow"}
    | {"tarmac", "roll", "level", "scrape", "brush", "mop"}
)
_OBSTRUCTING = frozenset({"block", "narrow", "obstruct", "close", "shut", "bar", "restrict"})


def _obstructed_by(tok: Any) -> bool:
    """Whether ``tok`` is the "by" naming what obstructs a way ("blocked at the south end by a
    pallet jack"), not a landmark ("parked by the welfare cabin": the parser calls both an
    agent)."""
    return tok.lower_ == "by" and tok.dep_ == "agent" and tok.head.lemma_.lower() in _OBSTRUCTING


def _is_topic(doc: Any, m: Mention) -> bool:
    """Whether the place ``m`` is what its clause is about: its subject, a fragment's head or
    the words its sentence starts with ("east pathway blocked by a pallet jack")."""
    root = doc[m.start : m.end].root
    first = all(t.pos_ == "DET" for t in doc[root.sent.start : m.start])  # "east pathway ..."
    return first or root.dep_ in ("nsubj", "nsubjpass", "ROOT")


def _place_span(doc: Any, chunk: Any) -> tuple[int, int]:
    """A noun chunk without its determiner, stretched over the numbers, tags and nouns that
    follow it ("berth 4", "the reefer plugs", "stack B")."""
    start, end = chunk.start, chunk.end
    while start < end and doc[start].pos_ in ("DET", "PRON") and doc[start].dep_ in ("det", "poss"):
        start += 1
    for i in range(start + 1, end):
        # "the ice plant - route round it": a dash standing alone ends a name the parse ran on
        if doc[i].is_punct and doc[i - 1].whitespace_ and doc[i].text in ("-", "–", "—", ":", ";"):
            return start, i
    while end < len(doc) and (
        doc[end].pos_ in ("NUM", "PROPN")
        or (
            doc[end].pos_ == "NOUN"
            and doc[end].dep_ in ("compound", "dobj", "pobj", "ROOT", "appos", "npadvmod")
        )
        or (len(doc[end].text) == 1 and doc[end].text.isupper())
    ):
        if doc[end].lower_ in _TIME_WORDS or doc[end].lower_ in ("here", "there"):
            break
        end += 1
    # "entrance no. 1", "gate number 2", "berth # 4": the number belongs to the name
    if end < len(doc) and doc[end - 1].lower_ in ("no", "no.", "number", "nr", "#"):
        nxt = end + 1 if doc[end].text == "." and end + 1 < len(doc) else end
        if doc[nxt].like_num:
            end = nxt + 1
    elif end + 1 < len(doc) and doc[end].lower_ in ("no", "no.", "number", "nr", "#"):
        nxt = end + 2 if doc[end + 1].text == "." and end + 2 < len(doc) else end + 1
        if doc[nxt].like_num:
            end = nxt + 1
    return start, end


def _contrasted_place(doc: Any, i: int, mentions: Sequence[Mention]) -> bool:
    """Whether the token ``i`` is a "not" between two places ("use the west pathway not the east
    pathway"): it contrasts them, it negates no verb."""
    if i < 1 or doc[i].lower_ not in ("not", "never"):
        return False
    after = {i + 1, i + 2} if i + 1 < len(doc) and doc[i + 1].pos_ == "DET" else {i + 1}
    places = [m for m in mentions if m.kind in PLACE_KINDS]
    return any(m.end == i for m in places) and any(m.start in after for m in places)


def clauses_of(doc: Any, mentions: list[Mention]) -> list[tuple[int, int, list[Mention]]]:
    out: list[tuple[int, int, list[Mention]]] = []
    for sent in doc.sents:
        for s, e in _clause_bounds(sent):
            cs, ce = doc[s].idx, doc[e - 1].idx + len(doc[e - 1])
            out.append((cs, ce, [m for m in mentions if s <= m.start < e]))
    return out


# Words of a supervisor's own act on the robot ("stopped it here", "I've halted the bot").
_SUPERVISOR_WORDS = frozenset(
    {"it", "her", "him", "the", "robot", "bot", "here", "i", "we", "so", "and", "have", "has"}
    | {"had", "'ve", "ve", "just", "now", "short", "dead", "there", "amr", "agv", "unit"}
)


# Nouns that, left, are a place left, though no zone is named: "the crew have left the area".
_LEFT_PLACES = frozenset({"area", "zone", "site", "place", "section", "building", "floor", "level"})


_KEEP_VERBS = frozenset({"keep", "stay", "remain", "steer", "hold", "park", "give", "pass"})


def _kept_clear(doc: Any, tok: Any) -> bool:
    """Whether the "clear" at ``tok`` is a distance kept ("keep bot3 two metres clear of the
    sparks", "stay well clear of the outriggers"), not a place free of something."""
    if tok.lower_ != "clear":
        return False
    if tok.head.lemma_.lower() in _KEEP_VERBS and tok.head.i < tok.i:
        return True
    before = [t.lower_ for t in doc[max(tok.sent.start, tok.i - 6) : tok.i]]
    return bool(before) and (
        before[-1] in ("well", "m", "metres", "meters", "metre", "meter", "ft", "feet", "foot")
        or any(w in ("keep", "keeping", "stay", "staying", "steer", "remain") for w in before)
    )


# Surfaces that stay what they are when said fine ("the gravel's fine to drive on").
_ALL_RIGHT = frozenset({"fine", "ok", "okay", "good", "great", "safe", "better", "alright"})
_STANDING_SURFACES = frozenset(
    {
        *(INTERO.Gravel, INTERO.PavedGround, INTERO.CompactedSoil, INTERO.DryGround),
        *(INTERO.Grass, INTERO.Ramp, INTERO.Slope, INTERO.SteelPlate, INTERO.Sand),
    }
)
_SAID_FINE = re.compile(
    r"^(?P<name>[\w -]{0,30}?)(?:'s|’s| is| are|'re| has been| have been| was| looks?| seems?"
    r"| feels?)\s+(?:all |now |really |quite |nice and |back to |perfectly )?"
    r"(?P<state>fine|ok|okay|good|normal|firm|hard|solid)\b(?! (?:for|to|with|by|enough)\b)"
)


def _said_fine(doc: Any, clause: _Clause, m: Mention) -> bool:
    """Whether the place a condition's word names is said fine or firm again, the word in the
    subject ("the muddy corner is fine now", "the icy bit's back to normal", "mud patch is
    firm again"): the condition is gone. Firm or hard ends only wet ground; a lasting surface
    ("the gravel's fine") is not ended by being fine."""
    if m.iri is None or m.kind not in ("terrain", "hazard") or m.iri in _STANDING_SURFACES:
        return False
    if any(t.pos_ not in ("DET", "PRON") for t in doc[clause.start : m.start]):
        return False  # the condition's words open the clause: they are its subject
    state = _fine_state(doc[m.start : clause.end].text.lower())
    return state is not None and (state not in _FIRM or _firmed(str(m.iri)))


_FIRM = frozenset({"firm", "hard", "solid"})


def _fine_state(words: str) -> str | None:
    """The state ``words`` (a name, then what it is said to be) call the place of the name,
    when it is fine or firm again and not said not to be ("... is fine now", "... isn't fine")."""
    said = _SAID_FINE.match(words)
    if said is None or re.search(r"\bnot?\b|n't", said.group("name")):
        return None
    return said.group("state")


def _firmed(condition: str) -> bool:
    """Whether ground said firm again is rid of ``condition``: wet ground and loose gravel."""
    return condition == INTERO.LooseGravel or condition in incompatible_with(INTERO.DryGround)


def _not_done(verb: Any) -> bool:
    """Whether a clearing ``verb`` is said not done ("didn't scrape", "nobody has swept",
    "haven't picked it up yet")."""
    return any(
        c.dep_ == "neg"
        or (c.dep_ in ("nsubj", "nsubjpass") and c.lower_ in ("nobody", "noone", "nothing", "none"))
        or (c.dep_ == "advmod" and c.lower_ == "yet")
        for c in verb.children
    )


def _contracted_is(doc: Any, m: Mention, tok: Any) -> bool:
    """Whether ``tok`` follows ``m`` as its verb after an "'s" the parse read as a possessive
    ("the rubble's all gone", "mud's been cleared")."""
    if m.end >= tok.i or doc[m.end].lower_ not in ("'s", "’s", "s"):
        return False
    return all(
        doc[j].lower_ in _ENDING_LEAD_WORDS | {"completely", "totally"}
        for j in range(m.end + 1, tok.i)
    )


def _clearing_exempt(doc: Any, tok: Any, clause: _Clause) -> bool:
    low = tok.lower_
    participle = low == "gone" or low.endswith("ed")  # "puddle at gate 2 gone": parsed a noun
    if tok.dep_ == "compound" or (
        tok.pos_ == "NOUN" and tok.dep_ not in ("ROOT", "conj") and not participle
    ):
        return True  # "the repair patch", "the fill area": a name, nothing ended
    nxt = doc[tok.i + 1].lower_ if tok.i + 1 < len(doc) else ""
    prev = doc[tok.i - 1].lower_ if tok.i > 0 else ""
    if low == "clear" and (
        nxt in ("of", "from", "across", "through", "over", "round", "around", "past", "along")
        or prev in ("keep", "stay", "steer")
    ):
        return True  # "keep clear of", "a trench dug clear across the lane": no clearing
    if low in ("left",) and prev in ("keep", "turn", "stay", "on", "the", "to", "bear"):
        return True
    if low in ("away",) and prev in ("stay", "keep", "far", "metres", "meters", "m"):
        return True
    if low == "over" and (tok.i == 0 or doc[tok.i - 1].lemma_.lower() != "be"):
        return True  # "over the ramp", "swinging over berth 5", "rubble all over": only "is over"
    if low == "left" and any(
        c.dep_ in ("dobj", "attr", "oprd")
        and not any(t.is_punct for t in doc[tok.i : c.i])  # "left, normal speed": a misparse
        and not any(m.start <= c.i < m.end and m.kind in PLACE_KINDS for m in clause.mentions)
        and c.lower_ not in _LEFT_PLACES  # "workers have left the area": gone
        for c in tok.children
    ):
        return True  # "the welders left sparks everywhere": left behind ("left the yard": gone)
    if low == "packed" and nxt not in ("up", "away", "off", "in"):
        return True  # "hard packed": firm, not "packed up"
    if low in ("knocked", "clocked") and nxt != "off":
        return True  # "knocked a cone over": no work ended
    if low == "washed" and nxt in ("up", "in", "ashore", "down"):
        return True  # "seaweed washed up on the pier": brought there, not washed off
    stop = max(
        [t.i + 1 for t in doc[clause.start : tok.i] if t.text in (".", "!", "-", ";", ":")],
        default=clause.start,
    )
    if low in ("stopped", "halted", "paused", "ceased") and all(
        t.i == tok.i
        or not t.is_alpha
        or t.lower_ in _SUPERVISOR_WORDS
        or any(m.kind == "robot" and m.start <= t.i < m.end for m in clause.mentions)
        for t in doc[stop : clause.end]
    ):
        return True  # "live cable on the deck. stopped.": the supervisor stopped the robot
    if low in ("over", "done", "finished", "stopped") and tok.i > clause.start:
        # "... until the pour is done": the condition itself is not what is done
        return bool(
            re.search(r"\b(" + _UNTIL_SPELLINGS + r"|once|after|when)\b", clause.text(doc).lower())
        )
    # "avoid the lane till the mud's been scraped off": a clearing still to come
    before = doc[clause.start : tok.i].text.lower()
    return bool(re.search(r"\b(" + _UNTIL_SPELLINGS + r"|before|b4|unless|once)\b", before))


def _quantity_fact(
    doc: Any, q: Quantity, where: tuple[str | None, str | None, bool], confidence: float
) -> Fact:
    """The speed limit or safety margin a quantity states, about ``where`` (see ``_subject``)."""
    category, predicate, unit = quantity_claim(q.kind)
    subject, zone_label, from_text = where
    return Fact(
        category=category,
        subject=subject,
        predicate=predicate,
        object=None,
        value=q.si_value,
        unit=unit,
        confidence=confidence,
        span=(q.start, q.end),
        zone_label=zone_label,
        subject_from_text=from_text,
        evidence=doc.text[q.start : q.end],
    )


_BETWEEN_GLUE = frozenset({"the", "a", "an", "both"})
# "north of the ramp", "beyond the gate": the place is a landmark for somewhere else.
_DIRECTIONS = frozenset(
    {
        "north",
        "south",
        "east",
        "west",
        "northeast",
        "northwest",
        "southeast",
        "southwest",
        "left",
        "right",
    }
)
_BEYOND = frozenset({"beyond", "opposite"})


def _between_bound(doc: Any, place: Mention) -> bool:
    """Whether ``place`` only locates somewhere else: one end of "between A and B", the landmark
    of "north of A" or "beyond A".

    By the parse (the place, or the first conjunct it is joined to, is the object of "between",
    "beyond", ..., or of an "of" hanging on a direction word), or, when the parse of a fragment
    misses it, by the words right before the place but for articles.
    """
    tok = doc[place.start : place.end].root
    while tok.dep_ == "conj" and tok.head.i != tok.i:
        tok = tok.head
    if tok.dep_ == "pobj":
        prep = tok.head
        if prep.lower_ == "between" or prep.lower_ in _BEYOND:
            return True
        if prep.lower_ == "of" and prep.head.i != prep.i and prep.head.lower_ in _DIRECTIONS:
            return True
    i = place.start - 1
    sent_start = doc[place.start].sent.start
    while i >= sent_start and doc[i].lower_ in _BETWEEN_GLUE:
        i -= 1
    if i < sent_start:
        return False
    word = doc[i].lower_
    if word == "between" or word in _BEYOND:
        return True
    return bool(word == "of" and i - 1 >= sent_start and doc[i - 1].lower_ in _DIRECTIONS)


def _first_after(
    doc: Any, places: list[Mention], clause: _Clause, char_in_clause: int
) -> Mention | None:
    base = doc[clause.start].idx
    after = [m for m in places if doc[m.start].idx - base >= char_in_clause - 1]
    return after[0] if after else places[0]


# A clearance written without a unit: "keep 2 off the gantry legs", "stay 3 away from it", "give
# it 2 clearance" (metres, as on every site plan; up to 10, beyond that it is no clearance).
_BARE_CLEARANCE = re.compile(
    r"\b(?:keep|stay|give (?:it|them|him|her|the \w+)|leave)"
    r"(?: (?:at least|a good|a min(?:imum)? of))? (?P<num>\d+(?:[.,]\d+)?) "
    r"(?:off|away|clear|back|from|of (?:clearance|space|room)|clearance|berth|min)\b",
    re.IGNORECASE,
)


def _with_bare_clearances(text: str, quantities: list[Quantity]) -> list[Quantity]:
    """``quantities`` plus the clearances written without a unit, in metres, in text order."""
    bare = [
        Quantity(value, "length", value, "", m.start("num"), m.end("num"))
        for m in _BARE_CLEARANCE.finditer(text)
        for value in [float(m.group("num").replace(",", "."))]
        if 0 < value <= 10 and not any(q.start <= m.start("num") < q.end for q in quantities)
    ]
    return sorted([*quantities, *bare], key=lambda q: q.start) if bare else quantities


def _without_planned(doc: Any, facts: list[Fact]) -> list[Fact]:
    """``facts`` less the conditions of sentences that tell what is planned ("grader booked
    thursday", "pour due at 6"), when such a sentence states nothing else: another sentence of
    the note can still state what is ("haul road rutted to bits. grader booked thursday")."""
    planned = [
        (sent.start_char, sent.end_char)
        for sent in doc.sents
        if _SCHEDULED.search(sent.text.lower())
        and all(
            f.category in ("terrain", "hazard")
            for f in facts
            if sent.start_char <= f.span[0] < sent.end_char
        )
    ]
    return [f for f in facts if not any(a <= f.span[0] < b for a, b in planned)]


_CLAUSE_BREAK = re.compile(r"[,;:]| but | so | then ")


def _first_clause(text: str) -> str:
    """``text`` up to its first clause break (what a cue at its start governs)."""
    return _CLAUSE_BREAK.split(text, maxsplit=1)[0]


def _after_cue_phrase(stext: str, cue: re.Match[str]) -> str | None:
    tail = stext[cue.end() :].strip(" ,.;")
    words = tail.split()[:4]
    return " ".join(words) if words else None


def _tok_at(doc: Any, char: int) -> int:
    for t in doc:
        if t.idx <= char < t.idx + len(t) + 1:
            return int(t.i)
    return 0


_HOUR_WORDS = {
    w: i + 1
    for i, w in enumerate(
        [
            "one",
            "two",
            "three",
            "four",
            "five",
            "six",
            "seven",
            "eight",
            "nine",
            "ten",
            "eleven",
            "twelve",
        ]
    )
}
_UNTIL = re.compile(
    r"\b(?:" + _UNTIL_SPELLINGS + r"|up to)\s+(?:about\s+|around\s+)?"
    r"(?P<h>noon|midday|\d{1,2}|one|two|three|four|five|six|seven|eight|nine|ten|eleven|twelve)"
    r"(?:[:.h](?P<m>\d{2}))?\s*(?P<ampm>am|pm|a\.m\.|p\.m\.)?(?:\s*o'?clock)?(?!\w|[:./]\d)",
    re.IGNORECASE,
)


def _until_time(text: str) -> tuple[int, int] | None:
    """``(hour, minute)`` of "until eleven", "till 5pm", "until 14:30", "until noon"."""
    m = _UNTIL.search(text)
    if m is None:
        return None
    h_text = m.group("h").lower()
    if h_text in ("noon", "midday"):
        return (12, 0)
    hour = _HOUR_WORDS.get(h_text) or int(h_text)
    minute = int(m.group("m") or 0)
    ampm = (m.group("ampm") or "").lower().replace(".", "")
    if ampm == "pm" and hour < 12:
        hour += 12
    elif ampm == "am" and hour == 12:
        hour = 0
    elif not ampm and 1 <= hour <= 6:
        hour += 12  # "until 5": working hours, so five in the afternoon
    if not (0 <= hour <= 23 and 0 <= minute <= 59):
        return None
    return (hour, minute)


def _dedupe(facts: Sequence[Fact]) -> list[Fact]:
    """One fact per claim: a condition said twice ("sea mist on quay 3, you can barely see 20 m")
    is one, with the extent one of its mentions gave."""
    seen: dict[tuple[Any, ...], int] = {}
    out: list[Fact] = []
    for f in facts:
        condition = f.category in ("terrain", "hazard", "localization") and f.object is not None
        value = None if condition else f.value
        key = (f.category, f.subject, f.predicate, f.object, value, f.polarity)
        if key in seen:
            k = seen[key]
            best = f if f.confidence > out[k].confidence else out[k]
            extent = out[k].value if out[k].value is not None else f.value
            out[k] = replace(best, value=extent) if condition else best
            continue
        seen[key] = len(out)
        out.append(f)
    return out


def check_text(text: str) -> None:
    """Raise :class:`~nlp.errors.RationaleInputError` for a text the extractor refuses: empty,
    only whitespace, or longer than :data:`~nlp.records.MAX_TEXT_CHARS`."""
    from nlp.errors import RationaleInputError

    if not isinstance(text, str) or not text.strip():
        raise RationaleInputError("text is empty", source="text")
    if len(text) > MAX_TEXT_CHARS:
        raise RationaleInputError(
            f"text has {len(text)} characters; the limit is {MAX_TEXT_CHARS}", source="text"
        )


def _no_fact_reason(doc: Any, mentions: list[Mention]) -> str:
    words = [t for t in doc if t.is_alpha]
    if not words:
        return "no words in the text"
    stops = sum(1 for t in words if t.is_stop)
    if not mentions and len(words) >= 2 and stops == 0:
        return "the text does not look like English: no known English or domain words"
    if not mentions and stops / len(words) < 0.1 and len(words) >= 4:
        return "the text does not look like English"
    return (
        "no terrain, hazard, speed, clearance, preference, sequence, localisation or traffic cue "
        "found"
    )
