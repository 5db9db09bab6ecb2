"""The two example sites' extractors, shared by the NLP tests that read sentences of their own."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from kg import OxigraphStore
from nlp.extract import Context, RationaleExtractor
from nlp.facts import Fact
from nlp.language import load_language
from nlp.lexicon import Lexicon, load_lexicon

REPO = Path(__file__).resolve().parents[2]


def site_store(site: str = "riverside") -> OxigraphStore:
    """A new in-memory store holding "riverside" (examples/site) or "harbour"
    (tests/data/harbour_site.ttl)."""
    store = OxigraphStore()
    if site == "riverside":
        for f in sorted((REPO / "examples" / "site").glob("*.ttl")):
            store.load(f)
    else:
        store.load(REPO / "tests" / "data" / "harbour_site.ttl")
    return store


@cache
def site_lexicon(site: str) -> Lexicon:
    """The lexicon of :func:`site_store`'s ``site``."""
    return load_lexicon(site_store(site))


@cache
def site_extractor(site: str) -> RationaleExtractor:
    return RationaleExtractor(load_language(), site_lexicon(site), semantic="default")


def site_facts(text: str, site: str = "riverside", robot: str = "amr1") -> list[Fact]:
    """The facts of ``text`` typed by ``robot``'s supervisor, about the record ``urn:rec``."""
    ex = site_extractor(site)
    base = ex.context_for_robot(robot)
    ctx = Context(subject="urn:rec", robot=base.robot, robot_id=robot)
    return list(ex.extract(text, ctx).facts)


# the robot whose supervisor types a test's sentence, by site
_ROBOT = {"riverside": "amr1", "harbour": "bot3"}


def subject_names(
    text: str, site: str = "riverside", robot: str | None = None, *, notes: bool = True
) -> set[str]:
    """The local names (after the last "/" or "#") of the subjects of ``text``'s facts, typed by
    ``robot``'s supervisor (the site's own robot by default); without the notes' ("other")
    facts when ``notes`` is False."""
    return {
        str(f.subject).rsplit("/", 1)[-1].rsplit("#", 1)[-1]
        for f in site_facts(text, site, robot or _ROBOT[site])
        if notes or f.category != "other"
    }


def local_name(iri: object) -> str:
    """The last segment of an IRI ("westPathway" of ``...riverside#westPathway``)."""
    return str(iri).rsplit("/", 1)[-1].rsplit("#", 1)[-1]


def fact_claims(text: str, site: str = "riverside") -> set[tuple[str, str, bool]]:
    """(category, local name of the object, polarity) of each fact of ``text``."""
    return {(f.category, local_name(f.object), f.polarity) for f in site_facts(text, site)}
