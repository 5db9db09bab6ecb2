"""Region rasterisation (rectangles, discs in metres, unions) and site maps held in the store."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kg import OxigraphStore
from kg.errors import StoreError
from kg.gridmap import GridMap, load_site_map, map_header, register_map
from kg.regions import (
    MapRegions,
    disc_mask,
    load_regions,
    rect_mask,
    region_masks,
    thing_regions,
)

TTL = """
@prefix intero: <https://w3id.org/intero/ns#> .
@prefix bot: <https://w3id.org/bot#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
@prefix ex: <https://example.org/r#> .
ex:site a intero:Site ; intero:hasGridMap ex:map ; bot:containsZone ex:zone .
ex:map a intero:GridMap ; intero:rows 8 ; intero:cols 10 ; intero:resolution 0.5e0 ;
    intero:originX 2.0e0 ; intero:originY -1.0e0 .
ex:zone a intero:Zone ; rdfs:label "zone"@en ; intero:hasRegion ex:zr .
ex:zr a intero:CellRegion ; intero:rowMin 0 ; intero:rowMax 1 ; intero:colMin 8 ; intero:colMax 12 .
ex:fence a intero:Fence ; intero:hasRegion ex:fr .
ex:fr a intero:CellRegion ; intero:onMap ex:map ; intero:hasPart ex:p1, ex:p2 .
ex:p1 a intero:CellRegion ; intero:rowMin 7 ; intero:rowMax 7 ; intero:colMin 0 ; intero:colMax 9 .
ex:p2 a intero:CellRegion ; intero:centerRow 3 ; intero:centerCol 0 ; intero:radius 1.0e0 .
ex:other a intero:CellRegion ; intero:onMap ex:elsewhere ;
    intero:rowMin 0 ; intero:rowMax 0 ; intero:colMin 0 ; intero:colMax 0 .
