"""The place resolver compares a mention only with the names it could match (an index of name
words and a whole-name cut-off): the scores must be those of comparing it with every name."""

from __future__ import annotations

from functools import cache

from hypothesis import given, settings
from hypothesis import strategies as st

from nlp.places import PlaceResolver, _similarity, _word_is_in, normalise_place
from tests.nlp.sites import site_lexicon


@cache
def _resolver(site: str) -> PlaceResolver:
    return PlaceResolver(site_lexicon(site))


def _name_words(site: str) -> list[str]:
    return sorted({w for _, name, _ in _resolver(site)._names for w in name.split()})


def _every_name(r: PlaceResolver, query: str, *, literal: bool) -> dict[str, float]:
    found: dict[str, float] = {}
    for e, name, head in r._names:
        if literal and not any(_word_is_in(w, name.split()) for w in query.split()):
            continue
        s = _similarity(query, name, head)
        if s > found.get(e.iri, 0.0):
            found[e.iri] = s
    return found


def _names_run_together(site: str) -> list[str]:
    """Names written without their spaces ("eastpathway"): alike only as a whole."""
    return sorted({name.replace(" ", "") for _, name, _ in _resolver(site)._names})


def _typo(word: str, k: int) -> str:
    """``word`` with one letter dropped, doubled or swapped (by ``k``)."""
    if len(word) < 3:
        return word
    i = k % (len(word) - 1)
    return [
        word[:i] + word[i + 1 :],
        word[:i] + word[i] + word[i:],
        word[:i] + word[i + 1] + word[i] + word[i + 2 :],
    ][k % 3]


@st.composite
def _mentions(draw: st.DrawFn, site: str) -> str:
    words = _name_words(site)
    picked = draw(
        st.lists(
            st.one_of(
                st.sampled_from(words),
                st.sampled_from(_names_run_together(site)),
                st.builds(_typo, st.sampled_from(words), st.integers(0, 50)),
                st.sampled_from(["the", "near", "lane", "path", "east", "5", "12", "zone"]),
                st.text("abcdefghijklmnopqrstuvwxyz", min_size=1, max_size=8),
            ),
            min_size=1,
            max_size=4,
        )
    )
    return " ".join(picked)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(["riverside", "harbour"]).flatmap(lambda s: st.tuples(st.just(s), _mentions(s)))
)
def test_the_index_scores_as_comparing_with_every_name(case: tuple[str, str]) -> None:
    site, words = case
    query = normalise_place(words)
    r = _resolver(site)
    assert r._fuzzy(query) == _every_name(r, query, literal=False)
    assert r._literal(query) == _every_name(r, query, literal=True)