"""


def test_rect_and_disc_hand_computed() -> None:
    m = rect_mask((4, 5), 1, 2, 3, 9)  # clipped at the right edge
    assert m.sum() == 4 and m[1:3, 3:5].all()
    # radius 1 m at 0.5 m cells = 2 cells: |dr|^2 + |dc|^2 <= 4 -> 13 cells
    d = disc_mask((9, 9), 4, 4, 1.0, 0.5)
    assert d.sum() == 13 and d[4, 2] and d[2, 4] and not d[3, 2]
    assert disc_mask((3, 3), 1, 1, 0.0, 1.0).sum() == 1


@given(st.integers(0, 12), st.integers(0, 12), st.floats(0.0, 4.0), st.floats(0.1, 2.0))
def test_disc_matches_the_definition(r: int, c: int, radius: float, res: float) -> None:
    mask = disc_mask((13, 13), r, c, radius, res)
    rr, cc = np.mgrid[0:13, 0:13]
    expected = ((rr - r) ** 2 + (cc - c) ** 2) * res * res <= radius * radius + 1e-9 * res * res
    assert np.array_equal(mask, expected)


def test_regions_parts_zones_and_obstacles() -> None:
    s = OxigraphStore()
    s.load(TTL, format="turtle")
    regions = load_regions(s, "https://example.org/r#map", shape=(8, 10), res=0.5)
    ex = "https://example.org/r#"
    # the zone's region has no onMap: it is on the map through the site
    assert regions.mask(ex + "zone").sum() == 4  # rows 0-1, cols 8-9 (clipped)
    fence = regions.mask(ex + "fence")
    assert fence[7].all() and fence[3, 0] and fence[1, 0] and fence[3, 2] and not fence[2, 2]
    # row 7 (10 cells) + the half disc left of col 0 clipped: 5 + 3 + 1 = 9 cells (rows 1-5)
    assert fence.sum() == 10 + 9
    assert regions.obstacles() == [ex + "fence"]
    assert ex + "other" not in regions.masks
    assert regions.labels[ex + "zone"] == "zone"
    ids, names = regions.region_ids([ex + "zone", ex + "fence"])
    assert names == [ex + "zone", ex + "fence"] and ids[0, 9] == 1 and ids[7, 0] == 2
    assert set(region_masks(s, ex + "map", shape=(8, 10), res=0.5)) == set(regions.masks)


def test_load_site_map_from_site_or_map() -> None:
    s = OxigraphStore()
    s.load(TTL, format="turtle")
    gm = load_site_map(s, "https://example.org/r#site")
    assert gm.shape == (8, 10) and gm.resolution == 0.5 and gm.origin == (2.0, -1.0)
    assert gm.iri == "https://example.org/r#map"
    assert gm.blocked[7].all() and gm.blocked[3, 0] and not gm.blocked[0, 9]  # zones stay free
    assert np.array_equal(load_site_map(s, gm.iri).blocked, gm.blocked)
    with pytest.raises(StoreError, match="no intero:GridMap"):
        load_site_map(s, "https://example.org/r#nothing")


def test_register_map_round_trip() -> None:
    s = OxigraphStore()
    gm = GridMap(blocked=np.eye(3, dtype=bool), resolution=0.25, origin=(1.0, 2.0))
    iri = register_map(s, gm)
    n = s.count()
    assert register_map(s, gm) == iri and s.count() == n
    header = map_header(s, iri)
    assert (header.rows, header.cols, header.resolution, header.origin) == (3, 3, 0.25, (1.0, 2.0))


@given(
    st.lists(
        st.tuples(st.integers(0, 9), st.integers(0, 9), st.integers(0, 3), st.integers(0, 3)),
        min_size=2,
        max_size=4,
    ),
    st.integers(1, 3),
)
def test_touching_is_chebyshev_distance_within_cells(
    rects: list[tuple[int, int, int, int]], cells: int
) -> None:
    masks = {
        f"r{k}": rect_mask((12, 12), r, r + h, c, c + w) for k, (r, c, h, w) in enumerate(rects)
    }
    regions = MapRegions("urn:map", (12, 12), masks=masks)
    pairs = regions.touching(masks, cells=cells)
    for a, ma in masks.items():
        for b, mb in masks.items():
            if a == b:
                continue
            pa, pb = np.argwhere(ma), np.argwhere(mb)
            gap = np.abs(pa[:, None, :] - pb[None, :, :]).max(axis=2).min()
            assert ((a, b) in pairs) == (gap <= cells), (a, b, gap)


def test_touching_leaves_out_things_without_cells() -> None:

    full = rect_mask((4, 4), 0, 1, 0, 1)
    regions = MapRegions("urn:map", (4, 4), masks={"a": full, "b": np.zeros((4, 4), dtype=bool)})
    assert regions.touching(["a", "b", "c"]) == frozenset()


def test_thing_regions_are_the_things_masks_without_record_cells() -> None:
    s = OxigraphStore()
    s.load(TTL, format="turtle")
    ex = "https://example.org/r#"
    # a record's cell region on the map: no thing has it
    s.load(
        f"<{ex}cell-2-2> a <https://w3id.org/intero/ns#CellRegion> ; "
        f"<https://w3id.org/intero/ns#onMap> <{ex}map> ; "
        "<https://w3id.org/intero/ns#rowMin> 2 ; <https://w3id.org/intero/ns#rowMax> 2 ; "
        "<https://w3id.org/intero/ns#colMin> 2 ; <https://w3id.org/intero/ns#colMax> 2 .",
        format="turtle",
    )
    full = load_regions(s, ex + "map", shape=(8, 10), res=0.5)
    things = thing_regions(s, ex + "map", shape=(8, 10), res=0.5)
    assert set(things.masks) == {ex + "zone", ex + "fence"}
    assert ex + "cell-2-2" in full.masks
    for t in things.masks:
        assert np.array_equal(things.masks[t], full.masks[t])
        assert things.boxes[t] == full.boxes[t]
